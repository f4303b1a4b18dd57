#include "io/output_dir.hpp"

#include "io/atomic_file.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace quadbench {

OutputDir::OutputDir(std::filesystem::path dir) : dir_(std::move(dir)) {
  namespace fs = std::filesystem;
  if (dir_.empty()) dir_ = ".";
  // Which ancestors are missing (removed again if nothing is kept).
  std::error_code ec;
  for (fs::path p = dir_; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created_.insert(created_.begin(), p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir_, ec);
  if (ec) throw Error{"cannot create the output directory " + dir_.string() + ": " + ec.message()};
  if (!fs::is_directory(dir_, ec))
    throw Error{"the output directory " + dir_.string() + " is not a directory"};
  lock_ = dir_ / kLockName;
  // Open, lock, then check that the path still names the locked file: a
  // holder that was finishing may have unlinked it in between (then retry).
  for (int attempt = 0; attempt < 8; ++attempt) {
    fd_ = ::open(lock_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const int err = errno;
      created_.clear();
      throw Error{"cannot write into the output directory " + dir_.string() + ": " + std::strerror(err)};
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd_);
      fd_ = -1;
      created_.clear();
      if (err == EWOULDBLOCK)
        throw Error{"another quadbench is writing into " + dir_.string() + " (it holds " + lock_.string() +
                    "); wait for it or choose another --out"};
      throw Error{"cannot lock " + lock_.string() + ": " + std::strerror(err)};
    }
    struct stat held {}, named {};
    if (::fstat(fd_, &held) == 0 && ::stat(lock_.c_str(), &named) == 0 && held.st_ino == named.st_ino &&
        held.st_dev == named.st_dev)
      break;
    ::close(fd_);
    fd_ = -1;
  }
  if (fd_ < 0) throw Error{"cannot lock " + lock_.string() + ": it keeps being replaced"};
  // With the lock held no other quadbench writes here: a temp file whose
  // writer pid no longer exists was left by a killed run.
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const long pid = temp_file_pid(entry.path().filename().string());
    if (pid == 0 || pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      if (fs::remove(entry.path(), rm)) stale_.push_back(entry.path());
    }
  }
}

OutputDir::~OutputDir() {
  if (fd_ < 0) return;
  // Unlink while still holding the lock (see the constructor's re-check).
  ::unlink(lock_.c_str());
  ::close(fd_);
  if (keep_) return;
  std::error_code ec;
  for (auto it = created_.rbegin(); it != created_.rend(); ++it)
    if (!std::filesystem::remove(*it, ec)) break;  // not empty (or gone): stop
}

}  // namespace quadbench
