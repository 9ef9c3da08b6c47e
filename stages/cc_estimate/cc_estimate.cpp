#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <driftflow/cc_estimate.hpp>
#include <driftflow/error.hpp>

namespace driftflow {

namespace {

constexpr int kMaxM = 5;   // dimensions m = 1..5 are counted (m = 1 for C_s(1, r))
constexpr int kRadii = 4;  // r_j = j sigma / 2, j = 1..4
// A work item holds at most about this many pairs, so that lag 1 (a sixth of all pairs for
// t_max = 200) does not leave the other threads idle.
constexpr std::int64_t kPairsPerItem = std::int64_t{1} << 20;

// Pair counts of one subseries: c[m-1][j] = #{i < j : max-norm distance in dimension m <= r_j}.
struct Counts {
  std::array<std::array<std::int64_t, kRadii>, kMaxM> c{};
  Counts& operator+=(const Counts& o) {
    for (int m = 0; m < kMaxM; ++m)
      for (int j = 0; j < kRadii; ++j) c[m][j] += o.c[m][j];
    return *this;
  }
};

// One unit of parallel work: diagonals [d_begin, d_end) of subseries s of lag t.
struct Item {
  int t, s, d_begin, d_end;
};

// Adds the number of elements <= j, j = 0..3, of b[0..len) to out[j].
inline void add_histogram(const std::uint8_t* b, int len, std::array<std::int64_t, kRadii>& out) {
  std::int32_t h0 = 0, h1 = 0, h2 = 0, h3 = 0;
  for (int i = 0; i < len; ++i) {
    const std::uint8_t v = b[i];
    h0 += (v == 0);
    h1 += (v == 1);
    h2 += (v == 2);
    h3 += (v == 3);
  }
  out[0] += h0;
  out[1] += h0 + h1;
  out[2] += h0 + h1 + h2;
  out[3] += h0 + h1 + h2 + h3;
}

// Counts pairs on diagonals d in [d_begin, d_end) of the series z[0..n). On diagonal d the pair
// (i, i+d) in dimension m has max-norm distance max_{q<m} |z[i+q] - z[i+d+q]|, so the distance
// of dimension m is that of m-1 widened by one term. Instead of distances the pass carries the
// radius bucket b = #{radii < distance} (0..4): the bucket is monotone in the distance, so the
// bucket of a maximum is the maximum of the buckets, and all four radii are tested at once.
void count_diagonals(const double* z, int n, int d_begin, int d_end, const double* r,
                     std::uint8_t* b, Counts& out) {
  const double r0 = r[0], r1 = r[1], r2 = r[2], r3 = r[3];
  for (int d = d_begin; d < d_end; ++d) {
    const int len = n - d;  // pairs of dimension 1 on this diagonal
    const double* zd = z + d;
    for (int i = 0; i < len; ++i) {
      const double a = std::abs(z[i] - zd[i]);
      b[i] = static_cast<std::uint8_t>((a > r0) + (a > r1) + (a > r2) + (a > r3));
    }
    add_histogram(b, len, out.c[0]);
    // Dimension m: M = n - m + 1 points, so pairs (i, i+d) with i + d <= n - m, len - m + 1 of
    // them. After the in-place step b[i] is the bucket of window [i, i+m).
    for (int m = 2; m <= kMaxM; ++m) {
      const int lm = len - m + 1;
      if (lm <= 0) break;
      for (int i = 0; i < lm; ++i) b[i] = std::max(b[i], b[i + 1]);
      add_histogram(b, lm, out.c[m - 1]);
    }
  }
}

double sample_std(std::span<const double> y) {
  double sum = 0;
  for (double v : y) sum += v;
  const double mean = sum / static_cast<double>(y.size());
  double ss = 0;
  for (double v : y) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(y.size() - 1));
}

void check_input(std::span<const double> y, int t_max) {
  check_param(cc_params::t_max, t_max);
  const auto n = static_cast<std::int64_t>(y.size());
  if (n < CcEstimate::kMinSamples) {
    throw Error("the C-C method needs at least " + std::to_string(CcEstimate::kMinSamples) +
                " prior samples, got " + std::to_string(n));
  }
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!std::isfinite(y[i])) {
      throw Error("prior sample " + std::to_string(i) + " is not a finite number", i);
    }
  }
  if (n / t_max < CcEstimate::kMinSubseriesPoints) {
    throw Error("t_max = " + std::to_string(t_max) + " leaves " + std::to_string(n / t_max) +
                " points per subseries for " + std::to_string(n) + " prior samples; at least " +
                std::to_string(CcEstimate::kMinSubseriesPoints) + " are needed, so t_max <= " +
                std::to_string(n / CcEstimate::kMinSubseriesPoints) + " would fit");
  }
}

}  // namespace

CcEstimate::CcEstimate(const CcOptions& options) : options_(options) {
  check_param(cc_params::t_max, options.t_max);
  check_param(cc_params::m_max, options.m_max);
}

CcCurves CcEstimate::statistics(std::span<const double> y, int t_max,
                                const std::atomic<bool>* cancel) {
  check_input(y, t_max);
  const double sigma = sample_std(y);
  if (!(sigma > 0)) throw Error("the C-C method needs a non-constant prior window");
  const std::array<double, kRadii> r = {0.5 * sigma, 1.0 * sigma, 1.5 * sigma, 2.0 * sigma};
  const int N = static_cast<int>(y.size());

  // Work items: every (t, s) subseries, its diagonals cut into pieces of about kPairsPerItem.
  std::vector<Item> items;
  std::vector<std::size_t> first_item_of_subseries;  // index (t, s) -> first item
  for (int t = 1; t <= t_max; ++t) {
    const int n = N / t;
    for (int s = 0; s < t; ++s) {
      first_item_of_subseries.push_back(items.size());
      int d = 1;
      while (d < n) {
        std::int64_t pairs = 0;
        int e = d;
        while (e < n && pairs < kPairsPerItem) pairs += n - e++;
        items.push_back({t, s, d, e});
        d = e;
      }
      if (n < 2) items.push_back({t, s, 1, 1});
    }
  }
  first_item_of_subseries.push_back(items.size());

  struct Scratch {
    std::vector<double> z;
    std::vector<std::uint8_t> b;
  };
  tbb::enumerable_thread_specific<Scratch> scratch([N] {
    return Scratch{std::vector<double>(static_cast<std::size_t>(N)),
                   std::vector<std::uint8_t>(static_cast<std::size_t>(N))};
  });
  std::vector<Counts> counts(items.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, items.size(), 1),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      Scratch& sc = scratch.local();
                      for (std::size_t k = range.begin(); k != range.end(); ++k) {
                        if (cancel && cancel->load(std::memory_order_relaxed)) return;
                        const Item& it = items[k];
                        const int n = N / it.t;
                        // Subseries s (0-based): y[s], y[s+t], ..., cut to n = floor(N/t).
                        for (int i = 0; i < n; ++i) sc.z[i] = y[it.s + i * it.t];
                        count_diagonals(sc.z.data(), n, it.d_begin, it.d_end, r.data(), sc.b.data(),
                                        counts[k]);
                      }
                    });

  if (cancel && cancel->load()) throw Interrupted();

  CcCurves curves;
  curves.s_bar.resize(t_max);
  curves.ds_bar.resize(t_max);
  curves.s_cor.resize(t_max);
  std::size_t subseries = 0;
  for (int t = 1; t <= t_max; ++t) {
    const int n = N / t;
    // S[m-2][j] = (1/t) sum_s [C_s(m, r_j) - C_s(1, r_j)^m], m = 2..5
    std::array<std::array<double, kRadii>, kMaxM - 1> S{};
    for (int s = 0; s < t; ++s, ++subseries) {
      Counts c;
      for (std::size_t k = first_item_of_subseries[subseries];
           k < first_item_of_subseries[subseries + 1]; ++k) {
        c += counts[k];
      }
      const double M1 = n;
      for (int j = 0; j < kRadii; ++j) {
        const double c1 = 2.0 * static_cast<double>(c.c[0][j]) / (M1 * (M1 - 1.0));
        for (int m = 2; m <= kMaxM; ++m) {
          const double M = n - m + 1;
          const double cm = 2.0 * static_cast<double>(c.c[m - 1][j]) / (M * (M - 1.0));
          S[m - 2][j] += cm - std::pow(c1, m);
        }
      }
    }
    double s_sum = 0, ds_sum = 0;
    for (int m = 0; m < kMaxM - 1; ++m) {
      double lo = 0, hi = 0;
      for (int j = 0; j < kRadii; ++j) {
        const double v = S[m][j] / t;
        s_sum += v;
        lo = j == 0 ? v : std::min(lo, v);
        hi = j == 0 ? v : std::max(hi, v);
      }
      ds_sum += hi - lo;
    }
    const double s_bar = s_sum / ((kMaxM - 1) * kRadii);
    const double ds_bar = ds_sum / (kMaxM - 1);
    curves.s_bar[t - 1] = s_bar;
    curves.ds_bar[t - 1] = ds_bar;
    curves.s_cor[t - 1] = ds_bar + std::abs(s_bar);
  }
  return curves;
}

CcResult CcEstimate::choose(CcCurves curves) const {
  CcResult res;
  const int t_max = static_cast<int>(curves.ds_bar.size());
  const auto& ds = curves.ds_bar;
  const auto& sb = curves.s_bar;
  for (int t = 2; t < t_max; ++t) {  // first local minimum of dS_bar, 2 <= t < t_max
    if (ds[t - 1] < ds[t - 2] && ds[t - 1] <= ds[t]) {
      res.tau_localmin_ds = t;
      break;
    }
  }
  for (int t = 1; t <= t_max; ++t) {  // first t where S_bar is zero or has changed sign
    if (sb[t - 1] == 0 ||
        (t >= 2 && ((sb[t - 2] > 0 && sb[t - 1] < 0) || (sb[t - 2] < 0 && sb[t - 1] > 0)))) {
      res.tau_zero_s = t;
      break;
    }
  }
  const bool by_ds = options_.tau_rule == TauRule::ds_bar_min;
  const int first = by_ds ? res.tau_localmin_ds : res.tau_zero_s;
  const int second = by_ds ? res.tau_zero_s : res.tau_localmin_ds;
  const char* first_name = by_ds ? "local minimum of dS_bar" : "zero crossing of S_bar";
  const char* second_name = by_ds ? "the first zero crossing of S_bar"
                                  : "the first local "
                                    "minimum of dS_bar";
  if (first > 0) {
    res.tau = first;
  } else if (second > 0) {
    res.tau = second;
    res.warnings.push_back(std::string("no ") + first_name + " in t = 1.." + std::to_string(t_max) +
                           "; tau taken from " + second_name);
  } else {
    res.tau = 1;
    res.warnings.push_back(
        "neither dS_bar has a local minimum nor S_bar a zero crossing in t = "
        "1.." +
        std::to_string(t_max) + "; tau = 1");
  }
  res.tau_w = 1;
  for (int t = 2; t <= t_max; ++t) {
    if (curves.s_cor[t - 1] < curves.s_cor[res.tau_w - 1]) res.tau_w = t;
  }
  if (res.tau_w == t_max) {
    res.warnings.push_back("the global minimum of S_cor is at t_max = " + std::to_string(t_max) +
                           ": the lag range may be too short for tau_w");
  }
  res.m_unclamped = dimension_unclamped(res.tau_w, res.tau);
  res.m = dimension(res.tau_w, res.tau);
  if (res.m != res.m_unclamped) {
    res.warnings.push_back(
        "m = " + std::to_string(res.m_unclamped) + " from tau_w = " + std::to_string(res.tau_w) +
        ", tau = " + std::to_string(res.tau) + " clamped to " + std::to_string(res.m) +
        " (2 <= m <= m_max = " + std::to_string(options_.m_max) + ")");
  }
  res.curves = std::move(curves);
  res.options = options_;
  return res;
}

int CcEstimate::dimension_unclamped(int tau_w, int tau) const {
  // In integers, so there is no floating-point tie at the halves.
  const int q = options_.m_rule == MRule::round ? (2 * tau_w + tau) / (2 * tau) : tau_w / tau;
  return q + 1;
}

int CcEstimate::dimension(int tau_w, int tau) const {
  return std::clamp(dimension_unclamped(tau_w, tau), 2, options_.m_max);
}

CcResult CcEstimate::operator()(std::span<const double> y) const {
  CcResult res = choose(statistics(y, options_.t_max, options_.cancel));
  res.sigma = sample_std(y);
  res.n = static_cast<int>(y.size());
  return res;
}

}  // namespace driftflow
