// sandslider serve: a local HTTP server for the viewer page (app/web, embedded in the binary) and
// its JSON API over a recording, or over a run of a scene simulated live (docs/viewer.md).
#pragma once

#include <string>
#include <vector>

namespace ss::app {

struct ServeOptions {
  std::string input;                 // a recording (.ssrec) or a scene (.toml)
  std::string host = "127.0.0.1";    // loopback unless told otherwise
  int port = 8765;                   // 0 = any free port (printed)
  std::string out;                   // live run: output folder (default out/<scene name>)
  std::string cache;                 // live run: bed cache folder
  std::vector<std::string> set;      // live run: --set overrides
  bool paused = false;               // live run: wait for /api/run/start at the first frame
  int threads = 8;                   // HTTP worker threads
  bool quiet = false;
};

// Serves until SIGINT / SIGTERM; returns the exit code (0, or 130 when a live run was
// interrupted and left its checkpoint). Bad input ends the process through fail().
int run_serve(const ServeOptions& o);

}  // namespace ss::app
