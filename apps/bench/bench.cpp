// driftflow's benchmarks (Google Benchmark): the hot paths against a naive way of computing the
// same thing, in the same binary. Speed is shown here, never asserted in the tests.
//
//   build/apps/bench/driftflow_bench                       the full set
//   build/apps/bench/driftflow_bench --short               seconds: small sizes (CI runs this)
//   build/apps/bench/driftflow_bench --benchmark_filter=Cc  any Google Benchmark flag
//
// The naive C-C statistics are the formulas of spec section 3 written directly (every pair,
// every m and radius on its own); before any timing, both implementations are run on the same
// input and the program stops if their curves differ by more than 1e-12.
#include <algorithm>
#include <array>
#include <benchmark/benchmark.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <malloc.h>
#include <map>
#include <span>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <unistd.h>
#include <utility>
#include <variant>
#include <vector>

#include <nanoflann.hpp>
#include <tbb/global_control.h>

#include <driftflow/akf_psr.hpp>
#include <driftflow/ar1_kalman.hpp>
#include <driftflow/cc_estimate.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "analysis/motion_eval.hpp"
#include "neighbours/kd_tree.hpp"
#include "neighbours/scan_kernels.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

// The golden synthetic series, the MPU-6050 recording and the shared data set (paths.cpp).
namespace bench_paths {
extern const char* const synthetic;
extern const char* const mpu6050;
extern const char* const shared;
}  // namespace bench_paths

namespace {

bool g_short = false;

// The golden synthetic series (tests/data/synthetic_ar1.csv), clipped and normalised as the
// C-C method sees it; repeated to `n` values when n is larger.
std::vector<double> series(std::size_t n) {
  static std::vector<double> base = [] {
    std::ifstream f(bench_paths::synthetic);
    std::string line;
    std::getline(f, line);
    std::vector<double> x;
    while (std::getline(f, line)) x.push_back(std::stod(line.substr(line.find(',') + 1)));
    if (x.empty()) {
      std::fprintf(stderr, "cannot read %s\n", bench_paths::synthetic);
      std::exit(1);
    }
    const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
    const double a = *lo, b = *hi;
    for (double& v : x) v = 2 * (v - a) / (b - a) - 1;
    return x;
  }();
  std::vector<double> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = base[i % base.size()];
  return out;
}

// Spec section 3 as written: for each lag t, subseries s, dimension m = 1..5 and radius r_j,
// count the pairs i < j of the subseries' m-dimensional points whose max-norm distance is at
// most r_j, then S(m, r, t) = (1/t) sum_s [C_s(m, r) - C_s(1, r)^m].
driftflow::CcCurves naive_statistics(const std::vector<double>& y, int t_max) {
  const std::size_t N = y.size();
  double mean = 0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(N);
  double ss = 0;
  for (double v : y) ss += (v - mean) * (v - mean);
  const double sigma = std::sqrt(ss / static_cast<double>(N - 1));
  driftflow::CcCurves c;
  for (int t = 1; t <= t_max; ++t) {
    const std::size_t ns = N / static_cast<std::size_t>(t);
    double S[6][4] = {};
    for (int s = 0; s < t; ++s) {
      std::vector<double> sub(ns);
      for (std::size_t i = 0; i < ns; ++i) sub[i] = y[static_cast<std::size_t>(s) + i * t];
      double C[6][4] = {};
      for (int m = 1; m <= 5; ++m) {
        const std::size_t M = ns - static_cast<std::size_t>(m - 1);
        for (int j = 0; j < 4; ++j) {
          const double r = (j + 1) * sigma / 2;
          std::size_t count = 0;
          for (std::size_t a = 0; a < M; ++a) {
            for (std::size_t b = a + 1; b < M; ++b) {
              double d = 0;
              for (int k = 0; k < m; ++k) d = std::max(d, std::abs(sub[a + k] - sub[b + k]));
              count += d <= r;
            }
          }
          C[m][j] = 2.0 * static_cast<double>(count) / (static_cast<double>(M) * (M - 1));
        }
      }
      for (int m = 2; m <= 5; ++m)
        for (int j = 0; j < 4; ++j) S[m][j] += C[m][j] - std::pow(C[1][j], m);
    }
    double s_bar = 0, ds_bar = 0;
    for (int m = 2; m <= 5; ++m) {
      double lo = 1e300, hi = -1e300;
      for (int j = 0; j < 4; ++j) {
        const double v = S[m][j] / t;
        s_bar += v;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      ds_bar += hi - lo;
    }
    s_bar /= 16;
    ds_bar /= 4;
    c.s_bar.push_back(s_bar);
    c.ds_bar.push_back(ds_bar);
    c.s_cor.push_back(ds_bar + std::abs(s_bar));
  }
  return c;
}

void check_naive_equals_fast() {
  const std::vector<double> y = series(1000);
  const driftflow::CcCurves a = naive_statistics(y, 20);
  const driftflow::CcCurves b = driftflow::CcEstimate::statistics(y, 20);
  double worst = 0;
  for (std::size_t i = 0; i < a.s_bar.size(); ++i) {
    worst = std::max({worst, std::abs(a.s_bar[i] - b.s_bar[i]), std::abs(a.ds_bar[i] - b.ds_bar[i]),
                      std::abs(a.s_cor[i] - b.s_cor[i])});
  }
  if (!(worst <= 1e-12)) {
    std::fprintf(stderr, "naive and fast C-C statistics differ by %g\n", worst);
    std::exit(1);
  }
}

// Pair distances the statistics visit: for each lag t and subseries, M(M-1)/2 pairs at m = 5's
// M (the carried distance serves every m and radius of a pair).
double pairs(std::size_t N, int t_max) {
  double p = 0;
  for (int t = 1; t <= t_max; ++t) {
    const double ns = static_cast<double>(N / static_cast<std::size_t>(t));
    p += t * ns * (ns - 1) / 2;
  }
  return p;
}

void BM_CcStatistics(benchmark::State& st) {
  const std::size_t N = static_cast<std::size_t>(st.range(0));
  const int t_max = static_cast<int>(st.range(1));
  const int threads = static_cast<int>(st.range(2));
  const std::vector<double> y = series(N);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  for (auto _ : st) benchmark::DoNotOptimize(driftflow::CcEstimate::statistics(y, t_max));
  st.counters["pairs/s"] =
      benchmark::Counter(pairs(N, t_max), benchmark::Counter::kIsIterationInvariantRate);
  st.counters["threads"] = threads;
}

void BM_CcNaive(benchmark::State& st) {
  const std::size_t N = static_cast<std::size_t>(st.range(0));
  const int t_max = static_cast<int>(st.range(1));
  const std::vector<double> y = series(N);
  for (auto _ : st) benchmark::DoNotOptimize(naive_statistics(y, t_max));
  st.counters["pairs/s"] =
      benchmark::Counter(pairs(N, t_max), benchmark::Counter::kIsIterationInvariantRate);
}

// AKF-PSR per sample: the filter fitted on a prior of n_max values, then fed the series.
void BM_AkfPsr(benchmark::State& st) {
  const int m = static_cast<int>(st.range(0));
  const std::size_t n_max = static_cast<std::size_t>(st.range(1));
  // search: 0 our KD-tree, 1 nanoflann's, 2 the scan of every point.
  const auto search = static_cast<driftflow::NeighbourSearch>(st.range(2));
  const std::vector<double> y = series(n_max + 20000);
  driftflow::AkfPsrOptions o;
  static_cast<driftflow::AkfParams&>(o) = driftflow::paper_filter();
  o.m = m;
  o.tau = 2;
  o.search = search;
  driftflow::AkfPsr f(std::span<const double>(y).subspan(0, n_max), o);
  if (search != driftflow::NeighbourSearch::kdtree) {
    // Same outputs, bit for bit, as our KD-tree over the first 1,000 samples (then start over).
    driftflow::AkfPsrOptions ok = o;
    ok.search = driftflow::NeighbourSearch::kdtree;
    driftflow::AkfPsr ref(std::span<const double>(y).subspan(0, n_max), ok);
    for (std::size_t i = n_max; i < n_max + 1000; ++i) {
      if (f.update(y[i]) != ref.update(y[i])) {
        st.SkipWithError("outputs differ from the KD-tree's");
        return;
      }
    }
    f = driftflow::AkfPsr(std::span<const double>(y).subspan(0, n_max), o);
  }
  std::size_t k = n_max;
  for (auto _ : st) {
    benchmark::DoNotOptimize(f.update(y[k]));
    if (++k == y.size()) k = n_max;
  }
  st.SetItemsProcessed(st.iterations());
  st.SetLabel(std::string(driftflow::neighbour_params::search_choices[st.range(2)]));
}

// The real recordings: the shipped MPU-6050 file and, when the shared data set is beside the
// checkout (or at $DRIFTFLOW_SHARED), its static recordings. A recording absent is not
// registered, and main() says so.
struct Recording {
  std::string name, path;
  std::vector<std::string> columns;
};

std::vector<Recording> recordings() {
  std::vector<Recording> all = {{"mpu6050", bench_paths::mpu6050, {"gx_lsb", "gy_lsb", "gz_lsb"}}};
  const char* env = std::getenv("DRIFTFLOW_SHARED");
  const std::string shared = env ? env : bench_paths::shared;
  const std::string adis = shared + "/data/adis16405_smac_imudata/";
  const std::vector<Recording> more = {
      {"adis16405_imu1",
       adis + "adis16405_imu1_static_first320000.csv",
       {"gx_dps", "gy_dps", "gz_dps"}},
      {"adis16405_imu2",
       adis + "adis16405_imu2_static_first320000.csv",
       {"gx_dps", "gy_dps", "gz_dps"}},
      {"memsense_rec00",
       shared + "/data/memsense_ansfl_rapidgyrocal/memsense_test_rec00.csv",
       {"ch0_dps", "ch1_dps", "ch2_dps"}}};
  for (const Recording& r : more) {
    if (std::filesystem::exists(r.path)) {
      all.push_back(r);
    } else {
      std::fprintf(stderr,
                   "driftflow_bench: %s not found: its BM_RealStep, BM_RealSearch and "
                   "BM_RealCrossover rows are "
                   "skipped\n",
                   r.path.c_str());
    }
  }
  return all;
}

// One column of a CSV with a header line, by name.
std::vector<double> read_column(const std::string& path, const std::string& column) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  std::size_t index = 0, at = 0;
  for (std::size_t start = 0;; ++at) {
    const std::size_t end = line.find(',', start);
    if (line.substr(start, end - start) == column) {
      index = at;
      break;
    }
    if (end == std::string::npos) {
      std::fprintf(stderr, "driftflow_bench: %s has no column %s\n", path.c_str(), column.c_str());
      std::exit(1);
    }
    start = end + 1;
  }
  std::vector<double> y;
  while (std::getline(f, line)) {
    std::size_t start = 0;
    for (std::size_t k = 0; k < index; ++k) start = line.find(',', start) + 1;
    y.push_back(std::strtod(line.c_str() + start, nullptr));
  }
  return y;
}

// The options of BM_RealStep and BM_RealSearch: the paper's filter, st.range(0) the search.
driftflow::CompensatorOptions real_options(const benchmark::State& st) {
  driftflow::CompensatorOptions o;
  static_cast<driftflow::AkfParams&>(o) = driftflow::paper_filter();
  o.search = static_cast<driftflow::NeighbourSearch>(st.range(0));
  return o;
}

// The label of a real lane's row, less its search: the lane (`lane` the recording's column, or
// more) and the tau and m the C-C method chose. scripts/step-parts.sh and crossover.sh read it.
std::string lane_label(const Recording& rec, const std::string& lane,
                       const driftflow::Compensator& c) {
  return rec.name + ":" + lane + " tau " + std::to_string(c.tau()) + " m " + std::to_string(c.m());
}

// A label's last word: the search's name, as YAML spells it.
std::string search_name(driftflow::NeighbourSearch search) {
  return std::string(driftflow::neighbour_params::search_choices[static_cast<int>(search)]);
}

// Times one push of y[k] and one query of its l nearest per iteration, after the first `prefix`
// values of y are pushed untimed; k runs from prefix to the end of y, then starts there again.
void time_queries(benchmark::State& st, driftflow::AnyNeighbourModel& model,
                  const std::vector<double>& y, std::size_t prefix, int l) {
  std::visit(
      [&](auto& nm) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(nm)>, std::monostate>) {
          for (std::size_t i = 0; i < prefix; ++i) nm.push(y[i]);
          std::size_t k = prefix;
          for (auto _ : st) {
            nm.push(y[k]);
            benchmark::DoNotOptimize(nm.nearest(l).data());
            if (++k == y.size()) k = prefix;
          }
          // The scan's float64 checks per query (docs/PERFORMANCE.md, "The integer pass").
          if (nm.search() == driftflow::NeighbourSearch::scan) {
            st.counters["candidates"] =
                static_cast<double>(nm.scan_candidates()) / static_cast<double>(st.iterations());
          }
        }
      },
      model);
  st.SetItemsProcessed(st.iterations());
}

// One sample of a real lane, the whole chain of a Compensator: the prior (5,000 samples) clipped
// and normalised, tau and m by the C-C method, then AKF-PSR on the rest of the recording
// (repeated), in the paper's filter (transition paper, adaptive none: every sample searches).
// search: 0 the KD-tree (0.1.0's search), 3 the scan, 4 auto (the default). The label gives the
// lane and the tau and m chosen; the outputs of the first 1,000 samples must equal the
// KD-tree's, or the row fails.
void BM_RealStep(benchmark::State& st, const Recording& rec, const std::string& column) {
  const std::vector<double> y = read_column(rec.path, column);
  const driftflow::CompensatorOptions o = real_options(st);
  auto fitted = [&](driftflow::NeighbourSearch search) {
    driftflow::CompensatorOptions oo = o;
    oo.search = search;
    driftflow::Compensator c(oo);
    for (int i = 0; i < oo.n_min; ++i) c.push(y[static_cast<std::size_t>(i)]);
    return c;
  };
  const auto n_min = static_cast<std::size_t>(o.n_min);
  if (y.size() < n_min + 1000) {
    st.SkipWithError("recording too short");
    return;
  }
  driftflow::Compensator c = fitted(o.search);
  {
    driftflow::Compensator ref = fitted(driftflow::NeighbourSearch::kdtree);
    driftflow::Compensator same = fitted(o.search);
    for (std::size_t i = n_min; i < n_min + 1000; ++i) {
      if (same.push(y[i]) != ref.push(y[i])) {
        st.SkipWithError("outputs differ from the KD-tree's");
        return;
      }
    }
  }
  std::size_t k = n_min;
  for (auto _ : st) {
    benchmark::DoNotOptimize(c.push(y[k]));
    if (++k == y.size()) k = n_min;
  }
  st.SetItemsProcessed(st.iterations());
  st.SetLabel(lane_label(rec, column, c) + " " + search_name(o.search));
}

// What BM_RealSearch and BM_RealCrossover feed their model, computed once per lane (and search,
// n_max, motion): Google Benchmark calls a benchmark several times per repetition, and the run
// over the lane (0.3-1 s) is not timed.
struct SearchInput {
  std::vector<double> stored;  // the values the step's filter stores, in order
  std::size_t n_min = 0;       // the prior window's length, pushed before timing
  driftflow::AkfPsrOptions akf;
  std::string lane;   // lane_label's
  std::string error;  // why the lane cannot be timed, or empty
};

// `o`: the filter's options. `motion_rate`: 0 for the lane as recorded, else its sample rate
// (Hz), and the motion of motion::mixed_scenario is added after the prior window (turns, slow
// rates and sinusoids on the real resting noise, the scenario's std the prior's).
SearchInput search_input(const driftflow::CompensatorOptions& o, const Recording& rec,
                         const std::string& column, double motion_rate = 0) {
  SearchInput in;
  std::vector<double> y = read_column(rec.path, column);
  driftflow::Compensator c(o);
  const auto n_min = static_cast<std::size_t>(o.n_min);
  if (y.size() < std::max<std::size_t>(n_min, static_cast<std::size_t>(o.n_max)) + 1000) {
    in.error = "recording too short";
    return in;
  }
  if (motion_rate > 0) {
    const std::span<const double> prior(y.data(), n_min);
    const auto s =
        driftflow::motion::mixed_scenario(motion_rate, driftflow::sample_std(prior),
                                          static_cast<double>(y.size() - n_min) / motion_rate);
    for (std::size_t i = 0; i < s.truth.size() && n_min + i < y.size(); ++i)
      y[n_min + i] += s.truth[i];
  }
  for (std::size_t i = 0; i < y.size(); ++i) {
    // A missing sample would make the filter store its prediction, not the NaN push() returns.
    if (!std::isfinite(y[i])) {
      in.error = "the lane holds a non-finite sample: its stored values are not its outputs";
      return in;
    }
    const double out = c.push(y[i]);
    if (i + 1 == n_min) {
      for (std::size_t k = 0; k < n_min; ++k)
        in.stored.push_back(c.normaliser()->forward(c.clip()->clamp(y[k])));
    } else if (i >= n_min) {
      in.stored.push_back(c.normaliser()->forward(out));
    }
  }
  in.n_min = n_min;
  in.akf = c.akf()->options();
  in.lane = lane_label(rec, column + (motion_rate > 0 ? " with motion" : ""), c);
  return in;
}

// Times `search` on `in`'s lane (BM_RealSearch, BM_RealCrossover): the first `prefix` stored
// values pushed untimed, then a push and a query per iteration.
void time_search(benchmark::State& st, const SearchInput& in, driftflow::NeighbourSearch search,
                 std::size_t prefix) {
  if (!in.error.empty()) {
    st.SkipWithError(in.error.c_str());
    return;
  }
  const driftflow::AkfPsrOptions& ao = in.akf;
  driftflow::AnyNeighbourModel model =
      driftflow::make_neighbour_model(ao.m, ao.tau, ao.n_max, ao.theiler, search);
  time_queries(st, model, in.stored, prefix, ao.l);
  st.SetLabel(in.lane + " " + search_name(search));
}

// The search of BM_RealStep alone, per sample, on the same lane: BM_RealStep less this is what
// the step spends outside its search (the filter, the rule, the stores), which is where m = 5
// and m = 2 differ before any search (scripts/step-parts.sh). The model is the one the step's
// filter builds (m, tau, n_max, the Theiler window and l as the C-C method and the defaults
// choose them), fed as the filter feeds its own: the prior window clamped and normalised, then
// what the filter stores, the lane's outputs normalised (computed by running the Compensator
// over the lane before timing; the library is the step's up to the rounding of normalising
// them again). search: as BM_RealStep.
void BM_RealSearch(benchmark::State& st, const Recording& rec, const std::string& column) {
  // One thread calls the benchmarks, one at a time.
  static std::map<std::string, SearchInput> cache;
  const std::string key = rec.path + "\n" + column + "\n" + std::to_string(st.range(0));
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, search_input(real_options(st), rec, column)).first;
  // The whole prior first: n_max >= n_min (the Compensator's options require it).
  time_search(st, it->second, real_options(st).search, it->second.n_min);
}

// Where `search: auto` should hand over from the scan to the KD-tree, on real lanes
// (scripts/crossover.sh, beside BM_AkfPsr's synthetic series): the search alone per sample, as
// BM_RealSearch, with n_max st.range(0) and the store full (the first n_max stored values
// pushed untimed). search st.range(1): 0 the KD-tree, 3 the scan. Each run times the same
// window of samples from n_max on, whichever the search (kCrossoverWindow iterations, set where
// it is registered): on the lane with motion, both searches meet the same turns. The step is its
// search plus what the filter does besides, the same for either search, so the two steps are
// equal where the two searches are: the crossover of the searches is the steps'. `motion_rate` > 0:
// the lane with motion added (search_input), in the paper's filter, which stores every output: the
// turns put values far beyond the prior's range into the store, where the integer pass gives
// way to the float32 pass (docs/PERFORMANCE.md, "The integer pass").
void BM_RealCrossover(benchmark::State& st, const Recording& rec, const std::string& column,
                      double motion_rate) {
  // The stored values are the same for every search (exact, ties older first): computed once per
  // lane and n_max, with auto, the fastest. One thread calls the benchmarks, one at a time.
  static std::map<std::string, SearchInput> cache;
  const int n_max = static_cast<int>(st.range(0));
  const auto search = static_cast<driftflow::NeighbourSearch>(st.range(1));
  const std::string key =
      rec.path + "\n" + column + "\n" + std::to_string(n_max) + "\n" + std::to_string(motion_rate);
  auto it = cache.find(key);
  if (it == cache.end()) {
    driftflow::CompensatorOptions o;
    static_cast<driftflow::AkfParams&>(o) = driftflow::paper_filter();
    o.n_max = n_max;
    it = cache.emplace(key, search_input(o, rec, column, motion_rate)).first;
  }
  time_search(st, it->second, search, static_cast<std::size_t>(n_max));
}

// The samples each BM_RealCrossover run times, from n_max on: 50,000 (500 s of the ADIS16405's
// 100 Hz, so several of the mixed scenario's turns), 2,000 in short mode.
constexpr benchmark::IterationCount kCrossoverWindow = 50000, kCrossoverWindowShort = 2000;

// The neighbour search alone, per sample (push a value, query its l = 2m + 2 nearest), for the
// floor in docs/PERFORMANCE.md: m, n_max, search as BM_AkfPsr.
void BM_Search(benchmark::State& st) {
  const int m = static_cast<int>(st.range(0));
  const int n_max = static_cast<int>(st.range(1));
  const auto search = static_cast<driftflow::NeighbourSearch>(st.range(2));
  const std::vector<double> y = series(static_cast<std::size_t>(n_max) + 20000);
  driftflow::AnyNeighbourModel model = driftflow::make_neighbour_model(m, 2, n_max, 0, search);
  time_queries(st, model, y, static_cast<std::size_t>(n_max), 2 * m + 2);
  st.SetLabel(std::string(driftflow::neighbour_params::search_choices[st.range(2)]));
}

#if defined(__x86_64__)
// An experiment for docs/PERFORMANCE.md ("A first pass whose cost does not grow with m"), not a
// search the library has: the scan's first pass as it would be if each query's float32
// distances were kept and updated from those of the query tau samples before, which shares
// m - 1 coordinates with it. Stored at position p = i - t (point i, query t), the distance of
// point i to query t sits where that of point i - tau to query t - tau did:
//
//   D_t(i) = D_{t-tau}(i - tau) - (v_{i-tau} - v_{t-tau})^2 + (v_{i+(m-1)tau} - v_{t+(m-1)tau})^2
//
// so the update is in place and aligned: per 16 points a load and a store of D, two unaligned
// loads of the values, two differences, a negated multiply-add and a multiply-add, whatever m.
// Then the same lane and run minima as the first pass. What it leaves out, so what it times is
// a floor of such a pass: the tau newest points computed directly, a full pass now and then to
// bound the float32 error that the updates accumulate, and keeping one D per residue of t mod
// tau (here one, updated again and again).
__attribute__((target("avx512f"))) void sliding_minima(const float* v, int tau, int m,
                                                       std::size_t n, float* d, float a, float b,
                                                       float* lanes, float* runs) {
  const __m512 av = _mm512_set1_ps(a), bv = _mm512_set1_ps(b);
  const auto back = static_cast<std::size_t>(tau);
  const auto span = static_cast<std::size_t>((m - 1) * tau);
  constexpr std::size_t kRun = 64;  // ScanIndex::kRun
  for (std::size_t j = 0; j < n; j += kRun) {
    __m512 low = _mm512_set1_ps(std::numeric_limits<float>::infinity());
    for (std::size_t r = j; r < j + kRun; r += 16) {
      const __m512 x = _mm512_sub_ps(_mm512_loadu_ps(v + r - back), av);
      const __m512 y = _mm512_sub_ps(_mm512_loadu_ps(v + r + span), bv);
      const __m512 s = _mm512_fmadd_ps(y, y, _mm512_fnmadd_ps(x, x, _mm512_load_ps(d + r)));
      _mm512_store_ps(d + r, s);
      low = _mm512_mask_min_ps(low, 0xffff, s, low);
    }
    const __m512d both = _mm512_castps_pd(low);
    const __m256 folded = _mm256_min_ps(
        _mm256_castpd_ps(_mm512_mask_extractf64x4_pd(_mm256_setzero_pd(), 0xf, both, 0)),
        _mm256_castpd_ps(_mm512_mask_extractf64x4_pd(_mm256_setzero_pd(), 0xf, both, 1)));
    _mm256_storeu_ps(lanes + 8 * (j / kRun), folded);
  }
  for (std::size_t r = 0; r < n / kRun; ++r)
    runs[r] = *std::min_element(lanes + 8 * r, lanes + 8 * r + 8);
}

// A second experiment for docs/PERFORMANCE.md ("An integer first pass"): the first pass on the
// values rounded to integers of at most 13 bits, where a point's squared distance |Y|^2 - 2 Q.Y
// + |Q|^2 is exact in int32 (no rounding, so no cancellation error: the one error is the
// rounding of the values, at most sqrt(m) grid steps on the distance itself). w[i] packs the
// pair (y_i, y_{i+tau}) into one 32-bit word, so coordinates 2p and 2p + 1 of P_i are
// w[i + 2p tau] and one VNNI multiply-add (vpdpwssd) takes two coordinates of 16 points; s[i] =
// |Y_i|^2; qw[p] the pair (-2 Q_2p, -2 Q_2p+1) (0 past the last coordinate); qn = |Q|^2. Then
// the same lane and run minima as the first pass (non-negative integers order as their bit
// patterns do, as the float32 distances do). This one loads the pairs of w[i + 2p tau] from
// where they start, a load that crosses a cache line at every start off a multiple of 16
// words; the library's integer pass (detail::minima_int, BM_FirstPass kind 3) takes them by
// permutes from aligned vectors instead.
template <int P>
__attribute__((target("avx512f,avx512vnni,avx2"))) void unaligned_integer_minima(
    const std::int32_t* w, const std::int32_t* s, int tau, std::size_t n, const std::int32_t* qw,
    std::int32_t qn, std::int32_t* lanes, std::int32_t* runs) {
  __m512i q[P];
  for (int p = 0; p < P; ++p) q[p] = _mm512_set1_epi32(qw[p]);
  const __m512i qnv = _mm512_set1_epi32(qn);
  constexpr std::size_t kRun = 64;  // ScanIndex::kRun
  for (std::size_t j = 0; j < n; j += kRun) {
    __m512i low = _mm512_set1_epi32(std::numeric_limits<std::int32_t>::max());
    for (std::size_t r = j; r < j + kRun; r += 16) {
      __m512i acc = _mm512_add_epi32(_mm512_load_si512(s + r), qnv);
      for (int p = 0; p < P; ++p) {
        acc = _mm512_dpwssd_epi32(
            acc, _mm512_loadu_si512(w + r + static_cast<std::size_t>(2 * p * tau)), q[p]);
      }
      low = _mm512_mask_min_epi32(low, 0xffff, acc, low);  // masked: see sliding_minima
    }
    const __m256i folded =
        _mm256_min_epi32(_mm512_mask_extracti64x4_epi64(_mm256_setzero_si256(), 0xf, low, 0),
                         _mm512_mask_extracti64x4_epi64(_mm256_setzero_si256(), 0xf, low, 1));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(lanes + 8 * (j / kRun)), folded);
  }
  for (std::size_t r = 0; r < n / kRun; ++r)
    runs[r] = *std::min_element(lanes + 8 * r, lanes + 8 * r + 8);
}

// The first pass alone on n float32 values (the golden series, normalised), tau 3, at m =
// st.range(1). st.range(0), the kind: 0 the library's float32 pass (detail::minima, the kernel
// it chooses); 1 the update above; 2 the integer pass above, with unaligned loads; 3 the
// library's integer pass (detail::minima_int). n is a whole number of runs (4,992 for "5,000"),
// so none has a tail.
void BM_FirstPass(benchmark::State& st) {
  const bool sliding = st.range(0) == 1, integer = st.range(0) >= 2, library_int = st.range(0) == 3;
  const int m = static_cast<int>(st.range(1)), tau = 3;
  const auto n = static_cast<std::size_t>(st.range(2)) / 64 * 64;
  const std::vector<double> y = series(n + 64);
  // v[-tau] is the first value: the update reads v_{i - tau} for i = 0.
  std::vector<float> store(n + 64 + 16);
  for (std::size_t i = 0; i < n + 64; ++i) store[i] = static_cast<float>(y[i]);
  const float* v = store.data() + tau;
  alignas(64) static float d[100000];
  std::vector<float> lanes(8 * (n / 64 + 1)), runs(n / 64 + 1);
  const float q[5] = {0.1f, -0.2f, 0.3f, -0.1f, 0.05f};
  // The integer passes' inputs: the values on a grid of 4,095 steps per unit (the series is
  // normalised to [-1, 1]), the pairs, the norms, the query (its grid coordinates for the
  // library's, its pairs and |Q|^2 for the experiment).
  alignas(64) static std::int32_t w[100000], norms[100000];
  std::int32_t qw[3] = {0, 0, 0}, qn = 0, qgrid[5] = {};
  std::vector<std::int32_t> ilanes(lanes.size()), iruns(runs.size());
  if (integer) {
    const auto grid = [](double x) { return static_cast<std::int32_t>(std::lround(x * 4095)); };
    for (std::size_t i = 0; i < n + 16; ++i) {  // w[n, n + 16): the last vector's neighbour
      const auto lo = static_cast<std::uint16_t>(grid(y[i]));
      const auto hi = static_cast<std::uint16_t>(grid(y[i + tau]));
      w[i] = static_cast<std::int32_t>(static_cast<std::uint32_t>(lo) |
                                       (static_cast<std::uint32_t>(hi) << 16));
      norms[i] = 0;
      for (int k = 0; k < m; ++k) {
        const std::int32_t c = grid(y[i + static_cast<std::size_t>(k * tau)]);
        norms[i] += c * c;
      }
    }
    for (int k = 0; k < m; ++k) {
      const std::int32_t c = grid(q[k]);
      qgrid[k] = c;
      qn += c * c;
      const auto half = static_cast<std::uint32_t>(static_cast<std::uint16_t>(-2 * c));
      qw[k / 2] |= static_cast<std::int32_t>(k % 2 == 0 ? half : half << 16);
    }
  }
  for (std::size_t i = 0; i < n; ++i) d[i] = 1.0f;
  // The same values at every call, so each kept distance moves by the same amount per call: over
  // a run's calls they stay finite and far from subnormal, whose arithmetic would be slow.
  const auto integer_pass = [&] {
    namespace detail = driftflow::detail;
    float* const fl = lanes.data();
    float* const fr = runs.data();
    std::int32_t* const l = ilanes.data();
    std::int32_t* const r = iruns.data();
    if (library_int) {
      if (m == 2) detail::minima_int<2>(w, norms, tau, n, 0, qgrid, fl, fr);
      if (m == 3) detail::minima_int<3>(w, norms, tau, n, 0, qgrid, fl, fr);
      if (m == 4) detail::minima_int<4>(w, norms, tau, n, 0, qgrid, fl, fr);
      if (m == 5) detail::minima_int<5>(w, norms, tau, n, 0, qgrid, fl, fr);
    } else if (m <= 2) {
      unaligned_integer_minima<1>(w, norms, tau, n, qw, qn, l, r);
    } else if (m <= 4) {
      unaligned_integer_minima<2>(w, norms, tau, n, qw, qn, l, r);
    } else {
      unaligned_integer_minima<3>(w, norms, tau, n, qw, qn, l, r);
    }
  };
  if (integer) {  // what it times is the work: each run's minimum, against the definition
    integer_pass();
    const auto grid = [](double x) { return std::lround(x * 4095); };
    for (std::size_t run = 0; run < n / 64; ++run) {
      long low = std::numeric_limits<long>::max();
      for (std::size_t i = 64 * run; i < 64 * run + 64; ++i) {
        long sum = 0;
        for (int k = 0; k < m; ++k) {
          const long diff = grid(q[k]) - grid(y[i + static_cast<std::size_t>(k * tau)]);
          sum += diff * diff;
        }
        low = std::min(low, sum);
      }
      // The library's minima are float32s rounded up: the least float32 no less than low.
      auto up = static_cast<float>(low);
      if (static_cast<double>(up) < static_cast<double>(low))
        up = std::nextafter(up, std::numeric_limits<float>::infinity());
      if (library_int ? runs[run] != up : low != iruns[run]) {
        st.SkipWithError("the integer pass's minima are not the distances' minima");
        return;
      }
    }
  }
  for (auto _ : st) {
    if (integer) {
      integer_pass();
      benchmark::DoNotOptimize(iruns.data());
      benchmark::DoNotOptimize(runs.data());
    } else if (sliding) {
      sliding_minima(v, tau, m, n, d, 0.1f, 0.1f, lanes.data(), runs.data());
    } else if (m == 2) {
      driftflow::detail::minima<2>(v, tau, n, q, lanes.data(), runs.data());
    } else if (m == 3) {
      driftflow::detail::minima<3>(v, tau, n, q, lanes.data(), runs.data());
    } else if (m == 4) {
      driftflow::detail::minima<4>(v, tau, n, q, lanes.data(), runs.data());
    } else {
      driftflow::detail::minima<5>(v, tau, n, q, lanes.data(), runs.data());
    }
    benchmark::DoNotOptimize(runs.data());
    benchmark::ClobberMemory();
  }
  st.SetLabel(library_int ? "integer, the library's"
              : integer   ? "integer, unaligned loads"
              : sliding   ? "update"
                          : "direct");
}

// The core's clock: a chain of dependent integer additions runs at one per cycle on every x86
// core of the last decade, so additions per second are cycles per second. The counter GHz
// turns the floor's cycles into seconds on the machine at hand (a KVM guest shows no turbo).
void BM_CpuClock(benchmark::State& st) {
  std::uint64_t x = 0;
  for (auto _ : st) {
    for (int i = 0; i < 100000; ++i) asm volatile("add $1, %0" : "+r"(x));
  }
  benchmark::DoNotOptimize(x);
  st.counters["GHz"] = benchmark::Counter(1e5 * 1e-9 * static_cast<double>(st.iterations()),
                                          benchmark::Counter::kIsRate);
}
#endif

// 2-D points for nanoflann's adaptor interface.
struct Cloud {
  std::vector<std::array<double, 2>> pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(std::uint32_t i, std::size_t d) const { return pts[i][d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

// The floor of an exact neighbour search: 6 nearest neighbours among n fixed 2-D phase
// points (m 2, tau 2) in ONE static tree, ours (0) or nanoflann's (1), the queries the next
// phase points of the series. An AKF-PSR step searches several such trees (its library
// changes every sample) and does the rest of the filter besides.
void BM_TreeQuery(benchmark::State& st) {
  const bool nano = st.range(0) != 0;
  const auto n = static_cast<std::size_t>(st.range(1));
  const std::vector<double> y = series(n + 20000);
  Cloud cloud;
  for (std::size_t i = 0; i + 2 < y.size(); ++i) cloud.pts.push_back({y[i], y[i + 2]});
  const std::vector<std::array<double, 2>> queries(cloud.pts.begin() + static_cast<long>(n),
                                                   cloud.pts.end());
  cloud.pts.resize(n);
  driftflow::Neighbour out[6];
  std::size_t q = 0;
  double sum = 0;
  if (nano) {
    using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>,
                                                     Cloud, 2, std::uint32_t>;
    Tree tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(8));
    std::uint32_t idx[6];
    double d2[6];
    for (auto _ : st) {
      nanoflann::KNNResultSet<double, std::uint32_t> rs(6);
      rs.init(idx, d2);
      tree.findNeighbors(rs, queries[q].data(), nanoflann::SearchParams());
      sum += d2[5];
      if (++q == queries.size()) q = 0;
    }
  } else {
    driftflow::detail::KdTree<2> tree;
    tree.build(0, n, [&](std::size_t i) { return cloud.pts[i].data(); });
    for (auto _ : st) {
      driftflow::detail::KnnSet set(out, 6, 0, n);
      tree.search(queries[q].data(), set, 0, n);
      sum += out[5].dist2;
      if (++q == queries.size()) q = 0;
    }
  }
  benchmark::DoNotOptimize(sum);
  st.SetLabel(nano ? "nanoflann" : "kdtree");
}

// Memory per lane: heap bytes in use (glibc's mallinfo2) after 16 filters of dimension m and
// store n_max have each run 2 n_max samples past their prior, divided by 16. Not a time: the
// figure is the counter bytes_per_lane.
void BM_LaneMemory(benchmark::State& st) {
  const int m = static_cast<int>(st.range(0));
  const std::size_t n_max = static_cast<std::size_t>(st.range(1));
  const std::vector<double> y = series(3 * n_max);
  double bytes = 0;
  for (auto _ : st) {
    const std::size_t before = mallinfo2().uordblks;
    std::vector<driftflow::AkfPsr> lanes;
    lanes.reserve(16);
    driftflow::AkfPsrOptions o;
    o.m = m;
    o.tau = 2;
    for (int k = 0; k < 16; ++k) {
      lanes.emplace_back(std::span<const double>(y).subspan(0, n_max), o);
      for (std::size_t i = n_max; i < y.size(); ++i)
        benchmark::DoNotOptimize(lanes.back().update(y[i]));
    }
    bytes = static_cast<double>(mallinfo2().uordblks - before) / 16;
  }
  st.counters["bytes_per_lane"] = bytes;
  st.counters["bytes_per_value"] = bytes / static_cast<double>(n_max);
}

void BM_Ar1Kalman(benchmark::State& st) {
  const std::vector<double> y = series(25000);
  driftflow::Ar1Kalman f =
      driftflow::Ar1Kalman::from_prior(std::span<const double>(y).subspan(0, 5000));
  std::size_t k = 5000;
  for (auto _ : st) {
    benchmark::DoNotOptimize(f.update(y[k]));
    if (++k == y.size()) k = 5000;
  }
  st.SetItemsProcessed(st.iterations());
}

// Lanes in parallel: one `driftflow run` pipeline in-process over a CSV of `lanes` columns (the
// series shifted per lane), tau and m given (so no C-C estimate), the csv sink writing every
// row; samples per second over all lanes, file parsing and writing included.
void BM_Lanes(benchmark::State& st) {
  const int lanes = static_cast<int>(st.range(0));
  const int threads = static_cast<int>(st.range(1));
  const int rows = std::max(2000, (g_short ? 16000 : 256000) / lanes);
  const std::vector<double> y = series(static_cast<std::size_t>(rows) + 37 * lanes);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("driftflow-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "lanes.csv");
    f << "t_s";
    for (int k = 0; k < lanes; ++k) f << ",l" << k;
    f << "\n";
    char buf[32];
    for (int i = 0; i < rows; ++i) {
      f << i * 0.01;
      for (int k = 0; k < lanes; ++k) {
        std::snprintf(buf, sizeof buf, ",%.6f", y[static_cast<std::size_t>(i + 37 * k)]);
        f << buf;
      }
      f << "\n";
    }
  }
  const std::string yaml =
      "pipeline: lanes\nprior: 500\nsources: [{type: file, path: lanes.csv}]\n"
      "stages: [{type: outlier_clip}, {type: normalise}, {type: neighbours, tau: 2, m: 2}, "
      "{type: akf, transition: paper, adaptive: none}]\nsinks: [{type: csv, path: out.csv}]\n";
  const driftflow::PipelineSpec spec = driftflow::load_pipeline_text(
      yaml, (dir / "p.yaml").string(), dir, driftflow::builtin_stages());
  driftflow::RunOptions o;
  o.threads = threads;
  for (auto _ : st) {
    const driftflow::RunSummary s = driftflow::run_pipeline(spec, o);
    if (s.status != driftflow::RunSummary::Status::complete) {
      st.SkipWithError(s.error.c_str());
      break;
    }
  }
  std::filesystem::remove_all(dir);
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(rows) * lanes);
  st.counters["lanes"] = lanes;
  st.counters["threads"] = threads;
}

void register_all() {
  const int all = static_cast<int>(std::max<std::size_t>(
      1, tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
  const long n = g_short ? 1000 : 5000, t_max = g_short ? 20 : 200;
  for (int threads : {1, all}) {
    benchmark::RegisterBenchmark("BM_CcStatistics", BM_CcStatistics)
        ->Args({n, t_max, threads})
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    if (all == 1) break;
  }
  benchmark::RegisterBenchmark("BM_CcNaive", BM_CcNaive)
      ->Args({n, g_short ? 20 : 200})
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1);
  for (int m : {2, 3, 4, 5}) {
    for (long n_max : g_short ? std::vector<long>{1000}
                              : std::vector<long>{1000, 5000, 10000, 20000, 50000, 100000}) {
      for (int search : {0, 1, 2, 3}) {
        // nanoflann's tree and the scan of every point only where they are cheap enough to show;
        // 100,000 for where auto's crossover lies (m 4 and 5: the KD-tree and the scan).
        if (search == 1 && n_max > 20000) continue;
        if (search == 2 && (n_max > 20000 || m == 4)) continue;
        if (n_max > 50000 && (m < 4 || search == 1 || search == 2)) continue;
        benchmark::RegisterBenchmark("BM_AkfPsr", BM_AkfPsr)
            ->Args({m, n_max, search})
            ->Unit(benchmark::kMicrosecond)
            ->ArgNames({"m", "n_max", "search"});
      }
    }
  }
  benchmark::RegisterBenchmark("BM_Ar1Kalman", BM_Ar1Kalman)->Unit(benchmark::kNanosecond);
  const std::vector<Recording> real = recordings();  // once: it says which are missing
  for (const Recording& rec : real) {
    for (const std::string& column : rec.columns) {
      for (int search : {0, 3, 4}) {
        benchmark::RegisterBenchmark(("BM_RealStep/" + rec.name + "/" + column).c_str(),
                                     BM_RealStep, rec, column)
            ->Arg(search)
            ->ArgName("search")
            ->Unit(benchmark::kMicrosecond);
      }
      benchmark::RegisterBenchmark(("BM_RealSearch/" + rec.name + "/" + column).c_str(),
                                   BM_RealSearch, rec, column)
          ->Arg(4)
          ->ArgName("search")
          ->Unit(benchmark::kMicrosecond);
      if (g_short) break;
    }
    if (g_short) break;
  }
  // The crossover on real lanes (scripts/crossover.sh): the ADIS16405's lanes at m = 5, 2 and 3
  // (imu1 gx and gy, imu2 gx; none of the shared data's long static lanes is at m = 4), and
  // imu1 gx with motion added. 320,000 rows: the store full at n_max 100,000 leaves 220,000 to
  // time. Short: one lane, one size, for the benchmark to run at all.
  const std::vector<std::tuple<std::string, std::string, double>> crossover_lanes = {
      {"adis16405_imu1", "gx_dps", 0.0},
      {"adis16405_imu1", "gy_dps", 0.0},
      {"adis16405_imu2", "gx_dps", 0.0},
      {"adis16405_imu1", "gx_dps", 100.0}};  // 100 Hz, the recording's rate (PROVENANCE.md)
  for (const Recording& rec : real) {
    for (const auto& [name, column, motion_rate] : crossover_lanes) {
      if (name != rec.name || (g_short && motion_rate == 0)) continue;
      for (long n_max :
           g_short ? std::vector<long>{10000} : std::vector<long>{10000, 20000, 50000, 100000}) {
        for (int search : {0, 3}) {
          benchmark::RegisterBenchmark(
              ("BM_RealCrossover/" + rec.name + "/" + column + (motion_rate > 0 ? "+motion" : ""))
                  .c_str(),
              BM_RealCrossover, rec, column, motion_rate)
              ->Args({n_max, search})
              ->ArgNames({"n_max", "search"})
              ->Iterations(g_short ? kCrossoverWindowShort : kCrossoverWindow)
              ->Unit(benchmark::kMicrosecond);
        }
      }
    }
  }
  for (int m : {2, 3, 4, 5}) {
    for (long n_max : g_short ? std::vector<long>{1000} : std::vector<long>{1000, 5000, 20000}) {
      for (int search : {0, 3}) {
        benchmark::RegisterBenchmark("BM_Search", BM_Search)
            ->Args({m, n_max, search})
            ->ArgNames({"m", "n_max", "search"})
            ->Unit(benchmark::kMicrosecond);
      }
    }
  }
#if defined(__x86_64__)
  benchmark::RegisterBenchmark("BM_CpuClock", BM_CpuClock)->Unit(benchmark::kMicrosecond);
  // Only where the library's pass is its AVX-512 kernel too: the update is written for it alone.
  // The integer kinds where its kernel is avx512vnni: elsewhere the library's integer pass is
  // plain loops, and the experiment's instructions may be missing.
  const std::string_view kernel = driftflow::scan_kernel();
  const bool avx512 = kernel == "avx512" || kernel == "avx512vnni";
  for (const auto& [kind, m] : std::vector<std::pair<int, int>>{
           {0, 2}, {0, 3}, {0, 5}, {1, 5}, {2, 2}, {2, 3}, {2, 5}, {3, 3}, {3, 5}}) {
    if (!avx512) break;
    if (kind >= 2 && kernel != "avx512vnni") continue;
    benchmark::RegisterBenchmark("BM_FirstPass", BM_FirstPass)
        ->Args({kind, m, g_short ? 1000 : 5000})
        ->ArgNames({"kind", "m", "n"})
        ->Unit(benchmark::kMicrosecond);
  }
#endif
  for (long n : g_short ? std::vector<long>{1000} : std::vector<long>{1000, 5000, 20000}) {
    for (int nano : {0, 1}) {
      benchmark::RegisterBenchmark("BM_TreeQuery", BM_TreeQuery)
          ->Args({nano, n})
          ->ArgNames({"nanoflann", "n"})
          ->Unit(benchmark::kMicrosecond);
    }
  }
  for (int m : {2, 5}) {
    for (long n_max : g_short ? std::vector<long>{1000} : std::vector<long>{1000, 5000, 20000}) {
      benchmark::RegisterBenchmark("BM_LaneMemory", BM_LaneMemory)
          ->Args({m, n_max})
          ->ArgNames({"m", "n_max"})
          ->Unit(benchmark::kMillisecond)
          ->Iterations(1);
    }
  }
  for (int lanes : g_short ? std::vector<int>{1, 8} : std::vector<int>{1, 2, 8, 64, 1024}) {
    for (int threads : {1, all}) {
      benchmark::RegisterBenchmark("BM_Lanes", BM_Lanes)
          ->Args({lanes, threads})
          ->ArgNames({"lanes", "threads"})
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(g_short ? 1 : 3);
      if (all == 1) break;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--short") == 0) {
      g_short = true;
    } else {
      args.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(args.size());
  if (g_short) {
    static char min_time[] = "--benchmark_min_time=0.01";
    args.push_back(min_time);
    ++n;
  }
  benchmark::Initialize(&n, args.data());
  // Which of the scan's kernels ran (DRIFTFLOW_SIMD caps it): in the header of every report.
  benchmark::AddCustomContext("scan_kernel", std::string(driftflow::scan_kernel()));
  check_naive_equals_fast();
  register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
