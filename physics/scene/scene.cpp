// The scene loader. One table of key descriptors (the registry below) drives everything: parsing
// the TOML file, --set overrides, unknown-key detection with suggestions, range checks, unit
// conversion into the SI fields of Scene, and the documentation listing (scene_key_docs()).
// A key is written exactly once, in registry(); its default is the one in scene.h.
#include "physics/scene/scene.h"

#include <toml++/toml.h>

#include "physics/io/printable.h"
#include "physics/scene/layer_names.h"
#include "physics/io/file_read.h"
#include "physics/laws/contact_law.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <span>
#include <sstream>
#include <string_view>

namespace ss {

namespace {

// ---------------------------------------------------------------------------------------------
// Small text helpers.

// A message in one line: line breaks become spaces, any other control byte shows as \xNN.
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return printable(s);
}

// "grains.diameter_mm" -> "[grains] diameter_mm"; a key without a section is shown as it is.
std::string display_key(const std::string& key) {
  auto dot = key.find('.');
  if (dot == std::string::npos) return key;
  return "[" + key.substr(0, dot) + "] " + key.substr(dot + 1);
}

std::string fmt_num(double v, int digits = 15) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string trim(std::string_view s) {
  auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}

// A TOML value as the user would write it.
std::string show(const toml::node& n) {
  if (auto s = n.as_string()) return quote(s->get());
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto f = n.as_floating_point()) return fmt_num(f->get());
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::string out = "[";
    for (size_t k = 0; k < a->size(); ++k) out += (k ? ", " : "") + show(*a->get(k));
    return out + "]";
  }
  if (n.is_table()) return "{...}";
  std::ostringstream os;  // dates and times
  n.visit([&](auto&& v) { os << v; });
  return one_line(os.str());
}

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::array: return "array";
    case toml::node_type::table: return "table";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    default: return "nothing";
  }
}

// Optimal-string-alignment edit distance, case-insensitive.
size_t edit_distance(std::string_view a, std::string_view b) {
  auto lc = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<size_t>> d(n + 1, std::vector<size_t>(m + 1));
  for (size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j) {
      size_t cost = lc(a[i - 1]) == lc(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lc(a[i - 1]) == lc(b[j - 2]) && lc(a[i - 2]) == lc(b[j - 1]))
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[n][m];
}

// How far `typed` is from `candidate`, or npos when too far to be a plausible typo. A name
// typed without its unit suffix, even misspelt ("diamter" for "diameter_mm"), counts as close:
// it is compared with each '_'-delimited prefix of the candidate too, at a cost of one.
size_t closeness(std::string_view typed, std::string_view candidate) {
  auto within = [](size_t d, size_t len) { return d <= std::max<size_t>(2, len / 3); };
  size_t best = std::string_view::npos;
  if (size_t d = edit_distance(typed, candidate); within(d, candidate.size())) best = d;
  for (size_t p = candidate.find('_'); p != std::string_view::npos && !typed.empty();
       p = candidate.find('_', p + 1)) {
    std::string_view stem = candidate.substr(0, p);
    if (size_t d = edit_distance(typed, stem); within(d, stem.size())) best = std::min(best, d + 1);
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// The registry.

enum class Kind { Float, Int, Bool, String, StringArray, Enum, FloatArray };

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Range {
  double lo = -kInf, hi = kInf;
  bool lo_open = false, hi_open = false;
  // hi is a bound of sanity (what no machine or experiment reaches), not of the model: a value
  // below lo is told the lower bound alone ("must be > 0"), one above hi the whole interval
  bool sanity_hi = false;
  bool any() const { return lo == -kInf && hi == kInf; }
  bool contains(double v) const {
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  std::string text() const {
    if (any()) return "any finite number";
    if (hi == kInf) return (lo_open ? "> " : ">= ") + fmt_num(lo);
    if (lo == -kInf) return (hi_open ? "< " : "<= ") + fmt_num(hi);
    return std::string(lo_open ? "(" : "[") + fmt_num(lo) + ", " + fmt_num(hi) + (hi_open ? ")" : "]");
  }
  // For messages: "must be " + phrase(v).
  std::string phrase(double v) const {
    if (sanity_hi && (lo_open ? !(v > lo) : !(v >= lo))) return (lo_open ? "> " : ">= ") + fmt_num(lo);
    bool interval = lo != -kInf && hi != kInf;
    return (interval ? "in " : "") + text();
  }
};
constexpr Range any_value() { return {}; }
constexpr Range gt(double lo) { return {lo, kInf, true, false}; }
constexpr Range ge(double lo) { return {lo, kInf, false, false}; }
constexpr Range open_interval(double lo, double hi) { return {lo, hi, true, true}; }
constexpr Range closed_open(double lo, double hi) { return {lo, hi, false, true}; }
constexpr Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
// A lower bound of the model and an upper bound of sanity.
constexpr Range gt(double lo, double hi) { return {lo, hi, true, false, true}; }
constexpr Range ge(double lo, double hi) { return {lo, hi, false, false, true}; }
constexpr Range closed(double lo, double hi) { return {lo, hi, false, false}; }

struct KeyDef {
  std::string_view section, name, unit;
  Kind kind = Kind::Float;
  std::string_view doc;
  double scale = 1.0;  // SI per file unit (Float)
  Range range;         // in file units (Float, Int)
  double& (*f)(Scene&) = nullptr;
  int& (*i)(Scene&) = nullptr;
  bool& (*b)(Scene&) = nullptr;
  std::string& (*s)(Scene&) = nullptr;
  std::vector<std::string>& (*sa)(Scene&) = nullptr;
  std::vector<double>& (*fa)(Scene&) = nullptr;  // FloatArray: each entry scaled and range-checked as a Float
  int (*eget)(const Scene&) = nullptr;  // Enum: index into choices
  void (*eset)(Scene&, int) = nullptr;
  std::span<const std::string_view> choices;  // Enum names; StringArray allowed items
  std::string (*extra)(double) = nullptr;     // Float: further check in file units, "" = fine
  bool nonempty = false;                      // String: "" refused
  std::string_view default_doc;               // shown instead of the computed default
  const LawKey* law_key = nullptr;            // a contact law's key (Float, its value in law_ref())
  std::string_view law;                       // ... declared by this law

  // A Float's value in the scene.
  double& ref(Scene& s) const {
    if (f) return f(s);
    if (law_key->field) return law_key->field(s.contact);
    return s.contact.values.try_emplace(std::string(name), law_key->default_value).first->second;
  }

  std::string full() const { return std::string(section) + "." + std::string(name); }
  std::string shown() const { return "[" + std::string(section) + "] " + std::string(name); }
};

KeyDef F(std::string_view sec, std::string_view name, std::string_view unit, double scale, Range r,
         std::string_view doc, double& (*acc)(Scene&), std::string (*extra)(double) = nullptr) {
  KeyDef k;
  k.section = sec, k.name = name, k.unit = unit, k.kind = Kind::Float, k.doc = doc;
  k.scale = scale, k.range = r, k.f = acc, k.extra = extra;
  return k;
}
KeyDef I(std::string_view sec, std::string_view name, std::string_view unit, Range r,
         std::string_view doc, int& (*acc)(Scene&)) {
  KeyDef k;
  k.section = sec, k.name = name, k.unit = unit, k.kind = Kind::Int, k.doc = doc;
  k.range = r, k.i = acc;
  return k;
}
KeyDef B(std::string_view sec, std::string_view name, std::string_view doc, bool& (*acc)(Scene&)) {
  KeyDef k;
  k.section = sec, k.name = name, k.kind = Kind::Bool, k.doc = doc, k.b = acc;
  return k;
}
KeyDef S(std::string_view sec, std::string_view name, std::string_view doc,
         std::string& (*acc)(Scene&), bool nonempty, std::string_view default_doc = {}) {
  KeyDef k;
  k.section = sec, k.name = name, k.kind = Kind::String, k.doc = doc, k.s = acc;
  k.nonempty = nonempty, k.default_doc = default_doc;
  return k;
}
KeyDef SA(std::string_view sec, std::string_view name, std::string_view doc,
          std::span<const std::string_view> allowed, std::vector<std::string>& (*acc)(Scene&)) {
  KeyDef k;
  k.section = sec, k.name = name, k.kind = Kind::StringArray, k.doc = doc, k.sa = acc;
  k.choices = allowed;
  return k;
}
KeyDef FA(std::string_view sec, std::string_view name, std::string_view unit, double scale, Range r,
          std::string_view doc, std::vector<double>& (*acc)(Scene&)) {
  KeyDef k;
  k.section = sec, k.name = name, k.unit = unit, k.kind = Kind::FloatArray, k.doc = doc;
  k.scale = scale, k.range = r, k.fa = acc;
  return k;
}
KeyDef E(std::string_view sec, std::string_view name, std::string_view doc,
         std::span<const std::string_view> names, int (*get)(const Scene&), void (*set)(Scene&, int)) {
  KeyDef k;
  k.section = sec, k.name = name, k.kind = Kind::Enum, k.doc = doc;
  k.choices = names, k.eget = get, k.eset = set;
  return k;
}

constexpr double mm = 1e-3, g = 1e-3, ms = 1e-3;

// Index = SliderMode value.
constexpr std::string_view kModes[] = {"free", "rotation_locked", "fixed", "y_locked"};
constexpr std::string_view kGl[] = {"osmesa", "egl"};
// Index = DashpotVelocity value.
constexpr std::string_view kDashpotVelocity[] = {"half_step", "predicted"};

constexpr double kPredictedDtLimit = 0.12;

// Memory estimates of check_memory(), generous: a grain's state, neighbour entries, contact
// histories and the copies made when a state is saved; a signals.csv row in memory and as text;
// a frame's pixels in the renderer, the image and its PNG encoder.
constexpr double kBytesPerGrain = 1024, kMaxGrains = 4294967295.0;
constexpr double kBytesPerSignalRow = 512, kBytesPerPixel = 16;
constexpr double kMaxFrames = 1e6;

std::string dt_check(double v) {
  if (v > 0.2)
    return "dt_over_tc = " + fmt_num(v) +
           " exceeds 0.2 (t_c/5), the stability limit of the time step; values up to 0.2 are "
           "allowed, but above the default 0.05 contacts are resolved less accurately";
  return {};
}

std::string settle_friction_check(double v) {
  if (v < 0.0 && v != -1.0)
    return "settle_friction = " + fmt_num(v) + " is neither -1 (settle with contact.friction) nor >= 0";
  return {};
}

const std::vector<KeyDef>& core_keys() {
  static const std::vector<KeyDef> keys = {
      S("scene", "name", "name used in outputs and frame metadata",
        [](Scene& s) -> std::string& { return s.name; }, false, "file stem"),

      F("grains", "diameter_mm", "mm", mm, gt(0, 1e3), "mean grain diameter d",
        [](Scene& s) -> double& { return s.grains.diameter_m; }),
      F("grains", "polydispersity", "", 1, closed_open(0, 1),
        "diameters uniform in [(1-p) d, (1+p) d]",
        [](Scene& s) -> double& { return s.grains.polydispersity; }),
      F("grains", "density_kg_m3", "kg/m^3", 1, gt(0, 1e5),
        "grain density rho (a disk of thickness d)",
        [](Scene& s) -> double& { return s.grains.density_kg_m3; }),

      F("bed", "length_mm", "mm", mm, gt(0, 1e6),
        "bed length (at least 10 d; longer than the slider's extent when there is a slider)",
        [](Scene& s) -> double& { return s.bed.length_m; }),
      F("bed", "thickness_mm", "mm", mm, gt(0, 1e4), "target thickness h0 above the floor grains' tops",
        [](Scene& s) -> double& { return s.bed.thickness_m; }),
      F("bed", "floor_diameter_ratio", "", 1, gt(0, 100),
        "diameter of the fixed floor monolayer grains / d",
        [](Scene& s) -> double& { return s.bed.floor_diameter_ratio; }),
      I("bed", "seed", "", ge(0, 2147483647), "RNG seed for diameters and deposition",
        [](Scene& s) -> int& { return s.bed.seed; }),
      F("bed", "rest_speed_mm_s", "mm/s", mm, gt(0, 1e6),
        "the bed is settled when every grain is slower than this ...",
        [](Scene& s) -> double& { return s.bed.rest_speed_m_s; }),
      F("bed", "settle_min_time_s", "s", 1, ge(0, 1e5), "... and at least this long has been simulated",
        [](Scene& s) -> double& { return s.bed.settle_min_time_s; }),
      F("bed", "settle_max_time_s", "s", 1, gt(0, 1e5),
        "settling gives up with an error after this long (>= settle_min_time_s)",
        [](Scene& s) -> double& { return s.bed.settle_max_time_s; }),
      F("bed", "settle_friction", "", 1, ge(-1, 10),
        "Coulomb mu while the bed settles, which sets its packing (0: densest); -1 = contact.friction. "
        "The run uses contact.friction",
        [](Scene& s) -> double& { return s.bed.settle_friction; }, settle_friction_check),
      S("bed", "cache_dir", "directory of cached settled beds",
        [](Scene& s) -> std::string& { return s.bed.cache_dir; }, false, "\"\" (default location)"),

      S("contact", "law", "contact-law plug-in", [](Scene& s) -> std::string& { return s.contact.law; },
        true),
      E("contact", "dashpot_velocity",
        "velocity the dashpots see: half_step (v(n+1/2), as LAMMPS; restitution error first order in dt) "
        "or predicted (v(n+1/2) + dt/2 a(n); second order; needs run.dt_over_tc <= 0.12)",
        kDashpotVelocity, [](const Scene& s) { return static_cast<int>(s.contact.dashpot_velocity); },
        [](Scene& s, int v) { s.contact.dashpot_velocity = static_cast<DashpotVelocity>(v); }),

      F("slider", "length_mm", "mm", mm, gt(0, 1e6),
        "bottom plate length l (at least 3 slider disk diameters)",
        [](Scene& s) -> double& { return s.slider.length_m; }),
      F("slider", "mass_g", "g", g, gt(0, 1e9), "slider mass m (2D); pressure P = m g / (l d)",
        [](Scene& s) -> double& { return s.slider.mass_kg; }),
      F("slider", "front_angle_deg", "deg", 1, open_interval(0, 180),
        "front spatula angle alpha from the horizontal",
        [](Scene& s) -> double& { return s.slider.front_angle_deg; }),
      F("slider", "front_length_over_l", "", 1, ge(0, 100), "spatula length / l",
        [](Scene& s) -> double& { return s.slider.front_length_over_l; }),
      F("slider", "rear_angle_deg", "deg", 1, open_interval(0, 180),
        "rear plate angle from the horizontal",
        [](Scene& s) -> double& { return s.slider.rear_angle_deg; }),
      F("slider", "rear_length_over_l", "", 1, ge(0, 100), "rear plate length / l",
        [](Scene& s) -> double& { return s.slider.rear_length_over_l; }),
      F("slider", "disk_diameter_ratio", "", 1, gt(0, 100), "slider disk diameter / d",
        [](Scene& s) -> double& { return s.slider.disk_diameter_ratio; }),
      F("slider", "disk_spacing_ratio", "", 1, ge(0.5, 100),
        "slider disk centre spacing / disk diameter (1 = touching)",
        [](Scene& s) -> double& { return s.slider.disk_spacing_ratio; }),
      F("slider", "friction", "", 1, ge(0, 10), "slider-grain Coulomb coefficient",
        [](Scene& s) -> double& { return s.slider.friction; }),
      F("slider", "com_dx_mm", "mm", mm, closed(-1e6, 1e6),
        "centre-of-mass offset from the middle of the bottom plate (+ = front)",
        [](Scene& s) -> double& { return s.slider.com_dx_m; }),
      F("slider", "inertia_scale", "", 1, gt(0, 1e6), "moment of inertia / the geometric one",
        [](Scene& s) -> double& { return s.slider.inertia_scale; }),
      F("slider", "push_dx_mm", "mm", mm, closed(-1e6, 1e6),
        "push point x, from the middle of the bottom plate (+ = front)",
        [](Scene& s) -> double& { return s.slider.push_dx_m; }),
      F("slider", "push_dy_mm", "mm", mm, closed(-1e6, 1e6),
        "push point y, from the middle of the bottom plate (+ = up)",
        [](Scene& s) -> double& { return s.slider.push_dy_m; }),
      F("slider", "drop_height_mm", "mm", mm, ge(0, 1e6), "start this high above the bed surface",
        [](Scene& s) -> double& { return s.slider.drop_height_m; }),
      F("slider", "fixed_depth_mm", "mm", mm, ge(0, 1e6),
        "mode fixed: the bottom disks' lowest points this far below the mean surface under them (lowered there at 10 mm/s "
        "during the rest phase)",
        [](Scene& s) -> double& { return s.slider.fixed_depth_m; }),
      F("slider", "start_x_mm", "mm", mm, ge(0, 1e6),
        "plate middle at the start (0 = automatic: the slider's rear end 10 grain diameters from the bed's start)",
        [](Scene& s) -> double& { return s.slider.start_x_m; }),
      B("slider", "lid", "an addition: a lid keeps grains from climbing into the boat",
        [](Scene& s) -> bool& { return s.slider.lid; }),
      E("slider", "mode",
        "free: y and pitch free; rotation_locked: theta = 0; fixed: theta = 0, y = y0 (scraping); y_locked: theta "
        "free, y held at y0 from the start of the drive",
        kModes, [](const Scene& s) { return static_cast<int>(s.slider.mode); },
        [](Scene& s, int v) { s.slider.mode = static_cast<SliderMode>(v); }),

      F("drive", "speed_mm_s", "mm/s", mm, ge(0, 1e6), "speed v of the virtual drive point",
        [](Scene& s) -> double& { return s.drive.speed_m_s; }),
      F("drive", "spring_N_per_m", "N/m", 1, gt(0, 1e12), "drive spring stiffness k",
        [](Scene& s) -> double& { return s.drive.spring_N_per_m; }),

      F("run", "distance_mm", "mm", mm, ge(0, 1e6), "track length travelled by the virtual point",
        [](Scene& s) -> double& { return s.run.distance_m; }),
      F("run", "dt_over_tc", "", 1, open_closed(0, 0.2),
        "time step / the smallest pair's contact time t_c; refused above 0.2 (t_c/5, the "
        "stability limit); values above 0.05 are allowed but less accurate",
        [](Scene& s) -> double& { return s.run.dt_over_tc; }, dt_check),
      F("run", "heap_speed_fraction", "", 1, open_interval(0, 10),
        "heap S_h: grains faster than this fraction of v",
        [](Scene& s) -> double& { return s.run.heap_speed_fraction; }),
      F("run", "signal_every_mm", "mm", mm, gt(0, 1e6), "one signals.csv row per this much travel",
        [](Scene& s) -> double& { return s.run.signal_every_m; }),
      F("run", "rest_time_s", "s", 1, ge(0, 1e5),
        "the slider rests at least this long, then until it is at rest (< 0.1 mm/s, at most 10x as long), before the drive starts; y0 is taken then",
        [](Scene& s) -> double& { return s.run.rest_time_s; }),
      F("run", "max_overlap_fraction", "", 1, gt(0, 1),
        "blow-up guard: a run stops with an error when an overlap exceeds this fraction of d",
        [](Scene& s) -> double& { return s.run.max_overlap_fraction; }),
      I("run", "threads", "", ge(1, 1024), "threads for the force loop and integration",
        [](Scene& s) -> int& { return s.run.threads; }),
      B("run", "energy_balance",
        "keep the energy account of the run (drive work, gravity work, kinetic, elastic, dissipated) "
        "and write it to summary.json; costs one more pass over the contacts per step",
        [](Scene& s) -> bool& { return s.run.energy_balance; }),

      FA("kick", "at_mm", "mm", mm, gt(0, 1e6),
         "drive distances at which the spatula tip is kicked downwards (increasing; within run.distance_mm); "
         "[] = no kick. The response to each, and to the start of the drive, is fitted (summary.json \"kick\")",
         [](Scene& s) -> std::vector<double>& { return s.kick.at_m; }),
      F("kick", "force_over_mg", "", 1, open_closed(0, 100),
        "the kick's downward force on the spatula tip, in units of the slider's weight m g",
        [](Scene& s) -> double& { return s.kick.force_over_mg; }),
      F("kick", "duration_ms", "ms", ms, open_closed(0, 10000), "how long each kick pushes",
        [](Scene& s) -> double& { return s.kick.duration_s; }),

      F("window", "ahead_mm", "mm", mm, ge(0, 1e6),
        "integrate grains this far ahead of the slider front (>= 2 d)",
        [](Scene& s) -> double& { return s.window.ahead_m; }),
      F("window", "behind_mm", "mm", mm, ge(0, 1e6),
        "... and this far behind its rear (>= 2 d; ahead + behind >= slider length)",
        [](Scene& s) -> double& { return s.window.behind_m; }),
      B("window", "enabled", "false: integrate the whole bed (reference runs)",
        [](Scene& s) -> bool& { return s.window.enabled; }),

      F("output", "frames_every_mm", "mm", mm, ge(0, 1e6), "one PNG frame per this much travel (0 = none)",
        [](Scene& s) -> double& { return s.output.frames_every_m; }),
      SA("output", "layers", "layers drawn in frames and video", kLayerNames,
         [](Scene& s) -> std::vector<std::string>& { return s.output.layers; }),
      I("output", "width_px", "px", ge(1, 16384), "image width (even when video = true)",
        [](Scene& s) -> int& { return s.output.width_px; }),
      I("output", "height_px", "px", ge(1, 16384), "image height (even when video = true)",
        [](Scene& s) -> int& { return s.output.height_px; }),
      F("output", "view_width_mm", "mm", mm, gt(0, 1e6), "camera window width (follows the slider)",
        [](Scene& s) -> double& { return s.output.view_width_m; }),
      B("output", "video", "also encode the frames into an MP4 (H.264, yuv420p)",
        [](Scene& s) -> bool& { return s.output.video; }),
      F("output", "fps", "1/s", 1, gt(0, 1000), "video frame rate",
        [](Scene& s) -> double& { return s.output.fps; }),
      F("output", "recording_every_mm", "mm", mm, ge(0, 1e6),
        "one state recording per this much travel (0 = none)",
        [](Scene& s) -> double& { return s.output.recording_every_m; }),
      E("output", "gl", "OpenGL backend of the frames: osmesa (Mesa's off-screen API) or egl (surfaceless EGL); "
        "the same pixels on llvmpipe (`run --gl` overrides it)",
        kGl, [](const Scene& s) { return s.output.gl == "egl" ? 1 : 0; },
        [](Scene& s, int v) { s.output.gl = std::string(kGl[v]); }),
      F("output", "view_dx_mm", "mm", mm, closed(-1e6, 1e6), "the camera's centre this far ahead of the slider",
        [](Scene& s) -> double& { return s.output.view_dx_m; }),
      F("output", "view_dy_mm", "mm", mm, closed(-1e6, 1e6),
        "the camera's bottom edge this far above its default, half a grain below the lowest grain",
        [](Scene& s) -> double& { return s.output.view_dy_m; }),
      B("output", "view_fit",
        "fit the camera to the bed and the slider (render --camera fit): from the floor to a few grains above the "
        "slider, at least 1.2 slider lengths wide, chosen on the first frame and then kept; view_width_mm is ignored",
        [](Scene& s) -> bool& { return s.output.view_fit; }),
      F("output", "force_scale_N_per_px", "N/px", 1, ge(0, 1e6),
        "force chains: the force drawn 1 px wide (0 = chosen on the first frame so that the 95th percentile is "
        "0.35 d wide, then kept for every frame)",
        [](Scene& s) -> double& { return s.output.force_scale_N_per_px; }),
      F("output", "force_threshold_N", "N", 1, ge(0, 1e6), "force chains: contacts below this force are not drawn",
        [](Scene& s) -> double& { return s.output.force_threshold_N; }),
      F("output", "speed_max_mm_s", "mm/s", mm, ge(0, 1e6),
        "speed layer: the speed at the top of the colour map (0 = the drive speed)",
        [](Scene& s) -> double& { return s.output.speed_max_m_s; }),
      E("output", "colour_map", "speed layer: the colour map", kSpeedColourMaps,
        [](const Scene& s) {
          for (size_t i = 0; i < std::size(kSpeedColourMaps); ++i)
            if (kSpeedColourMaps[i] == s.output.colour_map) return static_cast<int>(i);
          return 0;
        },
        [](Scene& s, int v) { s.output.colour_map = std::string(kSpeedColourMaps[v]); }),
      B("output", "force_profile",
        "write slider_force_profile.csv: the time-averaged normal force on each slider disk against its place along "
        "the spatula and the plate (docs/analysis.md)",
        [](Scene& s) -> bool& { return s.output.force_profile; }),
      F("output", "force_profile_from_mm", "mm", mm, ge(0, 1e6),
        "the force profile's average starts at this drive distance (< run.distance_mm; skips the start)",
        [](Scene& s) -> double& { return s.output.force_profile_from_m; }),
      B("output", "flow_background",
        "streamlines layer: paint the local flow direction (cyclic colour map) under black lines, the paper's Fig. 8",
        [](Scene& s) -> bool& { return s.output.flow_background; }),
      F("output", "streamline_spacing_mm", "mm", mm, ge(0, 1000),
        "streamlines layer: distance between neighbouring lines (0 = 2 grain diameters)",
        [](Scene& s) -> double& { return s.output.streamline_spacing_m; }),
  };
  return keys;
}

// A contact law's key as a Float of [contact] (physics/laws/contact_law.h).
KeyDef law_key(const LawSpec& law, const LawKey& lk) {
  KeyDef k;
  k.section = "contact", k.name = lk.name, k.unit = lk.unit, k.kind = Kind::Float, k.doc = lk.doc;
  k.range = {lk.lo, lk.hi, lk.lo_open, lk.hi_open, lk.sanity_hi};
  k.law_key = &lk, k.law = law.name;
  return k;
}

// The core keys with the keys of every registered law after [contact] law, in the laws' order
// (a key two laws share, such as a wrapper's, once). Rebuilt when a law is added; a load holds
// pointers into it, so laws are added before scenes are loaded.
const std::vector<KeyDef>& registry() {
  static std::vector<KeyDef> keys;
  static uint64_t generation = ~uint64_t{0};
  if (generation == contact_laws_generation()) return keys;
  keys.clear();
  for (const KeyDef& k : core_keys()) {
    keys.push_back(k);
    if (k.section != "contact" || k.name != "law") continue;
    for (const LawSpec* law : contact_laws())
      for (const LawKey& lk : law->keys)
        if (std::none_of(keys.begin(), keys.end(),
                         [&](const KeyDef& d) { return d.section == "contact" && d.name == lk.name; }))
          keys.push_back(law_key(*law, lk));
  }
  generation = contact_laws_generation();
  return keys;
}

// Whether `law` declares the [contact] key `name`.
bool law_declares(std::string_view law, std::string_view name) {
  const LawSpec* l = find_contact_law(law);
  if (!l) return false;
  for (const LawKey& k : l->keys)
    if (k.name == name) return true;
  return false;
}

std::vector<std::string_view> sections() {
  std::vector<std::string_view> out;
  for (const auto& k : registry())
    if (std::find(out.begin(), out.end(), k.section) == out.end()) out.push_back(k.section);
  return out;
}

const KeyDef* find_key(std::string_view section, std::string_view name) {
  for (const auto& k : registry())
    if (k.section == section && k.name == name) return &k;
  return nullptr;
}

bool known_section(std::string_view section) {
  for (const auto& k : registry())
    if (k.section == section) return true;
  return false;
}

// " (did you mean X?)" or "".
std::string suggest_key(std::string_view section, std::string_view name) {
  const KeyDef* best = nullptr;
  size_t best_d = std::string_view::npos;
  for (const auto& k : registry())  // same section first
    if (k.section == section) {
      size_t d = closeness(name, k.name);
      if (d < best_d) best = &k, best_d = d;
    }
  if (best) return " (did you mean " + std::string(best->name) + "?)";
  for (const auto& k : registry()) {  // then a key put under the wrong section
    size_t d = closeness(name, k.name);
    if (d < best_d) best = &k, best_d = d;
  }
  if (best) return " (did you mean " + best->shown() + "?)";
  return {};
}

std::string suggest_section(std::string_view section) {
  std::string_view best;
  size_t best_d = std::string_view::npos;
  for (auto s : sections()) {
    size_t d = closeness(section, s);
    if (d < best_d) best = s, best_d = d;
  }
  if (!best.empty()) return " (did you mean [" + std::string(best) + "]?)";
  return {};
}

std::string suggest_choice(std::string_view typed, std::span<const std::string_view> choices) {
  std::string_view best;
  size_t best_d = std::string_view::npos;
  for (auto c : choices) {
    size_t d = closeness(typed, c);
    if (d < best_d) best = c, best_d = d;
  }
  if (!best.empty()) return " (did you mean " + quote(best) + "?)";
  return {};
}

std::string choices_text(std::span<const std::string_view> choices, std::string_view sep) {
  std::string out;
  for (size_t i = 0; i < choices.size(); ++i) out += (i ? std::string(sep) : "") + quote(choices[i]);
  return out;
}

// A key's current value in file units, as TOML text.
std::string value_text(const KeyDef& k, Scene& s) {
  switch (k.kind) {
    case Kind::Float: return fmt_num(k.ref(s) / k.scale, 10);
    case Kind::Int: return std::to_string(k.i(s));
    case Kind::Bool: return k.b(s) ? "true" : "false";
    case Kind::String: return quote(k.s(s));
    case Kind::Enum: return quote(k.choices[static_cast<size_t>(k.eget(s))]);
    case Kind::FloatArray: {
      std::string out = "[";
      const auto& v = k.fa(s);
      for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + fmt_num(v[i] / k.scale, 10);
      return out + "]";
    }
    case Kind::StringArray: {
      std::string out = "[";
      const auto& v = k.sa(s);
      for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + quote(v[i]);
      return out + "]";
    }
  }
  return {};
}

std::string unit_suffix(const KeyDef& k) {
  return k.unit.empty() ? std::string() : " (" + std::string(k.unit) + ")";
}

// ---------------------------------------------------------------------------------------------
// Loading.

enum class Source { Default, File, Set };

struct Loader {
  std::string origin;
  Scene scene;
  std::map<const KeyDef*, Source> source;

  std::string tag(const KeyDef& k) const {
    auto it = source.find(&k);
    Source src = it == source.end() ? Source::Default : it->second;
    if (src == Source::Set) return "; given by --set";
    if (src == Source::Default) return "; this is the default";
    return {};
  }

  [[noreturn]] void fail(const KeyDef& k, const std::string& value, const std::string& msg) const {
    throw SceneError(origin, k.full(), value, msg + tag(k));
  }
  // The same about the key's current value (cross-checks).
  [[noreturn]] void fail_now(const KeyDef& k, const std::string& msg) {
    fail(k, value_text(k, scene), msg);
  }
  [[noreturn]] void fail_plain(const std::string& key, const std::string& value, const std::string& msg) const {
    SceneError e(origin, "", "", msg);
    e.key = key, e.value = value;
    throw e;
  }

  [[noreturn]] void type_error(const KeyDef& k, const toml::node& n, const std::string& expected) const {
    std::string got = type_name(n) + " " + show(n);
    fail(k, show(n), "expected " + expected + ", got " + got);
  }

  // Converts one value into the scene, with its type and range checks.
  void apply(const KeyDef& k, const toml::node& n, Source src) {
    source[&k] = src;
    const std::string shown = show(n);
    switch (k.kind) {
      case Kind::Float: {
        if (!n.is_floating_point() && !n.is_integer()) type_error(k, n, "a number");
        double v = n.value<double>().value_or(0.0);
        if (!std::isfinite(v)) fail(k, shown, "must be a finite number" + unit_suffix(k));
        if (k.extra)  // a specific message first (it may explain the range's bound)
          if (std::string msg = k.extra(v); !msg.empty()) fail(k, shown, msg);
        if (!k.range.contains(v)) fail(k, shown, "must be " + k.range.phrase(v) + unit_suffix(k));
        k.ref(scene) = v * k.scale;
        break;
      }
      case Kind::Int: {
        if (!n.is_integer()) type_error(k, n, "an integer");
        int64_t v = n.as_integer()->get();
        if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
          fail(k, shown, "out of the integer range");
        if (!k.range.contains(static_cast<double>(v)))
          fail(k, shown, "must be " + k.range.phrase(static_cast<double>(v)) + unit_suffix(k));
        k.i(scene) = static_cast<int>(v);
        break;
      }
      case Kind::Bool:
        if (!n.is_boolean()) type_error(k, n, "true or false");
        k.b(scene) = n.as_boolean()->get();
        break;
      case Kind::String:
        if (!n.is_string()) type_error(k, n, "a string");
        if (k.nonempty && n.as_string()->get().empty()) fail(k, shown, "must not be empty");
        k.s(scene) = n.as_string()->get();
        break;
      case Kind::Enum: {
        if (!n.is_string()) type_error(k, n, "a string");
        const std::string& v = n.as_string()->get();
        auto it = std::find(k.choices.begin(), k.choices.end(), v);
        if (it == k.choices.end())
          fail(k, shown, "must be one of " + choices_text(k.choices, ", ") + suggest_choice(v, k.choices));
        k.eset(scene, static_cast<int>(it - k.choices.begin()));
        break;
      }
      case Kind::FloatArray: {
        const toml::array* a = n.as_array();
        if (!a) type_error(k, n, "an array of numbers");
        std::vector<double> out;
        for (const auto& e : *a) {
          if (!e.is_floating_point() && !e.is_integer()) type_error(k, n, "an array of numbers");
          const double v = e.value<double>().value_or(0.0);
          if (!std::isfinite(v)) fail(k, shown, "every entry must be a finite number" + unit_suffix(k));
          if (!k.range.contains(v))
            fail(k, shown, "entry " + fmt_num(v, 10) + " must be " + k.range.phrase(v) + unit_suffix(k));
          out.push_back(v * k.scale);
        }
        k.fa(scene) = std::move(out);
        break;
      }
      case Kind::StringArray: {
        const toml::array* a = n.as_array();
        if (!a) type_error(k, n, "an array of strings");
        std::vector<std::string> out;
        for (const auto& e : *a) {
          if (!e.is_string()) type_error(k, n, "an array of strings");
          const std::string& v = e.as_string()->get();
          if (!k.choices.empty() && std::find(k.choices.begin(), k.choices.end(), v) == k.choices.end())
            fail(k, shown, "unknown entry " + quote(v) + suggest_choice(v, k.choices) +
                               "; known: " + choices_text(k.choices, ", "));
          out.push_back(v);
        }
        k.sa(scene) = std::move(out);
        break;
      }
    }
  }

  // ---- the file ----

  struct Item {
    const toml::node* node;
    std::string section, key;  // section "" = a top-level entry named key
  };

  static bool before(const Item& a, const Item& b) {
    const auto& pa = a.node->source().begin;
    const auto& pb = b.node->source().begin;
    if (pa.line != pb.line) return pa.line < pb.line;
    return pa.column < pb.column;
  }

  // Every entry of the file, in document order, each checked against the registry.
  std::vector<std::pair<const KeyDef*, const toml::node*>> resolve_file(const toml::table& root) {
    std::vector<Item> items;
    for (auto&& [name, node] : root) {
      std::string sec(name.str());
      if (known_section(sec) && node.is_table()) {
        for (auto&& [kname, knode] : *node.as_table()) items.push_back({&knode, sec, std::string(kname.str())});
      } else {
        items.push_back({&node, "", sec});
      }
    }
    std::stable_sort(items.begin(), items.end(), before);

    std::vector<std::pair<const KeyDef*, const toml::node*>> out;
    for (const Item& it : items) {
      if (it.section.empty()) {
        const std::string& name = it.key;
        if (known_section(name))  // e.g. grains = 1
          fail_plain(name, show(*it.node), "[" + name + "] must be a table, got " + type_name(*it.node) +
                                               " " + show(*it.node));
        if (it.node->is_table())
          fail_plain(name, "", "unknown section [" + name + "]" + suggest_section(name));
        fail_plain(name, show(*it.node),
                   "unknown key " + name + " = " + show(*it.node) + " outside any section" + suggest_key("", name));
      }
      const KeyDef* k = find_key(it.section, it.key);
      if (!k)
        fail_plain(it.section + "." + it.key, show(*it.node),
                   "unknown key [" + it.section + "] " + it.key + " = " + show(*it.node) +
                       suggest_key(it.section, it.key));
      out.emplace_back(k, it.node);
    }
    return out;
  }

  // ---- --set overrides ----

  struct Override {
    const KeyDef* key;
    toml::table holder;  // {"v": value}
  };

  Override parse_override(const std::string& item) const {
    auto eq = item.find('=');
    if (eq == std::string::npos)
      fail_plain(item, "", "--set expects section.key=value, got " + quote(item));
    std::string full = trim(std::string_view(item).substr(0, eq));
    std::string raw = trim(std::string_view(item).substr(eq + 1));
    auto dot = full.find('.');
    std::string from = " (in --set " + item + ")";
    if (dot == std::string::npos) {
      if (known_section(full))
        fail_plain(full, raw, "--set needs section.key, got the section [" + full + "] alone" + from);
      fail_plain(full, raw, "unknown key " + full + suggest_key("", full) + from);
    }
    std::string sec = full.substr(0, dot), name = full.substr(dot + 1);
    if (!known_section(sec))
      fail_plain(full, raw, "unknown section [" + sec + "]" + suggest_section(sec) + from);
    const KeyDef* k = find_key(sec, name);
    if (!k) fail_plain(full, raw, "unknown key [" + sec + "] " + name + suggest_key(sec, name) + from);

    Override o{k, {}};
    bool parsed = false;
    try {
      toml::table t = toml::parse("v = " + raw, std::string_view("--set"));
      if (t.size() == 1 && t.contains("v")) {
        const toml::node& v = *t.get("v");
        bool stringy = k->kind == Kind::String || k->kind == Kind::Enum;
        if (!(stringy && !v.is_string())) {  // a string key keeps "2024" or "true" as text
          o.holder = std::move(t);
          parsed = true;
        }
      }
    } catch (const toml::parse_error&) {
    }
    if (!parsed) {
      // Bare words, as the shell leaves them: fixed, [grains,forces], grains,forces.
      if (k->kind == Kind::StringArray || k->kind == Kind::FloatArray) {
        std::string body = raw;
        if (body.size() >= 2 && body.front() == '[' && body.back() == ']') body = body.substr(1, body.size() - 2);
        toml::array arr;
        std::stringstream ss(body);
        std::string part;
        while (std::getline(ss, part, ','))
          if (std::string t = trim(part); !t.empty()) {
            // numbers of a float array as numbers (100,200); anything else stays text and is
            // refused by its type check with the value shown
            char* end = nullptr;
            const double v = std::strtod(t.c_str(), &end);
            if (k->kind == Kind::FloatArray && end != t.c_str() && *end == '\0')
              arr.push_back(v);
            else
              arr.push_back(t);
          }
        o.holder.insert_or_assign("v", std::move(arr));
      } else {
        o.holder.insert_or_assign("v", raw);
      }
    }
    return o;
  }

  // ---- cross-checks between keys (file units in messages) ----

  const KeyDef& key(std::string_view sec, std::string_view name) const { return *find_key(sec, name); }

  // Work that needs more memory than the machine has is refused here, before anything is
  // allocated, naming the key that asks for it: the bed (its grains, built and settled in
  // memory, indexed by 32 bits), the signals of the run (kept until its end) and the frames.
  void check_memory() {
    const Scene& s = scene;
    const Scene def;
    const double mem = static_cast<double>(machine_memory_bytes());
    auto bytes_text = [](double b) {
      const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
      int u = 0;
      for (; b >= 1000 && u < 6; ++u) b /= 1000;
      return fmt_num(b, 3) + " " + units[u];
    };
    const double d = s.grains.diameter_m, p = s.grains.polydispersity;
    // the grain count of deposit_bed (physics/experiment/bed.cpp): loose grains at a packing of 0.82, and
    // the floor's monolayer
    const double mean_area = 0.25 * std::numbers::pi * d * d * (1.0 + p * p / 3.0);
    const double loose = 0.82 * s.bed.length_m * s.bed.thickness_m / mean_area;
    const double floor = s.bed.length_m / (s.bed.floor_diameter_ratio * d);
    const double grains = loose + floor;
    const double bed_bytes = grains * kBytesPerGrain;
    const bool too_many = grains > kMaxGrains;
    if (too_many || (mem > 0 && bed_bytes > mem)) {
      // the key that asks most, relative to its default
      const double r_len = s.bed.length_m / def.bed.length_m, r_h = s.bed.thickness_m / def.bed.thickness_m;
      const double r_d = std::pow(def.grains.diameter_m / d, 2);
      const double r_f = (def.bed.floor_diameter_ratio / s.bed.floor_diameter_ratio) * (def.grains.diameter_m / d);
      const KeyDef* k = &key("bed", "length_mm");
      double worst = r_len;
      if (r_h > worst) k = &key("bed", "thickness_mm"), worst = r_h;
      if (r_d > worst) k = &key("grains", "diameter_mm"), worst = r_d;
      if (floor > loose && r_f > worst) k = &key("bed", "floor_diameter_ratio");
      fail_now(*k, "the bed would hold " + fmt_num(grains, 3) + " grains (bed.length_mm x bed.thickness_mm / "
                   "grains.diameter_mm^2), about " + bytes_text(bed_bytes) + " of memory, " +
                   (too_many ? "more than the 4.29e+09 grains a bed can index"
                             : "more than this machine's memory"));
    }
    if (s.slider.enabled) {
      const double rows = s.run.distance_m / s.run.signal_every_m;
      if (mem > 0 && rows * kBytesPerSignalRow > mem)
        fail_now(key("run", "signal_every_mm"),
                 "the run would keep " + fmt_num(rows, 3) + " signal rows ([run] distance_mm / signal_every_mm), about " +
                     bytes_text(rows * kBytesPerSignalRow) + " of memory, more than this machine's memory");
      if (s.output.frames_every_m > 0 && s.run.distance_m / s.output.frames_every_m > kMaxFrames)
        fail_now(key("output", "frames_every_mm"),
                 "the run would write " + fmt_num(s.run.distance_m / s.output.frames_every_m, 3) +
                     " frames ([run] distance_mm / frames_every_mm), more than " + fmt_num(kMaxFrames));
      if (s.output.recording_every_m > 0 && s.run.distance_m / s.output.recording_every_m > kMaxFrames)
        fail_now(key("output", "recording_every_mm"),
                 "the run would record " + fmt_num(s.run.distance_m / s.output.recording_every_m, 3) +
                     " frames ([run] distance_mm / recording_every_mm), more than " + fmt_num(kMaxFrames));
    }
    const double image = static_cast<double>(s.output.width_px) * s.output.height_px * kBytesPerPixel;
    if (mem > 0 && image > mem)
      fail_now(key("output", "width_px"), "a frame of " + std::to_string(s.output.width_px) + " x " +
                                              std::to_string(s.output.height_px) + " px needs about " +
                                              bytes_text(image) + " of memory, more than this machine's memory");
  }

  // [contact] law names a registered law, and a law's key set in the scene is one of its own.
  void check_law() {
    const KeyDef& law = key("contact", "law");
    if (!find_contact_law(scene.contact.law))
      fail_now(law, "unknown contact law; known: " + [] {
        std::string known;
        for (const auto& n : contact_law_names()) known += (known.empty() ? "" : ", ") + quote(n);
        return known;
      }());
    for (const auto& [k, src] : source)
      if (k->law_key && src != Source::Default && !law_declares(scene.contact.law, k->name))
        fail_now(*k, "is a key of the contact law " + quote(k->law) + ", not of [contact] law = " +
                         quote(scene.contact.law));
  }

  void cross_check() {
    Scene& s = scene;
    const double d = s.grains.diameter_m;
    check_law();
    auto in_mm = [](double m) { return fmt_num(m / mm, 6) + " mm"; };
    const std::string d_text = "[grains] diameter_mm = " + fmt_num(d / mm, 10);

    if (s.bed.length_m < 10 * d)
      fail_now(key("bed", "length_mm"),
               "must be at least 10 grain diameters (" + in_mm(10 * d) + " with " + d_text + ")");
    check_memory();
    if (s.bed.settle_max_time_s < s.bed.settle_min_time_s)
      fail_now(key("bed", "settle_max_time_s"),
               "must be >= [bed] settle_min_time_s = " + fmt_num(s.bed.settle_min_time_s, 10));

    // The predicted dashpot (v(n+1/2) + dt/2 a(n)) is explicit in the damping force: one contact
    // loses stability at 0.41 t_c instead of 0.50 (e_n = 0.5) and 0.19 instead of 0.29 (e_n = 0.1;
    // bench/dashpot_stability.py), and a bed with several contacts per grain earlier (the
    // hard-case bed settles at 0.18 t_c, not at 0.199: docs/speed_vs_error.md). 0.12 keeps
    // t_c/5's margin over the one-contact limit down to e_n = 0.1.
    if (s.contact.dashpot_velocity == DashpotVelocity::Predicted && s.run.dt_over_tc > kPredictedDtLimit)
      fail_now(key("run", "dt_over_tc"),
               "exceeds " + fmt_num(kPredictedDtLimit, 10) +
                   ", the stability limit of the time step with [contact] dashpot_velocity = \"predicted\" "
                   "(t_c/5 holds for \"half_step\" only)");

    if (s.output.video) {
      if (s.output.width_px % 2)
        fail_now(key("output", "width_px"), "must be even for video (H.264 yuv420p)");
      if (s.output.height_px % 2)
        fail_now(key("output", "height_px"), "must be even for video (H.264 yuv420p)");
    }

    if (!s.kick.at_m.empty()) {
      const KeyDef& at = key("kick", "at_mm");
      for (size_t i = 1; i < s.kick.at_m.size(); ++i)
        if (!(s.kick.at_m[i] > s.kick.at_m[i - 1]))
          fail_now(at, "must increase: " + fmt_num(s.kick.at_m[i] / mm, 10) + " follows " +
                           fmt_num(s.kick.at_m[i - 1] / mm, 10));
      if (s.kick.at_m.back() >= s.run.distance_m)
        fail_now(at, "the last kick, at " + fmt_num(s.kick.at_m.back() / mm, 10) +
                         " mm, must come before the end of the drive, [run] distance_mm = " +
                         fmt_num(s.run.distance_m / mm, 10));
    }

    if (s.output.force_profile && !(s.output.force_profile_from_m < s.run.distance_m))
      fail_now(key("output", "force_profile_from_mm"),
               "must be less than [run] distance_mm = " + fmt_num(s.run.distance_m / mm, 10) +
                   ": the force profile would average nothing");

    if (!s.slider.enabled) return;
    const SliderParams& sl = s.slider;
    const double disk = sl.disk_diameter_ratio * d;
    if (sl.length_m < 3 * disk)
      fail_now(key("slider", "length_mm"),
               "must be at least 3 slider disk diameters (3 x " + fmt_num(sl.disk_diameter_ratio, 10) +
                   " d = " + in_mm(3 * disk) + " with " + d_text + ")");

    // Horizontal extent: plate + projections of spatula and rear plate + one disk diameter.
    const double deg = std::numbers::pi / 180.0;
    const double extent = sl.length_m + disk +
                          std::max(0.0, sl.front_length_over_l * sl.length_m * std::cos(sl.front_angle_deg * deg)) +
                          std::max(0.0, sl.rear_length_over_l * sl.length_m * std::cos(sl.rear_angle_deg * deg));
    if (!(s.bed.length_m > extent))
      fail_now(key("bed", "length_mm"),
               "must exceed the slider's horizontal extent " + in_mm(extent) +
                   " (plate [slider] length_mm = " + fmt_num(sl.length_m / mm, 10) +
                   " + spatula + rear plate + one disk)");

    if (s.window.enabled) {
      if (s.window.ahead_m < 2 * d)
        fail_now(key("window", "ahead_mm"),
                 "must be at least 2 grain diameters (" + in_mm(2 * d) + " with " + d_text + ")");
      if (s.window.behind_m < 2 * d)
        fail_now(key("window", "behind_mm"),
                 "must be at least 2 grain diameters (" + in_mm(2 * d) + " with " + d_text + ")");
      if (s.window.ahead_m + s.window.behind_m < sl.length_m)
        fail_now(key("window", "ahead_mm"),
                 "window smaller than the slider: ahead_mm + behind_mm = " +
                     in_mm(s.window.ahead_m + s.window.behind_m) + " < [slider] length_mm = " +
                     fmt_num(sl.length_m / mm, 10));
    }
  }

  Scene run(const std::string& text, const std::vector<std::string>& overrides) {
    toml::table root;
    try {
      root = toml::parse(text, origin);
    } catch (const toml::parse_error& e) {
      throw SceneError(origin, static_cast<int>(e.source().begin.line), static_cast<int>(e.source().begin.column),
                       "TOML syntax error: " + one_line(std::string(e.description())));
    }
    auto file_entries = resolve_file(root);

    std::vector<Override> sets;
    for (const auto& item : overrides) sets.push_back(parse_override(item));

    // An override wins over the file, and a later override over an earlier one.
    auto overridden_after = [&](const KeyDef* k, size_t from) {
      for (size_t j = from; j < sets.size(); ++j)
        if (sets[j].key == k) return true;
      return false;
    };
    for (const auto& [k, node] : file_entries)
      if (!overridden_after(k, 0)) apply(*k, *node, Source::File);
    for (size_t j = 0; j < sets.size(); ++j)
      if (!overridden_after(sets[j].key, j + 1)) apply(*sets[j].key, *sets[j].holder.get("v"), Source::Set);

    scene.slider.enabled = root.contains("slider");
    for (const auto& o : sets)
      if (o.key->section == "slider") scene.slider.enabled = true;

    cross_check();

    if (!source.count(find_key("scene", "name")))
      scene.name = origin.empty() ? std::string() : std::filesystem::path(origin).stem().string();
    return std::move(scene);
  }
};

std::string compose(const std::string& file, const std::string& key, const std::string& value,
                    const std::string& msg) {
  std::string s = file.empty() ? "<scene>" : file;
  s += ": ";
  if (!key.empty()) {
    s += display_key(key);
    if (!value.empty()) s += " = " + value;
    s += ": ";
  }
  return one_line(s + msg);
}

}  // namespace

std::string slider_mode_name(SliderMode m) { return std::string(kModes[static_cast<int>(m)]); }

SceneError::SceneError(std::string file_, std::string key_, std::string value_, const std::string& what)
    : std::runtime_error(compose(file_, key_, value_, what)),
      file(std::move(file_)),
      key(std::move(key_)),
      value(std::move(value_)) {}

SceneError::SceneError(std::string file_, int line_, int column_, const std::string& what)
    : std::runtime_error(one_line((file_.empty() ? std::string("<scene>") : file_) + ":" +
                                  std::to_string(line_) + ":" + std::to_string(column_) + ": " + what)),
      file(std::move(file_)),
      line(line_),
      column(column_) {}

double Scene::pressure_Pa() const {
  constexpr double gravity = 9.81;
  return slider.mass_kg * gravity / (slider.length_m * grains.diameter_m);
}

Scene parse_scene(const std::string& toml_text, const std::string& origin,
                  const std::vector<std::string>& overrides) {
  Loader loader;
  loader.origin = origin;
  return loader.run(toml_text, overrides);
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  constexpr uint64_t kMaxSceneFileBytes = uint64_t{16} << 20;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw SceneError(path, "", "", "is a folder, not a scene file");
  // a scene is a few kB of text: /dev/zero, a FIFO or a file of gigabytes is refused unread
  std::string text;
  try {
    text = read_input_file(path, "scene file", kMaxSceneFileBytes);
  } catch (const FileReadError& e) {
    throw SceneError(path, "", "", std::string(e.what()).substr(path.size() + 2));
  }
  Scene s = parse_scene(text, path, overrides);
  s.path = path;
  return s;
}

std::vector<SceneKeyDoc> scene_key_docs() {
  Scene defaults;
  std::vector<SceneKeyDoc> out;
  for (const auto& k : registry()) {
    SceneKeyDoc d;
    d.key = k.full();
    d.unit = std::string(k.unit);
    if (!k.default_doc.empty())
      d.default_value = std::string(k.default_doc);
    else if (k.kind == Kind::Float)
      d.default_value = fmt_num(k.ref(defaults) / k.scale, 6);
    else
      d.default_value = value_text(k, defaults);
    d.description = std::string(k.doc);
    switch (k.kind) {
      case Kind::Float: d.valid = k.range.text(); break;
      case Kind::Int: d.valid = "integer " + k.range.text(); break;
      case Kind::Bool: d.valid = "true, false"; break;
      case Kind::String: d.valid = k.nonempty ? "non-empty string" : "string"; break;
      case Kind::Enum: d.valid = "one of " + choices_text(k.choices, ", "); break;
      case Kind::StringArray: d.valid = "array of " + choices_text(k.choices, ", "); break;
      case Kind::FloatArray: d.valid = "array, each " + k.range.text(); break;
    }
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace ss
