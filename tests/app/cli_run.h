// Runs the sandslider binary for the CLI tests: exit code and stdout + stderr together; reads a
// file whole; makes a fresh folder for a test.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cli_test {

struct Result {
  int code;
  std::string out;  // stdout + stderr
};

// Any shell command line, its stderr with its stdout.
inline Result sh_raw(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

// The sandslider binary with these arguments.
inline Result sh(const std::string& args) { return sh_raw(std::string(SANDSLIDER_BINARY) + " " + args); }

// An empty folder /tmp/sandslider-<room>-<name> for one test (what an earlier run left is removed).
inline std::filesystem::path fresh_dir(const std::string& room, const std::string& name) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / ("sandslider-" + room + "-" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// The whole file as bytes ("" when it cannot be read).
// Temporary files a writer of `name` in `dir` would leave (physics/io/atomic_file.h names them
// NAME.tmp.<pid> of the writing process, which a test of the CLI does not know).
inline std::vector<std::string> temps_left(const std::filesystem::path& dir, const std::string& name) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind(name + ".tmp", 0) == 0) out.push_back(e.path().string());
  return out;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

}  // namespace cli_test
