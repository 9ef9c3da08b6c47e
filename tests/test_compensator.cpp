// driftflow::Compensator: the embedding facade.
#include <cmath>
#include <fstream>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <driftflow/driftflow.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

CompensatorOptions golden_options() {
  CompensatorOptions o;
  o.n_min = 2000;
  o.n_max = 2000;
  o.tau = 5;
  o.m = 2;
  o.l = 6;
  o.transition = Transition::paper;
  o.adaptive = Adaptive::none;
  o.clip_apply = ClipApply::stream;
  return o;
}

std::vector<double> synthetic() {
  return test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
}

}  // namespace

TEST_CASE("golden: the Compensator in paper mode and as AR(1) baseline") {
  const auto x = synthetic();
  const auto g = test::read_csv(test::repo("tests/data/akf_paper_synthetic_ar1.csv"));
  Compensator akf(golden_options());
  CompensatorOptions b = golden_options();
  b.method = Method::ar1_kf;
  Compensator ar1(b);
  double worst_akf = 0, worst_ar1 = 0;
  std::size_t gi = 0;
  for (std::size_t i = 0; i < 3500; ++i) {
    const double a = akf.push(x[i]), r = ar1.push(x[i]);
    if (i < 2000) {
      REQUIRE(a == x[i]);  // the prior window passes through unchanged
      REQUIRE(r == x[i]);
      continue;
    }
    REQUIRE(static_cast<std::size_t>(g[0][gi]) == i);
    worst_akf = std::max(worst_akf, std::abs(a - g[2][gi]));
    worst_ar1 = std::max(worst_ar1, std::abs(r - g[3][gi]));
    ++gi;
  }
  CHECK(worst_akf < 1e-9);
  CHECK(worst_ar1 < 1e-9);
  CHECK(akf.tau() == 5);
  CHECK(akf.m() == 2);
  CHECK(akf.l() == 6);
  CHECK(akf.cc() == nullptr);  // tau and m given: no estimate
}

TEST_CASE("ready() turns true with the sample that completes the prior window") {
  const auto x = synthetic();
  CompensatorOptions o;
  o.n_min = 1000;
  o.t_max = 100;  // 1000 / 200 would leave 5 points per subseries, fewer than the 7 needed
  Compensator c(o);
  for (int i = 0; i < 999; ++i) c.push(x[i]);
  CHECK_FALSE(c.ready());
  c.push(x[999]);
  CHECK(c.ready());
  REQUIRE(c.cc() != nullptr);  // tau and m estimated
  CHECK(c.tau() == c.cc()->tau);
  CHECK(c.m() == c.cc()->m);
  CHECK(c.l() == 2 * c.m() + 2);
  CHECK(c.q() > 0);
  CHECK(c.r() > 0);
  CHECK(std::isfinite(c.push(x[1000])));
}

TEST_CASE("a given tau with an estimated m takes m from tau_w and that tau") {
  const auto x = synthetic();
  CompensatorOptions o;
  o.n_min = 5000;
  o.tau = 2;
  Compensator c(o);
  for (int i = 0; i < 5000; ++i) c.push(x[i]);
  REQUIRE(c.cc() != nullptr);
  CHECK(c.tau() == 2);
  CHECK(c.cc()->tau_w == 12);  // the golden tau_w of this series
  CHECK(c.m() == 5);           // round(12 / 2) + 1 = 7, clamped to 5
}

TEST_CASE("a NaN inside the prior window is an error naming the sample") {
  CompensatorOptions o;
  o.n_min = 600;
  Compensator c(o);
  for (int i = 0; i < 100; ++i) c.push(std::sin(0.1 * i));
  try {
    c.push(NAN);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.sample().value_or(0) == 100);
  }
}

TEST_CASE("a NaN after the prior window comes out as NaN and is counted") {
  const auto x = synthetic();
  CompensatorOptions o;
  o.n_min = 1000;
  o.tau = 2;
  o.m = 2;
  Compensator c(o);
  for (int i = 0; i < 1000; ++i) c.push(x[i]);
  CHECK(std::isnan(c.push(NAN)));
  CHECK(std::isnan(c.push(INFINITY)));
  CHECK(c.nonfinite() == 2);
  CHECK(std::isfinite(c.push(x[1002])));
}

TEST_CASE("a measurement no gyro reads (1e6 prior half-ranges) is taken as a NaN is") {
  // It once went into the filter: the paper's filter stopped there for good, naming the
  // measurement (and at 1.7e308 the default rule returned inf). The sources hold such a value
  // as a bad row (max_excursion); the Compensator now treats it as it treats a NaN.
  const auto x = synthetic();
  CompensatorOptions o;
  o.n_min = 1000;
  o.tau = 2;
  o.m = 2;
  o.adaptive = Adaptive::none;
  for (const double huge : {1e20, -1e20, 1.7e308}) {
    CAPTURE(huge);
    Compensator c(o), nan(o);
    std::vector<double> a, b;
    for (std::size_t i = 0; i < 1500; ++i) {
      a.push_back(c.push(i == 1200 ? huge : x[i]));
      b.push_back(nan.push(i == 1200 ? NAN : x[i]));
    }
    CHECK(std::isnan(a[1200]));
    CHECK(c.nonfinite() == 1);
    std::size_t same = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      same += (a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i]))) ? 1 : 0;
    CHECK(same == a.size());
  }
  // A value inside the limit is a measurement: a step of a few half-ranges goes into the filter.
  Compensator c(o);
  for (int i = 0; i < 1000; ++i) c.push(x[i]);
  CHECK_FALSE(std::isnan(c.push(x[1000] + 10)));
  CHECK(c.nonfinite() == 0);
}

TEST_CASE("a constant prior is an error") {
  CompensatorOptions o;
  o.n_min = 500;
  Compensator c(o);
  for (int i = 0; i < 499; ++i) c.push(7.0);
  CHECK_THROWS_WITH_AS(c.push(7.0), doctest::Contains("constant"), Error);
}

TEST_CASE("a compensator whose fit failed stays failed") {
  CompensatorOptions o;
  o.n_min = 500;
  Compensator c(o);
  for (int i = 0; i < 499; ++i) c.push(7.0);
  CHECK_THROWS_AS(c.push(7.0), Error);
  // Later samples neither pass through as if compensated nor grow the prior.
  for (int i = 0; i < 3; ++i)
    CHECK_THROWS_WITH_AS(c.push(1.0), doctest::Contains("constant"), Error);
  CHECK_FALSE(c.ready());
}

TEST_CASE("bad options are errors naming the parameter") {
  CompensatorOptions o;
  o.n_min = 499;
  CHECK_THROWS_WITH_AS(Compensator{o}, doctest::Contains("n_min"), Error);
  o = {};
  o.n_max = 4000;
  CHECK_THROWS_WITH_AS(Compensator{o}, doctest::Contains("n_max = 4000 must be at least"), Error);
  o = {};
  o.m = 3;
  o.l = 4;
  CHECK_THROWS_WITH_AS(Compensator{o}, doctest::Contains("greater than m + 1"), Error);
  o = {};
  o.m = 4;
  o.m_max = 3;
  CHECK_THROWS_WITH_AS(Compensator{o}, doctest::Contains("m_max"), Error);
}

TEST_CASE("an estimated m with a given l <= m + 1 is an error when the prior completes") {
  const auto x = synthetic();
  CompensatorOptions o;
  o.n_min = 5000;
  o.l = 4;  // the estimate gives m = 4 on this series (golden), so l must exceed 5
  Compensator c(o);
  for (int i = 0; i < 4999; ++i) c.push(x[i]);
  CHECK_THROWS_WITH_AS(c.push(x[4999]), doctest::Contains("l = 4 must be greater than m + 1 = 5"),
                       Error);
}

// set_option(): one option by its declared name, as a binding's keyword arguments give them.
TEST_CASE("set_option: a number, a choice by name and a rule set the fields they name") {
  CompensatorOptions o;
  set_option(o, "min_rate", 0.25);
  set_option(o, "transition", std::string("local_linear"));
  set_option(o, "search", 2.0);  // a choice by its index: brute_force
  set_option(o, "adaptive", std::string("sage_husa"));
  set_option(o, "n_min", 3000.0);
  CHECK(o.min_rate == 0.25);
  CHECK(o.transition == Transition::local_linear);
  CHECK(o.search == NeighbourSearch::brute_force);
  CHECK(o.rule() == "sage_husa");
  CHECK(o.n_min == 3000);
}

TEST_CASE("set_option: an alias sets its parameter") {
  CompensatorOptions o;
  set_option(o, "b", 0.9);
  CHECK(o.fading_factor == 0.9);
}

TEST_CASE("set_option: an unknown name is an error with the nearest one") {
  CompensatorOptions o;
  CHECK_THROWS_WITH(set_option(o, "min_rat", 1.0),
                    "unknown option 'min_rat'; the nearest is min_rate");
}

TEST_CASE("set_option: a name near none lists the options, not a far one as the nearest") {
  // "foo" was once "the nearest is tau", "output" too.
  CompensatorOptions o;
  for (const char* far : {"foo", "output"}) {
    CAPTURE(far);
    CHECK_THROWS_WITH(set_option(o, far, 1.0),
                      doctest::Contains("'; the options are method, n_min, n_max, tau, m, l"));
  }
}

TEST_CASE("set_option: a value outside the declared range is refused, the options unchanged") {
  CompensatorOptions o;
  CHECK_THROWS_WITH_AS(set_option(o, "m", 9.0), doctest::Contains("m"), Error);
  CHECK(o.m == CompensatorOptions{}.m);
  CHECK_THROWS_WITH_AS(set_option(o, "transition", std::string("linear")),
                       doctest::Contains("transition: "), Error);
  CHECK_THROWS_WITH_AS(set_option(o, "search", 7.0), doctest::Contains("search: "), Error);
}

TEST_CASE("set_option: a text where a number is declared is refused") {
  CompensatorOptions o;
  CHECK_THROWS_WITH_AS(set_option(o, "q", std::string("big")), doctest::Contains("q: "), Error);
  CHECK_THROWS_WITH_AS(set_option(o, "adaptive", 1.0), doctest::Contains("not a number"), Error);
}
