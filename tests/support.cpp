#include "support.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <signal.h>
#include <sstream>
#include <stdexcept>
#include <sys/resource.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace test {

namespace fs = std::filesystem;

std::string repo(const std::string& relative) {
  return std::string(built::source_dir) + "/" + relative;
}

std::optional<std::string> shared_dir() {
  const char* env = std::getenv("DRIFTFLOW_SHARED");
  const std::string dir = env && *env ? env : built::shared_dir;
  if (fs::is_directory(dir + "/data") && fs::is_directory(dir + "/golden")) return dir;
  return std::nullopt;
}

bool need_shared(const std::string& what) {
  if (shared_dir()) return true;
  std::cout << "SKIPPED: " << what << " needs the shared data set at " << built::shared_dir
            << " (or $DRIFTFLOW_SHARED), which is absent\n";
  return false;
}

std::vector<std::vector<double>> read_csv(const std::string& path, std::vector<std::string>* names,
                                          std::size_t max_rows) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot open " + path);
  std::string line;
  std::getline(f, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string h;
    while (std::getline(ss, h, ',')) header.push_back(h);
  }
  std::vector<std::vector<double>> cols(header.size());
  std::size_t rows = 0;
  while (std::getline(f, line) && (max_rows == 0 || rows < max_rows)) {
    std::stringstream ss(line);
    std::string cell;
    for (auto& c : cols) {
      std::getline(ss, cell, ',');
      c.push_back(std::stod(cell));
    }
    ++rows;
  }
  if (names) *names = header;
  return cols;
}

std::vector<double> read_column(const std::string& path, const std::string& name,
                                std::size_t max_rows) {
  std::vector<std::string> names;
  auto cols = read_csv(path, &names, max_rows);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return cols[i];
  }
  throw std::runtime_error("no column " + name + " in " + path);
}

namespace {
// Every folder temp_dir made goes when the test program ends, so that repeated runs do not fill
// the disk (one determinism case writes 400 MB). DRIFTFLOW_KEEP_TEST_FILES=1 keeps them to look at.
struct TempDirs {
  std::vector<fs::path> made;
  ~TempDirs() {
    const char* keep = std::getenv("DRIFTFLOW_KEEP_TEST_FILES");
    if (keep != nullptr && std::string(keep) == "1") return;
    for (const auto& p : made) {
      std::error_code ec;
      fs::remove_all(p, ec);
    }
  }
};
TempDirs& temp_dirs() {
  static TempDirs dirs;
  return dirs;
}
}  // namespace

std::string temp_dir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("driftflow-test-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  temp_dirs().made.push_back(p);
  return p.string();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  if (!f) throw std::runtime_error("cannot write " + path);
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) out.push_back(line);
  return out;
}

std::string joined(const std::vector<std::string>& lines, const char* eol) {
  std::string s;
  for (const std::string& l : lines) s += l + eol;
  return s;
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

double Noise::uniform() {
  s_ ^= s_ >> 12;
  s_ ^= s_ << 25;
  s_ ^= s_ >> 27;
  return static_cast<double>((s_ * 2685821657736338717ULL) >> 11) * 0x1.0p-53;
}

double Noise::normal() {
  double u = uniform();
  while (u <= 0) u = uniform();
  const double v = uniform();
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * v);
}

std::string cli() {
  const char* other = std::getenv("DRIFTFLOW_TEST_CLI");
  return other && *other ? other : built::cli;
}

Run driftflow(const std::string& args, const std::string& env) {
  const std::string dir = temp_dir("run");
  const std::string out = dir + "/stdout", err = dir + "/stderr";
  const std::string cmd = (env.empty() ? "" : env + " ") + "'" + cli() + "' " + args + " >'" + out +
                          "' 2>'" + err + "'";
  const int rc = std::system(cmd.c_str());
  Run r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read_file(out), read_file(err)};
  fs::remove_all(dir);
  return r;
}

namespace {
std::string process_dir() {
  static int count = 0;
  return temp_dir("process-" + std::to_string(++count));
}
}  // namespace

Process::Process(const std::vector<std::string>& args) : dir_(process_dir()) {
  const std::string out = dir_ + "/stdout", err = dir_ + "/stderr";
  pid_ = ::fork();
  if (pid_ == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(o, 1);
    ::dup2(e, 2);
    // Nothing of the test's own open files reaches the tool: a pseudo-terminal the test holds
    // must close when the test closes it.
    ::close_range(3, ~0U, 0);
    std::vector<char*> argv;
    std::string exe = cli();
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  if (pid_ < 0) throw std::runtime_error("fork failed");
}

Process::~Process() {
  if (!waited_ && pid_ > 0) {
    ::kill(pid_, SIGKILL);
    wait();
  }
  fs::remove_all(dir_);
}

void Process::signal(int sig) {
  ::kill(pid_, sig);
}

int Process::wait() {
  if (waited_) return status_;
  int st = 0;
  rusage ru{};
  ::wait4(pid_, &st, 0, &ru);
  waited_ = true;
  max_rss_kb_ = ru.ru_maxrss;
  status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return status_;
}

int Process::wait_or_kill(double seconds) {
  if (waited_) return status_;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int st = 0;
  rusage ru{};
  while (::wait4(pid_, &st, WNOHANG, &ru) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid_, SIGKILL);
      return wait();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  waited_ = true;
  max_rss_kb_ = ru.ru_maxrss;
  status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return status_;
}

std::string Process::out() const {
  return read_file(dir_ + "/stdout");
}
std::string Process::err() const {
  return read_file(dir_ + "/stderr");
}

}  // namespace test
