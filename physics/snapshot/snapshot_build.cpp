#include "physics/snapshot/snapshot_build.h"

#include <cmath>
#include <unordered_map>

#include "physics/tools/tool.h"
#include "physics/engine/world.h"

namespace ss {

FrameSnapshot make_snapshot(const World& w, const Tool* tool, double xlo, double xhi) {
  const GrainState& g = w.grains;
  const Scene& s = w.scene();
  FrameSnapshot f;
  f.scene_name = s.name;
  f.time_s = g.time_s;
  f.step = g.step;
  f.drive_speed_m_s = s.drive.speed_m_s;
  f.heap_speed_fraction = s.run.heap_speed_fraction;
  f.pressure_Pa = s.slider.enabled ? s.pressure_Pa() : 0.0;
  f.mean_diameter_m = s.grains.diameter_m;
  const bool all = xlo > xhi;
  std::unordered_map<uint32_t, int32_t> index;  // grain -> snapshot index
  for (size_t i = 0; i < g.size(); ++i) {
    if (!all && (g.x[i] < xlo || g.x[i] > xhi)) continue;
    index[static_cast<uint32_t>(i)] = static_cast<int32_t>(f.x_m.size());
    f.x_m.push_back(g.x[i]);
    f.y_m.push_back(g.y[i]);
    f.r_m.push_back(g.r[i]);
    f.vx_m_s.push_back(g.vx[i]);
    f.vy_m_s.push_back(g.vy[i]);
    f.omega_rad_s.push_back(g.w[i]);
    f.fixed.push_back(g.fixed[i]);
    f.active.push_back(g.active[i]);
    f.grain_id.push_back(static_cast<int32_t>(i));
  }
  // grain-grain contacts of the list, forces at the current state (dt = 0: no history change)
  const auto& nl = w.neighbors;
  for (uint32_t i : nl.rows) {
    auto ii = index.find(i);
    for (uint32_t k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const uint32_t j = nl.j[k];
      const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j];
      const double rsq = dx * dx + dy * dy, rs = g.r[i] + g.r[j];
      if (rsq >= rs * rs) continue;
      auto jj = index.find(j);
      if (ii == index.end() || jj == index.end()) continue;
      PairHistory h = nl.hist[k];
      PairInput in{dx, dy, rsq, g.r[i], g.r[j], g.vx[i] - g.vx[j], g.vy[i] - g.vy[j], g.w[i], g.w[j],
                   effective_mass(g, i, j)};
      const PairForce pf = w.grain_law().pair(in, h, 0.0);
      const double r = std::sqrt(rsq);
      f.contacts.push_back({ii->second, jj->second, pf.fn, pf.ft, dx / r, dy / r});
    }
  }
  if (tool) {
    f.has_tool = true;
    f.tool_kind = tool->kind();
    const ToolPose p = tool->pose();
    f.tool_x_m = p.x_m;
    f.tool_y_m = p.y_m;
    f.tool_theta_rad = p.theta_rad;
    f.tool_vx_m_s = p.vx_m_s;
    f.tool_vy_m_s = p.vy_m_s;
    f.tool_omega_rad_s = p.omega_rad_s;
    for (size_t k = 0; k < tool->disk_count(); ++k) {
      const ToolDisk d = tool->disk(k);
      f.tool_disks.push_back({d.x_m, d.y_m, d.r_m, d.fx_N, d.fy_N});
    }
    for (const auto& c : tool->contacts()) {
      auto ii = index.find(c.grain);
      if (ii == index.end()) continue;
      f.contacts.push_back({ii->second, -1 - static_cast<int32_t>(c.disk), c.fn, c.ft, c.nx, c.ny});
    }
  }
  return f;
}

}  // namespace ss
