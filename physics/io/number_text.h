// Numbers as text for messages, legends and JSON: one definition for every room.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

namespace ss {

// One number through a printf format of one conversion ("%.3g", "%.4f", ...).
inline std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A number for JSON output: null where it is NaN or infinite (JSON has neither).
inline nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace ss
