// A second tool, written as docs/architecture.md's "Recipe: add a tool" says, in this one file:
// a cylinder of three disks (a rigid bar) pushed through the bed at constant velocity and
// height. It has its own drive (kinematic: whatever force holds the velocity), its own work meter
// and its own probes, and goes through everything downstream of the step — snapshot, energy
// account, Box2D queries, renderer, recording, export, re-render — through the Tool interface
// alone; the slider's files are not touched.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include <algorithm>
#include <unordered_map>

#include "physics/analysis/energy.h"
#include "physics/analysis/rigid_world.h"
#include "physics/engine/world.h"
#include "physics/io/export.h"
#include "physics/io/recording.h"
#include "physics/snapshot/snapshot_build.h"
#include "physics/tools/tool.h"
#include "render/renderer.h"

namespace {

using namespace ss;

class Pusher final : public Tool {
 public:
  // disks of radius r at (x + k 2r, y), k = 0..n-1, moving at (vx, 0); a notional mass for the
  // kinetic energy (the motion is imposed, so the mass does not enter the dynamics)
  Pusher(double x, double y, double r, int n, double vx) : x_(x), y_(y), r_(r), n_(n), vx_(vx) {
    fx_.assign(n, 0.0);
    fy_.assign(n, 0.0);
  }

  // --- stepping ---
  void first_half(World&, double dt) override { x_ += vx_ * dt; }
  void forces(World& w, double dt) override {
    GrainState& g = w.grains;
    std::unordered_map<uint64_t, PairHistory> old;
    for (const auto& p : pairs_) old[(uint64_t(p.disk) << 32) | p.grain] = p.h;
    pairs_.clear();
    contacts_.clear();
    std::fill(fx_.begin(), fx_.end(), 0.0);
    std::fill(fy_.begin(), fy_.end(), 0.0);
    for (uint32_t k = 0; k < uint32_t(n_); ++k) {
      const double cx = x_ + 2.0 * r_ * k;
      for (uint32_t i = 0; i < g.size(); ++i) {
        if (g.fixed[i]) continue;
        const double dx = g.x[i] - cx, dy = g.y[i] - y_, rsq = dx * dx + dy * dy, rs = g.r[i] + r_;
        if (rsq >= rs * rs) continue;
        ToolPair p{k, i, PairHistory{}};
        if (auto it = old.find((uint64_t(k) << 32) | i); it != old.end()) p.h = it->second;
        PairInput in{dx, dy, rsq, g.r[i], r_, g.vx[i] - vx_, g.vy[i], g.w[i], 0.0, g.m[i]};
        const PairForce f = w.grain_law().pair(in, p.h, dt);
        pairs_.push_back(p);
        if (g.active[i]) {
          g.fx[i] += f.fx;
          g.fy[i] += f.fy;
          g.tq[i] -= g.r[i] * f.tor;
          g.tq[i] += f.roll;
        }
        fx_[k] -= f.fx;
        fy_[k] -= f.fy;
        const double rr = std::sqrt(rsq);
        contacts_.push_back({k, i, f.fn, f.ft, dx / rr, dy / rr});
      }
    }
  }
  void second_half(World&, double) override {}
  void save(std::string& out) const override {
    auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
    put(&x_, sizeof x_);
    const uint64_t np = pairs_.size();
    put(&np, sizeof np);
    for (const auto& p : pairs_) put(&p, sizeof p);
  }
  void load(const std::string& in, size_t grains) override {
    size_t pos = 0;
    auto get = [&](void* p, size_t n) {
      if (pos + n > in.size()) throw std::runtime_error("pusher state truncated");
      std::memcpy(p, in.data() + pos, n);
      pos += n;
    };
    get(&x_, sizeof x_);
    uint64_t np = 0;
    get(&np, sizeof np);
    if (np > in.size()) throw std::runtime_error("pusher state: bad pair count");
    pairs_.resize(np);
    for (auto& p : pairs_) {
      get(&p, sizeof p);
      if (p.grain >= grains || p.disk >= uint32_t(n_)) throw std::runtime_error("pusher state: bad pair");
    }
  }

  // --- what the rest of the code reads ---
  std::string kind() const override { return "pusher"; }
  ToolPose pose() const override { return {x_, y_, 0.0, vx_, 0.0, 0.0}; }
  size_t disk_count() const override { return size_t(n_); }
  ToolDisk disk(size_t k) const override {
    return {x_ + 2.0 * r_ * double(k), y_, r_, vx_, 0.0, 0.0, fx_[k], fy_[k]};
  }
  const std::vector<ToolContact>& contacts() const override { return contacts_; }
  const std::vector<ToolPair>& pairs() const override { return pairs_; }
  double grain_friction() const override { return friction_; }
  void set_friction(double mu) { friction_ = mu; }

  // --- energy: kinetic and potential energy are constant; the drive works against the grains ---
  double kinetic_energy_J() const override { return 0.5 * kMass * vx_ * vx_; }
  double potential_energy_J(double g) const override { return kMass * g * y_; }
  std::unique_ptr<ToolWorkMeter> make_work_meter() const override { return std::make_unique<Meter>(*this); }

  // --- probes ---
  std::vector<std::string> probe_names() const override { return {"push_force_N", "lift_force_N", "contacts"}; }
  std::vector<double> probe_values(const World&) const override {
    double fx = 0, fy = 0;
    for (int k = 0; k < n_; ++k) fx += fx_[k], fy += fy_[k];
    return {-fx, fy, double(contacts_.size())};  // the drive holds the velocity: it pushes with -F_grains,x
  }
  double grains_fx() const {
    double fx = 0;
    for (double f : fx_) fx += f;
    return fx;
  }

 private:
  // W_drive = sum of F_drive dx, F_drive = -F_grains,x (trapezoid between steps)
  class Meter final : public ToolWorkMeter {
   public:
    explicit Meter(const Pusher& p) : p_(p) {}
    void begin(const World&) override {
      last_f_ = -p_.grains_fx();
      last_x_ = p_.x_;
    }
    void after_step(const World&) override {
      const double f = -p_.grains_fx();
      drive_J_ += 0.5 * (last_f_ + f) * (p_.x_ - last_x_);
      last_f_ = f;
      last_x_ = p_.x_;
    }
    void save(nlohmann::json& j) const override {
      ToolWorkMeter::save(j);
      j["pusher_last_f"] = last_f_;
      j["pusher_last_x"] = last_x_;
    }
    void load(const nlohmann::json& j) override {
      ToolWorkMeter::load(j);
      last_f_ = j.at("pusher_last_f");
      last_x_ = j.at("pusher_last_x");
    }

   private:
    const Pusher& p_;
    double last_f_ = 0, last_x_ = 0;
  };

  static constexpr double kMass = 0.01;
  double x_, y_, r_;
  int n_;
  double vx_;
  double friction_ = 0.8;
  std::vector<double> fx_, fy_;
  std::vector<ToolPair> pairs_;
  std::vector<ToolContact> contacts_;
};

constexpr double kD = 0.5e-3;

// A box of 40 d with a fixed floor row and a few rows of mobile grains, settled a little.
std::unique_ptr<World> small_bed() {
  Scene s;
  s.name = "pusher";
  s.grains.diameter_m = kD;
  s.bed.length_m = 40 * kD;
  s.slider.enabled = false;
  auto w = std::make_unique<World>(s);
  const double r = 0.5 * kD;
  for (int c = 0; c < 40; ++c) w->grains.add((c + 0.5) * kD, 0.0, r, w->areal_density(), true);
  for (int row = 0; row < 5; ++row)
    for (int c = 0; c < 38; ++c) {
      const double rr = r * (0.9 + 0.1 * ((c * 7 + row * 3) % 5) / 4.0);
      w->grains.add((c + 1.0 + 0.5 * (row % 2)) * kD, (row + 1) * 0.92 * kD, rr, w->areal_density(), false);
    }
  w->init();
  w->run(2000);
  return w;
}

int differing_pixels(const Image& a, const Image& b) {
  int n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const Rgba p = a.at(x, y), q = b.at(x, y);
      n += (p.r != q.r || p.g != q.g || p.b != q.b || p.a != q.a) ? 1 : 0;
    }
  return n;
}

}  // namespace

TEST(ToolPusher, RunsRendersRecordsExportsAndReRendersThroughTheToolInterface) {
  auto wp = small_bed();
  World& w = *wp;
  // through the top rows of the bed, at 5 d/s
  auto tool = std::make_unique<Pusher>(6 * kD, 4.5 * kD, 0.75 * kD, 3, 10 * kD);
  Pusher* p = tool.get();
  w.tools.push_back(std::move(tool));
  w.init();
  EnergyAccount energy;
  energy.begin(w, p);
  int max_contacts = 0;
  for (int k = 0; k < 4000; ++k) {
    w.step();
    energy.after_step(w, p);
    max_contacts = std::max<int>(max_contacts, int(p->contacts().size()));
  }
  ASSERT_GT(max_contacts, 0) << "the pusher never touched a grain";

  // probes: its own columns
  ASSERT_EQ(p->probe_names().size(), p->probe_values(w).size());
  EXPECT_EQ(p->probe_names()[0], "push_force_N");

  // energy: its drive did work on the bed, and the balance of the account closes
  const EnergyReport er = energy.report(w, p);
  EXPECT_GT(er.drive_work_J, 0.0);
  EXPECT_TRUE(std::isfinite(er.balance_error_J));
  EXPECT_LT(std::fabs(er.relative_error), 0.05) << er.to_json().dump();
  // the account's checkpoint keeps the meter's readings
  EnergyAccount again;
  again.load(energy.save(), p);
  EXPECT_EQ(again.report(w, p).drive_work_J, er.drive_work_J);

  // save/load of the tool
  std::string st;
  p->save(st);
  Pusher q(0, 0, 0.75 * kD, 3, 10 * kD);
  q.load(st, w.grains.size());
  std::string st2;
  q.save(st2);
  EXPECT_EQ(st, st2);

  // snapshot
  const FrameSnapshot f = make_snapshot(w, p);
  ASSERT_TRUE(f.has_tool);
  EXPECT_EQ(f.tool_kind, "pusher");
  ASSERT_EQ(f.tool_disks.size(), 3u);
  EXPECT_EQ(f.tool_x_m, p->pose().x_m);
  size_t tool_contacts = 0;
  for (const auto& c : f.contacts) tool_contacts += c.j < 0 ? 1 : 0;
  EXPECT_EQ(tool_contacts, p->contacts().size());

  // scene queries: the Box2D mirror picks the tool's middle disk at its centre
  RigidWorld rw(kD);
  rw.sync(w, p);
  const auto hit = rw.pick(f.tool_disks[1].x_m, f.tool_disks[1].y_m);
  ASSERT_TRUE(hit.hit);
  EXPECT_EQ(hit.grain, -2);

  // render: the "slider" layer draws the tool's disks
  RenderOptions opt;
  opt.width = 320;
  opt.height = 180;
  opt.camera = Camera::fixed(0.0, -kD, 40 * kD);
  opt.layers = {"grains", "slider", "forces"};
  Renderer ren;
  const Image live = ren.render(f, opt);
  FrameSnapshot no_tool = f;
  no_tool.has_tool = false;
  no_tool.tool_disks.clear();
  no_tool.contacts.erase(std::remove_if(no_tool.contacts.begin(), no_tool.contacts.end(),
                                        [](const SnapshotContact& c) { return c.j < 0; }),
                         no_tool.contacts.end());
  EXPECT_GT(differing_pixels(live, ren.render(no_tool, opt)), 100) << "the tool is not drawn";

  // record, read back, export and re-render
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ss_tool_pusher_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "pusher.ssrec").string();
  {
    RecordingWriter rec(path, "pusher", "[scene]\nname = \"pusher\"\n", nlohmann::json::object());
    rec.append(f, p->pose().x_m);
    rec.close();
  }
  RecordingReader rd(path);
  ASSERT_EQ(rd.frames(), 1u);
  const FrameSnapshot g = rd.read(0);
  EXPECT_TRUE(g.has_tool);
  EXPECT_EQ(g.tool_kind, "pusher");
  ASSERT_EQ(g.tool_disks.size(), f.tool_disks.size());
  for (size_t k = 0; k < g.tool_disks.size(); ++k) {
    EXPECT_EQ(g.tool_disks[k].x_m, f.tool_disks[k].x_m);
    EXPECT_EQ(g.tool_disks[k].fx_N, f.tool_disks[k].fx_N);
  }
  std::ostringstream dump;
  write_lammps_dump(dump, g);
  int type2 = 0;
  std::istringstream lines(dump.str());
  for (std::string line; std::getline(lines, line);) {
    std::istringstream ls(line);
    long id = 0;
    int type = 0;
    if (ls >> id >> type && type == 2 && line.find("ITEM") == std::string::npos) ++type2;
  }
  EXPECT_EQ(type2, 3) << "the tool's disks are type 2 atoms of the dump";
  const Image again_img = ren.render(g, opt);
  EXPECT_EQ(differing_pixels(live, again_img), 0) << "the recorded frame re-renders as the live one";
  fs::remove_all(dir);
}
