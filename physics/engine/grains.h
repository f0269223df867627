// The changing state of the grains: double-precision structure of arrays (docs/design.md: float
// positions cannot resolve the overlaps). Fixed grains (the floor) have zero inverse mass.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ss {

struct GrainState {
  // per grain
  std::vector<double> x, y;        // centre [m]
  std::vector<double> vx, vy, w;   // velocity [m/s], angular velocity [rad/s] (ccw)
  std::vector<double> fx, fy, tq;  // force [N], torque [N m] of the current step
  // contact.dashpot_velocity = predicted only (empty otherwise): (dt/2) a(n) of this step, the
  // change from v(n+1/2) to the dashpots' estimate of v(n+1); zero for grains not integrated.
  // Scratch of the step (World::step), not state: each step derives it from the forces.
  std::vector<double> pvx, pvy, pw;
  std::vector<double> r;           // radius [m]
  std::vector<double> m;           // mass [kg]
  std::vector<double> inv_m;       // 1/m, 0 for fixed grains
  std::vector<double> inv_I;       // 1/(I), I = m r^2 / 2 (a solid disk), 0 for fixed grains
  std::vector<uint8_t> fixed;      // 1 = floor grain, never integrated
  std::vector<uint8_t> active;     // 1 = integrated (inside the active window), set at rebuild
  std::vector<uint32_t> active_list;
  // active_list as runs of consecutive indices: [active_runs[2k], active_runs[2k+1]) (set with it)
  std::vector<uint32_t> active_runs;

  double time_s = 0.0;
  uint64_t step = 0;

  size_t size() const { return x.size(); }
  // Appends a grain at rest. areal_density = rho * thickness [kg/m^2].
  uint32_t add(double x_m, double y_m, double r_m, double areal_density, bool is_fixed);
  void reserve(size_t n);
};

}  // namespace ss
