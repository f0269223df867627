// A user's or a file's bytes made fit for a one-line message: every control byte (a newline, a
// tab, a NUL) shows as \xNN, so an error message stays one line whatever the value held.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace ss {

// ascii_only also escapes bytes >= 128 (for binary tags, where they are never text)
inline std::string printable(std::string_view s, bool ascii_only = false) {
  std::string out;
  out.reserve(s.size());
  for (const unsigned char c : s) {
    if (c >= 32 && c != 127 && (!ascii_only || c < 127)) {
      out += static_cast<char>(c);
    } else {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      out += b;
    }
  }
  return out;
}

}  // namespace ss
