#include "bench/bench_render.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <filesystem>
#include <set>
#include <string>
#include <fstream>
#include <thread>
#include <vector>

#include "render/renderer.h"
#include "render/synthetic.h"

namespace ss {

namespace {
// CPU time of the whole process (llvmpipe's and the PNG threads included), ms.
double process_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}
// Minor page faults of the process so far (fresh memory touched; ~11 us each on this VM).
long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}
std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a;
  f >> a;
  return a.empty() ? "?" : a;
}
}  // namespace

int bench_render(int grains, int width, int height, int frames, std::ostream& out) {
  return bench_render(grains, width, height, frames, out, Backend::osmesa);
}

int bench_render(int grains, int width, int height, int frames, std::ostream& out, Backend backend) {
  namespace fs = std::filesystem;
  using clk = std::chrono::steady_clock;
  auto ms = [](clk::time_point a, clk::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  if (grains <= 0 || width <= 0 || height <= 0 || frames <= 0) {
    out << "bench render: grains, width, height and frames must be > 0\n";
    return 1;
  }
  fs::path dir;
  try {
    SyntheticPileParams pp;
    pp.grains = grains;
    pp.aspect = static_cast<double>(width) / height;
    FrameSnapshot s = synthetic_pile(pp);
    s.scene_name = "bench render";
    s.pressure_Pa = 61.3;
    double xmin = 1e300, xmax = -1e300, ymin = 1e300;
    for (size_t g = 0; g < s.grain_count(); ++g) {
      xmin = std::min(xmin, s.x_m[g] - s.r_m[g]);
      xmax = std::max(xmax, s.x_m[g] + s.r_m[g]);
      ymin = std::min(ymin, s.y_m[g] - s.r_m[g]);
    }
    RenderOptions o;
    o.layers = {"grains", "forces", "slider", "heap", "overlay"};
    o.width = width;
    o.height = height;
    o.backend = backend;
    o.camera = Camera::fixed(xmin, ymin, xmax - xmin);
    dir = fs::temp_directory_path() / ("sandslider_bench_render_" + std::to_string(::getpid()));
    fs::create_directories(dir);

    Renderer r;
    FrameLayout L;
    RenderTimings t;
    const auto c0 = clk::now();
    r.render(s, o, nullptr, nullptr, &L, &t);  // warm-up: context, shaders, glyph atlas
    const double first_ms = ms(c0, clk::now());
    size_t in_view = 0;
    for (size_t g = 0; g < s.grain_count(); ++g)
      in_view += !s.fixed[g];
    out << "bench render: " << in_view << " grains, " << L.chains_drawn << " force chains drawn, " << width << "x" << height
        << ", " << frames << " frames, backend " << backend_name(backend) << " (" << r.context()->renderer_string() << ")\n";
    out << "first frame (context + shaders + atlas): " << first_ms << " ms; " << std::thread::hardware_concurrency()
        << " cores, load average " << load_average() << " (wall times grow with the load, CPU times much less)\n";
    Image img;
    // The layers alone: render + readback, process CPU, median of the frames after a warm-up
    // frame, with the page faults per frame (llvmpipe's per-frame memory, see render/context.cpp).
    {
      const std::set<std::string> all = o.layers;
      for (const std::set<std::string>& ls : std::vector<std::set<std::string>>{
               {"grains"}, {"forces"}, {"grains", "forces"}, {"overlay"}, all}) {
        RenderOptions lo = o;
        lo.layers = ls;
        r.render_into(img, s, lo, nullptr, nullptr, &L, &t);
        std::vector<double> cpu;
        const long f0 = minor_faults();
        for (int f = 0; f < std::max(3, frames / 2); ++f) {
          const double c0 = process_cpu_ms();
          r.render_into(img, s, lo, nullptr, nullptr, &L, &t);
          cpu.push_back(process_cpu_ms() - c0);
        }
        const long faults = (minor_faults() - f0) / static_cast<long>(cpu.size());
        std::string name;
        for (const auto& l : ls) name += (name.empty() ? "" : ",") + l;
        std::sort(cpu.begin(), cpu.end());
        char line[200];
        std::snprintf(line, sizeof line, "layers %s: render+readback %.1f ms cpu (median of %zu frames), %ld page faults per frame\n",
                      name.c_str(), cpu[cpu.size() / 2], cpu.size(), faults);
        out << line;
      }
    }

    std::vector<double> render_ms, read_ms, png_ms, render_cpu, png_cpu;
    size_t png_bytes = 0;
    for (int f = 0; f < frames; ++f) {
      s.time_s = 0.01 * f;
      const double c0 = process_cpu_ms();
      r.render_into(img, s, o, nullptr, nullptr, &L, &t);
      const double c1 = process_cpu_ms();
      const auto p0 = clk::now();
      const fs::path file = dir / ("frame_" + std::to_string(f) + ".png");
      write_png(file.string(), img);
      png_ms.push_back(ms(p0, clk::now()));
      png_cpu.push_back(process_cpu_ms() - c1);
      render_cpu.push_back(c1 - c0);
      png_bytes = fs::file_size(file);
      render_ms.push_back(t.build_ms + t.draw_ms);
      read_ms.push_back(t.readback_ms);
      char line[200];
      std::snprintf(line, sizeof line,
                    "frame %3d: render %7.2f ms (build %6.2f, draw %6.2f)  readback %6.2f ms  png %6.2f ms  | cpu: render+readback %6.1f ms, png %6.1f ms\n",
                    f, t.build_ms + t.draw_ms, t.build_ms, t.draw_ms, t.readback_ms, png_ms.back(), render_cpu.back(), png_cpu.back());
      out << line;
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const double mr = median(render_ms), mb = median(read_ms), mp = median(png_ms);
    char line[200];
    std::snprintf(line, sizeof line, "median: render %.2f ms  readback %.2f ms  png %.2f ms (%zu bytes)\n", mr, mb, mp, png_bytes);
    out << line;
    std::snprintf(line, sizeof line, "median cpu: render+readback %.1f ms  png %.1f ms (process CPU time, all threads)\n",
                  median(render_cpu), median(png_cpu));
    out << line;
    const double serial_ms = mr + mb + mp, serial_cpu = median(render_cpu) + median(png_cpu);
    std::snprintf(line, sizeof line, "serial (render, then PNG, one after the other): %.1f ms wall, %.1f ms cpu per frame\n",
                  serial_ms, serial_cpu);
    out << line;

    // PNG variants on the last frame: encoding alone (no file), process CPU, best of 3.
    struct Variant {
      const char* name;
      int threads;
      bool libdeflate, rle, frame = false;
    };
    for (const Variant& v : {Variant{"frame_deflate, one thread (the default)", 1, false, false, true},
                             Variant{"zlib level 1, strips in parallel", 0, false, false},
                             Variant{"zlib level 1, one thread", 1, false, false},
                             Variant{"libdeflate level 2, one thread", 1, true, false},
                             Variant{"zlib level 1 Z_RLE, strips in parallel", 0, false, true}}) {
      PngWriteOptions po;
      po.threads = v.threads;
      po.libdeflate = v.libdeflate;
      po.rle = v.rle;
      po.frame_deflate = v.frame;
      std::vector<uint8_t> bytes;
      double best = 1e300;
      for (int rep = 0; rep < 3; ++rep) {
        const double c0 = process_cpu_ms();
        encode_png(img, po, bytes);
        best = std::min(best, process_cpu_ms() - c0);
      }
      std::snprintf(line, sizeof line, "png encode only, %s: %.1f ms cpu, %zu bytes\n", v.name, best, bytes.size());
      out << line;
    }

    // Pipelined, as a recorder would: the PNG of frame k is encoded and written (atomically, with
    // fsync) on a writer thread while frame k+1 renders. Wall and process CPU over all frames.
    double piped_ms = 0, piped_cpu = 0;
    long piped_faults = 0;
    {
      AsyncPngWriter writer;
      Image buf;
      // warm-up: two frames, so both image buffers and the writer thread's own buffers exist
      // (touching fresh memory costs ~3.5 ms per MB here); the serial figures are medians after
      // a warm-up frame too
      for (int f = 0; f < 2; ++f) {
        r.render_into(buf, s, o, nullptr, nullptr, &L, &t);
        writer.submit((dir / ("warm_" + std::to_string(f) + ".png")).string(), buf);
      }
      writer.finish();
      const auto w0 = clk::now();
      const double c0 = process_cpu_ms();
      const long f0 = minor_faults();
      for (int f = 0; f < frames; ++f) {
        s.time_s = 0.01 * f;
        r.render_into(buf, s, o, nullptr, nullptr, &L, &t);
        writer.submit((dir / ("piped_" + std::to_string(f) + ".png")).string(), buf);
      }
      writer.finish();
      piped_ms = ms(w0, clk::now()) / frames;
      piped_cpu = (process_cpu_ms() - c0) / frames;
      piped_faults = (minor_faults() - f0) / frames;
      if (writer.frames_written() != static_cast<size_t>(frames) + 2) throw std::runtime_error("pipelined frames missing");
    }
    std::snprintf(line, sizeof line,
                  "pipelined (PNG of frame k written on a thread while frame k+1 renders): %.1f ms wall, %.1f ms cpu, %ld page faults per frame\n",
                  piped_ms, piped_cpu, piped_faults);
    out << line;
    std::snprintf(line, sizeof line, "ms_per_frame=%.2f cpu_ms_per_frame=%.1f serial_ms_per_frame=%.2f load_average=%s target_ms=100\n",
                  piped_ms, piped_cpu, serial_ms, load_average().c_str());
    out << line;
    fs::remove_all(dir);
    return 0;
  } catch (const std::exception& e) {
    out << "bench render: error: " << e.what() << "\n";
    std::error_code ec;
    if (!dir.empty()) fs::remove_all(dir, ec);
    return 1;
  }
}

}  // namespace ss
