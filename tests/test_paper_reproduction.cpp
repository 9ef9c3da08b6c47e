// The paper's experiment on real data: static gyro, the first 5,000 samples as prior, the rest
// compensated, standard deviation (N-1) after against before (spec section 8).
#include <cmath>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/compensator.hpp>
#include <driftflow/metrics.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

double ratio(const std::vector<double>& x, const CompensatorOptions& o, int* tau, int* m) {
  Compensator c(o);
  std::vector<double> raw, comp;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double y = c.push(x[i]);
    if (i >= static_cast<std::size_t>(o.n_min)) {
      raw.push_back(x[i]);
      comp.push_back(y);
    }
  }
  *tau = c.tau();
  *m = c.m();
  return sample_std(comp) / sample_std(raw);
}

}  // namespace

TEST_CASE("paper reproduction on the shipped MPU-6050 recording: std ratio <= 0.65 per axis") {
  const std::string file = test::kMpu;
  CompensatorOptions o;  // n_min 5000, C-C estimate, l = 2m + 2
  o.transition = Transition::paper;
  o.adaptive = Adaptive::none;
  o.clip_apply = ClipApply::stream;
  for (const char* axis : {"gx_lsb", "gy_lsb", "gz_lsb"}) {
    int tau = 0, m = 0;
    const double r = ratio(test::read_column(file, axis), o, &tau, &m);
    MESSAGE(
        std::string(axis) << ": compensated/raw std = " << r << " (tau " << tau << ", m " << m
                          << "; the paper reports 0.1041 / 0.2731 = 0.381 on its own MPU-6050)");
    CHECK(r <= 0.65);
  }
}

TEST_CASE("paper reproduction on the ADIS16405 recording (n_min 5000, 20,000 evaluated)") {
  if (!test::need_shared("the ADIS16405 recording (its licence forbids shipping it)")) return;
  const std::string file =
      *test::shared_dir() + "/data/adis16405_smac_imudata/adis16405_imu1_static_first320000.csv";
  CompensatorOptions o;
  o.transition = Transition::paper;
  o.adaptive = Adaptive::none;
  o.clip_apply = ClipApply::stream;
  for (const char* axis : {"gx_dps", "gy_dps", "gz_dps"}) {
    int tau = 0, m = 0;
    const double r = ratio(test::read_column(file, axis, 25000), o, &tau, &m);
    MESSAGE(std::string(axis) << ": compensated/raw std = " << r << " (tau " << tau << ", m " << m
                              << ")");
    CHECK(r <= 0.65);
  }
}
