// The scan's integer pass (scan_kernels.hpp, "The integer pass"): exact squared distances on a
// grid of the values, with AVX-512 VNNI where the kernel is avx512vnni, else plain loops.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include <driftflow/export.h>

#include "scan_kernels.hpp"
#include "scan_kernels_common.hpp"

namespace driftflow::detail {

namespace {

// The integer pass's plain loops: a point's grid distance from the words (the low half of
// w[j + d tau] is coordinate d of P_j), exact in int32 (at most 2^30, ScanIndex::grid_max).
template <int M>
inline std::uint32_t distance_int(const std::int32_t* w, int tau, std::size_t j,
                                  const std::int32_t* q) {
  std::int32_t s = 0;
  for (int d = 0; d < M; ++d) {
    const auto word = static_cast<std::uint32_t>(w[j + static_cast<std::size_t>(d * tau)]);
    const std::int32_t diff = q[d] - static_cast<std::int16_t>(word & 0xffffu);
    s += diff * diff;
  }
  return static_cast<std::uint32_t>(s);
}

// x as a float32 no less than x (a round-up: above 2^24 not every integer is a float).
inline float float_up(std::uint32_t x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, kInf);
  return f;
}

// For the points j = max(from, skip) .. n - 1, into lanes begun (+inf) before.
template <int M>
void lane_minima_int_plain(const std::int32_t* w, int tau, std::size_t from, std::size_t n,
                           std::size_t skip, const std::int32_t* q, float* lanes) {
  for (std::size_t j = std::max(from, skip); j < n; ++j) {
    float& low = lanes[8 * (j / kRun) + j % 8];
    low = std::min(low, float_up(distance_int<M>(w, tau, j, q)));
  }
}

// Writes j - skip, for the points j >= skip.
template <int M>
std::uint32_t* run_candidates_int_plain(const std::int32_t* w, int tau, std::size_t from,
                                        std::size_t to, std::size_t skip, const std::int32_t* q,
                                        std::uint32_t limit, std::uint32_t* out) {
  for (std::size_t j = std::max(from, skip); j < to; ++j) {
    if (distance_int<M>(w, tau, j, q) <= limit) *out++ = static_cast<std::uint32_t>(j - skip);
  }
  return out;
}

#ifdef DRIFTFLOW_SCAN_X86
// The integer pass with AVX-512 VNNI (scan_kernels.hpp): per 16 points, |Y|^2 + |Q|^2 and one
// multiply-add (vpdpwssd) per pair of coordinates, with the query's pairs as (-2 Q_2p,
// -2 Q_2p+1): |Y|^2 - 2 Q.Y + |Q|^2 = |Q - Y|^2, exact. At m = 5 that is 3 multiply-adds and an
// add where the float32 kernel has 5 differences and 5 (multiply-)adds (docs/PERFORMANCE.md, "The
// integer pass").
template <int M>
struct IntQuery {
  static constexpr int kPairs = (M + 1) / 2;
  __m512i pair[kPairs];       // the query's pair p as (-2 Q_2p, -2 Q_2p+1), in every lane
  __m512i shift[kPairs];      // the permute's indices: lane e takes word e + offset % 16
  std::size_t block[kPairs];  // offset / 16: the aligned vector the pair's words start in
  bool whole[kPairs];         // offset % 16 == 0: that vector itself
  __m512i norm;
};

template <int M>
__attribute__((target("avx512f"))) IntQuery<M> int_query(const std::int32_t* q, int tau) {
  IntQuery<M> iq;
  std::int32_t norm = 0;
  for (int d = 0; d < M; ++d) norm += q[d] * q[d];
  const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  for (int p = 0; p < IntQuery<M>::kPairs; ++p) {
    const auto low = static_cast<std::uint16_t>(-2 * q[2 * p]);
    const auto high = static_cast<std::uint16_t>(2 * p + 1 < M ? -2 * q[2 * p + 1] : 0);
    iq.pair[p] = _mm512_set1_epi32(static_cast<std::int32_t>(
        static_cast<std::uint32_t>(low) | (static_cast<std::uint32_t>(high) << 16)));
    const int offset = 2 * p * tau;  // pair p of point j is word j + offset
    iq.shift[p] = _mm512_add_epi32(lane, _mm512_set1_epi32(offset % 16));
    iq.block[p] = static_cast<std::size_t>(offset / 16);
    iq.whole[p] = offset % 16 == 0;
  }
  iq.norm = _mm512_set1_epi32(norm);
  return iq;
}

// The distances of the 16 points from r (a multiple of 16, as w and s are of 64 bytes). Pair p
// of the 16 points is the 16 words from r + 2p tau: taken by a permute from the two aligned
// vectors they lie in, not by a load off a multiple of 16 words, which crosses a cache line and
// costs two (BM_FirstPass: 0.34 against 0.44 us at m = 5). Near: every pair within the vectors
// at r and r + 16 (2 (pairs - 1) tau < 16, as at m = 5, tau <= 3), which are loaded once.
template <int M, bool Near>
__attribute__((target("avx512f,avx512vnni"))) inline __m512i block_int(const std::int32_t* w,
                                                                       const std::int32_t* s,
                                                                       std::size_t r,
                                                                       const IntQuery<M>& iq) {
  __m512i acc = _mm512_add_epi32(_mm512_load_si512(s + r), iq.norm);
  if constexpr (Near) {
    const __m512i a = _mm512_load_si512(w + r);
    acc = _mm512_dpwssd_epi32(acc, a, iq.pair[0]);
    if constexpr (IntQuery<M>::kPairs > 1) {
      const __m512i b = _mm512_load_si512(w + r + 16);
      for (int p = 1; p < IntQuery<M>::kPairs; ++p)
        acc = _mm512_dpwssd_epi32(acc, _mm512_permutex2var_epi32(a, iq.shift[p], b), iq.pair[p]);
    }
  } else {
    for (int p = 0; p < IntQuery<M>::kPairs; ++p) {
      const std::int32_t* at = w + r + 16 * iq.block[p];
      const __m512i a = _mm512_load_si512(at);
      const __m512i words =
          iq.whole[p] ? a : _mm512_permutex2var_epi32(a, iq.shift[p], _mm512_load_si512(at + 16));
      acc = _mm512_dpwssd_epi32(acc, words, iq.pair[p]);
    }
  }
  return acc;
}

// As lane_minima_avx512, on the integer distances: each run's 16 minima become float32 rounded
// up (+inf for none) and fold into 8 lanes as there. The first vector's points below skip are
// passed over.
template <int M, bool Near>
__attribute__((target("avx512f,avx512vnni,avx2"))) void lane_minima_int_avx512(
    const std::int32_t* w, const std::int32_t* s, int tau, std::size_t n, std::size_t skip,
    const std::int32_t* q, float* lanes, float* runs) {
  const IntQuery<M> iq = int_query<M>(q, tau);
  const std::size_t n16 = n / 16 * 16;
  const __m512i none = _mm512_set1_epi32(0x7fffffff);  // above every distance (2^30 at most)
  for (std::size_t j = 0; j < n16; j += kRun) {
    __m512i low = none;
    std::size_t r = j;
    if (j == 0) {  // masked: see lane_minima_avx512
      low = _mm512_mask_min_epu32(low, static_cast<__mmask16>(0xffffu << skip),
                                  block_int<M, Near>(w, s, 0, iq), low);
      r = 16;
    }
    if (j != 0 && j + kRun <= n16) {  // a whole run: a fixed count, unrolled
      for (; r < j + kRun; r += 16)
        low = _mm512_mask_min_epu32(low, 0xffff, block_int<M, Near>(w, s, r, iq), low);
    } else {
      for (; r < std::min(j + kRun, n16); r += 16)
        low = _mm512_mask_min_epu32(low, 0xffff, block_int<M, Near>(w, s, r, iq), low);
    }
    const __m512 up = _mm512_mask_blend_ps(
        _mm512_cmpeq_epi32_mask(low, none),
        _mm512_mask_cvt_roundepu32_ps(_mm512_setzero_ps(), 0xffff, low,
                                      _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC),
        _mm512_set1_ps(kInf));
    store_folded_avx512(up, lanes + 8 * (j / kRun));
  }
  if (n16 < n) {
    if (n16 % kRun == 0) std::fill_n(lanes + 8 * (n16 / kRun), 8, kInf);
    lane_minima_int_plain<M>(w, tau, n16, n, skip, q, lanes);
  }
  run_minima(lanes, (n + kRun - 1) / kRun, runs);
}

// As second_pass_avx512, on the integer distances, passing over the first skip points.
template <int M, bool Near>
__attribute__((target("avx512f,avx512vnni"))) std::uint32_t* second_pass_int_avx512(
    const std::int32_t* w, const std::int32_t* s, int tau, std::size_t skip,
    const std::uint64_t* selected, std::size_t words, const std::int32_t* q, std::uint32_t limit,
    std::uint32_t* out) {
  const IntQuery<M> iq = int_query<M>(q, tau);
  const __m512i lv = _mm512_set1_epi32(static_cast<std::int32_t>(limit));
  for (std::size_t k = 0; k < words; ++k) {
    for (std::uint64_t runs = selected[k]; runs != 0; runs &= runs - 1) {
      const std::size_t from = (64 * k + static_cast<std::size_t>(std::countr_zero(runs))) * kRun;
      std::uint64_t bits = 0;
      for (std::size_t r = 0; r < kRun; r += 16) {
        // (a variable: clang's compare is a macro, which the template's comma would split)
        const __m512i d2 = block_int<M, Near>(w, s, from + r, iq);
        const __mmask16 le = _mm512_cmple_epu32_mask(d2, lv);
        bits |= static_cast<std::uint64_t>(le) << r;
      }
      if (from == 0) bits &= ~std::uint64_t{0} << skip;
      for (; bits != 0; bits &= bits - 1) {
        const std::size_t j = from + static_cast<std::size_t>(std::countr_zero(bits));
        *out++ = static_cast<std::uint32_t>(j - skip);
      }
    }
  }
  return out;
}

#endif

}  // namespace

#ifdef DRIFTFLOW_SCAN_X86
namespace {
// Every pair of a point's words within the 16 words from its vector's start (block_int's Near).
template <int M>
bool near_pairs(int tau) {
  return 2 * ((M + 1) / 2 - 1) * tau < 16;
}
}  // namespace
#endif

bool integer_kernel() {
#ifdef DRIFTFLOW_SCAN_X86
  return ScanIndex::kernel() == ScanKernel::avx512vnni;
#else
  return false;
#endif
}

template <int M>
void minima_int(const std::int32_t* w, const std::int32_t* s, int tau, std::size_t n,
                std::size_t skip, const std::int32_t* q, float* lanes, float* runs) {
#ifdef DRIFTFLOW_SCAN_X86
  if (integer_kernel()) {
    if (near_pairs<M>(tau))
      return lane_minima_int_avx512<M, true>(w, s, tau, n, skip, q, lanes, runs);
    return lane_minima_int_avx512<M, false>(w, s, tau, n, skip, q, lanes, runs);
  }
#endif
  (void)s;
  const std::size_t count = (n + kRun - 1) / kRun;
  std::fill_n(lanes, 8 * count, kInf);
  lane_minima_int_plain<M>(w, tau, 0, n, skip, q, lanes);
  run_minima(lanes, count, runs);
}

template <int M>
std::uint32_t* second_pass_int(const std::int32_t* w, const std::int32_t* s, int tau, std::size_t n,
                               std::size_t skip, const float* runs, const std::int32_t* q,
                               std::uint32_t limit, std::uint64_t* selected, std::uint32_t* out) {
  // A run is taken when its minimum, rounded up, is within the limit rounded up: every run
  // whose integer minimum is within the limit, and perhaps a few more, whose points the
  // integer compare then leaves out.
  const float within = float_up(limit);
  const std::size_t count = (n + kRun - 1) / kRun, whole = n / kRun;
#ifdef DRIFTFLOW_SCAN_X86
  if (integer_kernel()) {
    select_runs(runs, whole, within, selected);
    const std::size_t words = (whole + 63) / 64;
    out = near_pairs<M>(tau)
              ? second_pass_int_avx512<M, true>(w, s, tau, skip, selected, words, q, limit, out)
              : second_pass_int_avx512<M, false>(w, s, tau, skip, selected, words, q, limit, out);
    if (whole < count && runs[whole] <= within)  // the last, partial run
      out = run_candidates_int_plain<M>(w, tau, whole * kRun, n, skip, q, limit, out);
    return out;
  }
#endif
  (void)s;
  (void)selected;
  for (std::size_t r = 0; r < count; ++r) {
    if (runs[r] <= within) {
      out = run_candidates_int_plain<M>(w, tau, r * kRun, std::min(n, r * kRun + kRun), skip, q,
                                        limit, out);
    }
  }
  return out;
}

// The first pass exported (DRIFTFLOW_API) for the benchmarks: an explicit instantiation takes
// the file's hidden visibility, not that of its declaration.
#define DRIFTFLOW_SCAN_KERNELS_INT(M)                                                              \
  template DRIFTFLOW_API void minima_int<M>(const std::int32_t*, const std::int32_t*, int,         \
                                            std::size_t, std::size_t, const std::int32_t*, float*, \
                                            float*);                                               \
  template std::uint32_t* second_pass_int<M>(                                                      \
      const std::int32_t*, const std::int32_t*, int, std::size_t, std::size_t, const float*,       \
      const std::int32_t*, std::uint32_t, std::uint64_t*, std::uint32_t*);
DRIFTFLOW_SCAN_KERNELS_INT(2)
DRIFTFLOW_SCAN_KERNELS_INT(3)
DRIFTFLOW_SCAN_KERNELS_INT(4)
DRIFTFLOW_SCAN_KERNELS_INT(5)
#undef DRIFTFLOW_SCAN_KERNELS_INT

}  // namespace driftflow::detail
