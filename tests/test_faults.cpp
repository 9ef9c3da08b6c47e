// Faults as a user meets them, through the tool: for each, the exit status, the message, and
// which rows reached the output. Every row given is in the output, or counted and reported.
// The serial faults (a device that goes away, garbage bytes, an overlong line) are in
// test_serial.cpp; docs/RELIABILITY.md lists every fault and the test that tries it.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fcntl.h>
#include <filesystem>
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
using namespace std::chrono_literals;

namespace {

using test::kMpu;

using test::joined;

// The shipped MPU-6050 recording: its header and 9,986 rows (t_s, gx_lsb, gy_lsb, gz_lsb).
const std::vector<std::string>& mpu() {
  static const std::vector<std::string> lines = test::lines_of(test::read_file(kMpu));
  return lines;
}

std::vector<std::string> fields_of(const std::string& line) {
  std::vector<std::string> out;
  std::string f;
  std::stringstream ss(line);
  while (std::getline(ss, f, ',')) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// A filter run of `input` into dir/o.csv and dir/r.json with `extra` options.
test::Run filter(const std::string& dir, const std::string& input, const std::string& extra = "") {
  return test::driftflow("filter '" + input + "' --columns gx_lsb,gy_lsb,gz_lsb --output '" + dir +
                         "/o.csv' --report '" + dir + "/r.json' --quiet " + extra);
}

nlohmann::json report(const std::string& dir) {
  return nlohmann::json::parse(test::read_file(dir + "/r.json"));
}

// Every byte a terminal shows as text: nothing of a binary input reaches the message raw.
bool printable(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) {
    return c == '\n' || (static_cast<unsigned char>(c) >= 0x20 && c != 0x7F);
  });
}

void check_refused(const test::Run& r, const std::string& what, const std::string& dir) {
  CHECK(r.status == 2);
  CHECK(r.err.rfind("driftflow: error: ", 0) == 0);
  CHECK(r.err.find(what) != std::string::npos);
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(fs::is_empty(dir));  // no output, and no temporary left behind
}

}  // namespace

TEST_CASE("fault: an empty file") {
  const std::string dir = test::temp_dir("fault-empty"),
                    in = test::temp_dir("fault-empty-in") + "/in.csv";
  test::write_file(in, "");
  check_refused(filter(dir, in), in + ": the file is empty (no header line)", dir);
}

TEST_CASE("fault: a header only") {
  const std::string dir = test::temp_dir("fault-header"),
                    in = test::temp_dir("fault-header-in") + "/in.csv";
  test::write_file(in, mpu()[0] + "\n");
  check_refused(filter(dir, in), in + ": 0 data rows; the method needs more than 500", dir);
}

TEST_CASE("fault: binary garbage, whole or after a good header") {
  const std::string dir = test::temp_dir("fault-garbage"),
                    in = test::temp_dir("fault-garbage-in") + "/in.csv";
  test::Noise noise(7);
  std::string bytes(1 << 16, '\0');
  // Through unsigned char: a double above 127 cast to a signed char is undefined behaviour.
  for (char& c : bytes) c = static_cast<char>(static_cast<unsigned char>(noise.uniform() * 256));
  test::write_file(in, bytes);
  test::Run r = filter(dir, in);
  check_refused(r, "this does not look like a CSV file", dir);
  CHECK(printable(r.err));
  CHECK(r.err.size() < 300);

  // A good header, then garbage: the first bad cell is named, shown escaped and cut short.
  test::write_file(in, mpu()[0] + "\n" + bytes);
  r = filter(dir, in);
  check_refused(r, "inside the prior window", dir);
  CHECK(r.err.find(in + ":2:") != std::string::npos);
  CHECK(printable(r.err));
  CHECK(r.err.size() < 400);
}

TEST_CASE("fault: a single line of 100 MB is read past, in bounded memory") {
  const std::string dir = test::temp_dir("fault-long-line"),
                    in = test::temp_dir("fault-long-line-in") + "/in.csv";
  {
    std::string text = mpu()[0] + "\n";
    text.append(100'000'000, '7');
    test::write_file(in, text);
  }
  test::Process p({"filter", in, "--columns", "gx_lsb", "--output", dir + "/o.csv"});
  CHECK(p.wait() == 2);
  const std::string err = p.err();
  CHECK(err.find(in + ":2: column 'gx_lsb': the line is 100000000 bytes long, longer than any "
                      "row can be (1048576 bytes) inside the prior window") != std::string::npos);
  CHECK(err.size() < 400);
  CHECK(fs::is_empty(dir));
#if !defined(DRIFTFLOW_SANITIZED)
  // Never the whole line in memory: the tool's own size, not 100 MB more.
  CHECK(p.max_rss_kb() < 64 * 1024);
#endif

  // After the prior window an overlong line is a bad row: held, counted, its line reported.
  std::vector<std::string> lines = mpu();
  lines[6001] = "60.00," + std::string(3'000'000, '9') + ",1,2";
  test::write_file(in, joined(lines));
  const test::Run r = filter(dir, in);
  CHECK(r.status == 0);
  const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
  REQUIRE(out.size() == lines.size());
  CHECK(out[6001].rfind(",,,,", 0) == 0);  // its input fields are empty; its outputs are there
  CHECK(fields_of(out[6001]).size() == 7);
  const auto j = report(dir);
  for (const char* lane : {"gx_lsb", "gy_lsb", "gz_lsb"}) {
    CHECK(j[lane]["bad_rows"] == 1);
    CHECK(j[lane]["first_bad_rows"] == nlohmann::json::array({6002}));
    CHECK(j[lane]["n_rows"] == lines.size() - 1);
  }
}

TEST_CASE("fault: NaN and Inf bursts after the prior window are held, predicted or skipped") {
  const std::string dir = test::temp_dir("fault-nan-burst"),
                    in = test::temp_dir("fault-nan-burst-in") + "/in.csv";
  std::vector<std::string> lines = mpu();
  std::vector<std::size_t> bad;  // line indices (0 = header) whose gx is not finite
  for (std::size_t i = 6000; i < 6100; ++i) bad.push_back(i);
  for (std::size_t i = 7000; i < 7020; ++i) bad.push_back(i);
  for (std::size_t i : bad) {
    auto f = fields_of(lines[i]);
    f[1] = i < 7000 ? "nan" : (i % 2 ? "inf" : "-Infinity");
    lines[i] = f[0] + "," + f[1] + "," + f[2] + "," + f[3];
  }
  test::write_file(in, joined(lines));

  SUBCASE("hold (the default): the last good value stands in, flagged and counted") {
    const test::Run r =
        test::driftflow("filter '" + in + "' --columns gx_lsb,gy_lsb,gz_lsb --output '" + dir +
                        "/o.csv' --report '" + dir + "/r.json'");
    CHECK(r.status == 0);
    CHECK(r.out.find("120 held at the last good value") != std::string::npos);
    const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
    REQUIRE(out.size() == lines.size());
    for (std::size_t i = 1; i < out.size(); ++i) {
      REQUIRE(std::isfinite(std::stod(fields_of(out[i])[4])));
    }
    const auto j = report(dir);
    CHECK(j["gx_lsb"]["bad_rows"] == 120);
    CHECK(j["gx_lsb"]["n_held"] == 120);
    CHECK(j["gx_lsb"]["first_bad_rows"][0] == 6001);  // file lines: the header is line 1
    CHECK(j["gy_lsb"]["bad_rows"] == 0);
  }
  SUBCASE("predict: the filter advances on its prediction, the output is nan") {
    const test::Run r = filter(dir, in, "--bad-rows predict");
    CHECK(r.status == 0);
    const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
    REQUIRE(out.size() == lines.size());
    for (std::size_t i = 1; i < out.size(); ++i) {
      const bool is_bad = std::find(bad.begin(), bad.end(), i) != bad.end();
      REQUIRE((fields_of(out[i])[4] == "nan") == is_bad);
    }
    CHECK(report(dir)["gx_lsb"]["n_missing"] == 120);
  }
  SUBCASE("skip: the sample is left out of the lane, its output cell empty") {
    const test::Run r = filter(dir, in, "--bad-rows skip");
    CHECK(r.status == 0);
    const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
    REQUIRE(out.size() == lines.size());
    for (std::size_t i : bad) REQUIRE(fields_of(out[i])[4].empty());
    CHECK(report(dir)["gx_lsb"]["n_skipped"] == 120);
  }
}

TEST_CASE("fault: a column vanishing mid-file makes bad rows, each kept and counted") {
  const std::string dir = test::temp_dir("fault-vanish"),
                    in = test::temp_dir("fault-vanish-in") + "/in.csv";
  std::vector<std::string> lines = mpu();
  for (std::size_t i = 8000; i < lines.size(); ++i) lines[i].resize(lines[i].rfind(','));
  test::write_file(in, joined(lines));
  const test::Run r = filter(dir, in);
  CHECK(r.status == 0);
  const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
  REQUIRE(out.size() == lines.size());
  CHECK(fields_of(out.back()).size() == 7);  // padded back to the header's width
  const auto j = report(dir);
  for (const char* lane : {"gx_lsb", "gy_lsb", "gz_lsb"}) {
    CHECK(j[lane]["bad_rows"] == lines.size() - 8000);  // a short row is bad for every lane
    CHECK(j[lane]["first_bad_rows"][0] == 8001);
  }
}

TEST_CASE("fault: a file truncated mid-row keeps every row, the cut one counted") {
  const std::string dir = test::temp_dir("fault-truncated"),
                    in = test::temp_dir("fault-truncated-in") + "/in.csv";
  std::vector<std::string> lines = mpu();
  lines.back() = lines.back().substr(0, lines.back().find(',') + 3);  // "99.86,-4": no newline
  std::string text = joined(lines);
  text.pop_back();
  test::write_file(in, text);
  const test::Run r = filter(dir, in);
  CHECK(r.status == 0);
  const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
  REQUIRE(out.size() == lines.size());
  CHECK(out.back().rfind(lines.back() + ",,,", 0) == 0);
  const auto j = report(dir);
  CHECK(j["gx_lsb"]["bad_rows"] == 1);
  CHECK(j["gx_lsb"]["first_bad_rows"] == nlohmann::json::array({lines.size()}));
}

TEST_CASE("fault: time stamps that go backwards are counted, the rows are kept") {
  const std::string dir = test::temp_dir("fault-time"),
                    in = test::temp_dir("fault-time-in") + "/in.csv";
  std::vector<std::string> lines = mpu();
  for (std::size_t i : {6000, 7000}) {
    auto f = fields_of(lines[i]);
    lines[i] = "1.00," + f[1] + "," + f[2] + "," + f[3];
  }
  test::write_file(in, joined(lines));
  const test::Run r = filter(dir, in);
  CHECK(r.status == 0);
  CHECK(test::lines_of(test::read_file(dir + "/o.csv")).size() == lines.size());
  const auto j = report(dir);
  CHECK(j["gx_lsb"]["time_backwards"] == 2);
  CHECK(j["gx_lsb"]["time_jumps"] == 0);  // the step back to the sequence is not a jump
  CHECK(j["gx_lsb"]["faults"]["first_time_faults"] == nlohmann::json::array({6001, 7001}));
}

TEST_CASE("fault: a file that grows while it is read, through a pipe as tail -f gives it") {
  const std::string dir = test::temp_dir("fault-growing"), fifo = dir + "-fifo";
  fs::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  test::Process p(
      {"filter", fifo, "--columns", "gx_lsb,gy_lsb,gz_lsb", "--output", dir + "/o.csv", "--quiet"});
  const int fd = ::open(fifo.c_str(), O_WRONLY);
  REQUIRE(fd >= 0);
  // Pieces of 997 bytes, so rows are cut anywhere, with pauses as a logger's writes have.
  const std::string text = joined(mpu());
  for (std::size_t at = 0; at < text.size(); at += 997) {
    const std::string piece = text.substr(at, 997);
    REQUIRE(::write(fd, piece.data(), piece.size()) == static_cast<ssize_t>(piece.size()));
    if (at % (997 * 40) == 0) std::this_thread::sleep_for(10ms);
  }
  ::close(fd);
  CHECK(p.wait() == 0);
  // The same output as from the whole file.
  const std::string whole = test::temp_dir("fault-growing-whole");
  CHECK(test::driftflow("filter '" + kMpu + "' --columns gx_lsb,gy_lsb,gz_lsb --output '" + whole +
                        "/o.csv' --quiet")
            .status == 0);
  CHECK(test::read_file(dir + "/o.csv") == test::read_file(whole + "/o.csv"));
  fs::remove(fifo);
}

TEST_CASE("fault: the input is a pipe named /dev/stdin, as after tail -F log.csv |") {
  // /dev/stdin leads to "pipe:[N]", which is no path: the check that no output is an input
  // once threw a filesystem error for it.
  const std::string dir = test::temp_dir("fault-stdin"),
                    whole = test::temp_dir("fault-stdin-whole");
  const test::Run r = test::driftflow("filter /dev/stdin --columns gx_lsb --output '" + dir +
                                      "/o.csv' --quiet < '" + kMpu + "'");
  CHECK(r.status == 0);
  CHECK(r.err.empty());
  REQUIRE(test::driftflow("filter '" + kMpu + "' --columns gx_lsb --output '" + whole +
                          "/o.csv' --quiet")
              .status == 0);
  CHECK(test::read_file(dir + "/o.csv") == test::read_file(whole + "/o.csv"));
}

TEST_CASE("fault: SIGINT or SIGTERM mid-run writes what was computed and says what was not") {
  for (const int sig : {SIGINT, SIGTERM}) {
    CAPTURE(sig);
    const std::string dir = test::temp_dir("fault-signal"), fifo = dir + "-fifo";
    fs::remove(fifo);
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    // tau and m given: no C-C fit, so that the lane is past its prior window when the signal
    // comes, even under ThreadSanitizer (where a fit takes some 8 s; a run stopped inside the
    // prior window commits nothing, the test below).
    test::Process p({"filter", fifo, "--columns", "gx_lsb", "--tau", "2", "--m", "3", "--output",
                     dir + "/o.csv", "--report", dir + "/r.json", "--quiet"});
    const int fd = ::open(fifo.c_str(), O_WRONLY);
    REQUIRE(fd >= 0);
    // 7,000 rows, then the writer stays: the tool waits for more when the signal comes.
    const std::vector<std::string> part(mpu().begin(), mpu().begin() + 7001);
    const std::string text = joined(part);
    REQUIRE(::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()));
    std::this_thread::sleep_for(4000ms);
    p.signal(sig);
    const int status = p.wait();
    ::close(fd);
    CHECK(status == 128 + sig);
    const std::string err = p.err();
    CHECK(err.find("driftflow: stopped by a signal; what was computed is written") !=
          std::string::npos);
    // Every row read is in the output, or named as not written.
    const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
    const auto j = report(dir);
    CHECK(j["gx_lsb"]["status"] == "interrupted");
    const std::size_t written = out.size() - 1;
    CHECK(j["gx_lsb"]["n_rows"] == written);
    if (written < 7000) {
      CHECK(err.find(std::to_string(7000 - written) +
                     " of the 7000 rows read are not in the output: the run ended before they "
                     "were written") != std::string::npos);
    }
    // What was written is what an uninterrupted run of the same rows gives.
    const std::string whole = test::temp_dir("fault-signal-whole"), in = whole + "/in.csv";
    test::write_file(in, text);
    REQUIRE(test::driftflow("filter '" + in + "' --columns gx_lsb --tau 2 --m 3 --output '" +
                            whole + "/o.csv' --quiet")
                .status == 0);
    const auto ref = test::lines_of(test::read_file(whole + "/o.csv"));
    REQUIRE(out.size() <= ref.size());
    CHECK(std::equal(out.begin(), out.end(), ref.begin()));
    fs::remove(fifo);
  }
}

TEST_CASE("fault: SIGINT inside the prior window commits nothing and keeps an earlier result") {
  // 1,000 rows of a prior window of 5,000, then the signal: no lane got past its window, so the
  // CSV would be the input copied and the report a run of nothing.
  const std::string dir = test::temp_dir("fault-signal-prior"), fifo = dir + "-fifo";
  fs::remove(fifo);
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  test::write_file(dir + "/o.csv", "an earlier result\n");
  test::Process p({"filter", fifo, "--columns", "gx_lsb", "--output", dir + "/o.csv", "--report",
                   dir + "/r.json", "--quiet"});
  const int fd = ::open(fifo.c_str(), O_WRONLY);
  REQUIRE(fd >= 0);
  const std::string text = joined(std::vector<std::string>(mpu().begin(), mpu().begin() + 1001));
  REQUIRE(::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()));
  std::this_thread::sleep_for(1000ms);
  p.signal(SIGINT);
  const int status = p.wait();
  ::close(fd);
  CHECK(status == 128 + SIGINT);
  CHECK(p.err().find("stopped by a signal before any lane got past its prior window: nothing was "
                     "compensated, so no output was written") != std::string::npos);
  CHECK(test::read_file(dir + "/o.csv") == "an earlier result\n");
  CHECK_FALSE(fs::exists(dir + "/r.json"));
  fs::remove(fifo);
}

TEST_CASE("fault: the output device is full (/dev/full)") {
  if (!fs::exists("/dev/full")) {
    MESSAGE("SKIPPED: this system has no /dev/full");
    return;
  }
  const test::Run r = test::driftflow("filter '" + kMpu + "' --columns gx_lsb --output /dev/full");
  CHECK(r.status == 1);  // the environment failed, not the input
  CHECK(r.err == "driftflow: error: cannot write /dev/full: No space left on device\n");
}

TEST_CASE("fault: a disk that fills mid-file leaves nothing under the final name") {
  // A file size limit stands in for the full disk: writes past it fail (EFBIG) as they would
  // with ENOSPC, without a disk to fill.
  const std::string dir = test::temp_dir("fault-disk-limit");
  const test::Run r = test::driftflow(
      "filter '" + kMpu + "' --columns gx_lsb,gy_lsb,gz_lsb --output '" + dir + "/o.csv'",
      "ulimit -f 64; trap '' XFSZ;");
  CHECK(r.status == 1);
  CHECK(r.err.rfind("driftflow: error: ", 0) == 0);
  CHECK(r.err.find("cannot write " + dir + "/o.csv: File too large") != std::string::npos);
  CHECK(r.err.find("File too large") != std::string::npos);
  CHECK(fs::is_empty(dir));  // neither the file nor its temporary
}

TEST_CASE("fault: a stage that throws on one lane stops the run, naming lane, stage and sample") {
  const std::string dir = test::temp_dir("fault-stage-throws");
  std::string csv = "t_s,x,y\n";
  for (int i = 0; i < 4000; ++i) {
    csv += std::to_string(i) + "," + std::to_string(i % 7) + "," +
           std::to_string(i == 3000 ? 999 : i % 5) + "\n";
  }
  test::write_file(dir + "/d.csv", csv);
  // Chunks of 500 rows (1,000 samples over 2 lanes); the stage throws on lane y only, where
  // its value is above 100: at sample 3000.
  test::write_file(dir + "/p.yaml",
                   "pipeline: p\nprior: 500\nchunk_samples: 1000\nplugins: [\"" +
                       std::string(test::built::test_plugin_dir) +
                       "/libtest_plugin_alpha.so\"]\n"
                       "sources: [{type: file, path: d.csv, device: dev}]\n"
                       "stages: [{type: test.throws_alpha, at: 3000, above: 100}]\n"
                       "sinks: [{type: csv, path: o.csv}, {type: report, path: "
                       "rep}]\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("lane dev.y: stage test.throws_alpha (plugin alpha 1.0.0, ") !=
        std::string::npos);
  CHECK(r.err.find("the test stage gives up (sample 3000, line 3002)") != std::string::npos);
  // The output is every chunk before the failing one, as the rows were given.
  const auto out = test::lines_of(test::read_file(dir + "/o.csv"));
  const auto in = test::lines_of(csv);
  REQUIRE(out.size() == 3001);
  for (std::size_t i = 1; i < out.size(); ++i) REQUIRE(out[i].rfind(in[i] + ",", 0) == 0);
  const auto j = nlohmann::json::parse(test::read_file(dir + "/rep/report.json"));
  CHECK(j["status"] == "failed");
  CHECK(j["sources"][0]["rows"] == 3000);
  // Rows read beyond the failure, if any, are counted in the report and the message.
  const std::uint64_t read = j["sources"][0]["rows_read"];
  CHECK(read >= 3500);
  CHECK(r.err.find(std::to_string(read - 3000) + " of the " + std::to_string(read) +
                   " rows read are not in the output") != std::string::npos);
}
