// The Box2D side of the world, for scene queries (picking, ray casts): a b2World that mirrors the
// floor grains, the mobile grains of a range of x, and the tool's disks as circle fixtures.
// Nothing is ever stepped in it — the dynamics are ours, in double (docs/design.md) — so it is
// synchronised on demand, before a query.
//
// Box2D 2.4 is tuned for objects of about one length unit and has 1 m baked in as its unit
// (b2_lengthUnitsPerMeter is a compile-time #define in b2_settings.h), so the mirror works in units of the mean grain diameter d: at x = 3 m
// (6000 d) a float coordinate still resolves 5e-4 d, plenty for picking and bins of one d.
#pragma once

#include <memory>
#include <vector>

class b2World;
class b2Body;

namespace ss {

class World;
class Tool;

class RigidWorld {
 public:
  explicit RigidWorld(double unit_m);
  ~RigidWorld();
  RigidWorld(const RigidWorld&) = delete;
  RigidWorld& operator=(const RigidWorld&) = delete;

  // Mirrors every grain with x in [xlo, xhi] (all when xlo > xhi) and the tool (if any).
  void sync(const World& w, const Tool* tool, double xlo_m = 1.0, double xhi_m = 0.0);

  struct Hit {
    bool hit = false;
    int grain = -1;       // grain index, or -1 - k for the tool's disk k
    double y_m = 0.0;     // height of the hit point
  };
  // A vertical ray from (x, y_from) down to y_to; the first grain (or floor grain) it meets.
  // The tool's disks are ignored unless include_tool.
  Hit ray_down(double x_m, double y_from_m, double y_to_m, bool include_tool = false) const;
  // The grain (or the tool's disk, as -1 - k) whose disk contains the point; -1 - 1e9 style "none" is
  // reported as hit = false.
  Hit pick(double x_m, double y_m) const;

  size_t mirrored_grains() const;
  b2World& b2() { return *world_; }

 private:
  double unit_;
  std::unique_ptr<b2World> world_;
  std::vector<b2Body*> grain_body_;
  b2Body* tool_body_ = nullptr;
  size_t tool_disks_ = 0;
};

}  // namespace ss
