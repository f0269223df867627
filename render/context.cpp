#include "render/context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <malloc.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

namespace ss {

const char* backend_name(Backend b) { return b == Backend::osmesa ? "osmesa" : "egl"; }

Backend parse_backend(const std::string& name) {
  if (name == "osmesa") return Backend::osmesa;
  if (name == "egl") return Backend::egl;
  throw std::invalid_argument("unknown GL backend '" + name + "' (expected osmesa or egl)");
}

void GlApi::load(void* (*get_proc)(const char*), const char* backend) {
#define SS_GL_LOAD(fname, type)                                                              \
  fname = reinterpret_cast<type>(get_proc("gl" #fname));                                     \
  if (!fname)                                                                                 \
    throw BackendUnavailable(std::string(backend) + ": GL entry point gl" #fname " not found");
  SS_GL_FUNCS(SS_GL_LOAD)
#undef SS_GL_LOAD
}

OffscreenContext::~OffscreenContext() = default;

void OffscreenContext::make_current() {
  make_current_impl();
  gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.Viewport(0, 0, width_, height_);
}

std::string OffscreenContext::renderer_string() const {
  auto s = [](const GLubyte* p) { return p ? std::string(reinterpret_cast<const char*>(p)) : std::string("?"); };
  return s(gl_.GetString(GL_RENDERER)) + " | " + s(gl_.GetString(GL_VERSION));
}

void OffscreenContext::create_framebuffer() {
  gl_.GenFramebuffers(1, &fbo_);
  gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.GenRenderbuffers(1, &colour_rb_);
  gl_.BindRenderbuffer(GL_RENDERBUFFER, colour_rb_);
  gl_.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width_, height_);
  gl_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_rb_);
  GLenum st = gl_.CheckFramebufferStatus(GL_FRAMEBUFFER);
  if (st != GL_FRAMEBUFFER_COMPLETE)
    throw BackendUnavailable(std::string(backend_name(backend_)) + ": framebuffer " +
                             std::to_string(width_) + "x" + std::to_string(height_) +
                             " incomplete (status 0x" + std::to_string(st) + ")");
  gl_.Viewport(0, 0, width_, height_);
}

void OffscreenContext::destroy_framebuffer() {
  if (colour_rb_) gl_.DeleteRenderbuffers(1, &colour_rb_);
  if (fbo_) gl_.DeleteFramebuffers(1, &fbo_);
  colour_rb_ = fbo_ = 0;
}

Image OffscreenContext::read_rgba() {
  Image img;
  read_rgba(img);
  return img;
}

void OffscreenContext::read_rgba(Image& out) {
  const size_t stride = static_cast<size_t>(width_) * 4, bytes = stride * height_;
  out.width = width_;
  out.height = height_;
  out.rgba.resize(bytes);
  out.text.clear();
  staging_.resize(bytes);
  gl_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
  gl_.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl_.ReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, staging_.data());
  for (int y = 0; y < height_; ++y)
    std::memcpy(&out.rgba[static_cast<size_t>(y) * stride], &staging_[static_cast<size_t>(height_ - 1 - y) * stride], stride);
}

namespace {

// ---------------------------------------------------------------- OSMesa
class OsmesaContext final : public OffscreenContext {
 public:
  OsmesaContext(int w, int h) : OffscreenContext(Backend::osmesa, w, h) {
    const int attrs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                         OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    ctx_ = OSMesaCreateContextAttribs(attrs, nullptr);
    if (!ctx_) throw BackendUnavailable("osmesa: OSMesaCreateContextAttribs (GL 3.3 core) failed");
    // We draw into our own FBO; OSMesa's window-system buffer only has to exist.
    if (!OSMesaMakeCurrent(ctx_, dummy_, GL_UNSIGNED_BYTE, 1, 1)) {
      OSMesaDestroyContext(ctx_);
      throw BackendUnavailable("osmesa: OSMesaMakeCurrent failed");
    }
    try {
      gl_.load([](const char* n) { return reinterpret_cast<void*>(OSMesaGetProcAddress(n)); }, "osmesa");
      create_framebuffer();
    } catch (...) {
      OSMesaDestroyContext(ctx_);
      throw;
    }
  }
  ~OsmesaContext() override {
    make_current_impl();
    destroy_framebuffer();
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(ctx_);
  }

 protected:
  void make_current_impl() override {
    if (!OSMesaMakeCurrent(ctx_, dummy_, GL_UNSIGNED_BYTE, 1, 1))
      throw BackendUnavailable("osmesa: OSMesaMakeCurrent failed");
  }

 private:
  OSMesaContext ctx_ = nullptr;
  alignas(16) unsigned char dummy_[16] = {};
};

// ---------------------------------------------------------------- EGL surfaceless
const char* egl_error_name(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: return "EGL error";
  }
}

class EglContext final : public OffscreenContext {
 public:
  EglContext(int w, int h) : OffscreenContext(Backend::egl, w, h) {
    const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client_ext || !std::strstr(client_ext, "EGL_MESA_platform_surfaceless"))
      throw BackendUnavailable("egl: libEGL offers no EGL_MESA_platform_surfaceless (is Mesa's EGL driver, libegl-mesa0, installed?)");
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_display) throw BackendUnavailable("egl: eglGetPlatformDisplayEXT not found");
    dpy_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (dpy_ == EGL_NO_DISPLAY || !eglInitialize(dpy_, &major, &minor))
      throw BackendUnavailable(std::string("egl: cannot initialise the surfaceless display (") +
                               egl_error_name(eglGetError()) + ")");
    const char* ext = eglQueryString(dpy_, EGL_EXTENSIONS);
    if (!ext || !std::strstr(ext, "EGL_KHR_no_config_context") || !std::strstr(ext, "EGL_KHR_surfaceless_context")) {
      eglTerminate(dpy_);
      throw BackendUnavailable("egl: the display lacks EGL_KHR_no_config_context / EGL_KHR_surfaceless_context");
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      eglTerminate(dpy_);
      throw BackendUnavailable("egl: eglBindAPI(EGL_OPENGL_API) failed");
    }
    const EGLint ca[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                         EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    ctx_ = eglCreateContext(dpy_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, ca);
    if (ctx_ == EGL_NO_CONTEXT) {
      EGLint e = eglGetError();
      eglTerminate(dpy_);
      throw BackendUnavailable(std::string("egl: eglCreateContext (GL 3.3 core) failed (") + egl_error_name(e) + ")");
    }
    try {
      make_current_impl();
      gl_.load([](const char* n) { return reinterpret_cast<void*>(eglGetProcAddress(n)); }, "egl");
      create_framebuffer();
    } catch (...) {
      eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(dpy_, ctx_);
      throw;
    }
  }
  ~EglContext() override {
    try {
      make_current_impl();
      destroy_framebuffer();
    } catch (...) {
    }
    eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(dpy_, ctx_);
    // The surfaceless display is shared per process by Mesa; terminating it would invalidate
    // other live contexts on it, so it is left initialised (eglTerminate is reference-less).
  }

 protected:
  void make_current_impl() override {
    if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_))
      throw BackendUnavailable(std::string("egl: eglMakeCurrent failed (") + egl_error_name(eglGetError()) + ")");
  }

 private:
  EGLDisplay dpy_ = EGL_NO_DISPLAY;
  EGLContext ctx_ = EGL_NO_CONTEXT;
};

}  // namespace

namespace {
std::atomic<long> g_contexts_created{0};

// llvmpipe allocates and frees tens of MB per frame (vertex outputs, scene bins). With glibc's
// defaults (the mmap threshold adapts to the sizes freed, the heap top is trimmed above 2x that
// threshold) that memory was, depending on the layers drawn, given back to the kernel after every
// frame and faulted in again in the next one, which then cost most of the frame's time
// (docs/rendering.md, "Speed"). A fixed mmap threshold of 32 MB (glibc's largest) and a trim
// threshold of 64 MB keep it in the heap. Once per process, when the first context is made, so
// a run that draws no frame is untouched; SANDSLIDER_MALLOC_DEFAULTS set keeps glibc's defaults.
void keep_frame_memory() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (std::getenv("SANDSLIDER_MALLOC_DEFAULTS")) return;
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 64 << 20);
  });
}
}  // namespace

long OffscreenContext::contexts_created() { return g_contexts_created.load(); }

std::string backend_unavailable_reason(Backend b) {
  static std::mutex m;
  static std::string reason[2];
  static bool asked[2] = {false, false};
  std::lock_guard<std::mutex> lock(m);
  const int k = b == Backend::osmesa ? 0 : 1;
  if (!asked[k]) {
    asked[k] = true;
    try {
      OffscreenContext::create(b, 8, 8);
    } catch (const BackendUnavailable& e) {
      reason[k] = e.what();
    }
  }
  return reason[k];
}

std::unique_ptr<OffscreenContext> OffscreenContext::create(Backend backend, int width, int height) {
  g_contexts_created.fetch_add(1);
  keep_frame_memory();
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
    throw std::invalid_argument("offscreen context: bad size " + std::to_string(width) + "x" + std::to_string(height));
  if (backend == Backend::osmesa) return std::make_unique<OsmesaContext>(width, height);
  return std::make_unique<EglContext>(width, height);
}

}  // namespace ss
