// Helpers for the fuzz targets: reading choices and strings off the fuzzer's bytes, and saying
// that an invariant broke (which libFuzzer then reports with the input that broke it).
//
// Threading: one FuzzInput per call of LLVMFuzzerTestOneInput.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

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

// An invariant that the input broke: print it and abort, so that the fuzzer keeps the input.
[[noreturn]] inline void broken(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());
  std::abort();
}

}  // namespace fuzz
