// A frame snapshot: everything the renderer, recorder and exporters need of one instant, copied
// out of the world so that they never touch the live state. SI units throughout.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace ss {

struct SnapshotContact {
  int32_t i = 0, j = 0;    // grain indices; j = -1 - k for the tool's disk k
  double fn_N = 0.0;       // normal force magnitude (repulsive > 0)
  double ft_N = 0.0;       // tangential force (signed, along t = n rotated +90 deg)
  double nx = 0.0, ny = 0.0;  // unit normal from j to i
};

// One of the tool's disks (physics/tools/tool.h).
struct SnapshotToolDisk {
  double x_m = 0, y_m = 0, r_m = 0;
  double fx_N = 0, fy_N = 0;  // force of the grains on this disk at this instant
};

struct FrameSnapshot {
  std::string scene_name;
  double time_s = 0.0;
  uint64_t step = 0;
  // the drive distance travelled when the frame was taken (signals.csv's x_mm, in m); NaN when not
  // known (a snapshot of a world without a run)
  double travel_m = std::numeric_limits<double>::quiet_NaN();
  double drive_speed_m_s = 0.0;      // v, for the heap threshold and the tool's frame
  double heap_speed_fraction = 0.625;
  double pressure_Pa = 0.0;
  double mean_diameter_m = 0.5e-3;

  // grains (mobile and fixed floor grains)
  std::vector<double> x_m, y_m, r_m, vx_m_s, vy_m_s, omega_rad_s;
  std::vector<uint8_t> fixed;        // 1 = floor grain (never moves)
  std::vector<uint8_t> active;       // 1 = integrated this step (inside the window)
  // The grain's id along a run (its index in the world, which never reorders): stable from frame
  // to frame, while the snapshot index i of a grain changes as grains enter and leave the
  // recorded window. Empty = not known (recordings made before ids were recorded): see id_of().
  std::vector<int32_t> grain_id;

  std::vector<SnapshotContact> contacts;

  // the tool (the slider, or any other Tool: its kind, ToolPose and disks)
  bool has_tool = false;
  std::string tool_kind;             // Tool::kind(), "slider" in recordings made before tools had one
  double tool_x_m = 0, tool_y_m = 0, tool_theta_rad = 0;  // its reference point and pitch
  double tool_vx_m_s = 0, tool_vy_m_s = 0, tool_omega_rad_s = 0;
  std::vector<SnapshotToolDisk> tool_disks;

  size_t grain_count() const { return x_m.size(); }
  int32_t id_of(size_t i) const { return grain_id.empty() ? static_cast<int32_t>(i) : grain_id[i]; }

  // A heap grain: one the run integrates (active), not a floor grain, faster than
  // heap_speed_fraction x v. The run's S_h counts these; the heap layer colours them and its
  // legend counts them over the whole snapshot, so that the two agree.
  bool is_heap_grain(size_t i) const {
    const double vth = heap_speed_fraction * drive_speed_m_s;
    return vth > 0 && (i >= active.size() || active[i]) && !(i < fixed.size() && fixed[i]) &&
           vx_m_s[i] * vx_m_s[i] + vy_m_s[i] * vy_m_s[i] > vth * vth;
  }
  int heap_grains() const {
    int n = 0;
    for (size_t i = 0; i < grain_count(); ++i) n += is_heap_grain(i) ? 1 : 0;
    return n;
  }
};

}  // namespace ss
