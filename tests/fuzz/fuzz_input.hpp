// Helpers for the fuzz targets: reading choices and strings off the fuzzer's bytes, and saying
// that an invariant broke (which libFuzzer then reports with the input that broke it).
//
// Threading: one FuzzInput per call of LLVMFuzzerTestOneInput.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace fuzz {

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  bool empty() const { return at_ >= size_; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  // A string of up to `max` bytes, ended early by a 0 byte (which is taken).
  std::string text(std::size_t max) {
    std::string s;
    while (at_ < size_ && s.size() < max) {
      const char c = static_cast<char>(data_[at_++]);
      if (c == '\0') break;
      s += c;
    }
    return s;
  }
  // What is left, whole.
  std::string_view rest() {
    const std::string_view r(reinterpret_cast<const char*>(data_) + at_, size_ - at_);
    at_ = size_;
    return r;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_, at_ = 0;
};

// A file or folder removed when the program ends.
struct RemovedAtExit {
  std::filesystem::path path;
  ~RemovedAtExit() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

// A folder of this process's own under the temporary folder, holding d.csv with `csv` in it,
// for pipelines that name an input; removed at exit. Call it once (from a static).
inline std::filesystem::path folder_with_csv(const std::string& name, const char* csv) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  fs::create_directories(d);
  static const RemovedAtExit cleanup{d};
  if (std::FILE* f = std::fopen((d / "d.csv").c_str(), "w")) {
    std::fputs(csv, f);
    std::fclose(f);
  }
  return d;
}

// An invariant that the input broke: print it and abort, so that the fuzzer keeps the input.
[[noreturn]] inline void broken(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());
  std::abort();
}

}  // namespace fuzz
