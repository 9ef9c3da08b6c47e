// The scan's vector kernels (ScanIndex, scan_search.hpp): the first pass's lane and run minima,
// the second pass's candidates, and the bit-pattern selection of G. Each runs the kernel that
// ScanIndex::kernel() names (plain loops, AVX2 with FMA, or AVX-512F), and every kernel gives
// the same float32 distances in the same order, so the same results.
//
// Threading: pure functions of their arguments; any thread. Lifetime: nothing kept.
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftflow::detail {

// v: the float32 values, point j's coordinate d at v[j + d tau]; n points; q: the query's M
// float32 coordinates. Runs are ScanIndex::kRun points (64) in index order.

// lanes[8r + c]: the smallest distance of the points j of run r with j % 8 = c (+inf for none;
// NaN distances are passed over); runs[r]: the smallest of its 8 lanes.
template <int M>
void minima(const float* v, int tau, std::size_t n, const float* q, float* lanes, float* runs);

// Every point of the runs whose minimum is within `limit` whose distance is within it, in
// increasing order, written from `out` on (room for every point); returns the end. `selected`
// has room for a bit per run.
template <int M>
std::uint32_t* second_pass(const float* v, int tau, std::size_t n, const float* runs,
                           const float* q, float limit, std::uint64_t* selected,
                           std::uint32_t* out);

// The smallest and largest bit patterns of x[0, n).
void pattern_range(const float* x, std::size_t n, std::uint32_t& lo, std::uint32_t& hi);

// The l-th smallest of x[0, n) (bit patterns of non-negative floats or +inf, lo and hi their
// smallest and largest; n padded by the caller to whole vectors of 8) lies in [r, r + 2^stop)
// for the r returned.
std::uint32_t select_bits(const float* x, std::size_t n, int l, int stop, std::uint32_t lo,
                          std::uint32_t hi);

}  // namespace driftflow::detail
