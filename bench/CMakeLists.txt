# Google Benchmark executables; results go to docs/ (see docs/BENCHMARKS.md for the commands).
find_package(benchmark REQUIRED)
add_executable(bench_partition_procedures bench_partition_procedures.cpp)
target_link_libraries(bench_partition_procedures PRIVATE splitprint::core benchmark::benchmark splitprint_warnings)
target_include_directories(bench_partition_procedures PRIVATE ${CMAKE_SOURCE_DIR}/core/src)
target_compile_definitions(bench_partition_procedures PRIVATE SPLITPRINT_SHARED_DIR="${SPLITPRINT_SHARED_DIR}")
add_executable(bench_plane_cut bench_plane_cut.cpp)
target_link_libraries(bench_plane_cut PRIVATE splitprint::core benchmark::benchmark splitprint_warnings)
target_compile_definitions(bench_plane_cut PRIVATE SPLITPRINT_SHARED_DIR="${SPLITPRINT_SHARED_DIR}")
