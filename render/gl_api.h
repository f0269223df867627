// The GL entry points the renderer uses, as function pointers obtained from the active backend.
//
// Why pointers and not plain gl* calls: libOSMesa exports its own gl* symbols and so does glvnd's
// libGL. Both are linked into sandslider_render, and whichever comes first in the link order
// wins the symbol interposition. Measured here (Mesa 22.3.6): with libGL first, a plain glClear()
// under a current OSMesa context is a silent no-op; with libOSMesa first both backends happen to
// work, because OSMesa and Mesa's EGL driver share libglapi's dispatch. Pointers from
// OSMesaGetProcAddress / eglGetProcAddress work in either link order, so that is what we use.
// See docs/rendering.md.
#pragma once

#include <GL/gl.h>
#include <GL/glext.h>

namespace ss {

#define SS_GL_FUNCS(X)                                                                  \
  X(GetString, decltype(&::glGetString))                                                \
  X(GetError, decltype(&::glGetError))                                                  \
  X(GetIntegerv, decltype(&::glGetIntegerv))                                            \
  X(Viewport, decltype(&::glViewport))                                                  \
  X(ClearColor, decltype(&::glClearColor))                                              \
  X(Clear, decltype(&::glClear))                                                        \
  X(Enable, decltype(&::glEnable))                                                      \
  X(Disable, decltype(&::glDisable))                                                    \
  X(BlendFunc, decltype(&::glBlendFunc))                                                \
  X(PixelStorei, decltype(&::glPixelStorei))                                            \
  X(ReadPixels, decltype(&::glReadPixels))                                              \
  X(Finish, decltype(&::glFinish))                                                      \
  X(GenTextures, decltype(&::glGenTextures))                                            \
  X(DeleteTextures, decltype(&::glDeleteTextures))                                      \
  X(BindTexture, decltype(&::glBindTexture))                                            \
  X(TexImage2D, decltype(&::glTexImage2D))                                              \
  X(TexParameteri, decltype(&::glTexParameteri))                                        \
  X(DrawArrays, decltype(&::glDrawArrays))                                              \
  X(DrawElements, decltype(&::glDrawElements))                                          \
  X(ActiveTexture, PFNGLACTIVETEXTUREPROC)                                              \
  X(BlendFuncSeparate, PFNGLBLENDFUNCSEPARATEPROC)                                      \
  X(GenFramebuffers, PFNGLGENFRAMEBUFFERSPROC)                                          \
  X(DeleteFramebuffers, PFNGLDELETEFRAMEBUFFERSPROC)                                    \
  X(BindFramebuffer, PFNGLBINDFRAMEBUFFERPROC)                                          \
  X(FramebufferRenderbuffer, PFNGLFRAMEBUFFERRENDERBUFFERPROC)                          \
  X(CheckFramebufferStatus, PFNGLCHECKFRAMEBUFFERSTATUSPROC)                            \
  X(GenRenderbuffers, PFNGLGENRENDERBUFFERSPROC)                                        \
  X(DeleteRenderbuffers, PFNGLDELETERENDERBUFFERSPROC)                                  \
  X(BindRenderbuffer, PFNGLBINDRENDERBUFFERPROC)                                        \
  X(RenderbufferStorage, PFNGLRENDERBUFFERSTORAGEPROC)                                  \
  X(GenBuffers, PFNGLGENBUFFERSPROC)                                                    \
  X(DeleteBuffers, PFNGLDELETEBUFFERSPROC)                                              \
  X(BindBuffer, PFNGLBINDBUFFERPROC)                                                    \
  X(BufferData, PFNGLBUFFERDATAPROC)                                                    \
  X(BufferSubData, PFNGLBUFFERSUBDATAPROC)                                              \
  X(GenVertexArrays, PFNGLGENVERTEXARRAYSPROC)                                          \
  X(DeleteVertexArrays, PFNGLDELETEVERTEXARRAYSPROC)                                    \
  X(BindVertexArray, PFNGLBINDVERTEXARRAYPROC)                                          \
  X(EnableVertexAttribArray, PFNGLENABLEVERTEXATTRIBARRAYPROC)                          \
  X(VertexAttribPointer, PFNGLVERTEXATTRIBPOINTERPROC)                                  \
  X(CreateShader, PFNGLCREATESHADERPROC)                                                \
  X(ShaderSource, PFNGLSHADERSOURCEPROC)                                                \
  X(CompileShader, PFNGLCOMPILESHADERPROC)                                              \
  X(GetShaderiv, PFNGLGETSHADERIVPROC)                                                  \
  X(GetShaderInfoLog, PFNGLGETSHADERINFOLOGPROC)                                        \
  X(DeleteShader, PFNGLDELETESHADERPROC)                                                \
  X(CreateProgram, PFNGLCREATEPROGRAMPROC)                                              \
  X(AttachShader, PFNGLATTACHSHADERPROC)                                                \
  X(LinkProgram, PFNGLLINKPROGRAMPROC)                                                  \
  X(GetProgramiv, PFNGLGETPROGRAMIVPROC)                                                \
  X(GetProgramInfoLog, PFNGLGETPROGRAMINFOLOGPROC)                                      \
  X(DeleteProgram, PFNGLDELETEPROGRAMPROC)                                              \
  X(UseProgram, PFNGLUSEPROGRAMPROC)                                                    \
  X(GetUniformLocation, PFNGLGETUNIFORMLOCATIONPROC)                                    \
  X(Uniform1i, PFNGLUNIFORM1IPROC)                                                      \
  X(Uniform2f, PFNGLUNIFORM2FPROC)

struct GlApi {
#define SS_GL_DECLARE(name, type) type name = nullptr;
  SS_GL_FUNCS(SS_GL_DECLARE)
#undef SS_GL_DECLARE

  // Fills every pointer from get_proc ("glClear" -> address); throws std::runtime_error naming
  // the first missing entry point.
  void load(void* (*get_proc)(const char* name), const char* backend_name);
};

}  // namespace ss
