#include "app/run_output.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "app/common.h"

namespace ss::app {

void write_signals_csv(const std::string& path, const std::vector<SignalRow>& rows) {
  std::ostringstream os;
  os.precision(10);
  os << "x_mm,t_s,y_minus_y0_mm,theta_deg,h_rear_minus_h0_mm,rear_bottom_minus_h0_mm,heap_grains,pull_force_N,"
        "drive_x_mm,vx_mm_s,touching_bottom,touching_front,touching_rear,rear_corner_touching,active_grains,max_overlap_over_d\n";
  for (const auto& r : rows)
    os << r.x_m * 1e3 << ',' << r.t_s << ',' << r.y_minus_y0_m * 1e3 << ',' << r.theta_rad * 180.0 / M_PI << ','
       << r.h_rear_minus_h0_m * 1e3 << ',' << r.rear_bottom_minus_h0_m * 1e3 << ',' << r.heap_grains << ','
       << r.pull_force_N << ',' << r.drive_x_m * 1e3 << ',' << r.vx_m_s * 1e3 << ',' << r.touching_bottom << ','
       << r.touching_front << ',' << r.touching_rear << ',' << r.rear_corner_touching << ',' << r.active_grains << ',' << r.max_overlap_over_d << '\n';
  write_text_atomic(path, os.str());
}

void write_topography_csv(const std::string& path, const Signal& topo, const Signal& floor) {
  std::ostringstream os;
  os.precision(10);
  os << "x_mm,h_minus_h0_mm,initial_h_minus_h0_mm\n";
  for (size_t k = 0; k < topo.size(); ++k)
    os << topo.x(k) * 1e3 << ',' << topo.v[k] * 1e3 << ',' << (k < floor.size() ? floor.v[k] * 1e3 : 0.0) << '\n';
  write_text_atomic(path, os.str());
}

// Frames: until the renderer is wired in, frames are refused by name rather than silently skipped.
struct FrameWriter::Impl {};

FrameWriter::FrameWriter(const Scene& s, std::string out_dir) : scene_(s), out_(std::move(out_dir)) {}
FrameWriter::~FrameWriter() { delete impl_; }
void FrameWriter::frame(const World&, const Slider&, double) {
  fail(kBadInput, scene_.path + ": [output] frames_every_mm > 0: frames are not available in this build yet");
}
void FrameWriter::finish() {}

}  // namespace ss::app
