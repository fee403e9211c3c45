#include "evovox/runs/run_directory.h"

#include <cerrno>
#include <cstring>
#include <regex>
#include <system_error>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "evovox/materials/input_error.h"

namespace evovox::runs {
namespace fs = std::filesystem;

namespace {

// What write_file_atomically and the exporters leave behind when killed mid-write:
// NAME.tmp.PID and NAME.tmp.
bool is_temporary(const fs::path& file) {
  static const std::regex pattern(R"(.+\.tmp(\.[0-9]+)?)");
  return std::regex_match(file.filename().string(), pattern);
}

int remove_temporaries(const fs::path& dir) {
  int removed = 0;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end; !ec && it != end;
       it.increment(ec)) {
    if (it.depth() >= 1) it.disable_recursion_pending();  // run files and one level of pictures
    if (it->is_regular_file(ec) && is_temporary(it->path())) {
      std::error_code ignored;
      removed += fs::remove(it->path(), ignored) ? 1 : 0;
    }
  }
  return removed;
}

}  // namespace

RunDirectory::RunDirectory(const fs::path& dir, Mode mode) : dir_(dir) {
  std::error_code ec;
  if (mode == Mode::kResume) {
    if (!fs::is_directory(dir, ec)) throw InputError(dir.string() + ": no such run directory to resume");
    if (!fs::exists(dir / "config.json", ec)) throw InputError((dir / "config.json").string() + ": no run to resume here (config.json missing)");
  } else {
    fs::create_directories(dir, ec);
    if (ec) throw InputError(dir.string() + ": cannot create the output directory: " + ec.message());
  }
  const fs::path lock = dir / ".evovox.lock";
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    const int error = errno;
    throw InputError(dir.string() + ": cannot write into the output directory (" + std::strerror(error) + ")");
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    char pid[32] = {};
    const ssize_t n = ::pread(lock_fd_, pid, sizeof pid - 1, 0);
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (error == EWOULDBLOCK) {
      throw InputError(dir.string() + ": in use by another evovox process" +
                       (n > 0 ? " (pid " + std::string(pid, static_cast<std::size_t>(n)) + ")" : std::string()) +
                       "; wait for it to finish or choose another --out");
    }
    throw InputError(dir.string() + ": cannot lock the output directory (" + std::strerror(error) + ")");
  }
  const std::string own = std::to_string(::getpid());
  if (::ftruncate(lock_fd_, 0) != 0 || ::pwrite(lock_fd_, own.data(), own.size(), 0) != static_cast<ssize_t>(own.size())) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw InputError(dir.string() + ": cannot write into the output directory (disk full or read-only?)");
  }
  stale_removed_ = remove_temporaries(dir);
  const bool has_checkpoint = fs::exists(checkpoint(), ec);
  if (mode == Mode::kResume && !has_checkpoint) {
    throw InputError(checkpoint().string() +
                     ": no checkpoint to resume from (the run stopped before its first one); start it again without --resume");
  }
  if (mode == Mode::kNew && has_checkpoint) {
    throw InputError(dir.string() + ": already holds a run (checkpoint.json); continue it with --resume " + dir.string() +
                     " or choose another --out");
  }
}

RunDirectory::~RunDirectory() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
}

}  // namespace evovox::runs
