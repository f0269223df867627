// The shell's command table and words: help, suggestions for typos, completion, and the parsing
// of a line into words and numbers.
#include "app/shell_session.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace fs = std::filesystem;

namespace ss::app {

using namespace shell_detail;

namespace shell_detail {

std::string fmt(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string trim(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

// The closest of `choices` to `typed` when it is close enough (a typo), else "".
std::string closest(const std::string& typed, const std::vector<std::string>& choices) {
  std::string best;
  size_t bd = std::numeric_limits<size_t>::max();
  for (const auto& c : choices) {
    size_t d = edit_distance(typed, c);
    if (c.rfind(typed, 0) == 0 && !typed.empty()) d = std::min<size_t>(d, 1);  // a prefix
    if (d < bd) bd = d, best = c;
  }
  return bd <= std::max<size_t>(2, typed.size() / 3) ? best : std::string();
}

// ---- the command table (help, suggestions, completion, docs/shell.md) ----

const std::vector<CommandDoc>& command_docs() {
  static const std::vector<CommandDoc> docs = {
      {"load", "load SCENE.toml | RECORDING.ssrec",
       "open a scene (its bed is built at the first command that needs it) or a recording"},
      {"step", "step N", "scene: advance the drive by N time steps"},
      {"run", "run to X_mm",
       "scene: simulate until the slider has travelled X mm; recording: go to the first frame at x >= X mm"},
      {"frame", "frame [N]", "recording: show frame N (0-based; no N: the current one); scene: the current state"},
      {"next", "next", "recording: the next frame; scene: the current state"},
      {"previous", "previous", "recording: the previous frame; scene: the current state"},
      {"layers", "layers [on|off NAME...]",
       "list the render layers, or turn some on or off (" + layer_list_text(" ") + ")"},
      {"camera", "camera [follow W_mm [DX_mm] | fixed X0 X1 Y0 Y1]",
       "a view W mm wide following the slider (DX: offset of its centre), or a fixed box in mm fitted to the image"},
      {"pick", "pick X_mm Y_mm",
       "the grain or slider disk at (x, y): id, diameter, position, velocity, its contacts and their forces"},
      {"forces", "forces",
       "the frame's contact statistics: count, mean / percentiles / max of |F_n|, sliding contacts, "
       "coordination number"},
      {"save", "save png FILE | save csv FILE", "render the frame to a PNG, or write its contacts as CSV"},
      {"record", "record video FILE.mp4 [FRAMES] | record start FILE.mp4 | record stop",
       "an MP4 of FRAMES (recording: a:b[:step] or a count from the current frame; scene: N frames "
       "every output.frames_every_mm), or of every frame shown between start and stop"},
      {"set", "set section.key=value",
       "change a scene key (validated as --set); after the bed is built only output.* keys can change"},
      {"checkpoint", "checkpoint save FILE | checkpoint load FILE",
       "save the scene's whole state, or continue from a checkpoint (bitwise, also one written by `run`)"},
      {"info", "info", "what is loaded, the state (step, time, travel, state hash), the view and the video"},
      {"help", "help [COMMAND]", "the commands, or one command's usage"},
      {"quit", "quit", "end the session (also exit, Ctrl-D)"},
  };
  return docs;
}

const CommandDoc* find_doc(const std::string& name) {
  for (const auto& d : command_docs())
    if (d.name == name) return &d;
  return nullptr;
}

std::vector<std::string> all_names() {
  std::vector<std::string> v;
  for (const auto& d : command_docs()) v.push_back(d.name);
  return v;
}

std::string canonical(const std::string& w) {
  if (w == "exit" || w == "q") return "quit";
  if (w == "prev") return "previous";
  if (w == "?") return "help";
  return w;
}

// ---- the words of a line ----

// Splits on blanks; "..." and '...' quote (for paths with spaces). A '#' at the start of a word
// begins a comment.
Words split(const std::string& line) {
  Words out;
  std::string cur;
  bool in_word = false;
  char quote = 0;
  size_t end = line.size();
  size_t first_end = std::string::npos;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote) {
      if (c == quote) quote = 0;
      else cur += c;
      continue;
    }
    if (c == '#' && !in_word) {
      end = i;
      break;
    }
    if (std::isspace(static_cast<unsigned char>(c))) {
      if (in_word) {
        out.w.push_back(cur);
        cur.clear();
        in_word = false;
        if (out.w.size() == 1) first_end = i;
      }
      continue;
    }
    in_word = true;
    if (c == '"' || c == '\'') quote = c;
    else cur += c;
  }
  if (quote) usage(std::string("unterminated ") + quote + " quote");
  if (in_word) {
    out.w.push_back(cur);
    if (out.w.size() == 1) first_end = end;
  }
  if (first_end != std::string::npos && first_end < end) out.rest = trim(line.substr(first_end, end - first_end));
  return out;
}

// A number, optionally followed by a unit word stuck to it ("12", "12mm", "12.5 mm" as two words is
// not accepted: one word each).
double number(const std::string& w, const std::string& what, const std::string& use, const char* unit) {
  std::string t = w;
  if (unit && t.size() > std::strlen(unit) && t.compare(t.size() - std::strlen(unit), std::string::npos, unit) == 0)
    t = t.substr(0, t.size() - std::strlen(unit));
  char* endp = nullptr;
  const double v = std::strtod(t.c_str(), &endp);
  if (t.empty() || endp != t.c_str() + t.size() || !std::isfinite(v))
    usage(what + ": '" + w + "' is not a number (usage: " + use + ")");
  return v;
}

uint64_t count(const std::string& w, const std::string& what, const std::string& use) {
  if (w.empty() || w.find_first_not_of("0123456789") != std::string::npos || w.size() > 18)
    usage(what + ": '" + w + "' is not a whole number >= 0 (usage: " + use + ")");
  return std::stoull(w);
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) bad(path + ": cannot read (" + std::strerror(errno) + ")");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string join(const std::set<std::string>& s) {
  std::string r;
  for (const auto& x : s) r += (r.empty() ? "" : " ") + x;
  return r.empty() ? "(none)" : r;
}

// nearest-rank percentile of sorted values
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  size_t k = static_cast<size_t>(std::ceil(p / 100.0 * double(sorted.size())));
  k = std::clamp<size_t>(k, 1, sorted.size());
  return sorted[k - 1];
}

}  // namespace shell_detail

void Shell::Impl::cmd_help(const Words& a) {
  if (a.w.size() > 2) usage("help: usage: help [COMMAND]");
  if (a.w.size() == 2) {
    const std::string c = canonical(a.w[1]);
    const CommandDoc* d = find_doc(c);
    if (!d) {
      const std::string s = closest(c, all_names());
      bad("help: no command '" + a.w[1] + "'" + (s.empty() ? "" : " (did you mean " + s + "?)") + "; `help` lists them");
    }
    say(d->usage);
    say("  " + d->summary);
    return;
  }
  size_t wmax = 0;
  for (const auto& d : command_docs()) wmax = std::max(wmax, d.usage.size());
  wmax = std::min<size_t>(wmax, 44);
  for (const auto& d : command_docs()) {
    if (d.usage.size() > wmax) {
      say("  " + d.usage);
      say("  " + std::string(wmax, ' ') + "  " + d.summary);
    } else {
      say("  " + d.usage + std::string(wmax - d.usage.size(), ' ') + "  " + d.summary);
    }
  }
  say("Lengths in mm, forces in N. Files written go under --out; `#` starts a comment.");
}

std::vector<std::string> Shell::command_names() {
  std::vector<std::string> v = all_names();
  v.push_back("exit");
  return v;
}

std::vector<std::string> Shell::words_after(const std::string& command, size_t idx) {
  const std::string c = canonical(command);
  if (c == "layers" || c == "layer") {
    if (idx == 1) return {"on", "off"};
    return layer_list();
  }
  if (idx == 1) {
    if (c == "camera") return {"follow", "fixed"};
    if (c == "record") return {"video", "start", "stop"};
    if (c == "checkpoint") return {"save", "load"};
    if (c == "save") return {"png", "csv"};
    if (c == "run") return {"to"};
    if (c == "help") return all_names();
    if (c == "set") {
      std::vector<std::string> keys;
      for (const auto& k : scene_key_docs()) keys.push_back(k.key + "=");
      return keys;
    }
  }
  return {};
}

}  // namespace ss::app
