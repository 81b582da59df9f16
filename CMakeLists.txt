cmake_minimum_required(VERSION 3.25)
project(pilelab VERSION 0.1.0 LANGUAGES C CXX)
# C is enabled because FindHDF5's checks need it.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(PILELAB_WERROR "Treat compiler warnings as errors" OFF)
option(PILELAB_NATIVE "Tune for this CPU (-march=native); results then differ across machines" OFF)
option(PILELAB_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(PILELAB_TESTS "Build the Catch2 tests" ON)

# Determinism: no FMA contraction, so results do not depend on what the compiler fuses.
add_compile_options(-ffp-contract=off)
set(PILELAB_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor -Wcast-align
    -Woverloaded-virtual -Wimplicit-fallthrough)
if(PILELAB_WERROR)
  list(APPEND PILELAB_WARNINGS -Werror)
endif()
if(PILELAB_NATIVE)
  add_compile_options(-march=native)
endif()
if(PILELAB_SANITIZE)
  # every report is an error: UBSan stops the program (exit code non-zero) instead of going on
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- third-party packages (Debian 12; see shared build notes) ----
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
find_library(VORO_LIB voro++ REQUIRED)
find_path(VORO_INC voro++.hh PATH_SUFFIXES voro++ REQUIRED)

# pilelab_warnings: an interface target every pilelab target links, so third-party headers
# (included as SYSTEM) never trip -Werror.
add_library(pilelab_warnings INTERFACE)
target_compile_options(pilelab_warnings INTERFACE ${PILELAB_WARNINGS})

include(cmake/version.cmake)

add_subdirectory(sim)
add_subdirectory(data)
add_subdirectory(calib)
add_subdirectory(vision)
add_subdirectory(render)
add_subdirectory(apps)
add_subdirectory(bench)
add_subdirectory(examples/lab_workflow) # lab_photos

if(PILELAB_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
