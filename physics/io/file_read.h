// Reading an input file whole, without trusting what the path names: a folder, a device
// (/dev/zero never ends), a FIFO (opening it would block) or a file far larger than its kind
// can be is refused with the path and the reason, before a byte is allocated for it.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace ss {

struct FileReadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The bytes of `path`, a regular file (or a link to one) of at most max_bytes. `what` names the
// kind in messages ("state file", "scene file"). Throws FileReadError:
//   "PATH: cannot open WHAT: <strerror>", "PATH: cannot read WHAT: Is a directory",
//   "PATH: cannot read WHAT: not a regular file (a character device)",
//   "PATH: cannot read WHAT: 1099511627776 bytes, too large for a WHAT".
std::string read_input_file(const std::string& path, const std::string& what, uint64_t max_bytes);

// The machine's physical memory in bytes (sysconf), 0 when unknown.
uint64_t machine_memory_bytes();

}  // namespace ss
