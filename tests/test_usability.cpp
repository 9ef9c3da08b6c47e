// What a new user meets first: the examples of --help run as printed, messages that point the
// right way, warnings on the terminal, options where they are looked for.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"

namespace fs = std::filesystem;

namespace {

using test::kMpu;

// The example commands of a --help text: the lines after "Example" or "Examples:" that start
// with "driftflow ", with their continuation lines ("\" at the end) joined.
std::vector<std::string> help_examples(const std::string& help) {
  std::vector<std::string> out;
  const std::vector<std::string> lines = test::lines_of(help);
  bool in_examples = false;
  std::string pending;
  for (const std::string& raw : lines) {
    std::string l = raw;
    l.erase(0, l.find_first_not_of(' '));
    if (l.rfind("Example", 0) == 0) {
      in_examples = true;
      continue;
    }
    if (!in_examples) continue;
    if (!pending.empty()) {
      pending += " " + l;
    } else if (l.rfind("driftflow ", 0) == 0) {
      pending = l;
    } else {
      if (!l.empty()) in_examples = false;
      continue;
    }
    if (!pending.empty() && pending.back() == '\\') {
      pending.pop_back();
      continue;
    }
    out.push_back(pending);
    pending.clear();
  }
  return out;
}

// The default compensator on the shipped MPU-6050's gx_lsb in deg/s (scale 131), device d,
// with these sinks (YAML list lines).
std::string scaled_mpu_pipeline(const std::string& sinks) {
  return "pipeline: s\nprior: 5000\nsources:\n  - {type: file, device: d, path: '" + kMpu +
         "', columns: [gx_lsb], scale: 131}\nstages:\n  - {type: outlier_clip}\n"
         "  - {type: normalise}\n  - {type: cc_estimate}\n  - {type: neighbours}\n"
         "  - {type: akf}\nsinks:\n" +
         sinks;
}

}  // namespace

TEST_CASE("usability: every example of every --help runs as printed, from the repository") {
  std::size_t ran = 0;
  for (const std::string cmd : {"filter", "run", "estimate", "motion", "stages", "allan"}) {
    CAPTURE(cmd);
    const test::Run help = test::driftflow(cmd + std::string(" --help"));
    REQUIRE(help.status == 0);
    for (const std::string& example : help_examples(help.out)) {
      CAPTURE(example);
      // From the top of the repository, as the help means; outputs go to a folder of the test.
      const std::string dir = test::temp_dir("help-example");
      std::string args = example.substr(std::string("driftflow ").size());
      // What the help says of an example in parentheses after it is not part of it.
      args = std::regex_replace(args, std::regex(" {2,}\\(.*\\)$"), "");
      // Outputs into the test's folder, never into the repository (out/, docs/, --out, pipelines).
      args = std::regex_replace(args, std::regex("(^| )out/"), "$1" + dir + "/out/");
      args = std::regex_replace(args, std::regex("> docs/"), "> " + dir + "/");
      args = std::regex_replace(args, std::regex("--out [^ ]+"), "--out '" + dir + "'");
      if (args.rfind("run ", 0) == 0 && args.find("--out") == std::string::npos) {
        args += " --out '" + dir + "'";
      }
      const test::Run r = test::driftflow(args, "cd '" + test::repo("") + "' &&");
      CHECK_MESSAGE(r.status == 0, r.err);
      ++ran;
    }
  }
  CHECK(ran >= 4);
}

TEST_CASE("usability: a flag's special value written as a number is refused, not taken as auto") {
  const std::string dir = test::temp_dir("flag-special");
  for (const char* flag : {"--tau 0", "--m 0", "--q -1", "--max-rows 0", "--min-rate 0"}) {
    CAPTURE(flag);
    const test::Run r = test::driftflow("filter '" + test::kMpu + "' --columns gx_lsb --output '" +
                                        dir + "/o.csv' --quiet " + flag);
    CHECK(r.status == 2);
    CHECK(r.err.find(" is out of range: expected ") != std::string::npos);
    CHECK(r.err.find(", or auto") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir + "/o.csv"));
  }
}

TEST_CASE("usability: without --t-max, it is derived from --n-min and a note says so") {
  const std::string ngimu = test::repo("pipelines/data/ngimu_short_walk_gyro.csv");
  const std::string dir = test::temp_dir("t-max-derived");
  const test::Run r = test::driftflow(
      "filter '" + ngimu + "' --columns gx_dps --n-min 1000 --output '" + dir + "/o.csv'");
  CHECK(r.status == 0);
  CHECK(r.err.find("warning: lane ngimu_short_walk_gyro.gx_dps: cc_estimate: t_max 142 derived "
                   "from the prior "
                   "window of 1000 samples") != std::string::npos);
  const test::Run est = test::driftflow("estimate '" + ngimu + "' --column gx_dps --n-min 1000");
  CHECK(est.status == 0);
  CHECK(est.err.find("note: --t-max 142 from --n-min 1000") != std::string::npos);
  // Given, a t_max that cannot work is still refused.
  const test::Run given =
      test::driftflow("filter '" + ngimu +
                      "' --columns gx_dps --n-min 1000 --t-max 200 --output '" + dir + "/o2.csv'");
  CHECK(given.status == 2);
  CHECK(given.err.find("--t-max 200 leaves 5 points per subseries") != std::string::npos);
  // In a pipeline without t_max, the stage derives it and the report says so.
  test::write_file(dir + "/p.yaml",
                   "pipeline: derived\nprior: 1000\nsources:\n  - {type: file, path: '" + ngimu +
                       "', columns: [gx_dps]}\nstages:\n  - {type: outlier_clip}\n  - {type: "
                       "normalise}\n  - {type: cc_estimate}\n  - {type: neighbours}\n  - "
                       "{type: akf}\nsinks:\n  - {type: report, path: out}\n");
  const test::Run run = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(run.status == 0);
  CHECK(run.err.find("warning: lane ngimu_short_walk_gyro.gx_dps: cc_estimate: t_max 142 derived "
                     "from the prior "
                     "window of 1000 samples") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir + "/out/report.json"));
  CHECK(j["lanes"]["ngimu_short_walk_gyro.gx_dps"]["t_max"] == 142);
}

TEST_CASE("usability: the C-C warnings reach the terminal once per lane, not with --quiet") {
  const std::string dir = test::temp_dir("cc-warnings");
  const test::Run r =
      test::driftflow("filter '" + kMpu + "' --columns gx_lsb,gy_lsb --output '" + dir + "/o.csv'");
  REQUIRE(r.status == 0);
  for (const std::string lane : {"gx_lsb", "gy_lsb"}) {
    CAPTURE(lane);
    const std::string start =
        "driftflow: warning: lane mpu6050_static_test." + lane + ": cc_estimate: ";
    std::size_t n = 0;
    for (const std::string& l : test::lines_of(r.err)) n += l.rfind(start, 0) == 0;
    CHECK(n >= 1);
  }
  const test::Run quiet = test::driftflow(
      "filter '" + kMpu + "' --columns gx_lsb,gy_lsb --quiet --output '" + dir + "/o.csv'");
  CHECK(quiet.err.empty());
}

TEST_CASE("usability: a missing column's suggestion prefers a name it starts or is held in") {
  const std::string ngimu = test::repo("pipelines/data/ngimu_short_walk_gyro.csv");
  const std::string dir = test::temp_dir("nearest");
  const test::Run r =
      test::driftflow("filter '" + ngimu + "' --columns gz --output '" + dir + "/o.csv'");
  CHECK(r.status == 2);
  CHECK(r.err.find("no column 'gz' (did you mean 'gz_dps'?)") != std::string::npos);
  const test::Run inside =
      test::driftflow("filter '" + ngimu + "' --columns dps --output '" + dir + "/o.csv'");
  CHECK(inside.err.find("(did you mean 'gx_dps'?)") != std::string::npos);
}

TEST_CASE("usability: filter takes --delimiter, and a column name holding it stays one field") {
  const std::string dir = test::temp_dir("delimiter");
  std::string text = "t_s;g;x\n";
  const std::vector<std::string> lines = test::lines_of(test::read_file(kMpu));
  for (std::size_t i = 1; i < 1500; ++i) {
    const std::string& l = lines[i];
    const std::size_t a = l.find(','), b = l.find(',', a + 1);
    text += l.substr(0, a) + ";" + l.substr(a + 1, b - a - 1) + "\n";
  }
  test::write_file(dir + "/in.csv", text);
  const test::Run r =
      test::driftflow("filter '" + dir +
                      "/in.csv' --delimiter ';' --columns 'g;x' --n-min 1000 --quiet "
                      "--output '" +
                      dir + "/o.csv'");
  // "g;x" is no column of a ';' file (it reads as the two columns g and x): refused, not split.
  CHECK(r.status == 2);
  test::write_file(dir + "/q.csv", std::string("t_s;\"g;x\"\n") + text.substr(text.find('\n') + 1));
  const test::Run q =
      test::driftflow("filter '" + dir +
                      "/q.csv' --delimiter ';' --columns 'g;x' --n-min 1000 --quiet "
                      "--output '" +
                      dir + "/o.csv'");
  REQUIRE_MESSAGE(q.status == 0, q.err);
  const std::vector<std::string> out = test::lines_of(test::read_file(dir + "/o.csv"));
  CHECK(out[0] == "t_s;\"g;x\";\"g;x_comp\"");
  const auto fields = [](const std::string& s) { return std::count(s.begin(), s.end(), ';'); };
  CHECK(fields(out[1]) == 2);
}

TEST_CASE("usability: a plugin path that is a folder, and a YAML merge key, say what they are") {
  const std::string dir = test::temp_dir("plugin-folder");
  fs::create_directories(dir + "/plugins/libx.so");
  test::write_file(
      dir + "/p.yaml",
      "pipeline: p\nprior: 600\nplugins: [plugins/libx.so]\nsources:\n  - {type: file, path: '" +
          kMpu + "', columns: [gx_lsb]}\nsinks:\n  - {type: csv, path: o.csv}\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.status == 2);
  CHECK(r.err.find("is a folder, not a plugin's .so file") != std::string::npos);
  test::write_file(dir + "/m.yaml",
                   "pipeline: m\nprior: 600\ncommon: &c {type: file, path: '" + kMpu +
                       "', columns: [gx_lsb]}\nsources:\n  - {<<: *c}\nsinks:\n  - {type: csv, "
                       "path: o.csv}\n");
  const test::Run m = test::driftflow("run '" + dir + "/m.yaml'");
  CHECK(m.status == 2);
  CHECK(m.err.find("YAML merge keys (<<) are not supported") != std::string::npos);
}

TEST_CASE(
    "usability: with a scale, <column>_comp is in the column's own unit, and the report says so") {
  const std::string dir = test::temp_dir("scale-units");
  test::write_file(
      dir + "/p.yaml",
      scaled_mpu_pipeline("  - {type: csv, path: o.csv}\n  - {type: report, path: r}\n"));
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const auto raw = test::read_column(dir + "/o.csv", "gx_lsb");
  const auto comp = test::read_column(dir + "/o.csv", "gx_lsb_comp");
  REQUIRE(raw.size() == 9986);
  // Inside the prior window the raw value, exactly (in counts, as the column), after it the
  // compensated value in counts too: near the column's level, not 131 times smaller.
  for (std::size_t i = 0; i < 5000; ++i) REQUIRE(comp[i] == raw[i]);
  double mean_raw = 0, mean_comp = 0;
  for (std::size_t i = 5000; i < raw.size(); ++i) {
    mean_raw += raw[i];
    mean_comp += comp[i];
  }
  CHECK(mean_comp == doctest::Approx(mean_raw).epsilon(0.01));
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir + "/r/report.json"));
  CHECK(j["lanes"]["d.gx_lsb"]["scale"] == 131);
  CHECK(j["lanes"]["d.gx_lsb"]["unit"].get<std::string>().find("divided by scale") !=
        std::string::npos);
}

TEST_CASE(
    "usability: a glob in a source's path is one device per file, sorted, and no match is an "
    "error") {
  const std::string dir = test::temp_dir("glob");
  fs::create_directories(dir + "/logs");
  fs::copy_file(kMpu, dir + "/logs/dot_b.csv");
  fs::copy_file(kMpu, dir + "/logs/dot_a.csv");
  fs::copy_file(kMpu, dir + "/logs/other.csv");
  const std::string yaml =
      "pipeline: g\nprior: 2000\nsources:\n  - {type: file, path: 'logs/dot_*.csv', columns: "
      "[gx_lsb]}\nstages: [{type: ar1_kf}]\nsinks:\n  - {type: csv, path: \"out/{device}.csv\"}\n";
  test::write_file(dir + "/p.yaml", yaml);
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  CHECK(fs::exists(dir + "/out/dot_a.csv"));
  CHECK(fs::exists(dir + "/out/dot_b.csv"));
  CHECK_FALSE(fs::exists(dir + "/out/other.csv"));
  CHECK(r.out.find("2 sources") != std::string::npos);
  CHECK(r.out.find("out/dot_a.csv") < r.out.find("out/dot_b.csv"));  // sorted
  test::write_file(dir + "/none.yaml",
                   std::regex_replace(yaml, std::regex("dot_\\*"), "nothing_*"));
  const test::Run none = test::driftflow("run '" + dir + "/none.yaml'");
  CHECK(none.status == 2);
  CHECK(none.err.find("sources[0].path: no file matches 'logs/nothing_*.csv'") !=
        std::string::npos);
  test::write_file(dir + "/dev.yaml", std::regex_replace(yaml, std::regex("\\{type: file,"),
                                                         "{type: file, device: x,"));
  const test::Run dev = test::driftflow("run '" + dir + "/dev.yaml'");
  CHECK(dev.status == 2);
  CHECK(dev.err.find("leave device out") != std::string::npos);
}

TEST_CASE("usability: plots label their axes with the unit and draw the envelopes as bands") {
  const std::string dir = test::temp_dir("plot-units");
  test::write_file(dir + "/p.yaml",
                   scaled_mpu_pipeline("  - {type: report, path: r, baseline: ar1}\n"));
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const std::string svg = test::read_file(dir + "/r/d.svg");
  CHECK(svg.find(">gx_lsb / 131</text>") != std::string::npos);
  CHECK(svg.find(">Allan deviation (gx_lsb / 131)</text>") != std::string::npos);
  // The raw and the compensated envelope, and the Allan intervals: filled bands, half
  // transparent.
  std::size_t bands = 0;
  for (std::size_t at = svg.find("fill-opacity=\"0.35\" stroke="); at != std::string::npos;
       at = svg.find("fill-opacity=\"0.35\" stroke=", at + 1)) {
    ++bands;
  }
  // The two envelopes and the raw and compensated Allan intervals, each with its legend key.
  CHECK(bands == 8);
  // The dashed baseline is drawn after the compensated curve, so it is not hidden under it.
  CHECK(svg.find(">compensated</text>") < svg.find(">AR(1) KF</text>"));
}

TEST_CASE("usability: an unknown DRIFTFLOW_SIMD is an error before any input is read") {
  const std::string dir = test::temp_dir("simd-unknown");
  const test::Run r = test::driftflow("filter '" + test::repo("tests/data/synthetic_ar1.csv") +
                                          "' --columns x --output '" + dir + "/o.csv'",
                                      "DRIFTFLOW_SIMD=avx9");
  CHECK(r.status == 2);
  CHECK(r.err ==
        "driftflow: error: DRIFTFLOW_SIMD is 'avx9': expected avx512vnni, avx512, avx2 or none "
        "(the widest vector kernels the scan may use; unset, the widest this CPU has)\n");
  CHECK_FALSE(std::filesystem::exists(dir + "/o.csv"));
}

TEST_CASE("usability: through the C API an unknown DRIFTFLOW_SIMD fails the push that fits") {
  // The C example (apps/examples/compensate.c) reads one number per line and prints the
  // message of the first push that fails. The kernel is chosen when the model is first built:
  // the prior window's last push, which fits; the 1999 samples before it pass unchanged.
  const std::string dir = test::temp_dir("simd-unknown-c");
  const auto x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  std::ostringstream in;
  in.precision(17);
  for (double v : x) in << v << '\n';
  test::write_file(dir + "/in.txt", in.str());
  const std::string cmd = "DRIFTFLOW_SIMD=avx9 '" + std::string(test::built::example_compensate_c) +
                          "' <'" + dir + "/in.txt' >'" + dir + "/out.txt' 2>'" + dir + "/err.txt'";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 2);
  CHECK(test::read_file(dir + "/err.txt") ==
        "error: stage neighbours: DRIFTFLOW_SIMD is 'avx9': expected avx512vnni, avx512, avx2 or "
        "none (the widest vector kernels the scan may use; unset, the widest this CPU has)\n");
  const std::vector<std::string> out = test::lines_of(test::read_file(dir + "/out.txt"));
  REQUIRE(out.size() == 1999);
  for (std::size_t i = 0; i < out.size(); ++i) REQUIRE(std::stod(out[i]) == x[i]);
}
