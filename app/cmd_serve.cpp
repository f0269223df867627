// sandslider serve RECORDING|SCENE [--port N] [--host 127.0.0.1] [--paused] [--out DIR] [--set k=v]
// The viewer in the browser: a local HTTP server (app/serve.cpp) for the page of app/web and its
// JSON API. docs/viewer.md.
#include <cstdlib>

#include "app/commands.h"
#include "app/serve.h"

namespace ss::app {

void add_serve_command(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  CLI::App* c = app.add_subcommand(
      "serve", "Serve the viewer page and its JSON API for a recording, or for a scene run live (docs/viewer.md)");
  c->add_option("input", o->input, "a recording (recording.ssrec) or a scene (SCENE.toml, simulated live)")->required();
  c->add_option("--port,-p", o->port, "TCP port (default 8765; 0 = any free port, printed)");
  c->add_option("--host", o->host, "address to listen on (default 127.0.0.1: this machine only)");
  c->add_flag("--paused", o->paused, "live run: stop at the first frame until the page's play (or /api/run/start)");
  c->add_option("--out,-o", o->out, "live run: output folder (default: out/<scene name>)");
  c->add_option("--set", o->set, "live run: override a scene key: section.key=value (repeatable)");
  c->add_option("--cache", o->cache, "live run: bed cache folder (default: $SANDSLIDER_CACHE or ~/.cache/sandslider)");
  c->add_option("--threads", o->threads, "HTTP worker threads (default 8)");
  c->add_flag("--quiet,-q", o->quiet, "no progress on stderr");
  c->callback([o] { std::exit(run_serve(*o)); });
}

}  // namespace ss::app
