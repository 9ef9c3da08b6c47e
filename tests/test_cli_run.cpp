// `driftflow run` and `driftflow stages` as a user meets them.
#include <algorithm>
#include <chrono>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <signal.h>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kGood = R"(pipeline: good
prior: 600
sources:
  - type: file
    path: d.csv
    columns: [x]
stages:
  - {type: outlier_clip, k_sigma: 3}
  - {type: normalise}
  - {type: cc_estimate, t_max: 50}
  - {type: neighbours, n_max: 1000}
  - {type: akf, transition: paper}
sinks:
  - {type: csv, path: "out/{device}.csv"}
)";

// A folder with d.csv (800 rows of noise) and p.yaml holding `yaml`.
std::string setup(const std::string& name, const std::string& yaml) {
  const std::string dir = test::temp_dir(name);
  test::Noise noise(11);
  std::string csv = "t_s,x\n";
  for (int i = 0; i < 800; ++i)
    csv += std::to_string(i * 0.01) + "," + std::to_string(noise.normal()) + "\n";
  test::write_file(dir + "/d.csv", csv);
  test::write_file(dir + "/p.yaml", yaml);
  return dir;
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

// A validation failure: status 2, the problem on stderr, nothing run, no output.
void check_invalid(const std::string& dir, const std::string& args, const std::string& what) {
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' " + args);
  CHECK(r.status == 2);
  CHECK(r.err.find(what) != std::string::npos);
  if (r.err.find(what) == std::string::npos) MESSAGE("stderr was: " << r.err);
  CHECK(r.err.rfind("driftflow: error: ", 0) == 0);
  CHECK(r.out.empty());
  CHECK_FALSE(fs::exists(dir + "/out"));
}

}  // namespace

TEST_CASE("run: a valid pipeline runs, with relative paths against the YAML's folder") {
  const std::string dir = setup("run-good", kGood);
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  REQUIRE(r.status == 0);
  CHECK(r.out.empty());
  CHECK(r.err.empty());  // no progress line: stderr is not a terminal
  const test::Run loud = test::driftflow("run '" + dir + "/p.yaml'");
  // No progress line (stderr is not a terminal): only the lanes' warnings, a line each.
  CHECK(loud.err.find('\r') == std::string::npos);
  for (const std::string& l : test::lines_of(loud.err))
    CHECK(l.rfind("driftflow: warning: lane ", 0) == 0);
  CHECK(loud.out.find("lane") != std::string::npos);  // the summary table on stdout
  CHECK(fs::exists(dir + "/out/d.csv"));
  // --out moves the outputs and leaves the inputs where they are.
  const std::string elsewhere = test::temp_dir("run-good-out");
  REQUIRE(test::driftflow("run '" + dir + "/p.yaml' --quiet --out '" + elsewhere + "'").status ==
          0);
  CHECK(fs::exists(elsewhere + "/out/d.csv"));
}

TEST_CASE("run error: an unknown key at the top names file, line, column and the nearest key") {
  const std::string dir = setup("run-top-key", replace(kGood, "prior: 600", "priro: 600"));
  check_invalid(dir, "", "p.yaml:2:1: priro: unknown key 'priro'; did you mean 'prior'?");
}

TEST_CASE("run error: an unknown key in a stage names the path and the stage's keys") {
  const std::string dir = setup("run-stage-key", replace(kGood, "k_sigma: 3", "k_sgima: 3"));
  check_invalid(dir, "",
                "p.yaml:8:26: stages[0].k_sgima: unknown key 'k_sgima'; did you mean 'k_sigma'?");
}

TEST_CASE("run error: an unknown stage type lists the nearest names") {
  const std::string dir = setup("run-type", replace(kGood, "type: normalise", "type: normalize"));
  check_invalid(
      dir, "",
      "p.yaml:9:12: stages[1].type: unknown stage type 'normalize'; the nearest are normalise");
}

TEST_CASE("run error: a wrong type") {
  const std::string dir = setup("run-wrong-type", replace(kGood, "t_max: 50", "t_max: [50]"));
  check_invalid(dir, "", "p.yaml:10:32: stages[2].t_max: expected integer, not a list");
  const std::string dir2 = setup("run-wrong-type2", replace(kGood, "columns: [x]", "columns: x"));
  check_invalid(dir2, "", "p.yaml:6:14: sources[0].columns: expected a list of names");
  const std::string dir3 = setup("run-wrong-type3", replace(kGood, "prior: 600", "prior: many"));
  check_invalid(dir3, "", "p.yaml:2:8: prior: 'many' is not a number");
}

TEST_CASE("run error: a missing required value") {
  const std::string dir = setup("run-missing", replace(kGood, "    path: d.csv\n", ""));
  check_invalid(dir, "", "p.yaml:4:5: sources[0]: missing: path, the CSV file");
  const std::string dir2 = setup("run-missing2", replace(kGood, "pipeline: good\n", ""));
  check_invalid(dir2, "", "pipeline: missing");
}

TEST_CASE("run error: an out-of-range value") {
  const std::string dir = setup("run-range", replace(kGood, "t_max: 50", "t_max: 1"));
  check_invalid(
      dir, "", "p.yaml:10:32: stages[2].t_max: 1 is out of range: expected integer in [2, 100000]");
  const std::string dir2 = setup("run-range2", replace(kGood, "prior: 600", "prior: 100"));
  check_invalid(dir2, "", "p.yaml:2:8: prior: 100 is out of range");
}

TEST_CASE("run error: a special value written as a number is out of range, not auto") {
  // n_max: 0 once ran as n_max: auto, though the declared range begins at 500.
  const std::string dir = setup("run-special", replace(kGood, "n_max: 1000", "n_max: 0"));
  check_invalid(dir, "",
                "p.yaml:11:31: stages[3].n_max: 0 is out of range: expected integer in [500, "
                "100000000], or auto");
  check_invalid(dir, "--set stages[3].n_max=0", "--set stages[3].n_max: 0 is out of range");
  // auto is the way to say it.
  const std::string ok = setup("run-special-auto", replace(kGood, "n_max: 1000", "n_max: auto"));
  CHECK(test::driftflow("run '" + ok + "/p.yaml' --quiet").status == 0);
}

TEST_CASE("run: stages none of which filters run, with a warning that nothing is compensated") {
  // A pipeline of sources and sinks is valid (it reads, reports, converts); its *_comp columns
  // are its inputs, which a user who forgot the filter should hear.
  const std::string prepared =
      setup("run-no-filter", replace(kGood, "  - {type: akf, transition: paper}\n", ""));
  const test::Run r = test::driftflow("run '" + prepared + "/p.yaml' --quiet");
  CHECK(r.status == 0);
  CHECK(r.err.find("no stage filters the lanes: each output column is its input") !=
        std::string::npos);
  const test::Run none = test::driftflow("run '" + prepared + "/p.yaml' --quiet --set stages=[]");
  CHECK(none.status == 0);
  CHECK(none.err.find("no lane stages: each output column is its input") != std::string::npos);
  const test::Run good = test::driftflow("run '" + setup("run-filter", kGood) + "/p.yaml' --quiet");
  CHECK(good.status == 0);
  CHECK(good.err.find("each output column is its input") == std::string::npos);
}

TEST_CASE("run error: a rule that lets motion through behind a stream clip, before the run") {
  // Once found after the prior window was read and fitted, with no YAML place.
  std::string yaml = replace(kGood, "k_sigma: 3}", "k_sigma: 3, apply: stream}");
  yaml = replace(yaml, "{type: akf, transition: paper}", "{type: akf, adaptive: motion}");
  check_invalid(setup("run-stream-rule", yaml), "",
                "p.yaml:12:5: stages[4]: adaptive: motion lets motion through, but outlier_clip "
                "with apply: stream caps every sample");
  // The paper's experiment, adaptive none behind the stream clip, runs.
  const std::string ok = setup("run-stream-none", replace(yaml, "{type: akf, adaptive: motion}",
                                                          "{type: akf, adaptive: none}"));
  CHECK(test::driftflow("run '" + ok + "/p.yaml' --quiet").status == 0);
}

TEST_CASE("run error: a built-in rule's parameter given with another rule is refused") {
  // motion_gate with adaptive none, or ridge with transition paper, was ignored in silence.
  check_invalid(
      setup("run-rule-param", replace(kGood, "{type: akf, transition: paper}",
                                      "{type: akf, adaptive: none, motion_gate: 30}")),
      "", "stages[4]: motion_gate is a parameter of adaptive motion and rest_level, not of none");
  check_invalid(setup("run-rule-param2", replace(kGood, "{type: akf, transition: paper}",
                                                 "{type: akf, adaptive: motion, min_rate: 3}")),
                "", "stages[4]: min_rate is a parameter of adaptive rest_level, not of motion");
  check_invalid(setup("run-rule-param3", replace(kGood, "{type: akf, transition: paper}",
                                                 "{type: akf, transition: paper, ridge: 0.5}")),
                "", "stages[4]: ridge is a parameter of transition local_linear, not of paper");
  // Its own rule takes it.
  const std::string ok =
      setup("run-rule-param-ok", replace(kGood, "{type: akf, transition: paper}",
                                         "{type: akf, adaptive: motion, motion_gate: 30}"));
  CHECK(test::driftflow("run '" + ok + "/p.yaml' --quiet").status == 0);
}

TEST_CASE("run error: a folder given as the pipeline says so") {
  // It opened as a stream that reads nothing: "the file is empty".
  const std::string dir = test::temp_dir("run-folder-yaml");
  const test::Run r = test::driftflow("run '" + dir + "'");
  CHECK(r.status == 2);
  CHECK(r.err.find(dir + " is a folder: give the pipeline's YAML file") != std::string::npos);
}

TEST_CASE("run error: stages in an order that cannot work") {
  const std::string dir =
      setup("run-order", replace(kGood, "  - {type: neighbours, n_max: 1000}\n", ""));
  check_invalid(dir, "", "stages[3]: akf needs a neighbours stage before it");
  const std::string dir2 =
      setup("run-order2", replace(kGood, "  - {type: cc_estimate, t_max: 50}\n", ""));
  check_invalid(dir2, "", "stages[2]: tau and m are auto, but no cc_estimate stage comes before");
  const std::string dir3 = setup("run-order3", replace(kGood, "t_max: 50", "t_max: 200"));
  check_invalid(dir3, "",
                "stages[2]: t_max = 200 leaves 3 points per subseries for a prior of 600");
}

TEST_CASE("run error: every problem is listed at once") {
  std::string yaml = replace(kGood, "prior: 600", "prior: 10");
  yaml = replace(yaml, "k_sigma: 3", "k_sigma: -3");
  const std::string dir = setup("run-many", yaml);
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.status == 2);
  CHECK(r.err.find("prior: 10 is out of range") != std::string::npos);
  CHECK(r.err.find("stages[0].k_sigma: -3 is out of range") != std::string::npos);
}

TEST_CASE("run error: YAML that does not parse names the line") {
  const std::string dir = setup("run-syntax", replace(kGood, "columns: [x]", "columns: [x"));
  check_invalid(dir, "", "p.yaml:7:");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.err.find("not valid YAML") != std::string::npos);
}

TEST_CASE("run error: a key with a line break in it is shown escaped, on one line") {
  // Found by fuzzing: a quoted key or yaml-cpp's own message could hold a line break or a
  // control byte, which split one problem over lines or garbled the terminal.
  const std::string dir =
      setup("run-key-newline", replace(kGood, "pipeline: ", "\"a\\nb\\x01\": 1\npipeline: "));
  check_invalid(dir, "", "unknown key 'a\\nb\\x01'");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

TEST_CASE("run: --set changes values before the check, and its errors name the setting") {
  const std::string dir = setup("run-set", replace(kGood, "t_max: 50", "t_max: 400"));
  // t_max 400 does not fit a 600 prior; --set mends it.
  check_invalid(dir, "", "t_max = 400");
  check_invalid(dir, "--set stages[2].t_max=1", "--set stages[2].t_max: 1 is out of range");
  check_invalid(dir, "--set stages[9].t_max=50", "--set stages[9].t_max: stages has 5 entries");
  // An index too large for any integer type is refused like any other out-of-range index.
  check_invalid(dir, "--set stages[99999999999999999999999].t_max=50", "stages has 5 entries");
  check_invalid(dir, "--set prior", "--set prior: expected key.path=value");
  CHECK(test::driftflow("run '" + dir + "/p.yaml' --quiet --set stages[2].t_max=50").status == 0);
}

TEST_CASE("run error: a missing input file names it, before anything runs") {
  const std::string dir = setup("run-no-input", replace(kGood, "path: d.csv", "path: none.csv"));
  check_invalid(dir, "", "sources[0]: cannot open");
}

TEST_CASE("run: the example pipelines run, and the paper's reproduction holds") {
  const std::string out = test::temp_dir("run-examples");
  const test::Run r = test::driftflow("run '" + test::repo("pipelines/mpu6050_paper.yaml") +
                                      "' --quiet --out '" + out + "'");
  REQUIRE(r.status == 0);
  std::ifstream f(out + "/out/mpu6050-paper/report.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(j["status"] == "complete");
  REQUIRE(j["lanes"].size() == 3);
  for (const auto& item : j["lanes"].items()) {
    // Not a structured binding: clang 14 cannot capture one in doctest's lambda.
    const std::string name = item.key();
    const auto& lane = item.value();
    CHECK_MESSAGE(lane["ratio"].get<double>() <= 0.65, name);
    CHECK(lane["n_prior"] == 5000);
  }
  CHECK(fs::exists(out + "/out/mpu6050-paper/report.md"));
  CHECK(fs::exists(out + "/out/mpu6050-paper/mpu0.svg"));
  const test::Run m = test::driftflow("run '" + test::repo("pipelines/multi_device.yaml") +
                                      "' --quiet --threads 2 --out '" + out + "'");
  REQUIRE(m.status == 0);
  std::ifstream g(out + "/out/multi-device/report.json");
  const nlohmann::json k = nlohmann::json::parse(g);
  CHECK(k["lanes"].size() == 9);
  CHECK(k["sources"].size() == 3);
  for (const char* d : {"mpu0", "ngimu", "xio"}) {
    CHECK(fs::exists(out + "/out/multi-device/" + d + ".csv"));
  }
  // The NGIMU's repeated time stamps are reported, not hidden.
  CHECK(k["sources"][1]["faults"]["time_backwards"].get<int>() > 0);
}

TEST_CASE("run: memory does not grow with the input (a 10x longer file)") {
#ifdef DRIFTFLOW_SANITIZED
  // The sanitizers' shadow memory and quarantine are in the resident set and grow with the
  // allocations made, so the bound says nothing there.
  std::cout << "SKIPPED: peak memory is not the program's under the sanitizers\n";
  return;
#endif
  const std::string dir = test::temp_dir("run-memory");
  auto write = [&](const std::string& name, int rows) {
    std::ofstream f(dir + "/" + name);
    f << "t_s,x,y\n";
    test::Noise noise(12);
    for (int i = 0; i < rows; ++i)
      f << i * 0.01 << ',' << noise.normal() << ',' << noise.normal() << '\n';
  };
  write("short.csv", 200000);
  write("long.csv", 2000000);
  const std::string yaml = R"(pipeline: mem
prior: 1000
sources: [{type: file, path: FILE}]
stages: [{type: outlier_clip}, {type: normalise}, {type: neighbours, tau: 2, m: 2}, {type: ar1_kf}]
sinks: [{type: csv, path: "out/{device}.csv"}, {type: report, path: out, svg: ""}]
)";
  long rss[2] = {0, 0};
  int i = 0;
  for (const char* name : {"short.csv", "long.csv"}) {
    std::string y = yaml;
    y.replace(y.find("FILE"), 4, name);
    test::write_file(dir + "/p.yaml", y);
    test::Process p({"run", dir + "/p.yaml", "--quiet"});
    REQUIRE(p.wait() == 0);
    rss[i++] = p.max_rss_kb();
  }
  MESSAGE("peak resident memory: " << rss[0] << " kB for 200,000 rows, " << rss[1]
                                   << " kB for 2,000,000 rows");
  // The longer file has 3,600,000 lane samples more. Keeping as little as one double per
  // sample would take 28 MB more; a run whose memory is bounded differs only by noise (which
  // threads touch which allocator arenas: a few MB on a loaded machine). 24 MB is 6.7 bytes
  // per extra lane sample. The report's Allan buffers are bounded by their largest cluster
  // time (octaves up to 65,536 samples by default): here 2 MiB a lane for the short file, 8 MiB
  // for the long one, 12 MiB more for the two lanes; within the 24 MB.
  CHECK(rss[1] < rss[0] + 24 * 1024);
}

TEST_CASE("stages: lists every type and describes one from its declarations") {
  const test::Run list = test::driftflow("stages");
  REQUIRE(list.status == 0);
  for (const char* t : {"file", "serial", "outlier_clip", "normalise", "cc_estimate", "neighbours",
                        "akf", "ar1_kf", "csv", "report"}) {
    CHECK_MESSAGE(list.out.find("  " + std::string(t) + " ") != std::string::npos, t);
  }
  const test::Run akf = test::driftflow("stages akf");
  REQUIRE(akf.status == 0);
  for (const char* p :
       {"transition", "adaptive", "q", "r", "p0", "ridge", "fading_factor", "r_bound"}) {
    CHECK_MESSAGE(akf.out.find("  " + std::string(p) + " ") != std::string::npos, p);
  }
  CHECK(akf.out.find("one of paper, local_linear") != std::string::npos);
  // Each parameter a block wrapped for a terminal: as a table of five columns, the meanings
  // made lines of over 350 characters. (The YAML line to start from is one line, to copy.)
  for (const std::string& line : test::lines_of(akf.out)) {
    if (line.rfind("    - {type: akf", 0) == 0) continue;
    CHECK_MESSAGE(line.size() <= 100, line);
  }
  CHECK(akf.out.find("    min_rate       number in [1e-300, 1e+12], or auto; default auto; in "
                     "lane units\n") != std::string::npos);
  CHECK(akf.out.find("- {type: akf, transition: paper") != std::string::npos);
  const test::Run bad = test::driftflow("stages akff");
  CHECK(bad.status == 2);
  CHECK(bad.err.find("no stage type 'akff'; the nearest are akf") != std::string::npos);
}

TEST_CASE("stages: docs/PIPELINES.md is what `driftflow stages --markdown` prints") {
  const test::Run md = test::driftflow("stages --markdown");
  REQUIRE(md.status == 0);
  CHECK(md.out == test::read_file(test::repo("docs/PIPELINES.md")));
}

TEST_CASE("run: an output that is a device is written to, never replaced, a link is followed") {
  const std::string dir =
      setup("run-device-out", replace(kGood, "path: \"out/{device}.csv\"", "path: \"/dev/null\""));
  REQUIRE(test::driftflow("run '" + dir + "/p.yaml' --quiet").status == 0);
  CHECK(fs::is_character_file("/dev/null"));
  const std::string dir2 =
      setup("run-link-out", replace(kGood, "path: \"out/{device}.csv\"", "path: \"link.csv\""));
  test::write_file(dir2 + "/target.csv", "old\n");
  fs::create_symlink("target.csv", dir2 + "/link.csv");
  REQUIRE(test::driftflow("run '" + dir2 + "/p.yaml' --quiet").status == 0);
  CHECK(fs::is_symlink(dir2 + "/link.csv"));
  CHECK(test::read_file(dir2 + "/target.csv").rfind("t_s,x,x_comp\n", 0) == 0);
}

TEST_CASE("run error: an output that is an input, or named twice, before anything runs") {
  const std::string yaml = R"(pipeline: clash
prior: 600
sources:
  - {type: file, path: x.csv, device: y, columns: [x]}
  - {type: file, path: y.csv, device: x, columns: [x]}
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: "{device}.csv"}]
)";
  const std::string dir = setup("run-clash", yaml);
  fs::copy_file(dir + "/d.csv", dir + "/x.csv");
  fs::copy_file(dir + "/d.csv", dir + "/y.csv");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.status == 2);
  CHECK(r.err.find("is also the input of") != std::string::npos);
  CHECK(test::read_file(dir + "/x.csv") == test::read_file(dir + "/d.csv"));
  const std::string dir2 = setup(
      "run-clash2",
      replace(kGood, "  - {type: csv, path: \"out/{device}.csv\"}",
              "  - {type: csv, path: out/a.csv}\n  - {type: report, path: out, json: a.csv}"));
  check_invalid(dir2, "", "output ");
}

TEST_CASE("run error: an output path that is a folder, found before any row is read") {
  const std::string dir = setup("run-folder-out", kGood);
  fs::create_directories(dir + "/out/d.csv");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml'");
  CHECK(r.status == 2);  // bad input, as with filter --output: named with its YAML place
  CHECK(r.err.find("p.yaml:14:5: sinks[0]: output ") != std::string::npos);
  CHECK(r.err.find("/out/d.csv is a folder: give a file name") != std::string::npos);
}

TEST_CASE("run error: no lane got past its prior window") {
  const std::string dir = setup("run-no-prior", replace(kGood, "prior: 600", "prior: 5000"));
  const test::Run r = test::driftflow(
      "run '" + dir + "/p.yaml' --quiet --set stages[2].t_max=200 --set stages[3].n_max=5000");
  CHECK(r.status == 2);
  CHECK(r.err.find("no lane got past its prior window of 5000 samples") != std::string::npos);
  // One line, and nothing committed that would look like a result.
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK_FALSE(fs::exists(dir + "/out"));
}

TEST_CASE("run error: YAML mistakes that are easy to make") {
  // a key without a value
  check_invalid(setup("run-null", replace(kGood, "k_sigma: 3", "k_sigma: ")), "",
                "p.yaml:8:26: stages[0].k_sigma: has no value: expected number");
  // type given twice
  check_invalid(
      setup("run-type-twice", replace(kGood, "{type: normalise}", "{type: normalise, type: akf}")),
      "", "stages[1].type: given twice");
  // two documents
  check_invalid(setup("run-two-docs", kGood + "---\npipeline: other\n"), "",
                "more than one YAML document");
  // a file of one comma: yaml-cpp 0.7's LoadAll looped on it for ever (found by fuzzing)
  check_invalid(setup("run-lone-comma", ","), "", "not valid YAML: no value could be read");
  // one neighbours stage, two akf
  check_invalid(setup("run-akf-twice", replace(kGood, "  - {type: akf, transition: paper}\n",
                                               "  - {type: akf}\n  - {type: akf}\n")),
                "", "stages[5]: akf needs a neighbours stage of its own");
  // a device name that would leave the output folder
  check_invalid(setup("run-device-name",
                      replace(kGood, "    path: d.csv\n", "    path: d.csv\n    device: ../x\n")),
                "", "sources[0]: '../x' cannot be a device name");
}

TEST_CASE("run: --set problems name the setting, with indices written plainly") {
  const std::string dir = setup("run-set-where", kGood);
  check_invalid(dir, "--set stages[02].t_max=1", "--set stages[2].t_max: 1 is out of range");
  check_invalid(dir, "--set 'stages[1]={type: cc_estimat}'",
                "--set stages[1]: stages[1].type: unknown stage type 'cc_estimat'");
  // A problem of the whole entry (the stage's check) is the entry's, naming the setting inside
  // it: it was once blamed on the last setting of the entry, whichever key it set.
  check_invalid(dir, "--set stages[2].t_max=200",
                "p.yaml:10:5: stages[2] (with --set stages[2].t_max): t_max = 200");
  check_invalid(dir, "--set stages[4].ridge=0.5",
                "p.yaml:12:5: stages[4] (with --set stages[4].ridge): ridge is a parameter of "
                "transition local_linear, not of paper");
}

TEST_CASE("run: Ctrl-C during a long fit of the prior window stops at once") {
  const std::string dir = test::temp_dir("run-sigint-fit");
  {
    std::ofstream f(dir + "/d.csv");
    f << "t_s,x\n";
    test::Noise noise(14);
    for (int i = 0; i < 31000; ++i) f << i * 0.01 << ',' << noise.normal() << '\n';
  }
  test::write_file(dir + "/p.yaml", R"(pipeline: slow
prior: 30000
sources: [{type: file, path: d.csv}]
stages: [{type: outlier_clip}, {type: normalise}, {type: cc_estimate, t_max: 3000},
         {type: neighbours}, {type: akf}]
sinks: [{type: csv, path: out.csv}]
)");
  test::Process p({"run", dir + "/p.yaml", "--quiet"});
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // inside the C-C estimate
  const auto asked = std::chrono::steady_clock::now();
  p.signal(SIGINT);
  CHECK(p.wait() == 128 + SIGINT);
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count();
  MESSAGE("stopped " << waited << " s after Ctrl-C (the estimate alone takes about 20 s)");
#ifdef DRIFTFLOW_SANITIZED
  // Under the sanitizers the estimate alone takes minutes, and the stop itself is slower too
  // (5.3 s once under ThreadSanitizer on a loaded machine).
  CHECK(waited < 20);
#else
  CHECK(waited < 5);
#endif
}

TEST_CASE("run: Ctrl-C while a file source waits on a pipe") {
  const std::string dir = test::temp_dir("run-sigint-fifo");
  REQUIRE(::mkfifo((dir + "/d.csv").c_str(), 0644) == 0);
  test::write_file(dir + "/p.yaml", R"(pipeline: fifo
prior: 600
sources: [{type: file, path: d.csv}]
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: out.csv}]
)");
  test::Process p({"run", dir + "/p.yaml", "--quiet"});
  // A writer that sends the header and a few rows, then holds the pipe open.
  const int w = ::open((dir + "/d.csv").c_str(), O_WRONLY);
  REQUIRE(w >= 0);
  const std::string rows = "t_s,x\n0,1\n1,2\n";
  REQUIRE(::write(w, rows.data(), rows.size()) == static_cast<ssize_t>(rows.size()));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  p.signal(SIGINT);
  const int status = p.wait();
  ::close(w);
  CHECK(status == 128 + SIGINT);
}

TEST_CASE("run: sage_husa's fading factor is fading_factor, and its old name b still works") {
  const std::string rule = "  - {type: akf, transition: paper, adaptive: sage_husa, ";
  const std::string dir = setup("run-fading", replace(kGood, "  - {type: akf, transition: paper}\n",
                                                      rule + "fading_factor: 0.9}\n"));
  const std::string old = setup(
      "run-fading-b", replace(kGood, "  - {type: akf, transition: paper}\n", rule + "b: 0.9}\n"));
  const std::string other =
      setup("run-fading-other",
            replace(kGood, "  - {type: akf, transition: paper}\n", rule + "fading_factor: 0.8}\n"));
  for (const std::string& d : {dir, old, other})
    REQUIRE(test::driftflow("run '" + d + "/p.yaml' --quiet").status == 0);
  const std::string out = test::read_file(dir + "/out/d.csv");
  CHECK(out == test::read_file(old + "/out/d.csv"));
  CHECK(out != test::read_file(other + "/out/d.csv"));  // the value reaches the rule
  check_invalid(setup("run-fading-twice", replace(kGood, "  - {type: akf, transition: paper}\n",
                                                  rule + "b: 0.9, fading_factor: 0.9}\n")),
                "", "stages[4].fading_factor: given twice (as b and fading_factor)");
}

TEST_CASE("run error: a rule that lets motion through behind a stream clip names both keys") {
  // rest_level (the default rule) keeps rotation; apply: stream would cap it at k_sigma.
  const std::string dir =
      setup("run-rule-clip", replace(replace(kGood, "{type: outlier_clip, k_sigma: 3}",
                                             "{type: outlier_clip, k_sigma: 3, apply: stream}"),
                                     "{type: akf, transition: paper}", "{type: akf}"));
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("adaptive: rest_level lets motion through, but outlier_clip with apply: "
                   "stream caps every sample at k_sigma of the resting prior; use apply: prior "
                   "(or adaptive: none for the paper's experiment)") != std::string::npos);
}
