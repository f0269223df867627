// The scraping test of the paper (its Sec. III.C): a slider held at theta = 0 with its bottom a
// depth below the bed's surface (slider.mode = "fixed") is dragged through the bed, and what
// becomes of the grains it scrapes tells how well it collects them: the share that ends in the
// heap ahead of it (the scraping efficiency) rather than under it. Beside it, the grains' mean
// horizontal and vertical force on the slider against the heap's weight (Percier et al. 2011
// find both proportional to the weight of the wedge of grains ahead of a plough).
//
// Counted by area (pi r^2 per grain): the scraped grains are those whose centre is above the
// bottom line (the bottom disks' lowest points) and ahead of the front corner when the drive
// starts, and behind the front corner's position when it ends (the stretch the corner swept).
// Where each one ends, against the front corner's final position and the bottom line:
//   heap:  ahead of the front corner (its centre's x >= the corner disk centre's x);
//   under: behind it and below the bottom line (under the plate, or in the wake below it);
//   other: behind it and above the line (over the spatula onto the slider, or fallen behind it).
// Grain indices are stable through a run (the world never reorders grains), so a grain's start
// and end are its entries of the same index.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "physics/engine/world.h"
#include "physics/tools/slider.h"

namespace ss {

enum class ScrapeFate { Heap, Under, Other };

// Where a scraped grain that ends at (x, y) ends, for a front corner that ends at corner_x and a
// bottom line at height bottom_y.
ScrapeFate scrape_fate(double x, double y, double corner_x, double bottom_y);

// The scraped grains' areas by where they end. Shares are of the scraped area; NaN when nothing
// was scraped.
struct ScrapeCount {
  double scraped_m2 = 0, heap_m2 = 0, under_m2 = 0, other_m2 = 0;
  uint64_t scraped = 0, heap = 0, under = 0, other = 0;  // grains
  double efficiency() const;   // heap / scraped
  double under_share() const;  // under / scraped
  double other_share() const;  // other / scraped
};

// One grain as the count sees it: its index, its start and its radius.
struct ScrapeCandidate {
  uint32_t id = 0;
  double x0 = 0, r = 0;
};

// The grains above the bottom line and ahead of the front corner at the start (pure).
std::vector<ScrapeCandidate> scrape_candidates(const std::vector<double>& x, const std::vector<double>& y,
                                               const std::vector<double>& r, const std::vector<uint8_t>& fixed,
                                               double corner_x0, double bottom_y);

// The count (pure): the candidates whose start is behind the corner's end position corner_x1,
// sorted by where they end (x1, y1 indexed by grain id).
ScrapeCount count_scraping(const std::vector<ScrapeCandidate>& candidates, const std::vector<double>& x1,
                           const std::vector<double>& y1, double corner_x1, double bottom_y);

// The whole measurement of a fixed-mode run: the candidates taken when the drive starts, the
// forces and the heap's weight averaged over the steady part of the drive (its second half: the
// heap has formed; in 2D it keeps growing, so the forces over its weight, not the forces, are what
// settles), and the count at the end. Kept in checkpoints.
class ScrapingMeter {
 public:
  ScrapingMeter() = default;
  // At the start of the drive; steady_from_m is the drive distance from which forces are averaged.
  ScrapingMeter(const World& w, const Slider& sl, double steady_from_m);
  // Every time step of the drive (drive_x_m: the drive's travel so far); the heap's weight is
  // summed every kHeapEvery steps, the forces every step.
  void add(const World& w, const Slider& sl, double drive_x_m, double heap_speed_m_s);
  // summary.json's scraping_* keys (docs/analysis.md, "Scraping").
  nlohmann::json summary(const World& w, const Slider& sl) const;
  nlohmann::json save() const;
  void load(const nlohmann::json& j);

  static constexpr uint64_t kHeapEvery = 16;

  double bottom_y() const { return bottom_y_; }
  double corner_x0() const { return corner_x0_; }
  const std::vector<ScrapeCandidate>& candidates() const { return cand_; }

 private:
  std::vector<ScrapeCandidate> cand_;
  double bottom_y_ = 0, corner_x0_ = 0, steady_from_m_ = 0;
  size_t corner_disk_ = 0;
  // sums over the steady part: forces of the grains on the whole slider and on the spatula with the
  // front corner (every step), the heap's weight (every kHeapEvery steps)
  uint64_t n_force_ = 0, n_heap_ = 0, k_ = 0;
  double fx_ = 0, fy_ = 0, spatula_fx_ = 0, spatula_fy_ = 0, heap_weight_ = 0;
};

// The front corner disk's index: the bottom disk furthest forward.
size_t front_corner_disk(const std::vector<SliderDisk>& disks);

}  // namespace ss
