cmake_minimum_required(VERSION 3.25)

# The version lives here and nowhere else; include/driftflow/version.hpp is generated from it.
project(driftflow VERSION 0.1.0 DESCRIPTION "Random-drift compensation for MEMS gyroscopes (AKF-PSR)"
        LANGUAGES C CXX)

option(DRIFTFLOW_BUILD_TESTS "Build the doctest suite" ON)
option(DRIFTFLOW_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
# address: AddressSanitizer with UndefinedBehaviorSanitizer; thread: ThreadSanitizer. For every
# target (library, tool, plugins, tests); scripts/sanitize.sh builds and runs the suite so.
set(DRIFTFLOW_SANITIZE "" CACHE STRING "Sanitizers to build with: address, thread or empty")
set_property(CACHE DRIFTFLOW_SANITIZE PROPERTY STRINGS "" address thread)
if(DRIFTFLOW_SANITIZE STREQUAL "address")
  # Recoverable, so that the suppressions file can name oneTBB's own reports; halt_on_error in
  # UBSAN_OPTIONS (scripts/sanitize.sh) still stops at any other.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
elseif(DRIFTFLOW_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT DRIFTFLOW_SANITIZE STREQUAL "")
  message(FATAL_ERROR "DRIFTFLOW_SANITIZE is address, thread or empty, not '${DRIFTFLOW_SANITIZE}'")
endif()

# libFuzzer's coverage instrumentation for every target, with clang: tests/fuzz builds its
# targets as fuzzers then (scripts/fuzz.sh), and the library they call is instrumented too.
option(DRIFTFLOW_FUZZ "Build tests/fuzz as libFuzzer programs (clang)" OFF)
if(DRIFTFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DRIFTFLOW_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# The build tree is laid out like an install: the library in lib/, the plugins in
# lib/driftflow/plugins/, so the library finds its plugins beside itself in both.
include(GNUInstallDirs)
set(DRIFTFLOW_PLUGIN_SUBDIR "driftflow/plugins")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/lib")
set(DRIFTFLOW_PLUGIN_OUTPUT_DIR "${PROJECT_BINARY_DIR}/lib/${DRIFTFLOW_PLUGIN_SUBDIR}")
set(CMAKE_BUILD_RPATH "${PROJECT_BINARY_DIR}/lib")
# Installed programs find the installed library relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# --- dependencies: all from Debian 12 ---------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB 2021 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp 0.7 REQUIRED)

# nanoflann 1.4 is header-only and ships no CMake config in Debian: find the header and check
# its version macro.
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
file(STRINGS "${NANOFLANN_INCLUDE_DIR}/nanoflann.hpp" _nanoflann_version_line
     REGEX "^#define NANOFLANN_VERSION 0x[0-9a-fA-F]+")
string(REGEX REPLACE ".*0x([0-9a-fA-F]+).*" "\\1" _nanoflann_version "${_nanoflann_version_line}")
if(_nanoflann_version STRLESS "140")
  message(FATAL_ERROR "nanoflann >= 1.4 is needed, found version 0x${_nanoflann_version}")
endif()
add_library(driftflow_nanoflann INTERFACE)
target_include_directories(driftflow_nanoflann SYSTEM INTERFACE "${NANOFLANN_INCLUDE_DIR}")

# --- common compile options ---------------------------------------------------------------
add_library(driftflow_warnings INTERFACE)
target_compile_options(driftflow_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${DRIFTFLOW_WARNINGS_AS_ERRORS}>:-Werror>)
# No fused multiply-add contraction: the golden values and the bit-for-bit reproducibility of
# outputs across compilers assume each operation is rounded on its own.
add_library(driftflow_fp INTERFACE)
target_compile_options(driftflow_fp INTERFACE -ffp-contract=off)

configure_file(include/driftflow/version.hpp.in "${PROJECT_BINARY_DIR}/include/driftflow/version.hpp"
               @ONLY)
configure_file(include/driftflow/version.h.in "${PROJECT_BINARY_DIR}/include/driftflow/version.h"
               @ONLY)

# --- the library --------------------------------------------------------------------------
# Shared, so that plugins loaded at run time and the program use one copy of the registry and
# of the stage interface. 0.x: every minor version may change the ABI, so it is in the soname.
add_library(driftflow SHARED)
add_library(driftflow::driftflow ALIAS driftflow)
set_target_properties(driftflow PROPERTIES
  # Only the public headers' declarations are exported (driftflow/export.h), and the few
  # internal ones the tool and the tests use, marked DRIFTFLOW_INTERNAL_BEGIN.
  CXX_VISIBILITY_PRESET hidden
  C_VISIBILITY_PRESET hidden
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME driftflow)
target_include_directories(driftflow PUBLIC
  "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>"
  "$<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
target_compile_definitions(driftflow PRIVATE
  DRIFTFLOW_PLUGIN_SUBDIR="${DRIFTFLOW_PLUGIN_SUBDIR}")
# The public headers are C++20 (std::span, designated defaults): users of the target get it.
target_compile_features(driftflow PUBLIC cxx_std_20)
# Calls inside the library go straight to its own functions (no PLT, inlining allowed): nobody
# interposes on them, and the neighbour search calls small functions tens of times per sample.
target_compile_options(driftflow PRIVATE -fno-semantic-interposition)
# Internal headers of the stages (CSV reading and writing) for the tool and the tests.
target_include_directories(driftflow PRIVATE "${PROJECT_SOURCE_DIR}/stages" "${PROJECT_SOURCE_DIR}")
target_link_libraries(driftflow
  PUBLIC Eigen3::Eigen
  PRIVATE TBB::tbb driftflow_nanoflann yaml-cpp nlohmann_json::nlohmann_json driftflow_warnings
          driftflow_fp ${CMAKE_DL_LIBS})
# The internal headers that the tool, its tests, fuzz targets and benchmark use beyond the
# public API: their declarations are exported between DRIFTFLOW_INTERNAL_BEGIN and
# DRIFTFLOW_INTERNAL_END (driftflow/export.h). Not installed, and not for applications, which
# get only include/driftflow through driftflow::driftflow.
add_library(driftflow_internal INTERFACE)
target_include_directories(driftflow_internal INTERFACE "${PROJECT_SOURCE_DIR}/stages"
                           "${PROJECT_SOURCE_DIR}")
target_link_libraries(driftflow_internal INTERFACE driftflow)
# The mqtt source and sink, when libmosquitto is found (cmake/mqtt.cmake). libdriftflow links
# it privately: an application of the library needs nothing more.
include(cmake/mqtt.cmake)
include(cmake/pch.cmake)
driftflow_precompile(driftflow <Eigen/Core> <driftflow/error.hpp> <driftflow/pipeline.hpp>)
add_subdirectory(engine)
add_subdirectory(stages)
add_subdirectory(analysis)
add_subdirectory(bindings/c)

# The Python package (bindings/python): on by default when pybind11, Python's headers and an
# interpreter with numpy are found, and not in a sanitizer build (an instrumented module cannot
# be imported by an interpreter that is not).
include(cmake/python.cmake)
if(DRIFTFLOW_PYTHON)
  add_subdirectory(bindings/python)
endif()

# Before the plugins, whose folders add tests of their own.
if(DRIFTFLOW_BUILD_TESTS)
  enable_testing()
endif()

# --- plugins built with the library, installed into its plugin directory ---------------------
add_subdirectory(plugins)

# --- the command-line tool ------------------------------------------------------------------
add_subdirectory(apps/driftflow)
add_subdirectory(apps/examples)
add_subdirectory(apps/bench)

# --- the installed package ----------------------------------------------------------------
include(cmake/install.cmake)

if(DRIFTFLOW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
