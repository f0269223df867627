#include "bench/lammps_io.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <istream>
#include <map>
#include <ostream>
#include <sstream>

#include "physics/engine/grains.h"
#include "physics/scene/scene.h"

namespace ss::bench {

namespace {

std::vector<std::string> split_ws(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream is(line);
  std::string w;
  while (is >> w) out.push_back(w);
  return out;
}

std::string strip_comment(const std::string& line) {
  const auto p = line.find('#');
  return p == std::string::npos ? line : line.substr(0, p);
}

bool blank(const std::string& s) { return s.find_first_not_of(" \t\r\n") == std::string::npos; }

[[noreturn]] void bad(const std::string& origin, size_t line, const std::string& what) {
  throw LammpsIoError(origin + ":" + std::to_string(line) + ": " + what);
}

double num(const std::string& s, const std::string& origin, size_t line) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE) bad(origin, line, "not a number: \"" + s + "\"");
  return v;
}

int64_t integer(const std::string& s, const std::string& origin, size_t line) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE) bad(origin, line, "not an integer: \"" + s + "\"");
  return v;
}

}  // namespace

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

LjUnits LjUnits::of(const Scene& s) {
  LjUnits u;
  const double d = s.grains.diameter_m;
  const double r = 0.5 * d;
  u.length_m = d;
  u.mass_kg = (s.grains.density_kg_m3 * d) * M_PI * r * r;  // as GrainState::add
  u.time_s = std::sqrt(u.mass_kg / s.contact.kn_N_per_m);
  return u;
}

// ---------------------------------------------------------------------------------------------
// Data file

DataFileInfo write_lammps_data(std::ostream& out, const GrainState& g, const LjUnits& u, const DataFileOptions& opt) {
  DataFileInfo info;
  const size_t n = g.size();
  if (n == 0) throw LammpsIoError("LAMMPS data file: no grains to write");
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (size_t i = 0; i < n; ++i) {
    const double x = g.x[i] / u.length_m, y = g.y[i] / u.length_m, r = g.r[i] / u.length_m;
    xmin = std::min(xmin, x - r);
    xmax = std::max(xmax, x + r);
    ymin = std::min(ymin, y - r);
    ymax = std::max(ymax, y + r);
    (g.fixed[i] ? info.fixed : info.mobile)++;
  }
  info.atoms = n;
  info.xlo = xmin - opt.margin_d;
  info.xhi = xmax + opt.margin_d;
  info.ylo = ymin - opt.margin_d;
  info.yhi = ymax + opt.headroom_d;

  out << "LAMMPS data file: " << opt.title << " (units lj: length d = " << exact(u.length_m)
      << " m, mass m_d = " << exact(u.mass_kg) << " kg, time t0 = " << exact(u.time_s) << " s)\n\n";
  out << n << " atoms\n2 atom types\n\n";
  out << exact(info.xlo) << ' ' << exact(info.xhi) << " xlo xhi\n";
  out << exact(info.ylo) << ' ' << exact(info.yhi) << " ylo yhi\n";
  out << "-0.5 0.5 zlo zhi\n\n";
  out << "Atoms # sphere\n\n";
  for (size_t i = 0; i < n; ++i) {
    const double r = g.r[i] / u.length_m;
    const double mass = g.m[i] / u.mass_kg;
    // LAMMPS: rmass = density * (4.0*MY_PI/3.0 * radius*radius*radius), radius = 0.5 * diameter
    const double density = mass / (4.0 * M_PI / 3.0 * r * r * r);
    double x = g.x[i] / u.length_m;
    if (!g.fixed[i])
      for (int k = 0; k < std::abs(opt.nudge_mobile_x_ulps); ++k)
        x = std::nextafter(x, opt.nudge_mobile_x_ulps > 0 ? HUGE_VAL : -HUGE_VAL);
    out << (i + 1) << ' ' << (g.fixed[i] ? 2 : 1) << ' ' << exact(2.0 * r) << ' ' << exact(density) << ' ' << exact(x)
        << ' ' << exact(g.y[i] / u.length_m) << " 0\n";
  }
  if (opt.velocities) {
    out << "\nVelocities\n\n";
    const double uv = u.velocity_m_s();
    for (size_t i = 0; i < n; ++i)
      out << (i + 1) << ' ' << exact(g.vx[i] / uv) << ' ' << exact(g.vy[i] / uv) << " 0 0 0 "
          << exact(g.w[i] * u.time_s) << '\n';
  }
  return info;
}

DataFileInfo write_lammps_data_file(const std::string& path, const GrainState& g, const LjUnits& u,
                                    const DataFileOptions& opt) {
  std::ostringstream os;
  const DataFileInfo info = write_lammps_data(os, g, u, opt);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw LammpsIoError(path + ": cannot create: " + std::strerror(errno));
  f << os.str();
  f.flush();
  if (!f) throw LammpsIoError(path + ": write failed: " + std::strerror(errno));
  return info;
}

LammpsData read_lammps_data(std::istream& in, const std::string& origin) {
  LammpsData d;
  std::string line;
  size_t ln = 0;
  if (!std::getline(in, line)) throw LammpsIoError(origin + ": empty LAMMPS data file");
  ++ln;
  d.title = line;
  enum class Sec { Header, Atoms, Velocities, Other } sec = Sec::Header;
  std::map<int64_t, size_t> row_of_id;
  while (std::getline(in, line)) {
    ++ln;
    const std::string body = strip_comment(line);
    if (blank(body)) continue;
    const auto w = split_ws(body);
    // section keywords
    if (w.size() == 1 && (w[0] == "Atoms" || w[0] == "Velocities" || w[0] == "Masses")) {
      if (w[0] == "Atoms") {
        sec = Sec::Atoms;
        const auto p = line.find('#');
        const auto style = p == std::string::npos ? std::vector<std::string>{} : split_ws(line.substr(p + 1));
        d.atoms_style = style.empty() ? "" : style[0];
      } else if (w[0] == "Velocities") {
        sec = Sec::Velocities;
        d.has_velocities = true;
      } else {
        sec = Sec::Other;
      }
      continue;
    }
    if (sec == Sec::Header) {
      if (w.size() == 2 && w[1] == "atoms")
        d.atoms = integer(w[0], origin, ln);
      else if (w.size() == 3 && w[1] == "atom" && w[2] == "types")
        d.atom_types = static_cast<int>(integer(w[0], origin, ln));
      else if (w.size() == 4 && w[2] == "xlo" && w[3] == "xhi") {
        d.xlo = num(w[0], origin, ln);
        d.xhi = num(w[1], origin, ln);
      } else if (w.size() == 4 && w[2] == "ylo" && w[3] == "yhi") {
        d.ylo = num(w[0], origin, ln);
        d.yhi = num(w[1], origin, ln);
      } else if (w.size() == 4 && w[2] == "zlo" && w[3] == "zhi") {
        d.zlo = num(w[0], origin, ln);
        d.zhi = num(w[1], origin, ln);
      } else {
        bad(origin, ln, "unknown header line \"" + line + "\"");
      }
    } else if (sec == Sec::Atoms) {
      if (w.size() != 7)
        bad(origin, ln,
            "Atoms # sphere row needs 7 columns (id type diameter density x y z), has " + std::to_string(w.size()));
      DataAtom a;
      a.id = integer(w[0], origin, ln);
      a.type = static_cast<int>(integer(w[1], origin, ln));
      a.diameter = num(w[2], origin, ln);
      a.density = num(w[3], origin, ln);
      a.x = num(w[4], origin, ln);
      a.y = num(w[5], origin, ln);
      a.z = num(w[6], origin, ln);
      if (!row_of_id.emplace(a.id, d.rows.size()).second) bad(origin, ln, "atom id " + w[0] + " twice");
      d.rows.push_back(a);
    } else if (sec == Sec::Velocities) {
      if (w.size() != 7) bad(origin, ln, "Velocities row needs 7 columns (id vx vy vz wx wy wz)");
      const int64_t id = integer(w[0], origin, ln);
      auto it = row_of_id.find(id);
      if (it == row_of_id.end()) bad(origin, ln, "velocity of unknown atom id " + w[0]);
      DataAtom& a = d.rows[it->second];
      a.vx = num(w[1], origin, ln);
      a.vy = num(w[2], origin, ln);
      a.vz = num(w[3], origin, ln);
      a.wx = num(w[4], origin, ln);
      a.wy = num(w[5], origin, ln);
      a.wz = num(w[6], origin, ln);
    }
  }
  if (static_cast<int64_t>(d.rows.size()) != d.atoms)
    throw LammpsIoError(origin + ": header says " + std::to_string(d.atoms) + " atoms, Atoms section has " +
                        std::to_string(d.rows.size()));
  return d;
}

// ---------------------------------------------------------------------------------------------
// Dump

LammpsDump read_lammps_dump(std::istream& in, const std::string& origin) {
  LammpsDump d;
  std::string line;
  size_t ln = 0;
  auto next = [&](const char* what) -> std::string& {
    if (!std::getline(in, line)) bad(origin, ln, std::string("unexpected end of file, expected ") + what);
    ++ln;
    return line;
  };
  auto expect_item = [&](const std::string& item) {
    next(("ITEM: " + item).c_str());
    if (line.rfind("ITEM: " + item, 0) != 0) bad(origin, ln, "expected \"ITEM: " + item + "\", found \"" + line + "\"");
  };
  expect_item("TIMESTEP");
  const auto tw = split_ws(next("a timestep"));
  if (tw.empty()) bad(origin, ln, "missing timestep");
  d.timestep = static_cast<uint64_t>(integer(tw[0], origin, ln));
  expect_item("NUMBER OF ATOMS");
  const auto nw = split_ws(next("the number of atoms"));
  if (nw.empty()) bad(origin, ln, "missing number of atoms");
  const int64_t natoms = integer(nw[0], origin, ln);
  if (natoms < 0) bad(origin, ln, "negative number of atoms");
  expect_item("BOX BOUNDS");
  d.box_flags = line.size() > 17 ? line.substr(17) : "";
  while (!d.box_flags.empty() && d.box_flags[0] == ' ') d.box_flags.erase(0, 1);
  for (int k = 0; k < 3; ++k) {
    const auto bw = split_ws(next("box bounds"));
    if (bw.size() < 2) bad(origin, ln, "box bounds line needs two numbers");
    d.box[k][0] = num(bw[0], origin, ln);
    d.box[k][1] = num(bw[1], origin, ln);
  }
  expect_item("ATOMS");
  const auto cols = split_ws(line.substr(11));
  int c_id = -1, c_type = -1, c_x = -1, c_y = -1, c_vx = -1, c_vy = -1, c_w = -1, c_r = -1;
  for (int k = 0; k < static_cast<int>(cols.size()); ++k) {
    const std::string& c = cols[static_cast<size_t>(k)];
    if (c == "id")
      c_id = k;
    else if (c == "type")
      c_type = k;
    else if (c == "x")
      c_x = k;
    else if (c == "y")
      c_y = k;
    else if (c == "vx")
      c_vx = k;
    else if (c == "vy")
      c_vy = k;
    else if (c == "omegaz")
      c_w = k;
    else if (c == "radius")
      c_r = k;
  }
  if (c_id < 0 || c_x < 0 || c_y < 0) bad(origin, ln, "the ATOMS line must name columns id, x and y");
  d.atoms.reserve(static_cast<size_t>(natoms));
  for (int64_t a = 0; a < natoms; ++a) {
    const auto w = split_ws(next("an atom row"));
    if (w.size() != cols.size())
      bad(origin, ln,
          "atom row has " + std::to_string(w.size()) + " columns, the ATOMS line names " + std::to_string(cols.size()));
    auto col = [&](int k) { return num(w[static_cast<size_t>(k)], origin, ln); };
    DumpAtom at;
    at.id = integer(w[static_cast<size_t>(c_id)], origin, ln);
    if (c_type >= 0) at.type = static_cast<int>(integer(w[static_cast<size_t>(c_type)], origin, ln));
    at.x = col(c_x);
    at.y = col(c_y);
    if (c_vx >= 0) at.vx = col(c_vx);
    if (c_vy >= 0) at.vy = col(c_vy);
    if (c_w >= 0) at.omegaz = col(c_w);
    if (c_r >= 0) at.radius = col(c_r);
    d.atoms.push_back(at);
  }
  return d;
}

LammpsDump read_lammps_dump_file(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw LammpsIoError(path + ": cannot open LAMMPS dump: " + std::strerror(errno));
  return read_lammps_dump(f, path);
}

void write_lammps_dump(std::ostream& out, const LammpsDump& d) {
  out << "ITEM: TIMESTEP\n" << d.timestep << "\nITEM: NUMBER OF ATOMS\n" << d.atoms.size() << "\n";
  out << "ITEM: BOX BOUNDS " << d.box_flags << "\n";
  for (int k = 0; k < 3; ++k) out << exact(d.box[k][0]) << ' ' << exact(d.box[k][1]) << "\n";
  out << "ITEM: ATOMS id type x y vx vy omegaz radius\n";
  for (const auto& a : d.atoms)
    out << a.id << ' ' << a.type << ' ' << exact(a.x) << ' ' << exact(a.y) << ' ' << exact(a.vx) << ' ' << exact(a.vy)
        << ' ' << exact(a.omegaz) << ' ' << exact(a.radius) << "\n";
}

LammpsDump dump_of(const GrainState& g, const LjUnits& u, uint64_t timestep) {
  LammpsDump d;
  d.timestep = timestep;
  const double uv = u.velocity_m_s();
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  d.atoms.reserve(g.size());
  for (size_t i = 0; i < g.size(); ++i) {
    DumpAtom a;
    a.id = static_cast<int64_t>(i + 1);
    a.type = g.fixed[i] ? 2 : 1;
    a.x = g.x[i] / u.length_m;
    a.y = g.y[i] / u.length_m;
    a.vx = g.vx[i] / uv;
    a.vy = g.vy[i] / uv;
    a.omegaz = g.w[i] * u.time_s;
    a.radius = g.r[i] / u.length_m;
    xmin = std::min(xmin, a.x - a.radius);
    xmax = std::max(xmax, a.x + a.radius);
    ymin = std::min(ymin, a.y - a.radius);
    ymax = std::max(ymax, a.y + a.radius);
    d.atoms.push_back(a);
  }
  if (!d.atoms.empty()) {
    d.box[0][0] = xmin;
    d.box[0][1] = xmax;
    d.box[1][0] = ymin;
    d.box[1][1] = ymax;
  }
  d.box[2][0] = -0.5;
  d.box[2][1] = 0.5;
  return d;
}

// ---------------------------------------------------------------------------------------------
// Log

std::vector<LoopTime> parse_loop_times(std::istream& log) {
  std::vector<LoopTime> out;
  std::string line;
  while (std::getline(log, line)) {
    const auto pc = line.find("% CPU use with");
    if (pc != std::string::npos && !out.empty() && out.back().cpu_percent < 0) {
      out.back().cpu_percent = std::strtod(line.c_str(), nullptr);
      continue;
    }
    if (line.rfind("Loop time of ", 0) != 0) continue;
    // Loop time of T on P procs for S steps with N atoms
    const auto w = split_ws(line);
    if (w.size() < 12 || w[4] != "on" || w[6] != "procs" || w[7] != "for" || w[9] != "steps" || w[10] != "with")
      continue;
    LoopTime t;
    t.seconds = std::strtod(w[3].c_str(), nullptr);
    t.procs = std::atoi(w[5].c_str());
    t.steps = std::strtoull(w[8].c_str(), nullptr, 10);
    t.atoms = std::strtoull(w[11].c_str(), nullptr, 10);
    out.push_back(t);
  }
  return out;
}

}  // namespace ss::bench
