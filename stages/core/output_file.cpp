#include "core/output_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <unistd.h>

namespace driftflow {

AtomicFile::AtomicFile(std::string path, bool direct) : path_(std::move(path)), direct_(direct) {
  tmp_ = direct_ ? path_ : path_ + ".tmp." + std::to_string(::getpid());
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) {
    const std::string why = std::strerror(errno);
    throw std::runtime_error("cannot write " + path_ + ": " + why);
  }
}

AtomicFile::~AtomicFile() {
  if (f_ && direct_) {
    std::fclose(f_);
  } else {
    abandon();
  }
}

void AtomicFile::abandon() {
  if (!f_) return;
  std::fclose(f_);
  f_ = nullptr;
  if (!direct_) std::remove(tmp_.c_str());
}

void AtomicFile::fail(const std::string& what) {
  const std::string why = std::strerror(errno);
  std::fclose(f_);
  f_ = nullptr;
  if (!direct_) std::remove(tmp_.c_str());
  throw std::runtime_error(what + " " + path_ + ": " + why);
}

void AtomicFile::write(const std::string& text) {
  if (!f_) throw std::runtime_error("cannot write " + path_ + ": the file was closed");
  if (std::fwrite(text.data(), 1, text.size(), f_) != text.size()) fail("cannot write");
  if (direct_ && std::fflush(f_) != 0) fail("cannot write");
}

void AtomicFile::commit() {
  if (std::fflush(f_) != 0 || std::ferror(f_)) fail("cannot write");
  if (std::fclose(f_) != 0) {
    f_ = nullptr;
    const std::string why = std::strerror(errno);
    std::remove(tmp_.c_str());
    throw std::runtime_error("cannot write " + path_ + ": " + why);
  }
  f_ = nullptr;
  if (direct_) return;
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp_.c_str());
    throw std::runtime_error("cannot rename the finished output to " + path_ + ": " + why);
  }
}

void make_parent_dirs(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) {
    throw std::runtime_error("cannot create the folder " + parent.string() + ": " + ec.message());
  }
}

}  // namespace driftflow
