// Faults of the outputs, through the tool: what a run may touch and what it must leave alone.
// A run writes only what it was asked to, removes only what it made itself, and says in one line
// why it wrote nothing. docs/RELIABILITY.md lists each case with its test.
#include <algorithm>
#include <filesystem>
#include <string>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"

namespace fs = std::filesystem;

namespace {

using test::kMpu;

// The shipped MPU-6050 recording cut to its header and `rows` rows.
std::string mpu_head(const std::string& dir, std::size_t rows) {
  const std::vector<std::string> lines = test::lines_of(test::read_file(kMpu));
  std::string s;
  for (std::size_t i = 0; i <= rows && i < lines.size(); ++i) s += lines[i] + "\n";
  const std::string path = dir + "/short.csv";
  test::write_file(path, s);
  return path;
}

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

mode_t mode_of(const std::string& path) {
  struct stat st {};
  REQUIRE(::stat(path.c_str(), &st) == 0);
  return st.st_mode & 0777;
}

// A filter run of `input` (1,000 rows: shorter than --n-min 2000) with `outputs`.
test::Run short_filter(const std::string& input, const std::string& outputs) {
  return test::driftflow("filter '" + input + "' --columns gx_lsb --n-min 2000 --quiet " + outputs);
}

void check_nothing_compensated(const test::Run& r) {
  CHECK(r.status == 2);
  CHECK(r.err.find("1000 data rows, not more than --n-min 2000: nothing would be compensated") !=
        std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
}

}  // namespace

TEST_CASE("output fault: a too-short input leaves a device node named as its output alone") {
  const std::string dir = test::temp_dir("out-short-dev"),
                    in = mpu_head(test::temp_dir("out-short-dev-in"), 1000);
  // A device node of our own (the null device's numbers), so that /dev/null itself is never
  // at stake in the suite.
  const std::string node = dir + "/nulldev";
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0) {
    MESSAGE("SKIPPED: mknod needs root here");
    return;
  }
  check_nothing_compensated(short_filter(in, "--output '" + node + "'"));
  struct stat st {};
  REQUIRE(::stat(node.c_str(), &st) == 0);
  CHECK(S_ISCHR(st.st_mode));
  CHECK(names_in(dir) == std::vector<std::string>{"nulldev"});
}

TEST_CASE("output fault: a too-short input leaves a FIFO named as its output alone") {
  const std::string dir = test::temp_dir("out-short-fifo"),
                    in = mpu_head(test::temp_dir("out-short-fifo-in"), 1000);
  const std::string fifo = dir + "/fifo";
  REQUIRE(::mkfifo(fifo.c_str(), 0644) == 0);
  // A reader on the FIFO, as a user would have, so that opening it for writing returns.
  const test::Run r = test::driftflow(
      "filter '" + in + "' --columns gx_lsb --n-min 2000 --quiet --output '" + fifo + "'",
      "cat '" + fifo + "' >/dev/null &");
  check_nothing_compensated(r);
  struct stat st {};
  REQUIRE(::lstat(fifo.c_str(), &st) == 0);
  CHECK(S_ISFIFO(st.st_mode));
}

TEST_CASE(
    "output fault: a too-short input leaves an earlier result and a link to one as they were") {
  const std::string dir = test::temp_dir("out-short-old"),
                    in = mpu_head(test::temp_dir("out-short-old-in"), 1000);
  test::write_file(dir + "/old.csv", "an earlier good result\n");
  test::write_file(dir + "/o.csv", "another earlier result\n");
  fs::create_symlink("old.csv", dir + "/link.csv");
  check_nothing_compensated(short_filter(in, "--output '" + dir + "/o.csv'"));
  check_nothing_compensated(short_filter(in, "--output '" + dir + "/link.csv' --report '" + dir +
                                                 "/new/r.json' --plot '" + dir + "/p.svg'"));
  CHECK(test::read_file(dir + "/o.csv") == "another earlier result\n");
  CHECK(fs::is_symlink(dir + "/link.csv"));
  CHECK(test::read_file(dir + "/old.csv") == "an earlier good result\n");
  // Nothing created: no report, no plot, no folder for them, no temporary.
  CHECK(names_in(dir) == std::vector<std::string>{"link.csv", "o.csv", "old.csv"});
}

TEST_CASE(
    "output fault: run on a file no longer than its prior window commits nothing and says why") {
  const std::string dir = test::temp_dir("out-run-short"), in = mpu_head(dir, 1000);
  test::write_file(dir + "/p.yaml",
                   "pipeline: short\nprior: 2000\nsources:\n  - {type: file, device: d, path: "
                   "short.csv, columns: [gx_lsb]}\nstages: [{type: ar1_kf}]\nsinks:\n  - {type: "
                   "csv, path: \"out/{device}.csv\"}\n  - {type: report, path: out}\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("no lane got past its prior window of 2000 samples") != std::string::npos);
  CHECK(r.err.find("1000 rows") != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK_FALSE(fs::exists(dir + "/out"));  // no CSV, no SVG, no report.json, no folder
}

TEST_CASE("output fault: two spellings of one new output file are refused before any work") {
  const std::string dir = test::temp_dir("out-spellings");
  const std::string cd = "cd '" + dir + "' && '" + test::cli() + "'";
  for (const std::string& second : std::vector<std::string>{
           "--report ./o.csv", "--plot '" + dir + "/o.csv'", "--report sub/../o.csv"}) {
    CAPTURE(second);
    const std::string cmd = cd + " filter '" + kMpu +
                            "' --columns gx_lsb --method ar1-kf --quiet --output o.csv " + second +
                            " >'" + dir + "/../spell-out' 2>'" + dir + "/../spell-err'";
    const int rc = std::system(cmd.c_str());
    CHECK(WEXITSTATUS(rc) == 2);
    CHECK(test::read_file(dir + "/../spell-err").find("name the same file") != std::string::npos);
    CHECK(fs::is_empty(dir));
  }
  fs::remove(dir + "/../spell-out");
  fs::remove(dir + "/../spell-err");
  // run --out NEW (relative, not made yet), with one sink relative to it and one absolute into it.
  const std::string yaml = test::temp_dir("out-spellings-yaml") + "/p.yaml";
  test::write_file(
      yaml, "pipeline: twice\nprior: 2000\nsources:\n  - {type: file, device: d, path: '" + kMpu +
                "', columns: [gx_lsb]}\nsinks:\n  - {type: csv, path: d.csv}\n"
                "  - {type: report, path: '" +
                dir + "/new', json: d.csv}\n");
  const test::Run r =
      test::driftflow("run '" + yaml + "' --out new --quiet", "cd '" + dir + "' &&");
  CHECK(r.status == 2);
  CHECK(r.err.find("is also an output") != std::string::npos);
  CHECK(fs::is_empty(dir));
}

TEST_CASE("output fault: /dev/stdout into a pipe and - are written as they come") {
  const std::string dir = test::temp_dir("out-stdout");
  const std::string cli = std::string("'") + test::cli() + "'";
  // /dev/stdout, then -, into a pipe; the table goes to stderr then, not into the CSV.
  for (const std::string& out : std::vector<std::string>{"/dev/stdout", "-"}) {
    CAPTURE(out);
    const std::string cmd = "bash -c \"set -o pipefail; " + cli + " filter '" + kMpu +
                            "' --columns gx_lsb --method ar1-kf --output " + out + " 2>'" + dir +
                            "/err' | cat >'" + dir + "/piped.csv'\"";
    const int rc = std::system(cmd.c_str());
    CHECK(WEXITSTATUS(rc) == 0);
    const std::vector<std::string> lines = test::lines_of(test::read_file(dir + "/piped.csv"));
    REQUIRE(lines.size() == 9987);
    CHECK(lines[0] == "t_s,gx_lsb,gy_lsb,gz_lsb,gx_lsb_comp");
    CHECK(test::read_file(dir + "/err").find("wrote ") != std::string::npos);
  }
  // - as the input is standard input.
  const std::string cmd = "cat '" + kMpu + "' | " + cli +
                          " filter - --columns gx_lsb --method ar1-kf --quiet --output '" + dir +
                          "/from-stdin.csv'";
  CHECK(WEXITSTATUS(std::system(cmd.c_str())) == 0);
  CHECK(test::lines_of(test::read_file(dir + "/from-stdin.csv")).size() == 9987);
  // A temporary is never made in the working folder for a pipe.
  for (const std::string& n : names_in(dir)) CHECK(n.find("tmp") == std::string::npos);
}

TEST_CASE("output fault: new outputs follow the umask, an existing one keeps its mode") {
  const std::string dir = test::temp_dir("out-umask");
  const test::Run r =
      test::driftflow("filter '" + kMpu + "' --columns gx_lsb --method ar1-kf --quiet --output '" +
                          dir + "/o.csv' --report '" + dir + "/r.json'",
                      "umask 077;");
  REQUIRE(r.status == 0);
  CHECK(mode_of(dir + "/o.csv") == 0600);
  CHECK(mode_of(dir + "/r.json") == 0600);
  // An existing 0600 result rewritten under umask 022 stays 0600; a new one is 0644.
  const test::Run again =
      test::driftflow("filter '" + kMpu + "' --columns gx_lsb --method ar1-kf --quiet --output '" +
                          dir + "/o.csv' --report '" + dir + "/r2.json'",
                      "umask 022;");
  REQUIRE(again.status == 0);
  CHECK(mode_of(dir + "/o.csv") == 0600);
  CHECK(mode_of(dir + "/r2.json") == 0644);
}

TEST_CASE("output fault: a temporary left by a killed run is removed by the next run to the path") {
  const std::string dir = test::temp_dir("out-stale");
  // What kill -9 leaves: a temporary of a process that is gone (pid 2^22 + 1 is above any
  // pid_max Linux allows by default, so no process has it).
  const std::string stale = dir + "/.o.csv.driftflow-tmp.4194305.AbCdEf";
  const std::string other = dir + "/.other.csv.driftflow-tmp.4194305.AbCdEf";
  test::write_file(stale, "half a result");
  test::write_file(other, "another output's");
  const test::Run r =
      test::driftflow("filter '" + kMpu + "' --columns gx_lsb --method ar1-kf --quiet --output '" +
                      dir + "/o.csv'");
  REQUIRE(r.status == 0);
  CHECK_FALSE(fs::exists(stale));
  CHECK(fs::exists(other));  // not this path's: left alone
}

TEST_CASE("output fault: an output name of 250 characters is written, a name ending in / refused") {
  const std::string dir = test::temp_dir("out-long");
  const std::string name = std::string(246, 'n') + ".csv";
  const test::Run r =
      test::driftflow("filter '" + kMpu + "' --columns gx_lsb --method ar1-kf --quiet --output '" +
                      dir + "/" + name + "'");
  CHECK(r.status == 0);
  CHECK(names_in(dir) == std::vector<std::string>{name});
  const test::Run slash =
      test::driftflow("filter '" + kMpu + "' --columns gx_lsb --quiet --output '" + dir + "/sub/'");
  CHECK(slash.status == 2);
  CHECK(slash.err.find("ends in '/'") != std::string::npos);
}

TEST_CASE("output fault: a device name that would lead out of the output folder is refused") {
  const std::string dir = test::temp_dir("out-dotdot");
  // A file named "...csv" has the stem "..": {device} must not become a way up.
  fs::copy_file(kMpu, dir + "/...csv");
  test::write_file(dir + "/p.yaml",
                   "pipeline: up\nprior: 2000\nsources:\n  - {type: file, path: '...csv', columns: "
                   "[gx_lsb]}\nsinks:\n  - {type: csv, path: \"out/{device}/x.csv\"}\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("the device name '..' is '..'") != std::string::npos);
  CHECK_FALSE(fs::exists(dir + "/x.csv"));
  CHECK_FALSE(fs::exists(dir + "/out"));
}

TEST_CASE("output fault: --save-model naming a file is refused before any work") {
  // Found at the first model, after the prior window, it once failed the run with the CSV and
  // the report already replaced.
  const std::string dir = test::temp_dir("out-save-file");
  test::write_file(dir + "/models", "not a folder\n");
  test::write_file(dir + "/o.csv", "an earlier result\n");
  const test::Run r = test::driftflow("filter '" + kMpu + "' --columns gx_lsb --output '" + dir +
                                      "/o.csv' --save-model '" + dir + "/models' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("model save: " + dir + "/models is not a folder") != std::string::npos);
  CHECK(test::read_file(dir + "/o.csv") == "an earlier result\n");
}

TEST_CASE(
    "output fault: an output where another output needs its folder is refused before any work") {
  // The report's folder named as the CSV: found at the end, the CSV was lost.
  const std::string dir = test::temp_dir("out-folder-clash"), in = mpu_head(dir, 3000);
  test::write_file(dir + "/p.yaml",
                   "pipeline: clash\nprior: 2000\nsources:\n  - {type: file, device: d, path: "
                   "short.csv, columns: [gx_lsb]}\nsinks:\n  - {type: csv, path: out/d.csv}\n  - "
                   "{type: report, path: out/d.csv}\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("p.yaml:7:5: sinks[1]: output ") != std::string::npos);
  CHECK(r.err.find("/report.json lies in ") != std::string::npos);
  CHECK_FALSE(fs::exists(dir + "/out"));
  // The other order: a folder named where a file goes.
  test::write_file(dir + "/q.yaml",
                   "pipeline: clash\nprior: 2000\nsources:\n  - {type: file, device: d, path: "
                   "short.csv, columns: [gx_lsb]}\nsinks:\n  - {type: report, path: out}\n  - "
                   "{type: csv, path: out}\n");
  const test::Run q = test::driftflow("run '" + dir + "/q.yaml' --quiet");
  CHECK(q.status == 2);
  CHECK(q.err.find("would be the folder of ") != std::string::npos);
}

TEST_CASE("output fault: an input that ends with its prior window commits nothing and says why") {
  // Exactly --n-min rows: the model is fitted at the last one, and no row is left to compensate.
  const std::string dir = test::temp_dir("out-exact-prior"), in = mpu_head(dir, 1000);
  test::write_file(dir + "/o.csv", "an earlier result\n");
  const test::Run r =
      test::driftflow("filter '" + in + "' --columns gx_lsb --n-min 1000 --output '" + dir +
                      "/o.csv' --report '" + dir + "/r.json' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("1000 data rows, not more than --n-min 1000: nothing would be compensated") !=
        std::string::npos);
  CHECK(test::read_file(dir + "/o.csv") == "an earlier result\n");
  CHECK_FALSE(fs::exists(dir + "/r.json"));
  // One row more is one row compensated: the run succeeds.
  const std::string longer = mpu_head(test::temp_dir("out-exact-prior-1"), 1001);
  CHECK(test::driftflow("filter '" + longer + "' --columns gx_lsb --n-min 1000 --output '" + dir +
                        "/o.csv' --quiet")
            .status == 0);
  CHECK(test::lines_of(test::read_file(dir + "/o.csv")).size() == 1002);
}
