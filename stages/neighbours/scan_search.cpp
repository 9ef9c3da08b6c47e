#include "scan_search.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define DRIFTFLOW_SCAN_X86 1
#endif

namespace driftflow::detail {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr std::size_t kRun = ScanIndex::kRun;
// A query or a first bound beyond this falls back to the float64 scan: below it no float32
// difference, square or sum of a possible neighbour can overflow (docs/PERFORMANCE.md).
constexpr double kMaxQuery = 1e30;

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

bool has_avx2_fma() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return yes;
}
#endif

// The lane minima (8 per run) and each run's minimum.
template <int M>
void minima(const float* v, int tau, std::size_t n, const float* q, float* lanes, float* runs) {
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx2_fma()) return lane_minima_avx2<M>(v, tau, n, q, lanes, runs);
#endif
  const std::size_t count = (n + kRun - 1) / kRun;
  std::fill_n(lanes, 8 * count, kInf);
  lane_minima_plain<M>(v, tau, 0, n, q, lanes);
  for (std::size_t r = 0; r < count; ++r)
    runs[r] = *std::min_element(lanes + 8 * r, lanes + 8 * r + 8);
}

// The second pass: every point of the runs whose minimum is within the limit, in increasing
// order, from `out` on; returns the end. `selected` has room for a bit per run.
template <int M>
std::uint32_t* second_pass(const float* v, int tau, std::size_t n, const float* runs,
                           const float* q, float limit, std::uint64_t* selected,
                           std::uint32_t* out) {
  const std::size_t count = (n + kRun - 1) / kRun, whole = n / kRun;
#ifdef DRIFTFLOW_SCAN_X86
  if (has_avx2_fma()) {
    select_runs_avx2(runs, whole, limit, selected);
    out = second_pass_avx2<M>(v, tau, selected, (whole + 63) / 64, q, limit, out);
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

// The smallest and largest bit patterns of x[0, n).
void pattern_range(const float* x, std::size_t n, std::uint32_t& lo, std::uint32_t& hi) {
  lo = ~0u;
  hi = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const auto b = std::bit_cast<std::uint32_t>(x[j]);
    lo = std::min(lo, b);
    hi = std::max(hi, b);
  }
}

// As select_bits_avx2, for any CPU: x[0, n) padded to whole vectors of 8 (the caller pads).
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

}  // namespace

bool ScanIndex::vectorised() {
#ifdef DRIFTFLOW_SCAN_X86
  return has_avx2_fma();
#else
  return false;
#endif
}

void ScanIndex::reset(int m, int tau, std::size_t keep) {
  m_ = m;
  tau_ = tau;
  span_ = (m - 1) * tau;
  keep_ = keep + static_cast<std::size_t>(span_) + 1;
  // Up to twice what is kept, so that a compaction (one copy of keep_ values) comes every
  // keep_ values pushed; grown as values arrive, so a large n_max costs memory only once that
  // many values are stored (as the model's own store).
  values_.assign(std::min<std::size_t>(2 * keep_, 4096), 0.0f);
  base_ = end_ = 0;
}

void ScanIndex::push(double y) {
  if (end_ - base_ == values_.size()) {
    if (values_.size() < 2 * keep_) {
      values_.resize(std::min(2 * values_.size(), 2 * keep_));
    } else {
      compact();
    }
  }
  values_[end_ - base_] = static_cast<float>(y);
  ++end_;
}

void ScanIndex::compact() {
  const std::size_t held = end_ - base_;
  const std::size_t drop = held - std::min(held, keep_);
  std::memmove(values_.data(), values_.data() + drop, (held - drop) * sizeof(float));
  base_ += drop;
}

float ScanIndex::kth_smallest(float* x, std::size_t count, int l) {
  // Any value no less than the l-th smallest serves; the nearer, the fewer candidates. On the
  // bit patterns, to the exponent and 5 bits of the fraction: the l-th smallest then lies in
  // [r, r + 2^18), within 3 % of r. A few counts with no branch on the data (nth_element
  // here took a third of the search; one bit per count, twice the time of two).
  constexpr int kStop = 17;  // two bits per step end on an odd bit: bits 18 and 17 last
  if (count < static_cast<std::size_t>(l)) return kInf;  // no l-th value: no bound
  std::uint32_t lo, hi;
  pattern_range(x, count, lo, hi);
  // Padding with the largest value changes no count that decides a bit: below it, the copies
  // are not counted; above it, all `count` >= l values are.
  const std::size_t padded = (count + 7) / 8 * 8;
  std::fill(x + count, x + padded, std::bit_cast<float>(hi));
  const std::uint32_t up = select_bits(x, padded, l, kStop, lo, hi) + (1u << kStop);
  // Fewer than l finite values: +inf.
  return up >= std::bit_cast<std::uint32_t>(kInf) ? kInf : std::bit_cast<float>(up);
}

double ScanIndex::limit(double g, double qq, int m) {
  // Notation: q, y the float64 coordinates of the query and a point, Q, Y their float32
  // roundings (|Q - q| <= u|q|, u = 2^-24), A = |Q_d|, C = |Y_d|; X = sum (Q - Y)^2 exactly, x =
  // sum (q - y)^2 exactly, f the kernels' float32 value, d the float64 value of distance2().
  //  (1) f is m differences, each rounded, squared and summed (a multiply-add, or a product and
  //      a sum): at most 3m roundings, all on non-negative terms after the differences, so
  //      |f - X| <= K X with K = gamma_3m (1 + small), gamma_k = ku / (1 - ku).
  //  (2) |x - X|: sqrt(x) and sqrt(X) differ by at most the norm of the roundings of the
  //      coordinates, u / (1 - u) sqrt(S) with S = sum (A + C)^2 <= 8 qq + 2X (A + C <= 2A +
  //      |Q - Y|). This is where the magnitudes enter: float32 holds a value to 7 digits.
  //  (3) d is x with 3m roundings in float64: within 3m 2^-53 (1 + small) of x.
  // A point with f <= g then has X <= g / (1 - K) by (1), x by (2), d by (3): U. The l points of
  // smallest f all have d <= U, so every point among the l nearest has d <= U, and running the
  // steps back, (3), (2), (1), gives the f such a point can have at most. Subnormal results add
  // at most 2^-149 per operation: the last term, far above it.
  constexpr double u = 0x1p-24, u64 = 0x1p-53, margin = 1.01;
  const double md = m;
  const double k = 3 * md * u / (1 - 3 * md * u) * margin;
  const double e = u / (1 - u) * margin;
  const double x_g = g / (1 - k);
  auto square = [](double a) { return a * a; };
  const double x_up = square(std::sqrt(x_g) + e * std::sqrt(8 * qq + 2 * x_g));
  const double d_up = x_up * (1 + 3 * md * u64 * margin);
  const double x_back = d_up * (1 + 3 * md * u64 * margin);
  // sqrt(X) <= sqrt(x) + e sqrt(8 qq + 2X) <= sqrt(x) + e (sqrt(8 qq) + sqrt(2) sqrt(X))
  const double x_f = square((std::sqrt(x_back) + e * std::sqrt(8 * qq)) / (1 - e * std::sqrt(2.0)));
  return x_f * (1 + k) * (1 + 1e-9) + 1e-37;
}

template <int M>
std::size_t ScanIndex::collect(const float* q32, double qq, std::uint64_t lo, std::size_t n,
                               int l) {
  const float* v = values_.data() + (lo - base_);
  const std::size_t runs = (n + kRun - 1) / kRun;
  // Room for 8 more: kth_smallest pads to whole vectors in place.
  if (lanes_.size() < 8 * runs + 8) lanes_.resize(8 * runs + 8);
  if (runs_.size() < runs + 8) runs_.resize(runs + 8);
  if (out_.size() < n) out_.resize(n);
  minima<M>(v, tau_, n, q32, lanes_.data(), runs_.data());
  // G, a value no less than t (the l-th smallest float32 distance): the l-th smallest of
  // minima of disjoint sets of points (l points lie no farther). The runs' minima when there
  // are many runs for l (the l nearest then mostly lie in different runs, and G is t or near
  // it), else the lanes' (8 per run), so that a small library still gets a tight G.
  float g;
  if (runs >= 4 * static_cast<std::size_t>(l)) {
    g = kth_smallest(runs_.data(), runs, l);
  } else {
    g = kth_smallest(lanes_.data(), 8 * runs, l);
  }
  // A bound beyond the covered range (fewer than l finite distances, or huge ones): every
  // point is a candidate, NaN ones included: their float64 distances decide.
  if (!(static_cast<double>(g) <= kMaxQuery)) {
    std::iota(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(n), std::uint32_t{0});
    return n;
  }
  // A float32 distance f is within the float64 bound exactly when f <= the bound rounded up to
  // float32 (f is a float itself).
  const double bound = limit(static_cast<double>(g), qq, M);
  float lim = static_cast<float>(bound);
  if (static_cast<double>(lim) < bound) lim = std::nextafter(lim, kInf);
  if (selected_.size() < (runs + 63) / 64) selected_.resize((runs + 63) / 64);
  return static_cast<std::size_t>(
      second_pass<M>(v, tau_, n, runs_.data(), q32, lim, selected_.data(), out_.data()) -
      out_.data());
}

bool ScanIndex::candidates(const double* q, std::uint64_t lo, std::size_t n, int l,
                           std::span<const std::uint32_t>& out) {
  float q32[5] = {};
  double qq = 0;  // exact: a product of floats fits a double, and the few sums round far below
  for (int d = 0; d < m_; ++d) {
    q32[d] = static_cast<float>(q[d]);
    qq += static_cast<double>(q32[d]) * static_cast<double>(q32[d]);
  }
  if (!(qq <= kMaxQuery)) return false;  // also NaN
  std::size_t count = 0;
  switch (m_) {
    case 2:
      count = collect<2>(q32, qq, lo, n, l);
      break;
    case 3:
      count = collect<3>(q32, qq, lo, n, l);
      break;
    case 4:
      count = collect<4>(q32, qq, lo, n, l);
      break;
    default:
      count = collect<5>(q32, qq, lo, n, l);
      break;
  }
  out = {out_.data(), count};
  return true;
}

}  // namespace driftflow::detail
