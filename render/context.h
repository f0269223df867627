// An offscreen OpenGL 3.3 core context with one RGBA8 framebuffer object of a fixed size.
//
// Two backends behind one interface: OSMesa (Mesa's software off-screen API, the default on
// Debian 12; removed upstream in Mesa 25.1) and EGL surfaceless (EGL_MESA_platform_surfaceless,
// no display needed). Both render into our own FBO with the same GL calls through function
// pointers obtained from the backend (see gl_api.h), so on llvmpipe they give the same pixels.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "render/gl_api.h"
#include "render/image.h"

namespace ss {

enum class Backend { osmesa, egl };

const char* backend_name(Backend b);
// "osmesa" | "egl" -> Backend; throws std::invalid_argument naming the value otherwise.
Backend parse_backend(const std::string& name);

// Thrown when a backend cannot give a context (library or extension missing, creation failed).
struct BackendUnavailable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "" when a context of this backend can be created in this process, else the BackendUnavailable
// message saying what is missing (asked once per backend, then remembered). Tests skip on it.
std::string backend_unavailable_reason(Backend b);

class OffscreenContext {
 public:
  // Creates a context and its w x h RGBA8 framebuffer (bound, viewport set); it is current on
  // return. Throws BackendUnavailable with what failed, or std::invalid_argument for a bad size.
  static std::unique_ptr<OffscreenContext> create(Backend backend, int width, int height);
  virtual ~OffscreenContext();

  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  // Makes this context current on the calling thread and binds its framebuffer. Needed before
  // GL calls whenever another context (of either backend) may have been made current since.
  void make_current();

  // Reads the framebuffer into an image, rows top-down (GL's bottom-up rows flipped),
  // GL_PACK_ALIGNMENT 1. The second form reuses out's memory (and the context keeps its staging
  // buffer): on this box touching freshly allocated memory costs ~3.5 ms per MB in page faults,
  // i.e. ~28 ms for one 1920x1080 RGBA frame, against 0.6 ms for glReadPixels itself.
  Image read_rgba();
  void read_rgba(Image& out);

  // How many contexts this process has created so far (of either backend): 0 means nothing
  // here has been initialised (bench render shows a run asking for no frame stays at 0).
  static long contexts_created();

  const GlApi& gl() const { return gl_; }
  Backend backend() const { return backend_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::string renderer_string() const;  // GL_RENDERER | GL_VERSION

 protected:
  OffscreenContext(Backend b, int w, int h) : backend_(b), width_(w), height_(h) {}
  virtual void make_current_impl() = 0;
  void create_framebuffer();   // called by the backends once current and gl_ is loaded
  void destroy_framebuffer();  // called by the backends' destructors while current

  GlApi gl_;
  Backend backend_;
  int width_, height_;
  unsigned fbo_ = 0, colour_rb_ = 0;
  std::vector<uint8_t> staging_;
};

}  // namespace ss
