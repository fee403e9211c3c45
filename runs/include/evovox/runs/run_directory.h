#pragma once
// A run's output directory, owned by one process at a time.
//
// Opening takes an exclusive lock (flock on DIR/.evovox.lock, released by the kernel when the
// process ends, even by kill -9), so a second `tune`/`robot` into the same --out, or a --resume of
// a directory still running, is refused instead of mixing two runs' files. Holding the lock also
// makes every temporary file in the directory a leftover of a killed writer: they are removed.

#include <filesystem>
#include <string>

namespace evovox::runs {

class RunDirectory {
 public:
  enum class Mode {
    kNew,     // creates the directory; refuses one that already holds a checkpoint
    kResume,  // the directory must hold config.json and checkpoint.json
  };

  // Throws InputError naming the directory: not writable (read-only file system, permissions),
  // in use by another process, holding a run when starting anew, or nothing to resume.
  RunDirectory(const std::filesystem::path& dir, Mode mode);
  // kResume when `resume`, else kNew.
  RunDirectory(const std::filesystem::path& dir, bool resume) : RunDirectory(dir, resume ? Mode::kResume : Mode::kNew) {}
  ~RunDirectory();
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path checkpoint() const { return dir_ / "checkpoint.json"; }
  // Temporary files found and removed when the directory was opened.
  int stale_files_removed() const { return stale_removed_; }

 private:
  std::filesystem::path dir_;
  int lock_fd_ = -1;
  int stale_removed_ = 0;
};

}  // namespace evovox::runs
