// The shell's inspection commands: pick (a grain and its contacts), forces (the frame's contact
// statistics), info (the session and the state hash).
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

void Shell::Impl::cmd_pick(const Words& a) {
  const std::string use = "pick X_mm Y_mm";
  if (a.w.size() != 3) usage("pick: usage: " + use);
  const double px = number(a.w[1], "pick", use) * kMm, py = number(a.w[2], "pick", use) * kMm;
  need_loaded();
  const FrameSnapshot& f = frame();
  // the disk that contains the point; where two overlap, the one whose centre is closer
  int best = 0;  // 0 = none; grain i as i + 1, slider disk k as -1 - k
  double bd = std::numeric_limits<double>::infinity();
  int nearest = 0;
  double nd = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < f.grain_count(); ++i) {
    const double d = std::hypot(f.x_m[i] - px, f.y_m[i] - py);
    if (d <= f.r_m[i] && d < bd) bd = d, best = int(i) + 1;
    if (d - f.r_m[i] < nd) nd = d - f.r_m[i], nearest = int(i) + 1;
  }
  for (size_t k = 0; k < f.tool_disks.size(); ++k) {
    const auto& s = f.tool_disks[k];
    const double d = std::hypot(s.x_m - px, s.y_m - py);
    if (d <= s.r_m && d < bd) bd = d, best = -1 - int(k);
    if (d - s.r_m < nd) nd = d - s.r_m, nearest = -1 - int(k);
  }
  auto name = [](int id) { return id > 0 ? fmt("grain %d", id - 1) : fmt("slider disk %d", -1 - id); };
  if (best == 0) {
    std::string s = fmt("nothing at (%.4f, %.4f) mm", px / kMm, py / kMm);
    if (nearest != 0) s += "; the nearest is " + name(nearest) + fmt(", %.4f mm away (edge to point)", nd / kMm);
    say(s);
    return;
  }
  if (best > 0) {
    const size_t i = size_t(best - 1);
    say(fmt("grain %zu (%s%s): d = %.4f mm, centre (%.5f, %.5f) mm, v = (%.4f, %.4f) mm/s, omega = %.4g rad/s", i,
            f.fixed[i] ? "fixed floor grain" : "mobile",
            f.fixed[i] ? "" : (f.active[i] ? ", active" : ", frozen outside the window"), 2 * f.r_m[i] / kMm,
            f.x_m[i] / kMm, f.y_m[i] / kMm, f.vx_m_s[i] / kMm, f.vy_m_s[i] / kMm, f.omega_rad_s[i]));
  } else {
    const size_t k = size_t(-1 - best);
    const auto& s = f.tool_disks[k];
    say(fmt("slider disk %zu of %zu: d = %.4f mm, centre (%.5f, %.5f) mm; slider v = (%.4f, %.4f) mm/s, omega = "
            "%.4g rad/s; grains on the disk: F = (%.6e, %.6e) N",
            k, f.tool_disks.size(), 2 * s.r_m / kMm, s.x_m / kMm, s.y_m / kMm, f.tool_vx_m_s / kMm,
            f.tool_vy_m_s / kMm, f.tool_omega_rad_s, s.fx_N, s.fy_N));
  }
  // its contacts, as the force of the other body on the picked one: F = fn n + ft t, n from the
  // other to the picked one, t = n turned +90 deg (for j the snapshot's n flips, fn and ft stay)
  const int32_t me = best > 0 ? best - 1 : best;
  std::vector<std::string> rows;
  double sx = 0, sy = 0;
  for (const auto& c : f.contacts) {
    int other;
    double nx, ny;
    if (best > 0 && c.i == me) other = c.j, nx = c.nx, ny = c.ny;
    else if (c.j == me) other = c.i, nx = -c.nx, ny = -c.ny;
    else continue;
    const double fx = c.fn_N * nx - c.ft_N * ny, fy = c.fn_N * ny + c.ft_N * nx;
    sx += fx;
    sy += fy;
    const std::string on = other >= 0 ? fmt("grain %d", other) : fmt("slider disk %d", -1 - other);
    rows.push_back(fmt("    %-16s %13.6e %13.6e   (%+.4f, %+.4f)", on.c_str(), c.fn_N, c.ft_N, nx, ny));
  }
  if (kind == Kind::scene && slider_contacts_unknown() && f.has_tool)
    say("  (grain-slider contacts unknown until the next step: the checkpoint predates their saving)");
  if (rows.empty()) {
    say("  no contact");
    return;
  }
  say(fmt("  %zu contact%s (force on it from each: F = F_n n + F_t t, n from the other body to it, t = n turned +90 deg):",
          rows.size(), rows.size() == 1 ? "" : "s"));
  say(fmt("    %-16s %13s %13s   %s", "with", "F_n [N]", "F_t [N]", "n"));
  for (const auto& r : rows) say(r);
  std::string weight;
  if (best > 0) {
    // a disk of thickness d: m = rho d pi r^2 (World's g)
    const double r = f.r_m[size_t(best - 1)];
    weight = fmt("; its weight m g = %.6e N", scene.grains.density_kg_m3 * scene.grains.diameter_m * M_PI * r * r * 9.81);
  }
  say(fmt("  sum of the contact forces: (%.6e, %.6e) N", sx, sy) + weight);
}

void Shell::Impl::cmd_forces(const Words& a) {
  if (a.w.size() != 1) usage("forces: takes no argument");
  need_loaded();
  const FrameSnapshot& f = frame();
  std::vector<double> fn;
  size_t gg = 0, gs = 0, sliding = 0;
  double ratio_sum = 0;
  size_t ratio_n = 0;
  const double mu_g = scene.contact.friction, mu_s = scene.slider.friction;
  std::vector<int> z(f.grain_count(), 0);
  size_t imax = 0;
  for (size_t q = 0; q < f.contacts.size(); ++q) {
    const auto& c = f.contacts[q];
    fn.push_back(std::fabs(c.fn_N));
    if (fn.back() > fn[imax]) imax = q;
    const bool slider = c.j < 0;
    (slider ? gs : gg)++;
    if (c.fn_N > 0) {
      ratio_sum += std::fabs(c.ft_N) / c.fn_N;
      ++ratio_n;
      if (std::fabs(c.ft_N) >= 0.999 * (slider ? mu_s : mu_g) * c.fn_N) ++sliding;
    }
    if (c.i >= 0 && size_t(c.i) < z.size()) ++z[size_t(c.i)];
    if (c.j >= 0 && size_t(c.j) < z.size()) ++z[size_t(c.j)];
  }
  size_t act = 0, rattlers = 0, zsum = 0;
  for (size_t i = 0; i < f.grain_count(); ++i)
    if (!f.fixed[i] && f.active[i]) {
      ++act;
      zsum += size_t(z[i]);
      if (z[i] == 0) ++rattlers;
    }
  std::string head = kind == Kind::recording ? fmt("frame %zu", frame_k) : std::string("current state");
  say(head + fmt(": %zu contacts (%zu grain-grain incl. floor, %zu grain-slider) among %zu grains (%zu mobile and active)",
                 f.contacts.size(), gg, gs, f.grain_count(), act) +
      (kind == Kind::scene && slider_contacts_unknown() ? " (grain-slider contacts unknown until the next step)" : ""));
  if (fn.empty()) return;
  double mean = 0;
  for (double v : fn) mean += v;
  mean /= double(fn.size());
  std::vector<double> sorted = fn;
  std::sort(sorted.begin(), sorted.end());
  const auto& cm = f.contacts[imax];
  const std::string other = cm.j >= 0 ? fmt("grain %d", cm.j) : fmt("slider disk %d", -1 - cm.j);
  // where that contact is: c_i - (r_i - overlap / 2) n
  std::string at;
  if (cm.i >= 0 && size_t(cm.i) < f.grain_count()) {
    const size_t i = size_t(cm.i);
    double xj = 0, yj = 0, rj = 0;
    bool ok = false;
    if (cm.j >= 0 && size_t(cm.j) < f.grain_count()) {
      xj = f.x_m[size_t(cm.j)], yj = f.y_m[size_t(cm.j)], rj = f.r_m[size_t(cm.j)], ok = true;
    } else if (cm.j < 0 && size_t(-1 - cm.j) < f.tool_disks.size()) {
      const auto& dk = f.tool_disks[size_t(-1 - cm.j)];
      xj = dk.x_m, yj = dk.y_m, rj = dk.r_m, ok = true;
    }
    if (ok) {
      const double overlap = f.r_m[i] + rj - std::hypot(f.x_m[i] - xj, f.y_m[i] - yj);
      const double k = f.r_m[i] - 0.5 * overlap;
      at = fmt(", at (%.3f, %.3f) mm", (f.x_m[i] - k * cm.nx) / kMm, (f.y_m[i] - k * cm.ny) / kMm);
    }
  }
  say(fmt("|F_n| [N]: mean %.4e, median %.4e, p90 %.4e, p99 %.4e, max %.4e (grain %d - %s%s)", mean,
          percentile(sorted, 50), percentile(sorted, 90), percentile(sorted, 99), sorted.back(), cm.i, other.c_str(),
          at.c_str()));
  say(fmt("|F_t|/F_n: mean %.3f; sliding (|F_t| >= 0.999 mu F_n, mu = %g grains, %g slider): %zu (%.1f %%)",
          ratio_n ? ratio_sum / double(ratio_n) : 0.0, mu_g, mu_s, sliding,
          100.0 * double(sliding) / double(fn.size())));
  if (act)
    say(fmt("coordination number Z = %.3f (contacts per mobile active grain, floor and slider included); %zu "
            "rattlers (no contact, %.1f %%)",
            double(zsum) / double(act), rattlers, 100.0 * double(rattlers) / double(act)));
}

// FNV-1a of the state, field by field (state files hold struct padding, so their bytes may
// differ for equal states): every grain array, time and step, the neighbour list's reference
// positions and region, every touching pair's history (sorted), the wall histories (sorted),
// and the slider's pose, velocities, drive and forces. (The slider's own pair histories are
// private to it; a continuation that matches shows that they came back too.)
std::string Shell::Impl::state_hash() {
  const World& w = ex->world();
  const GrainState& g = w.grains;
  std::string b;
  auto put = [&b](const auto& v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); };
  auto vec = [&](const auto& v) {
    put(uint64_t(v.size()));
    for (const auto& x : v) put(x);
  };
  auto hist = [&](const PairHistory& h) {
    put(h.sx), put(h.sy), put(h.eta_n), put(h.eta_t), put(h.touching);
  };
  for (const auto* v : {&g.x, &g.y, &g.vx, &g.vy, &g.w, &g.fx, &g.fy, &g.tq, &g.r, &g.m, &g.inv_m, &g.inv_I}) vec(*v);
  vec(g.fixed), vec(g.active), vec(g.active_list);
  put(g.time_s), put(g.step);
  vec(w.neighbors.x_ref), vec(w.neighbors.y_ref);
  put(w.region.xlo), put(w.region.xhi);
  auto pairs = w.neighbors.touching_pairs();
  std::sort(pairs.begin(), pairs.end(), [](const auto& p, const auto& q) { return std::tie(p.i, p.j) < std::tie(q.i, q.j); });
  put(uint64_t(pairs.size()));
  for (const auto& p : pairs) put(p.i), put(p.j), hist(p.h);
  for (const auto& side : w.wall_hist) {
    std::vector<std::pair<uint32_t, PairHistory>> v(side.begin(), side.end());
    std::sort(v.begin(), v.end(), [](const auto& p, const auto& q) { return p.first < q.first; });
    put(uint64_t(v.size()));
    for (const auto& [i, h] : v) put(i), hist(h);
  }
  const Slider& sl = ex->slider();
  for (double v : {sl.x, sl.y, sl.theta, sl.vx, sl.vy, sl.omega, sl.drive_x0, sl.drive_v, sl.drive_t, sl.pull_force_N,
                   sl.grain_fx, sl.grain_fy, sl.grain_torque})
    put(v);
  vec(sl.disk_fx), vec(sl.disk_fy);
  return fmt("%016llx", static_cast<unsigned long long>(fnv1a(b)));
}

void Shell::Impl::cmd_info(const Words& a) {
  if (a.w.size() != 1) usage("info: takes no argument");
  if (kind == Kind::none) return say("nothing is loaded: `load SCENE.toml` or `load RECORDING.ssrec`");
  if (kind == Kind::recording) {
    say(fmt("source:    recording %s (scene %s), %zu frames, %s", source.c_str(), scene.name.c_str(), rec->frames(),
            rec->damaged() ? "damaged after them" : (rec->finished() ? "finished" : "unfinished")));
    say("frame:     " + frame_line());
  } else {
    say("source:    scene " + source + " (" + scene.name + ")");
    if (scene.slider.enabled)
      say(fmt("scene:     d = %g mm, l = %g mm, m = %g g, P = %.1f Pa, v = %g mm/s, track %g mm",
              scene.grains.diameter_m / kMm, scene.slider.length_m / kMm, scene.slider.mass_kg * 1e3,
              scene.pressure_Pa(), scene.drive.speed_m_s / kMm, scene.run.distance_m / kMm));
    if (!built) {
      say(dead ? "state:     the simulation stopped (" + dead_reason + ")"
               : "state:     the bed is not built yet (at the first step, run, frame, pick, forces, save, record or "
                 "checkpoint save)");
    } else {
      const BedInfo& b = ex->bed();
      say(fmt("bed:       %zu grains on %zu floor grains, h0 = %.3f mm%s", b.grains, b.floor_grains, b.thickness_m / kMm,
              b.file.empty() ? "" : (", " + b.file).c_str()));
      say(fmt("state:     step %llu, ", static_cast<unsigned long long>(ex->world().grains.step)) + state_line() +
          (finished ? " (track finished)" : ""));
      say("hash:      " + state_hash() + " (FNV-1a of the whole state: equal hashes, bitwise equal states)");
    }
  }
  std::string ov;
  for (const auto& o : overrides) ov += (ov.empty() ? "" : " ") + o;
  say("overrides: " + (ov.empty() ? std::string("(none)") : ov));
  say("layers:    " + join(layers));
  say("view:      " + camera_text());
  say(video ? fmt("video:     recording %s, %d frames, %g fps", video->path().c_str(), video->frames(), fps)
            : fmt("video:     none (record at %g fps)", fps));
}

}  // namespace ss::app
