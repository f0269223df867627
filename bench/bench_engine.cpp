#include "bench/bench_engine.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include "bench/lammps_io.h"
#include "physics/engine/world.h"

#ifndef SANDSLIDER_SOURCE_DIR
#define SANDSLIDER_SOURCE_DIR "."
#endif

namespace ss::bench {

namespace fs = std::filesystem;

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double cpu_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

double nan() { return std::numeric_limits<double>::quiet_NaN(); }

// A JSON number, or null for nan/inf (JSON has no nan).
nlohmann::json jnum(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::unique_ptr<World> make_world(const Scene& s, const GrainState& g0, double dt, int threads = 1) {
  auto w = std::make_unique<World>(s);
  w->walls = false;  // replaced by fixed grains, as in the LAMMPS input (add_wall_grains)
  w->grains = g0;
  w->set_dt(dt);
  w->set_threads(threads);
  w->init();  // fresh list: no tangential history (touching = 0 everywhere), forces at dt = 0
  return w;
}

// Mobile grains that touch nothing (pairs of the neighbour list with an overlap).
size_t count_without_contact(const World& w) {
  const GrainState& g = w.grains;
  std::vector<uint8_t> touched(g.size(), 0);
  const auto& nl = w.neighbors;
  for (uint32_t i : nl.rows)
    for (uint32_t k = nl.start[i]; k < nl.start[i + 1]; ++k) {
      const uint32_t j = nl.j[k];
      const double dx = g.x[i] - g.x[j], dy = g.y[i] - g.y[j], rs = g.r[i] + g.r[j];
      if (dx * dx + dy * dy < rs * rs) touched[i] = touched[j] = 1;
    }
  size_t n = 0;
  for (size_t i = 0; i < g.size(); ++i)
    if (!g.fixed[i] && !touched[i]) ++n;
  return n;
}

std::string tail_error(const std::string& log_path) {
  std::ifstream f(log_path);
  std::string line, last, err;
  while (std::getline(f, line)) {
    if (line.find("ERROR") != std::string::npos) err = line;
    if (!line.empty()) last = line;
  }
  return !err.empty() ? err : last;
}

struct Deviation {
  double dr = 0, dv = 0, dw = 0;  // max |dr| / d, max |dv| (d / t0), max |dw| (1 / t0) over mobile grains
  int64_t id = 0;                 // atom id of the largest |dr|
};

Deviation compare_to_dump(const GrainState& g, const LjUnits& u, const LammpsDump& dl, uint64_t steps,
                          const std::string& origin) {
  if (dl.timestep != steps)
    throw std::runtime_error(origin + ": timestep " + std::to_string(dl.timestep) + ", expected " +
                             std::to_string(steps));
  if (dl.atoms.size() != g.size())
    throw std::runtime_error(origin + ": " + std::to_string(dl.atoms.size()) + " atoms, we have " +
                             std::to_string(g.size()) + " (atoms lost by LAMMPS?)");
  Deviation dev;
  const double d = u.length_m, uv = u.velocity_m_s();
  for (const DumpAtom& a : dl.atoms) {
    if (a.id < 1 || static_cast<size_t>(a.id) > g.size())
      throw std::runtime_error(origin + ": unknown atom id " + std::to_string(a.id));
    const size_t i = static_cast<size_t>(a.id - 1);
    if (g.fixed[i]) continue;
    const double e = std::hypot(g.x[i] / d - a.x, g.y[i] / d - a.y);
    if (e > dev.dr || dev.id == 0) {
      dev.dr = e;
      dev.id = a.id;
    }
    dev.dv = std::max(dev.dv, std::hypot(g.vx[i] / uv - a.vx, g.vy[i] / uv - a.vy));
    dev.dw = std::max(dev.dw, std::fabs(g.w[i] * u.time_s - a.omegaz));
  }
  return dev;
}

// max |dr| over the mobile atoms (type 1) of two dumps of the same atoms.
double max_dump_deviation(const LammpsDump& a, const LammpsDump& b, const std::string& origin) {
  if (a.atoms.size() != b.atoms.size())
    throw std::runtime_error(origin + ": " + std::to_string(a.atoms.size()) + " atoms, expected " +
                             std::to_string(b.atoms.size()));
  std::vector<const DumpAtom*> by_id(b.atoms.size(), nullptr);
  for (const DumpAtom& x : b.atoms)
    if (x.id >= 1 && static_cast<size_t>(x.id) <= by_id.size()) by_id[static_cast<size_t>(x.id - 1)] = &x;
  double dev = 0;
  for (const DumpAtom& x : a.atoms) {
    if (x.type != 1) continue;
    const DumpAtom* y =
        x.id >= 1 && static_cast<size_t>(x.id) <= by_id.size() ? by_id[static_cast<size_t>(x.id - 1)] : nullptr;
    if (!y) throw std::runtime_error(origin + ": atom id " + std::to_string(x.id) + " missing from the other dump");
    dev = std::max(dev, std::hypot(x.x - y->x, x.y - y->y));
  }
  return dev;
}

// The benchmark scene in LAMMPS's lj units (d = 1 m, m_d = 1 kg, k_N = 1 N/m, so t0 = 1 s).
Scene lj_scene(const Scene& s, double gn_lj) {
  Scene l = s;
  const double d = s.grains.diameter_m;
  l.grains.diameter_m = 1.0;
  l.grains.density_kg_m3 = 4.0 / M_PI;  // areal density * pi d^2 / 4 = 1
  l.bed.length_m = s.bed.length_m / d;
  l.bed.thickness_m = s.bed.thickness_m / d;
  l.contact.kn_N_per_m = 1.0;
  l.contact.gamma_n_per_s = gn_lj;
  return l;
}

// Grains exactly as LAMMPS reads the data file: radius = diameter / 2, mass = density * 4/3 pi r^3
// (AtomVecSphere::data_atom_post), disk inertia m r^2 / 2 (fix nve/sphere disc).
GrainState grains_from_data(const LammpsData& data) {
  GrainState g;
  g.reserve(data.rows.size());
  std::vector<const DataAtom*> by_id(data.rows.size(), nullptr);
  for (const DataAtom& a : data.rows) {
    if (a.id < 1 || static_cast<size_t>(a.id) > by_id.size())
      throw std::runtime_error("data file: atom id " + std::to_string(a.id) + " out of range");
    by_id[static_cast<size_t>(a.id - 1)] = &a;
  }
  for (const DataAtom* a : by_id) {
    if (!a) throw std::runtime_error("data file: atom ids are not 1..N");
    const double r = 0.5 * a->diameter;
    const uint32_t i = g.add(a->x, a->y, r, 1.0, a->type == 2);
    const double m = a->density * (4.0 * M_PI / 3.0 * r * r * r);
    g.m[i] = m;
    if (!g.fixed[i]) {
      g.inv_m[i] = 1.0 / m;
      g.inv_I[i] = 2.0 / (m * r * r);
    }
  }
  return g;
}
}  // namespace

// --- LAMMPS --------------------------------------------------------------------------------

// Runs `lmp -in INPUT -screen none -nocite -log LOG -var k v ...` in `dir`, one thread, with its
// stdout and stderr in dir/lmp.out.
LammpsResult run_lammps(const std::string& lmp, const std::string& input, const std::string& dir,
                        const std::vector<std::pair<std::string, std::string>>& vars, const std::string& log_path) {
  LammpsResult res;
  std::vector<std::string> args = {lmp, "-in", input, "-screen", "none", "-nocite", "-log", log_path};
  for (const auto& [k, v] : vars) {
    args.push_back("-var");
    args.push_back(k);
    args.push_back(v);
  }
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out_path = dir + "/lmp.out";
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    res.error = std::string("fork failed: ") + std::strerror(errno);
    return res;
  }
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    const int fd = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::close(fd);
    }
    ::setenv("OMP_NUM_THREADS", "1", 1);
    ::execvp(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      res.error = std::string("waitpid failed: ") + std::strerror(errno);
      return res;
    }
  }
  std::ifstream lf(log_path);
  if (lf) res.loops = parse_loop_times(lf);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ostringstream os;
    if (WIFEXITED(status))
      os << "LAMMPS exited with status " << WEXITSTATUS(status);
    else
      os << "LAMMPS was killed by signal " << WTERMSIG(status);
    const std::string e = tail_error(log_path);
    if (!e.empty()) os << " (" << log_path << ": " << e << ")";
    os << "; its output is in " << out_path;
    res.error = os.str();
    return res;
  }
  res.ok = true;
  return res;
}

// --- scene, walls --------------------------------------------------------------------------

Scene bench_scene(size_t grains, double thickness_mm, double gn_lj) {
  Scene probe;  // defaults: d, polydispersity
  const double d = probe.grains.diameter_m, p = probe.grains.polydispersity;
  // deposit_bed puts ceil(0.82 L h0 / mean_area) loose grains in a bed of length L
  const double mean_area = 0.25 * M_PI * d * d * (1.0 + p * p / 3.0);
  const double h0 = thickness_mm * 1e-3;
  const double L = static_cast<double>(grains) * mean_area / (0.82 * h0) * (1.0 - 1e-9);
  Scene s = parse_scene("", "sandslider bench engine",
                        {"bed.length_mm=" + exact(L * 1e3), "bed.thickness_mm=" + exact(thickness_mm)});
  s.name = "bench_engine_" + std::to_string(grains);
  // the LAMMPS input's contact law: pair_style gran/hooke/history 1.0 NULL gn NULL mu 1
  s.contact.law = "cundall_strack";
  s.contact.kt_over_kn = 2.0 / 7.0;          // LAMMPS kt = NULL: 2/7 kn
  s.contact.tangential_damping_ratio = 0.5;  // LAMMPS gamma_t = NULL: gamma_n / 2
  s.contact.friction = 0.8;
  s.contact.gamma_n_per_s = gn_lj / LjUnits::of(s).time_s;
  return s;
}

size_t add_wall_grains(GrainState& g, const Scene& s) {
  const double d = s.grains.diameter_m, L = s.bed.length_m;
  const double areal = s.grains.density_kg_m3 * d;
  const size_t n0 = g.size();
  double ytop = 0.0;
  std::vector<uint32_t> near[2];
  for (uint32_t i = 0; i < n0; ++i) {
    if (g.fixed[i]) continue;
    ytop = std::max(ytop, g.y[i] + g.r[i]);
    if (g.x[i] < 3.0 * d) near[0].push_back(i);
    if (g.x[i] > L - 3.0 * d) near[1].push_back(i);
  }
  for (int side = 0; side < 2; ++side) {
    const double sign = side == 0 ? -1.0 : 1.0;  // outward
    const double xw = side == 0 ? 0.0 : L;
    // 1. one disk behind each grain touching the plane (World::wall_forces: |x - xw| < r): centre
    //    at xw + sign * r_i on the grain's height, so that the overlap r_i - |x_i - xw| and the
    //    normal are those of the plane.
    for (uint32_t i : near[side]) {
      if (std::fabs(g.x[i] - xw) >= g.r[i]) continue;
      g.add(xw + sign * g.r[i], g.y[i], g.r[i], areal, true);
    }
    // 2. a closed column of filler disks (radius d/2, every d/4 from the floor to above the
    //    surface), each pushed out just far enough to touch no grain at the start.
    const double rf = 0.5 * d, eps = 1e-3 * d;
    for (double y = 0.0; y <= ytop + d; y += 0.25 * d) {
      double out = rf;  // distance of the centre beyond the plane
      for (uint32_t i : near[side]) {
        const double reach = g.r[i] + rf + eps, dy = g.y[i] - y;
        if (std::fabs(dy) >= reach) continue;
        const double inside = sign * (xw - g.x[i]);  // the grain's distance from the plane, inwards
        out = std::max(out, std::sqrt(reach * reach - dy * dy) - inside);
      }
      g.add(xw + sign * out, y, rf, areal, true);
    }
  }
  return g.size() - n0;
}

void zero_motion(GrainState& g) {
  std::fill(g.vx.begin(), g.vx.end(), 0.0);
  std::fill(g.vy.begin(), g.vy.end(), 0.0);
  std::fill(g.w.begin(), g.w.end(), 0.0);
  std::fill(g.fx.begin(), g.fx.end(), 0.0);
  std::fill(g.fy.begin(), g.fy.end(), 0.0);
  std::fill(g.tq.begin(), g.tq.end(), 0.0);
  g.time_s = 0.0;
  g.step = 0;
}

std::string default_lammps_input() {
  return (fs::path(SANDSLIDER_SOURCE_DIR) / "bench" / "lammps" / "in.bench")
      .lexically_normal()
      .string();
}

std::string find_executable(const std::string& name) {
  if (name.empty()) return "";
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::istringstream is(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(is, dir, ':')) {
    if (dir.empty()) dir = ".";
    const std::string p = dir + "/" + name;
    struct stat st {};
    if (::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

nlohmann::json machine_info() {
  std::string model;
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) {
      const auto c = line.find(':');
      if (c != std::string::npos) model = line.substr(c + 1);
      while (!model.empty() && model[0] == ' ') model.erase(0, 1);
      break;
    }
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return {{"nproc", n}, {"cpu_model", model}, {"hardware_concurrency", std::thread::hardware_concurrency()}};
}

nlohmann::json EngineBenchCase::to_json() const {
  return {{"grains_requested", grains_requested},
          {"mobile_grains", mobile},
          {"floor_grains", floor},
          {"wall_grains", wall_grains},
          {"contacts", contacts},
          {"neighbor_list_pairs", list_pairs},
          {"mobile_grains_without_contact", mobile_without_contact},
          {"bed_length_mm", bed_length_mm},
          {"thickness_mm", thickness_mm},
          {"packing_fraction", packing_fraction},
          {"bed_from_cache", bed_from_cache},
          {"bed_file", bed_file},
          {"dt_s", dt_s},
          {"t0_s", t0_s},
          {"gamma_n_per_s", gamma_n_per_s},
          {"gravity_lj", gravity_lj},
          {"steps", steps},
          {"warmup_steps", warmup},
          {"reps", reps},
          {"ours_seconds", ours_seconds},
          {"ours_best_seconds", ours_best_s},
          {"grain_steps_per_second", ours_gsps},
          {"lammps_ran", lammps_ran},
          {"lammps_note", lammps_note},
          {"lammps_seconds", lammps_seconds},
          {"lammps_best_seconds", jnum(lammps_best_s)},
          {"lammps_grain_steps_per_second", jnum(lammps_gsps)},
          {"ratio", jnum(ratio)},
          {"threads", threads},
          {"ours_1thread_seconds", ours_1thread_seconds},
          {"grain_steps_per_second_1thread", jnum(ours_1thread_gsps)},
          {"thread_speedup", jnum(thread_speedup)},
          {"ours_cpu_seconds", ours_cpu_seconds},
          {"lammps_cpu_seconds", lammps_cpu_seconds},
          {"grain_steps_per_cpu_second", jnum(ours_cpu_gsps)},
          {"lammps_grain_steps_per_cpu_second", jnum(lammps_cpu_gsps)},
          {"cpu_ratio", jnum(cpu_ratio)},
          {"trajectory_steps", trajectory_steps},
          {"trajectory_checked", trajectory_checked},
          {"max_position_deviation_d", jnum(max_dev_d)},
          {"max_position_deviation_atom_id", max_dev_id},
          {"max_position_deviation_lj_units_run_d", jnum(max_dev_lj_units_d)},
          {"lammps_vs_lammps_1ulp_deviation_d", jnum(lammps_1ulp_d)},
          {"max_velocity_deviation_lj", jnum(max_dev_v)},
          {"max_angular_velocity_deviation_lj", jnum(max_dev_w)},
          {"max_displacement_d", max_disp_d},
          {"max_speed_lj", max_speed_lj},
          {"lammps_data_file", data_file},
          {"lammps_log", lammps_log},
          {"lammps_dump", lammps_dump},
          {"ours_dump", ours_dump}};
}

// --- the run -------------------------------------------------------------------------------

std::vector<EngineBenchCase> run_engine_bench(const EngineBenchOptions& opt, const LogFn& log,
                                              const ProgressFn& progress) {
  if (opt.reps < 1) throw std::runtime_error("bench engine: --reps must be at least 1");
  if (opt.steps < 1) throw std::runtime_error("bench engine: --steps must be at least 1");
  if (opt.threads < 1) throw std::runtime_error("bench engine: --threads must be at least 1");
  std::vector<size_t> sizes = opt.grains;
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());

  std::string lmp, input;
  std::string no_lammps_note;
  if (opt.lammps) {
    lmp = find_executable(opt.lmp);
    input = opt.lammps_input.empty() ? default_lammps_input() : opt.lammps_input;
    if (lmp.empty())
      no_lammps_note = "LAMMPS not found (\"" + opt.lmp + "\" is not an executable on PATH; Debian package lammps)";
    else if (!fs::exists(input))
      no_lammps_note = "LAMMPS input " + input + " not found";
    else
      input = fs::absolute(input).lexically_normal().string();
    if (!no_lammps_note.empty()) log(no_lammps_note + ": our figures only");
  } else {
    no_lammps_note = "LAMMPS not run (--no-lammps)";
  }
  const bool use_lammps = opt.lammps && no_lammps_note.empty();

  std::vector<EngineBenchCase> cases;
  for (const size_t N : sizes) {
    EngineBenchCase c;
    c.grains_requested = N;
    const std::string tag = "N=" + std::to_string(N);
    const Scene s = bench_scene(N, opt.thickness_mm, opt.gn_lj);
    const LjUnits u = LjUnits::of(s);
    const double d = u.length_m;

    // 1. the settled bed
    GrainState g0;
    {
      World bw(s);
      log(tag + ": bed " + fmt("%.1f", s.bed.length_m * 1e3) + " mm x " + fmt("%.1f", s.bed.thickness_m * 1e3) +
          " mm (cache " + (opt.cache_dir.empty() ? default_cache_dir(s) : opt.cache_dir) + ")");
      BedOptions bo;
      bo.cache_dir = opt.cache_dir;
      bo.rebuild = opt.rebuild_bed;
      const BedInfo info = prepare_bed(bw, bo, progress);
      c.bed_from_cache = info.from_cache;
      c.bed_file = info.file;
      c.bed_length_mm = info.length_m * 1e3;
      c.thickness_mm = info.thickness_m * 1e3;
      c.packing_fraction = info.packing_fraction;
      log(tag + ": " + (info.from_cache ? "loaded the cached bed " : "settled and cached the bed ") + info.file);
      g0 = bw.grains;
    }
    for (size_t i = 0; i < g0.size(); ++i) (g0.fixed[i] ? c.floor : c.mobile)++;
    c.wall_grains = add_wall_grains(g0, s);
    zero_motion(g0);

    c.t0_s = u.time_s;
    c.dt_s = opt.dt_lj * u.time_s;
    c.gamma_n_per_s = s.contact.gamma_n_per_s;
    c.steps = opt.steps;
    c.warmup = opt.warmup;
    c.reps = opt.reps;
    c.trajectory_steps = opt.trajectory_steps;

    const std::string dir = (fs::path(opt.out_dir) / "lammps" / ("N" + std::to_string(N))).string();
    fs::create_directories(dir);
    const std::string adir = fs::absolute(dir).lexically_normal().string();
    c.data_file = adir + "/bed.data";
    DataFileOptions dopt;
    dopt.title = s.name + " (" + std::to_string(c.mobile) + " mobile grains)";
    write_lammps_data_file(c.data_file, g0, u, dopt);

    double gravity_si = 0.0;
    {
      auto w = make_world(s, g0, c.dt_s);
      gravity_si = w->gravity();
      c.contacts = w->last_stats.contacts;
      c.list_pairs = w->neighbors.j.size();
      c.mobile_without_contact = count_without_contact(*w);
    }
    c.gravity_lj = opt.lammps_g > 0 ? opt.lammps_g : gravity_si / u.acceleration_m_s2();
    log(tag + ": " + std::to_string(c.mobile) + " mobile grains, " + std::to_string(c.floor) + " floor + " +
        std::to_string(c.wall_grains) + " wall grains (fixed), " + std::to_string(c.contacts) + " contacts (" +
        std::to_string(c.list_pairs) + " list pairs), " + std::to_string(c.mobile_without_contact) +
        " mobile grains without contact; dt = " + fmt("%.6g", c.dt_s) + " s = " + exact(opt.dt_lj) + " t0");

    const auto lammps_vars = [&](uint64_t warm, uint64_t steps, int reps, const std::string& dump) {
      return std::vector<std::pair<std::string, std::string>>{{"data", c.data_file},
                                                              {"warm", std::to_string(warm)},
                                                              {"steps", std::to_string(steps)},
                                                              {"reps", std::to_string(reps)},
                                                              {"mu", exact(s.contact.friction)},
                                                              {"g", exact(c.gravity_lj)},
                                                              {"dt", exact(opt.dt_lj)},
                                                              {"gn", exact(opt.gn_lj)},
                                                              {"dump", dump},
                                                              {"thermo", "0"}};
    };
    std::string lammps_error;

    // 2. trajectory check
    c.max_dev_d = c.max_dev_v = c.max_dev_w = c.max_dev_lj_units_d = c.lammps_1ulp_d = nan();
    if (opt.trajectory_steps > 0) {
      auto w = make_world(s, g0, c.dt_s, opt.threads);
      w->run(opt.trajectory_steps);
      const GrainState& g = w->grains;
      for (size_t i = 0; i < g.size(); ++i) {
        if (g.fixed[i]) continue;
        c.max_disp_d = std::max(c.max_disp_d, std::hypot(g.x[i] - g0.x[i], g.y[i] - g0.y[i]) / d);
        c.max_speed_lj = std::max(c.max_speed_lj, std::hypot(g.vx[i], g.vy[i]) / u.velocity_m_s());
      }
      c.ours_dump = adir + "/ours_trajectory.dump";
      {
        std::ofstream f(c.ours_dump);
        write_lammps_dump(f, dump_of(g, u, opt.trajectory_steps));
      }
      if (use_lammps) {
        log(tag + ": trajectory check, " + std::to_string(opt.trajectory_steps) + " steps in LAMMPS");
        c.lammps_dump = adir + "/lammps_trajectory.dump";
        const std::string tlog = adir + "/log.trajectory.lammps";
        std::remove(c.lammps_dump.c_str());
        const LammpsResult r =
            run_lammps(lmp, input, adir, lammps_vars(0, opt.trajectory_steps, 1, c.lammps_dump), tlog);
        if (!r.ok) {
          lammps_error = r.error;
        } else {
          const LammpsDump dl = read_lammps_dump_file(c.lammps_dump);
          const Deviation dev = compare_to_dump(g, u, dl, opt.trajectory_steps, c.lammps_dump);
          c.trajectory_checked = true;
          c.max_dev_d = dev.dr;
          c.max_dev_id = dev.id;
          c.max_dev_v = dev.dv;
          c.max_dev_w = dev.dw;
          log(tag + ": after " + std::to_string(opt.trajectory_steps) + " steps max |dr|/d = " + fmt("%.3g", dev.dr) +
              " (atom " + std::to_string(dev.id) + "), max |dv| = " + fmt("%.3g", dev.dv) +
              " d/t0; grains moved up to " + fmt("%.3g", c.max_disp_d) + " d, fastest " + fmt("%.3g", c.max_speed_lj) +
              " d/t0");
          // The same engine run in LAMMPS's own units from the data file's numbers (bitwise the
          // same initial state as LAMMPS): what is left is the order of the arithmetic.
          std::ifstream df(c.data_file);
          const LammpsData data = read_lammps_data(df, c.data_file);
          Scene slj = lj_scene(s, opt.gn_lj);
          auto wl = std::make_unique<World>(slj);
          wl->walls = false;
          wl->grains = grains_from_data(data);
          wl->set_dt(opt.dt_lj);
          wl->set_gravity(c.gravity_lj);
          wl->init();
          wl->run(opt.trajectory_steps);
          const Deviation dlj = compare_to_dump(wl->grains, LjUnits{}, dl, opt.trajectory_steps, c.lammps_dump);
          c.max_dev_lj_units_d = dlj.dr;
          log(tag + ": our engine run in lj units from the data file: max |dr|/d = " + fmt("%.3g", dlj.dr) + " (atom " +
              std::to_string(dlj.id) + ")");
          // Round-off floor of this bed: LAMMPS against itself with every mobile x moved by one ulp
          // (the size of the SI <-> lj conversion's rounding).
          if (opt.sensitivity) {
            DataFileOptions nudged = dopt;
            nudged.nudge_mobile_x_ulps = 1;
            const std::string ndata = adir + "/bed_1ulp.data", ndump = adir + "/lammps_trajectory_1ulp.dump";
            write_lammps_data_file(ndata, g0, u, nudged);
            std::remove(ndump.c_str());
            auto vars = lammps_vars(0, opt.trajectory_steps, 1, ndump);
            vars[0].second = ndata;
            const LammpsResult rn = run_lammps(lmp, input, adir, vars, adir + "/log.trajectory_1ulp.lammps");
            if (rn.ok) {
              const LammpsDump dn = read_lammps_dump_file(ndump);
              c.lammps_1ulp_d = max_dump_deviation(dn, dl, ndump);
              log(tag + ": LAMMPS against itself with every mobile x moved by 1 ulp: max |dr|/d = " +
                  fmt("%.3g", c.lammps_1ulp_d));
            } else {
              log(tag + ": the 1-ulp sensitivity run failed: " + rn.error);
            }
          }
        }
      }
    }

    // 3. timing, interleaved so that both codes see the same load on a shared machine: each rep
    //    is, in both codes, the same segment (warm-up W steps from the zeroed bed, then S timed
    //    steps); ours in a fresh world, LAMMPS in a fresh process (its warm-up "Loop time" dropped).
    c.lammps_best_s = c.lammps_gsps = c.ratio = c.lammps_cpu_gsps = c.cpu_ratio = nan();
    bool time_lammps = use_lammps && lammps_error.empty();
    const double gs = double(c.mobile) * double(opt.steps);
    c.threads = opt.threads;
    for (int rep = 0; rep < opt.reps; ++rep) {
      const std::string rtag = std::to_string(rep + 1) + "/" + std::to_string(opt.reps);
      if (opt.threads > 1) {
        auto w = make_world(s, g0, c.dt_s, 1);
        w->run(opt.warmup);
        const double t0 = now_s();
        w->run(opt.steps);
        const double t = now_s() - t0;
        c.ours_1thread_seconds.push_back(t);
        log(tag + ": ours   rep " + rtag + ", 1 thread: " + fmt("%.3f", t) + " s, " + fmt("%.3g", gs / t) +
            " grain-steps/s");
      }
      {
        auto w = make_world(s, g0, c.dt_s, opt.threads);
        w->run(opt.warmup);
        const double t0 = now_s(), c0 = cpu_s();
        w->run(opt.steps);
        const double t = now_s() - t0, ct = cpu_s() - c0;
        c.ours_seconds.push_back(t);
        c.ours_cpu_seconds.push_back(ct);
        log(tag + ": ours   rep " + rtag + (opt.threads > 1 ? ", " + std::to_string(opt.threads) + " threads" : "") +
            ": " + fmt("%.3f", t) + " s (" + fmt("%.0f", 100.0 * ct / t) + "% CPU), " + fmt("%.3g", gs / t) +
            " grain-steps/s");
      }
      if (!time_lammps) continue;
      c.lammps_log = adir + "/log.timing" + std::to_string(rep + 1) + ".lammps";
      const LammpsResult r = run_lammps(
          lmp, input, adir, lammps_vars(opt.warmup, opt.steps, 1, adir + "/lammps_final.dump"), c.lammps_log);
      if (!r.ok) {
        lammps_error = r.error;
      } else if (r.loops.size() != 2 || r.loops[1].steps != opt.steps || r.loops[1].procs != 1) {
        lammps_error = c.lammps_log + ": expected the \"Loop time\" of the warm-up and of one run of " +
                       std::to_string(opt.steps) + " steps on 1 procs";
      } else {
        const LoopTime& lt = r.loops[1];
        c.lammps_seconds.push_back(lt.seconds);
        if (lt.cpu_percent > 0) c.lammps_cpu_seconds.push_back(lt.seconds * lt.cpu_percent / 100.0);
        log(tag + ": LAMMPS rep " + rtag + ": " + fmt("%.3f", lt.seconds) + " s (" + fmt("%.0f", lt.cpu_percent) +
            "% CPU), " + fmt("%.3g", gs / lt.seconds) + " grain-steps/s");
      }
      if (!lammps_error.empty()) time_lammps = false;
    }
    c.ours_best_s = *std::min_element(c.ours_seconds.begin(), c.ours_seconds.end());
    c.ours_gsps = gs / c.ours_best_s;
    c.ours_1thread_gsps = c.thread_speedup = nan();
    if (!c.ours_1thread_seconds.empty()) {
      c.ours_1thread_gsps = gs / *std::min_element(c.ours_1thread_seconds.begin(), c.ours_1thread_seconds.end());
      c.thread_speedup = c.ours_gsps / c.ours_1thread_gsps;
    }
    c.ours_cpu_gsps = gs / *std::min_element(c.ours_cpu_seconds.begin(), c.ours_cpu_seconds.end());
    if (use_lammps && lammps_error.empty() && c.lammps_seconds.size() == static_cast<size_t>(opt.reps)) {
      c.lammps_ran = true;
      c.lammps_best_s = *std::min_element(c.lammps_seconds.begin(), c.lammps_seconds.end());
      c.lammps_gsps = gs / c.lammps_best_s;
      c.ratio = c.ours_gsps / c.lammps_gsps;
      if (c.lammps_cpu_seconds.size() == c.lammps_seconds.size()) {
        c.lammps_cpu_gsps = gs / *std::min_element(c.lammps_cpu_seconds.begin(), c.lammps_cpu_seconds.end());
        c.cpu_ratio = c.ours_cpu_gsps / c.lammps_cpu_gsps;
      }
    }
    if (!use_lammps) c.lammps_note = no_lammps_note;
    if (!lammps_error.empty()) {
      c.lammps_note = lammps_error;
      log(tag + ": " + lammps_error);
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

}  // namespace ss::bench
