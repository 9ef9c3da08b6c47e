// Test helpers: paths, CSV files, deterministic noise, and running the tool.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace test {

// Where the build put the repository, the shared data set beside it, the tool, the example
// programs and the plugins the tests load (defined in tests/paths.cpp, which says why they are
// not macros).
namespace built {
extern const char* const source_dir;
extern const char* const shared_dir;
extern const char* const cli;
extern const char* const example_compensate;
extern const char* const example_compensate_c;
extern const char* const example_bias_plugin;
extern const char* const library;
extern const char* const test_plugin_dir;
extern const char* const fixed_gain_plugin;
}  // namespace built

// A file of the repository, by its path from the top.
std::string repo(const std::string& relative);
// The MPU-6050 recording shipped in the repository, which most CLI and fault tests read.
inline const std::string kMpu = repo("pipelines/data/mpu6050_static_test.csv");
// The shared data set beside the checkout (or $DRIFTFLOW_SHARED), or nullopt when absent.
std::optional<std::string> shared_dir();
// Prints "SKIPPED: <why>" so that ctest reports the test as skipped; returns false when
// ../shared is absent, so a test can `if (!test::need_shared(...)) return;`.
bool need_shared(const std::string& what);

// Reads a numeric CSV with a header into columns; the header names are returned in `names`.
std::vector<std::vector<double>> read_csv(const std::string& path,
                                          std::vector<std::string>* names = nullptr,
                                          std::size_t max_rows = 0);
// The column of that name.
std::vector<double> read_column(const std::string& path, const std::string& name,
                                std::size_t max_rows = 0);

// A fresh empty folder under the system's temporary folder, for one test.
std::string temp_dir(const std::string& name);
void write_file(const std::string& path, const std::string& text);
// The lines of a text, without their line endings.
std::vector<std::string> lines_of(const std::string& text);
// The lines joined, each ended by `eol`: lines_of's inverse.
std::string joined(const std::vector<std::string>& lines, const char* eol = "\n");
std::string read_file(const std::string& path);

// Deterministic noise: xorshift64* uniform in [0, 1) and Box-Muller normals.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : s_(seed ? seed : 1) {}
  double uniform();
  double normal();

 private:
  std::uint64_t s_;
};

struct Run {
  int status;
  std::string out, err;
};
// The tool the tests run: this build's, or the one $DRIFTFLOW_TEST_CLI names (to show that a
// test fails on an earlier release: DRIFTFLOW_TEST_CLI=/path/to/0.1.0/driftflow ctest -R ...).
std::string cli();
// Runs the driftflow tool with `args` (passed to the shell as written), with `env`
// ("NAME=value ...") set for it.
Run driftflow(const std::string& args, const std::string& env = "");

// A driftflow process started in the background (arguments as a list, no shell).
class Process {
 public:
  explicit Process(const std::vector<std::string>& args);
  ~Process();
  void signal(int sig);
  // Waits for the end; returns the exit status (128 + signal when killed by one).
  int wait();
  // Waits at most `seconds`, then kills the process (SIGKILL: status 137), so that a tool that
  // would never end fails its test instead of hanging it.
  int wait_or_kill(double seconds);
  long max_rss_kb() const { return max_rss_kb_; }  // after wait()
  std::string out() const;
  std::string err() const;

 private:
  int pid_ = -1;
  std::string dir_;
  long max_rss_kb_ = 0;
  bool waited_ = false;
  int status_ = -1;
};

}  // namespace test
