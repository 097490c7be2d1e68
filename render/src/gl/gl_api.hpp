// The GL entry points the renderer uses, loaded per context through the backend's
// GetProcAddress (eglGetProcAddress or OSMesaGetProcAddress). Nothing links libGL or
// libOpenGL directly: EGL and OSMesa each hand out their own functions, and a table per
// context keeps both usable in one process without global state.
#pragma once

#include <GL/glcorearb.h>

#include <string>

namespace shadepipe::gl {

// X(type, member): member is the GL name without its "gl" prefix.
#define SHADEPIPE_GL_FUNCTIONS(X)                                 \
  X(PFNGLGETSTRINGPROC, GetString)                                \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                            \
  X(PFNGLGETERRORPROC, GetError)                                  \
  X(PFNGLVIEWPORTPROC, Viewport)                                  \
  X(PFNGLCLEARCOLORPROC, ClearColor)                              \
  X(PFNGLCLEARDEPTHPROC, ClearDepth)                              \
  X(PFNGLCLEARPROC, Clear)                                        \
  X(PFNGLENABLEPROC, Enable)                                      \
  X(PFNGLDISABLEPROC, Disable)                                    \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                                \
  X(PFNGLDEPTHMASKPROC, DepthMask)                                \
  X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate)                \
  X(PFNGLCULLFACEPROC, CullFace)                                  \
  X(PFNGLFRONTFACEPROC, FrontFace)                                \
  X(PFNGLPOLYGONMODEPROC, PolygonMode)                            \
  X(PFNGLLINEWIDTHPROC, LineWidth)                                \
  X(PFNGLPOINTSIZEPROC, PointSize)                                \
  X(PFNGLFINISHPROC, Finish)                                      \
  X(PFNGLREADPIXELSPROC, ReadPixels)                              \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                            \
  X(PFNGLREADBUFFERPROC, ReadBuffer)                              \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                            \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                    \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)              \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                    \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)    \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)      \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                    \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                  \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)            \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                  \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample) \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                              \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                        \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                              \
  X(PFNGLBUFFERDATAPROC, BufferData)                              \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                    \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)              \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                    \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)    \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)            \
  X(PFNGLCREATESHADERPROC, CreateShader)                          \
  X(PFNGLDELETESHADERPROC, DeleteShader)                          \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                          \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                        \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                            \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                  \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                        \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                        \
  X(PFNGLATTACHSHADERPROC, AttachShader)                          \
  X(PFNGLDETACHSHADERPROC, DetachShader)                          \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                            \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                          \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                              \
  X(PFNGLBINDATTRIBLOCATIONPROC, BindAttribLocation)              \
  X(PFNGLGETATTRIBLOCATIONPROC, GetAttribLocation)                \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)              \
  X(PFNGLGETACTIVEUNIFORMPROC, GetActiveUniform)                  \
  X(PFNGLGETACTIVEATTRIBPROC, GetActiveAttrib)                    \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                                \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                                \
  X(PFNGLUNIFORM1FVPROC, Uniform1fv)                              \
  X(PFNGLUNIFORM2FVPROC, Uniform2fv)                              \
  X(PFNGLUNIFORM3FVPROC, Uniform3fv)                              \
  X(PFNGLUNIFORM4FVPROC, Uniform4fv)                              \
  X(PFNGLUNIFORM1IVPROC, Uniform1iv)                              \
  X(PFNGLUNIFORM2IVPROC, Uniform2iv)                              \
  X(PFNGLUNIFORM3IVPROC, Uniform3iv)                              \
  X(PFNGLUNIFORM4IVPROC, Uniform4iv)                              \
  X(PFNGLUNIFORM1UIVPROC, Uniform1uiv)                            \
  X(PFNGLUNIFORMMATRIX2FVPROC, UniformMatrix2fv)                  \
  X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv)                  \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                  \
  X(PFNGLDRAWELEMENTSPROC, DrawElements)                          \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)

/// Function table of one context. Missing entry points are nullptr and make load() fail.
struct Api {
#define SHADEPIPE_GL_MEMBER(type, name) type name = nullptr;
  SHADEPIPE_GL_FUNCTIONS(SHADEPIPE_GL_MEMBER)
#undef SHADEPIPE_GL_MEMBER

  using ProcLoader = void* (*)(const char* name);
  /// Loads every entry point; returns the name of the first one missing, or "" on success.
  std::string load(ProcLoader loader);
};

/// Reads and clears every pending GL error; returns "" when there was none, else the names
/// (e.g. "GL_INVALID_OPERATION").
std::string drain_errors(const Api& gl);

}  // namespace shadepipe::gl
