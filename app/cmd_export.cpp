// sandslider export RECORDING [--frame N | --frames a:b:step] [--format dump|dump-local|contacts-csv|vtk]
//                   [--mm] [--time] --out FILE
// Frames of a recording for the tools physicists already use (physics/io/export.h,
// docs/recording.md "Export"): a LAMMPS dump of the grains and slider disks, a LAMMPS dump local of
// the contacts with their forces (OVITO opens both), one frame's contacts as CSV, or VTK PolyData
// files of grains and contacts with a .pvd collection (ParaView). A range writes one multi-frame
// dump (a trajectory), or one .vtp per frame.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

#include "app/commands.h"
#include "app/common.h"
#include "app/replay.h"
#include "physics/io/export.h"

namespace fs = std::filesystem;

namespace ss::app {

namespace {

// One frame as NAME_NNNNN.vtp in dir (NNNNN: the recording's frame index), atomically; its entry
// of the collection, with the path relative to the .pvd's folder.
VtkCollectionEntry write_vtk_frame(const fs::path& dir, const std::string& stem, size_t k, const FrameSnapshot& f,
                                   const DumpOptions& opt) {
  char name[64];
  std::snprintf(name, sizeof name, "_%05zu.vtp", k);
  const std::string file = stem + name;
  std::ostringstream os;
  write_vtk_polydata(os, f, opt);
  try {
    write_text_atomic((dir / file).string(), os.str());
  } catch (const std::runtime_error& e) {
    throw ExportError(e.what());
  }
  return {f.time_s, file};
}

struct ExportArgs {
  std::string recording, frame, frames, format = "dump", out;
  bool mm = false, time = false, quiet = false;
};

void run_export(const ExportArgs& a) {
  if (a.format != "dump" && a.format != "dump-local" && a.format != "contacts-csv" && a.format != "vtk")
    fail(kUsage, "--format " + a.format +
                     ": one of dump (grains and slider disks), dump-local (contacts), contacts-csv, vtk (ParaView)");
  const bool vtk = a.format == "vtk";
  if (vtk && fs::path(a.out).extension() != ".pvd")
    fail(kUsage, "--out " + a.out + ": --format vtk writes a collection FILE.pvd (and one FILE_NNNNN.vtp per frame beside it)");
  if (!a.frame.empty() && !a.frames.empty()) fail(kUsage, "export: give --frame N or --frames a:b:step, not both");
  auto rec_ptr = open_recording(a.recording, "export");
  const RecordingReader& rec = *rec_ptr;
  FrameRange range;
  FrameSelection sel;
  const std::string spec = !a.frame.empty() ? a.frame : a.frames;
  try {
    if (!a.frame.empty()) {
      range = parse_frame_range(a.frame, "--frame");
      if (a.frame.find(':') != std::string::npos)
        throw std::invalid_argument("--frame " + a.frame + ": one frame index (use --frames for a range)");
    } else if (!a.frames.empty()) {
      range = parse_frame_range(a.frames);
    }
    sel = select_frames(rec, range);
  } catch (const std::invalid_argument& e) {
    // a value mistake on the command line exits 1 (kUsage); a recording without frames is bad input
    fail(rec.frames() == 0 ? kBadInput : kUsage, e.what());
  }
  const size_t asked = sel.frames.size() + sel.missing;
  if (a.format == "contacts-csv" && asked != 1)
    fail(kUsage, "--format contacts-csv writes one frame: give --frame N (" +
                        (spec.empty() ? std::string("no --frame given") : spec + " gives " + std::to_string(asked)) + ")");
  const fs::path parent = fs::path(a.out).parent_path();
  if (!parent.empty() && !fs::is_directory(parent)) fail(kOutput, a.out + ": cannot write: no folder " + parent.string());

  DumpOptions opt;
  opt.millimetres = a.mm;
  opt.write_time = a.time;
  std::vector<std::string> lost;
  size_t written = 0;
  const std::string tmp = a.out + ".tmp";
  std::ofstream os;
  // vtk: one .vtp per frame beside the .pvd, named by the recording's frame index
  std::vector<VtkCollectionEntry> series;
  const fs::path vtk_dir = parent.empty() ? fs::path(".") : parent;
  const std::string vtk_stem = fs::path(a.out).stem().string();
  if (a.format != "contacts-csv" && !vtk) {
    os.open(tmp, std::ios::binary | std::ios::trunc);
    if (!os) fail(kOutput, a.out + ": cannot write: " + std::strerror(errno));
  }
  Progress prog("export", a.quiet);
  for (size_t i = 0; i < sel.frames.size(); ++i) {
    const size_t k = sel.frames[i];
    FrameSnapshot f;
    try {
      f = rec.read(k);
    } catch (const RecordingError& e) {
      lost.push_back(e.what());
      continue;
    }
    try {
      if (a.format == "dump") write_lammps_dump(os, f, opt);
      else if (a.format == "dump-local") write_lammps_dump_local(os, f, opt);
      else if (vtk) series.push_back(write_vtk_frame(vtk_dir, vtk_stem, k, f, opt));
      else write_contacts_csv_file(a.out, f);
    } catch (const ExportError& e) {
      os.close();
      std::remove(tmp.c_str());
      fail(kOutput, e.what());
    }
    if (os.is_open() && !os) {
      const int err = errno;
      os.close();
      std::remove(tmp.c_str());
      fail(kOutput, a.out + ": cannot write: " + std::strerror(err));
    }
    ++written;
    prog.update(double(i + 1) / double(sel.frames.size()), "frame " + std::to_string(k));
  }
  if (vtk && written > 0) {
    std::ostringstream pvd;
    write_vtk_collection(pvd, series);
    try {
      write_text_atomic(a.out, pvd.str());
    } catch (const std::exception& e) {
      fail(kOutput, e.what());
    }
  }
  if (os.is_open()) {
    os.close();
    if (!os || written == 0 || std::rename(tmp.c_str(), a.out.c_str()) != 0) {
      const int err = errno;
      std::remove(tmp.c_str());
      if (written > 0) fail(kOutput, a.out + ": cannot write: " + std::strerror(err));
    }
  }
  if (written > 0)
    std::printf("export: %zu frame%s (%s) of %s as %s%s into %s\n", written, written == 1 ? "" : "s",
                spec.empty() ? "all" : spec.c_str(), rec.path().c_str(), a.format.c_str(),
                a.format == "contacts-csv" ? "" : (a.mm ? " (mm, mm/s)" : " (SI)"),
                vtk ? (a.out + " (and " + std::to_string(written) + " .vtp files beside it)").c_str() : a.out.c_str());
  std::fflush(stdout);
  if (!lost.empty() || sel.missing > 0) {
    std::string msg = rec.path() + ": " + std::to_string(lost.size() + sel.missing) + " of the frames asked for (" +
                      (spec.empty() ? std::string("all") : spec) + ") could not be exported";
    for (const auto& l : lost) msg += "; " + l;
    if (sel.missing > 0) msg += "; " + std::to_string(sel.missing) + (sel.missing == 1 ? " is" : " are") + " past the damage: " + rec.damage();
    msg += "; " + std::to_string(written) + " written" + (written > 0 ? " into " + a.out : std::string());
    fail(kBadInput, msg);
  }
}

}  // namespace

void add_export_command(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* c = app.add_subcommand(
      "export",
      "Export frames of a recording: LAMMPS dump (grains), dump local (contacts; OVITO opens both), contacts CSV, "
      "VTK PolyData + .pvd (ParaView)");
  c->add_option("recording", args->recording, "a recording (recording.ssrec, written by run)")->required();
  c->add_option("--out,-o", args->out,
                "the file to write (a range: one multi-frame dump); vtk: FILE.pvd, with FILE_NNNNN.vtp per frame beside it")
      ->required();
  c->add_option("--frame", args->frame, "one frame index N");
  c->add_option("--frames", args->frames, "N, a:b or a:b:step: frames a, a+step, ... before b (default: all)");
  c->add_option("--format", args->format,
                "dump (default), dump-local, contacts-csv (one frame, mm and N) or vtk (grains and contacts, ParaView)");
  c->add_flag("--mm", args->mm, "dumps and vtk in mm and mm/s instead of SI (forces stay N, angular velocities rad/s)");
  c->add_flag("--time", args->time, "dumps: also ITEM: TIME (s) before each TIMESTEP (LAMMPS dump_modify time yes)");
  c->add_flag("--quiet,-q", args->quiet, "no progress on stderr");
  c->callback([args] { run_export(*args); });
}

}  // namespace ss::app
