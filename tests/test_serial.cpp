// The serial source against a pseudo-terminal fed at a paced rate, through `driftflow run` and
// pipelines/serial_example.yaml, as a device on a cable would feed it.
#include <atomic>
#include <chrono>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <pty.h>
#include <signal.h>
#include <sstream>
#include <string>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <termios.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "support.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

// A pseudo-terminal standing for a device, reached through a link as /dev/serial/by-id gives
// one; "unplugging" closes it, "plugging in" opens a new one behind the same link.
//
// The test keeps a terminal end of its own open, never read: with it, what is written before
// the tool opens the port waits for the tool (with no terminal end open, the kernel may drop
// it), and drain() can see how much the tool has not read yet. Closing the device end throws
// away what the tool has not read, so a test drains before it unplugs: a fixed pause is not
// enough on a loaded machine, where the tool may be busy for seconds (a fit, a sanitizer).
class FakeDevice {
 public:
  explicit FakeDevice(std::string link) : link_(std::move(link)) { plug(); }
  ~FakeDevice() { unplug(); }

  void plug() {
    int slave = -1;
    char name[256];
    // Raw from the start: a cooked terminal would echo what is written back to this side, and
    // the echo, never read here, would stall it.
    termios raw{};
    ::cfmakeraw(&raw);
    REQUIRE(::openpty(&master_, &slave, name, &raw, nullptr) == 0);
    slave_ = slave;  // the tool opens its own; this one only counts what waits
    ::fcntl(slave_, F_SETFD, FD_CLOEXEC);
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
    ::fcntl(master_, F_SETFD, FD_CLOEXEC);  // a tool started later must not hold it open
    const std::string tmp = link_ + ".new";
    fs::remove(tmp);
    fs::create_symlink(name, tmp);
    fs::rename(tmp, link_);
  }
  // As udev does, the link goes with the device: left in place, it would name a terminal number
  // the kernel hands to the next pseudo-terminal opened, maybe another test's device.
  void unplug() {
    std::error_code ec;
    fs::remove(link_, ec);
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
    master_ = slave_ = -1;
  }
  // Waits until the tool has read everything written (at most 120 s); false if it did not.
  // What the device end writes reaches the terminal's queue a moment later (the kernel moves
  // it from a buffer of its own), so an empty queue counts only when it stays empty for 100 ms.
  bool drain() {
    const auto deadline = std::chrono::steady_clock::now() + 120s;
    auto empty_since = std::chrono::steady_clock::now();
    bool was_empty = false;
    while (std::chrono::steady_clock::now() < deadline) {
      int waiting = 0;
      if (::ioctl(slave_, FIONREAD, &waiting) != 0) return false;
      const auto now = std::chrono::steady_clock::now();
      if (waiting > 0) {
        was_empty = false;
      } else if (!was_empty) {
        was_empty = true;
        empty_since = now;
      } else if (now - empty_since >= 100ms) {
        return true;
      }
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }
  // Writes all of `s`, waiting while the terminal's buffer is full (the reader is slower), for
  // at most 120 s or until `cancel` is set. Returns false when it gave up. (No doctest assertion
  // here: a feeder thread calls it.)
  bool write(const std::string& s, const std::atomic<bool>* cancel = nullptr) {
    std::size_t done = 0;
    const auto deadline = std::chrono::steady_clock::now() + 120s;
    while (done < s.size()) {
      const ssize_t n = ::write(master_, s.data() + done, s.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EINTR) return false;
      if ((cancel && *cancel) || std::chrono::steady_clock::now() > deadline) return false;
      std::this_thread::sleep_for(1ms);
    }
    return true;
  }
  // Lines in batches of `batch` every `pause`, as a device sending at a fixed rate.
  void feed(const std::vector<std::string>& lines, std::size_t batch = 20,
            std::chrono::milliseconds pause = 5ms) {
    std::string chunk;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      chunk += lines[i] + "\r\n";
      if ((i + 1) % batch == 0 || i + 1 == lines.size()) {
        REQUIRE(write(chunk));
        chunk.clear();
        std::this_thread::sleep_for(pause);
      }
    }
  }

 private:
  std::string link_;
  int master_ = -1, slave_ = -1;
};

// The shipped MPU-6050 recording as a device would send it: "gx,gy,gz" in counts.
std::vector<std::string> mpu_lines(std::size_t n, std::size_t from = 0) {
  std::ifstream f(test::kMpu);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> out;
  for (std::size_t i = 0; std::getline(f, line) && out.size() < n; ++i) {
    if (i < from) continue;
    out.push_back(line.substr(line.find(',') + 1));
  }
  return out;
}

// The data rows of an output file, without the receive time a serial source puts first.
std::vector<std::string> data_lines(const std::string& csv) {
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);  // the header
  const bool rx = line.rfind("t_rx_s,", 0) == 0;
  std::vector<std::string> out;
  while (std::getline(f, line)) out.push_back(rx ? line.substr(line.find(',') + 1) : line);
  return out;
}

// The receive times of an output file, checked as a user would read them: the header names the
// column, every row has one, and they never go back (a steady clock from the port's opening).
std::vector<double> receive_times(const std::string& csv) {
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  REQUIRE(line == "t_rx_s,gx,gy,gz,gx_comp,gy_comp,gz_comp");
  std::vector<double> t;
  while (std::getline(f, line)) {
    t.push_back(std::stod(line.substr(0, line.find(','))));
    REQUIRE(t.back() >= 0);
    if (t.size() > 1) REQUIRE(t.back() >= t[t.size() - 2]);
  }
  return t;
}

std::vector<std::string> run_args(const std::string& dir, const std::string& link,
                                  const std::string& max_samples) {
  std::vector<std::string> a = {"run",
                                test::repo("pipelines/serial_example.yaml"),
                                "--quiet",
                                "--out",
                                dir,
                                "--set",
                                "sources[0].port=" + link,
                                "--set",
                                "prior=600",
                                "--set",
                                "stages[2].t_max=50",
                                "--set",
                                "sources[0].reopen_timeout=5"};
  if (!max_samples.empty()) {
    a.push_back("--set");
    a.push_back("sources[0].max_samples=" + max_samples);
  }
  return a;
}

// The output holds exactly these input lines, in order, each followed by its outputs.
void require_rows(const std::string& dir, const std::vector<std::string>& want) {
  const auto out = data_lines(dir + "/out/serial-example/imu7.csv");
  REQUIRE(out.size() == want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    INFO("output row ", i, ": '", out[i], "', input line '", want[i], "'");
    REQUIRE(out[i].rfind(want[i] + ",", 0) == 0);
  }
}

nlohmann::json report_of(const std::string& dir) {
  std::ifstream f(dir + "/out/serial-example/report.json");
  return nlohmann::json::parse(f);
}

}  // namespace

TEST_CASE("serial: paced lines, a cut line, garbage bytes and an overlong line") {
  const std::string dir = test::temp_dir("serial-basic");
  FakeDevice dev(dir + "/ttyIMU");
  REQUIRE(
      dev.write("3,-12"));  // the device was mid-line when the port opened: this line is dropped
  test::Process p(run_args(dir, dir + "/ttyIMU", "1000"));
  std::this_thread::sleep_for(300ms);  // the port is open
  std::vector<std::string> lines = mpu_lines(1000);
  std::vector<std::string> fed = lines;
  fed.insert(fed.begin() + 100, "-430,14");                                    // cut mid-sample
  fed.insert(fed.begin() + 200, std::string("\x01\x7f\xfe\xff garbage", 12));  // noise bytes
  fed.insert(fed.begin() + 300, std::string(6000, '7'));  // far longer than any line
  fed.insert(fed.begin() + 400, "1,2,abc");               // not a number
  REQUIRE(dev.write(",7\n"));                             // ends the partial line above
  dev.feed(fed);
  REQUIRE(p.wait_or_kill(300) == 0);  // a run that never ends is killed
  // Every good line is in the output, in order; nothing else is.
  const auto out = data_lines(dir + "/out/serial-example/imu7.csv");
  REQUIRE(out.size() == lines.size());
  for (std::size_t i = 0; i < lines.size(); ++i) REQUIRE(out[i].rfind(lines[i] + ",", 0) == 0);
  const auto t = receive_times(dir + "/out/serial-example/imu7.csv");
  REQUIRE(t.size() == lines.size());
  CHECK(t.back() > t.front());  // fed over some 50 batches 5 ms apart
  const auto j = report_of(dir);
  CHECK(j["status"] == "complete");
  CHECK(j["sources"][0]["faults"]["garbage_lines"] == 4);
  CHECK(j["sources"][0]["faults"]["dropped_lines"] == 1);  // "3,-12,7", begun before the open
  CHECK(j["lanes"]["imu7.gx"]["n_prior"] == 600);
  CHECK(j["lanes"]["imu7.gx"]["comp_std"].get<double>() <
        j["lanes"]["imu7.gx"]["raw_std"].get<double>());
}

TEST_CASE("serial: the device goes away and comes back, the lanes' filters go on") {
  const std::string dir = test::temp_dir("serial-reopen");
  FakeDevice dev(dir + "/ttyIMU");
  test::Process p(run_args(dir, dir + "/ttyIMU", "1199"));
  std::this_thread::sleep_for(300ms);
  REQUIRE(dev.write("\n"));  // a first, empty line to drop
  dev.feed(mpu_lines(500));
  REQUIRE(dev.drain());
  dev.unplug();  // the cable is pulled
  std::this_thread::sleep_for(500ms);
  dev.plug();                          // and put back
  std::this_thread::sleep_for(300ms);  // the source finds it again
  REQUIRE(dev.write("\n"));
  dev.feed(mpu_lines(699, 500));
  REQUIRE(p.wait_or_kill(300) == 0);  // a run that never ends is killed
  require_rows(dir, mpu_lines(1199));
  const auto j = report_of(dir);
  CHECK(j["sources"][0]["faults"]["reopens"] == 1);
  // Unplugged for 500 ms: the receive times and the report show the gap in real time.
  CHECK(j["sources"][0]["faults"]["away_s"].get<double>() >= 0.45);
  const auto t = receive_times(dir + "/out/serial-example/imu7.csv");
  CHECK(t[500] - t[499] >= 0.45);
  // The prior window spans the gap: one fit, not a restart after the device came back.
  CHECK(j["lanes"]["imu7.gx"]["n_prior"] == 600);
  CHECK(j["lanes"]["imu7.gx"]["n_evaluated"] == 599);
}

TEST_CASE("serial: a line may end with \\n\\r or a lone \\r, as some devices send them") {
  // Once every line of such a device was garbage ("\\n\\r": the next line began with '\\r'), or
  // two lines ran into one (a lone '\\r').
  const std::string dir = test::temp_dir("serial-line-ends");
  FakeDevice dev(dir + "/ttyIMU");
  test::Process p(run_args(dir, dir + "/ttyIMU", "700"));
  std::this_thread::sleep_for(300ms);
  const std::vector<std::string> lines = mpu_lines(700);
  std::string text = "\n";  // ends the line the port may have opened inside
  for (std::size_t i = 0; i < lines.size(); ++i) text += lines[i] + (i % 2 ? "\n\r" : "\r");
  REQUIRE(dev.write(text));
  REQUIRE(p.wait_or_kill(300) == 0);
  require_rows(dir, lines);
  const auto j = report_of(dir);
  CHECK(j["sources"][0]["faults"]["garbage_lines"] == 0);
}

TEST_CASE("serial: a device gone for good ends the run with its time away counted") {
  // It once ended as if the input were over: away_s 0, lost_samples 0, nothing said.
  const std::string dir = test::temp_dir("serial-gone");
  FakeDevice dev(dir + "/ttyIMU");
  auto args = run_args(dir, dir + "/ttyIMU", "");
  args.push_back("--set");
  args.push_back("sources[0].reopen_timeout=1");
  test::Process p(args);
  std::this_thread::sleep_for(300ms);
  REQUIRE(dev.write("\n"));
  dev.feed(mpu_lines(700));
  REQUIRE(dev.drain());
  std::this_thread::sleep_for(300ms);
  dev.unplug();
  REQUIRE(p.wait_or_kill(120) == 0);
  const auto faults = report_of(dir)["sources"][0]["faults"];
  CHECK(faults["away_s"].get<double>() >= 1.0);
  CHECK(faults["lost_samples"].get<std::uint64_t>() >= 90);  // 1 s at 100 Hz, from rate: 100
}

TEST_CASE("serial: the device goes away mid-line, both halves are dropped, counted") {
  const std::string dir = test::temp_dir("serial-cut");
  FakeDevice dev(dir + "/ttyIMU");
  test::Process p(run_args(dir, dir + "/ttyIMU", "1199"));
  std::this_thread::sleep_for(300ms);
  REQUIRE(dev.write("\n"));
  dev.feed(mpu_lines(500));
  REQUIRE(dev.write("-43"));  // the start of a line, and the cable is pulled
  REQUIRE(dev.drain());
  dev.unplug();
  std::this_thread::sleep_for(500ms);
  dev.plug();
  std::this_thread::sleep_for(300ms);
  REQUIRE(dev.write("0,17\n"));  // the end of a line, as the device came back
  dev.feed(mpu_lines(699, 500));
  REQUIRE(p.wait_or_kill(300) == 0);  // a run that never ends is killed
  // Neither half is glued to the other or to a good line: every good line is there, in order.
  require_rows(dir, mpu_lines(1199));
  const auto j = report_of(dir);
  CHECK(j["sources"][0]["faults"]["reopens"] == 1);
  CHECK(j["sources"][0]["faults"]["dropped_lines"] == 2);
  CHECK(j["sources"][0]["faults"]["garbage_lines"] == 0);
}

TEST_CASE("serial: Ctrl-C stops cleanly and keeps what was computed") {
  const std::string dir = test::temp_dir("serial-sigint");
  FakeDevice dev(dir + "/ttyIMU");
  test::Process p(run_args(dir, dir + "/ttyIMU", ""));
  std::this_thread::sleep_for(300ms);
  REQUIRE(dev.write("\n"));
  std::atomic<bool> done{false};
  std::thread feeder([&] {
    const auto lines = mpu_lines(9000);
    for (std::size_t i = 0; i < lines.size() && !done; i += 20) {
      std::string chunk;
      for (std::size_t k = i; k < i + 20 && k < lines.size(); ++k) chunk += lines[k] + "\n";
      if (!dev.write(chunk, &done)) break;
      std::this_thread::sleep_for(5ms);
    }
  });
  // Wait until the output shows rows after the prior window, then interrupt.
  const std::string csv = dir + "/out/serial-example/imu7.csv";
  for (int i = 0; i < 2400 && data_lines(csv).size() < 1000; ++i) std::this_thread::sleep_for(50ms);
  p.signal(SIGINT);
  const int status = p.wait_or_kill(300);
  done = true;
  feeder.join();
  CHECK(status == 128 + SIGINT);
  CHECK(p.err().find("stopped by a signal; what was computed is written") != std::string::npos);
  const auto out = data_lines(csv);
  CHECK(out.size() >= 1000);
  for (const std::string& line : out) {  // complete rows only: 3 inputs and 3 outputs
    REQUIRE(std::count(line.begin(), line.end(), ',') == 5);
  }
  const auto j = report_of(dir);
  CHECK(j["status"] == "interrupted");
  CHECK(j["sources"][0]["rows"] == out.size());
}

TEST_CASE("progress: a line on a terminal, cleared at the end") {
  // The tool's stderr is a pseudo-terminal here, as when a user runs it in one.
  const std::string dir = test::temp_dir("progress-tty");
  {
    std::ofstream f(dir + "/d.csv");
    f << "t_s,x,y\n";
    test::Noise noise(13);
    for (int i = 0; i < 300000; ++i)
      f << i * 0.01 << ',' << noise.normal() << ',' << noise.normal() << '\n';
  }
  test::write_file(dir + "/p.yaml", R"(pipeline: tty
prior: 1000
sources: [{type: file, path: d.csv}]
stages: [{type: outlier_clip}, {type: normalise}, {type: neighbours, tau: 2, m: 2},
         {type: akf, adaptive: motion}]
sinks: [{type: csv, path: "out/{device}.csv"}]
)");
  // adaptive: motion runs the Kalman step on every sample, so that the run lasts long enough
  // for the display to show (the default, rest_level, is many times faster).
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);  // stdout away: only stderr is the terminal
    const std::string p = dir + "/p.yaml";
    const std::string tool = test::cli();
    ::execl(tool.c_str(), tool.c_str(), "run", p.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::string seen;
  char buf[4096];
  while (true) {
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO once the tool has exited
    seen.append(buf, static_cast<std::size_t>(n));
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(master);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(seen.find("run tty: ") != std::string::npos);
  CHECK(seen.find("samples/s") != std::string::npos);
  CHECK(seen.find("s left") != std::string::npos);  // a file: its time left is known
  CHECK(seen.size() >= 4);
  CHECK(seen.substr(seen.size() - 4) == "\r\033[K");  // the line is cleared at the end
}

TEST_CASE("serial: max_samples is exact, whatever arrives in one read") {
  const std::string dir = test::temp_dir("serial-burst");
  FakeDevice dev(dir + "/ttyIMU");
  test::Process p(run_args(dir, dir + "/ttyIMU", "650"));
  std::this_thread::sleep_for(300ms);
  REQUIRE(dev.write("\n"));
  dev.feed(mpu_lines(1000), 500, 1ms);  // bursts far larger than a line
  REQUIRE(p.wait_or_kill(300) == 0);    // a run that never ends is killed
  CHECK(data_lines(dir + "/out/serial-example/imu7.csv").size() == 650);
}

TEST_CASE("serial: a regular file as the port is read once, to its end") {
  const std::string dir = test::temp_dir("serial-file");
  std::string text;
  for (const std::string& l : mpu_lines(900)) text += l + "\n";
  text.pop_back();  // the end of the file ends the last line
  test::write_file(dir + "/lines.txt", text);
  auto args = run_args(dir, dir + "/lines.txt", "");
  test::Process p(args);
  REQUIRE(p.wait_or_kill(300) == 0);  // a run that never ends is killed
  const auto out = data_lines(dir + "/out/serial-example/imu7.csv");
  CHECK(out.size() == 900);  // every line, the first too (a file starts at a line's start)
  CHECK(report_of(dir)["sources"][0]["faults"]["reopens"] == 0);
}

TEST_CASE("serial: a FIFO as the port ends when its writer closes, its last line parsed") {
  const std::string dir = test::temp_dir("serial-fifo"), fifo = dir + "/port";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  const std::vector<std::string> lines = mpu_lines(900);
  test::Process p(run_args(dir, fifo, ""));
  {
    const int fd = ::open(fifo.c_str(), O_WRONLY);  // waits for the tool to open its end
    REQUIRE(fd >= 0);
    std::string text;
    for (const std::string& l : lines) text += l + "\n";
    text.pop_back();  // the last line has no newline: the writer's close ends it
    REQUIRE(::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()));
    ::close(fd);
  }
  REQUIRE(p.wait_or_kill(20) == 0);  // ended by itself (a run that never ends is killed)
  const auto out = data_lines(dir + "/out/serial-example/imu7.csv");
  const auto faults = report_of(dir)["sources"][0]["faults"];
  // The first line may have begun before the tool opened the port: it is dropped and counted.
  CHECK(out.size() + faults["dropped_lines"].get<std::size_t>() == 900);
  REQUIRE(!out.empty());
  CHECK(out.back().rfind(lines.back() + ",", 0) == 0);  // the last line, without its newline
}

TEST_CASE("serial: the device's own time stamps give the period, their faults are counted") {
  // "t_ms,gx,gy,gz" as a sketch printing millis() first would send, at 100 Hz: one stamp goes
  // back (row 700) and one step is 50 ms (row 800).
  const std::string dir = test::temp_dir("serial-device-time");
  std::string text;
  const auto lines = mpu_lines(900);
  long long t_ms = 123456;  // a counter from the device's power-up, not from zero
  for (std::size_t i = 0; i < lines.size(); ++i) {
    t_ms += i == 799 ? 50 : 10;
    text += std::to_string(i == 699 ? t_ms - 20 : t_ms) + "," + lines[i] + "\n";
  }
  test::write_file(dir + "/lines.txt", text);
  auto args = run_args(dir, dir + "/lines.txt", "");
  for (const char* s : {"sources[0].columns=[t_ms,gx,gy,gz]", "sources[0].time=t_ms",
                        "sources[0].time_unit=ms", "sources[0].rate=auto"}) {
    args.push_back("--set");
    args.push_back(s);
  }
  test::Process p(args);
  REQUIRE(p.wait_or_kill(120) == 0);
  std::ifstream f(dir + "/out/serial-example/imu7.csv");
  std::string header;
  std::getline(f, header);
  CHECK(header == "t_ms,gx,gy,gz,gx_comp,gy_comp,gz_comp");  // the device's time, as sent
  const auto out = data_lines(dir + "/out/serial-example/imu7.csv");
  REQUIRE(out.size() == 900);
  CHECK(out[0].rfind("123466," + lines[0] + ",", 0) == 0);
  const auto j = report_of(dir);
  const auto faults = j["sources"][0]["faults"];
  CHECK(faults["time_backwards"] == 1);
  CHECK(faults["time_jumps"] == 1);
  CHECK(faults["first_time_faults"] == nlohmann::json::array({700, 800}));  // rows, 1-based
  CHECK(j["lanes"]["imu7.gx"]["allan"]["dt_s"].get<double>() == doctest::Approx(0.01));
}

TEST_CASE("serial: without a time stamp, the rate is the receive times' (no rate given)") {
  // A regular file is read at once: its receive times say nothing of a rate. A FIFO fed at a
  // known pace does: 50 lines every 100 ms is 500 lines/s, a period of 2 ms.
  const std::string dir = test::temp_dir("serial-rx-rate"), fifo = dir + "/port";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  auto args = run_args(dir, fifo, "");
  args.push_back("--set");
  args.push_back("sources[0].rate=auto");
  test::Process p(args);
  const int fd = ::open(fifo.c_str(), O_WRONLY);
  REQUIRE(fd >= 0);
  const auto lines = mpu_lines(1000);
  for (std::size_t i = 0; i < lines.size(); i += 50) {
    std::string chunk;
    for (std::size_t k = i; k < i + 50; ++k) chunk += lines[k] + "\n";
    REQUIRE(::write(fd, chunk.data(), chunk.size()) == static_cast<ssize_t>(chunk.size()));
    std::this_thread::sleep_for(100ms);
  }
  ::close(fd);
  REQUIRE(p.wait_or_kill(120) == 0);
  const auto t = receive_times(dir + "/out/serial-example/imu7.csv");
  REQUIRE(t.size() >= 999);  // the first line may be dropped: it may have begun before the open
  // Fed over 1.9 s; a tool slow to start (a sanitizer, a loaded machine) reads the first
  // lines late, in one read, so only the most of it.
  CHECK(t.back() - t.front() >= 1.0);
  const double dt = report_of(dir)["lanes"]["imu7.gx"]["allan"]["dt_s"].get<double>();
  CHECK(dt == doctest::Approx(0.002).epsilon(0.3));
}
