# The benchmarks, when Google Benchmark is installed (libbenchmark-dev). A short run is a ctest
# test so that they cannot rot; the full run is `build/apps/bench/driftflow_bench`.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found: no driftflow_bench")
  return()
endif()
add_executable(driftflow_bench bench.cpp paths.cpp)
# driftflow_internal: the library's own KD-tree header (stages/neighbours/kd_tree.hpp) for the
# single-tree floor, and the scan's first passes, which the library exports for BM_FirstPass
# (stages/neighbours/scan_kernels.hpp).
target_link_libraries(driftflow_bench PRIVATE driftflow driftflow_internal TBB::tbb benchmark::benchmark
                      driftflow_nanoflann driftflow_warnings driftflow_fp)
# Only paths.cpp is compiled with the paths (it says why).
set_property(SOURCE paths.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  DRIFTFLOW_BENCH_DATA="${PROJECT_SOURCE_DIR}/tests/data/synthetic_ar1.csv"
  DRIFTFLOW_BENCH_REAL="${PROJECT_SOURCE_DIR}/pipelines/data/mpu6050_static_test.csv"
  DRIFTFLOW_BENCH_SHARED="${PROJECT_SOURCE_DIR}/../shared")
if(DRIFTFLOW_BUILD_TESTS)
  add_test(NAME "bench: the benchmarks run (short mode, not timed)"
           COMMAND driftflow_bench --short)
  # The crossover script of docs/PERFORMANCE.md ("Which search"), once on two sizes with a short
  # time per benchmark, so that it cannot rot (not timed: so short a run measures nothing). It
  # must print the synthetic table, and the real lanes' when the shared data set is there (else
  # that there are none); the output is printed either way.
  add_test(NAME "bench: the crossover script runs (2 sizes, short, not timed)"
           COMMAND bash -c "out=$(bash '${PROJECT_SOURCE_DIR}/scripts/crossover.sh' 1 10000 20000) \
&& rc=0 || rc=$? \n printf '%s\\n' \"$out\" \n [ $rc -eq 0 ] || exit 1 \n\
grep -q 'none of the scan' <<<\"$out\" && exit 0 \n\
grep -q '| synthetic, m = 5 |' <<<\"$out\" || exit 1 \n\
if [ -d '${PROJECT_SOURCE_DIR}/../shared/data' ] || [ -n \"$DRIFTFLOW_SHARED\" ] \n then \
grep -qF '| adis16405_imu1 gx_dps (m = ' <<<\"$out\" \n else grep -q 'No real lanes' <<<\"$out\" \n fi")
  set_tests_properties("bench: the crossover script runs (2 sizes, short, not timed)" PROPERTIES
                       ENVIRONMENT "DRIFTFLOW_BENCH=$<TARGET_FILE:driftflow_bench>;DRIFTFLOW_BENCH_MIN_TIME=0.01")
  # The A/B script, this build against itself (it builds no other revision here), short.
  add_test(NAME "bench: the A/B script runs (this build against itself, short, not timed)"
           COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/bench-ab.sh" HEAD 2
                   "BM_Search/m:[25]/n_max:1000/search:3")
  set_tests_properties("bench: the A/B script runs (this build against itself, short, not timed)"
                       PROPERTIES ENVIRONMENT
                       "DRIFTFLOW_BENCH=$<TARGET_FILE:driftflow_bench>;DRIFTFLOW_OLD_BENCH=$<TARGET_FILE:driftflow_bench>;DRIFTFLOW_BENCH_MIN_TIME=0.01")
  # The step's parts (docs/PERFORMANCE.md, "The step less its search"), on an m = 5 lane that
  # ships with the repo and, when the shared data set is there, an m = 2 lane of it, short.
  # It must print the shipped lane's row and then the ratios when the shared data set's lane
  # was there, else the message that there is no m = 2 lane; the output is printed either way.
  # (No semicolon in the command: CMake would split the argument there.)
  add_test(NAME "bench: the step-parts script runs (2 lanes, short, not timed)"
           COMMAND bash -c "out=$(bash '${PROJECT_SOURCE_DIR}/scripts/step-parts.sh' 1 \
'mpu6050/gx_lsb|adis16405_imu1/gy_dps') && rc=0 || rc=$? \n printf '%s\\n' \"$out\" && \
[ $rc -eq 0 ] && grep -q '| mpu6050/gx_lsb | 2, 5 |' <<<\"$out\" && \
( grep -q '| adis16405_imu1/gy_dps |' <<<\"$out\" && grep -q 'leaves its search' <<<\"$out\" \
|| ( ! grep -q '| adis16405_imu1/gy_dps |' <<<\"$out\" && grep -q 'no lane at m = 2' \
<<<\"$out\" ) )")
  set_tests_properties("bench: the step-parts script runs (2 lanes, short, not timed)" PROPERTIES
                       ENVIRONMENT "DRIFTFLOW_BENCH=$<TARGET_FILE:driftflow_bench>;DRIFTFLOW_BENCH_MIN_TIME=0.01")
endif()
