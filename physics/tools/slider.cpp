#include "physics/tools/slider.h"

#include <box2d/box2d.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "physics/laws/history_record.h"

namespace ss {

namespace {
constexpr double kDeg = M_PI / 180.0;
constexpr uint32_t kRollTag = 0x4C4C4F52;  // "ROLL": the state's tail of rolling springs

// Disks from (x0, y0) along direction angle `ang` over `length`, spacing `pitch`, skipping the
// first (it is the corner disk, already placed).
void add_line(std::vector<SliderDisk>& out, double x0, double y0, double ang, double length, double pitch, double r,
              SliderDisk::Part part) {
  if (length <= 0) return;
  const int n = std::max(1, static_cast<int>(std::lround(length / pitch)));
  const double step = length / n;
  for (int k = 1; k <= n; ++k)
    out.push_back({x0 + k * step * std::cos(ang), y0 + k * step * std::sin(ang), r, part});
}
}  // namespace

std::vector<SliderDisk> slider_geometry(const Scene& s) {
  const auto& sp = s.slider;
  const double d = s.grains.diameter_m;
  const double r = 0.5 * sp.disk_diameter_ratio * d;
  const double pitch = sp.disk_spacing_ratio * 2.0 * r;
  const double l = sp.length_m;
  std::vector<SliderDisk> out;
  // bottom plate: n disks from -l/2 to +l/2 (the corner disks belong to the plate)
  const int nb = std::max(2, static_cast<int>(std::lround(l / pitch)) + 1);
  for (int k = 0; k < nb; ++k) out.push_back({-0.5 * l + l * k / (nb - 1), 0.0, r, SliderDisk::Bottom});
  // front spatula from the front corner, at alpha from the horizontal, leaning forward for alpha < 90
  const double alpha = sp.front_angle_deg * kDeg;
  add_line(out, 0.5 * l, 0.0, alpha, sp.front_length_over_l * l, pitch, r, SliderDisk::Front);
  // rear plate from the rear corner, at rear_angle from the horizontal, leaning backward
  const double beta = M_PI - sp.rear_angle_deg * kDeg;
  add_line(out, -0.5 * l, 0.0, beta, sp.rear_length_over_l * l, pitch, r, SliderDisk::Rear);
  if (sp.lid) {
    // a lid from the spatula tip to the rear plate tip keeps grains out of the boat
    const SliderDisk* ftip = nullptr;
    const SliderDisk* rtip = nullptr;
    for (const auto& dk : out) {
      if (dk.part == SliderDisk::Front) ftip = &dk;
      if (dk.part == SliderDisk::Rear) rtip = &dk;
    }
    if (ftip && rtip) {
      const double fx = ftip->bx, fy = ftip->by, rx = rtip->bx, ry = rtip->by;
      const double len = std::hypot(fx - rx, fy - ry);
      std::vector<SliderDisk> lid;
      add_line(lid, rx, ry, std::atan2(fy - ry, fx - rx), len, pitch, r, SliderDisk::Lid);
      if (!lid.empty()) lid.pop_back();  // the last one sits on the spatula tip
      out.insert(out.end(), lid.begin(), lid.end());
    }
  }
  return out;
}

Slider::Slider(const Scene& s, const ContactParams& contact) {
  const auto& sp = s.slider;
  disks_ = slider_geometry(s);
  length_ = sp.length_m;
  mass_ = sp.mass_kg;
  com_bx_ = sp.com_dx_m;
  push_bx_ = sp.push_dx_m;
  push_by_ = sp.push_dy_m;
  spring_k_ = s.drive.spring_N_per_m;
  mode_ = sp.mode;
  skin_ = 0.1 * s.grains.diameter_m;
  law_ = make_contact_law(contact, sp.friction);
  friction_ = sp.friction;
  predict_ = contact.dashpot_velocity == DashpotVelocity::Predicted;

  // Mass data from Box2D: the disks as circle fixtures of equal density, in units of d (Box2D is
  // tuned for objects of about one unit). The inertia about the imposed centre of mass follows by
  // the parallel-axis theorem from the geometric centroid Box2D reports.
  const double d = s.grains.diameter_m;
  b2World world(b2Vec2(0.0f, 0.0f));
  b2BodyDef bd;
  bd.type = b2_dynamicBody;
  b2Body* body = world.CreateBody(&bd);
  for (const auto& dk : disks_) {
    b2CircleShape c;
    c.m_p.Set(static_cast<float>(dk.bx / d), static_cast<float>(dk.by / d));
    c.m_radius = static_cast<float>(dk.r / d);
    b2FixtureDef fd;
    fd.shape = &c;
    fd.density = 1.0f;
    body->CreateFixture(&fd);
  }
  b2MassData md;
  body->GetMassData(&md);
  // scale to the slider's mass; lengths back to metres
  const double mscale = mass_ / md.mass;
  const double gx = md.center.x * d, gy = md.center.y * d;
  const double i_origin = md.I * mscale * d * d;  // about the body origin
  const double i_centroid = i_origin - mass_ * (gx * gx + gy * gy);
  const double cx = com_bx_, cy = 0.0;
  inertia_ = sp.inertia_scale * (i_centroid + mass_ * ((cx - gx) * (cx - gx) + (cy - gy) * (cy - gy)));
  // kicks: on the spatula tip, the last front disk (slider_geometry puts them in order from the
  // corner), or the front corner when there is no spatula
  const SliderDisk* tip = nullptr;
  for (const auto& dk : disks_)
    if (dk.part == SliderDisk::Front) tip = &dk;
  if (!tip)
    for (const auto& dk : disks_)
      if (dk.part == SliderDisk::Bottom && (!tip || dk.bx > tip->bx)) tip = &dk;
  if (tip) {
    kick_bx_ = tip->bx;
    kick_by_ = tip->by;
  }
  if (s.drive.speed_m_s > 0)
    for (double at : s.kick.at_m) kick_t_.push_back(at / s.drive.speed_m_s);
  kick_duration_ = s.kick.duration_s;
  kick_force_ = s.kick.force_over_mg * mass_ * 9.81;
  dwx_.resize(disks_.size());
  dwy_.resize(disks_.size());
  disk_fx.assign(disks_.size(), 0.0);
  disk_fy.assign(disks_.size(), 0.0);
}

void Slider::body_to_world(double bx, double by, double& wx, double& wy) const {
  const double c = std::cos(theta), s = std::sin(theta);
  wx = x + c * bx - s * by;
  wy = y + s * bx + c * by;
}

void Slider::disk_position(size_t k, double& wx, double& wy) const {
  wx = dwx_[k];
  wy = dwy_[k];
}

void Slider::disk_velocity(size_t k, double& vx_out, double& vy_out) const {
  // V + omega x (r_k - r_com), as in forces()
  const double c = std::cos(theta), s = std::sin(theta);
  const double ox = dwx_[k] - (x + c * com_bx_), oy = dwy_[k] - (y + s * com_bx_);
  vx_out = vx - omega * oy;
  vy_out = vy + omega * ox;
}

ToolDisk Slider::disk(size_t k) const {
  ToolDisk d;
  d.x_m = dwx_[k];
  d.y_m = dwy_[k];
  d.r_m = disks_[k].r;
  disk_velocity(k, d.vx_m_s, d.vy_m_s);
  d.omega_rad_s = omega;
  d.fx_N = disk_fx[k];
  d.fy_N = disk_fy[k];
  return d;
}

double Slider::kinetic_energy_J() const {
  return 0.5 * mass_ * (vx * vx + vy * vy) + 0.5 * inertia_ * omega * omega;
}

double Slider::potential_energy_J(double g) const {
  const double ycom = y + std::sin(theta) * com_bx_;
  return mass_ * g * ycom;
}

namespace {
// W_drive = sum of F_pull dx_push (trapezoid; the spring force is horizontal); W_imposed: mode
// fixed, the force that holds the height (m g - the grains' vertical force) times dy, and kicks,
// the downward force on the spatula tip, -F dy_tip (physics/analysis/energy.h).
class SliderWorkMeter final : public ToolWorkMeter {
 public:
  explicit SliderWorkMeter(const Slider& s) : s_(s) {}
  void begin(const World&) override {
    last_pull_ = s_.pull_force_N;
    last_push_x_ = s_.push_x();
    last_y_ = s_.y;
    last_fy_ = s_.grain_fy;
    last_kick_ = s_.kick_force_N();
    double tx;
    s_.body_to_world(s_.kick_bx(), s_.kick_by(), tx, last_tip_y_);
  }
  void after_step(const World& w) override {
    const double px = s_.push_x();
    drive_J_ += 0.5 * (last_pull_ + s_.pull_force_N) * (px - last_push_x_);
    last_pull_ = s_.pull_force_N;
    last_push_x_ = px;
    if (s_.mode() == SliderMode::Fixed) {
      // the force that holds the height (it keeps the vertical acceleration zero) works as the
      // slider is lowered: F = m g - F_grains,y
      imposed_J_ += (s_.mass() * w.gravity() - 0.5 * (last_fy_ + s_.grain_fy)) * (s_.y - last_y_);
    }
    last_y_ = s_.y;
    last_fy_ = s_.grain_fy;
    // a kick (kick.*): the downward force on the spatula tip works as the tip moves
    double tx, ty;
    s_.body_to_world(s_.kick_bx(), s_.kick_by(), tx, ty);
    const double fk = s_.kick_force_N();
    if (fk > 0 || last_kick_ > 0) imposed_J_ -= 0.5 * (last_kick_ + fk) * (ty - last_tip_y_);
    last_kick_ = fk;
    last_tip_y_ = ty;
  }
  void save(nlohmann::json& j) const override {
    ToolWorkMeter::save(j);
    j["last_pull"] = last_pull_;
    j["last_push_x"] = last_push_x_;
    j["last_y"] = last_y_;
    j["last_fy"] = last_fy_;
    j["last_kick"] = last_kick_;
    j["last_tip_y"] = last_tip_y_;
  }
  void load(const nlohmann::json& j) override {
    ToolWorkMeter::load(j);
    last_pull_ = j.at("last_pull");
    last_push_x_ = j.at("last_push_x");
    last_y_ = j.at("last_y");
    last_fy_ = j.at("last_fy");
    last_kick_ = j.value("last_kick", 0.0);  // checkpoints from before kicks existed
    last_tip_y_ = j.value("last_tip_y", 0.0);
  }

 private:
  const Slider& s_;
  double last_pull_ = 0, last_push_x_ = 0, last_y_ = 0, last_fy_ = 0;
  double last_kick_ = 0, last_tip_y_ = 0;  // kicks: the force and the spatula tip's height last step
};
}  // namespace

std::vector<std::string> Slider::probe_names() const {
  return {"pull_force_N", "drive_x_m", "vx_m_s", "touching_bottom", "touching_front", "touching_rear",
          "rear_corner_touching"};
}

std::vector<double> Slider::probe_values(const World&) const {
  return {pull_force_N,
          virtual_x() - drive_x0,
          vx,
          double(touching_bottom),
          double(touching_front),
          double(touching_rear),
          rear_corner_touching ? 1.0 : 0.0};
}

std::unique_ptr<ToolWorkMeter> Slider::make_work_meter() const { return std::make_unique<SliderWorkMeter>(*this); }

void Slider::update_disks() {
  const double c = std::cos(theta), s = std::sin(theta);
  for (size_t k = 0; k < disks_.size(); ++k) {
    dwx_[k] = x + c * disks_[k].bx - s * disks_[k].by;
    dwy_[k] = y + s * disks_[k].bx + c * disks_[k].by;
  }
}

double Slider::front_x() const {
  double m = -std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < disks_.size(); ++k) m = std::max(m, dwx_[k] + disks_[k].r);
  return m;
}

double Slider::rear_x() const {
  double m = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < disks_.size(); ++k) m = std::min(m, dwx_[k] - disks_[k].r);
  return m;
}

double Slider::push_x() const {
  double wx, wy;
  body_to_world(push_bx_, push_by_, wx, wy);
  return wx;
}

void Slider::place_on_bed(const World& w, double x_m) {
  const GrainState& g = w.grains;
  x = x_m;
  theta = 0.0;
  double ymin = -std::numeric_limits<double>::infinity();
  for (const auto& dk : disks_) {
    const double dxw = x + dk.bx;
    for (size_t j = 0; j < g.size(); ++j) {
      const double rs = g.r[j] + dk.r;
      const double dx = g.x[j] - dxw;
      if (std::fabs(dx) >= rs) continue;
      ymin = std::max(ymin, g.y[j] + std::sqrt(rs * rs - dx * dx) - dk.by);
    }
  }
  if (!std::isfinite(ymin)) throw std::runtime_error("slider placed where there is no bed below it");
  const auto& sp = w.scene().slider;
  y = ymin + sp.drop_height_m;
  fixed_y_ = y;
  // mode fixed: placed touching the surface, then lowered to its depth (first_half): set down at
  // once, its disks would overlap the grains by up to the depth, and a few tenths of d of
  // overlap launch grains at metres per second
  // (the depth is measured from the mean surface under the bottom plate: the height of the bed's
  // top under each bottom disk, averaged)
  if (mode_ == SliderMode::Fixed) {
    double top_sum = 0, r_bottom = 0;
    int n = 0;
    for (const auto& dk : disks_) {
      if (dk.part != SliderDisk::Bottom) continue;
      const double xk = x + dk.bx;
      double top = -std::numeric_limits<double>::infinity();
      for (size_t j = 0; j < g.size(); ++j) {
        const double dx = g.x[j] - xk;
        if (std::fabs(dx) < g.r[j]) top = std::max(top, g.y[j] + std::sqrt(g.r[j] * g.r[j] - dx * dx));
      }
      if (!std::isfinite(top)) continue;
      top_sum += top;
      r_bottom = dk.r;
      ++n;
    }
    if (n == 0) throw std::runtime_error("slider placed where there is no bed below it");
    y = ymin;
    fixed_y_ = std::min(ymin, top_sum / n + r_bottom - sp.fixed_depth_m);
  }
  vx = vy = omega = 0.0;
  gravity_ = w.gravity();
  update_disks();
  pairs_valid_ = false;
}

void Slider::start_drive(double speed_m_s) {
  drive_x0 = push_x();
  drive_v = speed_m_s;
  drive_t = 0.0;
  driving = true;
  if (mode_ == SliderMode::YLocked) {
    // the height the slider rested at is held from now on
    fixed_y_ = y;
    vy = com_bx_ * std::cos(theta) * omega;
  }
}

void Slider::set_state(const World& w, double x_m, double y_m, double theta_rad, double vx_m_s, double vy_m_s,
                       double omega_rad_s) {
  x = x_m;
  y = y_m;
  theta = theta_rad;
  vx = vx_m_s;
  vy = vy_m_s;
  omega = omega_rad_s;
  fixed_y_ = y;
  gravity_ = w.gravity();
  pairs_.clear();
  contacts_.clear();
  pairs_valid_ = false;
  update_disks();
}

double Slider::kick_force_N() const {
  if (!driving) return 0.0;
  for (double t : kick_t_)
    if (drive_t >= t && drive_t < t + kick_duration_) return kick_force_;
  return 0.0;
}

void Slider::accelerations(double& ax, double& ay, double& alpha) const {
  ax = (grain_fx + pull_force_N) / mass_;
  ay = grain_fy / mass_ - gravity_;
  double c = std::cos(theta), s = std::sin(theta);
  // drive torque about the centre of mass: r x F with F = (pull, 0)
  const double rpy = s * (push_bx_ - com_bx_) + c * push_by_;
  alpha = (grain_torque - rpy * pull_force_N) / inertia_;
  if (!kick_t_.empty()) {
    // a kick: F = (0, -f) at the spatula tip; its torque about the centre of mass is r_x F_y.
    // Evaluated from the pose and the drive's time, the same in both half steps of velocity Verlet.
    if (const double f = kick_force_N(); f > 0) {
      const double rx = c * (kick_bx_ - com_bx_) - s * kick_by_;
      ay -= f / mass_;
      alpha -= rx * f / inertia_;
    }
  }
  if (y_held()) {
    // The plate middle slides on a vertical line at fixed_y_: the line's force F_c (vertical, at the
    // plate middle) makes the centre of mass, b = com_bx_ ahead of it, move as y_c = y + b sin(theta):
    //   m a_yc = F_y - m g + F_c,  a_yc = b (cos(theta) alpha - sin(theta) omega^2),
    //   I alpha = tau - b cos(theta) F_c
    // => alpha (I + m b^2 cos^2) = tau + b cos (m b sin omega^2 + F_y - m g). F_c does no work.
    const double b = com_bx_, fy_net = mass_ * (ay + gravity_);  // F_y: grains and kick
    alpha = (alpha * inertia_ + b * c * (mass_ * b * s * omega * omega + fy_net - mass_ * gravity_)) /
            (inertia_ + mass_ * b * b * c * c);
    ay = b * (c * alpha - s * omega * omega);
  }
  if (mode_ == SliderMode::RotationLocked || mode_ == SliderMode::Fixed) alpha = 0.0;
  if (mode_ == SliderMode::Fixed) ay = 0.0;
}

void Slider::first_half(World& w, double dt) {
  double ax, ay, al;
  accelerations(ax, ay, al);
  const double h = 0.5 * dt;
  vx += h * ax;
  vy += h * ay;
  omega += h * al;
  if (predict_) {
    kick_vx_ = h * ax;
    kick_vy_ = h * ay;
    kick_omega_ = h * al;
  }
  const double y_before = y;
  // move the centre of mass, then rebuild the origin from it
  const double c0 = std::cos(theta), s0 = std::sin(theta);
  double xc = x + c0 * com_bx_, yc = y + s0 * com_bx_;
  xc += dt * vx;
  yc += dt * vy;
  theta += dt * omega;
  const double c1 = std::cos(theta), s1 = std::sin(theta);
  x = xc - c1 * com_bx_;
  y = yc - s1 * com_bx_;
  if (mode_ == SliderMode::Fixed) {
    // imposed: lowered at kFixedLoweringSpeed to fixed_y_, then held; vy is that motion's
    y = std::max(fixed_y_, y_before - kFixedLoweringSpeed * dt);
    vy = (y - y_before) / dt;
  }
  if (y_held()) {
    y = fixed_y_;
    vy = com_bx_ * std::cos(theta) * omega;  // of the centre of mass, which turns about the plate middle
  }
  if (driving) drive_t += dt;
  update_disks();
  // the active window follows the slider
  const auto& win = w.scene().window;
  if (win.enabled) w.region = ActiveRegion{rear_x() - win.behind_m, front_x() + win.ahead_m};
}

void Slider::on_rebuild(World&) { pairs_valid_ = false; }

namespace {
template <class T>
void put(std::string& o, const T& v) {
  o.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void get(const std::string& in, size_t& pos, T& v) {
  if (pos + sizeof(T) > in.size()) throw std::runtime_error("slider state truncated");
  std::memcpy(&v, in.data() + pos, sizeof(T));
  pos += sizeof(T);
}
}  // namespace

void Slider::save(std::string& o) const {
  const uint32_t magic = 0x534C4452;  // "SLDR"
  put(o, magic);
  put<uint64_t>(o, disks_.size());
  for (double v : {x, y, theta, vx, vy, omega, drive_x0, drive_v, drive_t, pull_force_N, grain_fx, grain_fy,
                   grain_torque, fixed_y_, gravity_})
    put(o, v);
  put<uint8_t>(o, driving);
  put<uint8_t>(o, pairs_valid_);
  put<uint8_t>(o, rear_corner_touching);
  for (int v : {touching_bottom, touching_front, touching_rear}) put<int32_t>(o, v);
  for (size_t k = 0; k < disks_.size(); ++k) {
    put(o, disk_fx[k]);
    put(o, disk_fy[k]);
    put(o, ref_x_.empty() ? 0.0 : ref_x_[k]);
    put(o, ref_y_.empty() ? 0.0 : ref_y_[k]);
  }
  // each pair as {disk, grain, DiskHistory} (48 bytes, the layout states have always had)
  put<uint64_t>(o, pairs_.size());
  for (const auto& p : pairs_) {
    char rec[8 + sizeof(DiskHistory)] = {};
    std::memcpy(rec, &p.disk, 4);
    std::memcpy(rec + 4, &p.grain, 4);
    put_history(rec + 8, p.h);
    o.append(rec, sizeof rec);
  }
  // The touching pairs of the last force evaluation with their forces (what snapshots, the
  // shell's forces and pick show). Not needed to continue (forces() remakes it each step); an
  // older state without this tail loads with an empty list.
  put<uint64_t>(o, contacts_.size());
  for (const auto& c : contacts_) {
    put(o, c.disk);
    put(o, c.grain);
    for (double v : {c.fn, c.ft, c.nx, c.ny}) put(o, v);
  }
  // Then, only when one is stretched (contact.rolling_friction > 0), the pairs' rolling springs.
  if (std::any_of(pairs_.begin(), pairs_.end(), [](const Pair& p) { return p.h.sr != 0.0; })) {
    put<uint32_t>(o, kRollTag);
    for (const auto& p : pairs_) put(o, p.h.sr);
  }
}

void Slider::load(const std::string& in, size_t grains) {
  size_t pos = 0;
  uint32_t magic = 0;
  get(in, pos, magic);
  if (magic != 0x534C4452) throw std::runtime_error("not a slider state");
  uint64_t n = 0;
  get(in, pos, n);
  if (n != disks_.size())
    throw std::runtime_error("slider state has " + std::to_string(n) + " disks, the scene's slider " +
                             std::to_string(disks_.size()));
  for (double* v : {&x, &y, &theta, &vx, &vy, &omega, &drive_x0, &drive_v, &drive_t, &pull_force_N, &grain_fx,
                    &grain_fy, &grain_torque, &fixed_y_, &gravity_})
    get(in, pos, *v);
  uint8_t b = 0;
  get(in, pos, b);
  driving = b;
  get(in, pos, b);
  pairs_valid_ = b;
  get(in, pos, b);
  rear_corner_touching = b;
  for (int* v : {&touching_bottom, &touching_front, &touching_rear}) {
    int32_t t = 0;
    get(in, pos, t);
    *v = t;
  }
  ref_x_.resize(n);
  ref_y_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    get(in, pos, disk_fx[k]);
    get(in, pos, disk_fy[k]);
    get(in, pos, ref_x_[k]);
    get(in, pos, ref_y_[k]);
  }
  uint64_t np = 0;
  get(in, pos, np);
  if (np > in.size()) throw std::runtime_error("slider state: bad pair count");
  pairs_.resize(np);
  for (auto& p : pairs_) {
    char rec[8 + sizeof(DiskHistory)];
    if (pos + sizeof rec > in.size()) throw std::runtime_error("slider state truncated");
    std::memcpy(rec, in.data() + pos, sizeof rec);
    pos += sizeof rec;
    std::memcpy(&p.disk, rec, 4);
    std::memcpy(&p.grain, rec + 4, 4);
    p.h = get_history(rec + 8);
    // a damaged file must not index past the grains (forces() reads g.x[p.grain] unchecked)
    if (p.disk >= n || p.grain >= grains)
      throw std::runtime_error("slider state: a pair names disk " + std::to_string(p.disk) + " of " + std::to_string(n) +
                               " and grain " + std::to_string(p.grain) + " of " + std::to_string(grains));
  }
  contacts_.clear();
  contacts_known_ = pos < in.size();
  if (contacts_known_) {  // states written before the contact list was saved end here
    uint64_t nc = 0;
    get(in, pos, nc);
    if (nc > np) throw std::runtime_error("slider state: " + std::to_string(nc) + " contacts for " + std::to_string(np) + " pairs");
    contacts_.resize(nc);
    for (auto& c : contacts_) {
      get(in, pos, c.disk);
      get(in, pos, c.grain);
      for (double* v : {&c.fn, &c.ft, &c.nx, &c.ny}) get(in, pos, *v);
      if (c.disk >= n || c.grain >= grains)
        throw std::runtime_error("slider state: a contact names disk " + std::to_string(c.disk) + " of " + std::to_string(n) +
                                 " and grain " + std::to_string(c.grain) + " of " + std::to_string(grains));
    }
  }
  if (pos < in.size()) {  // the rolling springs, when the saved run had one stretched
    uint32_t tag = 0;
    get(in, pos, tag);
    if (tag != kRollTag) throw std::runtime_error("slider state: unknown tail after the contacts");
    for (auto& p : pairs_) {
      get(in, pos, p.h.sr);
      if (!std::isfinite(p.h.sr)) throw std::runtime_error("slider state: a rolling spring that is not a finite number");
    }
    if (pos != in.size()) throw std::runtime_error("slider state: stray bytes after the rolling springs");
  }
  update_disks();
}

void Slider::rebuild_pairs(const World& w) {
  const GrainState& g = w.grains;
  const auto& xr = w.neighbors.x_ref;
  const auto& yr = w.neighbors.y_ref;
  std::unordered_map<uint64_t, PairHistory> old;
  for (const auto& p : pairs_)
    if (p.h.touching) old[(uint64_t(p.disk) << 32) | p.grain] = p.h;
  pairs_.clear();
  double bx0 = 1e300, bx1 = -1e300, by0 = 1e300, by1 = -1e300, rmax = 0;
  for (size_t k = 0; k < disks_.size(); ++k) {
    bx0 = std::min(bx0, dwx_[k]);
    bx1 = std::max(bx1, dwx_[k]);
    by0 = std::min(by0, dwy_[k]);
    by1 = std::max(by1, dwy_[k]);
    rmax = std::max(rmax, disks_[k].r);
  }
  const double reach = rmax + w.r_max() + skin_;
  for (uint32_t i : w.neighbors.candidates) {
    if (g.fixed[i] && !w.scene().slider.enabled) continue;
    if (xr[i] < bx0 - reach || xr[i] > bx1 + reach || yr[i] < by0 - reach || yr[i] > by1 + reach) continue;
    for (size_t k = 0; k < disks_.size(); ++k) {
      const double dx = xr[i] - dwx_[k], dy = yr[i] - dwy_[k];
      const double cut = g.r[i] + disks_[k].r + skin_;
      if (dx * dx + dy * dy >= cut * cut) continue;
      Pair p{static_cast<uint32_t>(k), i, PairHistory{}};
      auto it = old.find((uint64_t(k) << 32) | i);
      if (it != old.end()) p.h = it->second;
      pairs_.push_back(p);
    }
  }
  ref_x_ = dwx_;
  ref_y_ = dwy_;
  pairs_valid_ = true;
}

void Slider::forces(World& w, double dt) {
  if (pairs_valid_) {
    const double lim = 0.25 * skin_ * skin_;
    for (size_t k = 0; k < disks_.size(); ++k) {
      const double dx = dwx_[k] - ref_x_[k], dy = dwy_[k] - ref_y_[k];
      if (dx * dx + dy * dy > lim) {
        pairs_valid_ = false;
        break;
      }
    }
  }
  if (!pairs_valid_) rebuild_pairs(w);
  GrainState& g = w.grains;
  const double c = std::cos(theta), s = std::sin(theta);
  const double xc = x + c * com_bx_, yc = y + s * com_bx_;
  grain_fx = grain_fy = grain_torque = 0.0;
  touching_bottom = touching_front = touching_rear = 0;
  max_overlap = MaxOverlap{};
  std::fill(disk_fx.begin(), disk_fx.end(), 0.0);
  std::fill(disk_fy.begin(), disk_fy.end(), 0.0);
  std::vector<uint8_t> touched(disks_.size(), 0);
  contacts_.clear();
  contacts_known_ = true;
  // not at the set-up evaluation (dt = 0), which sees full-step velocities
  const bool pred = predict_ && dt != 0.0 && !g.pvx.empty();
  for (auto& p : pairs_) {
    const uint32_t i = p.grain, k = p.disk;
    const double dx = g.x[i] - dwx_[k], dy = g.y[i] - dwy_[k];
    const double rsq = dx * dx + dy * dy;
    const double rs = g.r[i] + disks_[k].r;
    if (rsq >= rs * rs) {
      if (p.h.touching) p.h = PairHistory{};
      continue;
    }
    // velocity of the disk centre: V + omega x (r_k - r_com)
    const double ox = dwx_[k] - xc, oy = dwy_[k] - yc;
    const double vdx = vx - omega * oy, vdy = vy + omega * ox;
    PairInput in{dx, dy, rsq, g.r[i], disks_[k].r, g.vx[i] - vdx, g.vy[i] - vdy, g.w[i], omega, g.m[i]};
    if (pred) {
      in.dvx = g.pvx[i] - (kick_vx_ - kick_omega_ * oy);
      in.dvy = g.pvy[i] - (kick_vy_ + kick_omega_ * ox);
      in.dwi = g.pw[i];
      in.dwj = kick_omega_;
    }
    const PairForce f = law_->pair(in, p.h, dt);
    if (g.active[i]) {
      g.fx[i] += f.fx;
      g.fy[i] += f.fy;
      g.tq[i] -= g.r[i] * f.tor;
      g.tq[i] += f.roll;
    }
    grain_fx -= f.fx;
    grain_fy -= f.fy;
    grain_torque += ox * (-f.fy) - oy * (-f.fx) - disks_[k].r * f.tor - f.roll;
    disk_fx[k] -= f.fx;
    disk_fy[k] -= f.fy;
    touched[k] = 1;
    const double rr = std::sqrt(rsq);
    contacts_.push_back({k, i, f.fn, f.ft, dx / rr, dy / rr});
    const double overlap = rs - rr;
    if (overlap > max_overlap.overlap_m) max_overlap = MaxOverlap{overlap, k, i};
    if (overlap > w.last_stats.max_overlap_m) {
      w.last_stats.max_overlap_m = overlap;
      w.last_stats.max_i = i;
      w.last_stats.max_j = i;
    }
  }
  rear_corner_touching = !touched.empty() && touched[0];
  for (size_t k = 0; k < disks_.size(); ++k) {
    if (!touched[k]) continue;
    if (disks_[k].part == SliderDisk::Bottom) ++touching_bottom;
    else if (disks_[k].part == SliderDisk::Front) ++touching_front;
    else if (disks_[k].part == SliderDisk::Rear) ++touching_rear;
  }
  // drive: a spring from the virtual point to the push point, purely horizontal
  pull_force_N = driving ? spring_k_ * (virtual_x() - push_x()) : 0.0;
}

void Slider::second_half(World&, double dt) {
  double ax, ay, al;
  accelerations(ax, ay, al);
  const double h = 0.5 * dt;
  vx += h * ax;
  vy += h * ay;
  omega += h * al;
  if (mode_ == SliderMode::RotationLocked || mode_ == SliderMode::Fixed) omega = 0.0;
  if (y_held()) vy = com_bx_ * std::cos(theta) * omega;
}

}  // namespace ss
