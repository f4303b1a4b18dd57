// Result files are either absent/old or complete (tests/RELIABILITY.md case 23): written
// to `path`.tmp.<pid> in the same directory, fsynced, then renamed.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace quadbench {

// Writes `content` to `path` atomically.  Creates parent directories.
// Throws std::runtime_error naming the path.
void atomic_write(const std::string& path, std::string_view content);

// The same for content produced piece by piece (a streamed trajectory):
// append() writes through to the temp file (the caller buffers), commit()
// fsyncs and renames it to `path`.  Destroyed uncommitted, the temp file is
// removed.  The first failed write (disk full) is remembered, further
// writes are skipped, and commit() throws naming the file.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);  // throws std::runtime_error naming the temp file
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void append(const char* data, std::size_t size);
  void commit();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  int error_ = 0;  // errno of the first failed write
};

// "name.tmp.<pid>": the pid, or 0 when `name` is not such a temp file.
long temp_file_pid(const std::string& name);

}  // namespace quadbench
