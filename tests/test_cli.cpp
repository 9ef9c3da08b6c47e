// The driftflow tool as a user meets it: its contract, and one test per failure mode.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSynthetic = test::repo("tests/data/synthetic_ar1.csv");
using test::kMpu;

// A file `t_s,x` of `rows` rows of smooth noise, with `cell(i)` replacing the x of row i when
// it returns a non-empty text.
template <class Cell>
std::string make_csv(const std::string& dir, const std::string& name, int rows, Cell cell) {
  test::Noise noise(99);
  std::ostringstream s;
  s << "t_s,x\n";
  for (int i = 0; i < rows; ++i) {
    const std::string c = cell(i);
    s << i * 0.01 << ',';
    if (c.empty()) {
      s << noise.normal();
    } else {
      s << c;
    }
    s << '\n';
  }
  const std::string path = dir + "/" + name;
  test::write_file(path, s.str());
  return path;
}

// The failure contract: status 2, one line on stderr that contains `what`, nothing on stdout,
// and no output file.
void check_fails(const test::Run& r, const std::string& what, const std::string& output = "") {
  CHECK(r.status == 2);
  CHECK(r.err.find(what) != std::string::npos);
  CHECK(r.err.find("driftflow: error: ") == 0);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.out.empty());
  if (!output.empty()) CHECK_FALSE(fs::exists(output));
  if (r.err.find(what) == std::string::npos) MESSAGE("stderr was: " << r.err);
}

}  // namespace

TEST_CASE("cli: filter reproduces the golden paper-mode outputs, every row and column kept") {
  const std::string dir = test::temp_dir("cli-golden");
  const std::string out = dir + "/out.csv", report = dir + "/report.json";
  const test::Run r = test::driftflow(
      "filter '" + kSynthetic + "' --columns x --output '" + out + "' --report '" + report +
      "' --n-min 2000 --n-max 2000 --tau 5 --m 2 --l 6 --transition paper --adaptive none "
      "--clip-apply stream");
  REQUIRE(r.status == 0);
  const auto in_lines = test::lines_of(test::read_file(kSynthetic));
  const auto out_lines = test::lines_of(test::read_file(out));
  REQUIRE(out_lines.size() == in_lines.size());
  CHECK(out_lines[0] == in_lines[0] + ",x_comp");
  for (std::size_t i = 1; i < in_lines.size(); ++i) {
    REQUIRE(out_lines[i].rfind(in_lines[i] + ",", 0) == 0);  // the input row, unchanged
  }
  const auto cols = test::read_csv(out);
  const auto g = test::read_csv(test::repo("tests/data/akf_paper_synthetic_ar1.csv"));
  for (std::size_t i = 0; i < 2000; ++i) REQUIRE(cols[2][i] == cols[1][i]);  // the prior window
  double worst = 0;
  for (std::size_t i = 0; i < g[0].size(); ++i) {
    worst = std::max(worst, std::abs(cols[2][static_cast<std::size_t>(g[0][i])] - g[2][i]));
  }
  CHECK(worst < 1e-9);
  std::ifstream f(report);
  const nlohmann::json j = nlohmann::json::parse(f);
  const auto& x = j["x"];
  for (const char* key :
       {"n_rows", "n_prior", "raw_std", "comp_std", "tau", "m", "l", "q", "r", "seconds"}) {
    CHECK_MESSAGE(x.contains(key), key);
  }
  CHECK(x["n_rows"] == 8000);
  CHECK(x["n_prior"] == 2000);
  CHECK(x["tau"] == 5);
  CHECK(x["m"] == 2);
  CHECK(x["l"] == 6);
  CHECK(x["comp_std"].get<double>() < x["raw_std"].get<double>());
  // The table: column, raw std, compensated std, ratio, tau, m.
  CHECK(r.out.find("raw std") != std::string::npos);
  CHECK(r.out.find("comp std") != std::string::npos);
}

TEST_CASE("cli: lanes are independent: three columns together equal each alone, any threads") {
  const std::string dir = test::temp_dir("cli-lanes");
  REQUIRE(test::driftflow("filter '" + kMpu + "' --columns gx_lsb,gy_lsb,gz_lsb --output '" + dir +
                          "/all.csv' --quiet")
              .status == 0);
  REQUIRE(test::driftflow("filter '" + kMpu + "' --columns gy_lsb --output '" + dir +
                          "/gy.csv' --quiet --threads 1")
              .status == 0);
  const auto all = test::read_csv(dir + "/all.csv");
  const auto gy = test::read_csv(dir + "/gy.csv");
  REQUIRE(all.size() == 7);  // t_s, 3 inputs, 3 outputs
  CHECK(all[5] == gy[4]);
}

TEST_CASE("cli: estimate --json gives the contract's keys and the golden choice") {
  const test::Run r = test::driftflow("estimate '" + kSynthetic + "' --column x --json");
  REQUIRE(r.status == 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"tau", "tau_w", "m", "m_unclamped", "t", "s_bar", "ds_bar", "s_cor", "warnings"}) {
    CHECK_MESSAGE(j.contains(key), key);
  }
  CHECK(j["tau"] == 4);
  CHECK(j["tau_w"] == 12);
  CHECK(j["m"] == 4);
  CHECK(j["m_unclamped"] == 4);
  CHECK(j["t"].size() == 200);
  const auto g = test::read_csv(test::repo("tests/data/cc_synthetic_ar1_curves.csv"));
  for (std::size_t i = 0; i < 200; ++i) {
    REQUIRE(std::abs(j["ds_bar"][i].get<double>() - g[2][i]) < 1e-12);
  }
}

TEST_CASE("cli: estimate without --json prints a readable summary") {
  const test::Run r = test::driftflow("estimate '" + kSynthetic + "' --column x --t-max 100");
  REQUIRE(r.status == 0);
  CHECK(r.out.find("tau   = 4") != std::string::npos);
  CHECK(r.out.find("tau_w = 12") != std::string::npos);
  CHECK(r.out.find("m     = 4") != std::string::npos);
}

TEST_CASE("cli: --help teaches the options from their declarations") {
  const test::Run r = test::driftflow("filter --help");
  CHECK(r.status == 0);
  CHECK(r.out.find("--tau-rule") != std::string::npos);
  CHECK(r.out.find("first local minimum of dS_bar") != std::string::npos);
  CHECK(r.out.find("--clip-apply") != std::string::npos);
  CHECK(r.out.find("default 5000") != std::string::npos);
  CHECK(r.out.find("Example") != std::string::npos);
}

TEST_CASE("cli error: a missing column names the file and the column") {
  const std::string dir = test::temp_dir("cli-missing-column");
  check_fails(
      test::driftflow("filter '" + kSynthetic + "' --columns x,gx --output '" + dir + "/o.csv'"),
      "synthetic_ar1.csv:1: no column 'gx'", dir + "/o.csv");
}

TEST_CASE("cli error: a non-numeric value names file, line and column") {
  const std::string dir = test::temp_dir("cli-non-numeric");
  const std::string f = make_csv(dir, "bad.csv", 700, [](int i) { return i == 10 ? "abc" : ""; });
  check_fails(test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                              "/o.csv' --n-min 500 --t-max 50"),
              "bad.csv:12:5: column 'x': 'abc' is not a number", dir + "/o.csv");
}

TEST_CASE("cli error: a NaN inside the prior window names the row") {
  const std::string dir = test::temp_dir("cli-nan-prior");
  const std::string f = make_csv(dir, "nan.csv", 700, [](int i) { return i == 20 ? "nan" : ""; });
  const test::Run r = test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                                      "/o.csv' --n-min 500 --t-max 50 --report '" + dir +
                                      "/r.json' --plot '" + dir + "/p.svg'");
  check_fails(r, "nan.csv:22:", dir + "/o.csv");
  CHECK_FALSE(fs::exists(dir + "/r.json"));  // no output at all: the report neither
  CHECK_FALSE(fs::exists(dir + "/p.svg"));
  CHECK(std::distance(fs::directory_iterator(dir), fs::directory_iterator()) == 1);  // nan.csv
  CHECK(r.err.find("prior window") != std::string::npos);
  CHECK(r.err.find("not a finite number") != std::string::npos);
}

TEST_CASE("cli error: a constant prior names the column") {
  const std::string dir = test::temp_dir("cli-constant");
  const std::string f = make_csv(dir, "flat.csv", 700, [](int i) { return i < 500 ? "5" : ""; });
  const test::Run r = test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                                      "/o.csv' --n-min 500 --t-max 50");
  // About the window as a whole, so no single cell is named.
  check_fails(r, "flat.csv: lane flat.x: stage normalise: the prior window is constant",
              dir + "/o.csv");
  CHECK(r.err.find("constant") != std::string::npos);
}

TEST_CASE("cli error: fewer than 500 prior rows is refused, naming the parameter") {
  const std::string dir = test::temp_dir("cli-n-min");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --n-min 100"),
              "--n-min: n_min = 100 is out of range", dir + "/o.csv");
}

TEST_CASE("cli error: a file with no more rows than the prior window") {
  const std::string dir = test::temp_dir("cli-short");
  const std::string f = make_csv(dir, "short.csv", 600, [](int) { return ""; });
  check_fails(test::driftflow("filter '" + f + "' --columns x --output '" + dir + "/o.csv'"),
              "600 data rows, not more than --n-min 5000", dir + "/o.csv");
  const std::string g = make_csv(dir, "tiny.csv", 500, [](int) { return ""; });
  check_fails(test::driftflow("filter '" + g + "' --columns x --output '" + dir + "/o.csv'"),
              "500 data rows; the method needs more than 500", dir + "/o.csv");
}

TEST_CASE("cli error: a t-max too large for the prior window names both flags") {
  const std::string dir = test::temp_dir("cli-t-max");
  // Given: refused. (Not given, the default is lowered to what --n-min allows: test_usability.)
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --n-min 1000 --t-max 200"),
              "--t-max 200 leaves 5 points per subseries for --n-min 1000", dir + "/o.csv");
  check_fails(test::driftflow("estimate '" + kSynthetic + "' --column x --n-min 1000 --t-max 200"),
              "use --t-max 142 or less, or --n-min 1400 or more");
}

TEST_CASE("cli error: a header that names the chosen column twice") {
  const std::string dir = test::temp_dir("cli-dup-header");
  test::write_file(dir + "/dup.csv", "t_s,x,x\n0,1,2\n");
  check_fails(
      test::driftflow("filter '" + dir + "/dup.csv' --columns x --output '" + dir + "/o.csv'"),
      "dup.csv:1: the header names column 'x' twice (fields 2 and 3)", dir + "/o.csv");
  check_fails(test::driftflow("filter '" + dir + "/dup.csv' --output '" + dir + "/o.csv'"),
              "names column 'x' twice", dir + "/o.csv");
}

TEST_CASE("cli error: --columns with no name in it") {
  const std::string dir = test::temp_dir("cli-empty-columns");
  check_fails(
      test::driftflow("filter '" + kSynthetic + "' --columns ' , ' --output '" + dir + "/o.csv'"),
      "--columns: no column name", dir + "/o.csv");
}

TEST_CASE("cli error: bad output paths are refused before any work") {
  const std::string dir = test::temp_dir("cli-outputs");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output ''"),
              "--output: the path is empty");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir + "'"),
              "is a folder");
  test::write_file(dir + "/in.csv", test::read_file(kSynthetic));
  check_fails(
      test::driftflow("filter '" + dir + "/in.csv' --columns x --output '" + dir + "/./in.csv'"),
      "is the input file");
  CHECK(test::read_file(dir + "/in.csv") == test::read_file(kSynthetic));
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --report '" + dir + "/o.csv'"),
              "--report and --output name the same file", dir + "/o.csv");
}

TEST_CASE("cli error: an output folder that cannot be written fails before any work") {
  const std::string dir = test::temp_dir("cli-unwritable");
  const test::Run r = test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                                      "/o.csv' --report /proc/driftflow/r.json");
  CHECK(r.status == 1);
  CHECK(r.err.find("/proc/driftflow") != std::string::npos);
  CHECK(r.out.empty());
  CHECK_FALSE(fs::exists(dir + "/o.csv"));
  CHECK(fs::is_empty(dir));  // no temporary left behind either
}

TEST_CASE("cli error: AKF-PSR parameters with --method ar1-kf") {
  const std::string dir = test::temp_dir("cli-ar1-flags");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --method ar1-kf --transition local_linear"),
              "--transition is a parameter of method akf_psr, not of ar1_kf", dir + "/o.csv");
}

TEST_CASE("cli error: a rule's parameter with another rule, ridge without local_linear") {
  // Accepted and ignored before; the YAML akf entry refused them already.
  const std::string dir = test::temp_dir("cli-rule-flags");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --adaptive none --motion-gate 3"),
              "--motion-gate is a parameter of adaptive motion and rest_level, not of none",
              dir + "/o.csv");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --ridge 0.5"),
              "--ridge is a parameter of transition local_linear, not of paper", dir + "/o.csv");
}

TEST_CASE("cli error: numbers are decimal, and counts are not negative") {
  const std::string dir = test::temp_dir("cli-numbers");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --n-min 0x1F4"),
              "--n-min: '0x1F4' is not a number", dir + "/o.csv");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --max-rows -1"),
              "--max-rows: max_rows = -1 is out of range", dir + "/o.csv");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --threads -1"),
              "--threads: threads = -1 is out of range", dir + "/o.csv");
}

TEST_CASE("cli error: text after a closing quote") {
  const std::string dir = test::temp_dir("cli-quote");
  const std::string f =
      make_csv(dir, "q.csv", 700, [](int i) { return i == 3 ? "\"1.5\"junk" : ""; });
  check_fails(test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                              "/o.csv' --n-min 500 --tau 1 --m 2"),
              "q.csv:5: column 'x': unexpected text after the closing quote", dir + "/o.csv");
}

TEST_CASE("cli: --max-rows stops early and the report says so") {
  const std::string dir = test::temp_dir("cli-max-rows");
  const test::Run r = test::driftflow(
      "filter '" + kSynthetic + "' --columns x --output '" + dir +
      "/o.csv' --n-min 2000 --tau 5 --m 2 --max-rows 3000 --report '" + dir + "/r.json'");
  REQUIRE(r.status == 0);
  CHECK(test::lines_of(test::read_file(dir + "/o.csv")).size() == 3001);
  std::ifstream f(dir + "/r.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(j["x"]["n_rows"] == 3000);
  CHECK(j["x"]["truncated"] == true);
  CHECK(r.out.find("stopped at --max-rows") != std::string::npos);
}

TEST_CASE("cli: parse errors of the option parser are one line too") {
  const test::Run r = test::driftflow("filter");
  CHECK(r.status == 2);
  CHECK(r.err.find("driftflow: error: ") == 0);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

TEST_CASE("cli error: l <= m + 1 names the parameter") {
  const std::string dir = test::temp_dir("cli-l");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --tau 2 --m 2 --l 3"),
              "--l 3 must be greater than m + 1 = 3", dir + "/o.csv");
}

TEST_CASE("cli error: an unknown choice lists the valid ones") {
  const std::string dir = test::temp_dir("cli-choice");
  check_fails(test::driftflow("filter '" + kSynthetic + "' --columns x --output '" + dir +
                              "/o.csv' --transition linear"),
              "--transition: 'linear' is not one of paper, local_linear", dir + "/o.csv");
}

TEST_CASE("cli error: an unknown option") {
  const test::Run r = test::driftflow("filter '" + kSynthetic + "' --output x.csv --colums x");
  CHECK(r.status == 2);
  CHECK(r.err.find("--colums") != std::string::npos);
}

TEST_CASE("cli error: a file that does not exist") {
  const std::string dir = test::temp_dir("cli-no-file");
  check_fails(
      test::driftflow("filter '" + dir + "/none.csv' --columns x --output '" + dir + "/o.csv'"),
      "cannot open", dir + "/o.csv");
}

TEST_CASE("cli error: a row with a missing field names the line") {
  const std::string dir = test::temp_dir("cli-fields");
  const std::string f = make_csv(dir, "cut.csv", 700, [](int i) { return i == 60 ? "1,2" : ""; });
  check_fails(test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                              "/o.csv' --n-min 500 --t-max 50"),
              "cut.csv:62:", dir + "/o.csv");
  const test::Run r = test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                                      "/o.csv' --n-min 500 --t-max 50");
  CHECK(r.err.find("the row has 3 fields, the header has 2 inside the prior window") !=
        std::string::npos);
}

TEST_CASE("cli: bad rows after the prior window are held by default, and counted") {
  const std::string dir = test::temp_dir("cli-bad-rows");
  const std::string f = make_csv(dir, "bad.csv", 800, [](int i) {
    return i == 650 ? "NaN" : i == 700 ? "abc" : i == 750 ? "" : "";
  });
  // Row 720 (line 722) loses its value field altogether (a short row).
  std::string text = test::read_file(f);
  const auto lines = test::lines_of(text);
  std::string cut;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    cut += (i == 721 ? lines[i].substr(0, lines[i].find(',')) : lines[i]) + "\n";
  }
  test::write_file(f, cut);
  const test::Run r =
      test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                      "/o.csv' --n-min 500 --tau 1 --m 2 --report '" + dir + "/r.json'");
  REQUIRE(r.status == 0);
  const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
  REQUIRE(out.size() == 801);  // every row, the bad ones too
  CHECK(out[651].rfind("6.5,NaN,", 0) == 0);
  CHECK(out[651] != "6.5,NaN,");           // a held value was compensated
  CHECK(out[721].rfind("7.2,,", 0) == 0);  // the short row is padded to the header's width
  std::ifstream jf(dir + "/r.json");
  const nlohmann::json j = nlohmann::json::parse(jf);
  CHECK(j["x"]["bad_rows"] == 3);
  CHECK(j["x"]["n_held"] == 3);
  CHECK(j["x"]["first_bad_rows"] == std::vector<int>{652, 702, 722});
  CHECK(r.out.find("3 held at the last good value") != std::string::npos);
}

TEST_CASE("cli error: estimate on a file shorter than n-min") {
  const std::string dir = test::temp_dir("cli-estimate-short");
  const std::string f = make_csv(dir, "short.csv", 800, [](int) { return ""; });
  check_fails(test::driftflow("estimate '" + f + "' --column x"), "fewer than --n-min 5000");
}

TEST_CASE("cli: --bad-rows predict passes a NaN after the prior window through as nan") {
  const std::string dir = test::temp_dir("cli-nan-stream");
  const std::string f = make_csv(dir, "gap.csv", 800, [](int i) { return i == 650 ? "NaN" : ""; });
  // (--tau and --m given: no C-C estimate, so a 500-row prior needs no smaller --t-max.)
  const test::Run r = test::driftflow("filter '" + f + "' --columns x --output '" + dir +
                                      "/o.csv' --n-min 500 --tau 1 --m 2 --bad-rows predict "
                                      "--report '" +
                                      dir + "/r.json'");
  REQUIRE(r.status == 0);
  const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
  REQUIRE(out.size() == 801);
  CHECK(out[651] == "6.5,NaN,nan");
  std::ifstream jf(dir + "/r.json");
  const nlohmann::json j = nlohmann::json::parse(jf);
  CHECK(j["x"]["n_missing"] == 1);
  CHECK(r.out.find("1 samples without a measurement") != std::string::npos);
}

TEST_CASE("cli: motion prints the harness table and writes its JSON and plot") {
  const std::string dir = test::temp_dir("cli-motion");
  const test::Run r =
      test::driftflow("motion '" + test::kMpu + "' --column gx_lsb --scale 131 --json '" + dir +
                      "/m.json' --plot '" + dir + "/m.svg'");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  CHECK(r.out.find("turn 90 deg, peak 100 deg/s") != std::string::npos);
  CHECK(r.out.find("angle clip") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir + "/m.json"));
  REQUIRE(j["scenarios"].size() == 12);
  for (const auto& s : j["scenarios"]) {
    CHECK(s["chosen"]["rest_ratio"].get<double>() <= 0.6);
    CHECK(s["paper"]["motion_samples"] == 0);  // the paper's filter judges nothing as motion
  }
  CHECK(test::read_file(dir + "/m.svg").rfind("<svg", 0) == 0);
}

TEST_CASE("cli: motion --moving on a real walk: the output follows the raw rate") {
  const std::string dir = test::temp_dir("cli-motion-moving");
  const test::Run r = test::driftflow(
      "motion '" + test::repo("pipelines/data/ngimu_short_walk_gyro.csv") +
      "' --column gz_dps --moving --n-min 1000 --t-max 100 --json '" + dir + "/m.json'");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const nlohmann::json j = nlohmann::json::parse(test::read_file(dir + "/m.json"));
  // The default (rest_level) outputs a moving sample with the tracked drift taken out: the raw
  // rate less a level that changes only at rest, tiny beside the walk's rates.
  CHECK(j["chosen"]["peak_ratio"].get<double>() == doctest::Approx(1).epsilon(1e-3));
  CHECK(j["chosen"]["lag"] == 0);
  CHECK(j["chosen"]["rms_out_minus_raw_rel"].get<double>() < 1e-2);
  CHECK(j["chosen"]["still_ratio"].get<double>() < 0.9);
  // adaptive: motion passes it unchanged.
  const test::Run m = test::driftflow(
      "motion '" + test::repo("pipelines/data/ngimu_short_walk_gyro.csv") +
      "' --column gz_dps --moving --n-min 1000 --t-max 100 --adaptive motion --json '" + dir +
      "/m2.json'");
  REQUIRE_MESSAGE(m.status == 0, m.err);
  const nlohmann::json k = nlohmann::json::parse(test::read_file(dir + "/m2.json"));
  CHECK(k["chosen"]["peak_ratio"].get<double>() == doctest::Approx(1).epsilon(1e-9));
  CHECK(k["chosen"]["rms_out_minus_raw_rel"].get<double>() < 1e-12);
}

TEST_CASE("cli error: motion on a recording too short for any scenario says so") {
  const std::string dir = test::temp_dir("cli-motion-short");
  std::string csv = "t_s,x\n";
  for (int i = 0; i < 6000; ++i)
    csv += std::to_string(i * 0.01) + "," + std::to_string(i % 5) + "\n";
  test::write_file(dir + "/d.csv", csv);
  const test::Run r = test::driftflow("motion '" + dir + "/d.csv' --column x");
  CHECK(r.status == 2);
  CHECK(r.err.find("are too few for any scenario") != std::string::npos);
}

TEST_CASE("cli: the report says what the std ratio can show on each lane") {
  // docs: a ratio on near-white noise is about the filter's gain; under rest_level it says
  // nothing. The shipped MPU-6050 axes are near white (phi of their AR(1) fit under 0.3); the
  // synthetic AR(1) lane is not (phi 0.43).
  const std::string dir = test::temp_dir("cli-ratio-meaning");
  const auto meaning = [&](const std::string& args, const std::string& lane) {
    const test::Run r = test::driftflow("filter " + args + " --output '" + dir +
                                        "/o.csv' --report '" + dir + "/r.json' --n-min 2000");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    std::ifstream f(dir + "/r.json");
    const nlohmann::json j = nlohmann::json::parse(f);
    return std::pair{j[lane].value("ratio_meaning", std::string()), r.out};
  };
  const auto [mpu, mpu_out] =
      meaning("'" + kMpu + "' --columns gx_lsb --adaptive motion", "gx_lsb");
  CHECK(mpu.rfind("ratio ~ gain; drift not identifiable (phi ", 0) == 0);
  CHECK(mpu_out.find("ratio, gx_lsb: ratio ~ gain; drift not identifiable\n") != std::string::npos);
  const auto [rest, rest_out] = meaning("'" + kMpu + "' --columns gx_lsb", "gx_lsb");  // default
  CHECK(rest == "rest level output at rest: the ratio says nothing of drift");
  const auto [ar1, ar1_out] = meaning("'" + kSynthetic + "' --columns x --adaptive motion", "x");
  CHECK(ar1 == "correlated noise: read the Allan deviation at long cluster times (phi 0.43)");
}

TEST_CASE("cli: --fading-factor, and its old name --b, set sage_husa's fading factor") {
  const std::string dir = test::temp_dir("cli-fading");
  const std::string base = "filter '" + kMpu +
                           "' --columns gx_lsb --quiet --adaptive sage_husa --tau 1 --m 2 " +
                           "--output '" + dir;
  REQUIRE(test::driftflow(base + "/new.csv' --fading-factor 0.9").status == 0);
  REQUIRE(test::driftflow(base + "/old.csv' --b 0.9").status == 0);
  REQUIRE(test::driftflow(base + "/default.csv'").status == 0);
  const std::string out = test::read_file(dir + "/new.csv");
  CHECK(out == test::read_file(dir + "/old.csv"));
  CHECK(out != test::read_file(dir + "/default.csv"));
}
