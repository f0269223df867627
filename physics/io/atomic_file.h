// One way to write a file so that a crash, a full disk or a second writer never leaves a part of
// it: the bytes go to a temporary file beside it (PATH.tmp.<pid>: two processes writing one path,
// e.g. two runs settling the same bed into one cache, do not truncate each other's), which is
// fsync'ed and renamed over PATH, then the folder is fsync'ed so that the rename lasts. On any
// failure the temporary file is removed and PATH is left as it was.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ss {

struct AtomicWriteError : std::runtime_error {
  enum Stage { Create, Write, Fsync, Close, Rename };
  Stage stage;
  int err;                  // errno
  size_t written, total;    // bytes written to the temporary file before the failure, bytes asked
  AtomicWriteError(Stage s, const std::string& path, int e, size_t w, size_t n);
  // "cannot create", "write failed", "fsync failed", "close failed", "rename failed"
  static const char* phrase(Stage s);
};

// what(): "PATH: <phrase>: <strerror(err)>". Callers with their own wording catch and rephrase.
void write_file_atomic(const std::string& path, std::string_view bytes);

// The temporary name write_file_atomic uses for `path` in this process.
std::string atomic_temp_name(const std::string& path);

}  // namespace ss
