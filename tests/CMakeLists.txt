find_package(GTest REQUIRED)
include(GoogleTest)

# Shared fixtures: shape factories and paths to ../shared and to the built CLI.
add_library(splitprint_test_support STATIC support/shapes.cpp support/paths.cpp)
target_include_directories(splitprint_test_support PUBLIC support)
target_link_libraries(splitprint_test_support PUBLIC splitprint::core GTest::gtest PRIVATE splitprint_warnings)
target_compile_definitions(splitprint_test_support PRIVATE
  SPLITPRINT_SHARED_DIR="${SPLITPRINT_SHARED_DIR}"
  SPLITPRINT_CLI="$<TARGET_FILE:splitprint>")

# splitprint_test(name source... [SLOW|WIP] [LIBS lib...]): one test executable per module. SLOW
# labels its tests "slow": long property sweeps that the sanitizer run skips. WIP labels them "wip":
# tests of work known to be unfinished (see docs/STATUS.md), which CI does not run yet; run them with
# `ctest -L wip`.
function(splitprint_test name)
  cmake_parse_arguments(ARG "SLOW;WIP" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE splitprint_test_support GTest::gtest_main splitprint_warnings ${ARG_LIBS})
  add_dependencies(${name} splitprint)
  set(labels fast)
  if(ARG_SLOW)
    set(labels slow)
  endif()
  if(ARG_WIP)
    set(labels wip)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${labels})
endfunction()

splitprint_test(test_mesh core/test_mesh.cpp)
splitprint_test(test_gcode_line printer/test_gcode_line.cpp LIBS splitprint::printer)
splitprint_test(test_partition core/test_partition.cpp)
splitprint_test(test_tips_tjunctions core/test_tips_tjunctions.cpp)
splitprint_test(test_printability core/test_printability.cpp)
splitprint_test(test_orientation core/test_orientation.cpp)
splitprint_test(test_cmd_check cli/test_cmd_check.cpp LIBS nlohmann_json::nlohmann_json)
splitprint_test(test_plane_cut core/test_plane_cut.cpp)
splitprint_test(test_mesh_io core/test_mesh_io.cpp)
splitprint_test(test_validate core/test_validate.cpp)
splitprint_test(test_response_parser printer/test_response_parser.cpp LIBS splitprint::printer)
splitprint_test(test_plane_cut_properties core/test_plane_cut_properties.cpp SLOW)
splitprint_test(test_sim_printer printer/test_sim_printer.cpp LIBS splitprint::printer)
splitprint_test(test_profile printer/test_profile.cpp LIBS splitprint::printer nlohmann_json::nlohmann_json)
splitprint_test(test_bed_layout printer/test_bed_layout.cpp LIBS splitprint::printer)
splitprint_test(test_toolpath printer/test_toolpath.cpp LIBS splitprint::printer)
splitprint_test(test_slicer printer/test_slicer.cpp LIBS splitprint::printer)
splitprint_test(test_link printer/test_link.cpp LIBS splitprint::printer)
add_subdirectory(fuzz)
splitprint_test(test_stream_e2e e2e/test_stream_e2e.cpp WIP LIBS splitprint::printer)
splitprint_test(test_stream_e2e_full e2e/test_stream_e2e_full.cpp WIP LIBS splitprint::printer)
splitprint_test(test_sim_pty e2e/test_sim_pty.cpp LIBS splitprint::printer)
splitprint_test(test_printcore_interop e2e/test_printcore_interop.cpp LIBS splitprint::printer)
splitprint_test(test_partition_models core/test_partition_models.cpp WIP)
