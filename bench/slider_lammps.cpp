#include "bench/slider_lammps.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "bench/lammps_io.h"
#include "physics/laws/contact_law.h"
#include "physics/experiment/experiment.h"
#include "physics/tools/slider.h"
#include "physics/engine/world.h"

namespace ss::bench {

namespace fs = std::filesystem;

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

nlohmann::json jnum(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The atoms of the slider in the data file (ids after the grains'), and the ones the input names.
struct SliderAtoms {
  int64_t first = 0;                 // id of disk 0
  int64_t rear = 0, front = 0;       // bottom plate's end disks (the pose: middle and pitch)
  int64_t com = 0, push = 0, kick = 0;  // point atoms: the mass, the push point, the spatula tip
  size_t count = 0;
  double eps_lj = 0;                 // mass of every atom but the mass atom [m_d]
  double equal_disks_inertia = 0;    // [kg m^2]: what fix rigid computes from K disks of m/K (info)
};

void check_supported(const Scene& s) {
  auto no = [&](const std::string& what) {
    throw std::runtime_error("bench slider-lammps: " + what + " has no LAMMPS counterpart in this comparison");
  };
  if (s.contact.law != "cundall_strack") no("contact.law = " + s.contact.law);
  if (s.contact.rolling_friction > 0) no("contact.rolling_friction > 0");
  if (s.contact.dashpot_velocity != DashpotVelocity::HalfStep) no("contact.dashpot_velocity = predicted");
  if (s.slider.mode != SliderMode::Free) no("slider.mode other than free");
  if (!(s.drive.speed_m_s > 0)) no("drive.speed_mm_s = 0");
}

SliderRow sample(const World& w, const Slider& sl, uint64_t k, size_t n_grains, double x_start, double y0, double vth) {
  SliderRow r;
  r.step = k;
  r.t_s = double(k) * w.dt();
  r.x_m = sl.x - x_start;
  r.y_minus_y0_m = sl.y - y0;
  r.theta_rad = sl.theta;
  r.pull_N = sl.pull_force_N;
  r.spatula = sl.touching_front > 0 ? 1 : 0;
  const GrainState& g = w.grains;
  const double v2 = vth * vth;
  int n = 0;
  for (size_t i = 0; i < n_grains; ++i)
    if (!g.fixed[i] && g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i] > v2) ++n;
  r.heap = n;
  return r;
}

// The data file of the grains (as write_lammps_data) and the slider's atoms; the rigid-body file.
SliderAtoms write_slider_data(const std::string& data_path, const std::string& body_path, const GrainState& g,
                              const Slider& sl, const LjUnits& u) {
  SliderAtoms a;
  const double d = u.length_m, uv = u.velocity_m_s();
  const auto& disks = sl.disks();
  const size_t K = disks.size();
  const double c = std::cos(sl.theta), s = std::sin(sl.theta);
  // centre of mass (world, lj)
  const double cx = (sl.x + c * sl.com_bx()) / d, cy = (sl.y + s * sl.com_bx()) / d;
  const double M = sl.mass() / u.mass_kg;
  const double vx = sl.vx / uv, vy = sl.vy / uv, om = sl.omega * u.time_s;
  struct Row {
    int type;
    double diam, mass, x, y;
  };
  std::vector<Row> rows;
  size_t nb = 0;
  for (const auto& dk : disks) nb += dk.part == SliderDisk::Bottom;
  a.eps_lj = 1e-9 * M;
  double sx = 0, sy = 0, sm = 0;
  for (size_t k = 0; k < K; ++k) {
    double wx, wy;
    sl.disk_position(k, wx, wy);
    rows.push_back({disks[k].part == SliderDisk::Front ? 4 : 3, 2.0 * disks[k].r / d, a.eps_lj, wx / d, wy / d});
  }
  double px, py, kx, ky;
  sl.body_to_world(sl.push_bx(), sl.push_by(), px, py);
  sl.body_to_world(sl.kick_bx(), sl.kick_by(), kx, ky);
  rows.push_back({5, 0.0, a.eps_lj, px / d, py / d});
  rows.push_back({5, 0.0, a.eps_lj, kx / d, ky / d});
  for (const auto& r : rows) {
    sx += r.mass * r.x;
    sy += r.mass * r.y;
    sm += r.mass;
  }
  // the mass atom: the rest of m, where it puts the centre of mass on ours
  const double mc = M - sm;
  rows.push_back({5, 0.0, mc, (M * cx - sx) / mc, (M * cy - sy) / mc});
  a.count = rows.size();
  a.first = static_cast<int64_t>(g.size()) + 1;
  a.rear = a.first;                           // bottom disk 0: x' = -l/2
  a.front = a.first + static_cast<int64_t>(nb) - 1;  // bottom disk nb-1: x' = +l/2
  a.push = a.first + static_cast<int64_t>(K);
  a.kick = a.push + 1;
  a.com = a.kick + 1;
  {
    // for the report: fix rigid's own inertia of K equal disks of m/K (spheres: 2/5 m r^2 each)
    double gx = 0, gy = 0;
    for (size_t k = 0; k < K; ++k) {
      gx += rows[k].x / K;
      gy += rows[k].y / K;
    }
    double I = 0;
    for (size_t k = 0; k < K; ++k) {
      const double r = 0.5 * rows[k].diam;
      I += (M / K) * ((rows[k].x - gx) * (rows[k].x - gx) + (rows[k].y - gy) * (rows[k].y - gy) + 0.4 * r * r);
    }
    a.equal_disks_inertia = I * u.mass_kg * d * d;
  }

  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (size_t i = 0; i < g.size(); ++i) {
    xmin = std::min(xmin, (g.x[i] - g.r[i]) / d);
    xmax = std::max(xmax, (g.x[i] + g.r[i]) / d);
    ymin = std::min(ymin, (g.y[i] - g.r[i]) / d);
    ymax = std::max(ymax, (g.y[i] + g.r[i]) / d);
  }
  for (const auto& r : rows) {
    xmin = std::min(xmin, r.x - r.diam);
    xmax = std::max(xmax, r.x + r.diam);
    ymax = std::max(ymax, r.y + r.diam);
  }
  std::ostringstream out;
  out << "LAMMPS data file: sandslider bed and slider (units lj: length d = " << exact(u.length_m)
      << " m, mass m_d = " << exact(u.mass_kg) << " kg, time t0 = " << exact(u.time_s) << " s)\n\n";
  out << g.size() + rows.size() << " atoms\n5 atom types\n\n";
  out << exact(xmin - 2.0) << ' ' << exact(xmax + 2.0) << " xlo xhi\n";
  out << exact(ymin - 2.0) << ' ' << exact(ymax + 40.0) << " ylo yhi\n";
  out << "-0.5 0.5 zlo zhi\n\n";
  out << "Atoms # sphere\n\n";
  for (size_t i = 0; i < g.size(); ++i) {
    const double r = g.r[i] / d;
    const double density = (g.m[i] / u.mass_kg) / (4.0 * M_PI / 3.0 * r * r * r);
    out << (i + 1) << ' ' << (g.fixed[i] ? 2 : 1) << ' ' << exact(2.0 * r) << ' ' << exact(density) << ' '
        << exact(g.x[i] / d) << ' ' << exact(g.y[i] / d) << " 0\n";
  }
  for (size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    const double rad = 0.5 * r.diam;
    // a point atom (diameter 0): LAMMPS reads the density column as its mass
    const double density = rad > 0 ? r.mass / (4.0 * M_PI / 3.0 * rad * rad * rad) : r.mass;
    out << a.first + static_cast<int64_t>(k) << ' ' << r.type << ' ' << exact(r.diam) << ' ' << exact(density) << ' '
        << exact(r.x) << ' ' << exact(r.y) << " 0\n";
  }
  out << "\nVelocities\n\n";
  for (size_t i = 0; i < g.size(); ++i)
    out << (i + 1) << ' ' << exact(g.vx[i] / uv) << ' ' << exact(g.vy[i] / uv) << " 0 0 0 " << exact(g.w[i] * u.time_s)
        << '\n';
  for (size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    // the rigid motion: V + omega x (r - r_com)
    out << a.first + static_cast<int64_t>(k) << ' ' << exact(vx - om * (r.y - cy)) << ' ' << exact(vy + om * (r.x - cx))
        << " 0 0 0 " << exact(om) << '\n';
  }
  {
    std::ofstream f(data_path, std::ios::binary | std::ios::trunc);
    f << out.str();
    if (!f) throw std::runtime_error(data_path + ": write failed");
  }
  // fix rigid infile: ID masstotal xcm ycm zcm ixx iyy izz ixy ixz iyz vxcm vycm vzcm lx ly lz ixcm iycm izcm
  const double I = sl.inertia() / (u.mass_kg * d * d);
  std::ofstream b(body_path, std::ios::binary | std::ios::trunc);
  b << "# the slider of sandslider: mass, centre of mass, inertia (physics/tools/slider.cpp), velocity, angular momentum\n1\n";
  b << "1 " << exact(M) << ' ' << exact(cx) << ' ' << exact(cy) << " 0 " << exact(0.5 * I) << ' ' << exact(0.5 * I)
    << ' ' << exact(I) << " 0 0 0 " << exact(vx) << ' ' << exact(vy) << " 0 0 0 " << exact(I * om) << " 0 0 0\n";
  if (!b) throw std::runtime_error(body_path + ": write failed");
  return a;
}

std::string lammps_input(const Scene& s, const LjUnits& u, const SliderAtoms& a, const Slider& sl, double dt_s,
                         double gamma_n_per_s, uint64_t steps, uint64_t every, uint64_t check_steps, double grav) {
  std::ostringstream o;
  const double t0 = u.time_s;
  const double g_lj = grav * t0 * t0 / u.length_m;
  const double gn = gamma_n_per_s * t0;
  const double kt = s.contact.kt_over_kn;
  const double gt = s.contact.tangential_damping_ratio * gn;
  const double dt = dt_s / t0;
  const double M = sl.mass() / u.mass_kg;
  const double k = s.drive.spring_N_per_m / s.contact.kn_N_per_m;
  const double v = s.drive.speed_m_s / u.velocity_m_s();
  const double vth = s.run.heap_speed_fraction * v;
  double px, py;
  sl.body_to_world(sl.push_bx(), sl.push_by(), px, py);
  const double x0 = px / u.length_m;
  const bool hybrid = s.slider.friction != s.contact.friction;
  auto law = [&](double mu) {
    return "gran/hooke/history 1.0 " + exact(kt) + ' ' + exact(gn) + ' ' + exact(gt) + ' ' + exact(mu) + " 1";
  };
  o << "# written by sandslider bench slider-lammps (bench/slider_lammps.h, docs/slider_vs_lammps.md)\n"
    << "# scene " << s.name << "; units lj: d = " << exact(u.length_m) << " m, m_d = " << exact(u.mass_kg)
    << " kg, t0 = sqrt(m_d / k_N) = " << exact(t0) << " s\n"
    << "units           lj\ndimension       2\natom_style      sphere\natom_modify     map array\n"
    << "boundary        f f p\nnewton          on\ncomm_modify     vel yes\n"
    << "read_data       data.slider\n"
    << "group           mobile type 1\ngroup           wall type 2\ngroup           slider type 3 4 5\n"
    << "group           front type 4\ngroup           push id " << a.push << "\ngroup           kick id " << a.kick
    << "\ngroup           moving union mobile slider\n"
    << "neighbor        0.1 bin\n"
    << "neigh_modify    delay 0 every 1 check yes exclude group wall wall exclude group slider slider "
       "exclude type 1 5 exclude type 2 5\n";
  if (hybrid) {
    o << "# slider.friction " << s.slider.friction << " differs from contact.friction " << s.contact.friction
      << ": two instances\n"
      << "pair_style      hybrid " << law(s.contact.friction) << ' ' << law(s.slider.friction) << '\n'
      << "pair_coeff      * * gran/hooke/history 1\n"
      << "pair_coeff      1*2 3*5 gran/hooke/history 2\n";
  } else {
    o << "pair_style      " << law(s.contact.friction) << "\npair_coeff      * *\n";
  }
  o << "timestep        " << exact(dt) << '\n'
    << "variable        dt equal " << exact(dt) << '\n'
    << "variable        t equal step*v_dt\n"
    << "# the drive: a spring k from the virtual point x0 + v t to the push point (a point atom of the body)\n"
    << "variable        fpull equal " << exact(k) << "*(" << exact(x0) << "+" << exact(v) << "*v_t-x[" << a.push
    << "])\n";
  // kicks: a downward force on the spatula tip during [t_k, t_k + duration)
  std::string kick;
  const double fk = s.kick.force_over_mg * sl.mass() * 9.81 / (u.mass_kg * u.length_m / (t0 * t0));
  for (double at : s.kick.at_m) {
    const double ta = at / s.drive.speed_m_s / t0, tb = ta + s.kick.duration_s / t0;
    if (!kick.empty()) kick += '+';
    kick += "(v_t>=" + exact(ta) + ")*(v_t<" + exact(tb) + ")";
  }
  if (!kick.empty()) o << "variable        fkick equal -" << exact(fk) << "*(" << kick << ")\n";
  // The forces on the body's atoms come before fix rigid: its setup() sums the atoms' forces for
  // the first half kick, and a fix defined after it adds its force only later (a first step
  // with no gravity on the slider, half of g dt in its velocity, was what that cost).
  o << "fix             frz wall freeze\n"
    << "fix             grav moving gravity " << exact(g_lj) << " vector 0 -1 0\n"
    << "fix             drive push addforce v_fpull 0.0 0.0\n";
  if (!kick.empty()) o << "fix             kick kick addforce 0.0 v_fkick 0.0\n";
  o << "fix             int mobile nve/sphere disc\n"
    << "fix             rig slider rigid group 1 slider infile body.slider\n"
    << "fix             e2d all enforce2d\n"
    << "# outputs: pose from the bottom plate's end disks, spatula contact = a front disk with a pair force\n"
    << "variable        xo equal 0.5*(x[" << a.rear << "]+x[" << a.front << "])\n"
    << "variable        yo equal 0.5*(y[" << a.rear << "]+y[" << a.front << "])\n"
    << "variable        th equal atan2(y[" << a.front << "]-y[" << a.rear << "],x[" << a.front << "]-x[" << a.rear
    << "])\n"
    << "variable        hp atom (vx*vx+vy*vy)>" << exact(vth * vth) << '\n'
    << "compute         heap mobile reduce sum v_hp\n"
    << "variable        ff atom sqrt(fx*fx+(fy+mass*" << exact(g_lj) << ")^2)\n"
    << "compute         ffront front reduce max v_ff\n"
    << "variable        spat equal c_ffront>" << exact(1e-12 * M * g_lj) << '\n'
    << "fix             out all print " << every
    << " \"$(step) $(v_xo:%.17g) $(v_yo:%.17g) $(v_th:%.17g) $(v_fpull:%.17g) $(v_spat) $(c_heap)\" file series.txt "
       "screen no title \"# step x y theta pull spatula heap (lj)\"\n";
  if (check_steps > 0 && check_steps <= steps)
    o << "variable        nd equal (step<" << check_steps << ")*" << check_steps << "+(step>=" << check_steps
      << ")*1000000000000\n"
      << "dump            chk all custom 1 check.*.dump id type x y vx vy omegaz radius\n"
      << "dump_modify     chk sort id format float %.17g every v_nd\n";
  o << "thermo_style    custom step atoms ke v_xo v_th v_fpull\nthermo_modify   norm no\nthermo          "
    << std::max<uint64_t>(1, steps / 20) << '\n'
    << "run             " << steps << '\n';
  return o.str();
}

std::vector<SliderRow> read_series(const std::string& path, const LjUnits& u, double x_start, double y0) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open");
  std::vector<SliderRow> out;
  std::string line;
  const double d = u.length_m, force = u.mass_kg * d / (u.time_s * u.time_s);
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    double step, x, y, th, pull, spat, heap;
    if (!(is >> step >> x >> y >> th >> pull >> spat >> heap)) throw std::runtime_error(path + ": bad line: " + line);
    SliderRow r;
    r.step = static_cast<uint64_t>(std::llround(step));
    if (r.step == 0) continue;  // fix print's row of the set-up (ours starts at the first row after it)
    r.x_m = x * d - x_start;
    r.y_minus_y0_m = y * d - y0;
    r.theta_rad = th;
    r.pull_N = pull * force;
    r.spatula = spat > 0.5 ? 1 : 0;
    r.heap = static_cast<int>(std::llround(heap));
    out.push_back(r);
  }
  return out;
}

}  // namespace

void write_slider_csv(const std::string& path, const std::vector<SliderRow>& rows) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << "step,t_s,x_mm,y_minus_y0_mm,theta_deg,pull_N,spatula,heap\n";
  char buf[256];
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "%llu,%.10g,%.12g,%.12g,%.12g,%.12g,%d,%d\n", static_cast<unsigned long long>(r.step),
                  r.t_s, r.x_m * 1e3, r.y_minus_y0_m * 1e3, r.theta_rad * 180.0 / M_PI, r.pull_N, r.spatula, r.heap);
    f << buf;
  }
  if (!f) throw std::runtime_error(path + ": write failed");
}

nlohmann::json slider_table(const std::vector<SliderRow>& ours, const std::vector<SliderRow>& lammps, double from_m,
                            double mg_N) {
  struct Means {
    double th = 0, y = 0, spat = 0, drag = 0, heap = 0;
    size_t n = 0;
  };
  auto means = [&](const std::vector<SliderRow>& rows) {
    Means m;
    for (const auto& r : rows) {
      if (r.x_m < from_m) continue;
      m.th += r.theta_rad * 180.0 / M_PI;
      m.y += r.y_minus_y0_m * 1e3;
      m.spat += r.spatula;
      m.drag += r.pull_N / mg_N;
      m.heap += r.heap;
      ++m.n;
    }
    const double n = m.n ? double(m.n) : std::nan("");
    m.th /= n;
    m.y /= n;
    m.spat /= n;
    m.drag /= n;
    m.heap /= n;
    return m;
  };
  const Means a = means(ours), b = means(lammps);
  nlohmann::json t;
  auto row = [&](const char* name, double x, double y) {
    t[name] = {{"ours", jnum(x)}, {"lammps", jnum(y)}, {"diff", jnum(y - x)}};
  };
  row("theta_deg", a.th, b.th);
  row("y_minus_y0_mm", a.y, b.y);
  row("spatula_fraction", a.spat, b.spat);
  row("drag_over_mg", a.drag, b.drag);
  row("heap", a.heap, b.heap);
  t["rows"] = {{"ours", a.n}, {"lammps", b.n}};
  return t;
}

nlohmann::json SliderLammpsResult::to_json() const {
  nlohmann::json j = to_json_extra;
  j["lammps_ran"] = lammps_ran;
  j["lammps_note"] = lammps_note;
  j["lammps_seconds"] = lammps_seconds;
  j["ours_seconds"] = ours_seconds;
  j["steps"] = steps;
  j["every_steps"] = every;
  j["dt_s"] = dt_s;
  j["slider"] = {{"mass_kg", mass_kg},
                 {"inertia_kg_m2", inertia_kg_m2},
                 {"inertia_of_equal_disks_kg_m2", lammps_inertia_atoms_kg_m2},
                 {"com_dx_m", com_bx_m},
                 {"atoms", slider_atoms}};
  j["y0_m"] = y0_m;
  j["gamma_n_per_s"] = gamma_n_per_s;
  j["grains"] = {{"mobile", mobile}, {"fixed", fixed}, {"wall_grains", wall_grains}};
  if (checked)
    j["check"] = {{"steps", check_steps},
                  {"max_dr_over_d", check_max_dr_d},
                  {"max_dv_lj", check_max_dv_lj},
                  {"max_dw_lj", check_max_dw_lj},
                  {"max_dr_atom_id", check_max_id},
                  {"ours", {{"x_m", check_ours.x}, {"y_m", check_ours.y}, {"theta_rad", check_ours.theta}}},
                  {"lammps", {{"x_m", check_lammps.x}, {"y_m", check_lammps.y}, {"theta_rad", check_lammps.theta}}}};
  j["table"] = table;
  return j;
}

SliderLammpsResult run_slider_lammps(const Scene& scene, const SliderLammpsOptions& opt, const LogFn& log,
                                     const ProgressFn& progress) {
  check_supported(scene);
  SliderLammpsResult res;
  // 1. ours up to the hand-off: the scene's bed, slider placed and rested
  Scene s_bed = scene;
  s_bed.run.distance_m = opt.distance_mm * 1e-3;
  s_bed.output.frames_every_m = 0;
  s_bed.output.recording_every_m = 0;
  Experiment ex(s_bed);
  ex.prepare(opt.bed, progress);
  World& w0 = ex.world();
  const Slider& s0 = ex.slider();
  const double dt = w0.dt();
  log("bed " + ex.bed().file + (ex.bed().from_cache ? " (cache)" : " (settled now)") + ", " +
      std::to_string(ex.bed().grains) + " grains; slider rested, drive starts at x = " + std::to_string(s0.x * 1e3) +
      " mm, theta = " + std::to_string(s0.theta * 180 / M_PI) + " deg");

  // 2. the hand-off system: both codes from here
  Scene s = s_bed;
  s.window.enabled = false;
  const LjUnits u = LjUnits::of(s);
  double gamma = s.contact.gamma_n_per_s;
  if (gamma <= 0) {
    const double meff = 0.5 * u.mass_kg;  // two mean grains
    gamma = normal_damping(s.contact, meff) / meff;
    if (!opt.keep_restitution) {
      s.contact.gamma_n_per_s = gamma;
      log("damping: gamma_n = " + std::to_string(gamma) + " /s in both codes (e_n = " +
          std::to_string(s.contact.restitution) + " for two mean grains; gran/hooke/history has one gamma_n)");
    } else {
      log("damping: ours from e_n per pair (--keep-restitution), LAMMPS gamma_n = " + std::to_string(gamma) + " /s");
    }
  }
  res.gamma_n_per_s = s.contact.gamma_n_per_s;
  GrainState g = w0.grains;
  const size_t n_grains = g.size();
  res.wall_grains = add_wall_grains(g, s);
  for (size_t i = 0; i < n_grains; ++i) (g.fixed[i] ? res.fixed : res.mobile)++;
  auto w = std::make_unique<World>(s);
  w->walls = false;
  w->grains = g;
  w->set_dt(dt);
  w->set_gravity(w0.gravity());
  w->set_threads(s.run.threads);
  auto slider = std::make_unique<Slider>(s, s.contact);
  Slider* sl = slider.get();
  sl->set_state(*w, s0.x, s0.y, s0.theta, s0.vx, s0.vy, s0.omega);
  sl->start_drive(s.drive.speed_m_s);
  w->tools.push_back(std::move(slider));
  w->init();
  const double x_start = s0.x, y0 = ex.y0();
  res.y0_m = y0;
  res.dt_s = dt;
  res.mass_kg = sl->mass();
  res.inertia_kg_m2 = sl->inertia();
  res.com_bx_m = sl->com_bx();
  res.steps = static_cast<uint64_t>(std::ceil(opt.distance_mm * 1e-3 / s.drive.speed_m_s / dt));
  res.every = opt.every_steps > 0 ? opt.every_steps
                                  : std::max<uint64_t>(1, static_cast<uint64_t>(std::llround(
                                                              s.run.signal_every_m / s.drive.speed_m_s / dt)));
  const uint64_t check = opt.check_steps <= res.steps ? opt.check_steps : 0;
  const double vth = s.run.heap_speed_fraction * s.drive.speed_m_s;

  // 3. the LAMMPS files, from the hand-off state
  const std::string dir = (fs::path(opt.out_dir) / "lammps").string();
  fs::create_directories(dir);
  const SliderAtoms atoms =
      write_slider_data(dir + "/data.slider", dir + "/body.slider", w->grains, *sl, u);
  res.slider_atoms = atoms.count;
  res.lammps_inertia_atoms_kg_m2 = atoms.equal_disks_inertia;
  {
    std::ofstream f(dir + "/in.slider", std::ios::binary | std::ios::trunc);
    f << lammps_input(s, u, atoms, *sl, dt, res.gamma_n_per_s > 0 ? res.gamma_n_per_s : gamma, res.steps, res.every,
                      check, w->gravity());
    if (!f) throw std::runtime_error(dir + "/in.slider: write failed");
  }
  log("LAMMPS files in " + dir + " (data.slider, body.slider, in.slider); " + std::to_string(res.steps) +
      " steps of dt = " + std::to_string(dt) + " s, a row every " + std::to_string(res.every) + " steps");

  // 4. ours
  std::vector<double> cx, cy, cvx, cvy, cw;
  const double t_ours = now_s();
  for (uint64_t k = 1; k <= res.steps; ++k) {
    w->step();
    if (k % res.every == 0) res.ours.push_back(sample(*w, *sl, k, n_grains, x_start, y0, vth));
    if (k == check) {
      const GrainState& gg = w->grains;
      cx = gg.x;
      cy = gg.y;
      cvx = gg.vx;
      cvy = gg.vy;
      cw = gg.w;
      res.check_ours = {sl->x, sl->y, sl->theta};
      // our grains in the layout of LAMMPS's check dump, for a look grain by grain
      std::ofstream f(dir + "/ours.check." + std::to_string(k) + ".dump", std::ios::binary | std::ios::trunc);
      write_lammps_dump(f, dump_of(gg, u, k));
    }
    if (progress && k % 2000 == 0) progress(double(k) / double(res.steps), "ours: step " + std::to_string(k));
  }
  res.ours_seconds = now_s() - t_ours;

  // 5. LAMMPS
  if (opt.lammps) {
    const std::string lmp = find_executable(opt.lmp);
    if (lmp.empty()) {
      res.lammps_note = "LAMMPS executable \"" + opt.lmp + "\" not found";
    } else {
      log("running LAMMPS (" + lmp + ")");
      const double t_l = now_s();
      const LammpsResult lr = run_lammps(lmp, fs::absolute(dir + "/in.slider").string(), fs::absolute(dir).string(), {},
                                         fs::absolute(dir + "/log.lammps").string());
      res.lammps_seconds = now_s() - t_l;
      if (!lr.ok) {
        res.lammps_note = lr.error;
      } else {
        res.lammps_ran = true;
        res.lammps = read_series(dir + "/series.txt", u, x_start, y0);
        for (auto& r : res.lammps) r.t_s = double(r.step) * dt;
        if (check > 0) {
          const LammpsDump dl = read_lammps_dump_file(dir + "/check." + std::to_string(check) + ".dump");
          const double d = u.length_m, uv = u.velocity_m_s();
          res.checked = true;
          res.check_steps = check;
          double xr = 0, yr = 0, xf = 0, yf = 0;
          for (const DumpAtom& a : dl.atoms) {
            if (a.id == atoms.rear) xr = a.x, yr = a.y;
            if (a.id == atoms.front) xf = a.x, yf = a.y;
            if (a.id < 1 || static_cast<size_t>(a.id) > w->grains.size()) continue;
            const size_t i = static_cast<size_t>(a.id - 1);
            if (w->grains.fixed[i]) continue;
            const double e = std::hypot(cx[i] / d - a.x, cy[i] / d - a.y);
            if (e > res.check_max_dr_d || res.check_max_id == 0) {
              res.check_max_dr_d = e;
              res.check_max_id = a.id;
            }
            res.check_max_dv_lj = std::max(res.check_max_dv_lj, std::hypot(cvx[i] / uv - a.vx, cvy[i] / uv - a.vy));
            res.check_max_dw_lj = std::max(res.check_max_dw_lj, std::fabs(cw[i] * u.time_s - a.omegaz));
          }
          res.check_lammps = {0.5 * (xr + xf) * d, 0.5 * (yr + yf) * d, std::atan2(yf - yr, xf - xr)};
        }
      }
    }
  }
  res.table = slider_table(res.ours, res.lammps, opt.from_mm * 1e-3, sl->mass() * 9.81);
  res.to_json_extra = {{"scene", scene.name},
                       {"distance_mm", opt.distance_mm},
                       {"from_mm", opt.from_mm},
                       {"bed_file", ex.bed().file},
                       {"hybrid_pair_style", s.slider.friction != s.contact.friction},
                       {"lj_units", {{"length_m", u.length_m}, {"mass_kg", u.mass_kg}, {"time_s", u.time_s}}}};
  write_slider_csv(opt.out_dir + "/ours.csv", res.ours);
  if (res.lammps_ran) write_slider_csv(opt.out_dir + "/lammps.csv", res.lammps);
  return res;
}

}  // namespace ss::bench
