#include "physics/io/state_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <vector>

#include "physics/io/atomic_file.h"
#include "physics/io/file_read.h"
#include "physics/io/printable.h"
#include "physics/engine/world.h"

namespace ss {

namespace {

const char kMagic[16] = {'S', 'A', 'N', 'D', 'S', 'L', 'I', 'D', 'E', 'R', '-', 'S', 'T', 'A', 'T', 'E'};


uint32_t tag_of(const char* t) {
  uint32_t v;
  std::memcpy(&v, t, 4);
  return v;
}

// A wall history entry as stored (plain data, so that it can be copied byte for byte).
struct WallEntry {
  uint32_t i = 0, pad = 0;
  DiskHistory h;
};
// A pair history as stored.
struct DiskPair {
  uint32_t i, j;
  DiskHistory h;
};
static_assert(sizeof(WallEntry) == 48 && sizeof(DiskPair) == 48, "the stored records are 48 bytes");

struct Writer {
  std::string buf;
  template <class T>
  void put(const T& v) {
    buf.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void put_vec(const std::vector<T>& v) {
    put<uint64_t>(v.size());
    buf.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
};

struct Reader {
  const std::string& buf;
  size_t pos = 0;
  const std::string& file;
  std::string section;
  size_t base = 0;
  [[noreturn]] void fail(const std::string& what) const {
    throw StateFileError(file + ": " + what + " in section " + section + " at byte " + std::to_string(base + pos));
  }
  template <class T>
  T get() {
    if (pos + sizeof(T) > buf.size()) fail("unexpected end of data");
    T v;
    std::memcpy(&v, buf.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> get_vec(size_t expect) {
    const uint64_t n = get<uint64_t>();
    if (n != expect) fail("array length " + std::to_string(n) + " where " + std::to_string(expect) + " was expected");
    if (n > (buf.size() - pos) / sizeof(T)) fail("unexpected end of data (array of " + std::to_string(n) + ")");
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), buf.data() + pos, n * sizeof(T));  // (v.data() may be null when n = 0)
    pos += n * sizeof(T);
    return v;
  }
};

// A state file is loaded whole into memory: one larger than the machine's memory (or a device,
// a FIFO, a folder) is refused before anything is allocated for it.
std::string read_file(const std::string& path) {
  const uint64_t mem = machine_memory_bytes();
  try {
    return read_input_file(path, "state file", mem ? mem / 2 : UINT64_MAX);
  } catch (const FileReadError& e) {
    throw StateFileError(e.what());
  }
}

bool finite_all(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

nlohmann::json parse_header(const std::string& buf, const std::string& path, size_t& pos) {
  if (buf.size() >= 16 && std::memcmp(buf.data(), kMagic, 16) == 0 && buf.size() < 24)
    throw StateFileError(path + ": truncated: " + std::to_string(buf.size()) + " bytes, the state file's header needs 24");
  if (buf.size() < 24 || std::memcmp(buf.data(), kMagic, 16) != 0)
    throw StateFileError(path + ": not a sandslider state file (" +
                         (buf.empty() ? std::string("empty") : "no SANDSLIDER-STATE magic at the start") + ")");
  uint32_t version, hlen;
  std::memcpy(&version, buf.data() + 16, 4);
  std::memcpy(&hlen, buf.data() + 20, 4);
  if (version != kStateFormatVersion)
    throw StateFileError(path + ": state file format version " + std::to_string(version) + ", this sandslider reads version " +
                         std::to_string(kStateFormatVersion) + " (it was written by another version of sandslider)");
  if (24 + static_cast<size_t>(hlen) > buf.size())
    throw StateFileError(path + ": truncated: the header of " + std::to_string(hlen) + " bytes runs past the end of the file (" +
                         std::to_string(buf.size()) + " bytes)");
  pos = 24 + hlen;
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(buf.substr(24, hlen));
  } catch (const std::exception& e) {
    throw StateFileError(path + ": corrupted header: " + e.what());
  }
  if (!h.is_object()) throw StateFileError(path + ": corrupted header: not a JSON object");
  if (h.contains("kind") && !h["kind"].is_string()) throw StateFileError(path + ": corrupted header: \"kind\" is not a string");
  return h;
}


// Values a state of this scene can hold; anything else is a damaged file (the checksums only
// say that the bytes are the ones written).
void check_values(const World& w, const GrainState& g, const std::vector<double>& xr, const std::vector<double>& yr,
                  const std::vector<uint8_t>& active, const std::string& path) {
  auto bad = [&](const std::string& what) { throw StateFileError(path + ": impossible values in section GRNS/NREF: " + what); };
  for (auto* v : {&g.x, &g.y, &g.vx, &g.vy, &g.w, &g.fx, &g.fy, &g.tq, &g.r, &g.m, &g.inv_m, &g.inv_I, &xr, &yr})
    if (!finite_all(*v)) bad("a value that is not a finite number");
  const double L = w.scene().bed.length_m;
  // generous bounds (a bed is [0, L] wide and a few mm thick); they keep the cell list finite
  const double xlo = -L, xhi = 2.0 * L, ylim = 1.0;
  const double rmax = 1.000001 * w.r_max();
  for (size_t i = 0; i < g.size(); ++i) {
    if (g.x[i] < xlo || g.x[i] > xhi || xr[i] < xlo || xr[i] > xhi || std::fabs(g.y[i]) > ylim || std::fabs(yr[i]) > ylim)
      bad("grain " + std::to_string(i) + " at (" + std::to_string(g.x[i]) + ", " + std::to_string(g.y[i]) +
          ") m, outside the bed of this scene");
    if (!(g.r[i] > 0) || g.r[i] > rmax)
      bad("grain " + std::to_string(i) + " has radius " + std::to_string(g.r[i]) + " m (this scene's grains: up to " +
          std::to_string(w.r_max()) + " m)");
    if (!(g.m[i] > 0) || g.inv_m[i] < 0 || g.inv_I[i] < 0) bad("grain " + std::to_string(i) + " has a non-positive mass");
    if (g.fixed[i] > 1 || active[i] > 1) bad("grain " + std::to_string(i) + " has a flag that is neither 0 nor 1");
  }
}

}  // namespace

void save_state(const World& w, const std::string& path, const nlohmann::json& header) {
  const GrainState& g = w.grains;
  std::string out(kMagic, 16);
  const std::string hjson = header.dump();
  Writer hw;
  hw.put<uint32_t>(kStateFormatVersion);
  hw.put<uint32_t>(static_cast<uint32_t>(hjson.size()));
  out += hw.buf + hjson;
  auto section = [&](const char* tag, const std::string& payload) {
    Writer s;
    s.put<uint32_t>(tag_of(tag));
    s.put<uint64_t>(payload.size());
    out += s.buf;
    out += payload;
    Writer c;
    c.put<uint64_t>(fnv1a(payload));
    out += c.buf;
  };
  {
    Writer s;
    s.put<uint64_t>(g.size());
    for (auto* v : {&g.x, &g.y, &g.vx, &g.vy, &g.w, &g.fx, &g.fy, &g.tq, &g.r, &g.m, &g.inv_m, &g.inv_I}) s.put_vec(*v);
    s.put_vec(g.fixed);
    section("GRNS", s.buf);
  }
  {
    Writer s;
    s.put_vec(w.neighbors.x_ref);
    s.put_vec(w.neighbors.y_ref);
    s.put_vec(g.active);
    s.put<double>(w.region.xlo);
    s.put<double>(w.region.xhi);
    s.put<double>(w.neighbors.built_region.xlo);
    s.put<double>(w.neighbors.built_region.xhi);
    section("NREF", s.buf);
  }
  std::vector<double> roll[3];  // rolling springs of HIST's records, then of each WALL side's
  {
    Writer s;
    const auto pairs = w.neighbors.touching_pairs();
    using P = DiskPair;
    std::string bytes(pairs.size() * sizeof(P), '\0');
    for (size_t k = 0; k < pairs.size(); ++k) {
      char* at = bytes.data() + k * sizeof(P);
      std::memcpy(at + offsetof(P, i), &pairs[k].i, sizeof(uint32_t));
      std::memcpy(at + offsetof(P, j), &pairs[k].j, sizeof(uint32_t));
      put_history(at + offsetof(P, h), pairs[k].h);
      roll[0].push_back(pairs[k].h.sr);
    }
    s.put<uint64_t>(pairs.size());
    s.buf += bytes;
    section("HIST", s.buf);
  }
  {
    Writer s;
    for (int side = 0; side < 2; ++side) {
      std::vector<std::pair<uint32_t, const PairHistory*>> v;
      for (const auto& [i, h] : w.wall_hist[side]) v.push_back({i, &h});
      std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      std::string bytes(v.size() * sizeof(WallEntry), '\0');
      for (size_t k = 0; k < v.size(); ++k) {
        char* at = bytes.data() + k * sizeof(WallEntry);
        std::memcpy(at + offsetof(WallEntry, i), &v[k].first, sizeof(uint32_t));
        put_history(at + offsetof(WallEntry, h), *v[k].second);
        roll[1 + side].push_back(v[k].second->sr);
      }
      s.put<uint64_t>(v.size());
      s.buf += bytes;
    }
    section("WALL", s.buf);
  }
  // Rolling springs only where one is stretched, so that a scene without rolling resistance
  // writes the same bytes as before the section existed.
  if (std::any_of(std::begin(roll), std::end(roll),
                  [](const auto& v) { return std::any_of(v.begin(), v.end(), [](double x) { return x != 0.0; }); })) {
    Writer s;
    for (const auto& v : roll) s.put_vec(v);
    section("ROLL", s.buf);
  }
  if (!w.tools.empty()) {
    Writer s;
    s.put<uint64_t>(w.tools.size());
    for (const auto& t : w.tools) {
      std::string b;
      t->save(b);
      s.put<uint64_t>(b.size());
      s.buf += b;
    }
    section("TOOL", s.buf);
  }
  {
    Writer s;
    s.put<double>(g.time_s);
    s.put<uint64_t>(g.step);
    section("TIME", s.buf);
  }
  section("END ", "");

  // physics/io/atomic_file.h: a temporary name per process, so that two processes saving one path
  // at once (two runs settling the same bed into one cache, as ctest's parallel tests do; a
  // sweep locks its beds) do not truncate each other's file. The last rename wins, and a bed is
  // the same bytes from either.
  try {
    write_file_atomic(path, out);
  } catch (const AtomicWriteError& e) {
    throw StateWriteError(e.what());
  }
}

nlohmann::json read_state_header(const std::string& path) {
  const std::string buf = read_file(path);
  size_t pos = 0;
  return parse_header(buf, path, pos);
}

nlohmann::json load_state(World& w, const std::string& path) { return load_state_bytes(w, read_file(path), path); }

nlohmann::json load_state_bytes(World& w, const std::string& buf, const std::string& path) {
  size_t pos = 0;
  nlohmann::json header = parse_header(buf, path, pos);
  GrainState g;
  std::vector<NeighborList::SavedPair> pairs;
  std::vector<double> xr, yr;
  std::vector<uint8_t> active;
  double rxlo = 1, rxhi = 0, bxlo = 1, bxhi = 0;
  std::vector<std::string> tool_state;
  std::vector<std::pair<uint32_t, PairHistory>> wall[2];
  bool seen_end = false;
  std::vector<std::string> seen;
  size_t n = 0;
  while (!seen_end) {
    if (pos + 12 > buf.size())
      throw StateFileError(path + ": truncated: the file ends at byte " + std::to_string(buf.size()) +
                           " before its END section");
    uint32_t tag;
    uint64_t len;
    std::memcpy(&tag, buf.data() + pos, 4);
    std::memcpy(&len, buf.data() + pos + 4, 8);
    const std::string tname(reinterpret_cast<const char*>(&tag), 4);
    if (len > buf.size() - pos - 12 || buf.size() - pos - 12 - len < 8)
      throw StateFileError(path + ": truncated in section " + printable(tname, true) + " at byte " + std::to_string(pos) +
                           " (its " + std::to_string(len) + " bytes and checksum run past the end of the file, " +
                           std::to_string(buf.size()) + " bytes)");
    const std::string payload = buf.substr(pos + 12, len);
    uint64_t sum;
    std::memcpy(&sum, buf.data() + pos + 12 + len, 8);
    if (sum != fnv1a(payload))
      throw StateFileError(path + ": corrupted: checksum mismatch in section " + printable(tname, true) + " at byte " +
                           std::to_string(pos));
    Reader r{payload, 0, path, tname, pos + 12};
    // a section seen twice could change the grain count the sections before it were checked against
    if (std::find(seen.begin(), seen.end(), tname) != seen.end())
      throw StateFileError(path + ": section " + printable(tname, true) + " appears twice (again at byte " + std::to_string(pos) + ")");
    seen.push_back(tname);
    if (tname == "GRNS") {
      n = r.get<uint64_t>();
      for (auto* v : {&g.x, &g.y, &g.vx, &g.vy, &g.w, &g.fx, &g.fy, &g.tq, &g.r, &g.m, &g.inv_m, &g.inv_I})
        *v = r.get_vec<double>(n);
      g.fixed = r.get_vec<uint8_t>(n);
    } else if (tname == "NREF") {
      xr = r.get_vec<double>(n);
      yr = r.get_vec<double>(n);
      active = r.get_vec<uint8_t>(n);
      rxlo = r.get<double>();
      rxhi = r.get<double>();
      bxlo = r.get<double>();
      bxhi = r.get<double>();
    } else if (tname == "HIST") {
      const uint64_t k = r.get<uint64_t>();
      r.pos -= sizeof(uint64_t);
      for (const DiskPair& d : r.get_vec<DiskPair>(k))
        pairs.push_back({d.i, d.j, get_history(reinterpret_cast<const char*>(&d.h))});
      for (const auto& p : pairs)
        if (p.i >= n || p.j >= n || p.i >= p.j)
          r.fail("pair history (" + std::to_string(p.i) + ", " + std::to_string(p.j) + ") is not a pair i < j of the " +
                 std::to_string(n) + " grains");
    } else if (tname == "WALL") {
      for (int side = 0; side < 2; ++side) {
        const uint64_t k = r.get<uint64_t>();
        r.pos -= sizeof(uint64_t);
        for (const WallEntry& e : r.get_vec<WallEntry>(k)) {
          if (e.i >= n) r.fail("wall history names grain " + std::to_string(e.i) + " of " + std::to_string(n));
          wall[side].push_back({e.i, get_history(reinterpret_cast<const char*>(&e.h))});
        }
      }
    } else if (tname == "ROLL") {
      // after HIST and WALL (the writer's order): one spring per record of each
      if (std::find(seen.begin(), seen.end(), "WALL") == seen.end()) r.fail("rolling springs before the histories");
      std::vector<double> v = r.get_vec<double>(pairs.size());
      if (!finite_all(v)) r.fail("a rolling spring that is not a finite number");
      for (size_t k = 0; k < v.size(); ++k) pairs[k].h.sr = v[k];
      for (int side = 0; side < 2; ++side) {
        v = r.get_vec<double>(wall[side].size());
        if (!finite_all(v)) r.fail("a rolling spring that is not a finite number");
        for (size_t k = 0; k < v.size(); ++k) wall[side][k].second.sr = v[k];
      }
      if (r.pos != payload.size()) r.fail("stray bytes");
    } else if (tname == "TOOL") {
      const uint64_t k = r.get<uint64_t>();
      for (uint64_t t = 0; t < k; ++t) {
        const uint64_t len = r.get<uint64_t>();
        if (len > payload.size() - r.pos) r.fail("tool state longer than its section");
        tool_state.push_back(payload.substr(r.pos, len));
        r.pos += len;
      }
    } else if (tname == "TIME") {
      g.time_s = r.get<double>();
      g.step = r.get<uint64_t>();
      if (!std::isfinite(g.time_s) || g.time_s < 0) r.fail("time " + std::to_string(g.time_s) + " s is not a time");
    } else if (tname == "END ") {
      seen_end = true;
    } else {
      throw StateFileError(path + ": unknown section \"" + printable(tname, true) + "\" at byte " + std::to_string(pos));
    }
    pos += 12 + len + 8;
  }
  if (n == 0 || xr.size() != n || g.x.size() != n) throw StateFileError(path + ": missing grain or reference section");
  if (pos != buf.size())
    throw StateFileError(path + ": " + std::to_string(buf.size() - pos) + " stray bytes after the END section at byte " +
                         std::to_string(pos));
  check_values(w, g, xr, yr, active, path);
  if (tool_state.size() != w.tools.size())
    throw StateFileError(path + ": the file holds the state of " + std::to_string(tool_state.size()) +
                         " tool(s), the scene has " + std::to_string(w.tools.size()));
  // The tools load first, each checking its grain indices against n; a refused tool state puts
  // back every tool as it was. Nothing above has touched the world: a refused file leaves it as it was.
  {
    std::vector<std::string> before(w.tools.size());
    for (size_t t = 0; t < w.tools.size(); ++t) w.tools[t]->save(before[t]);
    for (size_t t = 0; t < w.tools.size(); ++t) {
      try {
        w.tools[t]->load(tool_state[t], n);
      } catch (const std::exception& e) {
        for (size_t u = 0; u <= t; ++u) w.tools[u]->load(before[u], w.grains.size());
        throw StateFileError(path + ": tool " + std::to_string(t) + ": " + e.what());
      }
    }
  }
  g.active = active;
  w.grains = std::move(g);
  w.neighbors.set_histories(pairs);
  w.neighbors.x_ref = std::move(xr);
  w.neighbors.y_ref = std::move(yr);
  for (int side = 0; side < 2; ++side) {
    w.wall_hist[side].clear();
    for (const auto& [i, h] : wall[side]) w.wall_hist[side][i] = h;
  }
  // Exact continuation: rebuild the list the saved run had, keep the saved forces.
  std::vector<double> fx = w.grains.fx, fy = w.grains.fy, tq = w.grains.tq;
  // the list exactly as the saved run built it: from its reference positions and its build region
  w.neighbors.rebuild_from_reference(w.grains, ActiveRegion{bxlo, bxhi});
  w.region = ActiveRegion{rxlo, rxhi};
  w.grains.fx = std::move(fx);
  w.grains.fy = std::move(fy);
  w.grains.tq = std::move(tq);
  w.find_wall_candidates();
  return header;
}

}  // namespace ss
