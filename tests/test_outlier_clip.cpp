// OutlierClip: spec section 1, paper eqs. 3-6.
#include <cmath>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/error.hpp>
#include <driftflow/outlier_clip.hpp>

using namespace driftflow;

TEST_CASE("the band is mean +- k sample standard deviations (N-1)") {
  // mean 3, deviations -2..2: sum of squares 10, s = sqrt(10 / 4)
  const std::vector<double> x = {1, 2, 3, 4, 5};
  const OutlierClip c = OutlierClip::fit(x, {2.0, ClipApply::prior});
  CHECK(c.mean() == doctest::Approx(3.0));
  CHECK(c.std_dev() == doctest::Approx(std::sqrt(2.5)));
  CHECK(c.lower() == doctest::Approx(3.0 - 2.0 * std::sqrt(2.5)));
  CHECK(c.upper() == doctest::Approx(3.0 + 2.0 * std::sqrt(2.5)));
}

TEST_CASE("one pass: the band is fitted once, before clamping, and not iterated") {
  std::vector<double> x(100, 0.0);
  x[50] = 100;  // mean 1, s = sqrt((99 * 1 + 99^2) / 99) = 10
  const OutlierClip c = OutlierClip::fit(x, {3.0, ClipApply::prior});
  CHECK(c.std_dev() == doctest::Approx(10.0));
  CHECK(c.clamp_prior(x) == 1);
  CHECK(x[50] == doctest::Approx(31.0));
  CHECK(x[0] == 0.0);
}

TEST_CASE("apply: prior leaves the stream alone, apply: stream clamps it to the prior's band") {
  const std::vector<double> x = {-1, 1, -1, 1, -1, 1};
  const OutlierClip prior = OutlierClip::fit(x, {1.0, ClipApply::prior});
  const OutlierClip stream = OutlierClip::fit(x, {1.0, ClipApply::stream});
  CHECK(prior.stream(50.0) == 50.0);
  CHECK(stream.stream(50.0) == doctest::Approx(stream.upper()));
  CHECK(stream.stream(-50.0) == doctest::Approx(stream.lower()));
  CHECK(stream.stream(0.25) == 0.25);
}

TEST_CASE("a non-finite prior sample is an error naming the sample") {
  const std::vector<double> x = {1, 2, NAN, 4};
  try {
    OutlierClip::fit(x);
    FAIL("no error");
  } catch (const Error& e) {
    REQUIRE(e.sample().has_value());
    CHECK(*e.sample() == 2);
  }
}

TEST_CASE("k_sigma outside its declared range is an error") {
  const std::vector<double> x = {1, 2, 3};
  CHECK_THROWS_WITH_AS(OutlierClip::fit(x, {0.1, ClipApply::prior}), doctest::Contains("k_sigma"),
                       Error);
}

TEST_CASE("a corrupt cell in the prior window is named, not clipped into the band") {
  // Counts near -430 with a spread of a few counts, as the shipped MPU-6050's gx.
  std::vector<double> x(500);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = -430.0 + static_cast<double>(i % 17) - 8;
  for (const double bad : {1e10, 1e300, -1e308}) {
    CAPTURE(bad);
    std::vector<double> y = x;
    y[99] = bad;
    try {
      OutlierClip::fit(y);
      FAIL("no error");
    } catch (const Error& e) {
      REQUIRE(e.sample().has_value());
      CHECK(*e.sample() == 99);
      CHECK(std::string(e.what()).find("times the window's interquartile range from its median") !=
            std::string::npos);
    }
  }
  // A spike the clip is there for passes: 1,000 times the spread.
  std::vector<double> spike = x;
  spike[99] = 1e4;
  CHECK_NOTHROW(OutlierClip::fit(spike));
}

TEST_CASE("a quantised prior at rest measures a corrupt cell by its smallest step") {
  // More than half the window one value: the interquartile range is 0, the step 1 count.
  std::vector<double> x(400, 5.0);
  for (std::size_t i = 0; i < x.size(); i += 7) x[i] = 6.0;
  CHECK_NOTHROW(OutlierClip::fit(x));
  x[200] = 5 + 2e6;
  CHECK_THROWS_WITH_AS(OutlierClip::fit(x), doctest::Contains("prior sample 200 is "), Error);
  // A constant window has no spread to measure by: the clip's band is then the value itself.
  CHECK_NOTHROW(OutlierClip::fit(std::vector<double>(10, 3.0)));
}

TEST_CASE("a prior whose standard deviation overflows is an error, not an infinite band") {
  std::vector<double> x(100);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = 1e200 * static_cast<double>(i % 5 + 1);
  CHECK_THROWS_WITH_AS(OutlierClip::fit(x), doctest::Contains("standard deviation overflows"),
                       Error);
}
