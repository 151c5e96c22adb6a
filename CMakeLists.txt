cmake_minimum_required(VERSION 3.25)
project(splitprint VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SPLITPRINT_WERROR "Treat compiler warnings as errors" OFF)
option(SPLITPRINT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPLITPRINT_BUILD_TESTS "Build the test suite" ON)
option(SPLITPRINT_BUILD_BENCH "Build the benchmarks" ON)

# Applied to the project's own targets only, so third-party headers keep their warnings to themselves.
add_library(splitprint_warnings INTERFACE)
target_compile_options(splitprint_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${SPLITPRINT_WERROR}>:-Werror>)
if(SPLITPRINT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(CGAL REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)

# Paths the tests read: the shared models, G-code and checker live beside the checkout.
set(SPLITPRINT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder with the shared models and tools")

add_subdirectory(core)
add_subdirectory(printer)
add_subdirectory(calibration)
add_subdirectory(daemon)
add_subdirectory(cli)

if(SPLITPRINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPLITPRINT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
