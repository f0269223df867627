// Exports of frames for the tools physicists already use (docs/recording.md, "Export"):
//
//   LAMMPS dump (custom style) of the grains and slider disks, which OVITO opens directly:
//     ITEM: TIMESTEP / ITEM: NUMBER OF ATOMS / ITEM: BOX BOUNDS ff ff pp /
//     ITEM: ATOMS id type x y z vx vy vz radius omegaz
//   LAMMPS dump local of the contacts with their forces (OVITO: Load trajectory modifier, bonds):
//     ITEM: TIMESTEP / ITEM: NUMBER OF ENTRIES / ITEM: BOX BOUNDS ff ff pp /
//     ITEM: ENTRIES ParticleIdentifiers.A ParticleIdentifiers.B fn ft nx ny fx fy branch overlap
//   CSV of one frame's contacts (mm and N, like the run's other CSV files).
//   VTK XML PolyData (.vtp) of one frame, and a .pvd collection of such files (ParaView opens both):
//     points: the grains and slider disks, with their radius, velocity, id, type, angular velocity and
//     the net contact force on each; cells: a vertex per point, then a line per contact between
//     the two centres, with the contact's forces as cell data.
//   The coarse-grained flow field (FlowField) as CSV and as VTK XML ImageData (.vti).
//
// Atom ids and types: grain k of the snapshot is id k+1, type 1 (mobile) or 3 (fixed floor
// grain); slider disk d is id N+d+1 (N grains), type 2. A contact's j < 0 (slider disk -1-j) is
// written as that disk's id. The dumps are in SI (LAMMPS `units si`: m, m/s, rad/s, N) unless
// DumpOptions::millimetres (mm, mm/s, rad/s, N). Numbers are written in the shortest form that
// reads back to the same double, so a dump read back gives the snapshot's values exactly (SI).
// The 2D bed is the plane z = 0: z = vz = 0, and the box is one largest radius thick in z.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "physics/analysis/coarse_grain.h"
#include "physics/snapshot/snapshot.h"

namespace ss {

class RecordingReader;

struct ExportError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct DumpOptions {
  bool millimetres = false;       // lengths in mm and velocities in mm/s instead of SI
  bool ovito_bond_columns = true; // dump local ids named ParticleIdentifiers.A/.B (OVITO maps them
                                  // to the bond topology by itself); false: named i and j
  bool write_time = false;        // also "ITEM: TIME" (the frame's time in s) before TIMESTEP, as
                                  // LAMMPS's dump_modify time yes does
  // Box bounds in metres; when xlo >= xhi (the default) the box is the particles' extent
  // (centre +- radius, grains and slider disks), the same for both dumps of a frame.
  double xlo_m = 0, xhi_m = 0, ylo_m = 0, yhi_m = 0;
};

constexpr int kLammpsTypeGrain = 1;
constexpr int kLammpsTypeSliderDisk = 2;
constexpr int kLammpsTypeFloorGrain = 3;

// The dump id of snapshot index `i` (a grain >= 0, or -1-d for slider disk d). Throws
// ExportError when it names no grain or disk of the frame.
int64_t lammps_id(const FrameSnapshot& f, int32_t i);

// One frame, appended to `os` (call once per frame for a trajectory). Throw ExportError for a
// snapshot that is inconsistent (grain arrays of different lengths, a contact naming no grain).
void write_lammps_dump(std::ostream& os, const FrameSnapshot& f, const DumpOptions& opt = {});
void write_lammps_dump_local(std::ostream& os, const FrameSnapshot& f, const DumpOptions& opt = {});

// One row per contact: i,j,j_is_slider,fn_N,ft_N,nx,ny,fx_N,fy_N,branch_mm,overlap_mm,
// contact_x_mm,contact_y_mm. i and j are snapshot indices (j < 0: slider disk -1-j); n is the unit
// normal from j to i; (fx, fy) = fn n + ft t with t = (-ny, nx) is the force of j on i; branch is
// the distance between the two centres, overlap = r_i + r_j - branch, and the contact point is
// c_i - (r_i - overlap/2) n.
void write_contacts_csv(std::ostream& os, const FrameSnapshot& f);

// The same to files (written to path.tmp, then renamed). Throw ExportError naming the file.
void write_contacts_csv_file(const std::string& path, const FrameSnapshot& f);
void write_lammps_files(const std::string& dump_path, const std::string& local_path, const FrameSnapshot& f,
                        const DumpOptions& opt = {});
// Frames first, first+stride, ... < last of a recording as one dump trajectory and one dump local
// trajectory (either path may be empty to skip it). Returns the number of frames written.
// Throws RecordingError for a frame that cannot be read, ExportError for a file.
size_t export_lammps(const RecordingReader& rec, size_t first, size_t last, size_t stride,
                     const std::string& dump_path, const std::string& local_path, const DumpOptions& opt = {});

// VTK XML PolyData of one frame (ASCII). Point data: radius, velocity (3 components, z = 0), id
// (the dump's atom id), type (the dump's atom type), omega (rad/s), force (3 components: the sum
// of the contact forces on the grain, or the grains' force on a slider disk, N). Cells: N + D
// vertices (one per point, in order), then one line per contact; cell data fn_N, ft_N (0 on the
// vertices) and contact (0 on a vertex, 1 on a contact line), so that a threshold on contact
// separates the two. Lengths and velocities in SI, or mm and mm/s with opt.millimetres.
void write_vtk_polydata(std::ostream& os, const FrameSnapshot& f, const DumpOptions& opt = {});
// A ParaView collection (.pvd) of files: one DataSet per file with its time in s. Paths as given
// (relative to the .pvd's folder, which is how ParaView resolves them).
struct VtkCollectionEntry {
  double time_s = 0;
  std::string file;
};
void write_vtk_collection(std::ostream& os, const std::vector<VtkCollectionEntry>& entries);

// The flow field with its vorticity (one value per node, NaN where undefined; see
// physics/analysis/vortex.h) as CSV: x_mm,y_mm,vx_mm_s,vy_mm_s,packing_fraction,samples,
// vorticity_1_s, one row per node, x fastest; the velocity and vorticity cells are empty at a
// masked node. x is relative to the slider's plate middle, y as the field has it (FlowFieldParams).
void write_flow_csv(std::ostream& os, const FlowField& flow, const std::vector<double>& vorticity);
// ... as VTK XML ImageData (ASCII): Origin and Spacing in mm; point data velocity_mm_s (3
// components), packing_fraction, samples, vorticity_1_s and valid (1, or 0 at a masked node,
// where velocity and vorticity are written as 0).
void write_flow_vti(std::ostream& os, const FlowField& flow, const std::vector<double>& vorticity);

}  // namespace ss
