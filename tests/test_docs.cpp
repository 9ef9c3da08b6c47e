// Every command a user can read in the README, in docs/, in a plugin's README and at the top of
// an example pipeline is run here as printed (or, for the long ones, named where it runs), and
// every printed output block is what its command prints now.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

#include <doctest/doctest.h>

#include "support.hpp"

namespace fs = std::filesystem;

namespace {

struct DocCommand {
  std::string where;  // file:line
  std::string text;
};

std::string trim(std::string s) {
  s.erase(0, s.find_first_not_of(" \t"));
  s.erase(s.find_last_not_of(" \t") + 1);
  return s;
}

std::vector<std::string> documents() {
  std::vector<std::string> docs = {"README.md"};
  for (const char* dir : {"docs", "plugins", "pipelines"}) {
    for (const auto& e : fs::recursive_directory_iterator(test::repo(dir))) {
      const std::string name = e.path().filename().string();
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file()) continue;
      if (ext == ".md" || (std::string(dir) == "pipelines" && ext == ".yaml")) {
        docs.push_back(fs::relative(e.path(), test::repo("")).string());
      }
    }
  }
  std::sort(docs.begin(), docs.end());
  return docs;
}

// The commands of one document: the lines of its ```sh blocks (continuations joined, a comment
// after two spaces left out), its inline code spans that start with "driftflow " or "bash
// scripts/", and, in a pipeline, comment lines that start with "driftflow ".
std::vector<DocCommand> commands_of(const std::string& doc) {
  std::vector<DocCommand> out;
  const std::vector<std::string> lines = test::lines_of(test::read_file(test::repo(doc)));
  const bool yaml = doc.size() > 5 && doc.substr(doc.size() - 5) == ".yaml";
  bool in_sh = false, in_other = false;
  std::string pending;
  int pending_line = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    const std::string where = doc + ":" + std::to_string(i + 1);
    if (yaml) {
      static const std::regex comment("^#\\s+(driftflow .*?)(\\s{2,}#.*)?$");
      std::smatch m;
      if (std::regex_match(l, m, comment)) out.push_back({where, trim(m[1])});
      continue;
    }
    if (l.rfind("```", 0) == 0) {
      if (in_sh || in_other) {
        in_sh = in_other = false;
      } else if (l == "```sh") {
        in_sh = true;
      } else {
        in_other = true;
      }
      continue;
    }
    if (in_sh) {
      std::string t = std::regex_replace(l, std::regex("\\s{2,}#.*$"), "");
      t = trim(t);
      if (t.empty() || t[0] == '#') continue;
      const bool more = t.back() == '\\';
      if (more) t = trim(t.substr(0, t.size() - 1));
      if (pending.empty()) pending_line = static_cast<int>(i + 1);
      pending += (pending.empty() ? "" : " ") + t;
      if (!more) {
        out.push_back({doc + ":" + std::to_string(pending_line), pending});
        pending.clear();
      }
      continue;
    }
    if (in_other) {
      // A plain block holds outputs and listings; a line of it that starts with "driftflow "
      // is a command (or a synopsis).
      if (l.rfind("driftflow ", 0) == 0) out.push_back({where, trim(l)});
      continue;
    }
    static const std::regex span("`((?:driftflow |bash scripts/)[^`]*)`");
    for (auto it = std::sregex_iterator(l.begin(), l.end(), span); it != std::sregex_iterator();
         ++it) {
      out.push_back({where, trim((*it)[1])});
    }
  }
  return out;
}

std::vector<std::string> words_of(const std::string& s) {
  std::vector<std::string> w;
  std::istringstream in(s);
  for (std::string x; in >> x;) w.push_back(x);
  return w;
}

// A synopsis, not a command: it has [optional] parts, "...", or a placeholder in capitals
// (FILE, NAME, PIPELINE.yaml, OUT.csv, key.path=value).
bool is_synopsis(const std::string& cmd) {
  if (cmd.find('[') != std::string::npos || cmd.find("...") != std::string::npos) return true;
  static const std::regex placeholder("^[A-Z][A-Z0-9_]*(\\.[a-z]+)?$");
  for (const std::string& w : words_of(cmd)) {
    if (std::regex_match(w, placeholder) || w.find("=value") != std::string::npos) return true;
  }
  return false;
}

// The commands that are too long for the suite, with where each runs. ".ci/run" is checked to
// hold the command; "ctest: NAME" to be a test of that name; "script: FILE" to hold it.
const std::map<std::string, std::string>& run_elsewhere() {
  static const std::map<std::string, std::string> m = {
      {"bash scripts/demo.sh", ".ci/run"},
      {"bash scripts/test.sh", ".ci/run"},
      {"bash scripts/cppcheck.sh", ".ci/run"},
      {"bash scripts/house.sh",
       "ctest: house: the size and parameter targets of docs/DESIGN.md hold"},
      {"bash scripts/sanitize.sh address", ".ci/run"},
      {"bash scripts/sanitize.sh thread", ".ci/run"},
      {"bash scripts/fuzz.sh 60", ".ci/run"},
      {"bash scripts/motion.sh", ".ci/run"},
      {"bash scripts/doc-outputs.sh",
       "ctest: docs: every printed output is what its command prints now"},
      {"bash scripts/build.sh", "script: scripts/test.sh"},
      {"bash scripts/retention.sh",
       "ctest: docs: every printed output is what its command prints now"},
      {"bash scripts/angle.sh", "ctest: docs: every printed output is what its command prints now"},
      // Builds release 0.1.0 (minutes): the suite compares with the sha256 of its outputs.
      {"bash scripts/same-outputs.sh",
       "ctest: rules: none and sage_husa give 0.1.0's outputs, bit for bit"},
      {"bash scripts/same-outputs.sh --every",
       "ctest: rules: none and sage_husa give 0.1.0's outputs, bit for bit"},
      {"bash scripts/same-outputs.sh --every 287ab42 motion rest_level",
       "ctest: rules: motion and rest_level give the outputs they had before the rules were "
       "classes"},
      {"bash scripts/same-outputs.sh dc8e275 motion rest_level",
       "ctest: rules: motion and rest_level give the outputs they had before the rules were "
       "classes"},
      {"bash scripts/min-rate.sh --plot docs/motion/min-rate-all.svg",
       "ctest: docs: every printed output is what its command prints now"},
      {"bash scripts/min-rate.sh",
       "ctest: docs: every printed output is what its command prints now"},
      // Minutes each: they run in the suite with fewer rows or iterations, the same code.
      {"build/apps/bench/driftflow_bench",
       "ctest: bench: the benchmarks run (short mode, not timed)"},
      {"build/apps/bench/driftflow_bench --short",
       "ctest: bench: the benchmarks run (short mode, not timed)"},
      {"build/apps/bench/driftflow_bench --benchmark_filter='BM_Real|BM_Search|BM_CpuClock' "
       "--benchmark_repetitions=3 --benchmark_report_aggregates_only=true",
       "ctest: bench: the benchmarks run (short mode, not timed)"},
      {"build/apps/bench/driftflow_bench --benchmark_filter=BM_CcStatistics "
       "--benchmark_repetitions=5 --benchmark_report_aggregates_only=true",
       "ctest: bench: the benchmarks run (short mode, not timed)"},
      // The scan's candidates per query (the counter of BM_RealSearch), with either pass.
      {"DRIFTFLOW_SIMD=avx512 build/apps/bench/driftflow_bench "
       "--benchmark_filter='BM_RealSearch/.*/search:4'",
       "ctest: bench: the benchmarks run (short mode, not timed)"},
      {"build/apps/bench/driftflow_bench --benchmark_filter='BM_RealSearch/.*/search:4'",
       "ctest: bench: the benchmarks run (short mode, not timed)"},
      // BM_FirstPass runs in the short mode where the CPU has AVX-512F (it is registered only
      // there).
      {"build/apps/bench/driftflow_bench --benchmark_filter=BM_FirstPass "
       "--benchmark_repetitions=5 --benchmark_report_aggregates_only=true",
       "ctest: bench: the benchmarks run (short mode, not timed)"},
      {"bash scripts/bench-e2e.sh",
       "ctest: bench: the end-to-end script runs (20,000 rows, not "
       "timed)"},
      {"bash scripts/scaling.sh", "ctest: bench: the scaling script runs (4 lanes, not timed)"},
      {"bash scripts/crossover.sh 4",
       "ctest: bench: the crossover script runs (2 sizes, short, not timed)"},
      {"bash scripts/crossover.sh 2",
       "ctest: bench: the crossover script runs (2 sizes, short, not timed)"},
      {"bash scripts/step-parts.sh",
       "ctest: bench: the step-parts script runs (2 lanes, short, not timed)"},
      {"bash scripts/step-parts.sh 5",
       "ctest: bench: the step-parts script runs (2 lanes, short, not timed)"},
      {"bash scripts/step-parts.sh 3",
       "ctest: bench: the step-parts script runs (2 lanes, short, not timed)"},
      {"bash scripts/bench-ab.sh d41d0c4 3",
       "ctest: bench: the A/B script runs (this build against itself, short, not timed)"},
      {"bash scripts/bench-ab.sh 29e3182 5 'BM_RealStep/(adis16405_imu1/gx_dps|"
       "adis16405_imu1/gy_dps|mpu6050/gx_lsb|memsense_rec00/.*)/search:4'",
       "ctest: bench: the A/B script runs (this build against itself, short, not timed)"},
      // Builds release 0.1.0 (minutes) and runs both tools on the real recordings.
      {"bash scripts/bench-vs-0.1.0.sh",
       "ctest: bench: the script beside 0.1.0 runs (6,000 rows, once, not timed)"},
      {"bash scripts/bench-vs-0.1.0.sh 3",
       "ctest: bench: the script beside 0.1.0 runs (6,000 rows, once, not timed)"},
      {"bash scripts/lanes-real.sh", "ctest: bench: the real-lanes script runs (once, not timed)"},
      {"bash scripts/lanes-real.sh 3",
       "ctest: bench: the real-lanes script runs (once, not timed)"},
      {"bash scripts/lanes-real.sh 5",
       "ctest: bench: the real-lanes script runs (once, not timed)"},
      {"bash scripts/allan-bench.sh",
       "ctest: bench: the allan-against-numpy script runs (20,000 rows, not timed)"},
      // It needs a broker: the test starts one and runs the command with its port set.
      {"driftflow run pipelines/mqtt_example.yaml",
       "ctest: mqtt: pipelines/mqtt_example.yaml runs against a broker, as the README says"},
      {"bash scripts/dask-scaling.sh",
       "ctest: bench: the dask scaling script runs (3 files, not timed)"},
      // The plugin's README, as the install test builds it (into a prefix of its own).
      {"cmake -S plugins/despike -B build-despike -DCMAKE_PREFIX_PATH=/opt/driftflow",
       "ctest: install: the despike plugin built out of tree, tested, and run from YAML"},
      {"cmake --build build-despike",
       "ctest: install: the despike plugin built out of tree, tested, and run from YAML"},
      {"ctest --test-dir build-despike",
       "ctest: install: the despike plugin built out of tree, tested, and run from YAML"},
      {"cmake --install build-despike",
       "ctest: install: the despike plugin built out of tree, tested, and run from YAML"},
  };
  return m;
}

// Commands that fail on a machine without what they name, with how.
struct Expected {
  int status;
  std::string message;
};
const std::map<std::string, Expected>& expected_failures() {
  static const std::map<std::string, Expected> m = {
      {"driftflow run pipelines/serial_example.yaml", {2, "cannot open /dev/ttyUSB0"}},
      {"driftflow run pipelines/serial_example.yaml --set sources[0].port=/dev/ttyACM0",
       {2, "cannot open /dev/ttyACM0"}},
  };
  return m;
}

// A folder laid out as the repository's top for the commands: a copy of pipelines/ (so that
// what a pipeline writes beside itself stays here), the tool as build/driftflow and first on
// PATH, the repository's scripts/, and an empty docs/.
std::string layout() {
  const std::string dir = test::temp_dir("docs-layout");
  fs::copy(test::repo("pipelines"), dir + "/pipelines", fs::copy_options::recursive);
  fs::remove_all(dir + "/pipelines/out");
  fs::create_directories(dir + "/build");
  fs::create_directories(dir + "/docs");
  fs::create_symlink(test::cli(), dir + "/build/driftflow");
  fs::create_directory_symlink(test::repo("scripts"), dir + "/scripts");
  return dir;
}

struct Shell {
  int status;
  std::string out, err;
};
Shell shell(const std::string& dir, const std::string& cmd) {
  const std::string o = dir + "/.stdout", e = dir + "/.stderr";
  const auto shared = test::shared_dir();
  const std::string env = shared ? "DRIFTFLOW_SHARED='" + *shared + "' " : "";
  const std::string line =
      "cd '" + dir + "' && " + env + "PATH='" + dir + "/build':\"$PATH\" bash -c '" +
      std::regex_replace(cmd, std::regex("'"), "'\\''") + "' </dev/null >'" + o + "' 2>'" + e + "'";
  const int rc = std::system(line.c_str());
  Shell r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, test::read_file(o), test::read_file(e)};
  fs::remove(o);
  fs::remove(e);
  return r;
}

// ../shared in a command is the shared data set, wherever it is; nullopt when it is absent.
std::optional<std::string> with_shared(const std::string& cmd) {
  if (cmd.find("../shared/") == std::string::npos) return cmd;
  const auto shared = test::shared_dir();
  if (!shared) return std::nullopt;
  return std::regex_replace(cmd, std::regex("\\.\\./shared/"), *shared + "/");
}

// The printed outputs are the release tool's, as a user runs it. Under the sanitizers (a clang
// build) the check took 585 s, too long for that suite; run there once, it found the mixed
// scenario drawn otherwise by clang (now fixed: "motion: the mixed scenario's draws are made in
// one order, whatever the compiler"). The commands themselves run there ("every command ...
// runs as printed").
bool skip_sanitized() {
#ifdef DRIFTFLOW_SANITIZED
  std::cout << "SKIPPED: the documents' printed outputs are checked with the release build\n";
  return true;
#else
  return false;
#endif
}

}  // namespace

// Under the sanitizers too: every documented command then runs with ASan and UBSan (66 s there).
TEST_CASE("docs: every command in README, docs and the example pipelines runs as printed") {
  const std::string dir = layout();
  const std::string ci = test::read_file(test::repo(".ci/run"));
  // Where tests are named: ctest's own and the doctest cases.
  std::string cmake_tests = test::read_file(test::repo("tests/CMakeLists.txt")) +
                            test::read_file(test::repo("apps/bench/CMakeLists.txt"));
  for (const auto& e : fs::directory_iterator(test::repo("tests"))) {
    if (e.path().extension() == ".cpp") cmake_tests += test::read_file(e.path().string());
  }
  std::size_t ran = 0, synopses = 0, elsewhere = 0;
  std::set<std::string> seen;
  for (const std::string& doc : documents()) {
    for (const DocCommand& c : commands_of(doc)) {
      CAPTURE(c.where);
      CAPTURE(c.text);
      if (!seen.insert(c.text).second) continue;  // the same command twice is run once
      const std::vector<std::string> w = words_of(c.text);
      const bool tool = w[0] == "driftflow" || w[0] == "build/driftflow";
      if (tool && (w.size() == 2 || is_synopsis(c.text))) {
        // A synopsis or a bare command name: the command exists and knows every option named.
        const bool any = w.size() < 2 || std::isupper(static_cast<unsigned char>(w[1][0]));
        const test::Run help = test::driftflow(any ? "--help" : w[1] + " --help");
        REQUIRE(help.status == 0);
        for (const std::string& x : w) {
          const std::string opt = x.substr(x.find_first_not_of('['));
          if (opt.rfind("--", 0) == 0) {
            const std::string name = opt.substr(0, opt.find_first_of("] ="));
            CHECK_MESSAGE(help.out.find(name) != std::string::npos, name << " is not in --help");
          }
        }
        ++synopses;
        continue;
      }
      if (tool && run_elsewhere().count(c.text) == 0) {
        const auto cmd = with_shared(c.text);
        if (!cmd) {
          MESSAGE("not run, the shared data set is absent: " << c.text);
          continue;
        }
        const Shell r = shell(dir, *cmd);
        const auto f = expected_failures().find(c.text);
        if (f != expected_failures().end()) {
          CHECK(r.status == f->second.status);
          CHECK_MESSAGE(r.err.find(f->second.message) != std::string::npos, r.err);
        } else {
          CHECK_MESSAGE(r.status == 0, r.err);
        }
        ++ran;
        continue;
      }
      if (w[0] == "bash" && w.size() >= 2 && is_synopsis(c.text)) {
        CHECK_MESSAGE(fs::exists(test::repo(w[1])), w[1] << " does not exist");
        ++synopses;
        continue;
      }
      // Anything else must be named in run_elsewhere(), and be where it says.
      const auto e = run_elsewhere().find(c.text);
      if (e == run_elsewhere().end()) {
        FAIL_CHECK(c.where << ": `" << c.text
                           << "` is run by no test: run it here or say where it runs");
        continue;
      }
      const std::string& how = e->second;
      if (how == ".ci/run") {
        CHECK_MESSAGE(ci.find("\n" + c.text + "\n") != std::string::npos,
                      ".ci/run does not run it");
      } else if (how.rfind("ctest: ", 0) == 0) {
        const std::string name = how.substr(7);
        CHECK_MESSAGE(cmake_tests.find("\"" + name + "\"") != std::string::npos,
                      "no test named " << name);
      } else if (how.rfind("script: ", 0) == 0) {
        CHECK(test::read_file(test::repo(how.substr(8))).find(c.text) != std::string::npos);
      }
      ++elsewhere;
    }
  }
  MESSAGE(ran << " commands run, " << synopses << " synopses checked, " << elsewhere
              << " run elsewhere");
  CHECK(ran >= 8);
  CHECK(synopses >= 8);
}

TEST_CASE("docs: every printed output is what its command prints now") {
  if (skip_sanitized()) return;
  // A block after "<!-- output of: COMMAND -->" or "<!-- output of the command above -->" (the
  // ```sh block before it) is the command's standard output: scripts/doc-outputs.sh writes it.
  const std::string dir = layout();
  std::size_t checked = 0;
  for (const std::string& doc : documents()) {
    if (doc.substr(doc.size() - 3) != ".md") continue;
    const std::vector<std::string> lines = test::lines_of(test::read_file(test::repo(doc)));
    std::string above;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (lines[i] == "```sh") {
        above.clear();
        for (std::size_t k = i + 1; k < lines.size() && lines[k] != "```"; ++k) {
          std::string t = trim(lines[k]);
          if (!t.empty() && t.back() == '\\') t = trim(t.substr(0, t.size() - 1));
          above += (above.empty() ? "" : " ") + t;
        }
      }
      std::string cmd;
      if (lines[i].rfind("<!-- output of the command above", 0) == 0) {
        cmd = above;
      } else if (lines[i].rfind("<!-- output of: ", 0) == 0) {
        cmd = lines[i].substr(16, lines[i].rfind(" -->") - 16);
      } else {
        continue;
      }
      CAPTURE(doc + ":" + std::to_string(i + 1));
      CAPTURE(cmd);
      REQUIRE(i + 1 < lines.size());
      REQUIRE(lines[i + 1] == "```");
      std::string shown;
      for (std::size_t k = i + 2; k < lines.size() && lines[k] != "```"; ++k) {
        shown += lines[k] + "\n";
      }
      // A script may read the shared data set: without it, its output is not the one shown.
      const bool script = cmd.rfind("bash scripts/", 0) == 0;
      const auto run = script && !test::shared_dir() ? std::nullopt : with_shared(cmd);
      if (!run) {
        MESSAGE("not checked, the shared data set is absent: " << cmd);
        continue;
      }
      const Shell r = shell(dir, *run);
      REQUIRE_MESSAGE(r.status == 0, r.err);
      std::string printed = r.out;
      while (printed.size() >= 2 && printed.substr(printed.size() - 2) == "\n\n")
        printed.pop_back();
      CHECK_MESSAGE(shown == printed, doc << " is stale: run bash scripts/doc-outputs.sh");
      ++checked;
    }
  }
  CHECK(checked >= 2);
}
