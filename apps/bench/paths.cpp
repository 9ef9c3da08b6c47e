// The build's paths for the benchmarks, the one source compiled with their values
// (apps/bench/CMakeLists.txt). As in tests/paths.cpp: a path that every source saw as a string
// literal of known length can draw GCC 12's false -Warray-bounds where it is joined to another
// string, at some lengths of the checkout's path.
namespace bench_paths {

extern const char* const synthetic = DRIFTFLOW_BENCH_DATA;
extern const char* const mpu6050 = DRIFTFLOW_BENCH_REAL;
extern const char* const shared = DRIFTFLOW_BENCH_SHARED;

}  // namespace bench_paths
