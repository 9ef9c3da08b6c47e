// The Allan analysis: its estimators against their definitions (computed here, and by an
// independent numpy script when numpy is there), its confidence intervals against chi-square
// tables, the noise terms recovered from synthetic noise of known parameters, the units against
// hand-computed values, and `driftflow allan` on the shipped recording.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <driftflow/allan.hpp>
#include <driftflow/error.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

struct Direct {
  double adev, mdev, hdev;
};

// The three deviations at cluster size m straight from their definitions (allan.hpp), in long
// double, the modified one as the double sum it is written as.
Direct direct(const std::vector<double>& y, double rate, std::size_t m) {
  const long double tau0 = 1.0L / rate, tau = m * tau0;
  std::vector<long double> x(y.size() + 1, 0.0L);
  for (std::size_t k = 0; k < y.size(); ++k) x[k + 1] = x[k] + y[k] * tau0;
  const std::size_t n = x.size();
  long double a = 0, h = 0, mod = 0;
  for (std::size_t i = 0; i + 2 * m < n; ++i) {
    const long double d = x[i + 2 * m] - 2 * x[i + m] + x[i];
    a += d * d;
  }
  for (std::size_t i = 0; i + 3 * m < n; ++i) {
    const long double d = x[i + 3 * m] - 3 * x[i + 2 * m] + 3 * x[i + m] - x[i];
    h += d * d;
  }
  for (std::size_t j = 0; j + 3 * m <= n; ++j) {  // j + 3m - 1 <= n - 1
    long double s = 0;
    for (std::size_t i = j; i < j + m; ++i) s += x[i + 2 * m] - 2 * x[i + m] + x[i];
    mod += s * s;
  }
  const long double nd = static_cast<long double>(n), md = static_cast<long double>(m);
  return {static_cast<double>(std::sqrt(a / (2 * tau * tau * (nd - 2 * md)))),
          static_cast<double>(std::sqrt(mod / (2 * md * md * tau * tau * (nd - 3 * md + 1)))),
          static_cast<double>(std::sqrt(h / (6 * tau * tau * (nd - 3 * md))))};
}

// A rate far from zero (so the phase grows large), white noise and a random walk: the case
// where a plain double phase loses digits.
std::vector<double> drifting(std::size_t n, std::uint64_t seed) {
  test::Noise noise(seed);
  std::vector<double> y(n);
  double walk = 0;
  for (double& v : y) {
    walk += 0.002 * noise.normal();
    v = 250 + walk + 0.3 * noise.normal();
  }
  return y;
}

AllanResult analyse(const std::vector<double>& y, AllanOptions o) {
  if (o.expected_samples == 0) o.expected_samples = y.size();
  AllanAnalysis a(o);
  a.add(y);
  return a.result();
}

}  // namespace

TEST_CASE("allan: the three deviations equal their definitions to 1e-9 at every octave") {
  const std::vector<double> y = drifting(20000, 7);
  AllanOptions o;
  o.rate_hz = 100;
  const AllanResult r = analyse(y, o);
  REQUIRE(r.m.size() == 12);  // 1 .. 2048: 20000 / 2048 >= 9, 20000 / 4096 < 9
  CHECK(r.m.back() == 2048);
  for (std::size_t i = 0; i < r.m.size(); ++i) {
    CAPTURE(r.m[i]);
    const Direct d = direct(y, 100, r.m[i]);
    CHECK(r.tau_s[i] == doctest::Approx(r.m[i] / 100.0).scale(0).epsilon(1e-15));
    CHECK(r.adev[i] == doctest::Approx(d.adev).scale(0).epsilon(1e-9));
    CHECK(r.mdev[i] == doctest::Approx(d.mdev).scale(0).epsilon(1e-9));
    CHECK(r.hdev[i] == doctest::Approx(d.hdev).scale(0).epsilon(1e-9));
    CHECK(r.clusters[i] == 20000 / r.m[i]);
  }
}

TEST_CASE("allan: decade and all spacings give the cluster sizes they name") {
  CHECK(cluster_sizes(TauSpacing::octave, 10, 100) ==
        std::vector<std::uint64_t>{1, 2, 4, 8, 16, 32, 64});
  CHECK(cluster_sizes(TauSpacing::decade, 4, 100) ==
        std::vector<std::uint64_t>{1, 2, 3, 6, 10, 18, 32, 56, 100});
  CHECK(cluster_sizes(TauSpacing::all, 10, 5) == std::vector<std::uint64_t>{1, 2, 3, 4, 5});
  // And the deviations there are the definitions too.
  const std::vector<double> y = drifting(3000, 3);
  AllanOptions o;
  o.rate_hz = 50;
  o.spacing = TauSpacing::all;
  const AllanResult r = analyse(y, o);
  REQUIRE(r.m.size() == 333);
  for (std::size_t m : {1, 17, 333}) {
    const Direct d = direct(y, 50, m);
    CHECK(r.adev[m - 1] == doctest::Approx(d.adev).scale(0).epsilon(1e-9));
    CHECK(r.mdev[m - 1] == doctest::Approx(d.mdev).scale(0).epsilon(1e-9));
  }
}

TEST_CASE(
    "allan: rates added one at a time or in blocks of any size give the same curve, bit for bit") {
  // The rates are taken in blocks of 4096 whatever the calls, so the tool (a file's chunks),
  // the report (one rate at a time) and the Python package (a whole array) agree exactly.
  const std::vector<double> y = drifting(12000, 11);
  AllanOptions o;
  o.rate_hz = 200;
  o.expected_samples = y.size();
  AllanAnalysis one(o), blocks(o);
  for (double v : y) one.add(v);
  for (std::size_t i = 0; i < y.size(); i += 777)
    blocks.add(std::span<const double>(y).subspan(i, std::min<std::size_t>(777, y.size() - i)));
  const AllanResult a = one.result(), b = blocks.result(), c = analyse(y, o);
  REQUIRE(a.adev.size() == c.adev.size());
  CHECK(a.adev == c.adev);
  CHECK(b.adev == c.adev);
  CHECK(a.mdev == c.mdev);
  CHECK(b.mdev == c.mdev);
  CHECK(b.hdev == c.hdev);
}

TEST_CASE("allan: a series longer than expected is analysed up to the expected m_max") {
  const std::vector<double> y = drifting(9000, 5);
  AllanOptions o;
  o.rate_hz = 10;
  o.expected_samples = 900;  // m_max = 100: the ring is sized for it
  const AllanResult r = analyse(y, o);
  CHECK(r.m.back() == 64);
  const Direct d = direct(y, 10, 64);
  CHECK(r.adev.back() == doctest::Approx(d.adev).scale(0).epsilon(1e-9));
}

TEST_CASE("allan: the phase buffer is bounded by the largest cluster size, not the length") {
  AllanOptions o;
  o.rate_hz = 400;
  o.expected_samples = 5760000;  // 4 h at 400 Hz: m_max = 640,000
  const AllanAnalysis a(o);
  // 4 arrays of doubles, a power of two >= 3 m_max + 1 + 4096 values: 2^21.
  CHECK(a.buffer_bytes() == 4 * 8 * (std::size_t{1} << 21));
  o.max_tau_s = 100;  // m_max = 40,000: 2^17
  CHECK(AllanAnalysis(o).buffer_bytes() == 4 * 8 * (std::size_t{1} << 17));
}

TEST_CASE("allan: bad options and a non-finite rate are errors") {
  AllanOptions o;
  CHECK_THROWS_WITH_AS(AllanAnalysis{o}, doctest::Contains("sample rate"), Error);
  o.rate_hz = 100;
  CHECK_THROWS_WITH_AS(AllanAnalysis{o}, doctest::Contains("expected_samples"), Error);
  o.expected_samples = 1000;
  AllanAnalysis a(o);
  a.add(1.0);
  CHECK_THROWS_WITH_AS(a.add(std::nan("")), "allan: sample 1 is not a finite number", Error);
}

TEST_CASE(
    "allan: a bound on the cluster time beyond every count bounds nothing, and inf is refused") {
  // 1e18 s at 100 Hz is 1e20 samples, past any 64-bit count: once cast, it gave one cluster time.
  AllanOptions o;
  o.rate_hz = 100;
  o.expected_samples = 9000;
  const std::size_t unbounded = AllanAnalysis(o).buffer_bytes();
  o.max_tau_s = 1e18;
  CHECK(AllanAnalysis(o).buffer_bytes() == unbounded);
  for (const double bad : {-1.0, double(INFINITY), double(NAN)}) {
    o.max_tau_s = bad;
    CHECK_THROWS_WITH_AS(AllanAnalysis{o}, doctest::Contains("max_tau_s must be a positive number"),
                         Error);
  }
}

TEST_CASE("allan: chi-square quantiles equal the tables") {
  // Abramowitz and Stegun, table 26.8; NIST/SEMATECH e-Handbook, 1.3.6.7.4.
  CHECK(chi_square_quantile(0.025, 1) == doctest::Approx(0.000982069).scale(0).epsilon(1e-5));
  CHECK(chi_square_quantile(0.975, 1) == doctest::Approx(5.023886).scale(0).epsilon(1e-6));
  CHECK(chi_square_quantile(0.025, 10) == doctest::Approx(3.246973).scale(0).epsilon(1e-6));
  CHECK(chi_square_quantile(0.975, 10) == doctest::Approx(20.483177).scale(0).epsilon(1e-6));
  CHECK(chi_square_quantile(0.05, 100) == doctest::Approx(77.929465).scale(0).epsilon(1e-6));
  CHECK(chi_square_quantile(0.95, 100) == doctest::Approx(124.342113).scale(0).epsilon(1e-6));
  CHECK(chi_square_cdf(2, 2) == doctest::Approx(1 - std::exp(-1.0)).scale(0).epsilon(1e-14));
}

TEST_CASE("allan: the equivalent degrees of freedom are NIST SP 1065's, and bound the interval") {
  // White FM at m = 1 of N phase points: (3 (N-1) / 2 - 2 (N-2) / N) 4 / 9.
  CHECK(allan_edf(1001, 1, 0) == doctest::Approx((1500.0 - 2.0 * 999 / 1001) * 4 / 9).scale(0));
  // Random-walk FM, N = 1001, m = 100: (N-2) / (m (N-3)^2) ((N-1)^2 - 3m(N-1) + 4m^2).
  CHECK(allan_edf(1001, 100, -2) ==
        doctest::Approx(999.0 / (100 * 998.0 * 998) * (1e6 - 300000 + 40000)).scale(0));
  CHECK(noise_alpha(-2) == 2);
  CHECK(noise_alpha(-1) == 0);
  CHECK(noise_alpha(0) == -1);
  CHECK(noise_alpha(1) == -2);
  double lo = 0, hi = 0;
  deviation_interval(1.0, 10, 0.95, lo, hi);
  CHECK(lo == doctest::Approx(std::sqrt(10 / 20.483177)).scale(0).epsilon(1e-6));
  CHECK(hi == doctest::Approx(std::sqrt(10 / 3.246973)).scale(0).epsilon(1e-6));
}

// White noise of density N and a random walk of the rate of density K, with a flicker-like
// wander (a sum of Gauss-Markov processes one decade apart) between them: N and K come back
// within 5% from the slopes -1/2 and +1/2, B is read where the curve is flat.
TEST_CASE("allan: N and K of synthetic noise come back within 5%, with the ranges they used") {
  const double rate = 100, tau0 = 1 / rate, n_true = 0.005, k_true = 0.002;
#ifdef DRIFTFLOW_SANITIZED
  const std::vector<std::uint64_t> seeds = {1};  // the same code; minutes under the sanitizers
#else
  const std::vector<std::uint64_t> seeds = {1, 2, 3};
#endif
  for (const std::uint64_t seed : seeds) {
    CAPTURE(seed);
    test::Noise noise(seed);
    std::vector<double> y(3000000);
    double walk = 0;
    double gm[3] = {0, 0, 0};
    const double tc[3] = {1, 10, 100};
    for (double& v : y) {
      walk += k_true * std::sqrt(tau0) * noise.normal();
      double flicker = 0;
      for (int j = 0; j < 3; ++j) {
        const double a = std::exp(-tau0 / tc[j]);
        gm[j] = a * gm[j] + std::sqrt(1 - a * a) * 0.0004 * noise.normal();
        flicker += gm[j];
      }
      v = n_true / std::sqrt(tau0) * noise.normal() + walk + flicker;
    }
    AllanOptions o;
    o.rate_hz = rate;
    o.min_clusters = 50;
    const AllanResult r = analyse(y, o);
    const NoiseParameters& p = r.noise;
    MESSAGE("seed " << seed << ": N " << p.arw_N.value << " (" << p.arw_N.points << " points), K "
                    << p.rrw_K.value << " (" << p.rrw_K.points << " points)");
    CHECK_FALSE(p.arw_N.is_bound);
    CHECK_FALSE(p.rrw_K.is_bound);
    CHECK(p.arw_N.value == doctest::Approx(n_true).scale(0).epsilon(0.05));
    CHECK(p.rrw_K.value == doctest::Approx(k_true).scale(0).epsilon(0.05));
    CHECK(p.arw_N.tau_hi_s < p.rrw_K.tau_lo_s);
    CHECK(p.bias_instability_tau_s > p.arw_N.tau_hi_s);
    CHECK(p.bias_instability_tau_s < p.rrw_K.tau_lo_s);
  }
}

TEST_CASE("allan: white noise alone gives N, and B and K only as bounds") {
  test::Noise noise(9);
  std::vector<double> y(200000);
  for (double& v : y) v = 0.1 * noise.normal();  // N = 0.1 / sqrt(100) = 0.01
  AllanOptions o;
  o.rate_hz = 100;
  const AllanResult r = analyse(y, o);
  CHECK(r.noise.arw_N.value == doctest::Approx(0.01).scale(0).epsilon(0.03));
  CHECK(r.noise.bias_instability_B.is_bound);
  CHECK(r.noise.rrw_K.is_bound);
  // A bound lies above the truth: K's line through the lowest point allowed.
  CHECK(r.noise.rrw_K.value > 0);
}

TEST_CASE("allan: the units of data sheets and Kalibr, against hand-computed values") {
  // N = 0.01 deg/s sqrt(s) = 0.6 deg/sqrt(h) = 1.745329e-4 rad/s/sqrt(Hz).
  CHECK(arw_deg_per_sqrt_h(0.01, RateUnit::deg_per_s) == doctest::Approx(0.6).scale(0));
  CHECK(arw_rad_per_s_sqrt_hz(0.01, RateUnit::deg_per_s) == doctest::Approx(1.7453293e-4).scale(0));
  CHECK(arw_rad_per_s_sqrt_hz(2e-4, RateUnit::rad_per_s) == 2e-4);
  // B = 0.001 deg/s = 3.6 deg/h; in rad/s, 0.001 rad/s = 206.2648 deg/h.
  CHECK(bias_deg_per_h(0.001, RateUnit::deg_per_s) == doctest::Approx(3.6).scale(0));
  CHECK(bias_deg_per_h(0.001, RateUnit::rad_per_s) == doctest::Approx(206.26481).scale(0));
  // K = 1e-4 deg/s/sqrt(s) = 21.6 deg/h/sqrt(h) = 1.745329e-6 rad/s^2/sqrt(Hz).
  CHECK(rrw_deg_per_h_sqrt_h(1e-4, RateUnit::deg_per_s) == doctest::Approx(21.6).scale(0));
  CHECK(rrw_rad_per_s2_sqrt_hz(1e-4, RateUnit::deg_per_s) ==
        doctest::Approx(1.7453293e-6).scale(0));
  CHECK(std::isnan(bias_deg_per_h(1, RateUnit::other)));
}

TEST_CASE("allan cli: the shipped recording: a table, the JSON contract and a Kalibr file") {
  const std::string dir = test::temp_dir("allan-cli");
  const test::Run r = test::driftflow(
      "allan '" + test::kMpu + "' --columns gx_lsb,gy_lsb,gz_lsb --scale 131 --json '" + dir +
      "/a.json' --kalibr '" + dir + "/imu.yaml' --rostopic /mpu/imu --plot '" + dir + "/a.svg'");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  CHECK(r.out.find("N (deg/sqrt(h))") != std::string::npos);
  CHECK(r.out.find("gz_lsb") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir + "/a.json"));
  for (const char* c : {"gx_lsb", "gy_lsb", "gz_lsb"}) {
    CAPTURE(c);
    const nlohmann::json& o = j[c];
    CHECK(o["rate_hz"].get<double>() == doctest::Approx(100).scale(0).epsilon(1e-6));
    CHECK(o["n"] == 9986);
    CHECK(o["unit"] == "deg/s");
    for (const char* k : {"tau_s", "adev", "adev_lo", "adev_hi", "mdev", "hdev", "clusters"})
      CHECK(o[k].size() == o["tau_s"].size());
    CHECK(o["tau_s"].size() == 11);  // 0.01 .. 10.24 s: 9986 / 1024 >= 9
    for (std::size_t i = 0; i < o["adev"].size(); ++i) {
      CHECK(o["adev_lo"][i].get<double>() < o["adev"][i].get<double>());
      CHECK(o["adev"][i].get<double>() < o["adev_hi"][i].get<double>());
    }
    for (const char* k :
         {"quantisation_Q", "arw_N", "bias_instability_B", "rrw_K", "rate_ramp_R"}) {
      CHECK(o["noise"][k].contains("value"));
      CHECK(o["noise"][k].contains("unit"));
      CHECK(o["noise"][k]["tau_range_s"].size() == 2);
    }
    CHECK(o["noise"]["arw_N"]["unit"] == "deg/sqrt(s)");
    CHECK(o["noise"]["arw_N"]["deg_per_sqrt_h"].get<double>() ==
          doctest::Approx(60 * o["noise"]["arw_N"]["value"].get<double>()).scale(0));
    CHECK(o["kalibr"]["gyroscope_noise_density"].get<double>() ==
          doctest::Approx(o["noise"]["arw_N"]["value"].get<double>() * std::numbers::pi / 180)
              .scale(0));
  }
  const YAML::Node imu = YAML::LoadFile(dir + "/imu.yaml");
  CHECK(imu["rostopic"].as<std::string>() == "/mpu/imu");
  CHECK(imu["update_rate"].as<double>() == doctest::Approx(100).scale(0).epsilon(1e-6));
  double n = 0;
  for (const char* c : {"gx_lsb", "gy_lsb", "gz_lsb"})
    n += j[c]["kalibr"]["gyroscope_noise_density"].get<double>() / 3;
  CHECK(imu["gyroscope_noise_density"].as<double>() == doctest::Approx(n).scale(0).epsilon(1e-5));
  CHECK(imu["gyroscope_random_walk"].as<double>() > 0);
  CHECK_FALSE(imu["accelerometer_noise_density"]);
  const std::string svg = test::read_file(dir + "/a.svg");
  CHECK(svg.find("N = ") != std::string::npos);
  CHECK(svg.find("Allan deviation (deg/s)") != std::string::npos);
}

// The independent check: tests/allan_reference.py computes the three deviations with numpy in
// extended precision from their definitions.
TEST_CASE("allan cli: the deviations equal an independent numpy computation to 1e-9") {
  std::string python;
  for (const char* p : {"/usr/bin/python3", "python3"}) {
    if (std::system((std::string(p) + " -c 'import numpy' >/dev/null 2>&1").c_str()) == 0) {
      python = p;
      break;
    }
  }
  if (python.empty()) {
    MESSAGE("SKIPPED: python3-numpy is not installed (scripts/install-deps.sh installs it)");
    return;
  }
  std::vector<std::pair<std::string, std::string>> files = {{test::kMpu, "gx_lsb"}};
  if (const auto shared = test::shared_dir()) {
    files.push_back(
        {*shared + "/data/memsense_ansfl_rapidgyrocal/memsense_test_rec00.csv", "ch0_dps"});
    files.push_back({*shared + "/data/euroc_mh01_adis16448/euroc_mh01_imu0_gyro.csv", "gz_rads"});
  } else {
    MESSAGE("the shared data set is absent: the shipped recording only");
  }
  const std::string dir = test::temp_dir("allan-numpy");
  for (const auto& file_column : files) {
    // Not a structured binding: clang 14 cannot capture one in CAPTURE's lambda.
    const std::string& file = file_column.first;
    const std::string& column = file_column.second;
    CAPTURE(file);
    const test::Run r = test::driftflow("allan '" + file + "' --columns " + column +
                                        " --taus decade:5 --quiet --json '" + dir + "/a.json'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const nlohmann::json a = nlohmann::json::parse(test::read_file(dir + "/a.json"))[column];
    std::string ms;
    for (const auto& m : a["m"]) {
      if (!ms.empty()) ms += ',';
      ms += std::to_string(m.get<long>());
    }
    const std::string cmd = python + " '" + test::repo("tests/allan_reference.py") + "' '" + file +
                            "' " + column + " 1 " + std::to_string(a["rate_hz"].get<double>()) +
                            " " + ms + " > '" + dir + "/ref.json'";
    REQUIRE(std::system(cmd.c_str()) == 0);
    const nlohmann::json ref = nlohmann::json::parse(test::read_file(dir + "/ref.json"));
    REQUIRE(ref["adev"].size() == a["adev"].size());
    for (std::size_t i = 0; i < a["adev"].size(); ++i) {
      CAPTURE(a["m"][i]);
      for (const char* k : {"adev", "mdev", "hdev"})
        CHECK(a[k][i].get<double>() ==
              doctest::Approx(ref[k][i].get<double>()).scale(0).epsilon(1e-9));
    }
  }
}

TEST_CASE("allan cli: a spacing it does not know is an error naming the flag") {
  const test::Run r = test::driftflow("allan '" + test::kMpu + "' --taus weekly");
  CHECK(r.status == 2);
  CHECK(r.err.find("--taus weekly: octave, decade, decade:N or all") != std::string::npos);
  const test::Run big = test::driftflow("allan '" + test::kMpu + "' --taus decade:99999999999");
  CHECK(big.status == 2);
  CHECK(big.err.find("decade:N needs N, points per decade, from 1 to 1000") != std::string::npos);
}

TEST_CASE("allan cli: --max-tau given must be a bound, --min-clusters is shown as given") {
  for (const char* v : {"0", "-0", "nan", "inf"}) {
    CAPTURE(v);
    const test::Run r = test::driftflow("allan '" + test::kMpu + "' --quiet --max-tau " + v);
    CHECK(r.status == 2);
    CHECK(r.err.find("--max-tau must be a positive number of seconds") != std::string::npos);
  }
  // 1e10 once came out as -2147483648 clusters.
  const test::Run r = test::driftflow("allan '" + test::kMpu + "' --quiet --min-clusters 1e10");
  CHECK(r.status == 2);
  CHECK(r.err.find("9986 rows are too few for 1e+10 clusters") != std::string::npos);
}

TEST_CASE("allan: a rate beyond 1e100 is an error naming it, not a curve of NaN") {
  AllanOptions o;
  o.rate_hz = 100;
  o.expected_samples = 1000;
  AllanAnalysis a(o);
  a.add(std::vector<double>(10, 1.0));
  try {
    a.add(std::vector<double>{2.0, 1e200});
    FAIL("no error");
  } catch (const Error& e) {
    REQUIRE(e.sample().has_value());
    CHECK(*e.sample() == 11);
    CHECK(std::string(e.what()).find("beyond 1e100 in magnitude") != std::string::npos);
  }
  // The CLI names the file, the column and the row, and writes no Kalibr file of nan.
  const std::string dir = test::temp_dir("allan-huge");
  std::vector<std::string> lines = test::lines_of(test::read_file(test::kMpu));
  std::string& l = lines[700];  // data row 700
  const std::size_t c1 = l.find(','), c2 = l.find(',', c1 + 1);
  l.replace(c1 + 1, c2 - c1 - 1, "1e200");
  test::write_file(dir + "/d.csv", test::joined(lines));
  const test::Run r =
      test::driftflow("allan '" + dir + "/d.csv' --scale 131 --kalibr '" + dir + "/k.yaml'");
  CHECK(r.status == 2);
  CHECK(r.err.find("d.csv: column 'gx_lsb': data row 700 is ") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/k.yaml"));
}

TEST_CASE("allan cli: a cell that is not a number is named, with what allan needs of it") {
  // It once ended "(bad_rows: fail)", an option the command does not have.
  const std::string dir = test::temp_dir("allan-bad-cell");
  std::vector<std::string> lines = test::lines_of(test::read_file(test::kMpu));
  std::string& l = lines[2500];
  l.replace(l.find(',') + 1, l.find(',', l.find(',') + 1) - l.find(',') - 1, "-4x0");
  test::write_file(dir + "/d.csv", test::joined(lines));
  const test::Run r = test::driftflow("allan '" + dir + "/d.csv' --scale 131");
  CHECK(r.status == 2);
  CHECK(r.err.find("d.csv:2501:7: column 'gx_lsb': '-4x0' is not a number (the Allan analysis "
                   "needs every row") != std::string::npos);
  CHECK(r.err.find("bad_rows") == std::string::npos);
}

TEST_CASE("allan cli: two outputs on one file are refused before the pass") {
  const std::string dir = test::temp_dir("allan-same-out");
  const test::Run r = test::driftflow("allan '" + test::kMpu + "' --quiet --json '" + dir +
                                      "/a.out' --plot '" + dir + "/./a.out'");
  CHECK(r.status == 2);
  CHECK(r.err.find("--plot and --json name the same file") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/a.out"));
  // Standard output twice would interleave two formats.
  const test::Run both = test::driftflow("allan '" + test::kMpu + "' --kalibr - --json -");
  CHECK(both.status == 2);
  CHECK(both.err.find("--kalibr and --json name the same file") != std::string::npos);
}

TEST_CASE("allan cli: a file without time and without --rate is an error saying so") {
  const std::string dir = test::temp_dir("allan-norate");
  test::write_file(dir + "/d.csv", "x\n1\n2\n3\n");
  const test::Run r = test::driftflow("allan '" + dir + "/d.csv'");
  CHECK(r.status == 2);
  CHECK(r.err.find("no sample rate") != std::string::npos);
}

TEST_CASE("allan cli: a short file's time column gives its rate, and bad stamps are named") {
  // 60 rows at 100 Hz: fewer than the 100 steps the period was once taken from, so the rate was
  // missing and the message said there was no time column.
  const std::string dir = test::temp_dir("allan-short-time");
  std::string text = "t_s,x\n";
  for (int i = 0; i < 60; ++i)
    text += std::to_string(0.01 * i) + "," + std::to_string((i * 7919) % 13) + "\n";
  test::write_file(dir + "/d.csv", text);
  const test::Run r = test::driftflow("allan '" + dir + "/d.csv'");
  CHECK_MESSAGE(r.status == 0, r.err);
  CHECK(r.out.find("60 rows at 100 Hz") != std::string::npos);
  // One stamp far ahead (line 3): the rate is read from the rest, and a warning names it.
  std::string ahead = "t_s,x\n0,1\n1000,2\n";
  for (int i = 2; i < 60; ++i) ahead += std::to_string(0.01 * i) + ",3\n";
  test::write_file(dir + "/a.csv", ahead);
  const test::Run a = test::driftflow("allan '" + dir + "/a.csv'");
  CHECK_MESSAGE(a.status == 0, a.err);
  CHECK(a.out.find("60 rows at 100 Hz") != std::string::npos);
  CHECK(a.err.find("a.csv: time stamps: 1 out of order, 1 jump (lines 3, 4); the analysis "
                   "takes the rows as evenly spaced at 100 Hz") != std::string::npos);
  // Every stamp after line 2 before the one before it: the rate cannot be read, and it says why.
  std::string bad = "t_s,x\n";
  for (int i = 0; i < 60; ++i) bad += std::to_string(0.6 - 0.01 * i) + ",3\n";
  test::write_file(dir + "/b.csv", bad);
  const test::Run b = test::driftflow("allan '" + dir + "/b.csv'");
  CHECK(b.status == 2);
  CHECK(b.err.find("no sample rate: its time stamps give none (59 out of order or unreadable, "
                   "the first at line 3); give --rate") != std::string::npos);
}

TEST_CASE("allan cli: too few rows for one cluster time is an error naming them") {
  const std::string dir = test::temp_dir("allan-short");
  test::write_file(dir + "/d.csv", "x\n1\n2\n3\n");
  const test::Run r = test::driftflow("allan '" + dir + "/d.csv' --rate 10");
  CHECK(r.status == 2);
  CHECK(r.err.find("3 rows are too few") != std::string::npos);
}

TEST_CASE("allan cli: a pipe without --max-tau is an error, with it the rows are read") {
  // The file piped in (test::driftflow puts `env` before the tool on its command line).
  const std::string pipe = "cat '" + test::kMpu + "' |";
  const test::Run r = test::driftflow("allan /dev/stdin --scale 131", pipe);
  CHECK(r.status == 2);
  CHECK(r.err.find("give --max-tau") != std::string::npos);
  const test::Run ok = test::driftflow("allan /dev/stdin --scale 131 --max-tau 5", pipe);
  CHECK_MESSAGE(ok.status == 0, ok.err);
  CHECK(ok.out.find("9986 rows") != std::string::npos);
}

// A constant rate (rest_level's output at rest) has a zero deviation and no slope anywhere.
TEST_CASE("allan: a constant series gives zero deviations and reads no term") {
  AllanOptions o;
  o.rate_hz = 100;
  const AllanResult r = analyse(std::vector<double>(5000, 0.25), o);
  REQUIRE_FALSE(r.adev.empty());
  for (double v : r.adev) CHECK(v == 0);
  CHECK(std::isnan(r.noise.arw_N.value));
  CHECK(std::isnan(r.noise.bias_instability_B.value));
  const double tau[] = {0.01, 0.02, 0.04}, adev[] = {0.1, 0.0, 0.05};
  CHECK(identify_noise(tau, adev).arw_N.points <= 2);  // the zero point is left out
}

TEST_CASE("allan cli: --accel adds the accelerometer's fields to the Kalibr file") {
  const std::string dir = test::temp_dir("allan-accel");
  test::Noise noise(21);
  std::string csv = "t_s,gx_dps,ax\n";
  for (int i = 0; i < 20000; ++i) {
    csv += std::to_string(i * 0.005) + "," + std::to_string(0.1 * noise.normal()) + "," +
           std::to_string(9.81 + 0.02 * noise.normal()) + "\n";
  }
  test::write_file(dir + "/imu.csv", csv);
  const test::Run r =
      test::driftflow("allan '" + dir + "/imu.csv' --columns gx_dps --accel ax --json '" + dir +
                      "/a.json' --kalibr '" + dir + "/imu.yaml' --quiet");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir + "/a.json"));
  CHECK(j["ax"]["unit"] == "m/s^2");
  const YAML::Node imu = YAML::LoadFile(dir + "/imu.yaml");
  CHECK(imu["update_rate"].as<double>() == doctest::Approx(200).scale(0).epsilon(1e-6));
  CHECK(imu["accelerometer_noise_density"].as<double>() ==
        doctest::Approx(j["ax"]["noise"]["arw_N"]["value"].get<double>()).scale(0).epsilon(1e-5));
  CHECK(imu["accelerometer_random_walk"].as<double>() ==
        doctest::Approx(j["ax"]["noise"]["rrw_K"]["value"].get<double>()).scale(0).epsilon(1e-5));
  // White noise of 0.02 m/s^2 per sample at 200 Hz: N = 0.02 / sqrt(200).
  CHECK(imu["accelerometer_noise_density"].as<double>() ==
        doctest::Approx(0.02 / std::sqrt(200.0)).scale(0).epsilon(0.05));
}
