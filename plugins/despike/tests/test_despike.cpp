// The despike plugin's tests: the filter against values worked out by hand from its definition
// (median_despike.hpp), and the plugin loaded into a pipeline on a real recording with glitches
// put in at known rows.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unistd.h>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/pipeline.hpp>
#include <driftflow/plugin.hpp>
#include <driftflow/registry.hpp>

#include "median_despike.hpp"

using despike::MedianDespike;
namespace fs = std::filesystem;

namespace {
// A prior of -1, 0, 1 repeated: median 0, MAD 1, so sigma = 1.4826.
std::vector<double> prior_m101() {
  std::vector<double> p;
  for (int i = 0; i < 100; ++i) p.insert(p.end(), {-1.0, 0.0, 1.0});
  return p;
}
}  // namespace

TEST_CASE("despike: sigma is 1.4826 times the prior's median absolute deviation") {
  MedianDespike d(5, 3);
  d.fit(prior_m101());
  CHECK(d.sigma() == doctest::Approx(1.4826).epsilon(1e-15));
}

TEST_CASE("despike: a prior mostly on one value measures spikes by its standard deviation") {
  std::vector<double> p(90, 0.0);
  p.insert(p.end(), 10, 1.0);  // mean 0.1, sum of squares 9, so std = sqrt(9 / 99)
  MedianDespike d(5, 3);
  d.fit(p);
  CHECK(d.sigma() == doctest::Approx(std::sqrt(9.0 / 99.0)).epsilon(1e-15));
}

TEST_CASE("despike: a constant prior is refused") {
  MedianDespike d(5, 3);
  CHECK_THROWS_AS(d.fit(std::vector<double>(50, 2.0)), std::invalid_argument);
}

TEST_CASE("despike: an isolated spike becomes the median of the window") {
  MedianDespike d(5, 3);  // 3 sigma = 4.4478
  d.fit(prior_m101());
  CHECK(d.step(0.5) == 0.5);  // fewer than three samples: nothing to compare with
  CHECK(d.step(-0.5) == -0.5);
  CHECK(d.step(0.2) == 0.2);    // median of {0.5, -0.5, 0.2} = 0.2
  CHECK(d.step(50.0) == 0.35);  // median of {0.5, -0.5, 0.2, 50} = (0.2 + 0.5) / 2
  CHECK(d.step(0.1) == 0.1);    // median of {0.5, -0.5, 0.2, 50, 0.1} = 0.2: not a spike
  CHECK(d.replaced() == 1);
}

TEST_CASE("despike: a burst longer than half the window passes: it is a step, not a glitch") {
  MedianDespike d(5, 3);
  d.fit(prior_m101());
  for (double x : {0.1, -0.1, 0.0, 0.1, -0.1}) CHECK(d.step(x) == x);
  CHECK(d.step(40.0) == 0.0);   // median of {-0.1, 0.0, 0.1, -0.1, 40}
  CHECK(d.step(40.0) == 0.1);   // median of {0.0, 0.1, -0.1, 40, 40}
  CHECK(d.step(40.0) == 40.0);  // median of {0.1, -0.1, 40, 40, 40}: the level has moved
  CHECK(d.replaced() == 2);
}

TEST_CASE("despike: noise within the threshold passes unchanged") {
  // Uniform noise on [-1, 1]: sigma = 1.4826 * 0.5 (MAD of a uniform), and no sample is more
  // than 2 from any median, which is under 3 sigma = 2.22.
  std::vector<double> prior, stream;
  std::uint64_t s = 12345;
  auto uniform = [&s] {
    s = s * 6364136223846793005u + 1442695040888963407u;
    return static_cast<double>(s >> 11) / 9007199254740992.0 * 2 - 1;
  };
  for (int i = 0; i < 2000; ++i) prior.push_back(uniform());
  for (int i = 0; i < 5000; ++i) stream.push_back(uniform());
  MedianDespike d(7, 3);
  d.fit(prior);
  REQUIRE(d.sigma() > 2.0 / 3);
  for (double x : stream) REQUIRE(d.step(x) == x);
  CHECK(d.replaced() == 0);
}

TEST_CASE("despike: a non-finite sample passes and does not enter the window") {
  MedianDespike d(3, 3);
  d.fit(prior_m101());
  for (double x : {0.1, 0.2, 0.3}) d.step(x);
  CHECK(std::isnan(d.step(std::numeric_limits<double>::quiet_NaN())));
  CHECK(d.step(30.0) == 0.3);  // the window is {0.2, 0.3, 30}: the NaN took no place in it
}

TEST_CASE("despike: bad settings are refused") {
  CHECK_THROWS_AS(MedianDespike(2, 3), std::invalid_argument);
  CHECK_THROWS_AS(MedianDespike(5, 0), std::invalid_argument);
}

namespace {
std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(f, line);) out.push_back(line);
  return out;
}
std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}
}  // namespace

TEST_CASE("despike: the plugin in a pipeline removes glitches put into a real MPU-6050 recording") {
  const fs::path data = DESPIKE_TEST_DATA;
  if (!fs::exists(data)) {
    MESSAGE("SKIPPED: " << data.string()
                        << " is not there; configure with -DDESPIKE_TEST_DATA=<path to "
                           "mpu6050_static_test.csv from driftflow's pipelines/data>");
    return;
  }
  const fs::path dir = fs::temp_directory_path() / ("despike-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // Glitches of +-2000 LSB (15 deg/s) on gx at known rows after the 1000-row prior, and one in
  // the prior itself.
  const std::vector<std::size_t> glitch = {500, 2000, 4321, 7777};
  std::vector<std::string> in = lines_of(data);
  const std::vector<std::string> original = in;
  REQUIRE(in.size() > 8000);
  for (std::size_t k = 0; k < glitch.size(); ++k) {
    std::vector<std::string> c = cells(in[glitch[k] + 1]);
    c[1] = std::to_string(std::stod(c[1]) + (k % 2 ? -2000 : 2000));
    std::string line = c[0];
    for (std::size_t i = 1; i < c.size(); ++i) line += "," + c[i];
    in[glitch[k] + 1] = line;
  }
  {
    std::ofstream f(dir / "glitchy.csv");
    for (const std::string& l : in) f << l << "\n";
  }
  // Through a path, not std::string(DESPIKE_PLUGIN_FILE): a literal of known length joined to
  // other strings can draw GCC 12's false -Warray-bounds at some lengths of the path.
  const std::string plugin = fs::path(DESPIKE_PLUGIN_FILE).string();
  const std::string yaml = "pipeline: despike\nprior: 1000\nplugins: [\"" + plugin +
                           "\"]\nsources: [{type: file, path: glitchy.csv, device: mpu, "
                           "columns: [gx_lsb]}]\nstages: [{type: despike.median}]\n"
                           "sinks: [{type: csv, path: out.csv}]\n";
  const driftflow::PipelineSpec spec = driftflow::load_pipeline_text(
      yaml, (dir / "p.yaml").string(), dir, driftflow::builtin_stages());
  REQUIRE(spec.plugins.size() == 1);
  CHECK(spec.plugins[0].name == "despike");
  const driftflow::RunSummary s = driftflow::run_pipeline(spec, {});
  INFO(s.error);
  REQUIRE(s.status == driftflow::RunSummary::Status::complete);
  // The glitch inside the prior window was cleaned before the later stages fit on it.
  REQUIRE(s.models.size() == 1);
  REQUIRE(s.models[0]);
  CHECK(s.models[0]->figures.at("despike_prior_replaced") == 1);
  const std::vector<std::string> out = lines_of(dir / "out.csv");
  REQUIRE(out.size() == in.size());
  std::size_t changed = 0;
  for (std::size_t r = 1001; r < out.size(); ++r) {  // after the prior: line r is row r - 1
    const std::vector<std::string> c = cells(out[r]);
    const double raw = std::stod(c[1]), comp = std::stod(c.back());
    const bool is_glitch = std::find(glitch.begin(), glitch.end(), r - 1) != glitch.end();
    if (is_glitch) {
      // Replaced by a median of its neighbours: within the recording's noise (sigma about 10
      // LSB) of what was there before the glitch.
      const double before = std::stod(cells(original[r])[1]);
      CHECK_MESSAGE(std::abs(comp - before) < 60, "row " << r - 1);
    } else if (comp != raw) {
      ++changed;
    }
  }
  // The recording's own samples pass: no real sample is 6 sigma from its median.
  CHECK(changed == 0);
  fs::remove_all(dir);
}
