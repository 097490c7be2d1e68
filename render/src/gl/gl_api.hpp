// The GL entry points the renderer uses, loaded per context through the backend's
// GetProcAddress (eglGetProcAddress or OSMesaGetProcAddress). Nothing links libGL or
// libOpenGL directly: EGL and OSMesa each hand out their own functions, and a table per
// context keeps both usable in one process without global state.
#pragma once

#include <GL/glcorearb.h>

#include <functional>
#include <string>
#include <vector>

namespace shadepipe::gl {

// X(type, member): member is the GL name without its "gl" prefix.
#define SHADEPIPE_GL_FUNCTIONS(X)                                            \
  X(PFNGLGETSTRINGPROC, GetString)                                           \
  X(PFNGLGETSTRINGIPROC, GetStringi)                                         \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                                       \
  X(PFNGLGETERRORPROC, GetError)                                             \
  X(PFNGLVIEWPORTPROC, Viewport)                                             \
  X(PFNGLCLEARCOLORPROC, ClearColor)                                         \
  X(PFNGLCLEARDEPTHPROC, ClearDepth)                                         \
  X(PFNGLCLEARPROC, Clear)                                                   \
  X(PFNGLENABLEPROC, Enable)                                                 \
  X(PFNGLDISABLEPROC, Disable)                                               \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                                           \
  X(PFNGLDEPTHMASKPROC, DepthMask)                                           \
  X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate)                           \
  X(PFNGLCULLFACEPROC, CullFace)                                             \
  X(PFNGLFRONTFACEPROC, FrontFace)                                           \
  X(PFNGLPOLYGONMODEPROC, PolygonMode)                                       \
  X(PFNGLLINEWIDTHPROC, LineWidth)                                           \
  X(PFNGLPOINTSIZEPROC, PointSize)                                           \
  X(PFNGLFINISHPROC, Finish)                                                 \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                         \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                                       \
  X(PFNGLREADBUFFERPROC, ReadBuffer)                                         \
  X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                                       \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                               \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                         \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                               \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)               \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                 \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                               \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                             \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)                       \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                             \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample) \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                                         \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                                   \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                                         \
  X(PFNGLBUFFERDATAPROC, BufferData)                                         \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                               \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                         \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                               \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)               \
  X(PFNGLDISABLEVERTEXATTRIBARRAYPROC, DisableVertexAttribArray)             \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                       \
  X(PFNGLCREATESHADERPROC, CreateShader)                                     \
  X(PFNGLDELETESHADERPROC, DeleteShader)                                     \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                                     \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                                   \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                                       \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                             \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                                   \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                                   \
  X(PFNGLATTACHSHADERPROC, AttachShader)                                     \
  X(PFNGLDETACHSHADERPROC, DetachShader)                                     \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                                       \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                     \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                           \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                         \
  X(PFNGLBINDATTRIBLOCATIONPROC, BindAttribLocation)                         \
  X(PFNGLGETATTRIBLOCATIONPROC, GetAttribLocation)                           \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                         \
  X(PFNGLGETACTIVEUNIFORMPROC, GetActiveUniform)                             \
  X(PFNGLGETACTIVEATTRIBPROC, GetActiveAttrib)                               \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                                           \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                                           \
  X(PFNGLUNIFORM1FVPROC, Uniform1fv)                                         \
  X(PFNGLUNIFORM2FVPROC, Uniform2fv)                                         \
  X(PFNGLUNIFORM3FVPROC, Uniform3fv)                                         \
  X(PFNGLUNIFORM4FVPROC, Uniform4fv)                                         \
  X(PFNGLUNIFORM1IVPROC, Uniform1iv)                                         \
  X(PFNGLUNIFORM2IVPROC, Uniform2iv)                                         \
  X(PFNGLUNIFORM3IVPROC, Uniform3iv)                                         \
  X(PFNGLUNIFORM4IVPROC, Uniform4iv)                                         \
  X(PFNGLUNIFORM1UIVPROC, Uniform1uiv)                                       \
  X(PFNGLUNIFORM2UIVPROC, Uniform2uiv)                                       \
  X(PFNGLUNIFORM3UIVPROC, Uniform3uiv)                                       \
  X(PFNGLUNIFORM4UIVPROC, Uniform4uiv)                                       \
  X(PFNGLUNIFORMMATRIX2X3FVPROC, UniformMatrix2x3fv)                         \
  X(PFNGLUNIFORMMATRIX3X2FVPROC, UniformMatrix3x2fv)                         \
  X(PFNGLUNIFORMMATRIX2X4FVPROC, UniformMatrix2x4fv)                         \
  X(PFNGLUNIFORMMATRIX4X2FVPROC, UniformMatrix4x2fv)                         \
  X(PFNGLUNIFORMMATRIX3X4FVPROC, UniformMatrix3x4fv)                         \
  X(PFNGLUNIFORMMATRIX4X3FVPROC, UniformMatrix4x3fv)                         \
  X(PFNGLGETACTIVEUNIFORMSIVPROC, GetActiveUniformsiv)                       \
  X(PFNGLGETUNIFORMFVPROC, GetUniformfv)                                     \
  X(PFNGLGETUNIFORMIVPROC, GetUniformiv)                                     \
  X(PFNGLGETUNIFORMUIVPROC, GetUniformuiv)                                   \
  X(PFNGLUNIFORMMATRIX2FVPROC, UniformMatrix2fv)                             \
  X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv)                             \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                             \
  X(PFNGLDRAWELEMENTSPROC, DrawElements)                                     \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)                                         \
  X(PFNGLVERTEXATTRIB4FPROC, VertexAttrib4f)                                 \
  X(PFNGLGENTEXTURESPROC, GenTextures)                                       \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                                 \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                                       \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                                   \
  X(PFNGLTEXIMAGE1DPROC, TexImage1D)                                         \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                         \
  X(PFNGLTEXIMAGE3DPROC, TexImage3D)                                         \
  X(PFNGLTEXIMAGE2DMULTISAMPLEPROC, TexImage2DMultisample)                   \
  X(PFNGLTEXIMAGE3DMULTISAMPLEPROC, TexImage3DMultisample)                   \
  X(PFNGLTEXBUFFERPROC, TexBuffer)                                           \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                                   \
  X(PFNGLGENERATEMIPMAPPROC, GenerateMipmap)                                 \
  X(PFNGLFRAMEBUFFERTEXTUREPROC, FramebufferTexture)                         \
  X(PFNGLCLEARBUFFERFVPROC, ClearBufferfv)                                   \
  X(PFNGLCLEARBUFFERIVPROC, ClearBufferiv)                                   \
  X(PFNGLCLEARBUFFERUIVPROC, ClearBufferuiv)

// Entry points a context may lack (GL 4.0 double-precision uniforms, for custom shaders that
// declare dvec or dmat uniforms; GL 4.1 / ARB_get_program_binary, for the program binary
// cache); missing ones stay nullptr and load() still succeeds.
#define SHADEPIPE_GL_OPTIONAL_FUNCTIONS(X)           \
  X(PFNGLGETPROGRAMBINARYPROC, GetProgramBinary)     \
  X(PFNGLPROGRAMBINARYPROC, ProgramBinary)           \
  X(PFNGLPROGRAMPARAMETERIPROC, ProgramParameteri)   \
  X(PFNGLUNIFORM1DVPROC, Uniform1dv)                 \
  X(PFNGLUNIFORM2DVPROC, Uniform2dv)                 \
  X(PFNGLUNIFORM3DVPROC, Uniform3dv)                 \
  X(PFNGLUNIFORM4DVPROC, Uniform4dv)                 \
  X(PFNGLUNIFORMMATRIX2DVPROC, UniformMatrix2dv)     \
  X(PFNGLUNIFORMMATRIX3DVPROC, UniformMatrix3dv)     \
  X(PFNGLUNIFORMMATRIX4DVPROC, UniformMatrix4dv)     \
  X(PFNGLUNIFORMMATRIX2X3DVPROC, UniformMatrix2x3dv) \
  X(PFNGLUNIFORMMATRIX3X2DVPROC, UniformMatrix3x2dv) \
  X(PFNGLUNIFORMMATRIX2X4DVPROC, UniformMatrix2x4dv) \
  X(PFNGLUNIFORMMATRIX4X2DVPROC, UniformMatrix4x2dv) \
  X(PFNGLUNIFORMMATRIX3X4DVPROC, UniformMatrix3x4dv) \
  X(PFNGLUNIFORMMATRIX4X3DVPROC, UniformMatrix4x3dv) \
  X(PFNGLGETUNIFORMDVPROC, GetUniformdv)

/// Function table of one context. Missing entry points are nullptr and make load() fail,
/// except the optional ones.
struct Api {
#define SHADEPIPE_GL_MEMBER(type, name) type name = nullptr;
  SHADEPIPE_GL_FUNCTIONS(SHADEPIPE_GL_MEMBER)
  SHADEPIPE_GL_OPTIONAL_FUNCTIONS(SHADEPIPE_GL_MEMBER)
#undef SHADEPIPE_GL_MEMBER

  /// Resolves one entry point ("glDrawArrays"); nullptr when the context lacks it.
  using ProcLoader = std::function<void*(const char* name)>;
  /// Loads every entry point; returns the name of the first one missing, or "" on success.
  std::string load(const ProcLoader& loader);
};

/// Reads and clears every pending GL error (at most 16); empty when there was none.
std::vector<GLenum> take_errors(const Api& gl);

/// "GL_INVALID_OPERATION" for GL_INVALID_OPERATION; "GL error 0x...." for an unknown code.
std::string error_name(GLenum error);

/// The names of errors, comma-separated ("GL_INVALID_VALUE, GL_OUT_OF_MEMORY").
std::string error_names(const std::vector<GLenum>& errors);

/// Reads and clears every pending GL error; returns "" when there was none, else the names
/// (e.g. "GL_INVALID_OPERATION").
std::string drain_errors(const Api& gl);

}  // namespace shadepipe::gl
