#include "physics/io/recording.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <map>
#include <string_view>

namespace ss {

static_assert(std::endian::native == std::endian::little, "the recording format is little-endian");

namespace {

constexpr char kMagic[16] = {'S', 'A', 'N', 'D', 'S', 'L', 'I', 'D', 'E', 'R', '-', 'R', 'E', 'C', '\r', '\n'};
constexpr char kStateMagic[16] = {'S', 'A', 'N', 'D', 'S', 'L', 'I', 'D', 'E', 'R', '-', 'S', 'T', 'A', 'T', 'E'};
constexpr char kFrameTag[4] = {'F', 'R', 'A', 'M'};
constexpr char kEndTag[4] = {'E', 'N', 'D', ' '};
constexpr size_t kRecordHeader = 64;
constexpr uint32_t kFlagZlib = 1;
constexpr uint32_t kKnownFlags = kFlagZlib;
// Sanity bounds against a header that passes its CRC by chance but is nonsense.
constexpr uint64_t kMaxHeaderJson = 64ull << 20;
constexpr uint64_t kMaxRawPayload = 16ull << 30;

uint32_t crc(const void* p, size_t n) {
  return static_cast<uint32_t>(crc32_z(0L, static_cast<const Bytef*>(p), n));
}

template <class T>
void put(std::string& b, T v) {
  char c[sizeof(T)];
  std::memcpy(c, &v, sizeof(T));
  b.append(c, sizeof(T));
}

template <class T>
T get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

std::string errno_text(int e) { return std::strerror(e); }

// The 64-byte record header.
struct RecordHeader {
  char tag[4];
  uint32_t flags;
  uint64_t index, stored, raw;
  double time_s;
  uint64_t step;
  double travel_x_m;
  uint32_t payload_crc;
};

std::string encode_header(const RecordHeader& h) {
  std::string b;
  b.reserve(kRecordHeader);
  b.append(h.tag, 4);
  put(b, h.flags);
  put(b, h.index);
  put(b, h.stored);
  put(b, h.raw);
  put(b, h.time_s);
  put(b, h.step);
  put(b, h.travel_x_m);
  put(b, h.payload_crc);
  put(b, crc(b.data(), b.size()));
  return b;
}

// false when the header's own CRC fails
bool decode_header(const char* p, RecordHeader& h) {
  if (get<uint32_t>(p + 60) != crc(p, 60)) return false;
  std::memcpy(h.tag, p, 4);
  h.flags = get<uint32_t>(p + 4);
  h.index = get<uint64_t>(p + 8);
  h.stored = get<uint64_t>(p + 16);
  h.raw = get<uint64_t>(p + 24);
  h.time_s = get<double>(p + 32);
  h.step = get<uint64_t>(p + 40);
  h.travel_x_m = get<double>(p + 48);
  h.payload_crc = get<uint32_t>(p + 56);
  return true;
}

// ---- payload: u32 array count, then per array: u8 name length | name | u8 type code | u64 count
// | count elements. Type codes are Python struct's: 'd' f64, 'B' u8, 'i' i32, 'Q' u64.

template <class T>
constexpr char code_of() {
  if constexpr (std::is_same_v<T, double>) return 'd';
  if constexpr (std::is_same_v<T, uint8_t>) return 'B';
  if constexpr (std::is_same_v<T, int32_t>) return 'i';
  if constexpr (std::is_same_v<T, uint64_t>) return 'Q';
}

size_t size_of_code(char c) {
  switch (c) {
    case 'd': return 8;
    case 'B': return 1;
    case 'i': return 4;
    case 'Q': return 8;
    default: return 0;
  }
}

struct Encoder {
  std::string b = std::string(4, '\0');
  uint32_t n = 0;
  template <class T>
  void array(std::string_view name, const T* data, size_t count) {
    b.push_back(static_cast<char>(name.size()));
    b.append(name);
    b.push_back(code_of<T>());
    put<uint64_t>(b, count);
    if (count) b.append(reinterpret_cast<const char*>(data), count * sizeof(T));
    ++n;
  }
  template <class T>
  void array(std::string_view name, const std::vector<T>& v) { array(name, v.data(), v.size()); }
  template <class T>
  void scalar(std::string_view name, T v) { array(name, &v, 1); }
  std::string finish() {
    std::memcpy(b.data(), &n, 4);
    return std::move(b);
  }
};

struct ArrayView {
  char code;
  uint64_t count;
  const char* data;
};

std::string encode_frame(const FrameSnapshot& f, double travel_x_m) {
  Encoder e;
  e.scalar("time_s", f.time_s);
  e.scalar("step", static_cast<uint64_t>(f.step));
  e.scalar("travel_x_m", travel_x_m);
  e.scalar("drive_speed_m_s", f.drive_speed_m_s);
  e.scalar("heap_speed_fraction", f.heap_speed_fraction);
  e.scalar("pressure_Pa", f.pressure_Pa);
  e.scalar("mean_diameter_m", f.mean_diameter_m);
  e.array("grains/x_m", f.x_m);
  e.array("grains/y_m", f.y_m);
  e.array("grains/r_m", f.r_m);
  e.array("grains/vx_m_s", f.vx_m_s);
  e.array("grains/vy_m_s", f.vy_m_s);
  e.array("grains/omega_rad_s", f.omega_rad_s);
  e.array("grains/fixed", f.fixed);
  e.array("grains/active", f.active);
  if (!f.grain_id.empty()) e.array("grains/id", f.grain_id);
  const size_t nc = f.contacts.size();
  std::vector<int32_t> ci(nc), cj(nc);
  std::vector<double> fn(nc), ft(nc), nx(nc), ny(nc);
  for (size_t k = 0; k < nc; ++k) {
    const SnapshotContact& c = f.contacts[k];
    ci[k] = c.i;
    cj[k] = c.j;
    fn[k] = c.fn_N;
    ft[k] = c.ft_N;
    nx[k] = c.nx;
    ny[k] = c.ny;
  }
  e.array("contacts/i", ci);
  e.array("contacts/j", cj);
  e.array("contacts/fn_N", fn);
  e.array("contacts/ft_N", ft);
  e.array("contacts/nx", nx);
  e.array("contacts/ny", ny);
  // the tool: "tool/*" (recordings made before tools had a kind wrote "slider/*", read below)
  e.scalar("tool/present", static_cast<uint8_t>(f.has_tool ? 1 : 0));
  e.array("tool/kind", std::vector<uint8_t>(f.tool_kind.begin(), f.tool_kind.end()));
  e.scalar("tool/x_m", f.tool_x_m);
  e.scalar("tool/y_m", f.tool_y_m);
  e.scalar("tool/theta_rad", f.tool_theta_rad);
  e.scalar("tool/vx_m_s", f.tool_vx_m_s);
  e.scalar("tool/vy_m_s", f.tool_vy_m_s);
  e.scalar("tool/omega_rad_s", f.tool_omega_rad_s);
  const size_t nd = f.tool_disks.size();
  std::vector<double> dx(nd), dy(nd), dr(nd), dfx(nd), dfy(nd);
  for (size_t k = 0; k < nd; ++k) {
    dx[k] = f.tool_disks[k].x_m;
    dy[k] = f.tool_disks[k].y_m;
    dr[k] = f.tool_disks[k].r_m;
    dfx[k] = f.tool_disks[k].fx_N;
    dfy[k] = f.tool_disks[k].fy_N;
  }
  e.array("tool/disk_x_m", dx);
  e.array("tool/disk_y_m", dy);
  e.array("tool/disk_r_m", dr);
  e.array("tool/disk_fx_N", dfx);
  e.array("tool/disk_fy_N", dfy);
  return e.finish();
}

class Decoder {
 public:
  Decoder(const std::string& raw, std::string where) : where_(std::move(where)) {
    const char* p = raw.data();
    const char* end = p + raw.size();
    need(p, end, 4);
    const uint32_t n = get<uint32_t>(p);
    p += 4;
    for (uint32_t a = 0; a < n; ++a) {
      need(p, end, 1);
      const size_t len = static_cast<unsigned char>(*p++);
      need(p, end, len + 9);
      std::string name(p, len);
      p += len;
      const char code = *p++;
      const uint64_t count = get<uint64_t>(p);
      p += 8;
      const size_t es = size_of_code(code);
      if (es == 0) fail("array \"" + name + "\" has an unknown type code");
      if (count > static_cast<uint64_t>(end - p) / es) fail("array \"" + name + "\" runs past the end of the frame");
      arrays_[name] = {code, count, p};
      p += count * es;
    }
    if (p != end) fail("bytes after the last array");
  }

  template <class T>
  std::vector<T> vec(const std::string& name, const uint64_t* expect = nullptr) const {
    const ArrayView& v = find(name);
    if (v.code != code_of<T>()) fail("array \"" + name + "\" has type '" + std::string(1, v.code) + "'");
    if (expect && v.count != *expect)
      fail("array \"" + name + "\" has " + std::to_string(v.count) + " elements, expected " + std::to_string(*expect));
    std::vector<T> out(v.count);
    if (v.count) std::memcpy(out.data(), v.data, v.count * sizeof(T));
    return out;
  }
  template <class T>
  T scalar(const std::string& name) const {
    const uint64_t one = 1;
    return vec<T>(name, &one)[0];
  }
  uint64_t count(const std::string& name) const { return find(name).count; }
  bool has(const std::string& name) const { return arrays_.count(name) != 0; }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw RecordingError(where_ + ": " + what); }
  void need(const char* p, const char* end, size_t n) const {
    if (static_cast<size_t>(end - p) < n) fail("the frame's layout runs past its end");
  }
  const ArrayView& find(const std::string& name) const {
    auto it = arrays_.find(name);
    if (it == arrays_.end()) fail("array \"" + name + "\" is missing");
    return it->second;
  }
  std::string where_;
  std::map<std::string, ArrayView> arrays_;
};

FrameSnapshot decode_frame(const std::string& raw, const std::string& where) {
  Decoder d(raw, where);
  FrameSnapshot f;
  f.time_s = d.scalar<double>("time_s");
  f.step = d.scalar<uint64_t>("step");
  f.drive_speed_m_s = d.scalar<double>("drive_speed_m_s");
  f.heap_speed_fraction = d.scalar<double>("heap_speed_fraction");
  f.pressure_Pa = d.scalar<double>("pressure_Pa");
  f.mean_diameter_m = d.scalar<double>("mean_diameter_m");
  const uint64_t ng = d.count("grains/x_m");
  f.x_m = d.vec<double>("grains/x_m", &ng);
  f.y_m = d.vec<double>("grains/y_m", &ng);
  f.r_m = d.vec<double>("grains/r_m", &ng);
  f.vx_m_s = d.vec<double>("grains/vx_m_s", &ng);
  f.vy_m_s = d.vec<double>("grains/vy_m_s", &ng);
  f.omega_rad_s = d.vec<double>("grains/omega_rad_s", &ng);
  f.fixed = d.vec<uint8_t>("grains/fixed", &ng);
  f.active = d.vec<uint8_t>("grains/active", &ng);
  // stable grain ids: absent in recordings made before they were recorded (grain_id stays empty)
  if (d.has("grains/id")) f.grain_id = d.vec<int32_t>("grains/id", &ng);
  const uint64_t nc = d.count("contacts/i");
  const auto ci = d.vec<int32_t>("contacts/i", &nc), cj = d.vec<int32_t>("contacts/j", &nc);
  const auto fn = d.vec<double>("contacts/fn_N", &nc), ft = d.vec<double>("contacts/ft_N", &nc);
  const auto nx = d.vec<double>("contacts/nx", &nc), ny = d.vec<double>("contacts/ny", &nc);
  f.contacts.resize(nc);
  for (size_t k = 0; k < nc; ++k) f.contacts[k] = {ci[k], cj[k], fn[k], ft[k], nx[k], ny[k]};
  // the tool's keys: "tool/*", or "slider/*" in recordings made before tools had a kind
  const std::string t = d.has("tool/present") ? "tool/" : "slider/";
  f.has_tool = d.scalar<uint8_t>(t + "present") != 0;
  if (t == "tool/") {
    const auto kind = d.vec<uint8_t>("tool/kind");
    f.tool_kind.assign(kind.begin(), kind.end());
  } else if (f.has_tool) {
    f.tool_kind = "slider";
  }
  f.tool_x_m = d.scalar<double>(t + "x_m");
  f.tool_y_m = d.scalar<double>(t + "y_m");
  f.tool_theta_rad = d.scalar<double>(t + "theta_rad");
  f.tool_vx_m_s = d.scalar<double>(t + "vx_m_s");
  f.tool_vy_m_s = d.scalar<double>(t + "vy_m_s");
  f.tool_omega_rad_s = d.scalar<double>(t + "omega_rad_s");
  const uint64_t nd = d.count(t + "disk_x_m");
  const auto dx = d.vec<double>(t + "disk_x_m", &nd), dy = d.vec<double>(t + "disk_y_m", &nd);
  const auto dr = d.vec<double>(t + "disk_r_m", &nd);
  const auto dfx = d.vec<double>(t + "disk_fx_N", &nd), dfy = d.vec<double>(t + "disk_fy_N", &nd);
  f.tool_disks.resize(nd);
  for (size_t k = 0; k < nd; ++k) f.tool_disks[k] = {dx[k], dy[k], dr[k], dfx[k], dfy[k]};
  // what readers of a frame index with: a contact names a grain of the frame, and a grain or a
  // slider disk (j = -1 - disk) of it
  for (size_t k = 0; k < nc; ++k) {
    const auto& c = f.contacts[k];
    const bool i_ok = c.i >= 0 && static_cast<uint64_t>(c.i) < ng;
    const bool j_ok = c.j >= 0 ? static_cast<uint64_t>(c.j) < ng : static_cast<uint64_t>(-1 - int64_t{c.j}) < nd;
    if (!i_ok || !j_ok)
      throw RecordingError(where + ": contact " + std::to_string(k) + " (" + std::to_string(c.i) + ", " +
                           std::to_string(c.j) + ") names a grain or slider disk the frame does not have (" +
                           std::to_string(ng) + " grains, " + std::to_string(nd) + " disks)");
  }
  return f;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// pread of exactly n bytes; false on a short read (the file shrank), throws on an I/O error.
bool pread_all(int fd, void* buf, size_t n, uint64_t off, const std::string& path) {
  char* p = static_cast<char*>(buf);
  while (n > 0) {
    const ssize_t r = ::pread(fd, p, n, static_cast<off_t>(off));
    if (r < 0) {
      if (errno == EINTR) continue;
      throw RecordingError(path + ": read error at byte " + std::to_string(off) + ": " + errno_text(errno));
    }
    if (r == 0) return false;
    p += r;
    n -= static_cast<size_t>(r);
    off += static_cast<uint64_t>(r);
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Writer

RecordingWriter::RecordingWriter(const std::string& path, const std::string& scene_name, const std::string& scene_text,
                                 const nlohmann::json& extra)
    : RecordingWriter(path, scene_name, scene_text, extra, Options{}) {}

RecordingWriter::RecordingWriter(const std::string& path, const std::string& scene_name, const std::string& scene_text,
                                 const nlohmann::json& extra, Options opt)
    : path_(path), opt_(opt) {
  if (opt_.zlib_level < 0 || opt_.zlib_level > 9)
    throw RecordingError(path_ + ": zlib level " + std::to_string(opt_.zlib_level) + " is not in 0..9");
  size_t first = scene_text.find_first_not_of(" \t\r\n");
  nlohmann::json meta = {
      {"format", "sandslider-recording"},
      {"format_version", kRecordingFormatVersion},
      {"scene_name", scene_name},
      {"scene_text", scene_text},
      {"scene_text_format", first != std::string::npos && scene_text[first] == '{' ? "json" : "toml"},
#ifdef SANDSLIDER_VERSION
      {"sandslider_version", SANDSLIDER_VERSION},
#endif
      {"created_utc", utc_now()},
      {"units", "SI (m, s, kg, N, rad)"},
      {"extra", extra.is_null() ? nlohmann::json::object() : extra},
  };
  std::string json;
  try {
    json = meta.dump();
  } catch (const nlohmann::json::exception& e) {  // invalid UTF-8 in the scene text
    throw RecordingError(path_ + ": cannot store the metadata: " + e.what());
  }
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw RecordingError(path_ + ": cannot create the recording: " + errno_text(errno));
  std::string h(kMagic, 16);
  const size_t crc_from = h.size();
  put<uint32_t>(h, kRecordingFormatVersion);
  put<uint32_t>(h, static_cast<uint32_t>(json.size()));
  h += json;
  put<uint32_t>(h, crc(h.data() + crc_from, h.size() - crc_from));
  try {
    write_all(h.data(), h.size(), "the header");
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
  end_ = h.size();
}

RecordingWriter::~RecordingWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void RecordingWriter::write_all(const void* data, size_t n, const char* what) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      if (::ftruncate(fd_, static_cast<off_t>(end_)) == 0) (void)::lseek(fd_, static_cast<off_t>(end_), SEEK_SET);
      throw RecordingError(path_ + ": cannot write " + what + ": " + errno_text(e));
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
}

void RecordingWriter::append(const FrameSnapshot& f, double travel_x_m) {
  if (fd_ < 0) throw RecordingError(path_ + ": append after close");
  const size_t ng = f.x_m.size();
  if (f.y_m.size() != ng || f.r_m.size() != ng || f.vx_m_s.size() != ng || f.vy_m_s.size() != ng ||
      f.omega_rad_s.size() != ng || f.fixed.size() != ng || f.active.size() != ng ||
      (!f.grain_id.empty() && f.grain_id.size() != ng))
    throw RecordingError(path_ + ": frame " + std::to_string(frames_) +
                         ": the grain arrays of the snapshot differ in length (x_m has " + std::to_string(ng) + ")");
  const std::string raw = encode_frame(f, travel_x_m);
  std::string stored;
  uint32_t flags = 0;
  if (opt_.zlib_level > 0) {
    uLongf len = compressBound(static_cast<uLong>(raw.size()));
    stored.resize(len);
    const int rc = compress2(reinterpret_cast<Bytef*>(stored.data()), &len, reinterpret_cast<const Bytef*>(raw.data()),
                             static_cast<uLong>(raw.size()), opt_.zlib_level);
    if (rc != Z_OK)
      throw RecordingError(path_ + ": frame " + std::to_string(frames_) + ": zlib compression failed (" +
                           std::to_string(rc) + ")");
    stored.resize(len);
    flags |= kFlagZlib;
  } else {
    stored = raw;
  }
  RecordHeader h{};
  std::memcpy(h.tag, kFrameTag, 4);
  h.flags = flags;
  h.index = frames_;
  h.stored = stored.size();
  h.raw = raw.size();
  h.time_s = f.time_s;
  h.step = f.step;
  h.travel_x_m = travel_x_m;
  h.payload_crc = crc(stored.data(), stored.size());
  std::string rec = encode_header(h);
  rec += stored;
  const std::string what = "frame " + std::to_string(frames_);
  write_all(rec.data(), rec.size(), what.c_str());
  if (opt_.fsync_each_frame && ::fsync(fd_) != 0)
    throw RecordingError(path_ + ": cannot sync " + what + ": " + errno_text(errno));
  end_ += rec.size();
  ++frames_;
}

void RecordingWriter::close() {
  if (fd_ < 0) return;
  RecordHeader h{};
  std::memcpy(h.tag, kEndTag, 4);
  h.index = frames_;
  const std::string rec = encode_header(h);
  write_all(rec.data(), rec.size(), "the end marker");
  end_ += rec.size();
  const bool synced = ::fsync(fd_) == 0;
  const int e = errno;
  const bool closed = ::close(fd_) == 0;
  fd_ = -1;
  if (!synced || !closed) throw RecordingError(path_ + ": cannot close the recording: " + errno_text(synced ? errno : e));
}

// ---------------------------------------------------------------------------------------------
// Reader

RecordingReader::RecordingReader(const std::string& path, bool verify_payloads)
    : path_(path), verify_payloads_(verify_payloads) {
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw RecordingError(path_ + ": cannot open the recording: " + errno_text(errno));
  try {
    struct stat st{};
    if (::fstat(fd_, &st) != 0) throw RecordingError(path_ + ": cannot stat: " + errno_text(errno));
    if (S_ISDIR(st.st_mode)) throw RecordingError(path_ + ": is a directory, not a recording");
    const uint64_t size = static_cast<uint64_t>(st.st_size);
    char head[24] = {};
    const size_t got = static_cast<size_t>(std::min<uint64_t>(size, sizeof head));
    if (!pread_all(fd_, head, got, 0, path_) || got < sizeof head) {
      if (got >= 16 && std::memcmp(head, kMagic, 16) == 0)
        throw RecordingError(path_ + ": the recording is truncated inside its header (" + std::to_string(size) + " bytes)");
      throw RecordingError(path_ + ": not a sandslider recording (" + std::to_string(size) + " bytes, too short)");
    }
    if (std::memcmp(head, kMagic, 16) != 0) {
      if (std::memcmp(head, kStateMagic, 16) == 0)
        throw RecordingError(path_ + ": is a sandslider state file (bed or checkpoint), not a recording");
      throw RecordingError(path_ + ": not a sandslider recording (no SANDSLIDER-REC magic at the start)");
    }
    const uint32_t version = get<uint32_t>(head + 16), n = get<uint32_t>(head + 20);
    if (n > kMaxHeaderJson || 24ull + n + 4 > size)
      throw RecordingError(path_ + ": the recording is truncated or corrupted inside its header (metadata of " +
                           std::to_string(n) + " bytes, file of " + std::to_string(size) + ")");
    std::string buf(8 + n + 4, '\0');
    if (!pread_all(fd_, buf.data(), buf.size(), 16, path_))
      throw RecordingError(path_ + ": the recording is truncated inside its header");
    if (get<uint32_t>(buf.data() + 8 + n) != crc(buf.data(), 8 + n))
      throw RecordingError(path_ + ": the recording's header is corrupted (checksum mismatch)");
    if (version != kRecordingFormatVersion)
      throw RecordingError(path_ + ": recording format version " + std::to_string(version) + ", this build reads " +
                           std::to_string(kRecordingFormatVersion));
    try {
      meta_ = nlohmann::json::parse(buf.begin() + 8, buf.begin() + 8 + n);
    } catch (const nlohmann::json::exception& e) {
      throw RecordingError(path_ + ": the recording's metadata is not valid JSON: " + e.what());
    }
    if (!meta_.is_object() || !meta_.contains("format") || meta_["format"] != "sandslider-recording" || !meta_.contains("scene_name") ||
        !meta_["scene_name"].is_string())
      throw RecordingError(path_ + ": the recording's metadata is not a sandslider recording's");
    scan_pos_ = 24ull + n + 4;
    scan();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

RecordingReader::~RecordingReader() {
  if (fd_ >= 0) ::close(fd_);
}

void RecordingReader::scan() {
  struct stat st{};
  if (::fstat(fd_, &st) != 0) throw RecordingError(path_ + ": cannot stat: " + errno_text(errno));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  damage_.clear();
  auto hurt = [&](uint64_t at, const std::string& what) {
    const size_t k = index_.size();
    damage_ = path_ + ": frame " + std::to_string(k) + ": " + what + " at byte " + std::to_string(at) + "; " +
              std::to_string(k) + " frame" + (k == 1 ? "" : "s") + " before it readable";
  };
  std::string payload;
  while (!finished_) {
    const uint64_t pos = scan_pos_;
    if (pos == size) break;  // a clean end: unfinished (the run stopped or is still recording)
    char hb[kRecordHeader];
    if (size - pos < kRecordHeader || !pread_all(fd_, hb, kRecordHeader, pos, path_)) {
      hurt(pos, "the file ends inside the record header (truncated, or the run stopped while writing it)");
      break;
    }
    RecordHeader h{};
    if (!decode_header(hb, h)) {
      hurt(pos, "the record header is corrupted (checksum mismatch)");
      break;
    }
    if (std::memcmp(h.tag, kEndTag, 4) == 0) {
      if (h.index != index_.size()) {
        hurt(pos, "the end marker counts " + std::to_string(h.index) + " frames");
        break;
      }
      finished_ = true;
      scan_pos_ = pos + kRecordHeader;
      if (scan_pos_ != size) {
        const size_t k = index_.size();
        damage_ = path_ + ": " + std::to_string(size - scan_pos_) + " stray bytes after the end marker at byte " +
                  std::to_string(scan_pos_) + "; all " + std::to_string(k) + " frames readable";
      }
      break;
    }
    if (std::memcmp(h.tag, kFrameTag, 4) != 0) {
      hurt(pos, "unknown record type");
      break;
    }
    if (h.index != index_.size()) {
      hurt(pos, "the record says it is frame " + std::to_string(h.index));
      break;
    }
    // (zlib cannot inflate more than 1032 bytes per stored byte: a larger raw length is damage,
    // and reading it would allocate that much)
    if ((h.flags & ~kKnownFlags) != 0 || h.raw > kMaxRawPayload || (!(h.flags & kFlagZlib) && h.stored != h.raw) ||
        ((h.flags & kFlagZlib) && h.raw > 1032 * h.stored + 64)) {
      hurt(pos, "the record header is invalid (flags or lengths)");
      break;
    }
    if (h.stored > size - pos - kRecordHeader) {
      hurt(pos, "the file ends inside the frame (" + std::to_string(size - pos - kRecordHeader) + " of " +
                    std::to_string(h.stored) + " payload bytes: truncated, or the run stopped while writing it)");
      break;
    }
    if (verify_payloads_) {
      payload.resize(h.stored);
      if (!pread_all(fd_, payload.data(), payload.size(), pos + kRecordHeader, path_)) {
        hurt(pos, "the file shrank while it was read");
        break;
      }
      if (crc(payload.data(), payload.size()) != h.payload_crc) {
        hurt(pos, "the frame's data is corrupted (checksum mismatch)");
        break;
      }
    }
    RecordingFrameInfo fi;
    fi.offset = pos;
    fi.stored_bytes = h.stored;
    fi.raw_bytes = h.raw;
    fi.flags = h.flags;
    fi.payload_crc = h.payload_crc;
    fi.time_s = h.time_s;
    fi.step = h.step;
    fi.travel_x_m = h.travel_x_m;
    index_.push_back(fi);
    scan_pos_ = pos + kRecordHeader + h.stored;
  }
}

size_t RecordingReader::refresh() {
  const size_t before = index_.size();
  if (!finished_) scan();
  return index_.size() - before;
}

const RecordingFrameInfo& RecordingReader::info(size_t k) const {
  if (k >= index_.size())
    throw RecordingError(path_ + ": frame " + std::to_string(k) + " does not exist (" + std::to_string(index_.size()) +
                         " frames)");
  return index_[k];
}

FrameSnapshot RecordingReader::read(size_t k) const {
  const RecordingFrameInfo& fi = info(k);
  const std::string where = path_ + ": frame " + std::to_string(k);
  std::string rec(kRecordHeader + fi.stored_bytes, '\0');
  if (!pread_all(fd_, rec.data(), rec.size(), fi.offset, path_))
    throw RecordingError(where + ": the file is shorter than when it was opened");
  RecordHeader h{};
  if (!decode_header(rec.data(), h) || h.stored != fi.stored_bytes || h.index != k)
    throw RecordingError(where + ": the record header at byte " + std::to_string(fi.offset) + " changed or is corrupted");
  const char* stored = rec.data() + kRecordHeader;
  if (crc(stored, fi.stored_bytes) != fi.payload_crc)
    throw RecordingError(where + ": the frame's data at byte " + std::to_string(fi.offset) +
                         " is corrupted (checksum mismatch)");
  std::string raw;
  if (fi.flags & kFlagZlib) {
    raw.resize(fi.raw_bytes);
    uLongf len = static_cast<uLongf>(fi.raw_bytes);
    const int rc = uncompress(reinterpret_cast<Bytef*>(raw.data()), &len, reinterpret_cast<const Bytef*>(stored),
                              static_cast<uLong>(fi.stored_bytes));
    if (rc != Z_OK || len != fi.raw_bytes)
      throw RecordingError(where + ": the frame's data does not decompress (zlib " + std::to_string(rc) + ")");
  } else {
    raw.assign(stored, fi.stored_bytes);
  }
  FrameSnapshot f = decode_frame(raw, where);
  f.scene_name = meta_.at("scene_name").get<std::string>();
  f.travel_m = fi.travel_x_m;
  return f;
}

void RecordingReader::require_intact() const {
  if (damaged()) throw RecordingError(damage_);
}

size_t RecordingReader::verify(std::string* first_error) const {
  for (size_t k = 0; k < index_.size(); ++k) {
    try {
      (void)read(k);
    } catch (const RecordingError& e) {
      if (first_error) *first_error = e.what();
      return k;
    }
  }
  return index_.size();
}

}  // namespace ss
