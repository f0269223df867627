// The Tool interface: a rigid body driven over the bed (the slider, physics/tools/slider.h),
// stepped by World::step() (physics/engine/world.h) at the points named below. A new tool is a
// class in this folder that implements it and is added to World::tools.
#pragma once

#include <cstddef>
#include <string>

namespace ss {

class World;

// A rigid tool (the slider, later a plate or a wheel): integrated by us in double, forces on the
// grains through the same contact law. Called at the matching points of World::step().
class Tool {
 public:
  virtual ~Tool() = default;
  virtual void first_half(World& w, double dt) = 0;   // half kick + drift
  virtual void forces(World& w, double dt) = 0;       // contact forces with the grains
  virtual void second_half(World& w, double dt) = 0;  // half kick
  // true if the tool moved far enough that the neighbour candidates must be rebuilt
  virtual bool needs_rebuild(const World&) const { return false; }
  virtual void on_rebuild(World&) {}
  // Its whole state as bytes, for checkpoints (continuation must be bitwise identical).
  virtual void save(std::string& out) const = 0;
  // grains: how many grains the state being loaded holds; every grain index the tool saved is
  // checked against it. Throws std::runtime_error on a bad size or an index out of range.
  virtual void load(const std::string& in, size_t grains) = 0;
};

}  // namespace ss
