// What `pick` finds in a frame: the grain (or slider disk) under a point, or a grain by its id,
// with its contacts (F_n, F_t, the normal and the force on it from each) and the sum of their
// forces against its weight. The numbers of the shell's `pick` (app/shell.cpp, cmd_pick) as data,
// for `sandslider serve` (app/serve.cpp); the shell keeps its own text for now (app/shell.cpp is
// being split elsewhere; it can call this once that lands).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "physics/snapshot/snapshot.h"

namespace ss::app {

struct PickContact {
  int32_t other = 0;       // the other body: grain index in the frame, or -1 - k for slider disk k
  int32_t other_id = 0;    // the other grain's stable id (FrameSnapshot::id_of), or -1 - k for a disk
  double fn_N = 0, ft_N = 0;
  double nx = 0, ny = 0;   // unit normal from the other body to the picked one
  double fx_N = 0, fy_N = 0;  // force on the picked one from the other: F_n n + F_t t, t = n turned +90 deg
};

struct Pick {
  enum class Kind { none, grain, slider_disk };
  Kind kind = Kind::none;
  size_t index = 0;        // grain index in the frame, or slider disk k
  int32_t id = -1;         // grain: its stable id (the index when the frame has no ids)
  // Kind::none: the nearest body (grain index + 1, or -1 - k for a disk; 0 = nothing at all) and
  // its distance edge to point
  int nearest = 0;
  double nearest_m = 0;
  std::vector<PickContact> contacts;
  double sum_fx_N = 0, sum_fy_N = 0;
};

// The disk that contains (x, y); where two overlap, the one whose centre is closer.
Pick pick_at(const FrameSnapshot& f, double x_m, double y_m);
// The grain of stable id `id` (FrameSnapshot::id_of); Kind::none when the frame does not hold it.
Pick pick_id(const FrameSnapshot& f, int32_t id);
// The weight the shell compares the force sum with: a disk as thick as the mean diameter,
// m g = rho d pi r^2 g with g = 9.81.
double grain_weight_N(double density_kg_m3, double thickness_m, double r_m);

}  // namespace ss::app
