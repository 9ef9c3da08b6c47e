// The README's examples: they are built, they run, and the README shows them as they are.
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/metrics.hpp>

#include "support.hpp"

TEST_CASE("the README shows the embedding example exactly as it is built") {
  const std::string readme = test::read_file(test::repo("README.md"));
  const std::string example = test::read_file(test::repo("apps/examples/compensate.cpp"));
  REQUIRE_FALSE(example.empty());
  CHECK(readme.find(example) != std::string::npos);
}

TEST_CASE("the embedding example compensates a series read from standard input") {
  const auto x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  const std::string dir = test::temp_dir("example");
  std::ostringstream in;
  in.precision(17);
  for (double v : x) in << v << '\n';
  test::write_file(dir + "/in.txt", in.str());
  const std::string cmd = std::string("'") + DRIFTFLOW_EXAMPLE_COMPENSATE + "' <'" + dir +
                          "/in.txt' >'" + dir + "/out.txt' 2>'" + dir + "/err.txt'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::istringstream out(test::read_file(dir + "/out.txt"));
  std::vector<double> y;
  double v;
  while (out >> v) y.push_back(v);
  REQUIRE(y.size() == x.size());
  for (std::size_t i = 0; i < 2000; ++i) REQUIRE(y[i] == x[i]);  // the prior window, unchanged
  const std::vector<double> raw(x.begin() + 2000, x.end()), comp(y.begin() + 2000, y.end());
  CHECK(driftflow::sample_std(comp) < driftflow::sample_std(raw));
  CHECK(test::read_file(dir + "/err.txt").find("tau ") == 0);
}

TEST_CASE("the README shows the C example and the plugin example exactly as they are built") {
  const std::string readme = test::read_file(test::repo("README.md"));
  for (const char* f : {"apps/examples/compensate.c", "apps/examples/bias_plugin.cpp"}) {
    const std::string example = test::read_file(test::repo(f));
    REQUIRE_FALSE(example.empty());
    CHECK_MESSAGE(readme.find(example) != std::string::npos, std::string(f));
  }
}

TEST_CASE("the README's CMake lines are those of the outside app the install test builds") {
  const std::string readme = test::read_file(test::repo("README.md"));
  const std::string cmake = test::read_file(test::repo("tests/install/cxx_app/CMakeLists.txt"));
  for (const char* line :
       {"find_package(driftflow 0.1 CONFIG REQUIRED)\n", "add_executable(golden_check main.cpp)\n",
        "target_link_libraries(golden_check PRIVATE driftflow::driftflow)\n"}) {
    CHECK_MESSAGE(cmake.find(line) != std::string::npos, std::string(line));
    CHECK_MESSAGE(readme.find(line) != std::string::npos, std::string(line));
  }
}

TEST_CASE("the C example gives the C++ example's outputs bit for bit") {
  const auto x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  const std::string dir = test::temp_dir("example-c");
  std::ostringstream in;
  in.precision(17);
  for (double v : x) in << v << '\n';
  test::write_file(dir + "/in.txt", in.str());
  std::vector<std::vector<double>> outs;
  for (const char* exe : {DRIFTFLOW_EXAMPLE_COMPENSATE, DRIFTFLOW_EXAMPLE_COMPENSATE_C}) {
    const std::string cmd = std::string("'") + exe + "' <'" + dir + "/in.txt' >'" + dir +
                            "/out.txt' 2>'" + dir + "/err.txt'";
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::istringstream out(test::read_file(dir + "/out.txt"));
    std::vector<double> y;
    double v;
    while (out >> v) y.push_back(v);
    outs.push_back(y);
    CHECK(test::read_file(dir + "/err.txt").find("tau ") == 0);
  }
  REQUIRE(outs[0].size() == x.size());
  CHECK(outs[0] == outs[1]);
}

TEST_CASE("the plugin example removes the prior window's mean from a real recording") {
  const std::string dir = test::temp_dir("example-bias");
  test::write_file(dir + "/p.yaml",
                   "pipeline: bias\nprior: 1000\nplugins: [\"" +
                       std::string(DRIFTFLOW_EXAMPLE_BIAS_PLUGIN) +
                       "\"]\nsources: [{type: file, path: \"" +
                       test::repo("pipelines/data/mpu6050_static_test.csv") +
                       "\", device: mpu, columns: [gx_lsb]}]\n"
                       "stages: [{type: example.bias}]\nsinks: [{type: csv, path: o.csv}]\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  REQUIRE(r.status == 0);
  std::vector<std::string> names;
  const auto cols = test::read_csv(dir + "/o.csv", &names);
  REQUIRE(names.back() == "gx_lsb_comp");
  const std::vector<double>& x = cols[1];
  const std::vector<double>& y = cols.back();
  double sum = 0;
  for (std::size_t k = 0; k < 1000; ++k) sum += x[k];
  const double bias = sum / 1000;  // the definition: the mean of the prior window
  REQUIRE(std::abs(bias) > 100);   // the axis rests about -430 LSB from zero
  for (std::size_t k = 0; k < 1000; ++k) REQUIRE(y[k] == x[k]);
  for (std::size_t k = 1000; k < x.size(); ++k) REQUIRE(y[k] == doctest::Approx(x[k] - bias));
}
