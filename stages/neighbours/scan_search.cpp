#include "scan_search.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>
#include <string_view>
#include <type_traits>

#include "driftflow/error.hpp"
#include "scan_kernels.hpp"

namespace driftflow::detail {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// A query or a first bound beyond this falls back to the float64 scan: below it no float32
// difference, square or sum of a possible neighbour can overflow (docs/PERFORMANCE.md).
constexpr double kMaxQuery = 1e30;
// Words past the values held: the integer pass's permute reads the 16 words after a point's.
constexpr std::size_t kWordPad = 32;

// f(std::integral_constant<int, m>{}) for the dimension m (2..5): a kernel's M from the index's.
template <class F>
std::size_t for_dimension(int m, F f) {
  switch (m) {
    case 2:
      return f(std::integral_constant<int, 2>{});
    case 3:
      return f(std::integral_constant<int, 3>{});
    case 4:
      return f(std::integral_constant<int, 4>{});
    default:
      return f(std::integral_constant<int, 5>{});
  }
}

// The widest kernel this CPU runs (the CPU's flags, and the OS's saving of the wider registers,
// which GCC's check includes), capped by DRIFTFLOW_SIMD.
ScanKernel choose_kernel() {
  ScanKernel best = ScanKernel::plain;
#ifdef DRIFTFLOW_SCAN_X86
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    best = __builtin_cpu_supports("avx512f") ? ScanKernel::avx512 : ScanKernel::avx2;
    if (best == ScanKernel::avx512 && __builtin_cpu_supports("avx512vnni"))
      best = ScanKernel::avx512vnni;
  }
#endif
  const char* cap = std::getenv("DRIFTFLOW_SIMD");
  if (cap == nullptr || *cap == '\0') return best;
  const std::string_view want(cap);
  for (const ScanKernel k :
       {ScanKernel::plain, ScanKernel::avx2, ScanKernel::avx512, ScanKernel::avx512vnni}) {
    if (want == ScanIndex::kernel_name(k)) return std::min(best, k);
  }
  throw ArgumentError(
      "DRIFTFLOW_SIMD is '" + std::string(want) +
      "': expected avx512vnni, avx512, avx2 or none (the widest vector kernels the scan "
      "may use; unset, the widest this CPU has)");
}

}  // namespace

ScanKernel ScanIndex::kernel() {
  // Chosen once per process: every lane then computes the same float32 distances (they do in
  // any case; only the speed differs), and the environment is read once.
  static const ScanKernel chosen = choose_kernel();
  return chosen;
}

const char* ScanIndex::kernel_name(ScanKernel k) {
  switch (k) {
    case ScanKernel::avx512vnni:
      return "avx512vnni";
    case ScanKernel::avx512:
      return "avx512";
    case ScanKernel::avx2:
      return "avx2";
    default:
      return "none";
  }
}

bool ScanIndex::vectorised() {
  return kernel() != ScanKernel::plain;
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
  integer_ = integer_kernel() && m <= 5;
  grid_max_ = grid_max(m);
  scale_ = grid_max_ / kGridRange;
  off_grid_end_ = 0;
  words_.assign(integer_ ? values_.size() + kWordPad : 0, 0);
  norms_.assign(words_.size(), 0);
}

std::int32_t ScanIndex::grid_max(int m) {
  // Every grid distance sum (Q - Y)^2 <= m (2 grid_max)^2 <= 2^30 (and each partial sum of the
  // kernels' |Y|^2 + |Q|^2 - 2 Q.Y within +-2^30): int32 holds them all, and they stay below
  // the "none" of an empty lane, 0x7fffffff. So that -2 Q_d fits int16 as well: at most 11,585.
  return static_cast<std::int32_t>(std::floor(std::sqrt(0x1p30 / (4.0 * m))));
}

// The value y, the index's value number `at` (from base_), on the grid: its pair word and, once
// it completes one, a point's norm. A value off the grid (beyond kGridRange, or not a number)
// holds 0 there and keeps the integer pass off every query whose values reach back to it.
bool ScanIndex::on_grid(double y, std::int32_t& g) const {
  const double t = y * scale_;
  if (!(std::fabs(t) <= grid_max_)) return false;  // also NaN
  g = static_cast<std::int32_t>(std::lround(t));   // half away from 0, whatever the mode
  return true;
}

void ScanIndex::push_grid(double y, std::size_t at) {
  std::int32_t g = 0;
  if (!on_grid(y, g)) off_grid_end_ = end_ + 1;
  const auto half = static_cast<std::uint32_t>(static_cast<std::uint16_t>(g));
  words_[at] = static_cast<std::int32_t>(half);  // its high half comes tau values later
  const auto tau = static_cast<std::size_t>(tau_), span = static_cast<std::size_t>(span_);
  if (at >= tau) {
    const auto low = static_cast<std::uint32_t>(words_[at - tau]) & 0xffffu;
    words_[at - tau] = static_cast<std::int32_t>(low | (half << 16));
  }
  if (at >= span) {
    std::int32_t norm = 0;
    for (std::size_t k = at - span; k <= at; k += tau) {
      const auto c = static_cast<std::int16_t>(
          static_cast<std::uint16_t>(static_cast<std::uint32_t>(words_[k]) & 0xffffu));
      norm += c * c;
    }
    norms_[at - span] = norm;
  }
}

void ScanIndex::push(double y) {
  if (end_ - base_ == values_.size()) {
    if (values_.size() < 2 * keep_) {
      values_.resize(std::min(2 * values_.size(), 2 * keep_));
      if (integer_) {  // exactly as many: a resize alone may double the capacity
        words_.reserve(values_.size() + kWordPad);
        norms_.reserve(values_.size() + kWordPad);
        words_.resize(values_.size() + kWordPad);
        norms_.resize(values_.size() + kWordPad);
      }
    } else {
      compact();
    }
  }
  values_[end_ - base_] = static_cast<float>(y);
  if (integer_) push_grid(y, end_ - base_);
  ++end_;
}

void ScanIndex::compact() {
  const std::size_t held = end_ - base_;
  const std::size_t drop = held - std::min(held, keep_);
  std::memmove(values_.data(), values_.data() + drop, (held - drop) * sizeof(float));
  if (integer_) {
    std::memmove(words_.data(), words_.data() + drop, (held - drop) * sizeof(std::int32_t));
    std::memmove(norms_.data(), norms_.data() + drop, (held - drop) * sizeof(std::int32_t));
  }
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

std::uint32_t ScanIndex::limit_int(std::uint32_t g, double scale, int m) {
  // Notation: s the scale (grid steps per unit), q, y the float64 coordinates of the query and
  // a point, Q, Y their grid values: Q_d = lround(fl(s q_d)), within h = 1/2 + 1e-9 of s q_d
  // (the rounding to an integer, and fl's of a product below 2^14, at most 2^-39, in any rounding
  // mode); D = sum (Q - Y)^2, the kernels' exact integer; x = sum (q - y)^2 exactly; d the
  // float64 value of distance2(), within gamma = 3m 2^-53 (1 + small) of x.
  //  (1) Each coordinate of (Q - Y) - s (q - y) is within 2h, so by the triangle inequality
  //      |sqrt(D) - s sqrt(x)| <= 2h sqrt(m) = e: the grid's one error, in the square-root
  //      domain, whatever the magnitudes (no rounding in D itself).
  //  (2) A point with D <= g has s sqrt(x) <= sqrt(g) + e, so x <= ((sqrt(g) + e) / s)^2, and d
  //      <= that (1 + gamma): U. The l points of smallest D all have d <= U, so every point
  //      among the l nearest has d <= U, x <= U / (1 - gamma), and by (1) sqrt(D) <= s sqrt(x)
  //      + e: the limit, rounded up.
  constexpr double u64 = 0x1p-53, margin = 1.01;
  const double md = m;
  const double e = 2 * (0.5 + 1e-9) * std::sqrt(md);
  const double gamma = 3 * md * u64 * margin;
  auto square = [](double a) { return a * a; };
  const double x_up = square((std::sqrt(static_cast<double>(g)) + e) / scale);
  const double x_back = x_up * (1 + gamma) / (1 - gamma);
  const double f = square(scale * std::sqrt(x_back) + e) * (1 + 1e-9) + 1;
  return f >= 0x7ffffffe ? 0x7ffffffeu : static_cast<std::uint32_t>(f);
}

void ScanIndex::size_buffers(std::size_t runs, std::size_t n) {
  // Room for 8 more lanes and runs: kth_smallest pads to whole vectors in place.
  if (lanes_.size() < 8 * runs + 8) lanes_.resize(8 * runs + 8);
  if (runs_.size() < runs + 8) runs_.resize(runs + 8);
  if (out_.size() < n) out_.resize(n);
  if (selected_.size() < (runs + 63) / 64) selected_.resize((runs + 63) / 64);
}

float ScanIndex::first_bound(std::size_t runs, int l) {
  // G, a value no less than t (the l-th smallest first-pass distance): the l-th smallest of
  // minima of disjoint sets of points (l points lie no farther). The runs' minima when there
  // are many runs for l (the l nearest then mostly lie in different runs, and G is t or near
  // it), else the lanes' (8 per run), so that a small library still gets a tight G.
  return runs >= 4 * static_cast<std::size_t>(l) ? kth_smallest(runs_.data(), runs, l)
                                                 : kth_smallest(lanes_.data(), 8 * runs, l);
}

template <int M>
std::size_t ScanIndex::collect_int(const std::int32_t* q, std::uint64_t lo, std::size_t n, int l) {
  // From the multiple of 16 words at or below the first point, so that the kernels' loads are
  // aligned (the arrays are): a 64-byte load off that crosses a cache line and costs two.
  const std::size_t first = lo - base_, skip = first % 16;
  const std::int32_t* w = words_.data() + (first - skip);
  const std::int32_t* s = norms_.data() + (first - skip);
  const std::size_t points = n + skip, runs = (points + kRun - 1) / kRun;
  size_buffers(runs, n);
  minima_int<M>(w, s, tau_, points, skip, q, lanes_.data(), runs_.data());
  // G on the minima rounded up to float32: no less than the l-th smallest integer distance.
  const float g = first_bound(runs, l);
  if (!(g <= 0x1p30f)) {  // fewer than l points: every point is a candidate
    std::iota(out_.begin(), out_.begin() + static_cast<std::ptrdiff_t>(n), std::uint32_t{0});
    return n;
  }
  const std::uint32_t lim = limit_int(static_cast<std::uint32_t>(std::ceil(g)), scale_, M);
  return static_cast<std::size_t>(second_pass_int<M>(w, s, tau_, points, skip, runs_.data(), q, lim,
                                                     selected_.data(), out_.data()) -
                                  out_.data());
}

template <int M>
std::size_t ScanIndex::collect(const float* q32, double qq, std::uint64_t lo, std::size_t n,
                               int l) {
  const float* v = values_.data() + (lo - base_);
  const std::size_t runs = (n + kRun - 1) / kRun;
  size_buffers(runs, n);
  minima<M>(v, tau_, n, q32, lanes_.data(), runs_.data());
  const float g = first_bound(runs, l);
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
  // The integer pass when every value the query reaches, its own too, is on the grid.
  std::int32_t qg[5] = {};
  bool integer = integer_ && off_grid_end_ <= lo;
  for (int d = 0; d < m_ && integer; ++d) integer = on_grid(q[d], qg[d]);
  const std::size_t count =
      integer ? for_dimension(m_, [&](auto M) { return collect_int<M()>(qg, lo, n, l); })
              : for_dimension(m_, [&](auto M) { return collect<M()>(q32, qq, lo, n, l); });
  out = {out_.data(), count};
  return true;
}

}  // namespace driftflow::detail
