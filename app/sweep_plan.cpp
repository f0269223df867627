// A sweep file read and expanded: its tables ([sweep], [set], [grid], [[points]], [slurm]) checked
// against the scene keys, the points (grid x points), and the runs (points x seeds) with their ids
// and the scene each one loads (docs/sweeps.md).
#include "app/sweep.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "app/sweep_detail.h"
#include "app/usage.h"
#include "physics/experiment/bed.h"
#include "physics/experiment/experiment.h"
#include "physics/io/file_read.h"
#include "physics/io/hash.h"
#include "physics/scene/scene.h"

namespace fs = std::filesystem;

namespace ss::app {

using namespace sweep_detail;

namespace {

std::string hex(uint64_t v, int digits) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return std::string(buf + 16 - digits);
}

std::string quote_toml(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default: out += c;
    }
  }
  return out + "\"";
}

// A TOML value as text that --set reads back exactly (floats in shortest round-trip form).
std::string toml_text(const toml::node& n) {
  if (auto s = n.as_string()) return quote_toml(s->get());
  if (auto i = n.as_integer()) return std::to_string(i->get());
  if (auto f = n.as_floating_point()) {
    const double v = f->get();
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    std::string t = fmt_double(v);
    if (t.find_first_of(".eE") == std::string::npos) t += ".0";  // keep it a float
    return t;
  }
  if (auto b = n.as_boolean()) return b->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::string out = "[";
    for (size_t k = 0; k < a->size(); ++k) out += (k ? ", " : "") + toml_text(*a->get(k));
    return out + "]";
  }
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  return os.str();
}

const std::set<std::string>& scene_keys() {
  static const std::set<std::string> keys = [] {
    std::set<std::string> k;
    for (const auto& d : scene_key_docs()) k.insert(d.key);
    return k;
  }();
  return keys;
}

std::string where(const std::string& file, const toml::node& n) {
  const auto& src = n.source().begin;
  if (src.line == 0) return file;
  return file + ":" + std::to_string(src.line);
}

void check_key(const std::string& file, const std::string& table, const std::string& key, const toml::node& n) {
  if (key == "bed.seed")
    throw SweepError(where(file, n) + ": [" + table + "] " + key +
                     ": the seeds are given by [sweep] seeds = [...], not as a parameter");
  if (scene_keys().count(key)) return;
  std::string best;
  size_t bd = 1000;
  for (const auto& k : scene_keys()) {
    const size_t d = edit_distance(key, k);
    if (d < bd) bd = d, best = k;
  }
  std::string hint = bd <= 3 ? " (did you mean " + best + "?)" : " (sandslider keys lists them)";
  if (key.find('.') == std::string::npos) hint = " (keys are section.key, e.g. \"slider.mass_g\")" + hint;
  throw SweepError(where(file, n) + ": [" + table + "] unknown scene key " + key + hint);
}

// Flattens nested tables into "a.b" keys ("slider.mass_g" quoted, or [grid.slider] mass_g, ...).
void flatten(const toml::table& t, const std::string& prefix,
             std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (auto&& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (auto sub = v.as_table())
      flatten(*sub, key, out);
    else
      out.emplace_back(key, &v);
  }
}

// A sweep or scene file is text of a few kB: a folder, a device (/dev/zero), a FIFO or a file of
// gigabytes is refused unread, with the path and the reason.
std::string read_file_bytes(const std::string& path, const std::string& what = "sweep file") {
  try {
    return read_input_file(path, what, uint64_t{16} << 20);
  } catch (const FileReadError& e) {
    throw SweepError(e.what());
  }
}

std::string self_exe() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("sandslider") : p.string();
}

}  // namespace

std::string Sweep::param(size_t p, const std::string& key) const {
  for (const auto& [k, v] : points.at(p).values)
    if (k == key) return v;
  return "";
}

// ---------------------------------------------------------------------------------------------
// Sweep file

namespace {

void expand_runs(Sweep& s) {
  s.runs.clear();
  const std::string scene_name = fs::path(s.scene).filename().string();
  std::set<std::string> ids;
  for (size_t p = 0; p < s.points.size(); ++p) {
    std::vector<std::string> base;
    for (const auto& [k, v] : s.fixed) base.push_back(k + "=" + v);
    for (const auto& [k, v] : s.points[p].values) base.push_back(k + "=" + v);
    uint64_t h = fnv1a(scene_name);
    for (const auto& o : base) h = fnv1a(o, fnv1a("\n", h));
    for (long seed : s.seeds) {
      SweepRun r;
      r.point = p;
      r.seed = seed;
      r.id = std::string("p").append(hex(h, 8)).append("_s").append(std::to_string(seed));
      if (!ids.insert(r.id).second)
        throw SweepError(s.file + ": point " + std::to_string(p) + " is the same as an earlier point (run " + r.id + ")");
      r.overrides = base;
      r.overrides.push_back("bed.seed=" + std::to_string(seed));
      r.length_mm = r.mass_g = r.front_angle_deg = r.push_dx_mm = r.push_dy_mm = r.pressure_Pa = kNaN;
      try {
        const Scene sc = load_scene(s.scene, r.overrides);
        r.length_mm = sc.slider.length_m * 1e3;
        r.mass_g = sc.slider.mass_kg * 1e3;
        r.front_angle_deg = sc.slider.front_angle_deg;
        r.push_dx_mm = sc.slider.push_dx_m * 1e3;
        r.push_dy_mm = sc.slider.push_dy_m * 1e3;
        r.pressure_Pa = sc.pressure_Pa();
        const std::string dir = s.cache.empty() ? default_cache_dir(sc) : s.cache;
        r.bed_file = dir + "/bed-" + bed_hash(sc) + ".state";
      } catch (const SceneError& e) {
        r.load_error = e.what();
      }
      s.runs.push_back(std::move(r));
    }
  }
}

}  // namespace

namespace {

using Grid = std::vector<std::pair<std::string, std::vector<std::string>>>;  // key -> values

// [sweep]: the base scene (relative to the sweep file), name, figure, seeds.
void read_sweep_table(const toml::table& root, const std::string& path, Sweep& s) {
  const toml::table* sw = root["sweep"].as_table();
  if (!sw) throw SweepError(path + ": missing [sweep] table (with scene = \"...\")");
  for (auto&& [k, v] : *sw) {
    const std::string key(k.str());
    if (key != "name" && key != "scene" && key != "seeds" && key != "figure" && key != "description")
      throw SweepError(where(path, v) + ": [sweep] unknown key " + key +
                       " (name, scene, seeds, figure, description)");
  }
  auto scene = (*sw)["scene"].value<std::string>();
  if (!scene || scene->empty()) throw SweepError(path + ": [sweep] scene = \"FILE.toml\" is required (relative to the sweep file)");
  fs::path sp = *scene;
  if (sp.is_relative()) sp = fs::path(s.file).parent_path() / sp;
  s.scene = sp.lexically_normal().string();
  if (!fs::is_regular_file(s.scene))
    throw SweepError(where(path, *(*sw).get("scene")) + ": [sweep] scene = " + quote_toml(*scene) + ": no such file " +
                     s.scene);
  s.scene_digest = hex(fnv1a(read_file_bytes(s.scene, "scene file")), 16);
  s.name = (*sw)["name"].value_or(fs::path(path).stem().string());
  s.figure = (*sw)["figure"].value_or(std::string());
  if (!s.figure.empty() && s.figure != "pressure" && s.figure != "push" && s.figure != "angle" && s.figure != "scraping")
    throw SweepError(path + ": [sweep] figure = " + quote_toml(s.figure) +
                     ": one of \"pressure\", \"push\", \"angle\", \"scraping\"");
  if (const toml::node* seeds = sw->get("seeds")) {
    const toml::array* a = seeds->as_array();
    if (!a || a->empty())
      throw SweepError(where(path, *seeds) + ": [sweep] seeds = " + toml_text(*seeds) +
                       ": expected a non-empty array of integers, e.g. [1, 2, 3]");
    std::set<long> seen;
    for (const auto& e : *a) {
      auto v = e.value<int64_t>();
      if (!e.is_integer() || *v < 0)
        throw SweepError(where(path, *seeds) + ": [sweep] seeds: " + toml_text(e) + " is not an integer >= 0");
      if (!seen.insert(*v).second)
        throw SweepError(where(path, *seeds) + ": [sweep] seeds: " + std::to_string(*v) + " is given twice");
      s.seeds.push_back(static_cast<long>(*v));
    }
  } else {
    s.seeds = {1};
  }
}

// [set]: the fixed overrides. Returns their keys.
std::set<std::string> read_set(const toml::table& root, const std::string& path, Sweep& s) {
  std::set<std::string> fixed_keys;
  if (const toml::node* n = root.get("set")) {
    if (!n->is_table()) throw SweepError(where(path, *n) + ": [set] must be a table of scene keys");
    std::vector<std::pair<std::string, const toml::node*>> flat;
    flatten(*n->as_table(), "", flat);
    for (const auto& [k, v] : flat) {
      check_key(path, "set", k, *v);
      s.fixed.emplace_back(k, toml_text(*v));
      fixed_keys.insert(k);
    }
  }
  return fixed_keys;
}

// [grid]: keys sorted; their cartesian product, the last one varying fastest, makes the points.
Grid read_grid(const toml::table& root, const std::string& path, const std::set<std::string>& fixed_keys) {
  Grid grid;
  if (const toml::node* n = root.get("grid")) {
    if (!n->is_table()) throw SweepError(where(path, *n) + ": [grid] must be a table of key = [values]");
    std::vector<std::pair<std::string, const toml::node*>> flat;
    flatten(*n->as_table(), "", flat);
    for (const auto& [k, v] : flat) {
      check_key(path, "grid", k, *v);
      if (fixed_keys.count(k)) throw SweepError(where(path, *v) + ": " + k + " is both in [set] and in [grid]");
      const toml::array* a = v->as_array();
      if (!a || a->empty())
        throw SweepError(where(path, *v) + ": [grid] " + k + " = " + toml_text(*v) +
                         ": expected a non-empty array of values, e.g. [0.02, 0.05]");
      std::vector<std::string> vals;
      for (const auto& e : *a) vals.push_back(toml_text(e));
      grid.emplace_back(k, vals);
    }
    std::sort(grid.begin(), grid.end());
  }
  return grid;
}

// [[points]]: each a table of key = value, none of them in [set] or [grid].
std::vector<SweepPoint> read_points(const toml::table& root, const std::string& path,
                                    const std::set<std::string>& fixed_keys, const Grid& grid) {
  std::vector<SweepPoint> base;
  if (const toml::node* n = root.get("points")) {
    const toml::array* a = n->as_array();
    if (!a || !a->is_array_of_tables())
      throw SweepError(where(path, *n) + ": points must be an array of tables: [[points]] key = value ...");
    for (const auto& e : *a) {
      std::vector<std::pair<std::string, const toml::node*>> flat;
      flatten(*e.as_table(), "", flat);
      SweepPoint pt;
      for (const auto& [k, v] : flat) {
        check_key(path, "points", k, *v);
        if (fixed_keys.count(k)) throw SweepError(where(path, *v) + ": " + k + " is both in [set] and in [[points]]");
        for (const auto& g : grid)
          if (g.first == k) throw SweepError(where(path, *v) + ": " + k + " is both in [grid] and in [[points]]");
        pt.values.emplace_back(k, toml_text(*v));
      }
      std::sort(pt.values.begin(), pt.values.end());
      base.push_back(std::move(pt));
    }
  }
  return base;
}

// The points: every [[points]] entry (or one empty one) times the grid's product; and the
// parameter columns, every key a point sets.
void expand_points(Sweep& s, const std::vector<SweepPoint>& base, const Grid& grid) {
  for (const auto& b : base) {
    std::vector<size_t> idx(grid.size(), 0);
    while (true) {
      SweepPoint pt = b;
      for (size_t g = 0; g < grid.size(); ++g) pt.values.emplace_back(grid[g].first, grid[g].second[idx[g]]);
      std::sort(pt.values.begin(), pt.values.end());
      s.points.push_back(std::move(pt));
      size_t g = grid.size();
      while (g > 0) {
        --g;
        if (++idx[g] < grid[g].second.size()) break;
        idx[g] = 0;
        if (g == 0) {
          g = grid.size() + 1;
          break;
        }
      }
      if (grid.empty() || g == grid.size() + 1) break;
    }
  }
  std::set<std::string> keys;
  for (const auto& p : s.points)
    for (const auto& kv : p.values) keys.insert(kv.first);
  s.keys.assign(keys.begin(), keys.end());
}

// [slurm]: the resources of the Slurm scripts.
void read_slurm(const toml::table& root, const std::string& path, Sweep& s) {
  if (const toml::node* n = root.get("slurm")) {
    const toml::table* t = n->as_table();
    if (!t) throw SweepError(where(path, *n) + ": [slurm] must be a table");
    for (auto&& kv : *t) {
      // plain references, not a structured binding: clang 14 cannot capture those in the lambdas below
      const std::string key(kv.first.str());
      const toml::node& v = kv.second;
      auto str = [&]() {
        auto x = v.value<std::string>();
        if (!x) throw SweepError(where(path, v) + ": [slurm] " + key + " = " + toml_text(v) + ": expected a string");
        return *x;
      };
      auto strs = [&]() {
        std::vector<std::string> out;
        const toml::array* a = v.as_array();
        if (!a) throw SweepError(where(path, v) + ": [slurm] " + key + ": expected an array of strings");
        for (const auto& e : *a) {
          auto x = e.value<std::string>();
          if (!x) throw SweepError(where(path, v) + ": [slurm] " + key + ": expected an array of strings");
          out.push_back(*x);
        }
        return out;
      };
      auto integer = [&]() {
        auto x = v.value<int64_t>();
        if (!v.is_integer() || *x < 0)
          throw SweepError(where(path, v) + ": [slurm] " + key + " = " + toml_text(v) + ": expected an integer >= 0");
        return static_cast<int>(*x);
      };
      if (key == "time") s.slurm.time = str();
      else if (key == "partition") s.slurm.partition = str();
      else if (key == "account") s.slurm.account = str();
      else if (key == "mem") s.slurm.mem = str();
      else if (key == "job_name") s.slurm.job_name = str();
      else if (key == "cpus_per_task") s.slurm.cpus_per_task = std::max(1, integer());
      else if (key == "max_parallel") s.slurm.max_parallel = integer();
      else if (key == "sbatch") s.slurm.sbatch = strs();
      else if (key == "setup") s.slurm.setup = strs();
      else
        throw SweepError(where(path, v) + ": [slurm] unknown key " + key +
                         " (time, partition, account, mem, job_name, cpus_per_task, max_parallel, sbatch, setup)");
    }
  }
}

}  // namespace

Sweep load_sweep(const std::string& path, const std::string& cache) {
  Sweep s;
  s.file = fs::absolute(path).lexically_normal().string();
  s.cache = cache.empty() ? "" : fs::absolute(cache).lexically_normal().string();
  s.binary = self_exe();
  const std::string text = read_file_bytes(path);
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(path));
  } catch (const toml::parse_error& e) {
    throw SweepError(path + ":" + std::to_string(e.source().begin.line) + ":" + std::to_string(e.source().begin.column) +
                     ": TOML syntax error: " + std::string(e.description()));
  }
  static const std::set<std::string> tables = {"sweep", "set", "grid", "points", "slurm"};
  for (auto&& [k, v] : root)
    if (!tables.count(std::string(k.str())))
      throw SweepError(where(path, v) + ": unknown table [" + std::string(k.str()) +
                       "] (a sweep file has [sweep], [set], [grid], [[points]], [slurm])");

  read_sweep_table(root, path, s);
  const std::set<std::string> fixed_keys = read_set(root, path, s);
  const Grid grid = read_grid(root, path, fixed_keys);
  std::vector<SweepPoint> base = read_points(root, path, fixed_keys, grid);
  if (base.empty()) base.emplace_back();
  expand_points(s, base, grid);
  read_slurm(root, path, s);
  expand_runs(s);
  return s;
}

size_t runs_that_do_not_load(const Sweep& s, std::string& first) {
  size_t n = 0;
  for (const auto& r : s.runs)
    if (!r.load_error.empty()) {
      if (!n) first = r.id + ": " + r.load_error;
      ++n;
    }
  return n;
}

}  // namespace ss::app
