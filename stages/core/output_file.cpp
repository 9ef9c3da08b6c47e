#include "core/output_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>

namespace driftflow {

AtomicFile::AtomicFile(std::string path, bool direct) : path_(std::move(path)), direct_(direct) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // Write where the name leads: through a link to its target, never replacing the link.
  fs::path target = path_;
  if (fs::is_symlink(target, ec)) target = fs::weakly_canonical(target, ec);
  const fs::file_status st = fs::status(target, ec);
  if (fs::is_directory(st)) throw std::runtime_error("cannot write " + path_ + ": it is a folder");
  // A device or a pipe (/dev/null, /dev/full, a FIFO) is written to as it is: renaming a
  // finished file over it would replace the device node.
  if (fs::exists(st) && !fs::is_regular_file(st)) direct_ = true;
  final_ = target.string();
  if (direct_) {
    tmp_ = final_;
    f_ = std::fopen(tmp_.c_str(), "wb");
  } else {
    // A temporary of a unique name in the same folder, so that the rename is atomic.
    std::string pattern = final_ + ".tmp.XXXXXX";
    const int fd = ::mkstemp(pattern.data());
    if (fd >= 0) {
      tmp_ = pattern;
      f_ = ::fdopen(fd, "wb");
      if (!f_) ::close(fd);
    }
  }
  if (!f_) {
    const std::string why = std::strerror(errno);
    if (!direct_ && !tmp_.empty()) std::remove(tmp_.c_str());
    throw std::runtime_error("cannot write " + path_ + ": " + why);
  }
  if (!direct_) ::fchmod(::fileno(f_), 0644);  // as a file made by fopen would be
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

void AtomicFile::discard() {
  const bool was_open = f_ != nullptr;
  abandon();
  // A file written in place is removed too, unless it is not a file of ours (a device).
  std::error_code ec;
  if (direct_ && was_open && std::filesystem::is_regular_file(final_, ec)) {
    std::remove(final_.c_str());
  }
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
  if (std::rename(tmp_.c_str(), final_.c_str()) != 0) {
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
