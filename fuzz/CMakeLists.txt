# libFuzzer targets for hepaflow's file readers (docs/fuzzing.md). A project of its own, configured
# with clang, because libFuzzer is clang's; it compiles the few reader sources it needs directly so
# that nothing else of hepaflow (ITK refuses clang) takes part:
#
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang
#   ninja -C build-fuzz          # or: scripts/fuzz.sh [seconds-per-target]
#
# Every source is built with AddressSanitizer, UndefinedBehaviorSanitizer (aborting on the first
# report) and libFuzzer's coverage instrumentation; each target links libFuzzer's main.
cmake_minimum_required(VERSION 3.25)
project(hepaflow_fuzz LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
get_filename_component(HEPAFLOW_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)

add_compile_options(-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
                    -fno-sanitize-recover=all -Wall -Wextra -Wshadow -Wold-style-cast)
add_link_options(-fsanitize=fuzzer,address,undefined)

find_package(nlohmann_json 3.10 REQUIRED)
find_package(toml11 3.7 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonMisc CommonDataModel IOXML IOLegacy FiltersCore)
find_package(assimp 5.2 REQUIRED)
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)  # the flags above are set by hand, not by a build type
find_package(CGAL 5.5 REQUIRED)

# The readers, in one library per dependency set (sources from the main tree, unchanged).
add_library(fuzz_core STATIC
  ${HEPAFLOW_ROOT}/pipeline/error.cpp ${HEPAFLOW_ROOT}/pipeline/atomic_file.cpp
  ${HEPAFLOW_ROOT}/pipeline/progress.cpp ${HEPAFLOW_ROOT}/pipeline/options.cpp
  ${HEPAFLOW_ROOT}/pipeline/csv.cpp ${HEPAFLOW_ROOT}/pipeline/declared_counts.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_input.cpp)
target_include_directories(fuzz_core PUBLIC ${HEPAFLOW_ROOT})
target_link_libraries(fuzz_core PUBLIC nlohmann_json::nlohmann_json toml11::toml11 CLI11::CLI11)

add_library(fuzz_readers STATIC
  ${HEPAFLOW_ROOT}/graph/network.cpp ${HEPAFLOW_ROOT}/solver/parameters.cpp
  ${HEPAFLOW_ROOT}/solver/inflow.cpp ${HEPAFLOW_ROOT}/solver/olufsen_format.cpp
  ${HEPAFLOW_ROOT}/driver/case_file.cpp ${HEPAFLOW_ROOT}/driver/stages.cpp)
target_link_libraries(fuzz_readers PUBLIC fuzz_core)

# The surface reader: assimp and VTK (read_raw_surface), CGAL (repair_surface).
add_library(fuzz_surface STATIC
  ${HEPAFLOW_ROOT}/segmentation/surface_import.cpp ${HEPAFLOW_ROOT}/segmentation/surface_repair.cpp
  ${HEPAFLOW_ROOT}/pipeline/vtk_files.cpp)
target_link_libraries(fuzz_surface PUBLIC fuzz_readers PRIVATE assimp::assimp CGAL::CGAL
  VTK::CommonCore VTK::CommonMisc VTK::CommonDataModel VTK::IOXML VTK::IOLegacy VTK::FiltersCore)

foreach(target network case_file parameters csv inflow olufsen)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE fuzz_readers)
endforeach()
add_executable(fuzz_stl fuzz_stl.cpp)
target_link_libraries(fuzz_stl PRIVATE fuzz_surface)
