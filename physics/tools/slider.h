// The slider of the paper (Section II.B): a rigid body of disks of 1.2 d — bottom plate of length
// l, front spatula at angle alpha, rear plate — with its mass m at the middle of the bottom plate
// (plus an optional offset) and its moment of inertia from the geometry. It is driven by a spring
// k from a virtual point moving at v to the push point (dx, dy) in the body frame, the force purely
// horizontal. Its pose and dynamics are integrated by us in double (velocity Verlet, in step with
// the grains); grain-slider forces use the same contact law as grain-grain pairs.
//
// Body frame: origin at the middle of the bottom plate, on the line of the bottom disks' centres;
// x' forward (direction of motion), y' up. Pose: origin (x, y) and pitch theta (ccw, nose up > 0).
#pragma once

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "physics/laws/contact_law.h"
#include "physics/scene/scene.h"
#include "physics/engine/world.h"

namespace ss {

struct SliderDisk {
  double bx, by;   // body-frame centre [m]
  double r;        // radius [m]
  enum Part : uint8_t { Bottom, Front, Rear, Lid } part;
};

// Geometry of the slider's disks in the body frame, from the scene (pure, testable).
std::vector<SliderDisk> slider_geometry(const Scene& s);

class Slider final : public Tool {
 public:
  Slider(const Scene& s, const ContactParams& contact);

  // Places the slider at rest on the bed with its plate middle at x = x_m (bottom disks just
  // touching the highest grain below them), plus drop_height; mode fixed: fixed_depth below.
  void place_on_bed(const World& w, double x_m);
  // Starts the drive: the virtual point starts at the push point's current x and moves at v.
  void start_drive(double speed_m_s);
  // Puts the slider at this pose and velocity (of the plate middle's pose, the centre of mass's
  // velocity) in world w with no contact history: the hand-off of a state to a fresh world
  // (bench slider-lammps, where LAMMPS starts from the same state with no history either).
  void set_state(const World& w, double x_m, double y_m, double theta_rad, double vx_m_s, double vy_m_s,
                 double omega_rad_s);

  // Tool interface
  void first_half(World& w, double dt) override;
  void forces(World& w, double dt) override;
  void second_half(World& w, double dt) override;
  void on_rebuild(World& w) override;
  void save(std::string& out) const override;
  void load(const std::string& in, size_t grains) override;
  std::string kind() const override { return "slider"; }
  ToolPose pose() const override { return {x, y, theta, vx, vy, omega}; }
  size_t disk_count() const override { return disks_.size(); }
  ToolDisk disk(size_t k) const override;
  double grain_friction() const override { return friction_; }
  double kinetic_energy_J() const override;
  double potential_energy_J(double gravity_m_s2) const override;
  // the drive spring's work, and the imposed height's (mode fixed) and the kicks'
  std::unique_ptr<ToolWorkMeter> make_work_meter() const override;
  // pull_force_N, drive_x_m, vx_m_s and the touching disks per part (the slider's own columns of
  // signals.csv; the experiment adds those relative to the bed)
  std::vector<std::string> probe_names() const override;
  std::vector<double> probe_values(const World& w) const override;

  // --- state (double) ---
  double x = 0, y = 0, theta = 0;      // plate middle and pitch
  double vx = 0, vy = 0, omega = 0;    // of the centre of mass
  double drive_x0 = 0, drive_v = 0, drive_t = 0;  // virtual point: x0 + v t
  bool driving = false;                // false: no spring (resting phase)
  double pull_force_N = 0;             // spring force this step
  // forces of the grains on the slider this step, and the count of touching disks per part
  double grain_fx = 0, grain_fy = 0, grain_torque = 0;
  int touching_bottom = 0, touching_front = 0, touching_rear = 0;
  bool rear_corner_touching = false;   // disk 0, the rear end of the bottom plate
  // the deepest slider-grain overlap of this step (blow-up messages)
  struct MaxOverlap {
    double overlap_m = 0;
    uint32_t disk = 0, grain = 0;
  } max_overlap;
  std::vector<double> disk_fx, disk_fy;  // per disk, this step

  // --- model ---
  const std::vector<SliderDisk>& disks() const { return disks_; }
  double mass() const { return mass_; }
  double inertia() const { return inertia_; }
  double com_bx() const { return com_bx_; }
  double length() const { return length_; }
  SliderMode mode() const { return mode_; }
  // mode fixed: placed touching the bed, the slider is lowered at this speed to its depth
  // (slider.fixed_depth_mm) during the rest phase
  static constexpr double kFixedLoweringSpeed = 10e-3;  // [m/s]
  bool lowering() const { return mode_ == SliderMode::Fixed && y > fixed_y_; }
  double fixed_y() const { return fixed_y_; }
  // mode y_locked, once the drive has started: the plate middle's height is held at fixed_y_, the
  // pitch is free (the rest before the drive is free, so that y0 is where the slider settled)
  bool y_held() const { return mode_ == SliderMode::YLocked && driving; }

  // touching slider-grain pairs of the last force evaluation (for snapshots)
  using Contact = ToolContact;
  const std::vector<Contact>& contacts() const override { return contacts_; }
  // false after loading a state saved before checkpoints held the contact list (it comes back
  // with the next force evaluation); true otherwise
  bool contacts_known() const override { return contacts_known_; }
  // slider-grain candidate pairs with their contact histories (energy accounts, tests)
  using Pair = ToolPair;
  const std::vector<Pair>& pairs() const override { return pairs_; }
  // velocity of the centre of disk k [m/s]
  void disk_velocity(size_t k, double& vx_out, double& vy_out) const;

  // world positions
  void disk_position(size_t k, double& wx, double& wy) const;
  void body_to_world(double bx, double by, double& wx, double& wy) const;
  double front_x() const;   // largest world x of a disk edge
  double rear_x() const;    // smallest
  double push_x() const;
  double virtual_x() const { return drive_x0 + drive_v * drive_t; }
  // The downward force of a kick (kick.*) acting now on the spatula tip [N]; 0 between kicks.
  // A function of the drive's time alone, so a checkpoint needs nothing more to continue.
  double kick_force_N() const;
  // body-frame point where kicks push: the spatula's last disk (the front corner without one)
  double kick_bx() const { return kick_bx_; }
  // body-frame push point of the drive (slider.push_dx_mm, push_dy_mm)
  double push_bx() const { return push_bx_; }
  double push_by() const { return push_by_; }
  double kick_by() const { return kick_by_; }

 private:
  void update_disks();
  void rebuild_pairs(const World& w);
  void accelerations(double& ax, double& ay, double& alpha) const;

  std::vector<SliderDisk> disks_;
  std::vector<double> dwx_, dwy_;      // disk world positions (updated each half step)
  double mass_ = 0, inertia_ = 0, com_bx_ = 0, length_ = 0;
  double push_bx_ = 0, push_by_ = 0, spring_k_ = 0, gravity_ = 9.81;
  SliderMode mode_ = SliderMode::Free;
  double fixed_y_ = 0, friction_ = 0;
  // kicks: drive times [t, t + kick_duration_) in which kick_force_ pushes down at (kick_bx_, kick_by_)
  std::vector<double> kick_t_;
  double kick_duration_ = 0, kick_force_ = 0, kick_bx_ = 0, kick_by_ = 0;
  std::unique_ptr<ContactLaw> law_;
  // contact.dashpot_velocity = predicted: the first half kick of this step, (dt/2) a(n), which
  // the dashpots add to v(n+1/2) (as the grains' pvx, pvy, pw)
  bool predict_ = false;
  double kick_vx_ = 0, kick_vy_ = 0, kick_omega_ = 0;

  // slider-grain pair list (rebuilt when a disk moved more than skin/2, or the world rebuilt)
  std::vector<Pair> pairs_;
  std::vector<Contact> contacts_;
  bool contacts_known_ = true;
  std::vector<double> ref_x_, ref_y_;
  double skin_ = 0;
  bool pairs_valid_ = false;
};

}  // namespace ss
