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
