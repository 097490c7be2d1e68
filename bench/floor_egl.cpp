// The floor: the least a C++ program can do to render the canonical scenes S1 and S2 with
// EGL and OpenGL and write a PNG: one context, one shader with the light set compiled in as
// constants, one mesh, back-face culling (what any minimal program of a closed mesh does),
// no request parsing, no caches, no service. Every speed figure of shadepipe is a ratio
// against this program, measured in the same run (bench/run_bench.sh). It deliberately does
// not use the shadepipe library, so it calls GL directly; it is a measuring stick, not
// project code.
//
//   shadepipe_floor --scene s1|s2 [--frames N] [--out FILE.png] [--zlib LEVEL]
//                   [--cull both|on|off]
// prints one JSON line: cold phases (init, compile, first frame) and warm medians. With
// --cull both (the default) the warm frames alternate culling on and off and both medians
// are printed; warm_render_readback_ms is the faster of the two, the floor every ratio uses.
// The cold process always culls. cull_pixels_differing counts the pixels where a frame
// without culling differs from the culled one (S1: none; S2, msaa 4: a few on the
// silhouette, where a back face's samples can win the depth test beside a front face's).
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
#include <png.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

#define FLOOR_GL(X)                                                          \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                               \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                               \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                             \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                             \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample) \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)               \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                               \
  X(PFNGLCREATESHADERPROC, CreateShader)                                     \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                                     \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                                   \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                                   \
  X(PFNGLATTACHSHADERPROC, AttachShader)                                     \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                                       \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                     \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                         \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                         \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                             \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                               \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                               \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                                         \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                                         \
  X(PFNGLBUFFERDATAPROC, BufferData)                                         \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)               \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                       \
  X(PFNGLVIEWPORTPROC, Viewport)                                             \
  X(PFNGLENABLEPROC, Enable)                                                 \
  X(PFNGLDISABLEPROC, Disable)                                               \
  X(PFNGLCLEARCOLORPROC, ClearColor)                                         \
  X(PFNGLCLEARPROC, Clear)                                                   \
  X(PFNGLDRAWELEMENTSPROC, DrawElements)                                     \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                         \
  X(PFNGLFINISHPROC, Finish)

struct Gl {
#define FLOOR_MEMBER(type, name) type name = nullptr;
  FLOOR_GL(FLOOR_MEMBER)
#undef FLOOR_MEMBER
};

struct Options {
  bool s2 = false;
  int frames = 20;
  int zlib = 6;
  bool cull_on = true;   // warm frames with GL_CULL_FACE
  bool cull_off = true;  // warm frames without it
  std::string out;
};

// S1: one point light. S2: 4 attenuated point lights, 2 spots, 2 parallel, global ambient.
const char* kVertex = R"(#version 330 core
layout(location = 0) in vec3 aPos;
uniform mat4 uMV, uP;
out vec3 vP, vN;
void main() { vec4 e = uMV * vec4(aPos, 1.0); vP = e.xyz; vN = mat3(uMV) * aPos; gl_Position = uP * e; }
)";

const char* kFragmentS1 = R"(#version 330 core
in vec3 vP, vN;
out vec4 c;
void main() {
  vec3 N = normalize(vN), V = normalize(-vP), L = normalize(vec3(2.0, 2.0, -1.0) - vP);
  vec3 kd = vec3(0.8, 0.3, 0.3);
  float nl = dot(N, L);
  vec3 I = 0.2 * vec3(0.2) + kd * max(nl, 0.0);
  if (nl > 0.0) I += vec3(pow(max(dot(N, normalize(L + V)), 0.0), 32.0));
  c = vec4(clamp(I, 0.0, 1.0), 1.0);
}
)";

const char* kFragmentS2 = R"(#version 330 core
in vec3 vP, vN;
out vec4 c;
vec3 N, V;
const vec3 kd = vec3(0.8, 0.3, 0.3);
vec3 direct(vec3 L, vec3 col) {
  float nl = dot(N, L);
  vec3 r = kd * col * max(nl, 0.0);
  if (nl > 0.0) r += col * pow(max(dot(N, normalize(L + V)), 0.0), 32.0);
  return r;
}
vec3 point(vec3 P, vec3 att) {
  vec3 lv = P - vP; float d = length(lv);
  return direct(lv / d, vec3(0.5)) / (att.x + att.y * d + att.z * d * d);
}
vec3 spot(vec3 P, vec3 A) {
  vec3 L = normalize(P - vP); float cp = dot(-L, normalize(A));
  return cp >= cos(radians(20.0)) ? pow(max(cp, 0.0), 8.0) * direct(L, vec3(0.5)) : vec3(0.0);
}
void main() {
  N = normalize(vN); V = normalize(-vP);
  vec3 I = vec3(0.2) * 0.2;
  I += point(vec3(2, 2, -1), vec3(1, 0.1, 0.01)) + point(vec3(2, -2, -1), vec3(1, 0.1, 0.01));
  I += point(vec3(-2, 2, -1), vec3(1, 0.1, 0.01)) + point(vec3(-2, -2, -1), vec3(1, 0.1, 0.01));
  I += spot(vec3(0, 3, 0), vec3(0, -3, -3)) + spot(vec3(0, -3, 0), vec3(0, 3, -3));
  I += direct(normalize(vec3(0.7071, 0, 0.7071)), vec3(0.3));
  I += direct(normalize(vec3(-0.7071, 0, 0.7071)), vec3(0.3));
  c = vec4(clamp(I, 0.0, 1.0), 1.0);
}
)";

bool write_png(const std::string& path, const std::vector<unsigned char>& rgba, int w, int h,
               int level, std::size_t* bytes) {
  std::FILE* f = path.empty() ? std::tmpfile() : std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    return false;
  }
  png_init_io(png, f);
  png_set_compression_level(png, level);
  png_set_IHDR(png, info, static_cast<png_uint_32>(w), static_cast<png_uint_32>(h), 8,
               PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = h - 1; y >= 0; --y)  // GL rows are bottom-up
    png_write_row(png, &rgba[static_cast<std::size_t>(y) * w * 4]);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  *bytes = static_cast<std::size_t>(std::ftell(f));
  std::fclose(f);
  return true;
}

void perspective(float* m, float fovy_deg, float aspect, float n, float f) {
  const float t = 1.0f / std::tan(fovy_deg * 3.14159265358979f / 360.0f);
  std::memset(m, 0, 16 * sizeof(float));
  m[0] = t / aspect;
  m[5] = t;
  m[10] = (f + n) / (n - f);
  m[11] = -1;
  m[14] = 2 * f * n / (n - f);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const auto t_start = Clock::now();
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scene" && i + 1 < argc)
      o.s2 = std::string(argv[++i]) == "s2";
    else if (a == "--frames" && i + 1 < argc)
      o.frames = std::atoi(argv[++i]);
    else if (a == "--zlib" && i + 1 < argc)
      o.zlib = std::atoi(argv[++i]);
    else if (a == "--out" && i + 1 < argc)
      o.out = argv[++i];
    else if (a == "--cull" && i + 1 < argc) {
      const std::string v = argv[++i];
      o.cull_on = v != "off";
      o.cull_off = v != "on";
    } else {
      std::fprintf(stderr,
                   "usage: shadepipe_floor --scene s1|s2 [--frames N] [--out F] [--zlib L] "
                   "[--cull both|on|off]\n");
      return 2;
    }
  }
  const int w = o.s2 ? 1024 : 512, h = w, slices = o.s2 ? 512 : 64, stacks = slices / 2;
  const int samples = o.s2 ? 4 : 1;

  auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  EGLDisplay dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, nullptr, nullptr)) return 3;
  eglBindAPI(EGL_OPENGL_API);
  // EGL_SURFACE_TYPE defaults to EGL_WINDOW_BIT, which the surfaceless platform never has.
  const EGLint cfg_attr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE};
  EGLConfig cfg = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(dpy, cfg_attr, &cfg, 1, &n) || n < 1) return 3;
  const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION,
                             4,
                             EGL_CONTEXT_MINOR_VERSION,
                             5,
                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                             EGL_NONE};
  EGLContext ctx = eglCreateContext(dpy, cfg, EGL_NO_CONTEXT, ctx_attr);
  if (ctx == EGL_NO_CONTEXT || !eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) return 3;
  Gl gl;
#define FLOOR_LOAD(type, name) gl.name = reinterpret_cast<type>(eglGetProcAddress("gl" #name));
  FLOOR_GL(FLOOR_LOAD)
#undef FLOOR_LOAD
  const auto t_init = Clock::now();

  auto compile = [&](GLenum stage, const char* src) {
    GLuint s = gl.CreateShader(stage);
    gl.ShaderSource(s, 1, &src, nullptr);
    gl.CompileShader(s);
    return s;
  };
  GLuint prog = gl.CreateProgram();
  gl.AttachShader(prog, compile(GL_VERTEX_SHADER, kVertex));
  gl.AttachShader(prog, compile(GL_FRAGMENT_SHADER, o.s2 ? kFragmentS2 : kFragmentS1));
  gl.LinkProgram(prog);
  GLint linked = 0;
  gl.GetProgramiv(prog, GL_LINK_STATUS, &linked);
  if (!linked) return 4;
  const auto t_compile = Clock::now();

  std::vector<float> pos;
  std::vector<unsigned> idx;
  for (int j = 0; j <= stacks; ++j) {
    const double phi = M_PI * j / stacks;
    for (int i = 0; i <= slices; ++i) {
      const double th = 2 * M_PI * i / slices;
      pos.push_back(static_cast<float>(std::sin(phi) * std::sin(th)));
      pos.push_back(static_cast<float>(std::cos(phi)));
      pos.push_back(static_cast<float>(std::sin(phi) * std::cos(th)));
    }
  }
  for (int j = 0; j < stacks; ++j)
    for (int i = 0; i < slices; ++i) {
      const unsigned a = j * (slices + 1) + i, b = a + slices + 1;
      if (j != 0) idx.insert(idx.end(), {a, b, a + 1});
      if (j != stacks - 1) idx.insert(idx.end(), {a + 1, b, b + 1});
    }
  GLuint vao, vbo, ibo;
  gl.GenVertexArrays(1, &vao);
  gl.BindVertexArray(vao);
  gl.GenBuffers(1, &vbo);
  gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
  gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(pos.size() * 4), pos.data(),
                GL_STATIC_DRAW);
  gl.EnableVertexAttribArray(0);
  gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
  gl.GenBuffers(1, &ibo);
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
  gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * 4), idx.data(),
                GL_STATIC_DRAW);

  GLuint fbo[2], rb[3];
  gl.GenFramebuffers(2, fbo);
  gl.GenRenderbuffers(3, rb);
  gl.BindFramebuffer(GL_FRAMEBUFFER, fbo[0]);
  gl.BindRenderbuffer(GL_RENDERBUFFER, rb[0]);
  gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples > 1 ? samples : 0, GL_RGBA8, w, h);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
  gl.BindRenderbuffer(GL_RENDERBUFFER, rb[1]);
  gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples > 1 ? samples : 0,
                                    GL_DEPTH_COMPONENT24, w, h);
  gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[1]);
  if (samples > 1) {
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo[1]);
    gl.BindRenderbuffer(GL_RENDERBUFFER, rb[2]);
    gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, 0, GL_RGBA8, w, h);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[2]);
  }
  gl.UseProgram(prog);
  float mv[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -3, 1}, p[16];
  perspective(p, 45, 1, 0.1f, 100);
  gl.UniformMatrix4fv(gl.GetUniformLocation(prog, "uMV"), 1, GL_FALSE, mv);
  gl.UniformMatrix4fv(gl.GetUniformLocation(prog, "uP"), 1, GL_FALSE, p);
  gl.Enable(GL_DEPTH_TEST);
  gl.Enable(GL_CULL_FACE);  // back faces, counter-clockwise front: GL's defaults
  gl.Viewport(0, 0, w, h);

  std::vector<unsigned char> pixels(static_cast<std::size_t>(w) * h * 4);
  Clock::time_point t_drawn;
  auto frame = [&] {
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo[0]);
    gl.ClearColor(0, 0, 0, 1);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(idx.size()), GL_UNSIGNED_INT, nullptr);
    if (samples > 1) {
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo[0]);
      gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo[1]);
      gl.BlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo[1]);
    }
    gl.Finish();
    t_drawn = Clock::now();
    gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
  };
  frame();
  const auto t_first = Clock::now();
  std::size_t png_bytes = 0;
  if (!write_png(o.out, pixels, w, h, o.zlib, &png_bytes)) return 5;
  const auto t_cold = Clock::now();

  // Warm frames, alternating culling on and off when both are asked for, so that whatever
  // else loads the machine falls on both alike.
  const std::vector<unsigned char> culled = pixels;
  std::size_t differing = 0;  // the most pixels any frame differs from the culled one in
  std::vector<double> render_ms[2], encode_ms[2], draw_ms[2];  // [0] culling on, [1] off
  for (int i = 0; i < o.frames; ++i) {
    for (int mode = 0; mode < 2; ++mode) {
      if (!(mode == 0 ? o.cull_on : o.cull_off)) continue;
      if (mode == 0)
        gl.Enable(GL_CULL_FACE);
      else
        gl.Disable(GL_CULL_FACE);
      const auto a = Clock::now();
      frame();
      const auto b = Clock::now();
      write_png("", pixels, w, h, o.zlib, &png_bytes);
      const auto c = Clock::now();
      render_ms[mode].push_back(ms(a, b));
      draw_ms[mode].push_back(ms(a, t_drawn));
      encode_ms[mode].push_back(ms(b, c));
      std::size_t d = 0;
      for (std::size_t at = 0; at < pixels.size(); at += 4)
        d += std::memcmp(&pixels[at], &culled[at], 4) != 0;
      differing = std::max(differing, d);
    }
  }
  const double render_on = median(render_ms[0]), render_off = median(render_ms[1]);
  // The floor: the faster of the two (a mode not run has no median and does not count).
  const int best = render_ms[0].empty() || (!render_ms[1].empty() && render_off < render_on);
  std::printf(
      "{\"scene\": \"%s\", \"init_ms\": %.2f, \"compile_ms\": %.2f, \"first_frame_ms\": %.2f, "
      "\"cold_to_png_ms\": %.2f, \"warm_render_readback_ms\": %.3f, \"warm_draw_ms\": %.3f, "
      "\"warm_encode_ms\": %.3f, \"floor_culling\": \"%s\", "
      "\"warm_render_readback_cull_ms\": %.3f, \"warm_render_readback_nocull_ms\": %.3f, "
      "\"warm_draw_cull_ms\": %.3f, \"warm_draw_nocull_ms\": %.3f, \"cull_pixels_differing\": %zu, "
      "\"png_bytes\": %zu, \"triangles\": %zu}\n",
      o.s2 ? "s2" : "s1", ms(t_start, t_init), ms(t_init, t_compile), ms(t_compile, t_first),
      ms(t_start, t_cold), median(render_ms[best]), median(draw_ms[best]), median(encode_ms[best]),
      best == 0 ? "on" : "off", render_on, render_off, median(draw_ms[0]), median(draw_ms[1]),
      differing, png_bytes, idx.size() / 3);
  eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  eglDestroyContext(dpy, ctx);
  eglTerminate(dpy);
  return 0;
}
