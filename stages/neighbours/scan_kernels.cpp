// The scan's kernels (scan_kernels.hpp): plain loops, AVX2 with FMA, AVX-512F; each chosen at
// run time by ScanIndex::kernel(), none needing a compiler flag for the whole file.
#include "scan_kernels.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include <driftflow/export.h>

#include "scan_kernels_common.hpp"

namespace driftflow::detail {

namespace {

// One point's float32 distance: sum_d (Q_d - Y_d)^2 in component order.
template <int M>
inline float distance_plain(const float* v, int tau, std::size_t j, const float* q) {
  float s = 0;
  for (int d = 0; d < M; ++d) {
    const float diff = q[d] - v[j + static_cast<std::size_t>(d * tau)];
    s += diff * diff;
  }
  return s;
}

// lanes[8r + c]: the smallest distance of the points j of run r (j / kRun = r) with j % 8 = c,
// +inf for none. NaN is passed over (a NaN distance is never a candidate, as its float64 one
// is never a neighbour).
template <int M>
void lane_minima_plain(const float* v, int tau, std::size_t from, std::size_t n, const float* q,
                       float* lanes) {
  for (std::size_t j = from; j < n; ++j) {
    float& low = lanes[8 * (j / kRun) + j % 8];
    const float f = distance_plain<M>(v, tau, j, q);
    if (f < low) low = f;
  }
}

template <int M>
std::uint32_t* run_candidates_plain(const float* v, int tau, std::size_t from, std::size_t to,
                                    const float* q, float limit, std::uint32_t* out) {
  for (std::size_t j = from; j < to; ++j) {
    if (distance_plain<M>(v, tau, j, q) <= limit) *out++ = static_cast<std::uint32_t>(j);
  }
  return out;
}

#ifdef DRIFTFLOW_SCAN_X86
__attribute__((target("avx2"))) inline float horizontal_min(__m256 v) {
  __m128 m = _mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  m = _mm_min_ps(m, _mm_movehl_ps(m, m));
  m = _mm_min_ss(m, _mm_shuffle_ps(m, m, 1));
  return _mm_cvtss_f32(m);
}

// The distances of the 8 points from r: M unaligned loads (dimension d is the value array
// shifted by d tau), M differences and M (multiply-)adds, in component order. The differences
// and the minimum go to the two add units and the squares to the two multiply units; the
// values of a lane (4 bytes each) stay in L1.
template <int M>
__attribute__((target("avx2,fma"))) inline __m256 block_avx2(const float* v, int tau, std::size_t r,
                                                             const __m256* q) {
  __m256 diff = _mm256_sub_ps(q[0], _mm256_loadu_ps(v + r));
  __m256 s = _mm256_mul_ps(diff, diff);
  for (int d = 1; d < M; ++d) {
    diff = _mm256_sub_ps(q[d], _mm256_loadu_ps(v + r + static_cast<std::size_t>(d * tau)));
    s = _mm256_fmadd_ps(diff, diff, s);
  }
  return s;
}

// The first pass: every point, 8 at a time, into the lane minima of its run. Nothing is stored
// per point: the second pass computes the few runs it needs again, which costs less than
// writing and reading back a distance per point (the values alone stay in L1).
template <int M>
__attribute__((target("avx2,fma"))) void lane_minima_avx2(const float* v, int tau, std::size_t n,
                                                          const float* q, float* lanes,
                                                          float* runs) {
  __m256 qv[M];
  for (int d = 0; d < M; ++d) qv[d] = _mm256_set1_ps(q[d]);
  const std::size_t n8 = n / 8 * 8;
  for (std::size_t j = 0; j < n8; j += kRun) {
    __m256 low = _mm256_set1_ps(kInf);
    // The new distances are the first operand, so a NaN one is passed over (minps returns the
    // second operand when either is NaN).
    if (j + kRun <= n8) {  // a whole run: a fixed count, unrolled, no branch per block
      for (std::size_t r = j; r < j + kRun; r += 8)
        low = _mm256_min_ps(block_avx2<M>(v, tau, r, qv), low);
    } else {
      for (std::size_t r = j; r < n8; r += 8)
        low = _mm256_min_ps(block_avx2<M>(v, tau, r, qv), low);
    }
    _mm256_storeu_ps(lanes + 8 * (j / kRun), low);
  }
  if (n8 < n) {  // the last few points, into lanes begun above or new
    if (n8 % kRun == 0) std::fill_n(lanes + 8 * (n8 / kRun), 8, kInf);
    lane_minima_plain<M>(v, tau, n8, n, q, lanes);
  }
  // Each run's minimum, after the pass: a reduction at the end of each run held up the next.
  for (std::size_t r = 0; r < (n + kRun - 1) / kRun; ++r)
    runs[r] = horizontal_min(_mm256_loadu_ps(lanes + 8 * r));
}

// The second pass over the whole runs whose bit is set in `selected` (run r: bit r % 64 of word
// r / 64): the indices whose distance is within the limit, in increasing order, written from
// `out` on; returns the end. The runs are picked from the bits, not by a branch per run (which
// runs hold a candidate is random, and a mispredicted branch per run cost more than the runs'
// arithmetic), and the indices are written unchecked: `out` has room for every point.
template <int M>
__attribute__((target("avx2,fma"))) std::uint32_t* second_pass_avx2(const float* v, int tau,
                                                                    const std::uint64_t* selected,
                                                                    std::size_t words,
                                                                    const float* q, float limit,
                                                                    std::uint32_t* out) {
  __m256 qv[M];
  for (int d = 0; d < M; ++d) qv[d] = _mm256_set1_ps(q[d]);
  const __m256 lv = _mm256_set1_ps(limit);
  for (std::size_t w = 0; w < words; ++w) {
    for (std::uint64_t runs = selected[w]; runs != 0; runs &= runs - 1) {
      const std::size_t from = (64 * w + static_cast<std::size_t>(std::countr_zero(runs))) * kRun;
      std::uint64_t bits = 0;
      for (std::size_t r = 0; r < kRun; r += 8) {
        const __m256 le = _mm256_cmp_ps(block_avx2<M>(v, tau, from + r, qv), lv, _CMP_LE_OQ);
        bits |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm256_movemask_ps(le))) << r;
      }
      for (; bits != 0; bits &= bits - 1)
        *out++ =
            static_cast<std::uint32_t>(from + static_cast<std::size_t>(std::countr_zero(bits)));
    }
  }
  return out;
}

// selected[w], bit i: whether runs[64 w + i] <= limit, for the first `count` runs (a NaN minimum
// is not selected: no point of its run has a distance within the limit).
__attribute__((target("avx2"))) void select_runs_avx2(const float* runs, std::size_t count,
                                                      float limit, std::uint64_t* selected) {
  const __m256 lv = _mm256_set1_ps(limit);
  const std::size_t whole = count / 8 * 8;
  std::fill_n(selected, (count + 63) / 64, std::uint64_t{0});
  for (std::size_t r = 0; r < whole; r += 8) {
    const __m256 le = _mm256_cmp_ps(_mm256_loadu_ps(runs + r), lv, _CMP_LE_OQ);
    selected[r / 64] |= static_cast<std::uint64_t>(static_cast<unsigned>(_mm256_movemask_ps(le)))
                        << (r % 64);
  }
  for (std::size_t r = whole; r < count; ++r)
    selected[r / 64] |= static_cast<std::uint64_t>(runs[r] <= limit) << (r % 64);
}

// The l-th smallest of x[0, n) (n a multiple of 8; bit patterns of non-negative floats or
// +inf, which order as the values do) lies in [r, r + 2^stop) for the r returned. Two bits per
// step from the highest bit in which the smallest and the largest differ (the bits above are
// theirs): three counts at once, of the values below r + 1, 2 and 3 times 2^(bit - 1).
__attribute__((target("avx2"))) inline int sum_lanes(__m256i v) {
  __m128i s = _mm_add_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0x4e));
  s = _mm_add_epi32(s, _mm_shuffle_epi32(s, 0xb1));
  return _mm_cvtsi128_si32(s);
}

__attribute__((target("avx2"))) std::uint32_t select_bits_avx2(const float* x, std::size_t n, int l,
                                                               int stop, std::uint32_t r, int top) {
  int bit = top;
  for (; bit >= stop; bit -= 2) {
    const int low = bit - 1;
    const __m256i t1 = _mm256_set1_epi32(static_cast<int>(r | (1u << low)));
    const __m256i t2 = _mm256_set1_epi32(static_cast<int>(r | (2u << low)));
    const __m256i t3 = _mm256_set1_epi32(static_cast<int>(r | (3u << low)));
    __m256i c1 = _mm256_setzero_si256(), c2 = c1, c3 = c1;
    for (std::size_t j = 0; j < n; j += 8) {  // a compare gives -1 per lane below: subtract it
      const __m256i v = _mm256_castps_si256(_mm256_loadu_ps(x + j));
      c1 = _mm256_sub_epi32(c1, _mm256_cmpgt_epi32(t1, v));
      c2 = _mm256_sub_epi32(c2, _mm256_cmpgt_epi32(t2, v));
      c3 = _mm256_sub_epi32(c3, _mm256_cmpgt_epi32(t3, v));
    }
    const auto k =
        static_cast<std::uint32_t>((sum_lanes(c1) < l) + (sum_lanes(c2) < l) + (sum_lanes(c3) < l));
    r |= k << low;
  }
  return r;
}

// The same two passes 16 points at a time (AVX-512F): the same float32 distances, computed in
// the same order, so the same candidates, with half the instructions and loads per point
// (docs/PERFORMANCE.md, "AVX-512 kernels": 11-19 % off the step). The 16 lanes of a run fold into
// the 8 that the selection reads (store_folded_avx512, scan_kernels_common.hpp).
//
// The min is the masked form with every lane set, as are the fold's extracts: the plain ones
// start from an "undefined" vector that GCC 12 warns of as uninitialised. The min still returns
// its second operand, the run's minimum so far, when a distance is NaN.
template <int M>
__attribute__((target("avx512f"))) inline __m512 block_avx512(const float* v, int tau,
                                                              std::size_t r, const __m512* q) {
  __m512 diff = _mm512_sub_ps(q[0], _mm512_loadu_ps(v + r));
  __m512 s = _mm512_mul_ps(diff, diff);
  for (int d = 1; d < M; ++d) {
    diff = _mm512_sub_ps(q[d], _mm512_loadu_ps(v + r + static_cast<std::size_t>(d * tau)));
    s = _mm512_fmadd_ps(diff, diff, s);
  }
  return s;
}

// As lane_minima_avx2.
template <int M>
__attribute__((target("avx512f"))) void lane_minima_avx512(const float* v, int tau, std::size_t n,
                                                           const float* q, float* lanes,
                                                           float* runs) {
  __m512 qv[M];
  for (int d = 0; d < M; ++d) qv[d] = _mm512_set1_ps(q[d]);
  const std::size_t n16 = n / 16 * 16;
  for (std::size_t j = 0; j < n16; j += kRun) {
    __m512 low = _mm512_set1_ps(kInf);
    if (j + kRun <= n16) {
      for (std::size_t r = j; r < j + kRun; r += 16)
        low = _mm512_mask_min_ps(low, 0xffff, block_avx512<M>(v, tau, r, qv), low);
    } else {
      for (std::size_t r = j; r < n16; r += 16)
        low = _mm512_mask_min_ps(low, 0xffff, block_avx512<M>(v, tau, r, qv), low);
    }
    store_folded_avx512(low, lanes + 8 * (j / kRun));
  }
  if (n16 < n) {
    if (n16 % kRun == 0) std::fill_n(lanes + 8 * (n16 / kRun), 8, kInf);
    lane_minima_plain<M>(v, tau, n16, n, q, lanes);
  }
  const std::size_t count = (n + kRun - 1) / kRun;
  for (std::size_t r = 0; r < count; ++r) runs[r] = horizontal_min(_mm256_loadu_ps(lanes + 8 * r));
}

// As second_pass_avx2.
template <int M>
__attribute__((target("avx512f"))) std::uint32_t* second_pass_avx512(const float* v, int tau,
                                                                     const std::uint64_t* selected,
                                                                     std::size_t words,
                                                                     const float* q, float limit,
                                                                     std::uint32_t* out) {
  __m512 qv[M];
  for (int d = 0; d < M; ++d) qv[d] = _mm512_set1_ps(q[d]);
  const __m512 lv = _mm512_set1_ps(limit);
  for (std::size_t w = 0; w < words; ++w) {
    for (std::uint64_t runs = selected[w]; runs != 0; runs &= runs - 1) {
      const std::size_t from = (64 * w + static_cast<std::size_t>(std::countr_zero(runs))) * kRun;
      std::uint64_t bits = 0;
      for (std::size_t r = 0; r < kRun; r += 16) {
        const __mmask16 le =
            _mm512_cmp_ps_mask(block_avx512<M>(v, tau, from + r, qv), lv, _CMP_LE_OQ);
        bits |= static_cast<std::uint64_t>(le) << r;
      }
      for (; bits != 0; bits &= bits - 1)
        *out++ =
            static_cast<std::uint32_t>(from + static_cast<std::size_t>(std::countr_zero(bits)));
    }
  }
  return out;
}

// pattern_range() over the whole vectors of x[0, n): 8 unsigned minima and maxima a step (a
// scalar loop of two conditional moves per value took some 8 % of the step at m = 2 in a
// profile); returns the count of values done.
__attribute__((target("avx2"))) std::size_t pattern_range_avx2(const float* x, std::size_t n,
                                                               std::uint32_t& lo,
                                                               std::uint32_t& hi) {
  const std::size_t whole = n / 8 * 8;
  if (whole == 0) return 0;
  __m256i low = _mm256_castps_si256(_mm256_loadu_ps(x)), high = low;
  for (std::size_t j = 8; j < whole; j += 8) {
    const __m256i b = _mm256_castps_si256(_mm256_loadu_ps(x + j));
    low = _mm256_min_epu32(low, b);
    high = _mm256_max_epu32(high, b);
  }
  alignas(32) std::uint32_t ls[8], hs[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(ls), low);
  _mm256_store_si256(reinterpret_cast<__m256i*>(hs), high);
  for (int c = 0; c < 8; ++c) {
    lo = std::min(lo, ls[c]);
    hi = std::max(hi, hs[c]);
  }
  return whole;
}

__attribute__((target("avx2"))) void run_minima_avx2(const float* lanes, std::size_t count,
                                                     float* runs) {
  for (std::size_t r = 0; r < count; ++r) runs[r] = horizontal_min(_mm256_loadu_ps(lanes + 8 * r));
}

// The kernel in use. The AVX-512 kernel keeps the AVX2 run selection and G's selection (one
// value per run or per lane, not per point), so AVX2 here is "AVX2 or wider".
bool has_avx2_fma() {
  return ScanIndex::kernel() != ScanKernel::plain;
}
bool has_avx512() {
  return ScanIndex::kernel() >= ScanKernel::avx512;  // the float32 pass of avx512vnni too
}
#endif

}  // namespace

template <int M>
void minima(const float* v, int tau, std::size_t n, const float* q, float* lanes, float* runs) {
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx512()) return lane_minima_avx512<M>(v, tau, n, q, lanes, runs);
  if (has_avx2_fma()) return lane_minima_avx2<M>(v, tau, n, q, lanes, runs);
#endif
  const std::size_t count = (n + kRun - 1) / kRun;
  std::fill_n(lanes, 8 * count, kInf);
  lane_minima_plain<M>(v, tau, 0, n, q, lanes);
  for (std::size_t r = 0; r < count; ++r)
    runs[r] = *std::min_element(lanes + 8 * r, lanes + 8 * r + 8);
}

template <int M>
std::uint32_t* second_pass(const float* v, int tau, std::size_t n, const float* runs,
                           const float* q, float limit, std::uint64_t* selected,
                           std::uint32_t* out) {
  const std::size_t count = (n + kRun - 1) / kRun, whole = n / kRun;
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx2_fma()) {
    select_runs_avx2(runs, whole, limit, selected);
    out = has_avx512() ? second_pass_avx512<M>(v, tau, selected, (whole + 63) / 64, q, limit, out)
                       : second_pass_avx2<M>(v, tau, selected, (whole + 63) / 64, q, limit, out);
    if (whole < count && runs[whole] <= limit)  // the last, partial run
      out = run_candidates_plain<M>(v, tau, whole * kRun, n, q, limit, out);
    return out;
  }
#endif
  for (std::size_t r = 0; r < count; ++r) {
    if (runs[r] <= limit)
      out = run_candidates_plain<M>(v, tau, r * kRun, std::min(n, r * kRun + kRun), q, limit, out);
  }
  return out;
}

void run_minima(const float* lanes, std::size_t count, float* runs) {
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx2_fma()) {
    run_minima_avx2(lanes, count, runs);
    return;
  }
#endif
  for (std::size_t r = 0; r < count; ++r)
    runs[r] = *std::min_element(lanes + 8 * r, lanes + 8 * r + 8);
}

void select_runs(const float* runs, std::size_t count, float limit, std::uint64_t* selected) {
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx2_fma()) return select_runs_avx2(runs, count, limit, selected);
#endif
  std::fill_n(selected, (count + 63) / 64, std::uint64_t{0});
  for (std::size_t r = 0; r < count; ++r)
    selected[r / 64] |= static_cast<std::uint64_t>(runs[r] <= limit) << (r % 64);
}

void pattern_range(const float* x, std::size_t n, std::uint32_t& lo, std::uint32_t& hi) {
  lo = ~0u;
  hi = 0;
  std::size_t j = 0;
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx2_fma()) j = pattern_range_avx2(x, n, lo, hi);
#endif
  for (; j < n; ++j) {
    const auto b = std::bit_cast<std::uint32_t>(x[j]);
    lo = std::min(lo, b);
    hi = std::max(hi, b);
  }
}

std::uint32_t select_bits(const float* x, std::size_t n, int l, int stop, std::uint32_t lo,
                          std::uint32_t hi) {
  if (lo == hi) return lo >> stop << stop;
  const int top = 31 - std::countl_zero(lo ^ hi);  // the highest bit in which they differ
  std::uint32_t r = lo & ~((2u << top) - 1);       // the bits above it, common to all
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx2_fma()) return select_bits_avx2(x, n, l, stop, r, top);
#endif
  for (int bit = top; bit >= stop; --bit) {
    const std::uint32_t trial = r | (1u << bit);
    const auto below = std::count_if(
        x, x + n, [trial](float v) { return std::bit_cast<std::uint32_t>(v) < trial; });
    if (below < l) r = trial;
  }
  return r;
}

// The first pass exported (DRIFTFLOW_API) for the benchmarks: an explicit instantiation takes
// the file's hidden visibility, not that of its declaration.
#define DRIFTFLOW_SCAN_KERNELS(M)                                                             \
  template DRIFTFLOW_API void minima<M>(const float*, int, std::size_t, const float*, float*, \
                                        float*);                                              \
  template std::uint32_t* second_pass<M>(const float*, int, std::size_t, const float*,        \
                                         const float*, float, std::uint64_t*, std::uint32_t*);
DRIFTFLOW_SCAN_KERNELS(2)
DRIFTFLOW_SCAN_KERNELS(3)
DRIFTFLOW_SCAN_KERNELS(4)
DRIFTFLOW_SCAN_KERNELS(5)
#undef DRIFTFLOW_SCAN_KERNELS

}  // namespace driftflow::detail
