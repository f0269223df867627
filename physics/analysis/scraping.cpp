#include "physics/analysis/scraping.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ss {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
double share(double part, double whole) { return whole > 0 ? part / whole : kNaN; }
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

ScrapeFate scrape_fate(double x, double y, double corner_x, double bottom_y) {
  if (x >= corner_x) return ScrapeFate::Heap;
  return y < bottom_y ? ScrapeFate::Under : ScrapeFate::Other;
}

double ScrapeCount::efficiency() const { return share(heap_m2, scraped_m2); }
double ScrapeCount::under_share() const { return share(under_m2, scraped_m2); }
double ScrapeCount::other_share() const { return share(other_m2, scraped_m2); }

std::vector<ScrapeCandidate> scrape_candidates(const std::vector<double>& x, const std::vector<double>& y,
                                               const std::vector<double>& r, const std::vector<uint8_t>& fixed,
                                               double corner_x0, double bottom_y) {
  std::vector<ScrapeCandidate> out;
  for (size_t i = 0; i < x.size(); ++i) {
    if (i < fixed.size() && fixed[i]) continue;
    if (x[i] >= corner_x0 && y[i] > bottom_y) out.push_back({static_cast<uint32_t>(i), x[i], r[i]});
  }
  return out;
}

ScrapeCount count_scraping(const std::vector<ScrapeCandidate>& candidates, const std::vector<double>& x1,
                           const std::vector<double>& y1, double corner_x1, double bottom_y) {
  ScrapeCount c;
  for (const auto& g : candidates) {
    if (!(g.x0 < corner_x1)) continue;  // ahead of where the corner got to: not scraped
    if (g.id >= x1.size() || g.id >= y1.size())
      throw std::invalid_argument("scraping count: grain " + std::to_string(g.id) + " has no end position (" +
                                  std::to_string(x1.size()) + " grains)");
    const double a = M_PI * g.r * g.r;
    c.scraped_m2 += a;
    ++c.scraped;
    switch (scrape_fate(x1[g.id], y1[g.id], corner_x1, bottom_y)) {
      case ScrapeFate::Heap: c.heap_m2 += a; ++c.heap; break;
      case ScrapeFate::Under: c.under_m2 += a; ++c.under; break;
      case ScrapeFate::Other: c.other_m2 += a; ++c.other; break;
    }
  }
  return c;
}

size_t front_corner_disk(const std::vector<SliderDisk>& disks) {
  size_t corner = 0;
  for (size_t k = 0; k < disks.size(); ++k)
    if (disks[k].part == SliderDisk::Bottom && disks[k].bx > disks[corner].bx) corner = k;
  return corner;
}

namespace {
// The front corner disk's centre (world) and the bottom line: the lowest points of the bottom disks.
void corner_and_bottom(const Slider& sl, size_t corner, double& corner_x, double& bottom_y) {
  double cy;
  sl.disk_position(corner, corner_x, cy);
  bottom_y = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < sl.disks().size(); ++k) {
    if (sl.disks()[k].part != SliderDisk::Bottom) continue;
    double wx, wy;
    sl.disk_position(k, wx, wy);
    bottom_y = std::min(bottom_y, wy - sl.disks()[k].r);
  }
}
}  // namespace

ScrapingMeter::ScrapingMeter(const World& w, const Slider& sl, double steady_from_m)
    : steady_from_m_(steady_from_m), corner_disk_(front_corner_disk(sl.disks())) {
  corner_and_bottom(sl, corner_disk_, corner_x0_, bottom_y_);
  const GrainState& g = w.grains;
  cand_ = scrape_candidates(g.x, g.y, g.r, g.fixed, corner_x0_, bottom_y_);
}

void ScrapingMeter::add(const World& w, const Slider& sl, double drive_x_m, double heap_speed_m_s) {
  if (drive_x_m < steady_from_m_) return;
  ++n_force_;
  fx_ += sl.grain_fx;
  fy_ += sl.grain_fy;
  const auto& disks = sl.disks();
  for (size_t k = 0; k < disks.size() && k < sl.disk_fx.size(); ++k)
    if (k == corner_disk_ || disks[k].part == SliderDisk::Front) {
      spatula_fx_ += sl.disk_fx[k];
      spatula_fy_ += sl.disk_fy[k];
    }
  if (k_++ % kHeapEvery != 0) return;
  // the heap: grains moving faster than the heap threshold (as the heap signal counts them) and
  // ahead of the front corner, the wedge the plough pushes (not the grains dragged under it)
  double cx, cy;
  sl.disk_position(corner_disk_, cx, cy);
  const GrainState& g = w.grains;
  const double v2 = heap_speed_m_s * heap_speed_m_s;
  double m = 0;
  for (uint32_t i : g.active_list)
    if (g.x[i] >= cx && g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] > v2) m += g.m[i];
  heap_weight_ += m * w.gravity();
  ++n_heap_;
}

nlohmann::json ScrapingMeter::summary(const World& w, const Slider& sl) const {
  double corner_x1, bottom_now;
  corner_and_bottom(sl, corner_disk_, corner_x1, bottom_now);
  const ScrapeCount c = count_scraping(cand_, w.grains.x, w.grains.y, corner_x1, bottom_y_);
  nlohmann::json j;
  j["scraping_efficiency"] = number(c.efficiency());
  j["scraping_under_share"] = number(c.under_share());
  j["scraping_other_share"] = number(c.other_share());
  j["scraping_scraped_grains"] = c.scraped;
  j["scraping_scraped_area_mm2"] = c.scraped_m2 * 1e6;
  j["scraping_heap_grains"] = c.heap;
  j["scraping_under_grains"] = c.under;
  j["scraping_other_grains"] = c.other;
  j["scraping_bottom_y_mm"] = bottom_y_ * 1e3;
  j["scraping_stretch_mm"] = (corner_x1 - corner_x0_) * 1e3;
  // the forces of the grains on the slider: drag against the motion, lift upwards
  const double nf = n_force_ ? double(n_force_) : kNaN, nh = n_heap_ ? double(n_heap_) : kNaN;
  const double drag = -fx_ / nf, lift = fy_ / nf, sdrag = -spatula_fx_ / nf, slift = spatula_fy_ / nf;
  const double weight = heap_weight_ / nh;
  j["scraping_steady_from_mm"] = steady_from_m_ * 1e3;
  j["scraping_force_samples"] = n_force_;
  j["scraping_drag_N"] = number(drag);
  j["scraping_lift_N"] = number(lift);
  j["scraping_spatula_drag_N"] = number(sdrag);
  j["scraping_spatula_lift_N"] = number(slift);
  j["scraping_heap_weight_N"] = number(weight);
  const double wr = weight > 0 ? weight : kNaN;
  j["scraping_drag_over_heap_weight"] = number(drag / wr);
  j["scraping_lift_over_heap_weight"] = number(lift / wr);
  j["scraping_spatula_drag_over_heap_weight"] = number(sdrag / wr);
  j["scraping_spatula_lift_over_heap_weight"] = number(slift / wr);
  return j;
}

nlohmann::json ScrapingMeter::save() const {
  std::vector<uint32_t> id;
  std::vector<double> x0, r;
  for (const auto& c : cand_) {
    id.push_back(c.id);
    x0.push_back(c.x0);
    r.push_back(c.r);
  }
  return {{"id", id},         {"x0", x0},         {"r", r},
          {"bottom_y", bottom_y_}, {"corner_x0", corner_x0_}, {"steady_from", steady_from_m_},
          {"corner_disk", corner_disk_}, {"n_force", n_force_}, {"n_heap", n_heap_},
          {"k", k_},          {"fx", fx_},        {"fy", fy_},
          {"spatula_fx", spatula_fx_}, {"spatula_fy", spatula_fy_}, {"heap_weight", heap_weight_}};
}

void ScrapingMeter::load(const nlohmann::json& j) {
  const auto id = j.at("id").get<std::vector<uint32_t>>();
  const auto x0 = j.at("x0").get<std::vector<double>>();
  const auto r = j.at("r").get<std::vector<double>>();
  if (x0.size() != id.size() || r.size() != id.size())
    throw std::runtime_error("scraping state: " + std::to_string(id.size()) + " grain ids but " +
                             std::to_string(x0.size()) + " starts and " + std::to_string(r.size()) + " radii");
  cand_.clear();
  for (size_t k = 0; k < id.size(); ++k) cand_.push_back({id[k], x0[k], r[k]});
  bottom_y_ = j.at("bottom_y");
  corner_x0_ = j.at("corner_x0");
  steady_from_m_ = j.at("steady_from");
  corner_disk_ = j.at("corner_disk");
  n_force_ = j.at("n_force");
  n_heap_ = j.at("n_heap");
  k_ = j.at("k");
  fx_ = j.at("fx");
  fy_ = j.at("fy");
  spatula_fx_ = j.at("spatula_fx");
  spatula_fy_ = j.at("spatula_fy");
  heap_weight_ = j.at("heap_weight");
}

}  // namespace ss
