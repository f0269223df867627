#include "physics/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace ss {

const char* AtomicWriteError::phrase(Stage s) {
  switch (s) {
    case Create: return "cannot create";
    case Write: return "write failed";
    case Fsync: return "fsync failed";
    case Close: return "close failed";
    case Rename: return "rename failed";
  }
  return "failed";
}

AtomicWriteError::AtomicWriteError(Stage s, const std::string& path, int e, size_t w, size_t n)
    : std::runtime_error(path + ": " + phrase(s) + ": " + std::strerror(e)), stage(s), err(e), written(w), total(n) {}

std::string atomic_temp_name(const std::string& path) { return path + ".tmp." + std::to_string(::getpid()); }

void write_file_atomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = atomic_temp_name(path);
  auto fail = [&](AtomicWriteError::Stage s, int e, size_t written) {
    ::unlink(tmp.c_str());
    throw AtomicWriteError(s, path, e, written, bytes.size());
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw AtomicWriteError(AtomicWriteError::Create, path, errno, 0, bytes.size());
  size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t k = ::write(fd, bytes.data() + off, bytes.size() - off);
    if (k < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      fail(AtomicWriteError::Write, e, off);
    }
    off += static_cast<size_t>(k);
  }
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    fail(AtomicWriteError::Fsync, e, off);
  }
  if (::close(fd) != 0) fail(AtomicWriteError::Close, errno, off);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail(AtomicWriteError::Rename, errno, off);
  // Make the rename durable; a failure here does not lose the file, so it is not an error.
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  const std::string dir = parent.empty() ? std::string(".") : parent.string();
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace ss
