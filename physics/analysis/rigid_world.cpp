#include "physics/analysis/rigid_world.h"

#include <box2d/box2d.h>

#include <cmath>

#include "physics/tools/tool.h"
#include "physics/engine/world.h"

namespace ss {

namespace {
// user data: grain index + 1 for grains, -(k + 1) for the tool's disk k
inline uintptr_t encode(long v) { return static_cast<uintptr_t>(v); }
inline long decode(uintptr_t v) { return static_cast<long>(v); }
}  // namespace

RigidWorld::RigidWorld(double unit_m) : unit_(unit_m), world_(std::make_unique<b2World>(b2Vec2(0.0f, 0.0f))) {
  world_->SetAllowSleeping(false);
}

RigidWorld::~RigidWorld() = default;

size_t RigidWorld::mirrored_grains() const {
  size_t n = 0;
  for (auto* b : grain_body_) n += b != nullptr;
  return n;
}

void RigidWorld::sync(const World& w, const Tool* tool, double xlo, double xhi) {
  const GrainState& g = w.grains;
  const bool all = xlo > xhi;
  if (grain_body_.size() < g.size()) grain_body_.resize(g.size(), nullptr);
  for (size_t i = 0; i < g.size(); ++i) {
    const bool want = g.fixed[i] || all || (g.x[i] >= xlo && g.x[i] <= xhi);
    b2Body*& b = grain_body_[i];
    if (!want) continue;
    const b2Vec2 p(static_cast<float>(g.x[i] / unit_), static_cast<float>(g.y[i] / unit_));
    if (!b) {
      b2BodyDef bd;
      bd.type = b2_staticBody;
      bd.position = p;
      b = world_->CreateBody(&bd);
      b2CircleShape c;
      c.m_radius = static_cast<float>(g.r[i] / unit_);
      b2FixtureDef fd;
      fd.shape = &c;
      fd.userData.pointer = encode(static_cast<long>(i) + 1);
      b->CreateFixture(&fd);
    } else if (!g.fixed[i] && (b->GetPosition().x != p.x || b->GetPosition().y != p.y)) {
      b->SetTransform(p, 0.0f);
    }
  }
  if (tool) {
    const ToolPose pose = tool->pose();
    if (!tool_body_ || tool_disks_ != tool->disk_count()) {
      if (tool_body_) world_->DestroyBody(tool_body_);
      b2BodyDef bd;
      bd.type = b2_kinematicBody;
      tool_body_ = world_->CreateBody(&bd);
      // the disks in the tool's frame (a rigid tool: fixed in it), from their world positions
      const double c = std::cos(pose.theta_rad), sn = std::sin(pose.theta_rad);
      for (size_t k = 0; k < tool->disk_count(); ++k) {
        const ToolDisk d = tool->disk(k);
        const double wx = d.x_m - pose.x_m, wy = d.y_m - pose.y_m;
        b2CircleShape sh;
        sh.m_p.Set(static_cast<float>((c * wx + sn * wy) / unit_), static_cast<float>((-sn * wx + c * wy) / unit_));
        sh.m_radius = static_cast<float>(d.r_m / unit_);
        b2FixtureDef fd;
        fd.shape = &sh;
        fd.userData.pointer = encode(-static_cast<long>(k) - 1);
        tool_body_->CreateFixture(&fd);
      }
      tool_disks_ = tool->disk_count();
    }
    tool_body_->SetTransform(b2Vec2(static_cast<float>(pose.x_m / unit_), static_cast<float>(pose.y_m / unit_)),
                               static_cast<float>(pose.theta_rad));
  }
}

RigidWorld::Hit RigidWorld::ray_down(double x_m, double y_from_m, double y_to_m, bool include_tool) const {
  struct Cb : b2RayCastCallback {
    bool tool = false;
    float best = 2.0f;
    long id = 0;
    float ReportFixture(b2Fixture* f, const b2Vec2&, const b2Vec2&, float fraction) override {
      const long v = decode(f->GetUserData().pointer);
      if (v < 0 && !tool) return -1.0f;  // ignore, continue
      if (fraction < best) {
        best = fraction;
        id = v;
      }
      return fraction;  // clip the ray to the closest hit so far
    }
  } cb;
  cb.tool = include_tool;
  const b2Vec2 p1(static_cast<float>(x_m / unit_), static_cast<float>(y_from_m / unit_));
  const b2Vec2 p2(static_cast<float>(x_m / unit_), static_cast<float>(y_to_m / unit_));
  world_->RayCast(&cb, p1, p2);
  Hit h;
  if (cb.best > 1.0f) return h;
  h.hit = true;
  h.grain = cb.id > 0 ? static_cast<int>(cb.id - 1) : static_cast<int>(cb.id);
  h.y_m = y_from_m + static_cast<double>(cb.best) * (y_to_m - y_from_m);
  return h;
}

RigidWorld::Hit RigidWorld::pick(double x_m, double y_m) const {
  struct Cb : b2QueryCallback {
    b2Vec2 p;
    long id = 0;
    bool ReportFixture(b2Fixture* f) override {
      if (f->TestPoint(p)) {
        id = decode(f->GetUserData().pointer);
        return false;
      }
      return true;
    }
  } cb;
  cb.p = b2Vec2(static_cast<float>(x_m / unit_), static_cast<float>(y_m / unit_));
  b2AABB box;
  box.lowerBound = cb.p - b2Vec2(1e-4f, 1e-4f);
  box.upperBound = cb.p + b2Vec2(1e-4f, 1e-4f);
  world_->QueryAABB(&cb, box);
  Hit h;
  if (cb.id == 0) return h;
  h.hit = true;
  h.grain = cb.id > 0 ? static_cast<int>(cb.id - 1) : static_cast<int>(cb.id);
  h.y_m = y_m;
  return h;
}

}  // namespace ss
