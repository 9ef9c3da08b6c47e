// The scan's vector kernels (ScanIndex, scan_search.hpp): the first pass's lane and run minima,
// the second pass's candidates, and the bit-pattern selection of G. Each runs the kernel that
// ScanIndex::kernel() names (plain loops, AVX2 with FMA, or AVX-512F), and every kernel gives
// the same float32 distances in the same order, so the same results.
//
// Threading: pure functions of their arguments; any thread. Lifetime: nothing kept.
#pragma once

#include <cstddef>
#include <cstdint>

// The x86 kernels' sources (scan_kernels.cpp, scan_kernels_int.cpp) and their caller.
#if defined(__x86_64__) || defined(__i386__)
#define DRIFTFLOW_SCAN_X86 1
#endif

namespace driftflow::detail {

// v: the float32 values, point j's coordinate d at v[j + d tau]; n points; q: the query's M
// float32 coordinates. Runs are ScanIndex::kRun points (64) in index order.

// lanes[8r + c]: the smallest distance of the points j of run r with j % 8 = c (+inf for none;
// NaN distances are passed over); runs[r]: the smallest of its 8 lanes.
// (Exported, as minima_int is, for the benchmarks' BM_FirstPass: by their instantiations.)
template <int M>
void minima(const float* v, int tau, std::size_t n, const float* q, float* lanes, float* runs);

// Every point of the runs whose minimum is within `limit` whose distance is within it, in
// increasing order, written from `out` on (room for every point); returns the end. `selected`
// has room for a bit per run.
template <int M>
std::uint32_t* second_pass(const float* v, int tau, std::size_t n, const float* runs,
                           const float* q, float limit, std::uint64_t* selected,
                           std::uint32_t* out);

// The integer pass, both passes on the values rounded to a grid (ScanIndex, "The integer pass"):
// w[i] packs the grid values of i and i + tau into one word (i in the low half), s[i] = |Y_i|^2
// on the grid, q the query's M grid coordinates. The squared distances are exact integers (at
// most 2^30), so every kernel gives the same. It runs where the CPU has AVX-512F and VNNI
// (integer_kernel(): one multiply-add takes two coordinates of 16 points); elsewhere plain loops
// (ScanIndex does not use them). w must hold 16 words past the last point's pairs.
//
// The points are j = skip .. n - 1 (skip < 16: w and s start at the multiple of 16 words at or
// below the first point, so that the loads are aligned where the arrays are). lanes and runs as
// minima() over j = 0 .. n - 1, each minimum as a float32 rounded up (so no less than the
// integer; +inf for none, and for every j < skip): G's selection and the choice of runs are
// then the float32 pass's own. The second pass keeps the points with a distance <= limit, and
// writes them as j - skip.
bool integer_kernel();
template <int M>
void minima_int(const std::int32_t* w, const std::int32_t* s, int tau, std::size_t n,
                std::size_t skip, const std::int32_t* q, float* lanes, float* runs);
template <int M>
std::uint32_t* second_pass_int(const std::int32_t* w, const std::int32_t* s, int tau, std::size_t n,
                               std::size_t skip, const float* runs, const std::int32_t* q,
                               std::uint32_t limit, std::uint64_t* selected, std::uint32_t* out);

// runs[r], r < count: the smallest of lanes[8r, 8r + 8).
void run_minima(const float* lanes, std::size_t count, float* runs);

// selected[w], bit i: whether runs[64 w + i] <= limit, for the first `count` runs (a NaN minimum
// is not selected).
void select_runs(const float* runs, std::size_t count, float limit, std::uint64_t* selected);

// The smallest and largest bit patterns of x[0, n).
void pattern_range(const float* x, std::size_t n, std::uint32_t& lo, std::uint32_t& hi);

// The l-th smallest of x[0, n) (bit patterns of non-negative floats or +inf, lo and hi their
// smallest and largest; n padded by the caller to whole vectors of 8) lies in [r, r + 2^stop)
// for the r returned.
std::uint32_t select_bits(const float* x, std::size_t n, int l, int stop, std::uint32_t lo,
                          std::uint32_t hi);

}  // namespace driftflow::detail
