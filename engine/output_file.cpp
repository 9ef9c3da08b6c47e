#include "engine/output_file.hpp"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include <driftflow/error.hpp>

namespace driftflow {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTmpTag = ".driftflow-tmp.";
// A file name's limit (NAME_MAX on Linux): the temporary's name must fit in it too.
constexpr std::size_t kNameMax = 255;

// ".NAME.driftflow-tmp." with NAME cut so that the pid, a dot and mkstemp's six letters fit.
std::string tmp_prefix(const std::string& name) {
  const std::size_t room = kNameMax - 1 - std::strlen(kTmpTag) - 10 - 1 - 6;
  std::string p(".");
  p.append(name, 0, std::min(name.size(), room));
  p += kTmpTag;
  return p;
}

// Removes the temporaries of `final_name` in `dir` whose process no longer runs: what a
// kill -9, a crash or a second signal left. A temporary of a process still running (another
// run to the same path) is left alone.
int remove_stale(const fs::path& dir, const std::string& final_name) {
  const std::string prefix = tmp_prefix(final_name);
  std::error_code ec;
  int removed = 0;
  for (fs::directory_iterator it(dir.empty() ? fs::path(".") : dir, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string n = it->path().filename().string();
    if (n.rfind(prefix, 0) != 0) continue;
    const std::string rest = n.substr(prefix.size());  // PID.XXXXXX
    const std::size_t dot = rest.find('.');
    if (dot == std::string::npos || dot == 0 || rest.size() - dot - 1 != 6) continue;
    if (!std::all_of(rest.begin(), rest.begin() + static_cast<std::ptrdiff_t>(dot),
                     [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    const long pid = std::strtol(rest.c_str(), nullptr, 10);
    if (pid <= 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // still running
    if (::unlink(it->path().c_str()) == 0) ++removed;
  }
  return removed;
}

struct FolderLedger {
  std::mutex mu;
  std::vector<fs::path> made;
};
FolderLedger& ledger() {
  static FolderLedger l;
  return l;
}

}  // namespace

mode_t new_file_mode() {
  // The umask is read from /proc (umask() can only be read by setting it, which would race
  // with other threads creating files); 022 if /proc is not there.
  static const mode_t mask = [] {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("Umask:", 0) == 0)
        return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
    }
    return static_cast<mode_t>(022);
  }();
  return 0666 & ~mask;
}

fs::path output_identity(const fs::path& p) {
  std::error_code ec;
  const fs::path given = p == "-" ? fs::path("/dev/stdout") : p;
  fs::path a = fs::absolute(given, ec);
  if (ec) a = given;
  // A link that leads nowhere a path can name (/dev/stdout into a pipe: "pipe:[N]") stands for
  // itself.
  fs::path c = fs::weakly_canonical(a, ec);
  if (ec) return a.lexically_normal();
  return c.lexically_normal();
}

AtomicFile::AtomicFile(std::string path, bool direct) : path_(std::move(path)), direct_(direct) {
  if (path_.empty()) throw OutputError("cannot write an output with an empty name");
  if (path_.back() == '/') {
    throw OutputError("cannot write " + path_ + ": the name ends in '/', a folder");
  }
  if (path_ == "-") {
    // Standard output, written as it comes.
    direct_ = true;
    final_ = "/dev/stdout";
    const int fd = ::dup(STDOUT_FILENO);
    if (fd >= 0) f_ = ::fdopen(fd, "wb");
    if (!f_) {
      const std::string why = std::strerror(errno);
      if (fd >= 0) ::close(fd);
      throw OutputError("cannot write to standard output: " + why);
    }
    return;
  }
  struct stat st {};
  const bool exists = ::stat(path_.c_str(), &st) == 0;  // follows links
  if (exists && S_ISDIR(st.st_mode)) {
    throw OutputError("cannot write " + path_ + ": it is a folder");
  }
  std::error_code ec;
  if (exists && !S_ISREG(st.st_mode)) {
    // A device, a FIFO or a pipe is written to as it is, through the name given (a link such as
    // /dev/stdout leads to a pipe no path names): renaming a finished file over it would
    // replace the node.
    direct_ = true;
    final_ = path_;
  } else if (fs::is_symlink(path_, ec)) {
    // Write where the link leads, never replacing the link (also a link to a file not made yet).
    fs::path t = fs::weakly_canonical(fs::absolute(path_, ec), ec);
    final_ = ec ? path_ : t.string();
  } else {
    final_ = path_;
  }
  const mode_t mode = exists ? (st.st_mode & 07777) : new_file_mode();
  if (direct_) {
    created_ = !exists;
    const int fd = ::open(final_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd >= 0) {
      f_ = ::fdopen(fd, "wb");
      if (!f_) ::close(fd);
    }
    tmp_ = final_;
  } else {
    // A temporary of a unique name in the same folder, so that the rename is atomic.
    const fs::path fin(final_);
    stale_removed_ = remove_stale(fin.parent_path(), fin.filename().string());
    std::string pattern = (fin.parent_path() / tmp_prefix(fin.filename().string())).string() +
                          std::to_string(::getpid()) + ".XXXXXX";
    const int fd = ::mkostemp(pattern.data(), O_CLOEXEC);
    if (fd >= 0) {
      tmp_ = pattern;
      ::fchmod(fd, mode);  // mkstemp makes 0600: as a file made by open() would be, or kept
      f_ = ::fdopen(fd, "wb");
      if (!f_) ::close(fd);
    }
  }
  if (!f_) {
    const std::string why = std::strerror(errno);
    if (!direct_ && !tmp_.empty()) ::unlink(tmp_.c_str());
    if (direct_ && created_) ::unlink(final_.c_str());
    throw OutputError("cannot write " + path_ + ": " + why);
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
  if (!direct_) ::unlink(tmp_.c_str());
}

void AtomicFile::discard() {
  const bool was_open = f_ != nullptr;
  abandon();
  // A file written in place is removed too, if this object made it: never a device, a pipe or
  // a file that was there before the run.
  if (direct_ && was_open && created_) ::unlink(final_.c_str());
}

void AtomicFile::fail(const std::string& what) {
  const std::string why = std::strerror(errno);
  std::fclose(f_);
  f_ = nullptr;
  if (!direct_) ::unlink(tmp_.c_str());
  throw OutputError(what + " " + path_ + ": " + why);
}

void AtomicFile::write(const std::string& text) {
  if (!f_) throw OutputError("cannot write " + path_ + ": the file was closed");
  if (std::fwrite(text.data(), 1, text.size(), f_) != text.size()) fail("cannot write");
  if (direct_ && std::fflush(f_) != 0) fail("cannot write");
}

void AtomicFile::commit() {
  if (!f_) throw OutputError("cannot write " + path_ + ": the file was closed");
  if (std::fflush(f_) != 0 || std::ferror(f_)) fail("cannot write");
  if (std::fclose(f_) != 0) {
    f_ = nullptr;
    const std::string why = std::strerror(errno);
    if (!direct_) ::unlink(tmp_.c_str());
    throw OutputError("cannot write " + path_ + ": " + why);
  }
  f_ = nullptr;
  if (direct_) return;
  if (std::rename(tmp_.c_str(), final_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp_.c_str());
    throw OutputError("cannot rename the finished output to " + path_ + ": " + why);
  }
}

void make_parent_dirs(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  // The folders that are missing, outermost first, so that each one made is remembered.
  std::vector<fs::path> missing;
  std::error_code ec;
  for (fs::path p = parent; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  std::reverse(missing.begin(), missing.end());
  for (const fs::path& p : missing) {
    if (fs::create_directory(p, ec)) {
      std::lock_guard<std::mutex> lock(ledger().mu);
      ledger().made.push_back(p);
    } else if (ec) {
      throw OutputError("cannot create the folder " + parent.string() + ": " + ec.message());
    }
  }
  if (!fs::is_directory(parent, ec)) {
    throw OutputError("cannot create the folder " + parent.string() +
                      ": a file of that name is in the way");
  }
}

void remove_created_folders() {
  std::lock_guard<std::mutex> lock(ledger().mu);
  auto& made = ledger().made;
  for (auto it = made.rbegin(); it != made.rend(); ++it) ::rmdir(it->c_str());
  made.clear();
}

void keep_created_folders() {
  std::lock_guard<std::mutex> lock(ledger().mu);
  ledger().made.clear();
}

}  // namespace driftflow
