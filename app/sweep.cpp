#include "app/sweep.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <toml++/toml.h>

#include "app/common.h"
#include "app/usage.h"
#include "physics/experiment/bed.h"
#include "physics/experiment/experiment.h"
#include "physics/scene/scene.h"
#include "physics/io/state_io.h"

namespace fs = std::filesystem;

namespace ss::app {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

uint64_t fnv1a(std::string_view s, uint64_t h = 1469598103934665603ull) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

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

// The value as a CSV cell: strings without their quotes.
std::string display_value(const std::string& toml_value) {
  if (toml_value.size() >= 2 && toml_value.front() == '"' && toml_value.back() == '"') {
    try {
      auto t = toml::parse("v = " + toml_value);
      if (auto s = t["v"].value<std::string>()) return *s;
    } catch (const toml::parse_error&) {
    }
  }
  return toml_value;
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

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SweepError(path + ": cannot open (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string self_exe() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("sandslider") : p.string();
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,+@%") ==
                        std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

double num_or_nan(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string fmt_double(double v) {
  if (!std::isfinite(v)) return "";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string out = "\"";
  for (char c : v) {
    if (c == '"') out += '"';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool q = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          q = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      q = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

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

  // [sweep]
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
  s.scene_digest = hex(fnv1a(read_file_bytes(s.scene)), 16);
  s.name = (*sw)["name"].value_or(fs::path(path).stem().string());
  s.figure = (*sw)["figure"].value_or(std::string());
  if (!s.figure.empty() && s.figure != "pressure" && s.figure != "push" && s.figure != "angle")
    throw SweepError(path + ": [sweep] figure = " + quote_toml(s.figure) + ": one of \"pressure\", \"push\", \"angle\"");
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

  // [set]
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

  // [grid]: cartesian product, keys sorted, the last one varying fastest
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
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

  // [[points]]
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
  if (base.empty()) base.emplace_back();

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

  // [slurm]
  if (const toml::node* n = root.get("slurm")) {
    const toml::table* t = n->as_table();
    if (!t) throw SweepError(where(path, *n) + ": [slurm] must be a table");
    for (auto&& [k, v] : *t) {
      const std::string key(k.str());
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
  expand_runs(s);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Manifest

nlohmann::json manifest_json(const Sweep& s) {
  using nlohmann::json;
  json j;
  j["kind"] = "sandslider sweep manifest";
  j["version"] = 1;
  j["name"] = s.name;
  j["sweep_file"] = s.file;
  j["scene"] = s.scene;
  j["scene_digest"] = s.scene_digest;
  j["binary"] = s.binary;
  j["cache"] = s.cache;
  j["figure"] = s.figure;
  j["keys"] = s.keys;
  j["seeds"] = s.seeds;
  j["fixed"] = json::array();
  for (const auto& [k, v] : s.fixed) j["fixed"].push_back({k, v});
  j["points"] = json::array();
  for (const auto& p : s.points) {
    json pj = json::array();
    for (const auto& [k, v] : p.values) pj.push_back({k, v});
    j["points"].push_back(pj);
  }
  j["slurm"] = {{"time", s.slurm.time},         {"partition", s.slurm.partition},
                {"account", s.slurm.account},   {"mem", s.slurm.mem},
                {"job_name", s.slurm.job_name}, {"cpus_per_task", s.slurm.cpus_per_task},
                {"max_parallel", s.slurm.max_parallel}, {"sbatch", s.slurm.sbatch},
                {"setup", s.slurm.setup}};
  j["runs"] = json::array();
  for (size_t i = 0; i < s.runs.size(); ++i) {
    const SweepRun& r = s.runs[i];
    j["runs"].push_back({{"task", i},
                         {"id", r.id},
                         {"point", r.point},
                         {"seed", r.seed},
                         {"overrides", r.overrides},
                         {"slider_length_mm", json_number(r.length_mm)},
                         {"slider_mass_g", json_number(r.mass_g)},
                         {"front_angle_deg", json_number(r.front_angle_deg)},
                         {"push_dx_mm", json_number(r.push_dx_mm)},
                         {"push_dy_mm", json_number(r.push_dy_mm)},
                         {"pressure_Pa", json_number(r.pressure_Pa)},
                         {"load_error", r.load_error},
                         {"bed_file", r.bed_file}});
  }
  return j;
}

Sweep sweep_from_manifest(const nlohmann::json& j, const std::string& origin) {
  try {
    Sweep s;
    if (j.value("kind", std::string()) != "sandslider sweep manifest")
      throw SweepError(origin + ": not a sandslider sweep manifest");
    s.name = j.at("name").get<std::string>();
    s.file = j.at("sweep_file").get<std::string>();
    s.scene = j.at("scene").get<std::string>();
    s.scene_digest = j.value("scene_digest", std::string());
    s.binary = j.value("binary", std::string());
    s.cache = j.value("cache", std::string());
    s.figure = j.value("figure", std::string());
    s.keys = j.at("keys").get<std::vector<std::string>>();
    s.seeds = j.at("seeds").get<std::vector<long>>();
    for (const auto& f : j.at("fixed")) s.fixed.emplace_back(f.at(0).get<std::string>(), f.at(1).get<std::string>());
    for (const auto& p : j.at("points")) {
      SweepPoint pt;
      for (const auto& kv : p) pt.values.emplace_back(kv.at(0).get<std::string>(), kv.at(1).get<std::string>());
      s.points.push_back(std::move(pt));
    }
    if (j.contains("slurm")) {
      const auto& sl = j["slurm"];
      s.slurm.time = sl.value("time", s.slurm.time);
      s.slurm.partition = sl.value("partition", std::string());
      s.slurm.account = sl.value("account", std::string());
      s.slurm.mem = sl.value("mem", s.slurm.mem);
      s.slurm.job_name = sl.value("job_name", std::string());
      s.slurm.cpus_per_task = sl.value("cpus_per_task", 1);
      s.slurm.max_parallel = sl.value("max_parallel", 0);
      s.slurm.sbatch = sl.value("sbatch", std::vector<std::string>());
      s.slurm.setup = sl.value("setup", std::vector<std::string>());
    }
    auto num = [](const nlohmann::json& r, const char* k) {
      return r.contains(k) && r[k].is_number() ? r[k].get<double>() : kNaN;
    };
    for (const auto& rj : j.at("runs")) {
      SweepRun r;
      r.id = rj.at("id").get<std::string>();
      r.point = rj.at("point").get<size_t>();
      r.seed = rj.at("seed").get<long>();
      r.overrides = rj.at("overrides").get<std::vector<std::string>>();
      r.length_mm = num(rj, "slider_length_mm");
      r.mass_g = num(rj, "slider_mass_g");
      r.front_angle_deg = num(rj, "front_angle_deg");
      r.push_dx_mm = num(rj, "push_dx_mm");
      r.push_dy_mm = num(rj, "push_dy_mm");
      r.pressure_Pa = num(rj, "pressure_Pa");
      r.load_error = rj.value("load_error", std::string());
      r.bed_file = rj.value("bed_file", std::string());
      if (r.point >= s.points.size()) throw SweepError(origin + ": run " + r.id + " names a point that is not listed");
      s.runs.push_back(std::move(r));
    }
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw SweepError(origin + ": malformed manifest: " + e.what());
  }
}

Sweep read_manifest(const std::string& dir) {
  const std::string path = dir + "/manifest.json";
  std::ifstream in(path);
  if (!in)
    throw SweepError(path + ": cannot open (" + std::string(std::strerror(errno)) +
                     "); is this a sweep folder? (sandslider sweep writes it)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw SweepError(path + ": not valid JSON: " + e.what());
  }
  return sweep_from_manifest(j, path);
}

// ---------------------------------------------------------------------------------------------
// Runs on disk and the tables

std::string run_dir(const std::string& out, const SweepRun& r) { return out + "/runs/" + r.id; }

RunRecord read_run(const std::string& out, const SweepRun& r) {
  RunRecord rec;
  const std::string dir = run_dir(out, r);
  {
    std::ifstream in(dir + "/summary.json");
    if (in) {
      try {
        rec.summary = nlohmann::json::parse(in);
        rec.status = RunStatus::Ok;
        return rec;
      } catch (const nlohmann::json::exception&) {
        rec.summary = nullptr;  // not finished writing (cannot happen: written atomically): pending
      }
    }
  }
  std::ifstream err(dir + "/error.txt");
  if (err) {
    rec.status = RunStatus::Failed;
    std::string first;
    std::getline(err, first);
    std::getline(err, rec.error);
    if (first.rfind("exit_code=", 0) == 0)
      rec.exit_code = std::atoi(first.c_str() + 10);
    else if (first.rfind("signal=", 0) == 0)
      rec.exit_code = -std::atoi(first.c_str() + 7);
  }
  return rec;
}

namespace {

struct Stat {
  size_t n = 0;
  double sum = 0, sum2 = 0;
  void add(double v) {
    if (!std::isfinite(v)) return;
    ++n;
    sum += v;
    sum2 += v * v;
  }
  double mean() const { return n ? sum / double(n) : kNaN; }
  // sample standard deviation (n - 1); NaN below two values
  double sd() const {
    if (n < 2) return kNaN;
    const double m = mean();
    return std::sqrt(std::max(0.0, (sum2 - double(n) * m * m) / double(n - 1)));
  }
};

}  // namespace

Tally write_tables(const Sweep& s, const std::string& out) {
  Tally tally;
  std::vector<RunRecord> recs;
  recs.reserve(s.runs.size());
  for (const auto& r : s.runs) recs.push_back(read_run(out, r));

  std::ostringstream res;
  res << "id,point";
  for (const auto& k : s.keys) res << "," << csv_field(k);
  res << ",seed,wavelength_mm,amplitude_mm,lambda_over_l,a_over_l,pressure_Pa,mean_theta_deg,periodicity,stable,"
         "wall_seconds,status,error\n";
  for (size_t i = 0; i < s.runs.size(); ++i) {
    const SweepRun& r = s.runs[i];
    const RunRecord& rec = recs[i];
    res << csv_field(r.id) << "," << r.point;
    for (const auto& k : s.keys) res << "," << csv_field(display_value(s.param(r.point, k)));
    res << "," << r.seed;
    const nlohmann::json& j = rec.summary;
    const bool ok = rec.status == RunStatus::Ok;
    auto col = [&](const char* key) { return ok ? fmt_double(num_or_nan(j, key)) : std::string(); };
    res << "," << col("wavelength_mm") << "," << col("amplitude_mm") << "," << col("lambda_over_l") << ","
        << col("a_over_l") << ","
        << (ok && j.contains("pressure_Pa") ? col("pressure_Pa") : fmt_double(r.pressure_Pa)) << ","
        << col("mean_theta_deg") << "," << col("periodicity") << ",";
    if (ok && j.contains("stable") && j["stable"].is_boolean()) res << (j["stable"].get<bool>() ? "true" : "false");
    res << "," << col("wall_seconds") << ",";
    switch (rec.status) {
      case RunStatus::Ok: res << "ok,"; ++tally.ok; break;
      case RunStatus::Failed: {
        std::string e = rec.exit_code < 0 ? "signal " + std::to_string(-rec.exit_code) : "exit " + std::to_string(rec.exit_code);
        if (!rec.error.empty()) e += ": " + rec.error;
        res << "failed," << csv_field(e);
        ++tally.failed;
        break;
      }
      case RunStatus::Pending: res << "pending,"; ++tally.pending; break;
    }
    res << "\n";
  }

  std::ostringstream pts;
  pts << "point";
  for (const auto& k : s.keys) pts << "," << csv_field(k);
  pts << ",slider_length_mm,slider_mass_g,front_angle_deg,push_dx_mm,push_dy_mm,pressure_Pa,n_seeds,n_ok,n_failed,"
         "n_pending,lambda_over_l_mean,lambda_over_l_std,n_lambda,a_over_l_mean,a_over_l_std,wavelength_mm_mean,"
         "wavelength_mm_std,amplitude_mm_mean,amplitude_mm_std,periodicity_mean,periodicity_std,fraction_unstable,"
         "mean_theta_deg_mean\n";
  for (size_t p = 0; p < s.points.size(); ++p) {
    const SweepRun* first = nullptr;
    size_t n = 0, ok = 0, failed = 0, pending = 0, unstable = 0;
    Stat lam, al, wl, am, per, th;
    for (size_t i = 0; i < s.runs.size(); ++i) {
      if (s.runs[i].point != p) continue;
      if (!first) first = &s.runs[i];
      ++n;
      const RunRecord& rec = recs[i];
      if (rec.status == RunStatus::Failed) ++failed;
      if (rec.status == RunStatus::Pending) ++pending;
      if (rec.status != RunStatus::Ok) continue;
      ++ok;
      const auto& j = rec.summary;
      lam.add(num_or_nan(j, "lambda_over_l"));
      al.add(num_or_nan(j, "a_over_l"));
      wl.add(num_or_nan(j, "wavelength_mm"));
      am.add(num_or_nan(j, "amplitude_mm"));
      per.add(num_or_nan(j, "periodicity"));
      th.add(num_or_nan(j, "mean_theta_deg"));
      if (j.contains("stable") && j["stable"].is_boolean() && !j["stable"].get<bool>()) ++unstable;
    }
    pts << p;
    for (const auto& k : s.keys) pts << "," << csv_field(display_value(s.param(p, k)));
    const auto f = fmt_double;
    pts << "," << f(first ? first->length_mm : kNaN) << "," << f(first ? first->mass_g : kNaN) << ","
        << f(first ? first->front_angle_deg : kNaN) << "," << f(first ? first->push_dx_mm : kNaN) << ","
        << f(first ? first->push_dy_mm : kNaN) << "," << f(first ? first->pressure_Pa : kNaN) << "," << n << "," << ok
        << "," << failed << "," << pending << "," << f(lam.mean()) << "," << f(lam.sd()) << "," << lam.n << ","
        << f(al.mean()) << "," << f(al.sd()) << "," << f(wl.mean()) << "," << f(wl.sd()) << "," << f(am.mean()) << ","
        << f(am.sd()) << "," << f(per.mean()) << "," << f(per.sd()) << ","
        << (ok ? f(double(unstable) / double(ok)) : std::string()) << "," << f(th.mean()) << "\n";
  }
  write_text_atomic(out + "/results.csv", res.str());
  write_text_atomic(out + "/points.csv", pts.str());
  return tally;
}

// ---------------------------------------------------------------------------------------------
// Slurm

namespace {

// The lines both array scripts share: one task of cpus_per_task cores each, the limits and extra
// #SBATCH lines of [slurm], then the user's setup lines (module loads and the like).
void slurm_resources_and_setup(std::ostream& o, const SlurmOptions& sl) {
  o << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << sl.cpus_per_task << "\n"
    << "#SBATCH --time=" << sl.time << "\n";
  if (!sl.mem.empty()) o << "#SBATCH --mem=" << sl.mem << "\n";
  if (!sl.partition.empty()) o << "#SBATCH --partition=" << sl.partition << "\n";
  if (!sl.account.empty()) o << "#SBATCH --account=" << sl.account << "\n";
  for (const auto& e : sl.sbatch) o << "#SBATCH " << e << "\n";
  o << "set -euo pipefail\n";
  for (const auto& line : sl.setup) o << line << "\n";
}

}  // namespace

std::string slurm_script(const Sweep& s, const std::string& out_rel) {
  const std::string out = fs::absolute(out_rel).lexically_normal().string();
  const size_t n = s.runs.size();
  std::ostringstream o;
  o << "#!/bin/bash\n"
    << "# sandslider sweep " << s.name << ": " << n << " runs (" << s.points.size() << " points x " << s.seeds.size()
    << " seeds), one Slurm array task per run.\n"
    << "# Written by `sandslider sweep " << s.file << " --out " << out << " --slurm`.\n"
    << "#   submit:            sbatch " << out << "/sweep.slurm\n"
    << "#   then, when done:   " << s.binary << " collect " << out << "\n"
    << "#   (or chained:       sbatch --dependency=afterany:<JOBID> --wrap '" << s.binary << " collect " << out
    << "')\n"
    << "# Task K runs run K of manifest.json into " << out << "/runs/<id>/; a finished run is not run again.\n"
    << "# If beds.slurm exists, submit it first and this one with --dependency=afterok:<its JOBID>.\n";
  if (n > 1001)
    o << "# NOTE: " << n << " tasks exceed Slurm's default MaxArraySize (1001); ask your admins or split the sweep.\n";
  o << "#SBATCH --job-name=" << (s.slurm.job_name.empty() ? "ss-" + s.name : s.slurm.job_name) << "\n"
    << "#SBATCH --array=0-" << (n ? n - 1 : 0);
  if (s.slurm.max_parallel > 0) o << "%" << s.slurm.max_parallel;
  o << "\n"
    << "#SBATCH --output=" << out << "/slurm/%A_%a.out\n";
  slurm_resources_and_setup(o, s.slurm);
  o << "exec " << shell_quote(s.binary) << " sweep " << shell_quote(s.file) << " --out " << shell_quote(out)
    << " --task \"$SLURM_ARRAY_TASK_ID\"";
  if (!s.cache.empty()) o << " --cache " << shell_quote(s.cache);
  o << "\n";
  return o.str();
}

std::string slurm_beds_script(const Sweep& s, const std::string& out_rel) {
  const std::string out = fs::absolute(out_rel).lexically_normal().string();
  std::vector<const SweepRun*> reps;
  std::set<std::string> seen;
  for (const auto& r : s.runs)
    if (!r.bed_file.empty() && !fs::exists(r.bed_file) && seen.insert(r.bed_file).second) reps.push_back(&r);
  if (reps.empty()) return "";
  std::ostringstream o;
  o << "#!/bin/bash\n"
    << "# sandslider sweep " << s.name << ": the " << reps.size() << " beds its runs need, one array task per bed\n"
    << "# (deposited, settled and cached once; a run task whose bed is missing would wait for it).\n"
    << "#   submit first:  jid=$(sbatch --parsable " << out << "/beds.slurm)\n"
    << "#   then:          sbatch --dependency=afterok:$jid " << out << "/sweep.slurm\n"
    << "#SBATCH --job-name=" << (s.slurm.job_name.empty() ? "ss-" + s.name : s.slurm.job_name) << "-beds\n"
    << "#SBATCH --array=0-" << reps.size() - 1 << "\n"
    << "#SBATCH --output=" << out << "/slurm/beds_%A_%a.out\n";
  slurm_resources_and_setup(o, s.slurm);
  o << "case \"$SLURM_ARRAY_TASK_ID\" in\n";
  for (size_t k = 0; k < reps.size(); ++k) {
    const SweepRun& r = *reps[k];
    o << "  " << k << ")  # seed " << r.seed << " -> " << r.bed_file << "\n      exec " << shell_quote(s.binary)
      << " bed " << shell_quote(s.scene) << " --out " << shell_quote(out + "/beds/" + std::to_string(k)) << " -q";
    if (!s.cache.empty()) o << " --cache " << shell_quote(s.cache);
    for (const auto& ov : r.overrides) o << " --set " << shell_quote(ov);
    o << " ;;\n";
  }
  o << "esac\n";
  return o.str();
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

// ---------------------------------------------------------------------------------------------
// Runner

namespace {

volatile sig_atomic_t g_interrupts = 0;  // SIGINT count
volatile sig_atomic_t g_terminate = 0;   // SIGTERM / SIGHUP seen

extern "C" void on_signal(int sig) {
  if (sig == SIGINT)
    g_interrupts = g_interrupts + 1;
  else
    g_terminate = sig;
}

struct SignalGuard {
  struct sigaction old_int {}, old_term {}, old_hup {};
  SignalGuard() {
    g_interrupts = 0;
    g_terminate = 0;
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    sigaction(SIGHUP, &sa, &old_hup);
  }
  ~SignalGuard() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    sigaction(SIGHUP, &old_hup, nullptr);
  }
};

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// An exclusive flock on `path` (created), or -1. blocking=false: -1 at once when held elsewhere.
int lock_file(const std::string& path, int op) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return -1;
  if (::flock(fd, op) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void unlock(int& fd) {
  if (fd >= 0) ::close(fd);  // closing drops the flock
  fd = -1;
}

struct Child {
  size_t run = 0;
  pid_t pid = -1;
  Clock::time_point start;
  int bed_lock = -1;
  bool killed = false;  // we stopped it: it is pending again, not failed
  Clock::time_point term_sent;
};

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty()) last = line;
  }
  return last;
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// A run stopped by an earlier sweep (Ctrl-C, SIGTERM) left DIR/checkpoint.state: it is continued
// (`run --resume DIR`) when the checkpoint is this run's (same scene text and overrides); one that
// is not, or cannot be read, is removed and the run starts over. Returns the checkpoint's x [mm]
// when resuming, a negative value otherwise.
double resumable_checkpoint(const Sweep& s, const SweepRun& r, const std::string& dir, std::string& why_not) {
  const std::string cp = dir + "/checkpoint.state";
  if (!fs::exists(cp)) return -1;
  try {
    const nlohmann::json h = read_state_header(cp);
    if (h.value("kind", std::string()) != "checkpoint") why_not = "not a run checkpoint";
    else if (h.value("scene_text", std::string()) != file_bytes(s.scene)) why_not = "the scene file changed since";
    else if (h.value("overrides", std::vector<std::string>()) != r.overrides) why_not = "other --set overrides";
    if (why_not.empty()) {
      double x = 0;
      const auto& sig = h.at("experiment").at("signals");
      if (sig.is_array() && !sig.empty()) x = sig.back().at(0).get<double>() * 1e3;
      return x;
    }
  } catch (const std::exception& e) {
    why_not = e.what();
  }
  std::error_code ec;
  fs::remove(cp, ec);
  return -1;
}

// Starts `sandslider run` for run r in its own process group; stdout/stderr to the run folder.
// `resumed_at_mm` gets the checkpoint's x when the run continues a stopped one (else < 0).
pid_t spawn_run(const Sweep& s, const std::string& out, const SweepRun& r, double* resumed_at_mm = nullptr,
                std::string* checkpoint_refused = nullptr) {
  const std::string dir = run_dir(out, r);
  make_out_dir(dir);
  std::remove((dir + "/error.txt").c_str());
  std::string why_not;
  const double resume_x = resumable_checkpoint(s, r, dir, why_not);
  if (resumed_at_mm) *resumed_at_mm = resume_x;
  if (checkpoint_refused) *checkpoint_refused = why_not;
  std::vector<std::string> args;
  if (resume_x >= 0) {
    args = {s.binary, "run", "--resume", dir, "-q"};
  } else {
    args = {s.binary, "run", s.scene, "--out", dir, "-q"};
    if (!s.cache.empty()) {
      args.push_back("--cache");
      args.push_back(s.cache);
    }
    for (const auto& o : r.overrides) {
      args.push_back("--set");
      args.push_back(o);
    }
  }
  std::string cmd;
  for (const auto& a : args) {
    if (!cmd.empty()) cmd += ' ';
    cmd += shell_quote(a);
  }
  write_text_atomic(dir + "/command.txt", cmd + "\n");
  nlohmann::json params = {{"id", r.id}, {"point", r.point}, {"seed", r.seed}, {"scene", s.scene},
                           {"overrides", r.overrides}};
  write_text_atomic(dir + "/params.json", params.dump(2) + "\n");

  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out_path = dir + "/stdout.txt", err_path = dir + "/stderr.txt";
  const pid_t parent = ::getpid();
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot start a run: fork: ") + std::strerror(errno));
  if (pid == 0) {
    // child: own process group (a terminal's Ctrl-C reaches the sweep only), dies with the sweep
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(128 + SIGTERM);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    const int keep = resume_x >= 0 ? O_APPEND : O_TRUNC;  // a resumed run's log follows the stopped part's
    const int fo = ::open(out_path.c_str(), O_WRONLY | O_CREAT | keep, 0644);
    const int fe = ::open(err_path.c_str(), O_WRONLY | O_CREAT | keep, 0644);
    const int fi = ::open("/dev/null", O_RDONLY);
    if (fo >= 0) ::dup2(fo, 1);
    if (fe >= 0) ::dup2(fe, 2);
    if (fi >= 0) ::dup2(fi, 0);
    ::execv(argv[0], argv.data());
    const std::string msg = "sandslider: error: cannot execute " + args[0] + ": " + std::strerror(errno) + "\n";
    if (::write(2, msg.data(), msg.size()) < 0) {
    }
    ::_exit(127);
  }
  ::setpgid(pid, pid);
  return pid;
}

// Records how a finished child ended. Returns true when it succeeded.
bool record_end(const std::string& out, const SweepRun& r, int status, bool killed_by_us) {
  const std::string dir = run_dir(out, r);
  if (killed_by_us) return false;
  const bool has_summary = fs::exists(dir + "/summary.json");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && has_summary) return true;
  std::string head, msg = last_line(dir + "/stderr.txt");
  if (WIFEXITED(status)) {
    head = "exit_code=" + std::to_string(WEXITSTATUS(status));
    if (WEXITSTATUS(status) == 0) msg = "exited 0 without writing summary.json";
  } else if (WIFSIGNALED(status)) {
    head = "signal=" + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
    if (msg.empty() || msg.find("error") == std::string::npos)
      msg = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  }
  if (has_summary) std::remove((dir + "/summary.json").c_str());  // a failed run has no result
  write_text_atomic(dir + "/error.txt", head + "\n" + msg + "\n");
  return false;
}

int exit_code_of(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status) ? WEXITSTATUS(status) : kSimulation;
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return kSimulation;
}

std::string describe(const RunRecord& rec) {
  if (rec.status == RunStatus::Ok) {
    const auto& j = rec.summary;
    std::string t = "ok";
    char buf[160];
    const double lam = num_or_nan(j, "lambda_over_l"), al = num_or_nan(j, "a_over_l");
    std::snprintf(buf, sizeof buf, " (lambda/l %s, a/l %s, %s)", std::isfinite(lam) ? fmt_double(std::round(lam * 1000) / 1000).c_str() : "-",
                  std::isfinite(al) ? fmt_double(std::round(al * 1e5) / 1e5).c_str() : "-",
                  j.value("stable", true) ? "stable" : "ripples");
    return t + buf;
  }
  if (rec.status == RunStatus::Failed)
    return "FAILED (" + (rec.exit_code < 0 ? "signal " + std::to_string(-rec.exit_code) : "exit " + std::to_string(rec.exit_code)) +
           "): " + rec.error;
  return "interrupted";
}

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

}  // namespace

int run_local(const Sweep& s, const std::string& out, const RunnerOptions& opt) {
  const int jobs = std::max(1, opt.jobs);
  SignalGuard guard;  // from here on Ctrl-C stops the sweep cleanly
  make_out_dir(out + "/runs");
  const int dir_lock = lock_file(out + "/.sweep.lock", LOCK_EX | LOCK_NB);
  if (dir_lock < 0)
    throw SweepError(out + ": another sweep (or Slurm task) is using this folder; wait for it or use another --out");
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{dir_lock};

  write_text_atomic(out + "/manifest.json", manifest_json(s).dump(1) + "\n");
  std::vector<size_t> todo;
  size_t done_before = 0, failed_before = 0;
  for (size_t i = 0; i < s.runs.size(); ++i) {
    const RunRecord rec = read_run(out, s.runs[i]);
    if (rec.status == RunStatus::Ok) {
      ++done_before;
    } else if (rec.status == RunStatus::Failed && !opt.retry) {
      ++failed_before;
    } else {
      if (rec.status == RunStatus::Failed) ++failed_before;
      todo.push_back(i);
    }
  }
  write_tables(s, out);
  auto say = [&](const std::string& line) {
    if (!opt.quiet) std::cerr << line << std::endl;
  };
  {
    std::ostringstream o;
    o << "sweep " << s.name << ": " << s.runs.size() << " runs (" << s.points.size() << " points x " << s.seeds.size()
      << " seeds): " << done_before << " done";
    if (failed_before) o << ", " << failed_before << " failed before" << (opt.retry ? " (run again)" : " (kept: --no-retry)");
    o << ", " << todo.size() << " to run, " << jobs << " at a time; outputs in " << out << "/";
    say(o.str());
  }

  {
    std::string first;
    if (const size_t bad = runs_that_do_not_load(s, first))
      say("sweep: warning: " + std::to_string(bad) + " runs do not load and will fail, e.g. " + first);
  }
  const Clock::time_point t0 = Clock::now();
  Clock::time_point last_beat = t0;
  std::vector<Child> running;
  std::vector<bool> started(s.runs.size(), false);
  size_t finished = 0, ok_now = 0, failed_now = 0;
  double ok_seconds = 0, all_seconds = 0;
  bool stop_launching = false, kill_children = false, announced_stop = false;
  int seen_interrupts = 0;
  std::vector<std::string> failures;

  auto eta = [&]() -> std::string {
    const size_t ended = ok_now + failed_now;
    if (!ended) return "?";
    const double mean = ok_now ? ok_seconds / double(ok_now) : all_seconds / double(ended);
    double work = 0;
    for (const auto& c : running) work += std::max(mean - seconds_since(c.start), 0.1 * mean);
    size_t waiting = 0;
    for (size_t i : todo)
      if (!started[i]) ++waiting;
    work += double(waiting) * mean;
    return hms(work / double(jobs));
  };

  // A run may start when its bed is cached, or when no one else is building it (flock on the
  // cache's bed-<hash>.lock, also against other sweeps and Slurm tasks).
  auto try_bed = [&](const SweepRun& r, int& lock) -> bool {
    lock = -1;
    if (r.bed_file.empty() || fs::exists(r.bed_file)) return true;
    for (const auto& c : running)
      if (s.runs[c.run].bed_file == r.bed_file) return false;
    std::error_code ec;
    fs::create_directories(fs::path(r.bed_file).parent_path(), ec);
    if (ec) return true;  // cannot lock: run anyway
    lock = lock_file(r.bed_file + ".lock", LOCK_EX | LOCK_NB);
    if (lock < 0) return false;
    if (fs::exists(r.bed_file)) unlock(lock);
    return true;
  };

  int code = kOk;
  try {
    while (true) {
      // signals
      // Ctrl-C or SIGTERM: no new runs, and the running ones are stopped with SIGTERM: each stops
      // at a step boundary and writes its checkpoint (or, while settling its bed, the partial bed),
      // which the next sweep continues. SIGKILL only for a run that has not exited 30 s later.
      if (g_interrupts > seen_interrupts || g_terminate) {
        seen_interrupts = g_interrupts;
        stop_launching = kill_children = true;
      }
      if (kill_children && !announced_stop) {
        announced_stop = true;
        say(std::string("sweep: interrupted: no new runs") +
            (running.empty() ? std::string()
                             : "; stopping the " + std::to_string(running.size()) +
                                   " running (each keeps a checkpoint; the same command continues them)"));
      }
      if (kill_children) {
        for (auto& c : running) {
          if (!c.killed) {
            c.killed = true;
            c.term_sent = Clock::now();
            ::kill(-c.pid, SIGTERM);
          } else if (seconds_since(c.term_sent) > 30) {
            ::kill(-c.pid, SIGKILL);
          }
        }
      }

      // launch
      if (!stop_launching) {
        for (size_t k = 0; k < todo.size() && static_cast<int>(running.size()) < jobs; ++k) {
          const size_t i = todo[k];
          if (started[i]) continue;
          int lock = -1;
          if (!try_bed(s.runs[i], lock)) continue;
          Child c;
          c.run = i;
          c.start = Clock::now();
          c.bed_lock = lock;
          double resumed_at = -1;
          std::string refused;
          c.pid = spawn_run(s, out, s.runs[i], &resumed_at, &refused);
          started[i] = true;
          running.push_back(c);
          if (resumed_at >= 0)
            say("sweep: " + s.runs[i].id + ": continuing the stopped run from its checkpoint at x = " +
                fmt_double(std::round(resumed_at * 100) / 100) + " mm");
          else if (!refused.empty())
            say("sweep: " + s.runs[i].id + ": its checkpoint was not used (" + refused + "); the run starts over");
        }
      }
      if (running.empty()) {
        bool left = false;
        for (size_t i : todo) left = left || !started[i];
        if (!left || stop_launching) break;
      }

      sleep_ms(100);

      // reap
      for (size_t k = 0; k < running.size();) {
        Child& c = running[k];
        if (c.bed_lock >= 0 && fs::exists(s.runs[c.run].bed_file)) unlock(c.bed_lock);
        int status = 0;
        const pid_t w = ::waitpid(c.pid, &status, WNOHANG);
        if (w == 0 || (w < 0 && errno == EINTR)) {
          ++k;
          continue;
        }
        unlock(c.bed_lock);
        const SweepRun& r = s.runs[c.run];
        const double secs = seconds_since(c.start);
        // a run that exited 130 was interrupted (by us, or by a signal sent to it): it kept its
        // checkpoint and is pending, not failed
        const bool killed = c.killed || (w > 0 && WIFEXITED(status) && WEXITSTATUS(status) == kInterrupted);
        const bool ok = w > 0 && record_end(out, r, status, killed);
        if (killed) {
          // pending again
        } else {
          ++finished;
          all_seconds += secs;
          if (ok) {
            ++ok_now;
            ok_seconds += secs;
          } else {
            ++failed_now;
          }
        }
        running.erase(running.begin() + static_cast<long>(k));
        write_tables(s, out);
        const RunRecord rec = read_run(out, r);
        if (!killed && rec.status == RunStatus::Failed) failures.push_back(r.id + ": " + describe(rec));
        std::ostringstream o;
        const std::string stopped =
            fs::exists(run_dir(out, r) + "/checkpoint.state") ? "stopped (checkpoint kept: continued next time)"
                                                              : "stopped (started over next time)";
        o << "[" << (killed ? std::string("-") : std::to_string(finished)) << "/" << todo.size() << "] " << r.id << " "
          << (killed ? stopped : describe(rec)) << " in " << hms(secs) << " | " << running.size()
          << " running | elapsed " << hms(seconds_since(t0)) << " | ETA " << (stop_launching ? std::string("-") : eta());
        say(o.str());
      }

      // heartbeat
      if (!opt.quiet && seconds_since(last_beat) >= 60 && !running.empty()) {
        last_beat = Clock::now();
        std::ostringstream o;
        o << "sweep: " << finished << "/" << todo.size() << " finished, running";
        for (const auto& c : running) o << " " << s.runs[c.run].id << " (" << hms(seconds_since(c.start)) << ")";
        o << " | elapsed " << hms(seconds_since(t0)) << " | ETA " << eta();
        say(o.str());
      }
    }
  } catch (const std::exception& e) {
    for (auto& c : running) ::kill(-c.pid, SIGTERM);
    for (auto& c : running) ::waitpid(c.pid, nullptr, 0);
    throw;
  }

  const Tally t = write_tables(s, out);
  std::ostringstream o;
  o << "sweep " << s.name << ": " << t.ok << " ok, " << t.failed << " failed, " << t.pending << " not run (elapsed "
    << hms(seconds_since(t0)) << "); " << out << "/results.csv, " << out << "/points.csv";
  say(o.str());
  if (!failures.empty()) {
    say("sweep: failed runs (their error.txt and stderr.txt are in " + out + "/runs/<id>/):");
    for (size_t k = 0; k < failures.size() && k < 20; ++k) say("  " + failures[k]);
    if (failures.size() > 20) say("  ... and " + std::to_string(failures.size() - 20) + " more (results.csv)");
  } else if (t.failed) {
    say("sweep: " + std::to_string(t.failed) + " runs failed before and were not run again (--no-retry); see results.csv");
  }
  if (stop_launching) code = kInterrupted;
  else if (t.failed) code = kSimulation;
  return code;
}

int run_task(const Sweep& s, const std::string& out, size_t task, const RunnerOptions& opt) {
  if (task >= s.runs.size())
    throw SweepError("--task " + std::to_string(task) + ": the sweep has runs 0 to " +
                     std::to_string(s.runs.size() ? s.runs.size() - 1 : 0));
  const SweepRun& r = s.runs[task];
  auto say = [&](const std::string& line) {
    if (!opt.quiet) std::cerr << line << std::endl;
  };
  make_out_dir(out + "/runs");
  const int dir_lock = lock_file(out + "/.sweep.lock", LOCK_SH | LOCK_NB);
  if (dir_lock < 0) throw SweepError(out + ": a local sweep is using this folder");
  struct Closer {
    int fd;
    ~Closer() {
      if (fd >= 0) ::close(fd);
    }
  } closer{dir_lock};
  make_out_dir(run_dir(out, r));
  Closer run_lock{lock_file(run_dir(out, r) + "/.lock", LOCK_EX | LOCK_NB)};
  if (run_lock.fd < 0) throw SweepError("task " + std::to_string(task) + " (" + r.id + ") is already running");

  const RunRecord before = read_run(out, r);
  if (before.status == RunStatus::Ok) {
    say("sweep " + s.name + ": task " + std::to_string(task) + " (" + r.id + ") is already done");
    return kOk;
  }
  if (before.status == RunStatus::Failed && !opt.retry) {
    say("sweep " + s.name + ": task " + std::to_string(task) + " (" + r.id + ") failed before (--no-retry): " +
        before.error);
    return before.exit_code > 0 ? before.exit_code : kSimulation;
  }
  SignalGuard guard;
  // one task builds a bed at a time; the others wait until it is in the cache
  int bed_lock = -1;
  if (!r.bed_file.empty() && !fs::exists(r.bed_file)) {
    std::error_code ec;
    fs::create_directories(fs::path(r.bed_file).parent_path(), ec);
    bool told = false;
    while (!ec && !fs::exists(r.bed_file)) {
      bed_lock = lock_file(r.bed_file + ".lock", LOCK_EX | LOCK_NB);
      if (bed_lock >= 0) break;
      if (!told) say("sweep: waiting for another task to build the bed " + r.bed_file);
      told = true;
      if (g_interrupts || g_terminate) return kInterrupted;
      sleep_ms(1000);
    }
    if (bed_lock >= 0 && fs::exists(r.bed_file)) unlock(bed_lock);
  }
  say("sweep " + s.name + ": task " + std::to_string(task) + ": run " + r.id + " (point " + std::to_string(r.point) +
      ", seed " + std::to_string(r.seed) + ") -> " + run_dir(out, r));
  const Clock::time_point t0 = Clock::now();
  const pid_t pid = spawn_run(s, out, r);
  bool killed = false;
  int status = 0;
  while (true) {
    if (bed_lock >= 0 && fs::exists(r.bed_file)) unlock(bed_lock);
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) break;
    if ((g_interrupts || g_terminate) && !killed) {
      killed = true;
      ::kill(-pid, SIGTERM);
    }
    sleep_ms(200);
  }
  unlock(bed_lock);
  if (WIFEXITED(status) && WEXITSTATUS(status) == kInterrupted) killed = true;  // it kept its checkpoint
  const bool ok = record_end(out, r, status, killed);
  const RunRecord rec = read_run(out, r);
  say("sweep " + s.name + ": task " + std::to_string(task) + " (" + r.id + ") " +
      (killed ? std::string("stopped") : describe(rec)) + " in " + hms(seconds_since(t0)));
  if (killed) return kInterrupted;
  return ok ? kOk : exit_code_of(status);
}

}  // namespace ss::app
