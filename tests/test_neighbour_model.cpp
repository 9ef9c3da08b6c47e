// NeighbourModel: spec section 4. The KD-tree search must return exactly what a scan of every
// library point returns, ties and evictions included.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <iterator>
#include <limits>
#include <string_view>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/error.hpp>
#include <driftflow/neighbour_model.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

// The spec's definitions from scratch: the store is the last n_max values; P_i exists when
// all its components are stored; the library is every P_i with i < k (k = the newest phase
// point) and k - i > theiler; neighbours sorted by (squared distance, index).
template <int M>
std::vector<Neighbour> reference(const std::deque<std::pair<std::uint64_t, double>>& store, int tau,
                                 int theiler, int l) {
  const int span = (M - 1) * tau;
  const std::uint64_t first = store.front().first;
  const std::uint64_t newest = store.back().first;
  const std::uint64_t k = newest - span;
  auto value = [&](std::uint64_t i) { return store[i - first].second; };
  std::vector<Neighbour> all;
  for (std::uint64_t i = first; i < k; ++i) {
    if (k - i <= static_cast<std::uint64_t>(theiler)) continue;
    double d2 = 0;
    for (int d = 0; d < M; ++d) {
      const double diff = value(k + d * tau) - value(i + d * tau);
      d2 += diff * diff;
    }
    all.push_back({i, d2});
  }
  std::sort(all.begin(), all.end(), [](const Neighbour& a, const Neighbour& b) {
    return a.dist2 < b.dist2 || (a.dist2 == b.dist2 && a.index < b.index);
  });
  all.resize(std::min<std::size_t>(all.size(), l));
  return all;
}

template <int M>
void check_one(NeighbourSearch search, int tau, int n_max, int theiler, int l, bool quantised,
               std::uint64_t seed, int samples, int tail, double offset = 0, double scale = 1) {
  test::Noise noise(seed);
  NeighbourModel<M> model(tau, n_max, theiler, search, tail);
  std::deque<std::pair<std::uint64_t, double>> store;
  const int span = (M - 1) * tau;
  int checked = 0;
  for (int k = 0; k < samples; ++k) {
    // Quantised: few distinct values, so many exactly equal distances.
    const double v =
        offset + scale * (quantised ? std::round(noise.normal() * 1.5) * 0.25 : noise.normal());
    model.push(v);
    store.emplace_back(k, v);
    if (store.size() > static_cast<std::size_t>(n_max)) store.pop_front();
    const long long library = static_cast<long long>(store.size()) - span - 1 - theiler;
    if (library < l || k % 3 != 0) continue;
    const auto want = reference<M>(store, tau, theiler, l);
    const auto got = model.nearest(l);
    const auto scan = model.nearest_brute_force(l);
    REQUIRE(got.size() == want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      REQUIRE(got[i].index == want[i].index);
      REQUIRE(got[i].dist2 == want[i].dist2);
      REQUIRE(scan[i].index == want[i].index);
    }
    ++checked;
  }
  CHECK(checked > samples / 4);
}

// Both trees (ours and nanoflann's) against the definitions and the scan.
template <int M>
void check_against_reference(int tau, int n_max, int theiler, int l, bool quantised,
                             std::uint64_t seed, int samples, int tail = 8) {
  for (NeighbourSearch search :
       {NeighbourSearch::kdtree, NeighbourSearch::nanoflann, NeighbourSearch::scan}) {
    CAPTURE(static_cast<int>(search));
    check_one<M>(search, tau, n_max, theiler, l, quantised, seed, samples, tail);
  }
}

}  // namespace

TEST_CASE("KD-tree neighbours equal a brute-force scan on random data, across evictions") {
  check_against_reference<2>(1, 300, 0, 6, false, 11, 2000);
  check_against_reference<3>(4, 257, 0, 8, false, 12, 2000);
  check_against_reference<4>(2, 500, 0, 10, false, 13, 1500);
  check_against_reference<5>(3, 400, 0, 12, false, 14, 1500);
}

TEST_CASE("the same with the default tail, and a store that grows to a large n_max") {
  check_against_reference<2>(2, 700, 0, 6, false, 15, 2500, NeighbourModel<2>::kDefaultTail);
  check_against_reference<4>(1, 600, 5, 10, true, 16, 2000, NeighbourModel<4>::kDefaultTail);
  // n_max far above the values pushed: the store grows in steps, nothing is evicted.
  check_against_reference<3>(3, 1000000, 0, 8, false, 17, 3000, NeighbourModel<3>::kDefaultTail);
}

TEST_CASE("KD-tree neighbours equal a brute-force scan on quantised data full of ties") {
  check_against_reference<2>(1, 300, 0, 6, true, 21, 2000);
  check_against_reference<3>(2, 333, 0, 8, true, 22, 2000);
  check_against_reference<5>(1, 200, 0, 30, true, 23, 1200);
}

TEST_CASE("the scan's float32 pass keeps every neighbour of values far from zero") {
  // 7 digits of float32 hold 1e4 + 1e-3 noise to about 1e-3 of a unit: neighbours differ in
  // the last digits float32 keeps, and the bound must widen to keep them all.
  check_one<2>(NeighbourSearch::scan, 1, 400, 0, 6, false, 41, 1500, 8, 1e4, 1e-3);
  check_one<5>(NeighbourSearch::scan, 2, 400, 0, 12, true, 42, 1500, 8, -3e5, 1e-2);
  // Tiny values, where float32's subnormals begin (2^-126 = 1.2e-38).
  check_one<3>(NeighbourSearch::scan, 1, 300, 0, 8, false, 43, 1200, 8, 0, 1e-36);
}

// The scan against the definitions over `samples` values value(k), every third query.
template <int M>
void check_values(int tau, int n_max, int l, int samples, const auto& value) {
  NeighbourModel<M> model(tau, n_max, 0, NeighbourSearch::scan);
  std::deque<std::pair<std::uint64_t, double>> store;
  int checked = 0;
  for (int k = 0; k < samples; ++k) {
    model.push(value(k));
    store.emplace_back(k, value(k));
    if (store.size() > static_cast<std::size_t>(n_max)) store.pop_front();
    if (k < n_max || k % 3 != 0) continue;
    const auto want = reference<M>(store, tau, 0, l);
    const auto got = model.nearest(l);
    REQUIRE(got.size() == want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      CAPTURE(k);
      REQUIRE(got[i].index == want[i].index);
      REQUIRE(got[i].dist2 == want[i].dist2);
    }
    ++checked;
  }
  CHECK(checked > (samples - n_max) / 4);
}

TEST_CASE("the scan's integer pass: values that leave its grid and come back") {
  // The avx512vnni kernel rounds values within 4 of 0 to its grid and falls back to float32
  // while any value a query reaches lies beyond: bursts of 4.5 and -7 pass through the store,
  // so queries go from the one pass to the other and back (on other kernels: float32 throughout).
  test::Noise noise(46);
  std::vector<double> y(4000);
  for (std::size_t k = 0; k < y.size(); ++k) {
    y[k] = 0.6 * noise.normal();
    if (k % 900 > 870) y[k] = k % 2 ? 4.5 : -7.0;
    if (k % 1300 == 5) y[k] = 4.0;  // on the grid's edge: on it
  }
  const auto value = [&](int k) { return y[static_cast<std::size_t>(k)]; };
  check_values<5>(3, 300, 12, 4000, value);
  check_values<2>(1, 400, 6, 4000, value);
}

TEST_CASE("the scan's integer pass: pairs of coordinates beyond one vector, every tau") {
  // Coordinate pair p of P_j is word j + 2p tau: within the 16 words of j's vector for small
  // tau, beyond it (two vectors, or a whole one further) for larger.
  test::Noise noise(47);
  std::vector<double> y(2500);
  for (double& v : y) v = 0.4 * noise.normal();
  const auto value = [&](int k) { return y[static_cast<std::size_t>(k)]; };
  check_values<5>(4, 400, 12, 2500, value);  // words j + 8 and j + 16
  check_values<5>(5, 400, 12, 2500, value);  // j + 10 and j + 20
  check_values<4>(9, 350, 10, 2500, value);  // j + 18
  check_values<3>(8, 300, 8, 2500, value);   // j + 16, a whole vector on
}

TEST_CASE("the scan's integer pass: values closer together than its grid's step") {
  // All on one grid value (the step is some 5e-4 here): every grid distance is 0, every point a
  // candidate, and float64 alone decides, ties older first.
  test::Noise noise(48);
  std::vector<double> y(1500);
  for (double& v : y) v = 0.25 + 1e-7 * noise.normal();
  const auto value = [&](int k) { return y[static_cast<std::size_t>(k)]; };
  check_values<5>(2, 300, 12, 1500, value);
  check_values<3>(1, 200, 8, 1500, value);
}

TEST_CASE("the scan ranks tied candidates older first, a few of them or more than it ranks") {
  // The scan ranks up to 64 candidates itself and hands more to a KnnSet; both must order
  // equal distances by age, as the definitions do.
  const auto check = [](auto model, int tau, int n_max, int l, auto value) {
    constexpr int M = decltype(model)::kDimension;
    std::deque<std::pair<std::uint64_t, double>> store;
    for (int k = 0; k < 1200; ++k) {
      model.push(value(k));
      store.emplace_back(k, value(k));
      if (store.size() > static_cast<std::size_t>(n_max)) store.pop_front();
      if (k < n_max) continue;
      const auto want = reference<M>(store, tau, 0, l);
      const auto got = model.nearest(l);
      REQUIRE(got.size() == want.size());
      for (std::size_t i = 0; i < want.size(); ++i) {
        REQUIRE(got[i].index == want[i].index);
        REQUIRE(got[i].dist2 == want[i].dist2);
      }
    }
  };
  // Period 37: the query's phase point recurs exactly every 37 samples, so a few candidates
  // (the 8 recurrences in a store of 300) tie at distance 0 among l = 12.
  test::Noise noise(45);
  std::vector<double> period(37);
  for (double& v : period) v = noise.normal();
  check(NeighbourModel<5>(2, 300, 0, NeighbourSearch::scan), 2, 300, 12,
        [&](int k) { return period[static_cast<std::size_t>(k % 37)]; });
  // A constant: every one of some 290 candidates ties at 0, beyond what the scan ranks.
  check(NeighbourModel<2>(1, 300, 0, NeighbourSearch::scan), 1, 300, 6, [](int) { return 0.5; });
}

TEST_CASE("the scan gives the float64 scan's neighbours when the store holds NaN, inf or 1e200") {
  // Such values reach the store only from a filter gone wrong, but the search must not change
  // its answer on them: the scan either passes over them as the float64 scan does, or falls
  // back to it (a query beyond float32's range).
  test::Noise noise(44);
  NeighbourModel<3> scan(1, 600, 0, NeighbourSearch::scan);
  int checked = 0;
  for (int k = 0; k < 3000; ++k) {
    double v = noise.normal();
    if (k % 97 == 0) v = std::numeric_limits<double>::quiet_NaN();
    if (k % 151 == 0) v = std::numeric_limits<double>::infinity();
    if (k % 211 == 0) v = 1e200;
    if (k % 307 == 0) v = -1e39;  // beyond float32's range, finite in float64
    scan.push(v);
    if (k < 100) continue;
    const auto got = scan.nearest(8);
    const std::vector<Neighbour> a(got.begin(), got.end());
    const auto want = scan.nearest_brute_force(8);
    REQUIRE(a.size() == want.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      REQUIRE(a[i].index == want[i].index);
      // NaN == NaN is false: compare the bits (a NaN distance is never returned anyway).
      REQUIRE(std::memcmp(&a[i].dist2, &want[i].dist2, sizeof(double)) == 0);
    }
    ++checked;
  }
  CHECK(checked == 2900);
}

TEST_CASE("search auto is the scan for small stores and many dimensions, the KD-tree beyond") {
  // choose_search's rule, as documented; explicit choices are kept.
  CHECK(choose_search(NeighbourSearch::kdtree, 5, 5000) == NeighbourSearch::kdtree);
  CHECK(choose_search(NeighbourSearch::brute_force, 2, 500) == NeighbourSearch::brute_force);
  // Without a vector kernel (no AVX2 and FMA, or DRIFTFLOW_SIMD=none) auto is always the KD-tree.
  const NeighbourSearch small5 =
      scan_kernel() == "none" ? NeighbourSearch::kdtree : NeighbourSearch::scan;
  CHECK(choose_search(NeighbourSearch::automatic, 5, 5000) == small5);
  CHECK(choose_search(NeighbourSearch::automatic, 2, 50000) == NeighbourSearch::kdtree);
  // The documented crossovers, per kernel: the last n_max of the scan for m = 2..5.
  const int avx512[] = {15000, 25000, 40000, 75000}, avx2[] = {10000, 15000, 20000, 50000};
  const int* up_to = scan_kernel().starts_with("avx512") ? avx512 : avx2;
  for (int m = 2; m <= 5; ++m) {
    CAPTURE(m);
    CHECK(choose_search(NeighbourSearch::automatic, m, up_to[m - 2]) == small5);
    CHECK(choose_search(NeighbourSearch::automatic, m, up_to[m - 2] + 1) ==
          NeighbourSearch::kdtree);
  }
  NeighbourModel<5> model(2, 5000);
  CHECK(model.search() == small5);
}

TEST_CASE("the scan's kernel is the widest this CPU runs, at most the one DRIFTFLOW_SIMD names") {
  // The CPU's widest, asked here on its own (GCC's checks, as the library's).
  int widest = 0;  // none
#if defined(__x86_64__) || defined(__i386__)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
    widest = __builtin_cpu_supports("avx512f") ? 2 : 1;
    if (widest == 2 && __builtin_cpu_supports("avx512vnni")) widest = 3;
  }
#endif
  const char* names[] = {"none", "avx2", "avx512", "avx512vnni"};
  int want = widest;
  if (const char* cap = std::getenv("DRIFTFLOW_SIMD"); cap != nullptr && *cap != '\0') {
    const auto* at = std::find(std::begin(names), std::end(names), std::string_view(cap));
    REQUIRE_MESSAGE(at != std::end(names), "this test runs with a valid DRIFTFLOW_SIMD only");
    want = std::min(want, static_cast<int>(at - std::begin(names)));
  }
  CHECK(scan_kernel() == names[want]);
}

TEST_CASE("the scan counts its float64 checks: at least l and at most the library per query") {
  // Every neighbour is a candidate, and no candidate lies outside the library; the KD-tree,
  // which is not the scan, counts none.
  test::Noise noise(71);
  NeighbourModel<5> scan(3, 1000, 0, NeighbourSearch::scan);
  NeighbourModel<5> tree(3, 1000, 0, NeighbourSearch::kdtree);
  std::uint64_t library = 0;
  const int l = 12, queries = 500;
  for (int k = 0; k < 1000 + queries; ++k) {
    const double y = noise.normal();
    scan.push(y);
    tree.push(y);
    if (k < 1000) continue;
    library += scan.library_end() - scan.library_begin();
    scan.nearest(l);
    tree.nearest(l);
  }
  CHECK(scan.scan_candidates() >= static_cast<std::uint64_t>(l) * queries);
  CHECK(scan.scan_candidates() <= library);
  // On white noise the float32 limit leaves a few more than l per query, far from the library.
  CHECK(scan.scan_candidates() < 4 * static_cast<std::uint64_t>(l) * queries);
  CHECK(tree.scan_candidates() == 0);
}

TEST_CASE("the Theiler window excludes the points closest in time") {
  check_against_reference<2>(2, 300, 25, 6, false, 31, 1500);
  check_against_reference<3>(1, 300, 10, 8, true, 32, 1500);
}

TEST_CASE("phase points, the state and the library follow the definitions") {
  NeighbourModel<3> model(2, 10);  // span 4
  for (int k = 0; k < 4; ++k) model.push(k);
  CHECK_FALSE(model.has_state());
  model.push(4);
  REQUIRE(model.has_state());
  CHECK(model.state_index() == 0);
  CHECK(model.library_end() - model.library_begin() == 0);  // P_0 has no successor yet
  for (int k = 5; k < 15; ++k) model.push(k * 10.0);
  // 15 values pushed, the last 10 stored: indices 5..14; P_i for i = 5..10; k = 10.
  CHECK(model.library_begin() == 5);
  CHECK(model.state_index() == 10);
  CHECK(model.library_end() == 10);
  const auto p = model.point(7);  // [y_7, y_9, y_11]
  CHECK(p(0) == 70.0);
  CHECK(p(1) == 90.0);
  CHECK(p(2) == 110.0);
  CHECK(model.state()(2) == 140.0);
}

TEST_CASE("asking for more neighbours than the library holds is an error") {
  NeighbourModel<2> model(1, 50);
  for (int k = 0; k < 6; ++k) model.push(k);
  CHECK_THROWS_WITH_AS(model.nearest(8), doctest::Contains("fewer than l = 8"), Error);
}

TEST_CASE("a store too small for the phase space is an error") {
  CHECK_THROWS_AS(NeighbourModel<5>(10, 30), Error);
  CHECK_THROWS_AS(NeighbourModel<2>(0, 30), Error);
}
