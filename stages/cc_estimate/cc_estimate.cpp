#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <driftflow/cc_estimate.hpp>
#include <driftflow/error.hpp>

#include "engine/tsan_sync.hpp"

// The pair-counting kernel is built for the machine's vector width where the compiler can
// choose at load time (GCC's function multi-versioning); elsewhere for the baseline.
// Not under ThreadSanitizer: the clone's resolver runs while the library is relocated, before
// the sanitizer's runtime is up, and its instrumentation crashes the program there.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(__SANITIZE_THREAD__)
#define DRIFTFLOW_CC_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define DRIFTFLOW_CC_KERNEL
#endif
// The pair-counting loops are not checked by UndefinedBehaviorSanitizer (clang's sanitized
// build, scripts/sanitize.sh address); AddressSanitizer still checks every access they make.
// UBSan's checks of each index and pointer step kept clang from vectorising them: a run of
// `driftflow filter` on one lane of the shipped MPU-6050 recording took 2.8 s with them and
// 0.2-0.3 s without (0.15 s with tau and m given, no fit), and its pair counts were two thirds of
// the sanitized suite's time. What UBSan looks for cannot happen there: the indices and
// lengths are below N, an int, and the byte counters are summed out every 255 blocks, before
// they can wrap.
#if defined(__clang__)
#define DRIFTFLOW_NO_UBSAN __attribute__((no_sanitize("undefined")))
#else
#define DRIFTFLOW_NO_UBSAN
#endif

namespace driftflow {

namespace {

constexpr int kMaxM = 5;   // dimensions m = 1..5 are counted (m = 1 for C_s(1, r))
constexpr int kRadii = 4;  // r_j = j sigma / 2, j = 1..4
// A work item holds about this many pair tests, so that the small offsets (the most work:
// every lag uses them) do not leave the other threads idle at the end.
constexpr std::int64_t kPairsPerItem = std::int64_t{1} << 20;

// Pair counts of dimensions m = 2..5 (those of m = 1 are counted per subseries, apart):
// c[m-2][j] = #{i < j : max-norm distance in dimension m <= r_j}.
struct Counts {
  std::array<std::array<std::int64_t, kRadii>, kMaxM - 1> c{};
  Counts& operator+=(const Counts& o) {
    for (int m = 0; m < kMaxM - 1; ++m)
      for (int j = 0; j < kRadii; ++j) c[m][j] += o.c[m][j];
    return *this;
  }
};

// One unit of parallel work: the series offsets [k_begin, k_end) (pairs of m >= 2 for every
// lag), or, with t > 0, the dimension-1 counts of each subseries of lag t.
struct Item {
  int t, k_begin, k_end;
};

// The radius test of a pair as a thermometer code: bit j is set when the distance is at most
// r_j. The radii increase, so the code of a maximum of distances is the AND of their codes.
// and_count stores out[i] = a[i] & b[i] for i < len and adds #{i : bit j of out[i] set} to
// cnt[j], j = 0..3: byte counters, one per bit and position in a block of kLanes codes, each
// counting at most 255 blocks before it is emptied (a byte would carry at 256), so the inner
// loop is byte-wide arithmetic the compiler vectorises. The three arrays must not overlap.
// Inlined, so that it is built for the same vector width as its caller.
[[gnu::always_inline]] DRIFTFLOW_NO_UBSAN inline void and_count(
    const std::uint8_t* __restrict a, const std::uint8_t* __restrict b,
    std::uint8_t* __restrict out, int len, std::array<std::int64_t, kRadii>& cnt) {
  constexpr int kLanes = 32;
  const int blocks = len / kLanes;
  for (int b0 = 0; b0 < blocks; b0 += 255) {
    const int b1 = std::min(blocks, b0 + 255);
    std::uint8_t c0[kLanes] = {}, c1[kLanes] = {}, c2[kLanes] = {}, c3[kLanes] = {};
    for (int blk = b0; blk < b1; ++blk) {
      const int p = blk * kLanes;
      for (int k = 0; k < kLanes; ++k) {
        const std::uint8_t v = a[p + k] & b[p + k];
        out[p + k] = v;
        c0[k] = static_cast<std::uint8_t>(c0[k] + (v & 1));
        c1[k] = static_cast<std::uint8_t>(c1[k] + ((v >> 1) & 1));
        c2[k] = static_cast<std::uint8_t>(c2[k] + ((v >> 2) & 1));
        c3[k] = static_cast<std::uint8_t>(c3[k] + (v >> 3));
      }
    }
    std::int64_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    for (int k = 0; k < kLanes; ++k) {
      s0 += c0[k];
      s1 += c1[k];
      s2 += c2[k];
      s3 += c3[k];
    }
    cnt[0] += s0;
    cnt[1] += s1;
    cnt[2] += s2;
    cnt[3] += s3;
  }
  for (int i = blocks * kLanes; i < len; ++i) {
    const int v = a[i] & b[i];
    out[i] = static_cast<std::uint8_t>(v);
    cnt[0] += v & 1;
    cnt[1] += (v >> 1) & 1;
    cnt[2] += (v >> 2) & 1;
    cnt[3] += v >> 3;
  }
}

// Counts the pairs of dimensions m = 2..5 at series offset k for every lag t that uses it,
// over all t subseries at once. Subseries s of lag t is y[s], y[s+t], ..., n = floor(N/t)
// points, so its pair (i, i+d) is the pair (p, p + d t) of the series with p = s + i t, and
// diagonal d of every subseries is the contiguous p < (n - d) t: one long loop however short
// the subseries (at t = 200 they hold 25 points). The radius test of the pair (p, p + k)
// depends on k = d t only, so it is made once for all lags with d t = k (their lags[] here).
// The window [i, i+m) of subseries s is p, p+t, ..., p+(m-1)t, so the code of dimension m is
// that of m-1 ANDed with the code (m-1) t further on. Counts summed over s are what S needs
// for m >= 2 (C_s(m) enters linearly); C_s(1) enters as a power and is counted per
// subseries by count_close_pairs. by_lag[t-1] receives the counts of lag t. code1, wa and wb:
// scratch of N codes each (dimension 1, and the windows of m >= 2 alternating between wa and
// wb).
DRIFTFLOW_CC_KERNEL DRIFTFLOW_NO_UBSAN void count_offset(const double* y, int N, int k,
                                                         const std::uint32_t* lags, int n_lags,
                                                         const double* r, std::uint8_t* code1,
                                                         std::uint8_t* wa, std::uint8_t* wb,
                                                         Counts* by_lag) {
  const double r0 = r[0], r1 = r[1], r2 = r[2], r3 = r[3];
  int len = 0;  // the longest diagonal among the lags: (n - d) t pairs of dimension 1
  for (int i = 0; i < n_lags; ++i) {
    const int t = static_cast<int>(lags[i]);
    len = std::max(len, (N / t - k / t) * t);
  }
  const double* yk = y + k;
  for (int p = 0; p < len; ++p) {
    const double a = std::abs(y[p] - yk[p]);
    code1[p] = static_cast<std::uint8_t>((a <= r0) | ((a <= r1) << 1) | ((a <= r2) << 2) |
                                         ((a <= r3) << 3));
  }
  for (int i = 0; i < n_lags; ++i) {
    const int t = static_cast<int>(lags[i]);
    const int n = N / t, d = k / t;
    // Dimension m: M = n - m + 1 points per subseries, so pairs (i, i+d) with i + d <= n - m:
    // p < (n - d - m + 1) t.
    const std::uint8_t* prev = code1;
    for (int m = 2; m <= kMaxM; ++m) {
      const int lm = (n - d - m + 1) * t;
      if (lm <= 0) break;
      std::uint8_t* next = m % 2 == 0 ? wa : wb;
      and_count(prev, code1 + static_cast<std::ptrdiff_t>(m - 1) * t, next, lm,
                by_lag[t - 1].c[m - 2]);
      prev = next;
    }
  }
}

// c[j] = #{a < b : z[b] - z[a] <= r_j} for z[0..n) sorted ascending with z[n] = +inf: the pairs
// of dimension 1 within each radius (the max norm of one component is |z[a] - z[b]|, the same
// double as z[b] - z[a]). Rounding is monotone, so the difference grows with b and shrinks
// with a, and one pointer per radius sweeps once. A pointer moves about one step per a, so
// each takes three steps without a branch (the sentinel stops it at n) and loops only beyond:
// a branch per step would be mispredicted at every a, which cost more than the sweep.
void count_close_pairs(const double* z, int n, const double* r, std::int64_t* c) {
  int b[kRadii] = {1, 1, 1, 1};
  std::int64_t sum[kRadii] = {};
  for (int a = 0; a < n; ++a) {
    const double za = z[a];
    for (int j = 0; j < kRadii; ++j) {
      int bj = std::max(b[j], a + 1);
      bj += z[bj] - za <= r[j];
      bj += z[bj] - za <= r[j];
      bj += z[bj] - za <= r[j];
      while (z[bj] - za <= r[j]) ++bj;
      b[j] = bj;
      sum[j] += bj - a - 1;
    }
  }
  for (int j = 0; j < kRadii; ++j) c[j] = sum[j];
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

  // The lags of each series offset k: k = d t with 1 <= d < floor(N/t), t ascending
  // (lags[lag_begin[k] .. lag_begin[k+1])), and the pairs each offset costs.
  std::vector<std::uint32_t> lag_begin(static_cast<std::size_t>(N) + 1, 0), lags;
  for (int t = 1; t <= t_max; ++t) {
    for (int d = 1; d < N / t; ++d) ++lag_begin[static_cast<std::size_t>(d) * t + 1];
  }
  for (int k = 0; k < N; ++k) lag_begin[k + 1] += lag_begin[k];
  lags.resize(lag_begin[N]);
  {
    std::vector<std::uint32_t> fill(lag_begin.begin(), lag_begin.end() - 1);
    for (int t = 1; t <= t_max; ++t) {
      for (int d = 1; d < N / t; ++d) lags[fill[static_cast<std::size_t>(d) * t]++] = t;
    }
  }
  // Work items: offsets cut into pieces of about kPairsPerItem pair tests (the dimension-1
  // codes plus the window passes of each lag), and one item per lag for the dimension-1
  // counts of its subseries (sorting, no pairs).
  std::vector<Item> items;
  for (int k = 1; k < N;) {
    std::int64_t work = 0;
    int e = k;
    while (e < N && work < kPairsPerItem) {
      for (std::uint32_t i = lag_begin[e]; i < lag_begin[e + 1]; ++i) {
        const int t = static_cast<int>(lags[i]);
        work += static_cast<std::int64_t>(N / t - e / t) * t;
      }
      ++e;
    }
    items.push_back({0, k, e});
    k = e;
  }
  for (int t = 1; t <= t_max; ++t) items.push_back({t, 0, 0});

  // c1[first_subseries[t-1] + s][j] = #{pairs of subseries s of lag t within r_j}, m = 1.
  std::vector<std::size_t> first_subseries(static_cast<std::size_t>(t_max) + 1, 0);
  for (int t = 1; t <= t_max; ++t) first_subseries[t] = first_subseries[t - 1] + t;
  std::vector<std::array<std::int64_t, kRadii>> c1(first_subseries.back());

  // The series in ascending order with each value's position.
  std::vector<std::pair<double, std::uint32_t>> sorted(y.size());
  for (std::size_t i = 0; i < y.size(); ++i) sorted[i] = {y[i], static_cast<std::uint32_t>(i)};
  std::sort(sorted.begin(), sorted.end());

  struct Scratch {
    std::vector<double> z;
    std::vector<std::uint8_t> code1, wa, wb;
    std::vector<std::uint32_t> fill;
  };
  tbb::enumerable_thread_specific<Scratch> scratch([N] {
    const auto n = static_cast<std::size_t>(N);
    // z: the t subseries of a lag, each followed by a sentinel: n t + t <= 2 N values.
    return Scratch{std::vector<double>(2 * n), std::vector<std::uint8_t>(n),
                   std::vector<std::uint8_t>(n), std::vector<std::uint8_t>(n),
                   std::vector<std::uint32_t>(n)};
  });
  // Counts per lag, per thread (integers: their sum is the same in any order).
  tbb::enumerable_thread_specific<std::vector<Counts>> counts(
      [t_max] { return std::vector<Counts>(static_cast<std::size_t>(t_max)); });
  // For ThreadSanitizer only: what is set up here comes before each body, the body's copies
  // reach the threads that run them, and each body's counts come before their sum below
  // (parallel_for's own hand-offs are inside libtbb).
  tsan::release(&items);
  const tsan::Published body([&](const tbb::blocked_range<std::size_t>& range) {
    tsan::acquire(&items);
    const struct Done {
      const void* p;
      ~Done() { tsan::release(p); }
    } done{&counts};
    Scratch& sc = scratch.local();
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      if (cancel && cancel->load(std::memory_order_relaxed)) return;
      const Item& it = items[k];
      if (it.t == 0) {
        Counts* by_lag = counts.local().data();
        for (int off = it.k_begin; off < it.k_end; ++off) {
          const std::uint32_t b = lag_begin[off], e = lag_begin[off + 1];
          if (b == e) continue;
          count_offset(y.data(), N, off, lags.data() + b, static_cast<int>(e - b), r.data(),
                       sc.code1.data(), sc.wa.data(), sc.wb.data(), by_lag);
        }
        continue;
      }
      const int n = N / it.t;
      // Subseries s (0-based) is y[s], y[s+t], ..., cut to n = floor(N/t).
      // Walking the series in sorted order and dealing each value to its
      // subseries sorts them all in one pass (sorting each costs more than all
      // the counting, through mispredicted branches). Subseries s goes to z[s
      // (n+1) ..], with +inf after it.
      const auto t = static_cast<std::uint32_t>(it.t);
      const std::uint32_t end = static_cast<std::uint32_t>(n) * t;
      const auto stride = static_cast<std::uint32_t>(n) + 1;
      for (std::uint32_t s = 0; s < t; ++s) sc.fill[s] = s * stride;
      for (const auto& [v, pos] : sorted) {
        if (pos < end) sc.z[sc.fill[pos % t]++] = v;
      }
      for (std::uint32_t s = 0; s < t; ++s) {
        double* zs = sc.z.data() + s * stride;
        zs[n] = std::numeric_limits<double>::infinity();
        count_close_pairs(zs, n, r.data(), c1[first_subseries[it.t - 1] + s].data());
      }
    }
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, items.size(), 1), body);
  tsan::acquire(&counts);
  if (cancel && cancel->load()) throw Interrupted();

  CcCurves curves;
  curves.s_bar.resize(t_max);
  curves.ds_bar.resize(t_max);
  curves.s_cor.resize(t_max);
  for (int t = 1; t <= t_max; ++t) {
    const int n = N / t;
    Counts c;  // summed over the subseries (and the threads)
    for (const auto& by_lag : counts) c += by_lag[t - 1];
    // S[m-2][j] = (1/t) sum_s [C_s(m, r_j) - C_s(1, r_j)^m], m = 2..5
    std::array<std::array<double, kRadii>, kMaxM - 1> S{};
    const double M1 = n;
    for (int j = 0; j < kRadii; ++j) {
      for (int m = 2; m <= kMaxM; ++m) {
        const double M = n - m + 1;
        // sum_s C_s(m, r_j): every subseries has the same M points.
        S[m - 2][j] = 2.0 * static_cast<double>(c.c[m - 2][j]) / (M * (M - 1.0));
      }
      for (int s = 0; s < t; ++s) {
        const double c1s =
            2.0 * static_cast<double>(c1[first_subseries[t - 1] + s][j]) / (M1 * (M1 - 1.0));
        for (int m = 2; m <= kMaxM; ++m) S[m - 2][j] -= std::pow(c1s, m);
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
