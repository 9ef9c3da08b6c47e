find_package(doctest 2.4 REQUIRED)
include(doctest)

add_executable(driftflow_tests
  main.cpp
  support.cpp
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
  test_pipeline.cpp
  test_cli_run.cpp
  test_serial.cpp
)
target_include_directories(driftflow_tests PRIVATE "${PROJECT_SOURCE_DIR}/stages")
target_link_libraries(driftflow_tests PRIVATE driftflow doctest::doctest TBB::tbb
                      nlohmann_json::nlohmann_json driftflow_warnings driftflow_fp)
# Where the tests find the repository, the tool, and the shared data set beside the checkout
# (DRIFTFLOW_SHARED in the environment overrides the last).
target_compile_definitions(driftflow_tests PRIVATE
  DRIFTFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DRIFTFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
  DRIFTFLOW_CLI="$<TARGET_FILE:driftflow_cli>"
  DRIFTFLOW_EXAMPLE_COMPENSATE="$<TARGET_FILE:driftflow_example_compensate>")
add_dependencies(driftflow_tests driftflow_cli driftflow_example_compensate)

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

# One ctest test per doctest test case. A test that needs ../shared and does not find it
# prints "SKIPPED:" and ctest reports it as skipped, not passed.
doctest_discover_tests(driftflow_tests
  PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED:")
