// The streaming Allan, modified Allan and Hadamard variances (include/driftflow/allan.hpp).
//
// The phase is kept in units of the rate times tau0 (tau0 cancels from every formula) with the
// mean of the first block of rates subtracted: a constant rate adds a linear phase, whose
// second and third differences are zero, so the variances are unchanged and the phase stays
// small. The phase x and its running sum X (for the modified variance, whose inner sum of
// second differences is the third difference of X: sum_{i=j}^{j+m-1} (x_{i+2m} - 2 x_{i+m} +
// x_i) = X_{j+3m} - 3 X_{j+2m} + 3 X_{j+m} - X_j with X_j = sum_{i<j} x_i) are double-double
// pairs (hi + lo), so a difference of two values far into an hours-long log loses nothing to
// their size: each difference is taken on the hi parts and the lo parts apart and then added.
// Both live in a ring of a power of two values, long enough for the 3 m_max + 1 values the
// largest cluster size reads back and one block of new ones; each block is processed per
// cluster size in runs that do not cross the ring's end, so the loops are plain and vectorise.
#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

#include <driftflow/allan.hpp>
#include <driftflow/error.hpp>

#include "engine/table.hpp"

namespace driftflow {

namespace {
constexpr std::size_t kBlock = 4096;
}  // namespace

// Named, not anonymous: AllanAnalysis::State, a class with external linkage, holds a Level
// (g++ warns about a member whose type has internal linkage when this file is built within a
// unity source, scripts/build.sh).
namespace allan_detail {

// A sum of many positive terms with the rounding error carried (Neumaier).
struct CompensatedSum {
  double sum = 0, c = 0;
  void add(double v) {
    const double t = sum + v;
    c += std::abs(sum) >= std::abs(v) ? (sum - t) + v : (v - t) + sum;
    sum = t;
  }
  double value() const { return sum + c; }
};

struct Level {
  std::uint64_t m = 1;
  CompensatedSum avar, hvar, mvar;  // sums of squared differences, in phase units
};

}  // namespace allan_detail

using allan_detail::CompensatedSum;
using allan_detail::Level;

struct AllanAnalysis::State {
  AllanOptions o;
  std::uint64_t m_max = 0;
  std::vector<Level> levels;
  // The rings: phase x and its running sum X, each as hi and lo parts; phase index g is at
  // g & mask. x_0 = X_0 = 0 is stored first.
  std::vector<double> xh, xl, sh, sl;
  std::uint64_t mask = 0;
  std::uint64_t points = 1;  // phase points stored: x_0 .. x_{points-1}
  bool have_offset = false;
  double offset = 0;
  double last_xh = 0, last_xl = 0;  // x_{points-1}
  double last_sh = 0, last_sl = 0;  // X_{points-1}
  std::vector<double> pending;      // the rates of the block begun, not yet taken in

  // Buffers the rates into blocks of kBlock, so that the sums do not depend on how the series
  // was split between calls; flush() takes in a partial block.
  void add(std::span<const double> y);
  void flush();
  void take_in(std::span<const double> y);
  void process(std::uint64_t g0, std::uint64_t g1);
};

namespace {

// a + b as s + e exactly (Knuth's two-sum).
inline void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}

// (hi, lo) += (b_hi, b_lo), renormalised.
inline void add_dd(double& hi, double& lo, double b_hi, double b_lo) {
  double s, e;
  two_sum(hi, b_hi, s, e);
  e += lo + b_lo;
  two_sum(s, e, hi, lo);
}

// Runs of [g0, g1) in which none of the indices g - k m (k = 0..reach) crosses the ring's end:
// f(g, n) for each run of n indices from g.
template <class F>
void runs(std::uint64_t g0, std::uint64_t g1, std::uint64_t m, std::uint64_t reach,
          std::uint64_t size, F&& f) {
  std::uint64_t g = g0;
  while (g < g1) {
    std::uint64_t n = g1 - g;
    for (std::uint64_t k = 0; k <= reach; ++k) {
      const std::uint64_t pos = (g - k * m) & (size - 1);
      n = std::min(n, size - pos);
    }
    f(g, n);
    g += n;
  }
}

// A difference of two double-double values: the hi parts and the lo parts apart.
#define DIFF(h, l, a, b) (((h)[a] - (h)[b]) + ((l)[a] - (l)[b]))

// Sums of squared second differences (AVAR) over n indices whose slots are i0, i1 = i0 - m,
// i2 = i0 - 2m, contiguous.
double avar_run(const double* h, const double* l, std::uint64_t i0, std::uint64_t i1,
                std::uint64_t i2, std::uint64_t n) {
  double acc = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const double d = DIFF(h, l, i0 + k, i1 + k) - DIFF(h, l, i1 + k, i2 + k);
    acc += d * d;
  }
  return acc;
}

// Sums of squared third differences (HVAR on x, MVAR on X) over slots i0, i0 - m, i0 - 2m,
// i0 - 3m.
double third_run(const double* h, const double* l, std::uint64_t i0, std::uint64_t i1,
                 std::uint64_t i2, std::uint64_t i3, std::uint64_t n) {
  double acc = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    const double a = DIFF(h, l, i0 + k, i1 + k), b = DIFF(h, l, i1 + k, i2 + k),
                 c = DIFF(h, l, i2 + k, i3 + k);
    const double d = (a - b) - (b - c);
    acc += d * d;
  }
  return acc;
}

#undef DIFF

}  // namespace

void AllanAnalysis::State::add(std::span<const double> y) {
  while (!y.empty()) {
    if (pending.empty() && y.size() >= kBlock) {  // whole blocks straight from the caller
      const std::size_t whole = y.size() / kBlock * kBlock;
      for (std::size_t b = 0; b < whole; b += kBlock) take_in(y.subspan(b, kBlock));
      y = y.subspan(whole);
      continue;
    }
    const std::size_t n = std::min(y.size(), kBlock - pending.size());
    pending.insert(pending.end(), y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    y = y.subspan(n);
    if (pending.size() == kBlock) flush();
  }
}

void AllanAnalysis::State::flush() {
  if (pending.empty()) return;
  take_in(pending);
  pending.clear();
}

void AllanAnalysis::State::take_in(std::span<const double> y) {
  const std::uint64_t reach = (o.adev_only ? 2 : 3) * m_max + 1;  // slots read back
  const std::uint64_t room = mask + 1 - reach;                    // new slots between two passes
  while (!y.empty()) {
    const std::size_t take = static_cast<std::size_t>(std::min<std::uint64_t>(y.size(), room));
    const std::span<const double> piece = y.first(take);
    if (!have_offset) {
      // The mean of the first values: the phase stays small, the variances do not change.
      double sum = 0;
      const std::size_t k = std::min<std::size_t>(piece.size(), kBlock);
      for (std::size_t i = 0; i < k; ++i) sum += piece[i];
      offset = sum / static_cast<double>(k);
      have_offset = true;
    }
    const std::uint64_t g0 = points;
    if (o.adev_only) {
      for (const double v : piece) {
        add_dd(last_xh, last_xl, v - offset, 0.0);  // x_p = x_{p-1} + (y - offset)
        const std::uint64_t slot = points++ & mask;
        xh[slot] = last_xh;
        xl[slot] = last_xl;
      }
    } else {
      for (const double v : piece) {
        add_dd(last_sh, last_sl, last_xh, last_xl);  // X_p = X_{p-1} + x_{p-1}
        add_dd(last_xh, last_xl, v - offset, 0.0);   // x_p = x_{p-1} + (y - offset)
        const std::uint64_t slot = points++ & mask;
        xh[slot] = last_xh;
        xl[slot] = last_xl;
        sh[slot] = last_sh;
        sl[slot] = last_sl;
      }
    }
    process(g0, points);
    y = y.subspan(take);
  }
}

void AllanAnalysis::State::process(std::uint64_t g0, std::uint64_t g1) {
  const std::uint64_t size = mask + 1;
  for (Level& L : levels) {
    const std::uint64_t m = L.m;
    // AVAR: newest index g >= 2m; HVAR and MVAR: g >= 3m.
    const std::uint64_t a0 = std::max(g0, 2 * m), h0 = std::max(g0, 3 * m);
    if (a0 < g1) {
      double part = 0;
      runs(a0, g1, m, 2, size, [&](std::uint64_t g, std::uint64_t n) {
        part += avar_run(xh.data(), xl.data(), g & mask, (g - m) & mask, (g - 2 * m) & mask, n);
      });
      L.avar.add(part);
    }
    if (h0 < g1 && !o.adev_only) {
      double hpart = 0, mpart = 0;
      runs(h0, g1, m, 3, size, [&](std::uint64_t g, std::uint64_t n) {
        const std::uint64_t i0 = g & mask, i1 = (g - m) & mask, i2 = (g - 2 * m) & mask,
                            i3 = (g - 3 * m) & mask;
        hpart += third_run(xh.data(), xl.data(), i0, i1, i2, i3, n);
        mpart += third_run(sh.data(), sl.data(), i0, i1, i2, i3, n);
      });
      L.hvar.add(hpart);
      L.mvar.add(mpart);
    }
  }
}

AllanAnalysis::AllanAnalysis(const AllanOptions& o) : s_(std::make_unique<State>()) {
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz))
    throw ArgumentError("allan: the sample rate must be a positive number of Hz");
  if (!(o.min_clusters >= 2)) throw ArgumentError("allan: min_clusters must be at least 2");
  if (o.spacing == TauSpacing::decade && o.per_decade < 1)
    throw ArgumentError("allan: per_decade must be at least 1");
  if (!(o.confidence > 0 && o.confidence < 1))
    throw ArgumentError("allan: the confidence must be between 0 and 1");
  if (!(o.max_tau_s >= 0 && std::isfinite(o.max_tau_s)))
    throw ArgumentError("allan: max_tau_s must be a positive number of seconds, or 0 for none");
  if (o.expected_samples == 0 && !(o.max_tau_s > 0))
    throw ArgumentError("allan: give the series' length (expected_samples) or max_tau_s");
  State& s = *s_;
  s.o = o;
  std::uint64_t m_max = std::numeric_limits<std::uint64_t>::max();
  if (o.expected_samples)
    m_max = static_cast<std::uint64_t>(static_cast<double>(o.expected_samples) / o.min_clusters);
  // Compared as doubles: a bound beyond every count (1e18 s) would overflow the integer.
  const double bound = std::floor(o.max_tau_s * o.rate_hz);
  if (o.max_tau_s > 0 && bound < 1) {
    // Once one cluster time of a sample period, beyond the bound given.
    throw ArgumentError("allan: the largest cluster time, " + fmt(o.max_tau_s, 6) +
                        " s, is shorter than one sample period, " + fmt(1 / o.rate_hz, 6) + " s");
  }
  if (o.max_tau_s > 0 && bound < static_cast<double>(m_max))
    m_max = static_cast<std::uint64_t>(bound);
  s.m_max = std::max<std::uint64_t>(m_max, 1);
  for (const std::uint64_t m : cluster_sizes(o.spacing, o.per_decade, s.m_max))
    s.levels.push_back({m, {}, {}, {}});
  // The ring holds what the largest cluster size reads back (with octaves, at most m_max).
  s.m_max = s.levels.back().m;
  const std::uint64_t size = std::bit_ceil((o.adev_only ? 2 : 3) * s.m_max + 1 + kBlock);
  s.mask = size - 1;
  s.pending.reserve(kBlock);
  for (auto* v : {&s.xh, &s.xl}) v->assign(static_cast<std::size_t>(size), 0.0);
  if (!o.adev_only)
    for (auto* v : {&s.sh, &s.sl}) v->assign(static_cast<std::size_t>(size), 0.0);
}

AllanAnalysis::~AllanAnalysis() = default;
AllanAnalysis::AllanAnalysis(AllanAnalysis&&) noexcept = default;
AllanAnalysis& AllanAnalysis::operator=(AllanAnalysis&&) noexcept = default;

void AllanAnalysis::add(double rate) {
  add(std::span<const double>(&rate, 1));
}

void AllanAnalysis::add(std::span<const double> rates) {
  // Beyond 1e100 the squared differences of the estimators can overflow: a 1e200 gave every
  // deviation as NaN, and a Kalibr file of nan, with status 0.
  constexpr double kMaxRate = 1e100;
  for (std::size_t i = 0; i < rates.size(); ++i) {
    if (!std::isfinite(rates[i])) {
      throw Error("allan: sample " + std::to_string(count() + i) + " is not a finite number",
                  count() + i);
    }
    if (!(std::fabs(rates[i]) <= kMaxRate)) {
      throw Error("allan: sample " + std::to_string(count() + i) + " is " + fmt(rates[i], 6) +
                      ", beyond 1e100 in magnitude: no reading of a gyro, and its squares "
                      "would overflow",
                  count() + i);
    }
  }
  s_->add(rates);
}

std::uint64_t AllanAnalysis::count() const {
  return s_->points - 1 + s_->pending.size();
}

std::size_t AllanAnalysis::buffer_bytes() const {
  return (s_->xh.size() + s_->xl.size() + s_->sh.size() + s_->sl.size()) * sizeof(double);
}

AllanResult AllanAnalysis::result() const {
  s_->flush();
  const State& s = *s_;
  AllanResult r;
  r.rate_hz = s.o.rate_hz;
  r.n = count();
  const double np = static_cast<double>(s.points);  // phase points
  // X_{Np}, which no slot holds yet: the last term of each modified variance reads it.
  double xnh = s.last_sh, xnl = s.last_sl;
  add_dd(xnh, xnl, s.last_xh, s.last_xl);
  for (const Level& L : s.levels) {
    const std::uint64_t m = L.m;
    if (static_cast<double>(r.n) / static_cast<double>(m) < s.o.min_clusters) break;
    const double md = static_cast<double>(m);
    r.m.push_back(m);
    r.tau_s.push_back(md / s.o.rate_hz);
    r.clusters.push_back(r.n / m);
    r.adev.push_back(std::sqrt(L.avar.value() / (2 * md * md * (np - 2 * md))));
    if (s.o.adev_only) continue;
    // The modified variance's last term, j = Np - 3m: X_{Np} - 3 X_{Np-m} + 3 X_{Np-2m} -
    // X_{Np-3m}, the differences taken as in third_run.
    const std::uint64_t g = s.points, i1 = (g - m) & s.mask, i2 = (g - 2 * m) & s.mask,
                        i3 = (g - 3 * m) & s.mask;
    const double a = (xnh - s.sh[i1]) + (xnl - s.sl[i1]),
                 b = (s.sh[i1] - s.sh[i2]) + (s.sl[i1] - s.sl[i2]),
                 c = (s.sh[i2] - s.sh[i3]) + (s.sl[i2] - s.sl[i3]);
    const double last = (a - b) - (b - c);
    CompensatedSum mvar = L.mvar;
    mvar.add(last * last);
    r.hdev.push_back(std::sqrt(L.hvar.value() / (6 * md * md * (np - 3 * md))));
    r.mdev.push_back(std::sqrt(mvar.value() / (2 * md * md * md * md * (np - 3 * md + 1))));
  }
  // The intervals, each from the noise type of its local slope.
  const std::size_t n = r.adev.size();
  for (std::size_t i = 0; i < n; ++i) {
    double mu = 0;  // the log-log slope of the variance around point i
    if (n >= 2) {
      const std::size_t lo = i == 0 ? 0 : i - 1, hi = i + 1 == n ? n - 1 : i + 1;
      mu = 2 * std::log(r.adev[hi] / r.adev[lo]) / std::log(r.tau_s[hi] / r.tau_s[lo]);
    }
    const int alpha = std::isfinite(mu) ? noise_alpha(mu) : 0;
    const double edf = allan_edf(np, static_cast<double>(r.m[i]), alpha);
    double lo = 0, hi = 0;
    deviation_interval(r.adev[i], edf, s.o.confidence, lo, hi);
    r.alpha.push_back(alpha);
    r.edf.push_back(edf);
    r.adev_lo.push_back(lo);
    r.adev_hi.push_back(hi);
  }
  r.noise = identify_noise(r.tau_s, r.adev);
  return r;
}

std::vector<std::uint64_t> cluster_sizes(TauSpacing spacing, int per_decade, std::uint64_t m_max) {
  std::vector<std::uint64_t> out;
  if (spacing == TauSpacing::octave) {
    for (std::uint64_t m = 1; m <= m_max; m *= 2) out.push_back(m);
  } else if (spacing == TauSpacing::all) {
    for (std::uint64_t m = 1; m <= m_max; ++m) out.push_back(m);
  } else {
    for (int k = 0;; ++k) {
      const auto m = static_cast<std::uint64_t>(
          std::llround(std::pow(10.0, k / static_cast<double>(per_decade))));
      if (m > m_max) break;
      if (out.empty() || m != out.back()) out.push_back(m);
    }
  }
  return out;
}

}  // namespace driftflow
