// OutputDir: where a command writes (issue 11).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace quadbench {

// The output directory of a command, prepared before any integration
// (issue 11): created (with its parents), proved writable, locked against a
// second quadbench writing into it (flock on DIR/.quadbench.lock: the kernel
// drops the lock when its holder dies, so a killed run leaves no stale
// lock), and cleared of temp files (`*.tmp.<pid>`) whose writer is dead.
// Throws OutputDir::Error naming the path.  Destroyed before keep(), it
// removes the lock file and the directories it created if they are empty
// (bad input found after the preflight writes nothing).
class OutputDir {
 public:
  struct Error {
    std::string message;
  };
  explicit OutputDir(std::filesystem::path dir);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path operator/(const std::string& name) const { return dir_ / name; }
  // Results were written: the directories stay.
  void keep() { keep_ = true; }
  // Stale temp files removed by the preflight (for the message).
  const std::vector<std::filesystem::path>& removed_stale() const { return stale_; }

  static constexpr const char* kLockName = ".quadbench.lock";

 private:
  std::filesystem::path dir_, lock_;
  std::vector<std::filesystem::path> created_;  // outermost first
  std::vector<std::filesystem::path> stale_;
  int fd_ = -1;
  bool keep_ = false;
};

}  // namespace quadbench
