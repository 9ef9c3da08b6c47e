// Output files that appear under their final name only when complete. Internal to the
// library and the tool.
//
// Threading: an OutputFile belongs to one thread at a time. Lifetime: RAII; destroyed without
// commit(), it removes its temporary.
#pragma once

#include <cstdio>
#include <string>

namespace driftflow {

// Writes to a temporary file beside `path` and renames it to `path` on commit(), so no
// half-written file is ever left under the final name. A link is followed (its target is
// written, the link stays); a device or a pipe is written to directly (never replaced). Destroyed
// without commit(), it removes the temporary. Throws std::runtime_error naming the file when it
// cannot be created, written or renamed (a full disk, a missing or unwritable folder): a failure of
// the environment, not of the input, so the tool exits with status 1 for it.
class AtomicFile {
 public:
  // `direct`: write under the final name from the start and flush every write, for outputs of
  // a live device that a user follows while it runs (nothing is renamed, and a file destroyed
  // without commit() is kept with what was flushed).
  explicit AtomicFile(std::string path, bool direct = false);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const std::string& text);
  void commit();
  // Gives up: removes the temporary (not in direct mode), so nothing half-written stays.
  void abandon();
  // Gives up and removes what was written in direct mode too (but never a device).
  void discard();
  const std::string& path() const { return path_; }

 private:
  void fail(const std::string& what);
  std::string path_, tmp_;
  std::string final_;  // where the file goes: the path, or a link's target
  bool direct_ = false;
  std::FILE* f_ = nullptr;
};

// Creates the parent folders of a file path when missing; throws std::runtime_error.
void make_parent_dirs(const std::string& path);

}  // namespace driftflow
