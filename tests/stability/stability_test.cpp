// Stability tier: the GL renderer at the numerical extremes of docs/MODEL.md#extremes and
// api/NUMERICS.md, against the float64 reference renderer and against itself.
//
// Why it is built like this: each case is rendered on every GL backend into a float colour
// target (RenderOptions::float_output), so that a NaN or an infinity that 8 bits would hide
// is seen, and by render_reference in double. The scenes use surfaces both renderers see
// identically: planes and cubes (ray-cast exactly by the reference, flat in GL), inline
// meshes and gouraud spheres (rasterised from the same triangles by both). What is left
// between the two is float rounding, so most tolerances are one level, the rounding
// allowance of api/NUMERICS.md section 6. Object boundaries are the exception (see
// stability_support.hpp). Images are 64 pixels or smaller except where a case is about size.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <shadepipe/image.hpp>
#include <shadepipe/mesh.hpp>
#include <shadepipe/reference.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "gl_fixture.hpp"
#include "reference/lighting.hpp"
#include "scene/frame.hpp"
#include "stability/stability_support.hpp"

namespace shadepipe {
namespace {

using stability::compare_with_reference;
using stability::expect_pixel;
using stability::expect_within;
using stability::level;
using stability::render_gl;
using stability::render_ref;
using stability::Tolerance;

const Backend kBackends[] = {Backend::egl_device, Backend::egl_surfaceless, Backend::osmesa};

std::string label(Backend b) {
  std::string s(to_string(b));
  for (char& c : s)
    if (c == '-') c = '_';
  return s;
}

std::string label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  std::string out;
  for (const char c : std::string(buf))
    if (c != '+') out += c == '.' ? 'p' : c == '-' ? 'm' : c;
  return out;
}

std::string label(Reflection r) {
  return r == Reflection::phong ? "phong" : "blinn_phong";
}

std::string label(Shading s) {
  return s == Shading::phong ? "phong" : s == Shading::gouraud ? "gouraud" : "flat";
}

// The thresholds used by most comparisons.
//
// Same surface, float against double: one level, the allowance of api/NUMERICS.md section 6
// (a float result within a few ulps of a value that rounds to n + 0.5 may round either way).
// 0.5% of the pixels may be more than 2 levels off: those are pixels whose centre lies within
// rounding of an object's edge (or of a cube's crease), which the two renderers may give to
// different sides; at 64 x 64 that is at most 20 pixels, against ~300 boundary pixels.
constexpr Tolerance kSameSurface{1, 0.5};
// GL against GL after a change that the double-precision front end absorbs (the whole scene
// translated or scaled, normals or light directions rescaled, a spot cone that contains
// everything, another near plane): the float inputs GL gets differ by an ulp at most, which
// moves a result by a level at most; a pixel centre within an ulp of an edge could change
// sides, so a few pixels (0.1%, 4 at 64 x 64) may be off further.
constexpr Tolerance kGlInvariant{1, 0.1};
// GL against GL when the float inputs are bit-identical: the same commands render the same.
constexpr Tolerance kIdentical{0, 0.0};

Light point_light(const glm::dvec3& position, const glm::dvec3& colour,
                  const glm::dvec3& attenuation = {1.0, 0.0, 0.0}) {
  Light l;
  l.position = glm::dvec4(position, 1.0);
  l.ambient = glm::dvec3(0.05);
  l.diffuse = colour;
  l.specular = colour;
  l.attenuation = attenuation;
  return l;
}

Light parallel_light(const glm::dvec3& from, const glm::dvec3& colour) {
  Light l = point_light(glm::dvec3(0.0), colour);
  l.position = glm::dvec4(from, 0.0);
  return l;
}

Light spot_light(const glm::dvec3& position, const glm::dvec3& direction, double cutoff_deg,
                 double exponent, const glm::dvec3& colour) {
  Light l = point_light(position, colour);
  l.spot = Spot{direction, cutoff_deg, exponent};
  return l;
}

Material material(const glm::dvec3& diffuse, double shininess = 32.0) {
  Material m;
  m.ambient = diffuse * 0.3;
  m.diffuse = glm::dvec4(diffuse, 1.0);
  m.specular = glm::dvec3(0.7);
  m.shininess = shininess;
  return m;
}

Object object(const std::string& name, MeshSource mesh, const std::string& mat,
              const glm::dmat4& model, std::optional<Shading> shading = std::nullopt) {
  Object o;
  o.name = name;
  o.mesh = std::move(mesh);
  o.material = mat;
  o.model = model;
  o.shading = shading;
  return o;
}

glm::dmat4 place(const glm::dvec3& t, const glm::dvec3& axis = {0, 1, 0}, double deg = 0.0,
                 const glm::dvec3& scale = glm::dvec3(1.0)) {
  return compose_transform(t, axis, deg, scale);
}

/// A scene with nothing in it yet: a transparent background (so that coverage shows in
/// alpha), the default camera at (0, 0, 3).
Scene empty_scene(int size = 64) {
  Scene s;
  s.width = s.height = size;
  s.background = glm::dvec4(0.0);
  s.global_ambient = glm::dvec3(0.05);
  return s;
}

/// The workhorse: a wall filling the view, a rotated cube in front of it and a gouraud
/// sphere beside the cube, lit by a point, a parallel and a spot light.
Scene composite_scene(int size = 64) {
  Scene s = empty_scene(size);
  s.camera.eye = {0.4, 0.9, 3.2};
  s.materials["wall"] = material({0.35, 0.55, 0.75});
  s.materials["cube"] = material({0.8, 0.3, 0.25});
  s.materials["ball"] = material({0.3, 0.8, 0.35});
  s.objects.push_back(
      object("wall", PlaneMesh{6.0, 1}, "wall", place({0, 0, -1.2}, {1, 0, 0}, 90.0)));
  s.objects.push_back(
      object("cube", CubeMesh{1.0}, "cube", place({-0.35, 0.05, 0.2}, {1, 1, 0.3}, 40.0)));
  s.objects.push_back(object("ball", SphereMesh{0.45, 64, 32}, "ball", place({0.85, -0.45, 0.3}),
                             Shading::gouraud));
  s.lights.push_back(point_light({1.5, 1.8, 2.0}, {0.9, 0.9, 0.85}, {1.0, 0.05, 0.01}));
  s.lights.push_back(parallel_light({-0.4, 0.6, 1.0}, {0.3, 0.3, 0.35}));
  s.lights.push_back(spot_light({-1.0, 1.5, 1.5}, {1.0, -1.5, -1.5}, 25.0, 8.0, {0.5, 0.5, 0.7}));
  return s;
}

void set_shininess(Scene& scene, double shininess) {
  for (auto& [name, m] : scene.materials) m.shininess = shininess;
}

/// A camera-facing wall (the plane y = 0 turned to face +z), filling the view.
Scene wall_scene(int size = 64) {
  Scene s = empty_scene(size);
  s.materials["wall"] = material({0.8, 0.6, 0.4});
  s.objects.push_back(object("wall", PlaneMesh{4.0, 1}, "wall", place({0, 0, 0}, {1, 0, 0}, 90.0)));
  return s;
}

/// Copies `scene` with the camera, every object and every world-space light moved by `t`.
Scene translated(Scene scene, const glm::dvec3& t) {
  scene.camera.eye += t;
  scene.camera.target += t;
  for (Object& o : scene.objects) o.model = glm::translate(glm::dmat4(1.0), t) * o.model;
  for (Light& l : scene.lights)
    if (l.space == LightSpace::world && l.position.w != 0.0)
      l.position += glm::dvec4(t * l.position.w, 0.0);
  return scene;
}

/// Copies `scene` with everything (camera, near and far included) scaled by k about the
/// origin, and the attenuation rescaled so that att stays the same function of d / k.
Scene scaled(Scene scene, double k) {
  scene.camera.eye *= k;
  scene.camera.target *= k;
  scene.camera.near *= k;
  scene.camera.far *= k;
  for (Object& o : scene.objects) o.model = glm::scale(glm::dmat4(1.0), glm::dvec3(k)) * o.model;
  for (Light& l : scene.lights) {
    if (l.position.w != 0.0) l.position = glm::dvec4(glm::dvec3(l.position) * k, l.position.w);
    l.attenuation = {l.attenuation.x, l.attenuation.y / k, l.attenuation.z / (k * k)};
  }
  return scene;
}

// ---------------------------------------------------------------------------------------
// Every test runs once per backend; the values a case sweeps are looped over inside it (with
// a trace and image labels naming the value), which keeps the suite to a few dozen processes.

class Stability : public ::testing::TestWithParam<Backend> {};

INSTANTIATE_TEST_SUITE_P(Backends, Stability, ::testing::ValuesIn(kBackends),
                         [](const auto& p) { return label(p.param); });

constexpr Reflection kReflections[] = {Reflection::blinn_phong, Reflection::phong};

// ---------------------------------------------------------------------------------------
// Shininess

// Shininess from 0 to 1e6 on every surface, with both reflection models.
TEST_P(Stability, ShininessFromZeroToAMillion) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  for (const double shininess : {0.0, 1e-6, 1.0, 128.0, 1e4, 1e6}) {
    for (const Reflection reflection : kReflections) {
      const std::string name = "s_" + label(shininess) + "_" + label(reflection);
      SCOPED_TRACE(name);
      Scene scene = composite_scene();
      set_shininess(scene, shininess);
      scene.reflection = reflection;
      // The highlight is c^s for a cosine c that float computes to a few ulps (~2e-7): a
      // relative error of about s * 2e-7 of a term of at most 1, i.e. 255 * s * 2e-7 levels
      // on top of the rounding level. That is nothing up to s = 1e4 (0.5 levels) and up to
      // ~50 levels at s = 1e6, where the highlight is a pixel or two wide: those pixels
      // (0.1%) may also be more than 2 levels off.
      const int highlight = static_cast<int>(std::ceil(255.0 * shininess * 2e-7));
      const Tolerance tol{1 + highlight,
                          kSameSurface.percent_over_two + (highlight > 1 ? 0.1 : 0.0)};
      compare_with_reference(renderer, scene, tol, name);

      // The peak itself: a light at the eye in front of the wall puts N.H = R.V = 1 exactly
      // at the centre pixel of an odd-sized image, whatever s is (the composite's highlights
      // fall between pixel centres once s is large).
      Scene peak = wall_scene(65);
      set_shininess(peak, shininess);
      peak.reflection = reflection;
      peak.lights.push_back(point_light(peak.camera.eye, {0.5, 0.5, 0.5}));
      const auto c = compare_with_reference(renderer, peak, tol, name + "_peak");
      ASSERT_TRUE(c);
      const Material& m = peak.materials["wall"];
      const glm::dvec3 at_peak =
          m.ambient * (peak.global_ambient + 0.05) + glm::dvec3(m.diffuse) * 0.5 + m.specular * 0.5;
      expect_pixel(*c.ref, 32, 32, glm::dvec4(at_peak, 1.0), "reference at the peak");
    }
  }
}

// 0^0 = 1: with shininess 0 the highlight is ks * Ls wherever N.L > 0, and nothing on the
// unlit side. The cube turned 45 degrees shows a lit face (right) and an unlit one (left);
// with ka = kd = 0 the lit face is exactly ks and the unlit one exactly black.
TEST_P(Stability, ShininessZeroIsAConstantHighlightWhereLit) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = empty_scene();
  Material m;
  m.ambient = glm::dvec3(0.0);
  m.diffuse = glm::dvec4(0.0, 0.0, 0.0, 1.0);
  m.specular = {0.2, 0.4, 0.6};
  m.shininess = 0.0;
  scene.materials["m"] = m;
  scene.global_ambient = glm::dvec3(0.0);
  scene.objects.push_back(object("cube", CubeMesh{1.2}, "m", place({0, 0, 0}, {0, 1, 0}, 45.0)));
  Light light = parallel_light({1.0, 0.0, 0.3}, glm::dvec3(1.0));
  light.ambient = glm::dvec3(0.0);
  scene.lights.push_back(light);
  for (const Reflection r : kReflections) {
    SCOPED_TRACE(label(r));
    scene.reflection = r;
    const auto c = compare_with_reference(renderer, scene, kSameSurface, label(r));
    ASSERT_TRUE(c);
    for (const FloatImage* img : {&c.gl->float_image, &*c.ref}) {
      const std::string what = img == &*c.ref ? "reference" : "GL";
      expect_pixel(*img, 42, 32, {0.2, 0.4, 0.6, 1.0}, what + ", lit face");
      expect_pixel(*img, 21, 32, {0.0, 0.0, 0.0, 1.0}, what + ", unlit face");
      expect_pixel(*img, 2, 2, {0.0, 0.0, 0.0, 0.0}, what + ", background");
    }
  }
}

// ---------------------------------------------------------------------------------------
// Where L or H is undefined

// A point light on the plane itself, right under the centre pixel of an odd-sized image seen
// straight down (every matrix here is exact). At that pixel L is undefined; the documented
// limit is L = N, d = 0, so the pixel is ka La + kd Ld att(0): with c = (0, 0, 1) att(0)
// saturates and the pixel is white. Everywhere else L lies in the plane: N.L is 0 up to
// rounding, and the plane shows its ambient colour.
//
// Specular is off (ks = 0) on purpose: with the whole plane on the light's terminator, the
// gate "N.L > 0" of the specular term is decided by the sign of a rounding error at every
// pixel, in either renderer. That is the model's own discontinuity, not a renderer's error.
// (Next to the light, 1 / d^2 ~ 700 would amplify a rounding error of N.L to a level or
// more; GL interpolates the plane's constant depth exactly here, so it stays at 0.)
TEST_P(Stability, LightOnTheSurfaceTakesTheLimitLEqualsN) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = empty_scene(65);
  scene.camera.eye = {0, 3, 0};
  scene.camera.up = {0, 0, -1};
  scene.global_ambient = glm::dvec3(0.0);
  Material m = material({0.8, 0.3, 0.3});
  m.ambient = glm::dvec3(0.1);
  m.specular = glm::dvec3(0.0);
  scene.materials["m"] = m;
  scene.objects.push_back(object("plane", PlaneMesh{4.0, 1}, "m", glm::dmat4(1.0)));
  for (const glm::dvec3 attenuation : {glm::dvec3(1, 0, 0), glm::dvec3(0, 0, 1)}) {
    const bool inverse_square = attenuation.x == 0.0;
    const std::string name = inverse_square ? "inverse_square" : "constant";
    SCOPED_TRACE(name);
    Light light = point_light({0, 0, 0}, glm::dvec3(1.0), attenuation);
    light.ambient = glm::dvec3(0.2);
    scene.lights = {light};
    const auto c = compare_with_reference(renderer, scene, kSameSurface, name);
    ASSERT_TRUE(c);
    const glm::dvec3 at_light =
        inverse_square ? glm::dvec3(1.0) : glm::dvec3(0.02) + glm::dvec3(m.diffuse);
    for (const FloatImage* img : {&c.gl->float_image, &*c.ref}) {
      const std::string what = img == &*c.ref ? "reference" : "GL";
      expect_pixel(*img, 32, 32, glm::dvec4(at_light, 1.0), what + ", at the light");
      expect_pixel(*img, 5, 60, {0.02, 0.02, 0.02, 1.0}, what + ", away from the light");
    }
  }
}

// L = -V: a wall facing away from the camera (drawn with its own normal), lit from behind
// along the view axis. At the centre pixel of an odd-sized image L + V = 0 and H is
// undefined; the documented limit is no Blinn-Phong highlight. With shininess 0 every other
// lit pixel has the constant highlight ks, so the centre pixel stands out by exactly ks.
// Phong's R is defined there (R = -V, max(R.V, 0)^0 = 1): no hole.
TEST_P(Stability, LightBehindTheSurfaceAlongTheViewHasNoBlinnHighlight) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = empty_scene(65);
  scene.global_ambient = glm::dvec3(0.0);
  Material m;
  m.ambient = glm::dvec3(0.0);
  m.diffuse = glm::dvec4(0.5, 0.5, 0.5, 1.0);
  m.specular = glm::dvec3(0.25);
  m.shininess = 0.0;
  scene.materials["m"] = m;
  scene.objects.push_back(
      object("wall", PlaneMesh{4.0, 1}, "m", place({0, 0, 0}, {1, 0, 0}, -90.0)));
  Light light = parallel_light({0, 0, -1}, glm::dvec3(1.0));
  light.ambient = glm::dvec3(0.0);
  scene.lights.push_back(light);
  for (const Reflection r : kReflections) {
    SCOPED_TRACE(label(r));
    scene.reflection = r;
    const auto c = compare_with_reference(renderer, scene, kSameSurface, label(r));
    ASSERT_TRUE(c);
    const double centre = r == Reflection::blinn_phong ? 0.5 : 0.75;
    for (const FloatImage* img : {&c.gl->float_image, &*c.ref}) {
      const std::string what = img == &*c.ref ? "reference" : "GL";
      expect_pixel(*img, 32, 32, {centre, centre, centre, 1.0}, what + ", L = -V");
      expect_pixel(*img, 33, 32, {0.75, 0.75, 0.75, 1.0}, what + ", next to it");
      expect_pixel(*img, 10, 50, {0.75, 0.75, 0.75, 1.0}, what + ", elsewhere");
    }
  }
}

// A point light and a spot light at the eye (one given in world space, one in view space):
// L = V everywhere, so H = V for Blinn-Phong and R.V = 2 (N.V)^2 - 1 for Phong.
TEST_P(Stability, LightAtTheEye) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = composite_scene();
  scene.lights.clear();
  scene.lights.push_back(point_light(scene.camera.eye, {0.6, 0.6, 0.6}, {1.0, 0.0, 0.02}));
  Light head = spot_light({0, 0, 0}, {0, 0, -1}, 20.0, 2.0, {0.5, 0.4, 0.3});
  head.space = LightSpace::view;
  scene.lights.push_back(head);
  for (const Reflection r : kReflections) {
    SCOPED_TRACE(label(r));
    scene.reflection = r;
    compare_with_reference(renderer, scene, kSameSurface, label(r));
  }
}

// ---------------------------------------------------------------------------------------
// Kinds of light

// Three parallel lights, from above, from the side and from below; and a parallel light's
// direction may have any length: 1e-150 and 1e150 times a direction render like the direction.
TEST_P(Stability, ParallelLights) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = composite_scene();
  scene.lights.clear();
  scene.lights.push_back(parallel_light({1, 1, 1}, {0.5, 0.45, 0.4}));
  scene.lights.push_back(parallel_light({-1, 0.2, 0.5}, {0.2, 0.25, 0.3}));
  scene.lights.push_back(parallel_light({0, -1, 0.3}, {0.15, 0.1, 0.1}));
  for (const Reflection r : kReflections) {
    SCOPED_TRACE(label(r));
    scene.reflection = r;
    const auto base = compare_with_reference(renderer, scene, kSameSurface, label(r));
    ASSERT_TRUE(base);
    for (const double k : {1e-150, 1e150}) {
      Scene s = scene;
      for (Light& l : s.lights) l.position = glm::dvec4(glm::dvec3(l.position) * k, 0.0);
      const auto out = render_gl(renderer, s);
      ASSERT_TRUE(out);
      // Only the rounding of the normalised direction differs: an ulp, a level at most.
      expect_within(out->image, base.gl->image, {}, kGlInvariant,
                    label(r) + "_direction_times_" + label(k));
    }
  }
}

// Several lights of each kind at once: three point lights (one with quadratic attenuation),
// three parallel lights and three spot lights with different cutoffs and exponents.
TEST_P(Stability, SeveralLightsOfEachKind) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = composite_scene();
  scene.lights.clear();
  scene.lights.push_back(point_light({1.5, 1.8, 2.0}, {0.3, 0.3, 0.25}));
  scene.lights.push_back(point_light({-1.5, 0.5, 1.0}, {0.2, 0.1, 0.1}, {0.5, 0.2, 0.1}));
  scene.lights.push_back(point_light({0.5, -1.0, 1.5}, {0.1, 0.2, 0.3}, {0.0, 0.0, 1.0}));
  scene.lights.push_back(parallel_light({1, 1, 1}, {0.15, 0.15, 0.15}));
  scene.lights.push_back(parallel_light({-1, 0.2, 0.5}, {0.1, 0.15, 0.1}));
  scene.lights.push_back(parallel_light({0, -1, 0.3}, {0.1, 0.05, 0.1}));
  scene.lights.push_back(
      spot_light({-1.0, 1.5, 1.5}, {1.0, -1.5, -1.5}, 25.0, 8.0, {0.3, 0.3, 0.4}));
  scene.lights.push_back(spot_light({1.0, 1.0, 2.0}, {-0.5, -0.5, -1.0}, 60.0, 0.0, {0.2, 0.1, 0}));
  scene.lights.push_back(spot_light({0.0, 0.0, 2.5}, {0.0, 0.0, -1.0}, 10.0, 50.0, {0, 0.2, 0.3}));
  for (const Reflection r : kReflections) {
    SCOPED_TRACE(label(r));
    scene.reflection = r;
    compare_with_reference(renderer, scene, kSameSurface, label(r));
  }
}

// A spot light in front of the wall, with cutoff 0, 30 and 90 degrees and exponent 0 and
// 1e4. cutoff 0 is a cone of one ray, and no pixel centre lies on it: only the spot's
// ambient term is left. cutoff 90 is the half-space in front of the light, which here holds
// the whole wall, so the spot renders like a point light; exponent 1e4 makes a
// highlight-sized spot, as sensitive to float rounding as shininess 1e4 (0.5 levels).
TEST_P(Stability, SpotCutoffsAndExponents) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  for (const double cutoff : {0.0, 30.0, 90.0}) {
    for (const double exponent : {0.0, 1e4}) {
      const std::string name = "cutoff_" + label(cutoff) + "_exponent_" + label(exponent);
      SCOPED_TRACE(name);
      Scene scene = wall_scene();
      scene.lights.push_back(spot_light({0.3, 0.2, 1.5}, {0, 0, -1}, cutoff, exponent, {1, 1, 1}));
      const auto c = compare_with_reference(renderer, scene, kSameSurface, name);
      ASSERT_TRUE(c);
      if (cutoff == 0.0) {
        const glm::dvec3 ambient =
            scene.materials["wall"].ambient * (scene.global_ambient + glm::dvec3(0.05));
        for (const FloatImage* img : {&c.gl->float_image, &*c.ref})
          for (const auto [x, y] : {std::array{32, 32}, std::array{39, 27}, std::array{40, 28}})
            expect_pixel(*img, x, y, glm::dvec4(ambient, 1.0), "cutoff 0");
      }
      if (cutoff == 90.0 && exponent == 0.0) {
        Scene point = scene;
        point.lights[0].spot.reset();
        const auto p = render_gl(renderer, point);
        ASSERT_TRUE(p);
        expect_within(c.gl->image, p->image, {}, kGlInvariant, name + "_vs_point");
      }
    }
  }
}

// cutoff 90 with the axis along the wall: the boundary of the half-space crosses the wall
// between two pixel rows; below it the wall is lit (exponent 0: fully), above it not.
TEST_P(Stability, SpotCutoffNinetyIsAHalfSpace) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = wall_scene();
  scene.global_ambient = glm::dvec3(0.0);
  Light spot = spot_light({0.0, 0.0, 0.5}, {0, -1, 0}, 90.0, 0.0, {1, 1, 1});
  spot.ambient = glm::dvec3(0.0);
  scene.lights.push_back(spot);
  const auto c = compare_with_reference(renderer, scene, kSameSurface);
  ASSERT_TRUE(c);
  for (const FloatImage* img : {&c.gl->float_image, &*c.ref}) {
    EXPECT_EQ(img->pixel(32, 31)[0], 0.0) << "just above the boundary";
    EXPECT_GT(img->pixel(32, 32)[0], 0.5) << "just below the boundary";
  }
}

// Attenuation denominators of 1e-30 (and 1e-40, below float's normal range): att is 1e30 or
// more, so every lit surface saturates to white, and the unlit faces of the cube keep only
// their ambient colour. No infinity and no NaN either way.
TEST_P(Stability, AttenuationNearZeroSaturatesToWhiteWhereLit) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = wall_scene();
  scene.camera.eye = {0.5, 0.8, 3.0};
  scene.materials["cube"] = material({0.8, 0.3, 0.25});
  scene.objects.push_back(
      object("cube", CubeMesh{1.0}, "cube", place({-0.2, 0.0, 0.6}, {1, 1, 0.3}, 40.0)));
  for (const glm::dvec3 attenuation : {glm::dvec3(1e-30, 0, 0), glm::dvec3(0, 1e-30, 0),
                                       glm::dvec3(0, 0, 1e-30), glm::dvec3(1e-40, 0, 0)}) {
    const std::string name =
        "c_" + label(attenuation.x) + "_" + label(attenuation.y) + "_" + label(attenuation.z);
    SCOPED_TRACE(name);
    scene.lights = {point_light({1.2, 1.0, 1.8}, {1, 1, 1}, attenuation)};
    const auto c = compare_with_reference(renderer, scene, kSameSurface, name);
    ASSERT_TRUE(c);
    for (const FloatImage* img : {&c.gl->float_image, &*c.ref})
      expect_pixel(*img, 4, 4, {1, 1, 1, 1}, "lit wall");
  }
}

// ---------------------------------------------------------------------------------------
// Inline meshes: input normals and degenerate triangles

enum class NormalInput { unit, none, zero, corrupted };

/// A 9 x 9 height field over [-1, 1]^2 with y = 0.35 (1 - x^2)(1 - z^2). Its normals are
/// given per `mode`: exact and unit, absent, all zero, or "corrupted": every fourth zero,
/// others scaled by 1e-3 or 1e3 or left at their unnormalised length.
InlineMesh bump_mesh(NormalInput mode, double normal_scale = 1.0) {
  constexpr int n = 8;
  InlineMesh m;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double x = -1.0 + 2.0 * j / n, z = -1.0 + 2.0 * i / n;
      m.positions.insert(m.positions.end(), {x, 0.35 * (1 - x * x) * (1 - z * z), z});
      glm::dvec3 normal(0.7 * x * (1 - z * z), 1.0, 0.7 * z * (1 - x * x));  // (-dy/dx, 1, -dy/dz)
      const int k = i * (n + 1) + j;
      switch (mode) {
        case NormalInput::unit:
          normal = glm::normalize(normal) * normal_scale;
          break;
        case NormalInput::none:
          break;
        case NormalInput::zero:
          normal = glm::dvec3(0.0);
          break;
        case NormalInput::corrupted: {
          const double scale[4] = {0.0, 1e-3, 1e3, 1.0};
          normal *= scale[k % 4];
          break;
        }
      }
      if (mode != NormalInput::none)
        m.normals.insert(m.normals.end(), {normal.x, normal.y, normal.z});
    }
  }
  const auto v = [](int i, int j) { return std::uint32_t(i * (n + 1) + j); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      m.indices.insert(m.indices.end(), {v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j),
                                         v(i + 1, j + 1), v(i, j + 1)});
  return m;
}

/// The bump mesh plus zero-area triangles: a repeated vertex, three collinear grid vertices
/// (the edge z = -1, where y = 0), three identical new vertices and three collinear new ones
/// (the new ones with zero normals, which no face can repair).
InlineMesh with_degenerate_triangles(InlineMesh m) {
  const auto base = std::uint32_t(m.positions.size() / 3);
  m.positions.insert(m.positions.end(), {0.2, 0.5, 0.1, 0.2, 0.5, 0.1, 0.2, 0.5, 0.1,  //
                                         0.1, 0.6, 0.0, 0.2, 0.6, 0.0, 0.4, 0.6, 0.0});
  if (!m.normals.empty()) m.normals.resize(m.positions.size(), 0.0);
  m.indices.insert(m.indices.end(), {0, 0, 1, 0, 1, 2, base, base + 1, base + 2, base + 3, base + 4,
                                     base + 5, 40, 41, 40});
  return m;
}

Scene bump_scene(InlineMesh mesh, Shading shading) {
  Scene s = empty_scene();
  s.camera.eye = {0.3, 2.0, 2.2};
  s.camera.target = {0.0, 0.1, 0.0};
  s.materials["m"] = material({0.7, 0.5, 0.3});
  s.objects.push_back(object("bump", std::move(mesh), "m", glm::dmat4(1.0), shading));
  s.lights.push_back(point_light({1.0, 2.0, 1.5}, {0.9, 0.9, 0.9}));
  s.lights.push_back(parallel_light({-1.0, 0.5, 0.2}, {0.2, 0.2, 0.3}));
  return s;
}

constexpr Shading kShadings[] = {Shading::phong, Shading::gouraud, Shading::flat};

// Zero normals are recomputed from the faces around the vertex and non-unit ones normalised,
// in build_mesh, which both renderers share: the GL image matches the reference, and all
// zero normals render exactly like no normals at all.
TEST_P(Stability, ZeroLengthAndNonUnitNormals) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  for (const Shading shading : kShadings) {
    SCOPED_TRACE(label(shading));
    const std::string name = label(shading);
    compare_with_reference(renderer, bump_scene(bump_mesh(NormalInput::corrupted), shading),
                           kSameSurface, name);
    const auto none = render_gl(renderer, bump_scene(bump_mesh(NormalInput::none), shading));
    const auto zero = render_gl(renderer, bump_scene(bump_mesh(NormalInput::zero), shading));
    ASSERT_TRUE(none && zero);
    // Both repair to bit-identical normals: the same upload, the same image.
    expect_within(zero->image, none->image, {}, kIdentical, name + "_zero_vs_no_normals");
    const auto unit = render_gl(renderer, bump_scene(bump_mesh(NormalInput::unit), shading));
    ASSERT_TRUE(unit);
    for (const double k : {1e-300, 1e-3, 1e3, 1e300}) {
      const auto out = render_gl(renderer, bump_scene(bump_mesh(NormalInput::unit, k), shading));
      ASSERT_TRUE(out);
      // Normalising k n rounds differently from normalising n: an ulp, a level at most.
      expect_within(out->image, unit->image, {}, kGlInvariant, name + "_normals_times_" + label(k));
    }
  }
}

// Zero-area triangles cover no sample, and their zero face normals neither enter the
// normals of the vertices they share nor produce NaN: the mesh renders exactly as without
// them, and like the reference.
TEST_P(Stability, DegenerateTriangles) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  for (const Shading shading : kShadings) {
    for (const NormalInput mode : {NormalInput::corrupted, NormalInput::none}) {
      const std::string name =
          label(shading) + (mode == NormalInput::none ? "_no_normals" : "_corrupted_normals");
      SCOPED_TRACE(name);
      const auto with = compare_with_reference(
          renderer, bump_scene(with_degenerate_triangles(bump_mesh(mode)), shading), kSameSurface,
          name);
      const auto without = render_gl(renderer, bump_scene(bump_mesh(mode), shading));
      ASSERT_TRUE(with && without);
      expect_within(with.gl->image, without->image, {}, kIdentical, name + "_with_vs_without");
    }
  }
}

// ---------------------------------------------------------------------------------------
// Transforms

// A scale of (1, 1e-6, 1) on a sphere, a cube and the bump: a thin disc, a thin slab and an
// almost flat sheet, seen from above. Normals go through the cofactor matrix, rescaled to a
// largest entry of 1 (diag(1e-6, 1, 1e-6)), so float keeps them: the tops are lit like
// planes facing +y. The reference ray-casts the exact ellipsoid and slab.
//
// near = 1.5 (the objects are ~3 away) keeps the depth buffer's resolution (~2e-7 there)
// well under the 2e-6 between the top and the bottom of the flattened shapes.
TEST_P(Stability, NonUniformScaleOfOneMillionth) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = empty_scene();
  scene.camera.eye = {0.0, 2.2, 2.0};
  scene.camera.near = 1.5;
  scene.camera.far = 10.0;
  scene.materials["a"] = material({0.8, 0.4, 0.3});
  scene.materials["b"] = material({0.3, 0.5, 0.8});
  scene.materials["c"] = material({0.5, 0.7, 0.3});
  const glm::dvec3 flat(1.0, 1e-6, 1.0);
  scene.objects.push_back(
      object("disc", SphereMesh{0.6, 128, 64}, "a", place({-0.6, 0, -0.3}, {0, 1, 0}, 0, flat)));
  scene.objects.push_back(
      object("slab", CubeMesh{0.9}, "b", place({0.65, 0, -0.2}, {0, 1, 0}, 30.0, flat)));
  scene.objects.push_back(object("sheet", bump_mesh(NormalInput::none), "c",
                                 place({0.0, 0, 0.9}, {0, 1, 0}, 0, {0.5, 1e-6, 0.4}),
                                 Shading::gouraud));
  scene.lights.push_back(point_light({0.5, 2.0, 1.0}, {0.9, 0.9, 0.9}));
  scene.lights.push_back(parallel_light({-1.0, 1.0, 0.5}, {0.2, 0.2, 0.2}));
  // The disc is a 128-gon in GL and an ellipse in the reference: they differ by 3e-4 of its
  // radius, inside the boundary pixels; and the normals of GL's outermost ring of triangles
  // turn from +y to horizontal within 1e-6 of the rim. Same surface otherwise.
  compare_with_reference(renderer, scene, kSameSurface);
}

// A zero scale (1, 0, 1) flattens the bump into the plane y = 0. Its normal matrix (the
// cofactor matrix, diag(0, 1, 0)) still maps every normal to +y, so the square is lit as a
// square: like the reference, and (phong) like a plane mesh in its place.
TEST_P(Stability, ZeroScaleFlattensAndStaysLit) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  for (const Shading shading : kShadings) {
    SCOPED_TRACE(label(shading));
    Scene scene = bump_scene(bump_mesh(NormalInput::unit), shading);
    scene.objects[0].model = place({0, 0, 0}, {0, 1, 0}, 20.0, {1.0, 0.0, 1.0});
    const auto c = compare_with_reference(renderer, scene, kSameSurface, label(shading));
    ASSERT_TRUE(c);
    if (shading != Shading::phong) continue;
    Scene plane = scene;
    plane.objects[0].mesh = PlaneMesh{2.0, 1};
    plane.objects[0].model = place({0, 0, 0}, {0, 1, 0}, 20.0);
    const auto p = render_gl(renderer, plane);
    ASSERT_TRUE(p);
    // The same plane with the same normal, but from other triangles: interpolation rounds
    // differently (a level), and edge pixels may fall otherwise.
    expect_within(c.gl->image, p->image, stability::boundary_mask(plane), kSameSurface,
                  "flattened_vs_plane");
  }
}

// Zero scales that leave no area: (1, 0, 1) turns a sphere into a disc (both hemispheres in
// one plane, so which one a pixel shows is a depth tie: no comparison with the reference,
// only finite values and the disc drawn); (1, 0, 0) and (0, 0, 0) leave a line and a point
// that cover no pixel at all.
TEST_P(Stability, ZeroScaleIsFiniteAndCoversNothingWhenDegenerate) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = empty_scene();
  scene.camera.eye = {0.0, 2.5, 1.5};
  scene.materials["a"] = material({0.8, 0.4, 0.3});
  scene.objects.push_back(
      object("disc", SphereMesh{1.0, 64, 32}, "a", place({0, 0, 0}, {0, 1, 0}, 0, {1, 0, 1})));
  scene.lights.push_back(point_light({0.5, 2.0, 1.0}, {0.9, 0.9, 0.9}));
  for (const Shading shading : kShadings) {
    SCOPED_TRACE(label(shading));
    scene.shading = shading;
    const auto gl = render_gl(renderer, scene);
    const auto ref = render_ref(scene);
    ASSERT_TRUE(gl && ref);
    EXPECT_EQ(gl->float_image.pixel(32, 32)[3], 1.0) << "the disc covers the centre";
  }
  for (const glm::dvec3 k : {glm::dvec3(1, 0, 0), glm::dvec3(0, 0, 0)}) {
    scene.objects[0].model = place({0, 0, 0}, {0, 1, 0}, 0, k);
    const auto gl = render_gl(renderer, scene);
    ASSERT_TRUE(gl);
    for (const double v : gl->float_image.rgba) ASSERT_EQ(v, 0.0) << "nothing is covered";
  }
}

// The whole scene (camera, objects, lights) moved by 1e3, 1e5 and 1e7: matrices are composed
// in double, so the eye-space inputs GL gets are those of the original scene up to ~1e-9.
TEST_P(Stability, TranslatedSceneRendersLikeTheOriginal) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  const Scene original = composite_scene();
  const auto a = render_gl(renderer, original);
  ASSERT_TRUE(a);
  for (const double distance : {1e3, 1e5, 1e7}) {
    const std::string name = "moved_" + label(distance);
    SCOPED_TRACE(name);
    const Scene moved = translated(original, distance * glm::dvec3(0.6, -0.48, 0.64));
    const auto b = compare_with_reference(renderer, moved, kSameSurface, name);
    ASSERT_TRUE(b);
    expect_within(b.gl->image, a->image, {}, kGlInvariant, name + "_vs_original");
  }
}

// The whole scene scaled by 1e-6 .. 1e6 about the origin, near and far and the attenuation
// with it: every rule of the model is scale-invariant (the light-on-surface threshold is
// relative to the distance from the eye), and float has the same relative precision at
// every one of these magnitudes.
TEST_P(Stability, ScaledSceneRendersLikeTheOriginal) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  const Scene original = composite_scene();
  const auto a = render_gl(renderer, original);
  ASSERT_TRUE(a);
  for (const double k : {1e-6, 1e-3, 1e3, 1e6}) {
    const std::string name = "scaled_" + label(k);
    SCOPED_TRACE(name);
    const auto b = compare_with_reference(renderer, scaled(original, k), kSameSurface, name);
    ASSERT_TRUE(b);
    expect_within(b.gl->image, a->image, {}, kGlInvariant, name + "_vs_original");
  }
}

// near = 1e-5, far = 100. A 24-bit depth buffer then resolves only z^2 / (near 2^24), ~0.05
// at a distance of 3: still well under the distances between the surfaces here (the wall,
// a gouraud sphere and a finely tessellated phong sphere), so visibility is the same as with
// near = 0.1 and only depth changes. (A closed object with creases is another matter: near
// the silhouette edges of a turned cube its back faces come within 0.05 of its front faces
// and show through in GL, where the reference has exact depth. That is depth-buffer
// resolution, not shading, so this case keeps to smooth surfaces.)
TEST_P(Stability, NearFarRatioOfTenMillion) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene original = composite_scene();
  original.objects[1].mesh = SphereMesh{0.6, 256, 128};
  original.objects[1].model = place({-0.45, 0.2, 0.1});
  Scene scene = original;
  scene.camera.near = 1e-5;
  scene.camera.far = 100.0;
  const auto a = render_gl(renderer, original);
  ASSERT_TRUE(a);
  // The phong sphere is a 256 x 128 mesh in GL and exact in the reference: at 64 pixels its
  // outline is within 0.003 pixels of the circle and its interpolated normals within 2e-5
  // of the true ones, which is float rounding again.
  const auto b = compare_with_reference(renderer, scene, kSameSurface);
  ASSERT_TRUE(b);
  expect_within(b.gl->image, a->image, {}, kGlInvariant, "near_1em5_vs_near_0p1");
}

// ---------------------------------------------------------------------------------------
// Image sizes

// 1 x 1, 1 x 64 and 64 x 1: a single sample per row or column, aspect ratios of 64.
TEST_P(Stability, OnePixelImagesAndRows) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  for (const auto [w, h] : {std::array{1, 1}, std::array{1, 64}, std::array{64, 1}}) {
    const std::string name = std::to_string(w) + "x" + std::to_string(h);
    SCOPED_TRACE(name);
    Scene scene = composite_scene();
    scene.width = w;
    scene.height = h;
    compare_with_reference(renderer, scene, kSameSurface, name);
  }
}

// The largest image the server allows by default (8192 x 8192), rendered to RGBA8 like any
// request: a camera-facing wall, which is exactly flat, so the colour of a pixel is
// detail::shade_point at the point where the pixel centre's ray meets the plane. ~100 pixels
// are checked against that. The reference is not run (it would take minutes).
TEST_P(Stability, LargestImageMatchesTheModelAtSampledPixels) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  constexpr int kSize = 8192;
  if (ctx->max_image_size() < kSize)
    GTEST_SKIP() << "this context renders at most " << ctx->max_image_size() << " pixels a side";
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = wall_scene(kSize);
  scene.lights.push_back(point_light({0.4, 0.3, 1.2}, {0.9, 0.9, 0.9}, {1.0, 0.1, 0.05}));
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  ASSERT_EQ(out->image.width, kSize);
  ASSERT_EQ(out->image.height, kSize);
  EXPECT_TRUE(out->image.opaque()) << "the wall covers every pixel";
  if (stability::report())
    std::printf("[stability] %d x %d: scene %.0f ms, compile %.0f ms, draw %.0f ms, read %.0f ms\n",
                kSize, kSize, out->stats.scene_ms, out->stats.compile_ms, out->stats.draw_ms,
                out->stats.readback_ms);

  auto frame = detail::prepare_frame(scene);
  ASSERT_TRUE(frame);
  const detail::EyeObject& wall = frame->objects[0];
  const glm::dvec3 n = wall.normal_matrix * glm::dvec3(0, 1, 0);
  const glm::dvec3 q(wall.model_view * glm::dvec4(0, 0, 0, 1));
  const double tan_half = std::tan(glm::radians(scene.camera.fov_y_deg) / 2.0);
  int checked = 0;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      // A 10 x 10 grid, jittered so that the columns and rows are not multiples of anything.
      const int x = (kSize * (2 * j + 1)) / 20 + 37 * i;
      const int y = (kSize * (2 * i + 1)) / 20 + 29 * j;
      const double ndc_x = (x + 0.5) / kSize * 2.0 - 1.0;
      const double ndc_y = 1.0 - (y + 0.5) / kSize * 2.0;
      const glm::dvec3 dir(ndc_x * tan_half, ndc_y * tan_half, -1.0);
      const glm::dvec3 p = dir * (glm::dot(n, q) / glm::dot(n, dir));
      const glm::dvec4 expected = detail::shade_point(
          p, n, *wall.material, std::span(frame->lights), scene.global_ambient, scene.reflection);
      const std::uint8_t* px = out->image.pixel(x, y);
      for (int c = 0; c < 4; ++c)
        EXPECT_LE(std::abs(px[c] - level(expected[c])), 1)
            << "pixel (" << x << ", " << y << ") channel " << c << ": GL " << int(px[c])
            << ", model " << level(expected[c]);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 100);
}

// ---------------------------------------------------------------------------------------
// Known mismatches, disabled until fixed (run with --gtest_also_run_disabled_tests). Each is
// a case where GL and the reference disagreed until the maths was made range-safe: squares
// and products that leave float's (or double's) range. Each is a regression test now.

// Colours of 1e20 are valid (finite, non-negative), and kd * Ld = 1e40 overflows float. In
// shaders/lighting.glsl, sp_direct multiplies (kd * Ld) = inf by max(N.L, 0) = 0, and
// sp_shade multiplies a spot weight of 0 by it: inf * 0 = NaN, which clamp() turns into 0 on
// llvmpipe. Lit pixels outside a spot's cone or facing away from a light came out black where
// the reference (which skips zero-weight terms) gives white; sp_direct now returns 0 on the
// unlit side and zero-weight spot terms are skipped.
TEST_P(Stability, ColourProductsBeyondFloatRange) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = composite_scene();
  for (auto& [name, m] : scene.materials) m.diffuse = glm::dvec4(1e20, 1e20, 1e20, 1.0);
  for (Light& l : scene.lights) l.diffuse = glm::dvec3(1e20);
  compare_with_reference(renderer, scene, kSameSurface);
}

// A point light 1e20 away (attenuation 1): float's length(P - p) overflows (its square is
// past 3.4e38), so sp_to_light returns L = (P - p) / inf = 0 and the light adds no diffuse
// or highlight, where the reference lights the scene like a parallel light from there.
TEST_P(Stability, PointLightFartherThanFloatSquares) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = composite_scene();
  scene.lights.resize(1);
  scene.lights[0].attenuation = {1.0, 0.0, 0.0};
  for (const double d : {1e20, 1e30}) {
    SCOPED_TRACE(d);
    scene.lights[0].position = glm::dvec4(glm::dvec3(0.3, 0.5, 1.0) * d, 1.0);
    compare_with_reference(renderer, scene, kSameSurface, "light_at_" + label(d));
  }
}

// The whole scene scaled by 1e-20 or 1e20: the reference renders it exactly like the
// original; GL's length(p), normalize(-p) and length(P - p) under- or overflow in float, so V
// and L are wrong everywhere. GL is scale-invariant from about 1e-18 to 1e18. (Constant
// attenuation only: c2 / k^2 would itself leave float's range.)
TEST_P(Stability, WholeSceneScaledBeyondFloatSquares) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = composite_scene();
  for (Light& l : scene.lights) l.attenuation = {1.0, 0.0, 0.0};
  for (const double k : {1e-20, 1e20})
    compare_with_reference(renderer, scaled(scene, k), kSameSurface, "scaled_" + label(k));
}

// A parallel light's direction was normalised in double with glm::length, whose square
// overflows past ~1.3e154: a direction of (1, 1, 1) * 1e160 became (0, 0, 0). Below ~1e-162
// the square underflowed and validate() rejected the non-zero direction as zero. Directions
// are now scaled by their largest component before normalising.
TEST_P(Stability, ParallelDirectionBeyondDoubleSquares) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx, testing::test_renderer_options());
  Scene scene = composite_scene();
  scene.lights = {parallel_light({1, 1, 1}, {0.6, 0.6, 0.6})};
  const auto base = render_gl(renderer, scene);
  ASSERT_TRUE(base);
  for (const double k : {1e160, 1e-170}) {
    scene.lights[0].position = glm::dvec4(glm::dvec3(1, 1, 1) * k, 0.0);
    const auto out = render_gl(renderer, scene);
    ASSERT_TRUE(out);
    expect_within(out->image, base->image, {}, kGlInvariant, "direction_times_" + label(k));
  }
}

}  // namespace
}  // namespace shadepipe
