find_package(doctest 2.4 REQUIRED)
include(doctest)

# The threaded tests' files: the pipeline, run, file-source and serial tests and the signal fault
# test. They are all the ThreadSanitizer build compiles (scripts/sanitize.sh thread runs only
# those tests): the other files would add some 200 s of compiling to it and run nothing there.
add_executable(driftflow_tests main.cpp support.cpp paths.cpp test_pipeline.cpp test_cli_run.cpp
               test_serial.cpp test_faults.cpp)
if(NOT DRIFTFLOW_SANITIZE STREQUAL "thread")
  target_sources(driftflow_tests PRIVATE
    test_params.cpp
    test_outlier_clip.cpp
    test_normaliser.cpp
    test_cc_estimate.cpp
    test_neighbour_model.cpp
    test_akf_psr.cpp
    test_ar1_kalman.cpp
    test_metrics.cpp
    test_compensator.cpp
    test_csv.cpp
    test_cli.cpp
    test_paper_reproduction.cpp
    test_examples.cpp
    test_plugins.cpp
    test_c_api.cpp
    test_motion.cpp
    test_rules.cpp
    test_spd_solve.cpp
    test_faults_outputs.cpp
    test_faults_input.cpp
    test_usability.cpp
    test_docs.cpp
    test_rest_level.cpp
    test_attachments.cpp
    test_new_source.cpp
    test_allan.cpp
    test_saved_model.cpp
  )
  # The mqtt source and sink, against a real broker (tests/mqtt_peer.cpp starts one).
  if(DRIFTFLOW_MQTT)
    target_sources(driftflow_tests PRIVATE mqtt_peer.cpp test_mqtt.cpp)
    target_link_libraries(driftflow_tests PRIVATE PkgConfig::MOSQUITTO)
  endif()
endif()
# main.cpp includes doctest with its implementation switched on, which a header compiled
# without it would hide.
driftflow_precompile(driftflow_tests <Eigen/Core> <doctest/doctest.h> <nlohmann/json.hpp>
                     "${CMAKE_CURRENT_SOURCE_DIR}/support.hpp")
# paths.cpp is compiled with definitions no other source has (below). Neither goes into a unity
# source (scripts/build.sh builds with unity sources): main.cpp's doctest implementation would
# be hidden by the precompiled header there too.
set_source_files_properties(main.cpp paths.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON
                                                          SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(driftflow_tests PRIVATE driftflow driftflow_internal doctest::doctest TBB::tbb yaml-cpp
                      nlohmann_json::nlohmann_json driftflow_warnings driftflow_fp)
# Where the tests find the repository, the tool, and the shared data set beside the checkout
# (DRIFTFLOW_SHARED in the environment overrides the last). Only tests/paths.cpp is compiled
# with them; it says why.
set_property(SOURCE paths.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  DRIFTFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DRIFTFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  DRIFTFLOW_CLI="$<TARGET_FILE:driftflow_cli>"
  DRIFTFLOW_EXAMPLE_COMPENSATE="$<TARGET_FILE:driftflow_example_compensate>"
  DRIFTFLOW_EXAMPLE_COMPENSATE_C="$<TARGET_FILE:driftflow_example_compensate_c>"
  DRIFTFLOW_EXAMPLE_BIAS_PLUGIN="$<TARGET_FILE:driftflow_example_bias>"
  DRIFTFLOW_LIBRARY="$<TARGET_FILE:driftflow>")
add_dependencies(driftflow_tests driftflow_cli driftflow_example_compensate
                 driftflow_example_compensate_c driftflow_example_bias)

# Steady-state allocations, in a program of its own (it replaces the global operator new).
add_executable(driftflow_allocation_test test_allocations.cpp)
target_link_libraries(driftflow_allocation_test PRIVATE driftflow TBB::tbb driftflow_warnings
                      driftflow_fp)
add_test(NAME "no allocation per sample in the steady state" COMMAND driftflow_allocation_test)

# Formatting, when clang-format is installed.
find_program(DRIFTFLOW_CLANG_FORMAT NAMES clang-format clang-format-14)
if(DRIFTFLOW_CLANG_FORMAT)
  add_test(NAME "every C++ source is clang-formatted"
           COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/check-format.sh")
  set_tests_properties("every C++ source is clang-formatted" PROPERTIES
                       ENVIRONMENT "CLANG_FORMAT=${DRIFTFLOW_CLANG_FORMAT}")
endif()

# The house's targets (docs/DESIGN.md, "Keeping the house small"): function and file lengths,
# and the files that name each akf parameter.
add_test(NAME "house: the size and parameter targets of docs/DESIGN.md hold"
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/house.sh")

# One ctest test per doctest test case. A test that needs ../shared and does not find it
# prints "SKIPPED:" and ctest reports it as skipped, not passed.
doctest_discover_tests(driftflow_tests
  PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
# The scan's narrower kernels, which a CPU with wider ones never runs by itself: the scan's
# tests and the golden paper-mode outputs again, under each cap of DRIFTFLOW_SIMD (a test case
# that does not run fails the check below, so a renamed case cannot leave the filter empty).
# (Not in the ThreadSanitizer build, whose test program has none of those cases.)
if(NOT DRIFTFLOW_SANITIZE STREQUAL "thread")
  foreach(simd IN ITEMS avx512 avx2 none)
    add_test(NAME "the scan's tests again with DRIFTFLOW_SIMD=${simd}"
             COMMAND driftflow_tests "--test-case=*scan*,golden: AkfPsr in paper mode*")
    set_tests_properties("the scan's tests again with DRIFTFLOW_SIMD=${simd}" PROPERTIES
                         ENVIRONMENT "DRIFTFLOW_SIMD=${simd}"
                         FAIL_REGULAR_EXPRESSION "test cases: +[0-7] [|]")
  endforeach()
endif()
# CTest splits a discovered name at ';', and the two halves then select no test case at all
# (and pass, having run nothing): no test case may have one in its name.
add_test(NAME "every test case name can be run by ctest (no ';' in it)"
         COMMAND sh -c "! '$<TARGET_FILE:driftflow_tests>' --list-test-cases | grep ';'")
if(DRIFTFLOW_SANITIZE)
  target_compile_definitions(driftflow_tests PRIVATE DRIFTFLOW_SANITIZED=1)
endif()

# Plugins for the loader's tests (tests/test_plugins.cpp), kept out of the plugin folder.
set(DRIFTFLOW_TEST_PLUGIN_DIR "${PROJECT_BINARY_DIR}/tests/plugins")
foreach(p IN ITEMS alpha beta no_factory null_factory)
  add_library(test_plugin_${p} MODULE plugins/test_plugin.cpp)
  target_compile_definitions(test_plugin_${p} PRIVATE TEST_PLUGIN_NAME="${p}")
  target_link_libraries(test_plugin_${p} PRIVATE driftflow driftflow_warnings)
endforeach()
target_compile_definitions(test_plugin_no_factory PRIVATE TEST_PLUGIN_NO_FACTORY)
target_compile_definitions(test_plugin_null_factory PRIVATE TEST_PLUGIN_NULL_FACTORY)
add_library(test_plugin_bad_abi MODULE plugins/bad_abi.c)
target_include_directories(test_plugin_bad_abi PRIVATE "${PROJECT_SOURCE_DIR}/include")
add_library(test_plugin_no_entry MODULE plugins/no_entry.c)
foreach(p IN ITEMS alpha beta no_factory null_factory bad_abi no_entry)
  set_target_properties(test_plugin_${p} PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                        "${DRIFTFLOW_TEST_PLUGIN_DIR}" C_VISIBILITY_PRESET hidden
                        CXX_VISIBILITY_PRESET hidden)
  target_compile_options(test_plugin_${p} PRIVATE -Wall -Wextra -Wpedantic
                         $<$<BOOL:${DRIFTFLOW_WARNINGS_AS_ERRORS}>:-Werror>)
  add_dependencies(driftflow_tests test_plugin_${p})
endforeach()
set_property(SOURCE paths.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  DRIFTFLOW_TEST_PLUGIN_DIR="${DRIFTFLOW_TEST_PLUGIN_DIR}"
  DRIFTFLOW_FIXED_GAIN_PLUGIN="$<TARGET_FILE:fixed_gain>")
# The tests run the shipped pipelines, which load the despike and fixed_gain plugins: building
# the test program alone (as the ThreadSanitizer check does) builds what it runs.
add_dependencies(driftflow_tests despike fixed_gain)

# The installed package, as a third party meets it: install into a prefix in the build tree,
# then build outside projects against it. The golden input is ../shared's when it is there,
# else the copy in tests/data (the same file).
set(DRIFTFLOW_INSTALL_TEST_DIR "${PROJECT_BINARY_DIR}/install-test")
set(DRIFTFLOW_INSTALL_CHECK bash "${PROJECT_SOURCE_DIR}/tests/install/check.sh")
if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/golden/synthetic_ar1.csv")
  set(DRIFTFLOW_GOLDEN_DIR "${PROJECT_SOURCE_DIR}/../shared/golden")
else()
  set(DRIFTFLOW_GOLDEN_DIR "${PROJECT_SOURCE_DIR}/tests/data")
endif()
add_test(NAME "install: cmake --install into a temporary prefix"
         COMMAND ${DRIFTFLOW_INSTALL_CHECK} install "${PROJECT_BINARY_DIR}"
                 "${DRIFTFLOW_INSTALL_TEST_DIR}/prefix")
add_test(NAME "install: an outside C++ app via find_package gives the golden outputs"
         COMMAND ${DRIFTFLOW_INSTALL_CHECK} cxx "${DRIFTFLOW_INSTALL_TEST_DIR}/prefix"
                 "${DRIFTFLOW_INSTALL_TEST_DIR}/cxx" "${DRIFTFLOW_GOLDEN_DIR}/synthetic_ar1.csv"
                 "${DRIFTFLOW_GOLDEN_DIR}/akf_paper_synthetic_ar1.csv")
add_test(NAME "install: a C program via pkg-config and the C API gives the golden outputs"
         COMMAND ${DRIFTFLOW_INSTALL_CHECK} c "${DRIFTFLOW_INSTALL_TEST_DIR}/prefix"
                 "${DRIFTFLOW_INSTALL_TEST_DIR}/c" "${DRIFTFLOW_GOLDEN_DIR}/synthetic_ar1.csv"
                 "${DRIFTFLOW_GOLDEN_DIR}/akf_paper_synthetic_ar1.csv")
add_test(NAME "install: the despike plugin built out of tree, tested, and run from YAML"
         COMMAND ${DRIFTFLOW_INSTALL_CHECK} plugin "${DRIFTFLOW_INSTALL_TEST_DIR}/prefix"
                 "${DRIFTFLOW_INSTALL_TEST_DIR}/plugin" "${PROJECT_SOURCE_DIR}")
if(DRIFTFLOW_PYTHON)
  add_test(NAME "install: the Python package imported from the prefix gives the golden outputs"
           COMMAND ${DRIFTFLOW_INSTALL_CHECK} python "${DRIFTFLOW_INSTALL_TEST_DIR}/prefix"
                   "${Python3_EXECUTABLE}" "${DRIFTFLOW_GOLDEN_DIR}/synthetic_ar1.csv"
                   "${DRIFTFLOW_GOLDEN_DIR}/akf_paper_synthetic_ar1.csv")
  set_tests_properties(
    "install: the Python package imported from the prefix gives the golden outputs"
    PROPERTIES FIXTURES_REQUIRED driftflow_installed)
endif()
set_tests_properties("install: cmake --install into a temporary prefix" PROPERTIES
                     FIXTURES_SETUP driftflow_installed)
set_tests_properties(
  "install: an outside C++ app via find_package gives the golden outputs"
  "install: a C program via pkg-config and the C API gives the golden outputs"
  "install: the despike plugin built out of tree, tested, and run from YAML"
  PROPERTIES FIXTURES_REQUIRED driftflow_installed
             ENVIRONMENT "CXX=${CMAKE_CXX_COMPILER};CC=${CMAKE_C_COMPILER}")

# Under the sanitizers: the allocation test replaces malloc and operator new, which the
# sanitizers' runtimes own, and the install tests build outside programs without the
# sanitizer flags against the sanitized library. Both kinds run in the normal build.
if(DRIFTFLOW_SANITIZE)
  set_tests_properties(
    "no allocation per sample in the steady state"
    "install: an outside C++ app via find_package gives the golden outputs"
    "install: a C program via pkg-config and the C API gives the golden outputs"
    "install: the despike plugin built out of tree, tested, and run from YAML"
    PROPERTIES DISABLED TRUE)
endif()

# The Dask scaling script of docs/SCALING.md, on 3 files of 7,000 rows, run once (not timed).
if(DRIFTFLOW_PYTHON)
  add_test(NAME "bench: the dask scaling script runs (3 files, not timed)"
           COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/dask-scaling.sh" 3 7000 1)
  set_tests_properties("bench: the dask scaling script runs (3 files, not timed)" PROPERTIES
                       ENVIRONMENT "DRIFTFLOW_BUILD=${PROJECT_BINARY_DIR}")
endif()

# The scaling script of docs/PERFORMANCE.md, on 4 lanes of 6,000 rows, run once (not timed).
add_test(NAME "bench: the scaling script runs (4 lanes, not timed)"
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/scaling.sh" 4 6000 1)
set_tests_properties("bench: the scaling script runs (4 lanes, not timed)" PROPERTIES
                     ENVIRONMENT "DRIFTFLOW_TOOL=$<TARGET_FILE:driftflow_cli>")
# The script beside 0.1.0, on 6,000 rows once (the prior is 5,000), with this build's tool
# standing for 0.1.0's, so that the suite builds no other release (not timed).
add_test(NAME "bench: the script beside 0.1.0 runs (6,000 rows, once, not timed)"
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/bench-vs-0.1.0.sh" 1 6000)
set_tests_properties("bench: the script beside 0.1.0 runs (6,000 rows, once, not timed)"
                     PROPERTIES ENVIRONMENT
                     "DRIFTFLOW_TOOL=$<TARGET_FILE:driftflow_cli>;DRIFTFLOW_OLD_TOOL=$<TARGET_FILE:driftflow_cli>")
# The 30 real lanes, once (it says so and passes when the shared data set is absent).
add_test(NAME "bench: the real-lanes script runs (once, not timed)"
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/lanes-real.sh" 1)
set_tests_properties("bench: the real-lanes script runs (once, not timed)" PROPERTIES
                     ENVIRONMENT "DRIFTFLOW_TOOL=$<TARGET_FILE:driftflow_cli>")
add_test(NAME "bench: the real-lanes script says it skips without the shared data set"
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/lanes-real.sh" 1)
set_tests_properties("bench: the real-lanes script says it skips without the shared data set"
                     PROPERTIES ENVIRONMENT
                     "DRIFTFLOW_TOOL=$<TARGET_FILE:driftflow_cli>;DRIFTFLOW_SHARED=/nonexistent"
                     PASS_REGULAR_EXPRESSION "lanes-real: .* not found: skipped")
# The end-to-end benchmark script, on a small file, so that it cannot rot (not timed).
add_test(NAME "bench: the end-to-end script runs (20,000 rows, not timed)"
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/bench-e2e.sh" 20000)
set_tests_properties("bench: the end-to-end script runs (20,000 rows, not timed)" PROPERTIES
                     ENVIRONMENT "DRIFTFLOW_TOOL=$<TARGET_FILE:driftflow_cli>")
# The Allan comparison with numpy of docs/PERFORMANCE.md, on 20,000 rows once (not timed); it
# says so and passes when python3-numpy is missing.
add_test(NAME "bench: the allan-against-numpy script runs (20,000 rows, not timed)"
         COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/allan-bench.sh" 20000 1)
set_tests_properties("bench: the allan-against-numpy script runs (20,000 rows, not timed)"
                     PROPERTIES ENVIRONMENT "DRIFTFLOW_TOOL=$<TARGET_FILE:driftflow_cli>"
                     SKIP_REGULAR_EXPRESSION "SKIPPED:")

add_subdirectory(fuzz)

# The Python package's tests (tests/python), one ctest test per file, run by pytest against the
# package and the tool of this build.
if(DRIFTFLOW_PYTHON)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pytest" RESULT_VARIABLE _no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  file(GLOB _driftflow_python_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py")
  foreach(t IN LISTS _driftflow_python_tests)
    get_filename_component(_name "${t}" NAME_WE)
    if(_no_pytest)
      add_test(NAME "python: ${_name}" COMMAND sh -c
               "echo 'python3-pytest is missing: bash scripts/install-deps.sh installs it'; exit 1")
    else()
      add_test(NAME "python: ${_name}"
               COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider -rs "${t}")
    endif()
    set_tests_properties("python: ${_name}" PROPERTIES
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;DRIFTFLOW_CLI=$<TARGET_FILE:driftflow_cli>;DRIFTFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
      WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/python")
  endforeach()
endif()
