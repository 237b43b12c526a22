cmake_minimum_required(VERSION 3.25)
# C is declared because ITK's package pulls in HDF5, whose CMake module compiles a C test.
project(hepaflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HEPAFLOW_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(HEPAFLOW_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(HEPAFLOW_BUILD_TESTS "Build the test suite" ON)
option(HEPAFLOW_BUILD_BENCHMARKS "Build the benchmark programs in bench/" ON)

add_compile_options(-Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
if(HEPAFLOW_WERROR)
  add_compile_options(-Werror)
endif()
if(HEPAFLOW_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- dependencies (Debian packages; scripts/setup.sh installs them) --------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(toml11 3.7 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonMisc CommonDataModel CommonTransforms IOXML IOLegacy IOGeometry IOPLY
  FiltersCore FiltersGeneral FiltersModeling FiltersSources ImagingCore ImagingGeneral ImagingStencil)
find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONIFTI ITKIONRRD ITKIOMeta
  ITKIOGDCM ITKImageIntensity ITKThresholding ITKLabelMap ITKConnectedComponents
  ITKBinaryMathematicalMorphology ITKMathematicalMorphology ITKImageGrid ITKSmoothing ITKDistanceMap)
find_package(CGAL 5.5 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(assimp 5.2 REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search)
find_package(yaml-cpp REQUIRED)  # openBF's YAML networks (interop/format_openbf.cpp); target yaml-cpp
find_package(TBB REQUIRED)  # libtbb-dev: oneTBB's flow graph runs `hepaflow run -j N`'s independent tasks at once
find_package(OpenMP REQUIRED)  # GCC's libgomp: threads over the solver's structured-tree outlets
find_package(NLopt 2.7 REQUIRED)  # libnlopt-cxx-dev: derivative-free optimiser of `calibrate` (NLopt::nlopt)
find_package(Boost 1.74 REQUIRED)  # libboost-dev: Boost.Random's Sobol sequence for `sensitivity`
find_package(MPI REQUIRED COMPONENTS CXX)  # Open MPI: `mpirun -n R hepaflow sensitivity` (MPI::MPI_CXX)

# The git commit the binaries are built from, for the manifest.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE HEPAFLOW_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT HEPAFLOW_GIT_HASH)
  set(HEPAFLOW_GIT_HASH unknown)
endif()

if(HEPAFLOW_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# hepaflow_add_library(NAME SOURCES ... LINKS ...): a stage library; headers sit beside sources and
# are included as "stage/file.h" from the project root.
function(hepaflow_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINKS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_LINKS})
endfunction()

# hepaflow_add_test(NAME SOURCES ... LINKS ...): one GoogleTest executable registered with CTest.
function(hepaflow_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINKS;LABELS" ${ARGN})
  if(NOT HEPAFLOW_BUILD_TESTS)
    return()
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                       PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

# Layering: each stage links only what is upstream of it.
add_subdirectory(pipeline)      # hepaflow_core (errors, files, options, manifest, progress)
add_subdirectory(graph)         # hepaflow_network, hepaflow_graph
add_subdirectory(segmentation)  # hepaflow_segmentation
add_subdirectory(phantom)       # hepaflow_phantom
add_subdirectory(centerlines)   # hepaflow_centerlines
add_subdirectory(solver)        # hepaflow_solver
add_subdirectory(perfusion)     # hepaflow_perfusion
add_subdirectory(inference)     # hepaflow_inference (`calibrate`, `sensitivity`)
add_subdirectory(interop)       # hepaflow_interop (`convert`: other tools' formats)
add_subdirectory(driver)        # hepaflow_driver (`run`: case file, stage table, scheduler)
add_subdirectory(app)           # the command table and the executables (top floor: links every stage)
if(HEPAFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(HEPAFLOW_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
