// `sandslider serve` (app/serve.cpp, docs/viewer.md), through its HTTP API with httplib's client:
// - on the golden recording made by an older binary (no grain ids): info, frames as PNGs with their
//   view, pick by point and by id against the frame's own numbers, signals, and bad requests (each a
//   4xx with a JSON message: unknown frame, layer, parameter, too long or not finite values, foreign
//   Host or Origin, path traversal, a body too large), several clients at once, Ctrl-C ends it with 0;
// - live on a tiny scene started --paused: the run waits at its first frame, /api/run/step adds one
//   frame, a grain picked by id is the same grain in the next frame (stable ids), Ctrl-C keeps a
//   checkpoint that `run --resume` accepts (exit 130 as `run`);
// - end to end in headless Chromium (skipped without /usr/bin/chromium): the page steps a frame,
//   toggles a layer, is clicked on a grain, and its pick panel shows the API's numbers; a screenshot.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <httplib.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "cli_run.h"
#include "physics/io/recording.h"
#include "render/image.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kGolden = SANDSLIDER_SOURCE_DIR "/tests/golden/small/recording.ssrec";

// `sandslider serve ARGS --port 0`: the child, and the port it printed.
struct Server {
  pid_t pid = -1;
  int port = 0;
  std::string log;
  explicit Server(const std::vector<std::string>& args, const std::string& log_path) : log(log_path) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    pid = ::fork();
    if (pid == 0) {
      ::dup2(fds[1], 1);
      const int e = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(e, 2);
      ::close(fds[0]);
      std::vector<std::string> a = {SANDSLIDER_BINARY, "serve"};
      a.insert(a.end(), args.begin(), args.end());
      a.insert(a.end(), {"--port", "0"});
      std::vector<char*> argv;
      for (auto& s : a) argv.push_back(s.data());
      argv.push_back(nullptr);
      ::execv(SANDSLIDER_BINARY, argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    std::string line;
    char c;
    while (::read(fds[0], &c, 1) == 1 && c != '\n') line.push_back(c);
    ::close(fds[0]);
    std::smatch m;
    if (std::regex_search(line, m, std::regex(R"(127\.0\.0\.1:(\d+)/)"))) port = std::stoi(m[1]);
  }
  // Ctrl-C; the exit code (-1 when it did not end within 20 s)
  int stop() {
    if (pid <= 0) return -1;
    ::kill(pid, SIGINT);
    for (int i = 0; i < 200; ++i) {
      int st = 0;
      if (::waitpid(pid, &st, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    pid = -1;
    return -1;
  }
  ~Server() {
    if (pid > 0) stop();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(60, 0);
    return c;
  }
};

json get_json(httplib::Client& c, const std::string& path, int expect = 200) {
  auto r = c.Get(path.c_str());
  if (!r) ADD_FAILURE() << path << ": no response";
  if (!r) return json();
  EXPECT_EQ(r->status, expect) << path << ": " << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json") << path;
  return json::parse(r->body, nullptr, false);
}

// a 4xx with a JSON message
void expect_refused(httplib::Client& c, const std::string& path, int status) {
  auto r = c.Get(path.c_str());
  ASSERT_TRUE(r) << path;
  EXPECT_EQ(r->status, status) << path << ": " << r->body;
  const json j = json::parse(r->body, nullptr, false);
  ASSERT_TRUE(j.is_object()) << path << ": " << r->body;
  EXPECT_TRUE(j.contains("error") && j["error"].is_string() && !j["error"].get<std::string>().empty()) << path;
}

class ServeRecording : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(cli_test::fresh_dir("serve", "recording"));
    server_ = new Server({kGolden, "-q"}, (*dir_ / "serve.log").string());
    ASSERT_GT(server_->port, 0) << cli_test::slurp(*dir_ / "serve.log");
  }
  static void TearDownTestSuite() {
    delete server_;
    delete dir_;
  }
  static Server* server_;
  static fs::path* dir_;
};
Server* ServeRecording::server_ = nullptr;
fs::path* ServeRecording::dir_ = nullptr;

TEST_F(ServeRecording, InfoDescribesTheRecording) {
  auto c = server_->client();
  const json j = get_json(c, "/api/info");
  ss::RecordingReader rec(kGolden);
  EXPECT_EQ(j["mode"], "recording");
  EXPECT_EQ(j["frames"], rec.frames());
  EXPECT_EQ(j["scene"], "golden_small");
  EXPECT_EQ(j["stable_ids"], false);  // an older binary's recording: no grain ids
  EXPECT_TRUE(j["layers"].is_array());
  auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("sandslider viewer"), std::string::npos);
  auto js = c.Get("/app.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_EQ(js->get_header_value("Content-Type").rfind("text/javascript", 0), 0u);
}

TEST_F(ServeRecording, FrameIsAPngOfTheAskedSizeWithItsView) {
  auto c = server_->client();
  auto r = c.Get("/api/frame/1.png?layers=grains,slider,forces&camera=fixed:0,60,0,10&size=320x180&force_scale=0.001");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
  const fs::path png = *dir_ / "f1.png";
  std::ofstream(png, std::ios::binary) << r->body;
  const ss::Image img = ss::read_png(png.string());
  EXPECT_EQ(img.width, 320);
  EXPECT_EQ(img.height, 180);
  const json v = json::parse(r->get_header_value("X-Sandslider-View"));
  EXPECT_EQ(v["frame"], 1);
  EXPECT_NEAR(v["px_per_mm"].get<double>(), 320.0 / 60.0, 1e-9);  // the 60 x 10 mm box fits by its width
  EXPECT_DOUBLE_EQ(v["force_scale_N_per_px"].get<double>(), 0.001);
}

TEST_F(ServeRecording, PickByPointAndByIdGiveTheFramesNumbers) {
  auto c = server_->client();
  ss::RecordingReader rec(kGolden);
  const ss::FrameSnapshot f = rec.read(1);
  // the mobile grain with the most contacts
  std::vector<int> z(f.grain_count(), 0);
  for (const auto& k : f.contacts) {
    ++z[size_t(k.i)];
    if (k.j >= 0) ++z[size_t(k.j)];
  }
  size_t g = 0;
  for (size_t i = 0; i < f.grain_count(); ++i)
    if (!f.fixed[i] && z[i] > z[g]) g = i;
  ASSERT_GT(z[g], 1);
  char q[200];
  std::snprintf(q, sizeof q, "/api/pick?frame=1&x_mm=%.9f&y_mm=%.9f", f.x_m[g] * 1e3, f.y_m[g] * 1e3);
  const json p = get_json(c, q);
  EXPECT_EQ(p["kind"], "grain");
  EXPECT_EQ(p["id"], int(g));
  EXPECT_DOUBLE_EQ(p["x_mm"].get<double>(), f.x_m[g] * 1e3);
  EXPECT_DOUBLE_EQ(p["vy_mm_s"].get<double>(), f.vy_m_s[g] * 1e3);
  ASSERT_EQ(p["contacts"].size(), size_t(z[g]));
  // the force sum, as the shell's pick computes it
  double sx = 0, sy = 0;
  for (const auto& k : f.contacts) {
    double nx, ny;
    if (k.i == int(g)) nx = k.nx, ny = k.ny;
    else if (k.j == int(g)) nx = -k.nx, ny = -k.ny;
    else continue;
    sx += k.fn_N * nx - k.ft_N * ny;
    sy += k.fn_N * ny + k.ft_N * nx;
  }
  EXPECT_NEAR(p["sum_N"][0].get<double>(), sx, 1e-12 + 1e-9 * std::fabs(sx));
  EXPECT_NEAR(p["sum_N"][1].get<double>(), sy, 1e-12 + 1e-9 * std::fabs(sy));
  EXPECT_GT(p["weight_N"].get<double>(), 0.0);
  const json byid = get_json(c, "/api/pick?frame=1&id=" + std::to_string(g));
  EXPECT_EQ(byid, p);
  // a point on no grain, and an id the frame does not hold
  const json none = get_json(c, "/api/pick?frame=1&x_mm=-500&y_mm=-500");
  EXPECT_EQ(none["kind"], "none");
  EXPECT_TRUE(none.contains("nearest"));
  expect_refused(c, "/api/pick?frame=1&id=99999999", 404);
}

TEST_F(ServeRecording, ExportIsAnMp4ThroughRender) {
  auto c = server_->client();
  auto r = c.Get("/api/export.mp4?from=0&to=2&size=320x180&camera=follow:24");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->get_header_value("Content-Type"), "video/mp4");
  ASSERT_GT(r->body.size(), 100u);
  EXPECT_EQ(r->body.substr(4, 4), "ftyp");  // an MP4 box
}

TEST_F(ServeRecording, SignalsHaveOneRowPerFrame) {
  auto c = server_->client();
  const json s = get_json(c, "/api/signals");
  ss::RecordingReader rec(kGolden);
  ASSERT_EQ(s["x_mm"].size(), rec.frames());
  for (const char* k : {"y_minus_y0_mm", "theta_deg", "h_minus_h0_mm", "heap"}) EXPECT_EQ(s[k].size(), rec.frames()) << k;
  EXPECT_DOUBLE_EQ(s["x_mm"][1].get<double>(), rec.info(1).travel_x_m * 1e3);
  const json tail = get_json(c, "/api/signals?from=1");
  EXPECT_EQ(tail["x_mm"].size(), rec.frames() - 1);
}

TEST_F(ServeRecording, BadRequestsGetA4xxWithAJsonMessage) {
  auto c = server_->client();
  expect_refused(c, "/api/frame/999.png", 404);
  expect_refused(c, "/api/frame/1.png?layers=grains,bogus", 400);
  expect_refused(c, "/api/frame/1.png?size=99999x100", 400);
  expect_refused(c, "/api/frame/1.png?size=0x100", 400);
  expect_refused(c, "/api/frame/1.png?camera=follow:nan", 400);
  expect_refused(c, "/api/frame/1.png?camera=follow:1e300", 400);
  expect_refused(c, "/api/frame/1.png?force_scale=-1", 400);
  expect_refused(c, "/api/frame/1.png?cmap=nope", 400);
  expect_refused(c, "/api/frame/1.png?colour=red", 400);  // unknown parameter
  expect_refused(c, "/api/frame/1.png?layers=" + std::string(300, 'g'), 400);
  expect_refused(c, "/api/pick?frame=1&x_mm=inf&y_mm=0", 400);
  expect_refused(c, "/api/pick?frame=1&x_mm=1", 400);
  expect_refused(c, "/api/pick?frame=1&x_mm=1&y_mm=1&id=3", 400);
  expect_refused(c, "/api/pick?frame=-1&id=3", 400);
  expect_refused(c, "/api/pick?frame=1&id=12abc", 400);
  expect_refused(c, "/api/signals?from=x", 400);
  expect_refused(c, "/api/export.mp4?from=2&to=1", 400);
  expect_refused(c, "/api/run/start", 405);
  // nothing on disk is served: traversal finds no page
  expect_refused(c, "/../../../../etc/passwd", 404);
  expect_refused(c, "/%2e%2e/%2e%2e/etc/passwd", 404);
  expect_refused(c, "/..%2f..%2fetc%2fpasswd", 404);
  expect_refused(c, "/recording.ssrec", 404);
  // run controls belong to a live run
  auto r = c.Post("/api/run/start");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 409);
  // a foreign Host (DNS rebinding), a foreign Origin, an oversized body
  {
    httplib::Headers h = {{"Host", "evil.example:80"}};
    auto e = c.Get("/api/info", h);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->status, 403) << e->body;
  }
  {
    httplib::Headers h = {{"Origin", "http://evil.example"}};
    auto e = c.Post("/api/run/pause", h, "", "text/plain");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->status, 403) << e->body;
  }
  {
    auto e = c.Post("/api/run/step", std::string(100000, 'x'), "text/plain");
    ASSERT_TRUE(e);
    EXPECT_EQ(e->status, 413);
  }
}

TEST_F(ServeRecording, SeveralClientsAtOnce) {
  std::vector<std::thread> th;
  std::atomic<int> ok{0};
  for (int t = 0; t < 4; ++t)
    th.emplace_back([&, t] {
      auto c = server_->client();
      for (int i = 0; i < 6; ++i) {
        // different sizes and layers on different worker threads: one render thread serves them all
        auto r = c.Get(("/api/frame/" + std::to_string((t + i) % 3) + ".png?size=" + (i % 2 ? "320x180" : "480x270") +
                        (t % 2 ? "&layers=grains,speed" : "")).c_str());
        if (r && r->status == 200 && r->body.size() > 8 && r->body.compare(1, 3, "PNG") == 0) ++ok;
        auto p = c.Get("/api/info");
        if (p && p->status == 200) ++ok;
      }
    });
  for (auto& t : th) t.join();
  EXPECT_EQ(ok.load(), 4 * 6 * 2);
}

TEST(ServeRecordingStop, CtrlCStopsItCleanly) {
  const fs::path d = cli_test::fresh_dir("serve", "stop");
  Server s({kGolden, "-q"}, (d / "serve.log").string());
  ASSERT_GT(s.port, 0);
  auto c = s.client();
  ASSERT_TRUE(c.Get("/api/info"));
  EXPECT_EQ(s.stop(), 0) << cli_test::slurp(d / "serve.log");
  EXPECT_NE(cli_test::slurp(d / "serve.log").find("stopped"), std::string::npos);
}

TEST(ServeRecordingStop, ARecordingThatIsNotThereIsOneErrorLine) {
  const cli_test::Result r = cli_test::sh("serve /nonexistent/recording.ssrec --port 0");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/recording.ssrec"), std::string::npos) << r.out;
}

// ---- live ----------------------------------------------------------------------------------------

const char* kTinyScene =
    "[scene]\nname = \"tiny_serve\"\n[bed]\nlength_mm = 25\nthickness_mm = 2\n[contact]\nkn_N_per_m = 100\n"
    "[slider]\nlength_mm = 4\nmass_g = 0.005\n[run]\ndistance_mm = 3\nrest_time_s = 0.002\n"
    "[window]\nahead_mm = 3\nbehind_mm = 4\n[output]\nwidth_px = 320\nheight_px = 180\nview_width_mm = 12\n"
    "recording_every_mm = 0.5\n";

json wait_info(httplib::Client& c, const std::function<bool(const json&)>& until, double seconds) {
  json j;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
    auto r = c.Get("/api/info");
    if (r && r->status == 200) {
      j = json::parse(r->body);
      if (until(j)) return j;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return j;
}

TEST(ServeLive, PausedRunStepsOneFrameKeepsIdsAndLeavesACheckpoint) {
  const fs::path d = cli_test::fresh_dir("serve", "live");
  const std::string scene = (d / "tiny.toml").string();
  std::ofstream(scene) << kTinyScene;
  Server s({scene, "--paused", "-q", "--out", (d / "out").string(), "--cache", (d / "cache").string()},
           (d / "serve.log").string());
  ASSERT_GT(s.port, 0) << cli_test::slurp(d / "serve.log");
  auto c = s.client();
  json j = wait_info(c, [](const json& i) { return i["frames"] == 1 && i["run"]["state"] == "paused"; }, 120);
  ASSERT_EQ(j["frames"], 1) << j.dump() << cli_test::slurp(d / "serve.log");
  ASSERT_EQ(j["run"]["state"], "paused") << j.dump();
  EXPECT_EQ(j["mode"], "live");
  EXPECT_EQ(j["stable_ids"], true);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(get_json(c, "/api/info")["frames"], 1);  // paused: no frame more
  // a grain ahead of the slider, in frame 0
  ss::RecordingReader rec((d / "out" / "recording.ssrec").string());
  const ss::FrameSnapshot f0 = rec.read(0);
  size_t g = 0;
  double best = 1e9;
  for (size_t i = 0; i < f0.grain_count(); ++i) {
    const double dist = std::hypot(f0.x_m[i] - f0.tool_x_m, f0.y_m[i] - (f0.tool_y_m - 1e-3));
    if (!f0.fixed[i] && dist < best) best = dist, g = i;
  }
  const json p0 = get_json(c, "/api/pick?frame=0&x_mm=" + std::to_string(f0.x_m[g] * 1e3) + "&y_mm=" + std::to_string(f0.y_m[g] * 1e3));
  ASSERT_EQ(p0["kind"], "grain");
  EXPECT_EQ(p0["id"], f0.grain_id[g]);
  // one step: one frame more, paused again
  auto r = c.Post("/api/run/step");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  j = wait_info(c, [](const json& i) { return i["frames"] == 2 && i["run"]["state"] == "paused"; }, 60);
  ASSERT_EQ(j["frames"], 2) << j.dump();
  ASSERT_EQ(j["run"]["state"], "paused") << j.dump();
  // the grain of frame 0 by its id in frame 1: the same grain, moved at most a little
  const json p1 = get_json(c, "/api/pick?frame=1&id=" + std::to_string(p0["id"].get<int>()));
  ASSERT_EQ(p1["kind"], "grain");
  EXPECT_LT(std::hypot(p1["x_mm"].get<double>() - p0["x_mm"].get<double>(), p1["y_mm"].get<double>() - p0["y_mm"].get<double>()),
            0.3) << p0.dump() << "\n" << p1.dump();
  EXPECT_NEAR(p1["d_mm"].get<double>(), p0["d_mm"].get<double>(), 1e-12);
  // Ctrl-C: the run stops at its next step and keeps a checkpoint, as `run` does
  EXPECT_EQ(s.stop(), 130) << cli_test::slurp(d / "serve.log");
  EXPECT_TRUE(fs::exists(d / "out" / "checkpoint.state")) << cli_test::slurp(d / "serve.log");
  EXPECT_TRUE(fs::exists(d / "out" / "signals.csv"));
  const cli_test::Result resumed = cli_test::sh("run --resume " + (d / "out").string() + " -q --cache " + (d / "cache").string());
  EXPECT_EQ(resumed.code, 0) << resumed.out;
  EXPECT_TRUE(fs::exists(d / "out" / "summary.json"));
}

// ---- end to end, in headless Chromium ------------------------------------------------------------

std::string chromium(const std::vector<std::string>& extra, const std::string& url, const fs::path& profile) {
  std::string cmd = "timeout 60 /usr/bin/chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
                    "--disable-background-networking --disable-component-update --disable-sync --user-data-dir=" +
                    profile.string() + " --virtual-time-budget=20000 --window-size=1400,1000";
  for (const auto& e : extra) cmd += " " + e;
  cmd += " '" + url + "' 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  pclose(p);
  return out;
}

double num(const json& v) { return std::stod(v.get<std::string>()); }

TEST(ServeBrowser, PageStepsTogglesPicksAndShowsTheApisNumbers) {
  if (!fs::exists("/usr/bin/chromium"))
    GTEST_SKIP() << "chromium is not installed (/usr/bin/chromium): the browser test is skipped; scripts/install-deps.sh installs it";
  const fs::path d = cli_test::fresh_dir("serve", "browser");
  Server s({kGolden, "-q"}, (d / "serve.log").string());
  ASSERT_GT(s.port, 0);
  auto c = s.client();
  const json info = get_json(c, "/api/info");
  // the page's view of frame 1 with forces off: where the test's grain is, in image pixels
  std::string layers;
  for (const auto& l : info["default_layers"])
    if (l != "forces") layers += (layers.empty() ? "" : ",") + l.get<std::string>();
  auto fr = c.Get(("/api/frame/1.png?layers=" + layers).c_str());
  ASSERT_TRUE(fr);
  ASSERT_EQ(fr->status, 200);
  const json v = json::parse(fr->get_header_value("X-Sandslider-View"));
  ss::RecordingReader rec(kGolden);
  const ss::FrameSnapshot f = rec.read(1);
  // the mobile grain with the most contacts that lies in the view
  std::vector<int> z(f.grain_count(), 0);
  for (const auto& k : f.contacts) {
    ++z[size_t(k.i)];
    if (k.j >= 0) ++z[size_t(k.j)];
  }
  const double W = v["width_px"], H = v["height_px"], ppm = v["px_per_mm"], x0 = v["x0_mm"], y0 = v["y0_mm"];
  long g = -1;
  double gx = 0, gy = 0;
  for (size_t i = 0; i < f.grain_count(); ++i) {
    const double px = (f.x_m[i] * 1e3 - x0) * ppm, py = H - (f.y_m[i] * 1e3 - y0) * ppm;
    if (f.fixed[i] || px < 20 || px > W - 20 || py < 20 || py > H - 20) continue;
    if (g < 0 || z[i] > z[size_t(g)]) g = long(i), gx = px, gy = py;
  }
  ASSERT_GE(g, 0);
  const json api = get_json(c, "/api/pick?frame=1&id=" + std::to_string(g));
  const std::string url = "http://127.0.0.1:" + std::to_string(s.port) + "/?test=1&frame=0&steps=1&off=forces&click=" +
                          std::to_string(gx) + "," + std::to_string(gy);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string dom = chromium({"--dump-dom"}, url, d / "profile1");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, std::regex(R"(<pre id="test-result"[^>]*>([^<]*)</pre>)"))) << dom.substr(0, 3000);
  const json r = json::parse(m[1].str(), nullptr, false);
  ASSERT_TRUE(r.is_object()) << m[1].str();
  EXPECT_EQ(r["frame"], 1);  // frame 0, then one step
  EXPECT_EQ(std::find(r["layers"].begin(), r["layers"].end(), "forces"), r["layers"].end()) << r.dump();
  EXPECT_EQ(r["img"], std::to_string(int(W)) + "x" + std::to_string(int(H)));
  EXPECT_EQ(r["traces"], rec.frames());
  const json& p = r["pick"];
  ASSERT_TRUE(p["id"].is_string()) << r.dump();
  EXPECT_EQ(std::stol(p["id"].get<std::string>()), g) << r.dump();
  EXPECT_NEAR(num(p["x_mm"]), api["x_mm"].get<double>(), 1e-5 * std::fabs(api["x_mm"].get<double>()));
  EXPECT_NEAR(num(p["y_mm"]), api["y_mm"].get<double>(), 1e-5 * std::fabs(api["y_mm"].get<double>()) + 1e-6);
  EXPECT_NEAR(num(p["vy_mm_s"]), api["vy_mm_s"].get<double>(), 1e-4 * std::fabs(api["vy_mm_s"].get<double>()) + 1e-9);
  ASSERT_EQ(p["contacts"].size(), api["contacts"].size()) << r.dump();
  for (size_t k = 0; k < api["contacts"].size(); ++k) {
    EXPECT_EQ(p["contacts"][k]["with"], api["contacts"][k]["with"]);
    const double fn = api["contacts"][k]["fn_N"];
    EXPECT_NEAR(num(p["contacts"][k]["fn"]), fn, 1e-4 * std::fabs(fn)) << k;
  }
  EXPECT_NEAR(num(p["sum_y"]), api["sum_N"][1].get<double>(), 1e-4 * std::fabs(api["sum_N"][1].get<double>()) + 1e-15);
  EXPECT_NEAR(num(p["weight"]), api["weight_N"].get<double>(), 1e-4 * api["weight_N"].get<double>());
  // the same state as a picture
  const fs::path shot = d / "viewer.png";
  (void)chromium({"--screenshot=" + shot.string(), "--hide-scrollbars"}, url, d / "profile2");
  ASSERT_TRUE(fs::exists(shot));
  const ss::Image img = ss::read_png(shot.string());
  EXPECT_EQ(img.width, 1400);
  EXPECT_GT(img.height, 500);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(secs, 60.0);
  std::printf("browser test: %.1f s; screenshot %s\n", secs, shot.c_str());
}

}  // namespace
