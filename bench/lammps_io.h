// LAMMPS files of the engine benchmark (bench/lammps/README.md): the bed exported as a
// data file (atom_style sphere, units lj scaled by the mean grain diameter d, the mass m_d of a disk
// of diameter d and thickness d, and t0 = sqrt(m_d / k_N)), the reader of the `write_dump ...
// custom id type x y vx vy omegaz radius` file the reference run ends with, and the parser of the
// "Loop time of ..." lines of its log.
//
// Data file layout (what in.bench reads):
//   type 1 = mobile grains, type 2 = fixed grains; atom id = grain index + 1;
//   `Atoms # sphere` rows `id type diameter density x y z`, z = 0, with
//   density = mass / (4/3 pi r^3) because LAMMPS computes a sphere-style particle's mass from that
//   formula even in 2D; every number is written with 17 significant digits so that LAMMPS reads
//   back exactly the double we computed.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace ss {
struct GrainState;
struct Scene;
}  // namespace ss

namespace ss::bench {

struct LammpsIoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The scaled lj units: SI value = lj value * unit.
struct LjUnits {
  double length_m = 1.0;  // d
  double mass_kg = 1.0;   // m_d = rho d * pi d^2 / 4 (same arithmetic as GrainState::add)
  double time_s = 1.0;    // t0 = sqrt(m_d / k_N)
  static LjUnits of(const Scene& s);
  double velocity_m_s() const { return length_m / time_s; }
  double acceleration_m_s2() const { return length_m / (time_s * time_s); }
};

struct DataFileOptions {
  std::string title = "sandslider bed";
  bool velocities = false;      // write a Velocities section (vx vy 0 0 0 wz)
  double margin_d = 2.0;        // box margin around the grains (left, right, below), in d
  double headroom_d = 10.0;     // extra box height above the highest grain, in d
  int nudge_mobile_x_ulps = 0;  // move each mobile grain's x by this many ulps (round-off sensitivity runs)
};

struct DataFileInfo {
  size_t atoms = 0, mobile = 0, fixed = 0;
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0;  // lj
};

// Writes the LAMMPS data file of the grains (all of them; fixed ones are type 2).
DataFileInfo write_lammps_data(std::ostream& out, const GrainState& g, const LjUnits& u,
                               const DataFileOptions& opt = {});
DataFileInfo write_lammps_data_file(const std::string& path, const GrainState& g, const LjUnits& u,
                                    const DataFileOptions& opt = {});

// A minimal reader of the data files written above (header counts, box, Atoms, Velocities).
struct DataAtom {
  int64_t id = 0;
  int type = 0;
  double diameter = 0, density = 0, x = 0, y = 0, z = 0;
  double vx = 0, vy = 0, vz = 0, wx = 0, wy = 0, wz = 0;
};
struct LammpsData {
  std::string title;
  int64_t atoms = 0;
  int atom_types = 0;
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0, zlo = 0, zhi = 0;
  std::string atoms_style;  // the comment after "Atoms #"
  bool has_velocities = false;
  std::vector<DataAtom> rows;  // in file order
};
LammpsData read_lammps_data(std::istream& in, const std::string& origin);

// One frame of a LAMMPS custom dump. Columns named in the "ITEM: ATOMS" line are mapped by name;
// id, x and y are required, the others default to 0.
struct DumpAtom {
  int64_t id = 0;
  int type = 0;
  double x = 0, y = 0, vx = 0, vy = 0, omegaz = 0, radius = 0;
};
struct LammpsDump {
  uint64_t timestep = 0;
  double box[3][2] = {{0, 0}, {0, 0}, {0, 0}};
  std::string box_flags = "ff ff pp";
  std::vector<DumpAtom> atoms;  // in file order (in.bench sorts by id)
};
// Reads the first frame. Throws LammpsIoError naming the origin and the line.
LammpsDump read_lammps_dump(std::istream& in, const std::string& origin);
LammpsDump read_lammps_dump_file(const std::string& path);
// Writes a frame in the layout of `write_dump all custom F id type x y vx vy omegaz radius
// modify sort id format float %.17g` (used for our own final state and by the tests).
void write_lammps_dump(std::ostream& out, const LammpsDump& d);
// Our state in lj units as a dump frame (atom id = index + 1, sorted by id).
LammpsDump dump_of(const GrainState& g, const LjUnits& u, uint64_t timestep);

// "Loop time of T on P procs for S steps with N atoms", in log order.
struct LoopTime {
  double seconds = 0;
  double cpu_percent = -1;  // from the "P% CPU use with ..." line that follows (-1 if absent)
  int procs = 0;
  uint64_t steps = 0;
  uint64_t atoms = 0;
};
std::vector<LoopTime> parse_loop_times(std::istream& log);

// %.17g (round-trips a double through text exactly).
std::string exact(double v);

}  // namespace ss::bench
