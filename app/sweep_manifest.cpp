// manifest.json: the expanded sweep as `collect` and the Slurm tasks read it back.
#include "app/sweep.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "app/sweep_detail.h"
#include "physics/experiment/experiment.h"

namespace fs = std::filesystem;

namespace ss::app {

using namespace sweep_detail;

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

}  // namespace ss::app
