// Output files that appear under their final name only when complete. Internal to the
// library and the tool.
//
// Threading: an AtomicFile belongs to one thread at a time; make_parent_dirs() and
// remove_created_folders() may be called from any thread. Lifetime: RAII; destroyed without
// commit(), an AtomicFile removes its temporary.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/types.h>

#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

// Writes to a temporary file beside `path` and renames it to `path` on commit(), so no
// half-written file is ever left under the final name.
//
// - A link is followed: its target is written, the link stays.
// - A device, a FIFO or a pipe (/dev/null, /dev/stdout into a pipe, a FIFO) is written to
//   directly, never replaced and never removed. "-" is standard output.
// - A new file gets the mode 0666 less the umask; an existing one keeps its mode.
// - Nothing is removed that this object did not create: giving up removes the temporary (and,
//   in direct mode, the file only when this object created it).
// - The temporary is named `.NAME.driftflow-tmp.PID.XXXXXX` in the output's folder (NAME cut so
//   that the whole stays within a file name's 255 bytes). One left by a process that no longer
//   runs (kill -9, a crash) is removed by the next AtomicFile for the same path.
//
// Throws std::runtime_error naming the file when it cannot be created, written or renamed (a
// full disk, a missing or unwritable folder): a failure of the environment, not of the input, so
// the tool exits with status 1 for it.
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
  // Gives up and, in direct mode, also removes the file if this object created it (never a
  // device, a FIFO, standard output or a file that was there before).
  void discard();
  const std::string& path() const { return path_; }
  // Temporaries of dead processes removed when this file was opened.
  int stale_removed() const { return stale_removed_; }

 private:
  void fail(const std::string& what);
  std::string path_, tmp_;
  std::string final_;  // where the file goes: the path, or a link's target
  bool direct_ = false;
  bool created_ = false;  // direct mode: the file did not exist before
  int stale_removed_ = 0;
  std::FILE* f_ = nullptr;
};

// What an output path stands for, to compare two outputs (or an output and an input) that are
// spelled differently: absolute, links resolved, "." and ".." taken out, also when nothing of
// the path exists yet. "-" is /dev/stdout.
std::filesystem::path output_identity(const std::filesystem::path& p);

// The mode a new file gets: 0666 less the process's umask.
mode_t new_file_mode();

// Creates the parent folders of a file path when missing; throws std::runtime_error. The
// folders it creates are remembered, for remove_created_folders().
void make_parent_dirs(const std::string& path);
// Removes the folders make_parent_dirs() created, newest first, each only when it is empty
// (so a folder that got anything else is kept), and forgets them. For a run that failed.
void remove_created_folders();
// Forgets them (after a run that wrote its outputs).
void keep_created_folders();

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
