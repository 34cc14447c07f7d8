#include "io/formats/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace roomex::io {
namespace fs = std::filesystem;

namespace {
std::string OsError(int err) { return std::strerror(err); }

[[noreturn]] void Fail(const std::string& path, const std::string& what, int err,
                       const std::string& tmp) {
  if (!tmp.empty()) std::remove(tmp.c_str());
  throw std::runtime_error(path + ": " + what + (err ? ": " + OsError(err) : std::string()));
}
}  // namespace

std::string TemporaryPathFor(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
}

void CommitFileAtomic(const std::string& tmp, const std::string& path, FileSync sync) {
  if (sync == FileSync::kNoSync) {
    if (std::rename(tmp.c_str(), path.c_str()) != 0) Fail(path, "rename failed", errno, tmp);
    return;
  }
  const int fd = ::open(tmp.c_str(), O_RDONLY);
  if (fd < 0) Fail(path, "cannot reopen the temporary file", errno, tmp);
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    Fail(path, "cannot sync", err, tmp);
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) Fail(path, "rename failed", errno, tmp);
  // Make the rename itself durable.
  const fs::path parent_path = fs::path(path).parent_path();
  const std::string parent = parent_path.empty() ? std::string(".") : parent_path.string();
  const int dfd = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void WriteFileAtomic(const std::string& path, const std::string& text, FileSync sync) {
  const std::string tmp = TemporaryPathFor(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) Fail(path, "cannot open for writing", errno, "");
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      Fail(path, "write failed", err, tmp);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) Fail(path, "write failed", errno, tmp);
  CommitFileAtomic(tmp, path, sync);
}

void WriteFileAtomicStream(const std::string& path,
                           const std::function<void(std::ostream&)>& write) {
  const std::string tmp = TemporaryPathFor(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) Fail(path, "cannot open for writing", errno, "");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::remove(tmp.c_str());
      throw;
    }
    out.flush();
    if (!out) Fail(path, "write failed", errno ? errno : EIO, tmp);
    out.close();
    if (out.fail()) Fail(path, "write failed", errno ? errno : EIO, tmp);
  }
  CommitFileAtomic(tmp, path);
}

}  // namespace roomex::io
