// The README's examples: they are built, they run, and the README shows them as they are.
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/metrics.hpp>

#include "support.hpp"

namespace {

// Runs an example program with x on standard input, one number per line; returns what it
// printed, one number per line, and its standard error in `err`.
std::vector<double> run_example(const char* exe, const std::vector<double>& x, std::string& err) {
  const std::string dir = test::temp_dir("example");
  std::ostringstream in;
  in.precision(17);
  for (double v : x) in << v << '\n';
  test::write_file(dir + "/in.txt", in.str());
  const std::string cmd = std::string("'") + exe + "' <'" + dir + "/in.txt' >'" + dir +
                          "/out.txt' 2>'" + dir + "/err.txt'";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::istringstream out(test::read_file(dir + "/out.txt"));
  std::vector<double> y;
  double v;
  while (out >> v) y.push_back(v);
  err = test::read_file(dir + "/err.txt");
  return y;
}

}  // namespace

TEST_CASE("the README shows the embedding example exactly as it is built") {
  const std::string readme = test::read_file(test::repo("README.md"));
  const std::string example = test::read_file(test::repo("apps/examples/compensate.cpp"));
  REQUIRE_FALSE(example.empty());
  CHECK(readme.find(example) != std::string::npos);
}

TEST_CASE("the embedding example compensates a series read from standard input") {
  const auto x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  std::string err;
  const std::vector<double> y = run_example(test::built::example_compensate, x, err);
  REQUIRE(y.size() == x.size());
  for (std::size_t i = 0; i < 2000; ++i) REQUIRE(y[i] == x[i]);  // the prior window, unchanged
  const std::vector<double> raw(x.begin() + 2000, x.end()), comp(y.begin() + 2000, y.end());
  CHECK(driftflow::sample_std(comp) < driftflow::sample_std(raw));
  CHECK(err.find("tau ") == 0);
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
  std::string err_cpp, err_c;
  const std::vector<double> cpp = run_example(test::built::example_compensate, x, err_cpp);
  const std::vector<double> c = run_example(test::built::example_compensate_c, x, err_c);
  REQUIRE(cpp.size() == x.size());
  CHECK(cpp == c);
  CHECK(err_c.find("tau ") == 0);
}

TEST_CASE("the plugin example removes the prior window's mean from a real recording") {
  const std::string dir = test::temp_dir("example-bias");
  test::write_file(dir + "/p.yaml",
                   "pipeline: bias\nprior: 1000\nplugins: [\"" +
                       std::string(test::built::example_bias_plugin) +
                       "\"]\nsources: [{type: file, path: \"" + test::kMpu +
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

TEST_CASE("the README's demo command is the one scripts/demo.sh runs, and it runs") {
  const std::string readme = test::read_file(test::repo("README.md"));
  const std::string demo = test::read_file(test::repo("scripts/demo.sh"));
  const std::string tool = "build/driftflow ";
  const auto a = readme.find("```sh\n" + tool + "filter ");
  REQUIRE(a != std::string::npos);
  const std::string cmd = readme.substr(a + 6, readme.find("\n```", a + 6) - (a + 6));
  CHECK(demo.find("./" + cmd) != std::string::npos);
  // Run it with the built tool from the repository's top, writing into a folder of this test.
  const std::string dir = test::temp_dir("demo");
  std::istringstream words(cmd.substr(tool.size()));
  std::string args, w;
  while (words >> w) {
    if (w == "\\") continue;  // a line continuation
    if (w.rfind("out/demo/", 0) == 0) w = dir + "/" + w.substr(9);
    if (w.rfind("pipelines/", 0) == 0) w = test::repo(w);
    args += " '" + w + "'";
  }
  const test::Run r = test::driftflow(args);
  CHECK_MESSAGE(r.status == 0, r.err);
  CHECK(test::read_file(dir + "/report.json").find("\"gx_lsb\"") != std::string::npos);
  // The README shows what it prints: "docs: every printed output is what its command prints
  // now" (tests/test_docs.cpp) checks the block after it.
  // The first marker after the demo's block, with no other command block between.
  const auto m = readme.find("<!-- output of the command above", a);
  REQUIRE(m != std::string::npos);
  CHECK(readme.find("```sh", a + 6) > m);
}

TEST_CASE("library: it exports the public API and the marked internal headers, nothing else") {
  // nm lists the library's dynamic symbols (binutils comes with the compiler).
  const std::string dir = test::temp_dir("exports");
  const std::string cmd = std::string("nm -DC --defined-only '") + test::built::library + "' > '" +
                          dir + "/symbols' 2>/dev/null";
  if (std::system(cmd.c_str()) != 0) {
    MESSAGE("skipped: nm could not read the library");
    return;
  }
  const std::string symbols = test::read_file(dir + "/symbols");
  // Public: the Compensator, the C API, the registry.
  CHECK(symbols.find("driftflow::Compensator::push(") != std::string::npos);
  CHECK(symbols.find(" driftflow_compensator_new") != std::string::npos);
  CHECK(symbols.find("driftflow::Registry::add(") != std::string::npos);
  // Internal, marked for the tool: the CSV reader.
  CHECK(symbols.find("driftflow::csv::Reader::next(") != std::string::npos);
  // Hidden: the engine's node bodies and run state, the built-in stages' registration. (A
  // standard library template instantiated on such a type may still be exported, weak, in an
  // unoptimised build: the standard library's namespace is declared visible. Only names in
  // these namespaces are checked.)
  std::istringstream lines(symbols);
  std::string hidden_but_exported;
  for (std::string line; std::getline(lines, line);) {
    // "<address> <type> <name>"
    const std::size_t at = line.find(' ', line.find(' ') + 1);
    const std::string name = at == std::string::npos ? line : line.substr(at + 1);
    for (const char* internal :
         {"driftflow::graph::", "driftflow::builtin::", "driftflow::AkfStage"})
      if (name.rfind(internal, 0) == 0) hidden_but_exported += name + "\n";
  }
  CHECK_MESSAGE(hidden_but_exported.empty(), hidden_but_exported);
}
