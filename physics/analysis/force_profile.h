// The time-averaged force of the grains on each slider disk, as the paper's force profile (its
// Fig. 7): the normal force along the spatula, from the front corner to its free end, and along
// the bottom plate, from the front corner to the rear. Accumulated every time step of the drive
// from a chosen drive distance on (output.force_profile, output.force_profile_from_mm), in the
// slider's body frame, so that the pitch does not mix the components.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "physics/tools/slider.h"

namespace ss {

// Where a disk sits on the slider and which way its surface faces.
struct ProfilePlace {
  std::string part;   // "corner" (the front corner), "spatula", "plate", "rear", "lid"
  int index = 0;      // order within the part, from its start (the front corner; the rear corner for "rear")
  double s_m = 0;     // distance along the part from its start, centre to centre
  double nx = 0, ny = 1;  // unit normal of the surface, body frame, from the grains into the slider
};

// The places of the slider's disks, in disk order (pure: from the geometry).
std::vector<ProfilePlace> profile_places(const std::vector<SliderDisk>& disks, const Scene& s);

struct ForceProfileRow {
  ProfilePlace place;
  size_t disk = 0;              // the disk's number (as in recordings and the shell)
  double bx_m = 0, by_m = 0;    // disk centre, body frame (origin: the plate middle)
  double mean_normal_N = 0;     // mean of the force along the inward normal (> 0: the grains push)
  double std_normal_N = 0;      // its standard deviation over the time steps (fluctuation, not an error)
  double mean_fx_body_N = 0, mean_fy_body_N = 0;  // the mean force, body frame
  uint64_t samples = 0;         // time steps averaged
};

class ForceProfile {
 public:
  ForceProfile() = default;
  ForceProfile(const Slider& sl, const Scene& s);
  // One time step's forces (Slider::disk_fx, disk_fy, the grains' force on each disk).
  void add(const Slider& sl);
  std::vector<ForceProfileRow> rows(const Slider& sl) const;
  uint64_t samples() const { return n_; }
  // Checkpoints: the running sums, so that a resumed run ends with the same profile.
  nlohmann::json save() const;
  void load(const nlohmann::json& j);

 private:
  std::vector<ProfilePlace> places_;
  uint64_t n_ = 0;
  // per disk: Welford's running mean and sum of squared deviations of the normal force, and the
  // sums of the body-frame components
  std::vector<double> mean_, m2_, sum_fx_, sum_fy_;
};

// The rows as CSV (docs/analysis.md, "Force profile").
std::string force_profile_csv(const std::vector<ForceProfileRow>& rows);

}  // namespace ss
