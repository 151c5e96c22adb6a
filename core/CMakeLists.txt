# splitprint::core: geometry only. Knows nothing of printer, calibration or daemon.
set(CORE_MESH_SOURCES src/mesh.cpp src/plane.cpp)
set(CORE_IO_SOURCES src/staged_folder.cpp src/mesh_io.cpp src/mesh_readers.cpp src/read_stl.cpp src/read_obj.cpp src/read_off.cpp src/read_ply.cpp src/soup_topology.cpp src/validate.cpp src/repair.cpp)
set(CORE_PRINTABILITY_SOURCES src/printability.cpp src/overhang_screen.cpp src/resting_regions.cpp src/orientation.cpp)
set(CORE_CUT_SOURCES src/plane_cut.cpp src/section_capping.cpp src/closed_components.cpp src/first_layer.cpp)
set(CORE_PARTITION_SOURCES src/partition/region_growth.cpp src/partition/base_extraction.cpp src/partition/search.cpp src/partition/partition.cpp src/partition/bed_fit.cpp src/partition/voxel_grid.cpp src/partition/tip_extraction.cpp src/partition/t_junction.cpp src/partition/union_cut.cpp src/partition/interface_merge.cpp src/partition/task_pool.cpp)

add_library(splitprint_core
  ${CORE_MESH_SOURCES} ${CORE_IO_SOURCES} ${CORE_PRINTABILITY_SOURCES} ${CORE_CUT_SOURCES}
  ${CORE_PARTITION_SOURCES})
add_library(splitprint::core ALIAS splitprint_core)
target_include_directories(splitprint_core PUBLIC include PRIVATE src)
# OpenMesh's property arrays copy default-constructed points; zero-initialised Eigen values make that
# defined (and silence g++ 12's maybe-uninitialized there). Public so every TU agrees.
target_compile_definitions(splitprint_core PUBLIC EIGEN_INITIALIZE_MATRICES_BY_ZERO)
target_link_libraries(splitprint_core
  PUBLIC Eigen3::Eigen OpenMeshCore
  PRIVATE splitprint_warnings CGAL::CGAL nlohmann_json::nlohmann_json Threads::Threads)
# The partition search spends much of its time in voxel loops that g++ 12 vectorises only at -O3
# (its -O2 keeps to the cheapest cases). Measured on the same partitions, -O3 took helix's 300 cuts
# from 4.3 s to 2.9 s user; fertility's, bound by region growth, gained ~3 % (docs/BENCHMARKS.md).
# Optimised builds only; the sanitizer build keeps its own flags.
target_compile_options(splitprint_core PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
