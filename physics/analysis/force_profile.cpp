#include "physics/analysis/force_profile.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ss {

std::vector<ProfilePlace> profile_places(const std::vector<SliderDisk>& disks, const Scene& s) {
  const double deg = M_PI / 180.0;
  const double alpha = s.slider.front_angle_deg * deg, rho = s.slider.rear_angle_deg * deg;
  const double half_l = 0.5 * s.slider.length_m;
  // the front corner: the bottom disk furthest forward (slider_geometry puts it last of the plate)
  size_t corner = 0;
  for (size_t k = 0; k < disks.size(); ++k)
    if (disks[k].part == SliderDisk::Bottom && disks[k].bx > disks[corner].bx) corner = k;
  const double cx = disks.empty() ? 0.0 : disks[corner].bx, cy = disks.empty() ? 0.0 : disks[corner].by;
  // the lid's direction, rear tip to spatula tip (its disks lie on that line)
  double lx = 1, ly = 0;
  {
    const SliderDisk *f = nullptr, *r = nullptr;
    for (const auto& d : disks) {
      if (d.part == SliderDisk::Front) f = &d;
      if (d.part == SliderDisk::Rear) r = &d;
    }
    if (f && r) {
      const double n = std::hypot(f->bx - r->bx, f->by - r->by);
      lx = (f->bx - r->bx) / n;
      ly = (f->by - r->by) / n;
    }
  }
  std::vector<ProfilePlace> out(disks.size());
  int n_plate = 0, n_front = 0, n_rear = 0, n_lid = 0;
  // plate disks counted from the corner: the geometry lists them rear to front
  for (size_t k = disks.size(); k-- > 0;)
    if (disks[k].part == SliderDisk::Bottom && k != corner) {
      out[k] = {"plate", ++n_plate, cx - disks[k].bx, 0.0, 1.0};
    }
  for (size_t k = 0; k < disks.size(); ++k) {
    const SliderDisk& d = disks[k];
    switch (d.part) {
      case SliderDisk::Bottom:
        if (k == corner) {
          // faces both the bed and the heap: the bisector of the plate's and the spatula's normals
          const double nx = -std::sin(alpha), ny = 1.0 + std::cos(alpha), n = std::hypot(nx, ny);
          out[k] = {"corner", 0, 0.0, n > 0 ? nx / n : 0.0, n > 0 ? ny / n : 1.0};
        }
        break;
      case SliderDisk::Front:
        out[k] = {"spatula", ++n_front, std::hypot(d.bx - cx, d.by - cy), -std::sin(alpha), std::cos(alpha)};
        break;
      case SliderDisk::Rear:
        out[k] = {"rear", ++n_rear, std::hypot(d.bx + half_l, d.by), std::sin(rho), std::cos(rho)};
        break;
      case SliderDisk::Lid: {
        // grains on the lid push it down: its normal points down, into the boat
        double rx = 0, ry = 0;
        for (const auto& e : disks)
          if (e.part == SliderDisk::Rear) rx = e.bx, ry = e.by;
        out[k] = {"lid", ++n_lid, std::hypot(d.bx - rx, d.by - ry), ly, -lx};
        break;
      }
    }
  }
  return out;
}

ForceProfile::ForceProfile(const Slider& sl, const Scene& s) : places_(profile_places(sl.disks(), s)) {
  const size_t n = sl.disks().size();
  mean_.assign(n, 0.0);
  m2_.assign(n, 0.0);
  sum_fx_.assign(n, 0.0);
  sum_fy_.assign(n, 0.0);
}

void ForceProfile::add(const Slider& sl) {
  const double c = std::cos(sl.theta), s = std::sin(sl.theta);
  ++n_;
  const double inv_n = 1.0 / double(n_);
  for (size_t k = 0; k < places_.size(); ++k) {
    // the grains' force on disk k, rotated into the body frame
    const double fx = c * sl.disk_fx[k] + s * sl.disk_fy[k], fy = -s * sl.disk_fx[k] + c * sl.disk_fy[k];
    const double fn = fx * places_[k].nx + fy * places_[k].ny;
    const double dm = fn - mean_[k];
    mean_[k] += dm * inv_n;
    m2_[k] += dm * (fn - mean_[k]);
    sum_fx_[k] += fx;
    sum_fy_[k] += fy;
  }
}

std::vector<ForceProfileRow> ForceProfile::rows(const Slider& sl) const {
  std::vector<ForceProfileRow> out;
  const auto& disks = sl.disks();
  for (size_t k = 0; k < places_.size(); ++k) {
    ForceProfileRow r;
    r.place = places_[k];
    r.disk = k;
    r.bx_m = disks[k].bx;
    r.by_m = disks[k].by;
    r.samples = n_;
    if (n_ > 0) {
      r.mean_normal_N = mean_[k];
      r.std_normal_N = n_ > 1 ? std::sqrt(m2_[k] / double(n_ - 1)) : 0.0;
      r.mean_fx_body_N = sum_fx_[k] / double(n_);
      r.mean_fy_body_N = sum_fy_[k] / double(n_);
    }
    out.push_back(r);
  }
  // the paper's order: the spatula from its free end down to the corner, then the plate to the rear
  auto rank = [](const ForceProfileRow& r) {
    if (r.place.part == "spatula") return 0;
    if (r.place.part == "corner") return 1;
    if (r.place.part == "plate") return 2;
    if (r.place.part == "rear") return 3;
    return 4;
  };
  std::stable_sort(out.begin(), out.end(), [&](const ForceProfileRow& a, const ForceProfileRow& b) {
    if (rank(a) != rank(b)) return rank(a) < rank(b);
    return rank(a) == 0 ? a.place.s_m > b.place.s_m : a.place.s_m < b.place.s_m;
  });
  return out;
}

nlohmann::json ForceProfile::save() const {
  return {{"samples", n_}, {"mean", mean_}, {"m2", m2_}, {"sum_fx", sum_fx_}, {"sum_fy", sum_fy_}};
}

void ForceProfile::load(const nlohmann::json& j) {
  const size_t n = mean_.size();
  n_ = j.at("samples");
  mean_ = j.at("mean").get<std::vector<double>>();
  m2_ = j.at("m2").get<std::vector<double>>();
  sum_fx_ = j.at("sum_fx").get<std::vector<double>>();
  sum_fy_ = j.at("sum_fy").get<std::vector<double>>();
  if (mean_.size() != n || m2_.size() != n || sum_fx_.size() != n || sum_fy_.size() != n)
    throw std::runtime_error("force profile of " + std::to_string(mean_.size()) + " disks, the slider has " +
                             std::to_string(n));
}

std::string force_profile_csv(const std::vector<ForceProfileRow>& rows) {
  std::ostringstream os;
  os.precision(10);
  os << "part,index,disk,s_mm,bx_mm,by_mm,mean_normal_N,std_normal_N,mean_fx_body_N,mean_fy_body_N,samples\n";
  for (const auto& r : rows)
    os << r.place.part << ',' << r.place.index << ',' << r.disk << ',' << r.place.s_m * 1e3 << ',' << r.bx_m * 1e3 << ','
       << r.by_m * 1e3 << ',' << r.mean_normal_N << ',' << r.std_normal_N << ',' << r.mean_fx_body_N << ','
       << r.mean_fy_body_N << ',' << r.samples << '\n';
  return os.str();
}

}  // namespace ss
