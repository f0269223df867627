#include "app/common.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "physics/io/atomic_file.h"
#include "physics/io/printable.h"

namespace ss::app {

Progress::Progress(std::string label, bool quiet)
    : label_(std::move(label)), quiet_(quiet), start_(std::chrono::steady_clock::now()), last_(start_) {}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

void Progress::update(double fraction, const std::string& status) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < 2.0 || std::chrono::duration<double>(now - last_).count() < 1.0) return;
  last_ = now;
  std::string line = label_ + ": ";
  if (fraction >= 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%5.1f%% | ", 100.0 * fraction);
    line += buf;
  }
  line += status + " | elapsed " + hms(elapsed);
  if (fraction > 0.01) line += " | ETA " + hms(elapsed * (1.0 - fraction) / fraction);
  std::cerr << line << std::endl;
  printed_ = true;
}

void Progress::done(const std::string& status) {
  if (quiet_) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::cerr << label_ << ": " << status << " (" << hms(elapsed) << ")" << std::endl;
}

void write_text_atomic(const std::string& path, const std::string& text) { ss::write_file_atomic(path, text); }

void make_out_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw std::runtime_error(dir + ": the output folder is an existing file");
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the output folder: " + ec.message());
}

namespace {
std::atomic<bool> g_stop_signal{false};
extern "C" void on_stop_signal(int) { g_stop_signal.store(true); }
}  // namespace

const std::atomic<bool>* catch_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return &g_stop_signal;
}

uint64_t env_step(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtoull(v, nullptr, 10) : 0;
}

std::string path_safe_name(const std::string& name) {
  std::string out;
  for (unsigned char c : name)
    out.push_back(std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '+' || c == ' ' ? static_cast<char>(c) : '_');
  if (out.find_first_not_of('.') == std::string::npos) out.insert(out.begin(), '_');
  return out;
}

std::string fmt_value(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void fail(Exit code, const std::string& message) {
  std::cerr << "sandslider: error: " << printable(message) << std::endl;
  std::exit(code);
}

}  // namespace ss::app
