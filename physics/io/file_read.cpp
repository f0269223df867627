#include "physics/io/file_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace ss {

namespace {
const char* kind_of(mode_t m) {
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a file";
}
}  // namespace

uint64_t machine_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return 0;
  return static_cast<uint64_t>(pages) * static_cast<uint64_t>(page);
}

std::string read_input_file(const std::string& path, const std::string& what, uint64_t max_bytes) {
  // O_NONBLOCK: a FIFO is refused below instead of waiting for a writer
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw FileReadError(path + ": cannot open " + what + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw FileReadError(path + ": cannot read " + what + ": " + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw FileReadError(path + ": cannot read " + what + ": " + std::strerror(EISDIR));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw FileReadError(path + ": cannot read " + what + ": not a regular file (" + kind_of(st.st_mode) + ")");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes) {
    ::close(fd);
    throw FileReadError(path + ": cannot read " + what + ": " + std::to_string(size) + " bytes, too large for a " + what);
  }
  std::string out;
  out.reserve(static_cast<size_t>(size));
  char buf[1 << 16];
  for (;;) {
    const ssize_t k = ::read(fd, buf, sizeof buf);
    if (k < 0 && errno == EINTR) continue;
    if (k < 0) {
      const int err = errno;
      ::close(fd);
      throw FileReadError(path + ": cannot read " + what + ": " + std::strerror(err));
    }
    if (k == 0) break;
    out.append(buf, static_cast<size_t>(k));
    if (out.size() > max_bytes) {  // a file that grows while it is read
      ::close(fd);
      throw FileReadError(path + ": cannot read " + what + ": it grows past " + std::to_string(max_bytes) +
                          " bytes while it is read");
    }
  }
  ::close(fd);
  return out;
}

}  // namespace ss
