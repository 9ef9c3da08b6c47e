// Faults of the input after the prior window, through the tool: a value no filter can take, a
// failing row soon after the prior window, a malformed quote, old Mac line ends. Every row is
// in the output or counted, and the counts in the messages are true. docs/RELIABILITY.md lists
// each case with its test.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <string>
#include <sys/stat.h>
#include <thread>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

using test::kMpu;

std::vector<std::string> mpu_lines() {
  return test::lines_of(test::read_file(kMpu));
}

using test::joined;

// Line `line` (1-based, the header is line 1) with its second field (gx_lsb) set to `cell`.
void set_gx(std::vector<std::string>& lines, std::size_t line, const std::string& cell) {
  std::string& l = lines[line - 1];
  const std::size_t a = l.find(','), b = l.find(',', a + 1);
  l.replace(a + 1, b - a - 1, cell);
}

// `rows` rows of three noisy columns at 100 Hz (t_s, x, y, z), deterministic.
std::vector<std::string> noise_lines(std::size_t rows) {
  test::Noise n(7);
  std::vector<std::string> lines{"t_s,x,y,z"};
  for (std::size_t i = 0; i < rows; ++i) {
    lines.push_back(std::to_string(static_cast<double>(i) * 0.01) + "," +
                    std::to_string(n.normal()) + "," + std::to_string(n.normal()) + "," +
                    std::to_string(n.normal()));
  }
  return lines;
}

// The report's object for `column` (the layout of filter --report: one object per column).
nlohmann::json lane_report(const std::string& path, const std::string& column) {
  const nlohmann::json j = nlohmann::json::parse(test::read_file(path));
  REQUIRE(j.contains(column));
  return j[column];
}

// The values of column `k` (0-based) of a CSV from line 2 on, "" for an empty cell.
std::vector<std::string> column_of(const std::string& path, std::size_t k) {
  std::vector<std::string> out;
  const std::vector<std::string> lines = test::lines_of(test::read_file(path));
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::size_t at = 0;
    for (std::size_t j = 0; j < k && at != std::string::npos; ++j) at = lines[i].find(',', at) + 1;
    out.push_back(lines[i].substr(at, lines[i].find(',', at) - at));
  }
  return out;
}

}  // namespace

TEST_CASE("input fault: huge finite cells are bad rows, and every later output stays finite") {
  const std::string dir = test::temp_dir("in-huge");
  std::vector<std::string> lines = mpu_lines();
  set_gx(lines, 6002, "1e10");
  set_gx(lines, 7002, "1e300");
  set_gx(lines, 8002, "-1e308");
  test::write_file(dir + "/in.csv", joined(lines));
  for (const std::string mode : {"none", "sage_husa", "motion"}) {
    CAPTURE(mode);
    const test::Run r = test::driftflow(
        "filter '" + dir + "/in.csv' --columns gx_lsb --n-min 2000 --adaptive " + mode +
        " --output '" + dir + "/o.csv' --report '" + dir + "/r.json' --quiet");
    REQUIRE(r.status == 0);
    const std::vector<std::string> out = column_of(dir + "/o.csv", 4);
    REQUIRE(out.size() == 9986);
    std::size_t finite = 0;
    for (std::size_t i = 2000; i < out.size(); ++i) {
      const double v = std::stod(out[i]);
      if (std::isfinite(v) && std::fabs(v) < 1000) ++finite;  // the lane reads about -430
    }
    CHECK(finite == out.size() - 2000);
    const nlohmann::json lane = lane_report(dir + "/r.json", "gx_lsb");
    CHECK(lane["bad_rows"] == 3);
    CHECK(lane["first_bad_rows"] == nlohmann::json::array({6002, 7002, 8002}));
    CHECK(lane["comp_std"].is_number());
  }
}

TEST_CASE("input fault: a huge finite cell inside the prior window is named with its line") {
  // The one-pass clip widened its band to a 1e10 there, and the filter then output a constant
  // 2.7e6 for counts near -430, with status 0; a 1e300 overflowed the standard deviation.
  const std::string dir = test::temp_dir("in-huge-prior");
  for (const std::string cell : {"1e10", "1e300", "-1e308"}) {
    CAPTURE(cell);
    std::vector<std::string> lines = mpu_lines();
    set_gx(lines, 101, cell);
    test::write_file(dir + "/in.csv", joined(lines));
    test::write_file(dir + "/o.csv", "an earlier result\n");
    const test::Run r =
        test::driftflow("filter '" + dir + "/in.csv' --columns gx_lsb --n-min 500 " + "--output '" +
                        dir + "/o.csv' --quiet");
    CHECK(r.status == 2);
    CHECK(r.err.find("stage outlier_clip: prior sample 99 is ") != std::string::npos);
    CHECK(r.err.find("(sample 99, line 101)") != std::string::npos);
    CHECK(test::read_file(dir + "/o.csv") == "an earlier result\n");
  }
}

TEST_CASE("input fault: a value that overflows when divided by the scale is a bad row") {
  const std::string dir = test::temp_dir("in-scale");
  std::vector<std::string> lines = mpu_lines();
  set_gx(lines, 6002, "1e300");
  test::write_file(dir + "/in.csv", joined(lines));
  test::write_file(dir + "/p.yaml",
                   "pipeline: s\nprior: 2000\nsources:\n  - {type: file, device: d, path: in.csv, "
                   "columns: [gx_lsb], scale: 1e-12, bad_rows: fail}\nstages: [{type: ar1_kf}]\n"
                   "sinks:\n  - {type: csv, path: o.csv}\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("in.csv:6002:") != std::string::npos);
  CHECK(r.err.find("1e300 divided by the scale 1e-12 is not a finite number") != std::string::npos);
  // Every row before it is written.
  CHECK(test::lines_of(test::read_file(dir + "/o.csv")).size() == 6001);
}

TEST_CASE("input fault: a failing row soon after the prior window keeps every row before it") {
  const std::string dir = test::temp_dir("in-fail-early");
  std::vector<std::string> lines = noise_lines(100000);
  set_gx(lines, 12002, "oops");
  test::write_file(dir + "/in.csv", joined(lines));
  const test::Run r =
      test::driftflow("filter '" + dir + "/in.csv' --columns x,y,z --bad-rows fail --output '" +
                      dir + "/o.csv' --report '" + dir + "/r.json' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("in.csv:12002:") != std::string::npos);
  CHECK(r.err.find("(bad_rows: fail)") != std::string::npos);
  // The 12,000 rows before the failing one are all written: the message counts no loss.
  CHECK(r.err.find("not in the output") == std::string::npos);
  CHECK(test::lines_of(test::read_file(dir + "/o.csv")).size() == 12001);
  const nlohmann::json x = lane_report(dir + "/r.json", "x");
  CHECK(x["status"] == "failed");
  CHECK(x["error"].get<std::string>().find("in.csv:12002:") != std::string::npos);
  CHECK(x["n_rows"] == 12000);
}

TEST_CASE("input fault: a malformed quote after the prior window follows bad_rows") {
  const std::string dir = test::temp_dir("in-quote");
  struct Case {
    std::string cell;
    std::vector<int> bad_lines;
  };
  // Text after a closing quote; an unterminated quote; a quoted field holding a line break,
  // which makes two bad lines: one with an unterminated quote, one short row.
  for (const Case& c :
       std::vector<Case>{{"\"a\"b", {10002}}, {"\"1.5", {10002}}, {"\"1.5\n2\"", {10002, 10003}}}) {
    const std::string& bad = c.cell;
    CAPTURE(bad);
    // Row 10,000 is in the second chunk of 8,192 rows (two lanes): the 1,808 rows before it in
    // its chunk are what 0.1.0 lost.
    std::vector<std::string> lines = noise_lines(12000);
    set_gx(lines, 10002, bad);
    test::write_file(dir + "/in.csv", joined(lines));
    const std::size_t file_lines = test::lines_of(test::read_file(dir + "/in.csv")).size();
    for (const std::string policy : {"hold", "skip"}) {
      CAPTURE(policy);
      const test::Run r = test::driftflow(
          "filter '" + dir + "/in.csv' --columns x,y --n-min 2000 --bad-rows " + policy +
          " --output '" + dir + "/o.csv' --report '" + dir + "/r.json' --quiet");
      REQUIRE(r.status == 0);
      // Every line is a row of the output (a quoted field never spans lines).
      CHECK(test::lines_of(test::read_file(dir + "/o.csv")).size() == file_lines);
      for (const std::string lane : {"x", "y"}) {
        CHECK(lane_report(dir + "/r.json", lane)["bad_rows"] == c.bad_lines.size());
        CHECK(lane_report(dir + "/r.json", lane)["first_bad_rows"] == nlohmann::json(c.bad_lines));
      }
    }
    const test::Run f = test::driftflow(
        "filter '" + dir + "/in.csv' --columns x,y --n-min 2000 --bad-rows fail --output '" + dir +
        "/o.csv' --quiet");
    CHECK(f.status == 2);
    CHECK(f.err.find("in.csv:10002:") != std::string::npos);
    CHECK(f.err.find("not in the output") == std::string::npos);
    CHECK(test::lines_of(test::read_file(dir + "/o.csv")).size() == 10001);
  }
}

TEST_CASE("input fault: lines that end in CR alone are read as lines") {
  const std::string dir = test::temp_dir("in-cr");
  const std::vector<std::string> lines = mpu_lines();
  test::write_file(dir + "/lf.csv", joined(lines));
  test::write_file(dir + "/cr.csv", joined(lines, "\r"));
  for (const std::string name : {"lf", "cr"}) {
    const test::Run r = test::driftflow("filter '" + dir + "/" + name +
                                        ".csv' --columns gx_lsb --method ar1-kf --output '" + dir +
                                        "/" + name + "-o.csv' --quiet");
    REQUIRE(r.status == 0);
  }
  CHECK(test::read_file(dir + "/cr-o.csv") == test::read_file(dir + "/lf-o.csv"));
}

TEST_CASE("input fault: Ctrl-C or SIGTERM while waiting for the header is seen at once") {
  for (const int sig : {SIGINT, SIGTERM}) {
    CAPTURE(sig);
    const std::string dir = test::temp_dir("in-header-wait"), fifo = dir + "-fifo";
    fs::remove(fifo);
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    // No writer ever comes: the tool waits for the header when the signal comes.
    test::Process p({"filter", fifo, "--columns", "gx_lsb", "--output", dir + "/o.csv", "--quiet"});
    std::this_thread::sleep_for(500ms);
    p.signal(sig);
    // A tool that ignored the signal is killed after 10 s and fails the test.
    CHECK(p.wait_or_kill(10) == 128 + sig);
    CHECK(p.err().find("stopped by a signal before any row was read") != std::string::npos);
    CHECK(fs::is_empty(dir));
    fs::remove(fifo);
  }
}

TEST_CASE("input fault: /dev/zero as the input is refused after a bounded read") {
  const std::string dir = test::temp_dir("in-zero");
  // timeout: a tool that read for ever would fail the test, not hang it.
  const test::Run r = test::driftflow(
      "filter /dev/zero --columns x --output '" + dir + "/o.csv' --quiet", "timeout 60");
  CHECK(r.status == 2);
  CHECK(r.err.find("/dev/zero:1: the header line is") != std::string::npos);
  CHECK(r.err.find("this does not look like a CSV file") != std::string::npos);
  CHECK(fs::is_empty(dir));
}
