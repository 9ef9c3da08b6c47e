// AkfPsr: spec sections 4-6, paper eqs. 18-27.
#include <cmath>
#include <fstream>
#include <optional>
#include <vector>

#include <Eigen/Eigenvalues>
#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <driftflow/akf_psr.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>

#include "reference_akf.hpp"
#include "support.hpp"

using namespace driftflow;

namespace {

struct Golden {
  std::vector<double> x;  // synthetic_ar1.csv
  std::vector<double> rows, akf, ar1;
  nlohmann::json params;
};

Golden golden() {
  Golden g;
  g.x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  const auto cols = test::read_csv(test::repo("tests/data/akf_paper_synthetic_ar1.csv"));
  g.rows = cols[0];
  g.akf = cols[2];
  g.ar1 = cols[3];
  std::ifstream f(test::repo("tests/data/akf_paper_synthetic_ar1.json"));
  g.params = nlohmann::json::parse(f);
  return g;
}

}  // namespace

TEST_CASE("golden: AkfPsr in paper mode reproduces the reference outputs") {
  const Golden g = golden();
  const int n_min = g.params["n_min"];
  // The spec's chain by hand: clip fitted on the prior and applied to the stream, min-max
  // normalisation of the clipped prior, the filter in normalised units, and back.
  const std::vector<double> raw(g.x.begin(), g.x.begin() + n_min);
  const OutlierClip clip = OutlierClip::fit(raw, {3.0, ClipApply::stream});
  std::vector<double> y = raw;
  clip.clamp_prior(y);
  const Normaliser norm = Normaliser::fit(y);
  for (double& v : y) v = norm.forward(v);
  AkfPsrOptions o;
  o.tau = g.params["tau"];
  o.m = g.params["m"];
  o.l = g.params["l"];
  o.n_max = g.params["n_max"];
  o.transition = Transition::paper;
  o.adaptive = Adaptive::none;
  AkfPsr f(y, o);
  double worst = 0;
  std::size_t next = static_cast<std::size_t>(n_min);
  for (std::size_t i = 0; i < g.rows.size(); ++i) {
    REQUIRE(static_cast<std::size_t>(g.rows[i]) == next);
    const double out = norm.inverse(f.update(norm.forward(clip.stream(g.x[next]))));
    worst = std::max(worst, std::abs(out - g.akf[i]));
    ++next;
  }
  MESSAGE("largest difference from the golden AKF-PSR outputs: " << worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("the default Q, R and P_0 follow spec section 5") {
  test::Noise noise(5);
  std::vector<double> y(800);
  double a = 0;
  for (double& v : y) v = a = 0.5 * a + 0.1 * noise.normal();
  AkfPsrOptions o;
  o.tau = 2;
  o.m = 2;
  const AkfPsr f(y, o);
  // r = sample variance; q = variance of the AR(1) residuals; P_0 = r.
  double mu = 0;
  for (double v : y) mu += v;
  mu /= y.size();
  double ss = 0, num = 0, den = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    ss += (y[k] - mu) * (y[k] - mu);
    if (k) {
      num += (y[k] - mu) * (y[k - 1] - mu);
      den += (y[k - 1] - mu) * (y[k - 1] - mu);
    }
  }
  const double phi = num / den;
  std::vector<double> e;
  for (std::size_t k = 1; k < y.size(); ++k) e.push_back((y[k] - mu) - phi * (y[k - 1] - mu));
  CHECK(f.r() == doctest::Approx(ss / (y.size() - 1)).epsilon(1e-12));
  CHECK(f.q() == doctest::Approx(std::pow(sample_std(e), 2)).epsilon(1e-12));
  CHECK(f.p0() == f.r());
  CHECK(f.l() == 6);  // 2m + 2
}

TEST_CASE("given q and r are used as given") {
  std::vector<double> y(600);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::sin(0.3 * i);
  AkfPsrOptions o;
  o.tau = 1;
  o.m = 3;
  o.q = 0.25;
  o.r = 0.5;
  const AkfPsr f(y, o);
  CHECK(f.q() == 0.25);
  CHECK(f.r() == 0.5);
  CHECK(f.p0() == 0.5);
}

TEST_CASE("local_linear follows a noiseless deterministic signal closely") {
  // On x_k = sin(0.05 k) the local affine fit predicts the next phase point almost exactly, so
  // the filter output stays near the signal.
  std::vector<double> x(3000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.05 * static_cast<double>(i));
  const std::vector<double> prior(x.begin(), x.begin() + 2000);
  AkfPsrOptions o;
  o.tau = 5;
  o.m = 3;
  o.transition = Transition::local_linear;
  o.adaptive = Adaptive::none;  // the Kalman step itself: rest_level would output the rest level
  AkfPsr f(prior, o);
  double worst = 0;
  for (std::size_t i = 2000; i < x.size(); ++i)
    worst = std::max(worst, std::abs(f.update(x[i]) - x[i]));
  CHECK(worst < 1e-3);
}

TEST_CASE("every mode equals a reference written from the specification") {
  // AR(1) noise in normalised units; the store grows past the prior (n_max > prior) for 100
  // samples, then evicts; every 97th sample is missing (predict only). 400 samples: every output
  // is fed back into the store, so rounding differences between the two implementations (an
  // LU inverse there, a Cholesky solve here; the local_linear ridge system has a condition
  // number up to 1 / ridge) grow with time, to 1e-5 after 2000 samples at m = 2.
  for (const bool local_linear : {false, true}) {
    for (const bool sage_husa : {false, true}) {
      for (int m = 2; m <= 5; ++m) {
        for (const int theiler : {0, 15}) {
          test::Noise noise(100 + m + 10 * theiler + 3 * local_linear + 7 * sage_husa);
          std::vector<double> x(1000);
          double a = 0;
          for (double& v : x) v = a = 0.6 * a + 0.3 * noise.normal();
          const std::vector<double> prior(x.begin(), x.begin() + 600);
          AkfPsrOptions o;
          o.tau = m == 2 ? 3 : 2;
          o.m = m;
          o.n_max = 700;
          o.theiler = theiler;
          o.transition = local_linear ? Transition::local_linear : Transition::paper;
          o.adaptive = sage_husa ? Adaptive::sage_husa : Adaptive::none;
          AkfPsr f(prior, o);
          test::ReferenceOptions r;
          r.tau = o.tau;
          r.m = m;
          r.n_max = 700;
          r.theiler = theiler;
          r.local_linear = local_linear;
          r.sage_husa = sage_husa;
          test::ReferenceAkf ref(prior, r);
          double worst = 0;
          for (std::size_t i = 600; i < x.size(); ++i) {
            const bool missing = i % 97 == 0;
            const double got = missing ? f.predict_only() : f.update(x[i]);
            const double want = ref.step(missing ? std::nullopt : std::optional<double>(x[i]));
            worst = std::max(worst, std::abs(got - want));
          }
          CAPTURE(local_linear);
          CAPTURE(sage_husa);
          CAPTURE(m);
          CAPTURE(theiler);
          CHECK(worst < 1e-9);
        }
      }
    }
  }
}

TEST_CASE("sage_husa: R stays positive definite and within its bounds, and the filter stable") {
  // local_linear with an adapted R once ran away on this kind of series (|out| to 1e33) when R
  // could grow without bound; now its eigenvalues stay in [r / r_bound, r * r_bound].
  test::Noise noise(3);
  std::vector<double> y(6000);
  double a = 0;
  for (double& v : y) v = a = 0.6 * a + 0.2 * noise.normal();
  for (const auto transition : {Transition::paper, Transition::local_linear}) {
    AkfPsrOptions o;
    o.tau = 2;
    o.m = 2;
    o.n_max = 900;
    o.transition = transition;
    o.adaptive = Adaptive::sage_husa;
    AkfPsr f(std::vector<double>(y.begin(), y.begin() + 800), o);
    const double lo = f.r() / o.r_bound, hi = f.r() * o.r_bound;
    double y_max = 0, out_max = 0;
    for (std::size_t i = 800; i < y.size(); ++i) {
      // an outlier burst in the middle
      const double z = (i >= 3000 && i < 3020) ? y[i] + 40.0 * noise.normal() : y[i];
      out_max = std::max(out_max, std::abs(f.update(z)));
      if (i < 3000 || i >= 3020) y_max = std::max(y_max, std::abs(y[i]));
      const Eigen::VectorXd ev =
          Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(f.measurement_covariance()).eigenvalues();
      REQUIRE(ev.minCoeff() >= lo * (1 - 1e-9));
      REQUIRE(ev.maxCoeff() <= hi * (1 + 1e-9));
    }
    CAPTURE(static_cast<int>(transition));
    // The burst itself passes partly (nothing screens innovations yet), but nothing runs away.
    CHECK(out_max < 100);
  }
}

TEST_CASE("sage_husa's R follows the measurement noise of the stream") {
  test::Noise noise(10);
  std::vector<double> prior(1000);
  for (double& v : prior) v = 0.1 * noise.normal();
  AkfPsrOptions o;
  o.tau = 1;
  o.m = 2;
  o.adaptive = Adaptive::sage_husa;
  AkfPsr f(prior, o);
  const double r0 = f.r_now();
  for (int k = 0; k < 3000; ++k) f.update(0.4 * noise.normal());  // 16 times the variance
  CHECK(f.r_now() > 4 * r0);
}

TEST_CASE("l <= m + 1 is an error") {
  const std::vector<double> y(600, 0.0);
  AkfPsrOptions o;
  o.tau = 1;
  o.m = 3;
  o.l = 4;
  CHECK_THROWS_WITH_AS(AkfPsr(y, o), doctest::Contains("greater than m + 1"), Error);
}

TEST_CASE("m outside 2..5 is an error") {
  const std::vector<double> y(600, 0.0);
  AkfPsrOptions o;
  o.m = 6;
  CHECK_THROWS_WITH_AS(AkfPsr(y, o), doctest::Contains("outside 2..5"), Error);
}

TEST_CASE("n_max below the prior's length is an error") {
  std::vector<double> y(600);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::sin(0.2 * i);
  AkfPsrOptions o;
  o.n_max = 550;
  CHECK_THROWS_WITH_AS(AkfPsr(y, o), doctest::Contains("n_max >= n_min"), Error);
}

TEST_CASE("KD-tree and brute-force search give the same filter output") {
  const auto x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  std::vector<double> prior(x.begin(), x.begin() + 1000);
  const Normaliser n = Normaliser::fit(prior);
  for (double& v : prior) v = n.forward(v);
  AkfPsrOptions o;
  o.tau = 3;
  o.m = 3;
  o.n_max = 1500;  // the store grows, then evicts
  AkfPsr tree(prior, o);
  o.search = NeighbourSearch::brute_force;
  AkfPsr scan(prior, o);
  for (std::size_t i = 1000; i < 3000; ++i) {
    const double z = n.forward(x[i]);
    REQUIRE(tree.update(z) == scan.update(z));
  }
}
