#include "physics/io/export.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>

#include "physics/io/atomic_file.h"
#include "physics/io/recording.h"

namespace ss {

namespace {

// Shortest text that reads back to the same double (std::to_chars round trip).
void num(std::string& s, double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

void inum(std::string& s, int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

void check_grains(const FrameSnapshot& f) {
  const size_t n = f.x_m.size();
  if (f.y_m.size() != n || f.r_m.size() != n || f.vx_m_s.size() != n || f.vy_m_s.size() != n ||
      f.omega_rad_s.size() != n || f.fixed.size() != n)
    throw ExportError("frame at step " + std::to_string(f.step) + ": the grain arrays differ in length");
}

struct Centre {
  double x, y, r;
};

Centre centre_of(const FrameSnapshot& f, int32_t i) {
  if (i >= 0) {
    if (static_cast<size_t>(i) >= f.x_m.size())
      throw ExportError("frame at step " + std::to_string(f.step) + ": a contact names grain " + std::to_string(i) +
                        " of " + std::to_string(f.x_m.size()));
    return {f.x_m[i], f.y_m[i], f.r_m[i]};
  }
  const int64_t d = -1 - static_cast<int64_t>(i);
  if (static_cast<size_t>(d) >= f.tool_disks.size())
    throw ExportError("frame at step " + std::to_string(f.step) + ": a contact names slider disk " + std::to_string(d) +
                      " of " + std::to_string(f.tool_disks.size()));
  const SnapshotToolDisk& s = f.tool_disks[static_cast<size_t>(d)];
  return {s.x_m, s.y_m, s.r_m};
}

struct Box {
  double xlo, xhi, ylo, yhi, zlo, zhi;
};

Box box_of(const FrameSnapshot& f, const DumpOptions& o) {
  double rmax = 0;
  for (double r : f.r_m) rmax = std::max(rmax, r);
  for (const auto& d : f.tool_disks) rmax = std::max(rmax, d.r_m);
  if (rmax <= 0) rmax = 0.5 * f.mean_diameter_m;
  Box b{o.xlo_m, o.xhi_m, o.ylo_m, o.yhi_m, -rmax, rmax};
  if (!(o.xlo_m < o.xhi_m) || !(o.ylo_m < o.yhi_m)) {
    const double inf = std::numeric_limits<double>::infinity();
    double xlo = inf, xhi = -inf, ylo = inf, yhi = -inf;
    auto take = [&](double x, double y, double r) {
      if (!std::isfinite(x) || !std::isfinite(y)) return;
      xlo = std::min(xlo, x - r);
      xhi = std::max(xhi, x + r);
      ylo = std::min(ylo, y - r);
      yhi = std::max(yhi, y + r);
    };
    for (size_t k = 0; k < f.x_m.size(); ++k) take(f.x_m[k], f.y_m[k], f.r_m[k]);
    for (const auto& d : f.tool_disks) take(d.x_m, d.y_m, d.r_m);
    if (!(xlo <= xhi)) {  // no particles
      xlo = ylo = 0;
      xhi = yhi = 2 * rmax;
    }
    if (!(o.xlo_m < o.xhi_m)) {
      b.xlo = xlo;
      b.xhi = xhi;
    }
    if (!(o.ylo_m < o.yhi_m)) {
      b.ylo = ylo;
      b.yhi = yhi;
    }
  }
  return b;
}

void header(std::string& s, const FrameSnapshot& f, const DumpOptions& o, const char* count_item, size_t count) {
  if (o.write_time) {
    s += "ITEM: TIME\n";
    num(s, f.time_s);
    s += '\n';
  }
  s += "ITEM: TIMESTEP\n";
  s += std::to_string(f.step);
  s += "\nITEM: NUMBER OF ";
  s += count_item;
  s += '\n';
  s += std::to_string(count);
  s += "\nITEM: BOX BOUNDS ff ff pp\n";
  const double L = o.millimetres ? 1e3 : 1.0;
  const Box b = box_of(f, o);
  const double lo[3] = {b.xlo, b.ylo, b.zlo}, hi[3] = {b.xhi, b.yhi, b.zhi};
  for (int a = 0; a < 3; ++a) {
    num(s, lo[a] * L);
    s += ' ';
    num(s, hi[a] * L);
    s += '\n';
  }
}

void emit(std::ostream& os, const std::string& s) {
  os.write(s.data(), static_cast<std::streamsize>(s.size()));
}

// Writes `text` through a temporary file renamed over path (physics/io/atomic_file.h).
void write_file(const std::string& path, const std::string& text) {
  try {
    write_file_atomic(path, text);
  } catch (const AtomicWriteError& e) {
    throw ExportError(path + ": cannot write: " + std::strerror(e.err));
  }
}

std::string dump_text(const FrameSnapshot& f, const DumpOptions& o) {
  check_grains(f);
  const size_t n = f.x_m.size(), nd = f.tool_disks.size();
  std::string s;
  s.reserve(128 + (n + nd) * 160);
  header(s, f, o, "ATOMS", n + nd);
  s += "ITEM: ATOMS id type x y z vx vy vz radius omegaz\n";
  const double L = o.millimetres ? 1e3 : 1.0;
  auto row = [&](int64_t id, int type, double x, double y, double vx, double vy, double r, double w) {
    inum(s, id);
    s += ' ';
    inum(s, type);
    s += ' ';
    num(s, x * L);
    s += ' ';
    num(s, y * L);
    s += " 0 ";
    num(s, vx * L);
    s += ' ';
    num(s, vy * L);
    s += " 0 ";
    num(s, r * L);
    s += ' ';
    num(s, w);
    s += '\n';
  };
  for (size_t k = 0; k < n; ++k)
    row(static_cast<int64_t>(k) + 1, f.fixed[k] ? kLammpsTypeFloorGrain : kLammpsTypeGrain, f.x_m[k], f.y_m[k],
        f.vx_m_s[k], f.vy_m_s[k], f.r_m[k], f.omega_rad_s[k]);
  // A slider disk moves with the rigid slider: v = v_slider + omega x (c - c_slider).
  for (size_t d = 0; d < nd; ++d) {
    const SnapshotToolDisk& sd = f.tool_disks[d];
    const double rx = sd.x_m - f.tool_x_m, ry = sd.y_m - f.tool_y_m;
    row(static_cast<int64_t>(n + d) + 1, kLammpsTypeSliderDisk, sd.x_m, sd.y_m,
        f.tool_vx_m_s - f.tool_omega_rad_s * ry, f.tool_vy_m_s + f.tool_omega_rad_s * rx, sd.r_m,
        f.tool_omega_rad_s);
  }
  return s;
}

struct ContactGeometry {
  double fx, fy, branch, overlap, cx, cy;
};

ContactGeometry geometry(const FrameSnapshot& f, const SnapshotContact& c) {
  const Centre a = centre_of(f, c.i), b = centre_of(f, c.j);
  ContactGeometry g;
  g.fx = c.fn_N * c.nx - c.ft_N * c.ny;
  g.fy = c.fn_N * c.ny + c.ft_N * c.nx;
  g.branch = std::hypot(a.x - b.x, a.y - b.y);
  g.overlap = a.r + b.r - g.branch;
  g.cx = a.x - (a.r - 0.5 * g.overlap) * c.nx;
  g.cy = a.y - (a.r - 0.5 * g.overlap) * c.ny;
  return g;
}

std::string local_text(const FrameSnapshot& f, const DumpOptions& o) {
  check_grains(f);
  std::string s;
  s.reserve(128 + f.contacts.size() * 200);
  header(s, f, o, "ENTRIES", f.contacts.size());
  s += o.ovito_bond_columns ? "ITEM: ENTRIES ParticleIdentifiers.A ParticleIdentifiers.B" : "ITEM: ENTRIES i j";
  s += " fn ft nx ny fx fy branch overlap\n";
  const double L = o.millimetres ? 1e3 : 1.0;
  for (const SnapshotContact& c : f.contacts) {
    const ContactGeometry g = geometry(f, c);
    inum(s, lammps_id(f, c.i));
    s += ' ';
    inum(s, lammps_id(f, c.j));
    for (double v : {c.fn_N, c.ft_N, c.nx, c.ny, g.fx, g.fy}) {
      s += ' ';
      num(s, v);
    }
    s += ' ';
    num(s, g.branch * L);
    s += ' ';
    num(s, g.overlap * L);
    s += '\n';
  }
  return s;
}

std::string csv_text(const FrameSnapshot& f) {
  check_grains(f);
  std::string s = "i,j,j_is_slider,fn_N,ft_N,nx,ny,fx_N,fy_N,branch_mm,overlap_mm,contact_x_mm,contact_y_mm\n";
  s.reserve(s.size() + f.contacts.size() * 220);
  for (const SnapshotContact& c : f.contacts) {
    const ContactGeometry g = geometry(f, c);
    inum(s, c.i);
    s += ',';
    inum(s, c.j);
    s += c.j < 0 ? ",1" : ",0";
    for (double v : {c.fn_N, c.ft_N, c.nx, c.ny, g.fx, g.fy, g.branch * 1e3, g.overlap * 1e3, g.cx * 1e3, g.cy * 1e3}) {
      s += ',';
      num(s, v);
    }
    s += '\n';
  }
  return s;
}

// ---- VTK XML

// One DataArray of `count` tuples, values given by get(k, c) for component c.
template <class Get>
void vtk_array(std::string& s, const char* type, const char* name, int comps, size_t count, Get get) {
  s += "        <DataArray type=\"";
  s += type;
  s += "\" Name=\"";
  s += name;
  s += "\" NumberOfComponents=\"";
  s += std::to_string(comps);
  s += "\" format=\"ascii\">\n";
  for (size_t k = 0; k < count; ++k) {
    for (int c = 0; c < comps; ++c) {
      s += c ? " " : "          ";
      num(s, get(k, c));
    }
    s += '\n';
  }
  s += "        </DataArray>\n";
}

template <class Get>
void vtk_int_array(std::string& s, const char* type, const char* name, size_t count, Get get) {
  s += "        <DataArray type=\"";
  s += type;
  s += "\" Name=\"";
  s += name;
  s += "\" format=\"ascii\">\n";
  for (size_t k = 0; k < count; ++k) {
    s += (k % 16) ? " " : (k ? "\n          " : "          ");
    inum(s, get(k));
  }
  s += "\n        </DataArray>\n";
}

std::string vtp_text(const FrameSnapshot& f, const DumpOptions& o) {
  check_grains(f);
  const size_t n = f.x_m.size(), nd = f.tool_disks.size(), np = n + nd, m = f.contacts.size();
  const double L = o.millimetres ? 1e3 : 1.0;
  // per point: x, y, r, vx, vy, omega, fx, fy
  std::vector<double> px(np), py(np), pr(np), pvx(np), pvy(np), pw(np), pfx(np, 0.0), pfy(np, 0.0);
  for (size_t k = 0; k < n; ++k) {
    px[k] = f.x_m[k]; py[k] = f.y_m[k]; pr[k] = f.r_m[k];
    pvx[k] = f.vx_m_s[k]; pvy[k] = f.vy_m_s[k]; pw[k] = f.omega_rad_s[k];
  }
  for (size_t d = 0; d < nd; ++d) {
    const SnapshotToolDisk& sd = f.tool_disks[d];
    const double rx = sd.x_m - f.tool_x_m, ry = sd.y_m - f.tool_y_m;
    const size_t k = n + d;
    px[k] = sd.x_m; py[k] = sd.y_m; pr[k] = sd.r_m;
    pvx[k] = f.tool_vx_m_s - f.tool_omega_rad_s * ry;
    pvy[k] = f.tool_vy_m_s + f.tool_omega_rad_s * rx;
    pw[k] = f.tool_omega_rad_s;
    pfx[k] = sd.fx_N; pfy[k] = sd.fy_N;  // the recorded force of the grains on the disk
  }
  std::vector<size_t> ends(2 * m);
  for (size_t c = 0; c < m; ++c) {
    const SnapshotContact& ct = f.contacts[c];
    const ContactGeometry g = geometry(f, ct);  // range-checks both ends
    const size_t i = static_cast<size_t>(ct.i);
    const size_t j = ct.j >= 0 ? static_cast<size_t>(ct.j) : n + static_cast<size_t>(-1 - static_cast<int64_t>(ct.j));
    ends[2 * c] = i;
    ends[2 * c + 1] = j;
    pfx[i] += g.fx; pfy[i] += g.fy;
    if (ct.j >= 0) { pfx[j] -= g.fx; pfy[j] -= g.fy; }  // a disk's force is the recorded one
  }
  std::string s;
  s.reserve(1024 + np * 220 + m * 80);
  s += "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  s += "  <PolyData>\n    <Piece NumberOfPoints=\"" + std::to_string(np) + "\" NumberOfVerts=\"" + std::to_string(np) +
       "\" NumberOfLines=\"" + std::to_string(m) + "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  s += "      <Points>\n";
  vtk_array(s, "Float64", "position", 3, np, [&](size_t k, int c) { return c == 0 ? px[k] * L : c == 1 ? py[k] * L : 0.0; });
  s += "      </Points>\n      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  vtk_array(s, "Float64", "radius", 1, np, [&](size_t k, int) { return pr[k] * L; });
  vtk_array(s, "Float64", "velocity", 3, np, [&](size_t k, int c) { return c == 0 ? pvx[k] * L : c == 1 ? pvy[k] * L : 0.0; });
  vtk_int_array(s, "Int64", "id", np, [&](size_t k) { return static_cast<int64_t>(k) + 1; });
  vtk_int_array(s, "UInt8", "type", np, [&](size_t k) {
    return k >= n ? kLammpsTypeSliderDisk : f.fixed[k] ? kLammpsTypeFloorGrain : kLammpsTypeGrain;
  });
  vtk_array(s, "Float64", "omega", 1, np, [&](size_t k, int) { return pw[k]; });
  vtk_array(s, "Float64", "force", 3, np, [&](size_t k, int c) { return c == 0 ? pfx[k] : c == 1 ? pfy[k] : 0.0; });
  s += "      </PointData>\n      <CellData Scalars=\"fn_N\">\n";
  const size_t nc = np + m;
  auto contact_of = [&](size_t k) -> const SnapshotContact* { return k < np ? nullptr : &f.contacts[k - np]; };
  vtk_array(s, "Float64", "fn_N", 1, nc, [&](size_t k, int) { const auto* c = contact_of(k); return c ? c->fn_N : 0.0; });
  vtk_array(s, "Float64", "ft_N", 1, nc, [&](size_t k, int) { const auto* c = contact_of(k); return c ? c->ft_N : 0.0; });
  vtk_int_array(s, "UInt8", "contact", nc, [&](size_t k) { return k < np ? 0 : 1; });
  s += "      </CellData>\n      <Verts>\n";
  vtk_int_array(s, "Int64", "connectivity", np, [](size_t k) { return static_cast<int64_t>(k); });
  vtk_int_array(s, "Int64", "offsets", np, [](size_t k) { return static_cast<int64_t>(k) + 1; });
  s += "      </Verts>\n      <Lines>\n";
  vtk_int_array(s, "Int64", "connectivity", 2 * m, [&](size_t k) { return static_cast<int64_t>(ends[k]); });
  vtk_int_array(s, "Int64", "offsets", m, [](size_t k) { return 2 * static_cast<int64_t>(k) + 2; });
  s += "      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  return s;
}

std::string xml_escape(const std::string& t) {
  std::string o;
  for (char c : t) {
    if (c == '&') o += "&amp;";
    else if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

}  // namespace

void write_vtk_polydata(std::ostream& os, const FrameSnapshot& f, const DumpOptions& opt) { emit(os, vtp_text(f, opt)); }

void write_vtk_collection(std::ostream& os, const std::vector<VtkCollectionEntry>& entries) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (const auto& e : entries) {
    s += "    <DataSet timestep=\"";
    num(s, e.time_s);
    s += "\" group=\"\" part=\"0\" file=\"" + xml_escape(e.file) + "\"/>\n";
  }
  s += "  </Collection>\n</VTKFile>\n";
  emit(os, s);
}

void write_flow_csv(std::ostream& os, const FlowField& flow, const std::vector<double>& w) {
  const GridField g = flow.velocity_grid();
  std::string s = "x_mm,y_mm,vx_mm_s,vy_mm_s,packing_fraction,samples,vorticity_1_s\n";
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const size_t q = g.index(i, j);
      num(s, flow.node_x(i) * 1e3);
      s += ',';
      num(s, flow.node_y(j) * 1e3);
      s += ',';
      if (g.valid[q]) {
        num(s, g.vx[q] * 1e3);
        s += ',';
        num(s, g.vy[q] * 1e3);
      } else {
        s += ',';
      }
      s += ',';
      num(s, flow.density(i, j));
      s += ',';
      num(s, flow.samples(i, j));
      s += ',';
      if (g.valid[q] && q < w.size() && std::isfinite(w[q])) num(s, w[q]);
      s += '\n';
    }
  emit(os, s);
}

void write_flow_vti(std::ostream& os, const FlowField& flow, const std::vector<double>& w) {
  const GridField g = flow.velocity_grid();
  const size_t n = g.vx.size();
  const std::string ext = "0 " + std::to_string(g.nx - 1) + " 0 " + std::to_string(g.ny - 1) + " 0 0";
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  s += "  <ImageData WholeExtent=\"" + ext + "\" Origin=\"";
  num(s, g.x0_m * 1e3);
  s += ' ';
  num(s, g.y0_m * 1e3);
  s += " 0\" Spacing=\"";
  num(s, g.dx_m * 1e3);
  s += ' ';
  num(s, g.dx_m * 1e3);
  s += " 1\">\n    <Piece Extent=\"" + ext + "\">\n      <PointData Scalars=\"vorticity_1_s\" Vectors=\"velocity_mm_s\">\n";
  auto ok = [&](size_t q) { return g.valid[q] != 0; };
  vtk_array(s, "Float64", "velocity_mm_s", 3, n, [&](size_t q, int c) {
    return !ok(q) || c == 2 ? 0.0 : (c == 0 ? g.vx[q] : g.vy[q]) * 1e3;
  });
  vtk_array(s, "Float64", "packing_fraction", 1, n, [&](size_t q, int) { return flow.density(int(q % g.nx), int(q / g.nx)); });
  vtk_array(s, "Float64", "samples", 1, n, [&](size_t q, int) { return flow.samples(int(q % g.nx), int(q / g.nx)); });
  vtk_array(s, "Float64", "vorticity_1_s", 1, n, [&](size_t q, int) {
    return ok(q) && q < w.size() && std::isfinite(w[q]) ? w[q] : 0.0;
  });
  vtk_int_array(s, "UInt8", "valid", n, [&](size_t q) { return ok(q) ? 1 : 0; });
  s += "      </PointData>\n      <CellData>\n      </CellData>\n    </Piece>\n  </ImageData>\n</VTKFile>\n";
  emit(os, s);
}

int64_t lammps_id(const FrameSnapshot& f, int32_t i) {
  (void)centre_of(f, i);  // range check
  if (i >= 0) return static_cast<int64_t>(i) + 1;
  return static_cast<int64_t>(f.x_m.size()) + (-1 - static_cast<int64_t>(i)) + 1;
}

void write_lammps_dump(std::ostream& os, const FrameSnapshot& f, const DumpOptions& opt) { emit(os, dump_text(f, opt)); }

void write_lammps_dump_local(std::ostream& os, const FrameSnapshot& f, const DumpOptions& opt) {
  emit(os, local_text(f, opt));
}

void write_contacts_csv(std::ostream& os, const FrameSnapshot& f) { emit(os, csv_text(f)); }

void write_contacts_csv_file(const std::string& path, const FrameSnapshot& f) { write_file(path, csv_text(f)); }

void write_lammps_files(const std::string& dump_path, const std::string& local_path, const FrameSnapshot& f,
                        const DumpOptions& opt) {
  if (!dump_path.empty()) write_file(dump_path, dump_text(f, opt));
  if (!local_path.empty()) write_file(local_path, local_text(f, opt));
}

size_t export_lammps(const RecordingReader& rec, size_t first, size_t last, size_t stride, const std::string& dump_path,
                     const std::string& local_path, const DumpOptions& opt) {
  if (stride == 0) throw ExportError(rec.path() + ": export stride 0");
  last = std::min(last, rec.frames());
  struct Out {
    std::string path, tmp;
    std::ofstream os;
  };
  Out outs[2];
  const std::string* paths[2] = {&dump_path, &local_path};
  for (int k = 0; k < 2; ++k) {
    if (paths[k]->empty()) continue;
    outs[k].path = *paths[k];
    outs[k].tmp = *paths[k] + ".tmp";
    outs[k].os.open(outs[k].tmp, std::ios::binary | std::ios::trunc);
    if (!outs[k].os) throw ExportError(outs[k].path + ": cannot write: " + std::strerror(errno));
  }
  auto abandon = [&] {
    for (auto& o : outs)
      if (!o.tmp.empty()) {
        o.os.close();
        std::remove(o.tmp.c_str());
      }
  };
  size_t written = 0;
  try {
    for (size_t k = first; k < last; k += stride) {
      const FrameSnapshot f = rec.read(k);
      if (outs[0].os.is_open()) emit(outs[0].os, dump_text(f, opt));
      if (outs[1].os.is_open()) emit(outs[1].os, local_text(f, opt));
      for (auto& o : outs)
        if (o.os.is_open() && !o.os) throw ExportError(o.path + ": cannot write: " + std::strerror(errno));
      ++written;
    }
    for (auto& o : outs) {
      if (!o.os.is_open()) continue;
      o.os.close();
      if (!o.os) throw ExportError(o.path + ": cannot write: " + std::strerror(errno));
      if (std::rename(o.tmp.c_str(), o.path.c_str()) != 0) throw ExportError(o.path + ": cannot write: " + std::strerror(errno));
      o.tmp.clear();
    }
  } catch (...) {
    abandon();
    throw;
  }
  return written;
}

}  // namespace ss
