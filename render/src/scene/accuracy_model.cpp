// The accuracy model (shadepipe/accuracy.hpp, api/REQUEST.md "Accuracy").
//
// Why a closed form and not trial renders: a request must be planned on the CPU, before the
// GL renderer sees it, in about a millisecond (0.88 ms per plan over the study's scenes,
// BENCHMARKS.md), and a trial render would need the float64 reference to judge it. So each
// object's share of the image's mean absolute error is a sum of terms, each an estimate of
// one way the GL image departs from the reference (4 x 4 supersampled, per-fragment
// shading, exact surfaces), scaled by a constant fitted to the validation study
// (bench/fit_accuracy.py) at the 0.99 quantile of its grid cells weighted by 1 / measured
// (it bounds about 98 % of them; what keeps the choices within their budgets in 99 % of the
// study's cases, BENCHMARKS.md, Issue 21, "Sixth pass"):
//   - edge aliasing: a silhouette pixel is covered by 1 (or msaa) samples instead of 16;
//     on average a pixel an edge crosses is off by edge_factor(s) of the contrast there;
//   - a curved silhouette's pixels, shaded once at their centres, miss the colour's turn
//     across them (under MSAA a mesh's centre colour is extrapolated past the outline):
//     in proportion to the contrast x length over the outline's radius of curvature;
//   - chord error: a tessellated silhouette lies inside the true one by up to the sagitta
//     r (1 - cos(pi / n)) pixels (2/3 of it on average along a chord; kChord);
//   - the facets' normals across the disc: a facet lies inside the surface, so a pixel shows
//     it behind the point the reference shows there, and its interpolated normal is another
//     point's, more so towards the rim (kFacets, from the lighting at the tilted normals,
//     facet_normals);
//   - Gouraud interpolation: the lighting interpolated across a facet misses the curvature
//     of the highlight (the integral of |Laplacian| of a cos^s lobe is 8 pi / e whatever
//     s, so the fine-facet error is ~1.16 facet-angle^2 r^2 in pixels, saturating at the
//     highlight's whole energy plus a facet's worth of smear) and of the Lambert term (in
//     proportion to the diffuse colour the visible surface really shows, not the lights'
//     full strengths: a sphere lit from behind has little of it to get wrong);
//   - steps inside the outline (surface_steps, found on a grid of the surface): the specular
//     cut-off at the terminator (the lighting adds a light's specular term only where
//     N.L > 0, so a broad highlight, shininess near 0, ends in a step where the surface
//     turns from the light) and a spot cone's edge: aliased like a silhouette (MSAA shades
//     meshes once per pixel, so it does not help them there; exact spheres shade per
//     sample), and under Gouraud also smeared over a facet either side;
//   - per-pixel sampling of a highlight against the reference's 16 samples;
//   - a cube under Gouraud: its faces' corner colours interpolated against the lighting
//     per point, computed at 5 x 5 points of each face.
// Objects hidden behind a nearer sphere or cube, and silhouettes hidden that way, add
// nothing, and a silhouette in front of a farther sphere or cube counts its contrast against
// that object's colour (occlude); objects outside the frame add only their share inside it: the
// outline (a sphere's circle, a torus's outer ellipse and hole as tilted, a cube's edges next to a
// face turned to the camera) is clipped to the frame piece by piece (outline_and_area).
// Contrasts come from the lighting itself, evaluated at points of the surface (a sphere's
// along its outline, a cube's along each edge: lighting_intensity, the reference's own
// function), so lit and unlit silhouettes weigh what they show. The terms overlap (the chord error
// and the aliasing at one edge, the highlight and its sampling) and are added, and each light
// counts at its full strength wherever the object can be reached by it.
//
// The plan walks each object's lower hull of cost against error (plan_for), then backs
// off to cheaper options off the hull where the walk's last step overshot the budget.
//
// When no plan meets the budget, the cheapest within kUnreachableMargin of the least
// predicted error is taken, not the least itself, which can cost hundreds of times more
// for a difference the model does not resolve.
//
// The cost model is linear in triangles, shaded fragments and samples, with constants
// fitted to the study's timings on llvmpipe (bench/accuracy_study.cpp, BENCHMARKS.md).
// It ranks choices; only its ratios matter.
#include <shadepipe/accuracy.hpp>
#include <shadepipe/mesh.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "reference/lighting.hpp"
#include "scene/frame.hpp"

namespace shadepipe {
namespace {

using detail::EyeLight;
using detail::EyeObject;
using detail::Frame;
using detail::LightKind;

constexpr double kPi = std::numbers::pi;
// The error constants below are fitted to the study's 4000 grid cells (bench/fit_accuracy.py,
// BENCHMARKS.md "Issue 21"): one multiplier per term, by a quantile regression that keeps
// the prediction above the measured error at the 0.99 quantile. The first pass's
// constants, hand-set upper estimates, are what the multipliers scaled; kHighlight keeps
// its own.
/// The facets' normals across the disc: the share of the colour error computed at the tilted
/// normals (facet_normals) that the study measures.
constexpr double kFacets = 1.06;
/// Gouraud at a highlight: the share of the interpolation error's estimate that shows
/// (hand-set, not fitted: too few cells of the study are dominated by it, see
/// bench/fit_accuracy.py).
constexpr double kHighlight = 0.3;
/// Gouraud over the Lambert term: per level of the visible surface's mean diffuse colour,
/// facet angle^2 and pixel.
constexpr double kLambert = 0.074;
/// A spot cone's edge smeared over a facet under Gouraud: per unit of step x edge length
/// and of the facet's size in pixels.
constexpr double kSpotSmear = 0.142;
/// A spot cone's edge on a sphere or torus, aliased (shaded per fragment, or per vertex on
/// facets smaller than it): the share of a silhouette's aliasing it shows, per unit of step x
/// edge length (surface_steps).
constexpr double kSpotEdge = 0.68;
/// A spot cone's edge on a plane, from the cruder estimate of its length (the bounding
/// sphere's diameter, footprint), which overstates it: the fifth pass's fitted share (for
/// cubes then, which the study has; it has no planes).
constexpr double kSpotCrude = 0.048;
/// The specular step at a terminator smeared over a facet under Gouraud: per unit of step x
/// length and of the facet's size in pixels.
constexpr double kTerminatorSmear = 0.52;
/// The same step aliased (shaded per fragment, or per vertex on facets smaller than it): the
/// share of a silhouette's aliasing it shows.
constexpr double kTerminatorEdge = 1.26;
/// A highlight sampled per pixel: the share of its peak, in pixels, lost against 16 samples.
/// (1.6 before the steps above had terms of their own: most of what it covered was theirs.)
constexpr double kSampling = 0.135;
/// Planes under per-vertex lighting, and flat-shaded cubes: the error per pixel of a face,
/// per unit of diffuse and of specular strength (the first fit's; the study has neither).
constexpr double kPlanarDiffuse = 0.022;
constexpr double kPlanarSpecular = 0.088;
/// A cube under Gouraud: its faces' computed interpolation error (bilinear, at 25 points) to
/// what the study measures, about twice it (each face is two triangles, whose linear
/// interpolation misses a highlight's peak worse than the bilinear estimate).
constexpr double kFaces = 2.30;
/// The chord error's mean offset along a chord, as a share of its sagitta (2/3 for a
/// circular arc against a straight chord; the fit agrees).
constexpr double kChord = 0.65;
/// A seam's mean offset where a tessellated sphere meets another sphere, as a share of its
/// sagitta over the sine of the angle between the surfaces (not fitted apart: the fit's
/// chord column carries the seams too; this is the value the study's check used).
constexpr double kSeam = 0.74;
/// A curved silhouette's pixels shaded once, at their centres: per unit of contrast x length
/// over the outline's radius of curvature in px. Under MSAA (a mesh's; an exact sphere is
/// shaded per sample) the centre's colour is extrapolated past the outline where the centre
/// lies outside. At one sample it is hand-set, not fitted (it and the coverage error both go
/// with contrast x length, which the fit cannot tell apart): single spheres at 512 slices
/// measure 0.22-0.25 per unit of contrast x length above 18 px of radius and 0.28-0.32 at 2-5.
constexpr double kBendSingle = 0.2;
constexpr double kBendMulti = 0.355;
/// How far inside a sphere's projected circle its silhouette's colour is taken, px: the
/// outer pixels' centres, on average.
constexpr double kRimInset = 0.5;

/// Mean error of a pixel an edge crosses, as a share of the contrast across the edge, per
/// sample count (1, 2, 4, 8, 16): about 1.3 pixels per unit of edge length times the mean
/// coverage error of s samples against the reference's 16 (fitted at 1 and 4 samples, the
/// others scaled alike). A mesh under MSAA is shaded once per pixel, at the pixel's centre
/// even where that lies outside the triangle (attributes extrapolated), so its silhouette
/// pixels keep much of their error; an exact sphere is shaded per sample.
double edge_factor(int samples, bool per_sample = false) {
  if (samples >= 16) return per_sample ? 0.038 : 0.108;
  if (samples >= 8) return per_sample ? 0.060 : 0.125;
  if (samples >= 4) return per_sample ? 0.0963 : 0.1456;
  if (samples >= 2) return per_sample ? 0.17 : 0.20;
  return per_sample ? 0.293 : 0.285;
}

/// Cost constants, in ms (llvmpipe on the study's machine, BENCHMARKS.md). llvmpipe
/// rasterises per sample, so a triangle and an exact sphere's pixel cost more under MSAA.
struct CostModel {
  double frame = 0.04;                  ///< per render
  double per_sample = 4.0e-6;           ///< per pixel and sample (clear, raster, resolve)
  double per_float_sample = 3.0e-6;     ///< extra per sample when exact spheres keep float samples
  double per_triangle = 2.0e-4;         ///< at msaa 1
  double per_triangle_sample = 2.2e-4;  ///< per triangle and sample beyond the first
  double per_fragment_phong = 1.2e-5;
  double per_fragment_vertex = 2.0e-6;  ///< gouraud and flat
  double per_exact_pixel = 4.0e-5;      ///< ray cast and shading, per covered pixel at msaa 1
  double per_exact_sample = 1.8e-5;     ///< per covered sample beyond the first
  double exact_draw = 0.06;             ///< per exact sphere (its program and proxy box)
};
constexpr CostModel kCost{};

/// A step down an object's hull that buys less than this share of the budget is not taken,
/// so a budget out of reach does not drive every object to its most expensive option.
constexpr double kMinStep = 0.005;
/// When no plan is predicted to meet the budget, the cheapest plan predicted within this
/// share above the least predicted error is taken: differences that small are below what
/// the model resolves (BENCHMARKS.md, Issue 21: measured / predicted spreads far wider).
constexpr double kUnreachableMargin = 0.1;

/// The sample counts the model may choose from, when msaa is free.
constexpr std::array kSampleChoices{1, 4, 16};
/// The tessellations (slices; stacks = slices / 2) the model may choose from.
constexpr std::array kSliceChoices{8, 12, 16, 24, 32, 48, 64, 96, 128, 192, 256, 384, 512};

/// An object's configuration.
struct Config {
  int slices = 0, stacks = 0;
  bool exact = false;
};

/// A piece of an object's outline on screen: its midpoint (window coordinates) and length.
struct OutlinePiece {
  double x = 0, y = 0, length = 0;
  double contrast = -1;  ///< levels across it, where known here (a cube's edges); < 0: not
  /// The object's colour just inside it, where it is a silhouette (what it shows against
  /// whatever lies behind); a crease has none.
  std::optional<glm::dvec3> colour;
};

/// A point of a tessellated surface for the facets' normal term (facet_normals): the facets'
/// mean depth below the surface there per unit of each facet angle squared (object units),
/// its area on screen (relative), and the colour error (levels) at the depths of the 8-,
/// 16- and 32-slice meshes.
struct FacetSample {
  double h_a = 0, h_b = 0;  ///< depth per unit da^2 and db^2 (da, db: the facet angles)
  double weight = 0;
  std::array<double, 3> depth{}, error{};
};

/// What the model knows of one object on screen, independent of its configuration.
struct Footprint {
  std::size_t index = 0;
  enum class Kind { sphere, torus, cube, plane, unmodelled } kind = Kind::unmodelled;
  Shading shading = Shading::phong;
  double r = 0;                  ///< sphere: projected radius, px; torus: outer radius, px
  double tube = 0;               ///< torus: projected tube radius, px
  double ring = 0;               ///< torus: projected major radius, px
  double area = 0;               ///< pixels covered (upper estimate, clipped to the frame)
  double perimeter = 0;          ///< silhouette length in the frame, px (cube: visible edges too)
  double contrast = 0;           ///< mean |colour - background| along the silhouette, levels
  double shininess = 0;          ///< effective exponent (x4 under Phong reflection)
  std::vector<double> specular;  ///< per light: peak specular contribution, levels
  double diffuse = 0;            ///< summed diffuse strength, levels
  double spot_edges = 0;         ///< sum over crossing spot cones: contrast x edge length
  double terminator = 0;         ///< the specular jump where N.L crosses 0, x its length, level-px
  double lambert = 0;            ///< mean diffuse colour over the visible surface, levels
  /// Where a sphere meets another sphere: the contrast of the two surfaces across the seam x
  /// its visible length on screen / sin(the angle between them), summed; a tessellated
  /// sphere moves its seams by its sagitta / that sine (level-px per px of sagitta).
  double seams = 0;
  /// Sphere and torus: points of the surface facing the camera in the frame, for the facets'
  /// normals across the disc (facet_normals, facet_error).
  std::vector<FacetSample> facet_samples;
  double facet_weight = 0;         ///< the facet_samples' summed weight (standing for f.area)
  const EyeObject* eye = nullptr;  ///< the object it describes (during planning only)
  glm::dvec3 eye_centre{0.0};      ///< a sphere's centre in eye space
  double eye_radius = 0;           ///< a sphere's radius in eye space
  double curved = 0;               ///< cube/plane: the planar faces' area, px
  double faces = 0;                ///< cube under Gouraud: its faces' interpolation error, level-px
  double x = 0, y = 0;             ///< the centre on screen, window coordinates
  double depth = 0;                ///< the centre's distance along the view direction
  double solid = 0;                ///< radius of a disc its image surely covers, px (0: none)
  /// The outline on screen as short pieces (their midpoints and lengths, px), clipped to the
  /// frame: what the silhouette terms count and occlusion tests.
  std::vector<OutlinePiece> outline;
  /// The silhouette's shown contrast over f.contrast x its length: what nearer objects hide
  /// counts 0, and where a farther object lies behind it the contrast is against that.
  double rim_shown = 1;
  glm::dvec3 rim_colour{0.0};   ///< mean colour of its silhouette points
  glm::dvec3 mean_colour{0.0};  ///< mean colour of its visible points
  double area_seen = 1;         ///< the share of its area no nearer object hides
  Config given;
};

double mean3(const glm::dvec3& v) {
  return (v.x + v.y + v.z) / 3.0;
}

glm::dvec3 clamp01(const glm::dvec3& v) {
  return glm::clamp(v, glm::dvec3(0.0), glm::dvec3(1.0));
}

/// The colour the image shows where material m is lit at eye-space point p with normal n:
/// the model's intensity clamped, times the scene's exposure, clamped again.
/// (Under `lights` alone, where not every light of the frame counts.)
glm::dvec3 displayed(const Scene& scene, std::span<const EyeLight> lights, const Material& m,
                     const glm::dvec3& p, const glm::dvec3& n) {
  return glm::min(
      clamp01(detail::lighting_intensity(p, n, m, lights, scene.global_ambient, scene.reflection)) *
          scene.exposure,
      glm::dvec3(1.0));
}

glm::dvec3 displayed(const Frame& frame, const Scene& scene, const Material& m, const glm::dvec3& p,
                     const glm::dvec3& n) {
  return displayed(scene, frame.lights, m, p, n);
}

/// Surface samples of a primitive in object space: position and normal.
struct SurfacePoint {
  glm::dvec3 p, n;
};

std::vector<SurfacePoint> surface_points(const MeshSource& mesh) {
  std::vector<SurfacePoint> out;
  constexpr int kU = 32, kV = 16;
  if (const auto* s = std::get_if<SphereMesh>(&mesh)) {
    for (int j = 0; j < kV; ++j)
      for (int i = 0; i < kU; ++i) {
        const double u = 2.0 * kPi * (i + 0.5) / kU, v = kPi * (j + 0.5) / kV;
        const glm::dvec3 n(std::sin(v) * std::cos(u), std::cos(v), std::sin(v) * std::sin(u));
        out.push_back({s->radius * n, n});
      }
  } else if (const auto* t = std::get_if<TorusMesh>(&mesh)) {
    for (int j = 0; j < kV; ++j)
      for (int i = 0; i < kU; ++i) {
        const double u = 2.0 * kPi * (i + 0.5) / kU, w = 2.0 * kPi * (j + 0.5) / kV;
        const glm::dvec3 n(std::cos(w) * std::cos(u), std::cos(w) * std::sin(u), std::sin(w));
        const double ring = t->major_radius + t->minor_radius * std::cos(w);
        out.push_back(
            {glm::dvec3(ring * std::cos(u), ring * std::sin(u), t->minor_radius * std::sin(w)), n});
      }
  } else if (const auto* c = std::get_if<CubeMesh>(&mesh)) {
    const double h = c->size / 2.0;
    for (int axis = 0; axis < 3; ++axis)
      for (int sign = -1; sign <= 1; sign += 2)
        for (int a = -1; a <= 1; ++a)
          for (int b = -1; b <= 1; ++b) {
            glm::dvec3 n(0.0), p(0.0);
            n[axis] = sign;
            p[axis] = sign * h;
            p[(axis + 1) % 3] = a * h * 0.9;
            p[(axis + 2) % 3] = b * h * 0.9;
            out.push_back({p, n});
          }
  } else if (const auto* pl = std::get_if<PlaneMesh>(&mesh)) {
    const double h = pl->size / 2.0;
    for (int a = -2; a <= 2; ++a)
      for (int b = -2; b <= 2; ++b)
        out.push_back({glm::dvec3(a * h / 2.0, 0.0, b * h / 2.0), glm::dvec3(0.0, 1.0, 0.0)});
  }
  return out;
}

/// Pixels per eye-space unit at the depth of an eye-space point, and the point on screen.
struct ScreenScale {
  double px_per_unit = 0;
  double x = 0, y = 0;  ///< window coordinates of the point (may lie outside)
  bool behind = false;
};

ScreenScale screen_scale(const Frame& frame, const Scene& scene, const glm::dvec3& c) {
  ScreenScale s;
  const double h = scene.height;
  if (frame.camera.projection == Projection::orthographic) {
    s.px_per_unit = h / frame.camera.ortho_height;
  } else {
    const double depth = std::max(-c.z, frame.camera.near);
    s.behind = -c.z < frame.camera.near;
    s.px_per_unit = (h / 2.0) / std::tan(frame.camera.fov_y_deg * kPi / 360.0) / depth;
  }
  const glm::dvec4 clip = frame.projection * glm::dvec4(c, 1.0);
  if (clip.w > 0.0) {
    s.x = (clip.x / clip.w + 1.0) / 2.0 * scene.width;
    s.y = (clip.y / clip.w + 1.0) / 2.0 * scene.height;
  } else {
    s.x = scene.width / 2.0;
    s.y = scene.height / 2.0;
  }
  return s;
}

/// The share of a disc of radius r at (x, y) that lies in the frame (by its bounding square).
double visible_share(const Scene& scene, double x, double y, double r) {
  if (r <= 0) return 0;
  const double w = std::max(0.0, std::min(x + r, double(scene.width)) - std::max(x - r, 0.0));
  const double h = std::max(0.0, std::min(y + r, double(scene.height)) - std::max(y - r, 0.0));
  return std::min(1.0, (w * h) / (4.0 * r * r));
}

double max_column(const glm::dmat4& m) {
  return std::max({glm::length(glm::dvec3(m[0])), glm::length(glm::dvec3(m[1])),
                   glm::length(glm::dvec3(m[2]))});
}

/// The light's attenuation and whether it can reach a bounding sphere (centre c, radius R).
struct Reach {
  double att = 1.0;
  bool reaches = true;
  bool cone_edge = false;  ///< a spot cone's edge crosses the sphere
};

Reach reach(const EyeLight& light, const glm::dvec3& c, double radius) {
  Reach r;
  if (light.kind == LightKind::parallel) return r;
  const glm::dvec3 to = c - light.position;
  const double dist = glm::length(to);
  const double d = std::max(0.0, dist - radius);
  const double denom = light.attenuation.x + light.attenuation.y * d + light.attenuation.z * d * d;
  r.att = denom > 1e-30 ? std::min(1.0 / denom, 1e6) : 1e6;
  if (light.kind == LightKind::spot && dist > radius) {
    const double alpha = std::acos(std::clamp(glm::dot(to / dist, light.direction), -1.0, 1.0));
    const double beta = std::asin(std::min(1.0, radius / dist));
    const double cutoff = std::acos(std::clamp(light.cos_cutoff, -1.0, 1.0));
    r.reaches = alpha - beta < cutoff;
    r.cone_edge = r.reaches && alpha + beta > cutoff;
  } else if (light.kind == LightKind::spot) {
    r.cone_edge = true;
  }
  return r;
}

/// A cube's Gouraud error, level-pixels: over each face turned to the camera, the mean
/// difference between its corners' colours interpolated and the colour lit per point (at
/// 5 x 5 points), times the face's projected area: what the GL image does against the
/// reference, but bilinear where GL splits each face in two triangles (kFaces scales it).
double cube_face_error(const Frame& frame, const Scene& scene, const EyeObject& eye, double size,
                       double px_per_unit) {
  const Material& m = eye.material ? *eye.material : Material{};
  const auto colour = [&](const glm::dvec3& p, const glm::dvec3& n) {
    return clamp01(
        detail::lighting_intensity(p, n, m, frame.lights, scene.global_ambient, scene.reflection));
  };
  const auto shown = [&](const glm::dvec3& c) {
    return glm::min(c * scene.exposure, glm::dvec3(1.0));
  };
  constexpr int kGrid = 5;
  const double h = size / 2.0;
  const double face_px = size * size * px_per_unit * px_per_unit;
  double e = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      glm::dvec3 n_obj(0.0);
      n_obj[axis] = sign;
      const glm::dvec3 n = glm::normalize(eye.normal_matrix * n_obj);
      const auto point = [&](double a, double b) {
        glm::dvec3 p(0.0);
        p[axis] = sign * h;
        p[(axis + 1) % 3] = a * h;
        p[(axis + 2) % 3] = b * h;
        return glm::dvec3(eye.model_view * glm::dvec4(p, 1.0));
      };
      const double facing = glm::dot(n, -glm::normalize(point(0.0, 0.0)));
      if (facing <= 0) continue;
      const glm::dvec3 c00 = colour(point(-1, -1), n), c10 = colour(point(1, -1), n);
      const glm::dvec3 c01 = colour(point(-1, 1), n), c11 = colour(point(1, 1), n);
      double sum = 0;
      for (int i = 0; i < kGrid; ++i)
        for (int j = 0; j < kGrid; ++j) {
          const double u = (i + 0.5) / kGrid, v = (j + 0.5) / kGrid;
          const glm::dvec3 lerp =
              (1 - u) * (1 - v) * c00 + u * (1 - v) * c10 + (1 - u) * v * c01 + u * v * c11;
          const glm::dvec3 truth = colour(point(2 * u - 1, 2 * v - 1), n);
          sum += 255.0 * mean3(glm::abs(shown(lerp) - shown(truth)));
        }
      e += sum / (kGrid * kGrid) * face_px * facing;
    }
  return e;
}

bool in_frame(const Scene& scene, double x, double y) {
  return x >= 0 && y >= 0 && x <= scene.width && y <= scene.height;
}

/// Adds the pieces of a closed polygon (screen points) whose midpoints lie in the frame.
void add_closed(const Scene& scene, const std::vector<glm::dvec2>& points,
                std::vector<OutlinePiece>& out) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    const glm::dvec2 a = points[i], b = points[(i + 1) % points.size()];
    const glm::dvec2 mid = (a + b) / 2.0;
    if (in_frame(scene, mid.x, mid.y))
      out.push_back({mid.x, mid.y, glm::length(b - a), -1, std::nullopt});
  }
}

/// An ellipse on screen as 96 points: its centre, semi-axis a along the unit vector `major`
/// and b across it.
std::vector<glm::dvec2> ellipse(glm::dvec2 centre, glm::dvec2 major, double a, double b) {
  constexpr int kOutline = 96;
  const glm::dvec2 minor(-major.y, major.x);
  std::vector<glm::dvec2> points;
  for (int i = 0; i < kOutline; ++i) {
    const double phi = 2.0 * kPi * i / kOutline;
    points.push_back(centre + a * std::cos(phi) * major + b * std::sin(phi) * minor);
  }
  return points;
}

/// The share of points spread evenly over an ellipse's interior (semi-axes a along `major`
/// and b across), less a hole of the same shape and semi-axis hole_a, that lie in the frame.
double ellipse_in_frame(const Scene& scene, glm::dvec2 centre, glm::dvec2 major, double a, double b,
                        double hole_a) {
  constexpr int kRing = 48, kRadial = 4;
  const glm::dvec2 minor(-major.y, major.x);
  const double hole = hole_a > 0 && a > 0 ? (hole_a / a) * (hole_a / a) : 0.0;
  int inside = 0, count = 0;
  for (int i = 0; i < kRing; ++i) {
    const double phi = 2.0 * kPi * (i + 0.5) / kRing;
    for (int j = 0; j < kRadial; ++j) {
      const double t = std::sqrt(hole + (1.0 - hole) * (j + 0.5) / kRadial);
      const glm::dvec2 p = centre + t * a * std::cos(phi) * major + t * b * std::sin(phi) * minor;
      inside += in_frame(scene, p.x, p.y) ? 1 : 0;
      ++count;
    }
  }
  return double(inside) / count;
}

/// The unit vector from eye-space point p towards the camera.
glm::dvec3 towards_camera(const Frame& frame, const glm::dvec3& p) {
  return frame.camera.projection == Projection::orthographic ? glm::dvec3(0.0, 0.0, 1.0)
                                                             : -glm::normalize(p);
}

/// The outline of a sphere, torus or cube on screen, clipped to the frame, and the area
/// inside it: a sphere's circle; a torus's outer ellipse and the hole's where it shows (the
/// ring tilted by its axis against the view); a cube's edges with a face turned to the camera
/// (silhouette and creases). Sets f.outline, f.perimeter and f.area.
void outline_and_area(const Frame& frame, const Scene& scene, const EyeObject& eye,
                      const glm::dvec3& centre, Footprint& f) {
  const Object& o = *eye.object;
  const glm::dvec2 at(f.x, f.y);
  f.outline.clear();
  if (f.kind == Footprint::Kind::sphere) {
    add_closed(scene, ellipse(at, {1.0, 0.0}, f.r, f.r), f.outline);
    f.area = kPi * f.r * f.r * ellipse_in_frame(scene, at, {1.0, 0.0}, f.r, f.r, 0);
  } else if (f.kind == Footprint::Kind::torus) {
    const glm::dvec3 axis = glm::normalize(eye.normal_matrix * glm::dvec3(0.0, 0.0, 1.0));
    const glm::dvec3 view = towards_camera(frame, centre);
    const double tilt = std::abs(glm::dot(axis, view));
    const glm::dvec2 across(axis.x, axis.y);
    const glm::dvec2 major = glm::length(across) > 1e-6
                                 ? glm::dvec2(-across.y, across.x) / glm::length(across)
                                 : glm::dvec2(1.0, 0.0);
    const double outer_b = f.ring * tilt + f.tube;
    add_closed(scene, ellipse(at, major, f.r, outer_b), f.outline);
    const double hole_a = std::max(0.0, f.ring - f.tube),
                 hole_b = std::max(0.0, f.ring * tilt - f.tube);
    if (hole_b > 0) add_closed(scene, ellipse(at, major, hole_a, hole_b), f.outline);
    f.area = kPi * (f.r * outer_b - hole_a * hole_b) *
             ellipse_in_frame(scene, at, major, f.r, outer_b, hole_a);
  } else if (f.kind == Footprint::Kind::cube) {
    const double h = std::get<CubeMesh>(o.mesh).size / 2.0;
    const auto corner = [&](int bits) {
      const glm::dvec3 p((bits & 1) ? h : -h, (bits & 2) ? h : -h, (bits & 4) ? h : -h);
      return glm::dvec3(eye.model_view * glm::dvec4(p, 1.0));
    };
    const auto face_normal = [&](int axis, int sign) {
      glm::dvec3 n(0.0);
      n[axis] = sign;
      return glm::normalize(eye.normal_matrix * n);
    };
    const auto faces_camera = [&](int axis, int sign) {
      glm::dvec3 p(0.0);
      p[axis] = sign * h;
      const glm::dvec3 pe(eye.model_view * glm::dvec4(p, 1.0));
      const glm::dvec3 ne = face_normal(axis, sign);
      return frame.camera.projection == Projection::orthographic ? ne.z > 0 : glm::dot(ne, -pe) > 0;
    };
    // An edge's contrast: a crease's between its two faces' colours, a silhouette's between
    // its face's and the background.
    const Material& m = eye.material ? *eye.material : Material{};
    const glm::dvec3 background = clamp01(glm::dvec3(scene.background));
    const auto colour = [&](const glm::dvec3& p, int axis, int sign) {
      return displayed(frame, scene, m, p, face_normal(axis, sign));
    };
    for (int axis = 0; axis < 3; ++axis)
      for (int bits = 0; bits < 8; ++bits) {
        if (bits & (1 << axis)) continue;
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        const int s1 = (bits & (1 << a1)) ? 1 : -1, s2 = (bits & (1 << a2)) ? 1 : -1;
        const bool f1 = faces_camera(a1, s1), f2 = faces_camera(a2, s2);
        if (!f1 && !f2) continue;
        const glm::dvec3 e0 = corner(bits), e1 = corner(bits | (1 << axis));
        const ScreenScale p0 = screen_scale(frame, scene, e0);
        const ScreenScale p1 = screen_scale(frame, scene, e1);
        constexpr int kPieces = 16;
        for (int k = 0; k < kPieces; ++k) {
          const double t = (k + 0.5) / kPieces;
          const double x = p0.x + t * (p1.x - p0.x), y = p0.y + t * (p1.y - p0.y);
          if (!in_frame(scene, x, y)) continue;
          const glm::dvec3 pe = e0 + t * (e1 - e0);
          const glm::dvec3 shown = colour(pe, f1 ? a1 : a2, f1 ? s1 : s2);
          const glm::dvec3 other = f1 && f2 ? colour(pe, a2, s2) : background;
          const double contrast = 255.0 * mean3(glm::abs(shown - other));
          f.outline.push_back({x, y, std::hypot(p1.x - p0.x, p1.y - p0.y) / kPieces, contrast,
                               f1 && f2 ? std::nullopt : std::optional<glm::dvec3>(shown)});
        }
      }
  } else {
    return;
  }
  f.perimeter = 0;
  for (const OutlinePiece& piece : f.outline) f.perimeter += piece.length;
}

/// Steps in a sphere's, torus's or cube's colour, level-pixels, each summed over its visible
/// crossings between neighbouring points of a grid of the surface (64 x 32; a cube: 17 x 17
/// on each face), the step at the crossing times pi / 4 of the grid's spacing on screen
/// there (Crofton: a curve crosses a grid of lines h apart about 4 / pi times per h of its
/// length).
struct Steps {
  /// The specular cut-off at the terminator (only when `terminator` is asked for): the
  /// lighting adds a light's specular term only where N.L > 0, so where a highlight's tail
  /// reaches the line where the surface turns from the light (shininess near 0 above all),
  /// the image steps there by that term.
  double terminator = 0;
  /// Where the surface leaves a spot's cone: the colour with every light against the colour
  /// without that one, at the point inside.
  double spot = 0;
};

Steps surface_steps(const Frame& frame, const Scene& scene, const EyeObject& eye,
                    const MeshSource& mesh, bool terminator) {
  constexpr int kU = 64, kV = 32, kFace = 16;
  const auto* sphere = std::get_if<SphereMesh>(&mesh);
  const auto* torus = std::get_if<TorusMesh>(&mesh);
  const auto* cube = std::get_if<CubeMesh>(&mesh);
  if (!sphere && !torus && !cube) return {};
  const bool spots = std::any_of(frame.lights.begin(), frame.lights.end(),
                                 [](const EyeLight& l) { return l.kind == LightKind::spot; });
  if (!spots && !terminator) return {};
  const Material& m = eye.material ? *eye.material : Material{};
  struct Point {
    glm::dvec3 p, n;
    double x = 0, y = 0;
    bool seen = false;
  };
  constexpr std::size_t kSide = kFace + 1;  // a cube face's points per row
  std::vector<Point> grid;
  grid.reserve(cube ? 6 * kSide * kSide : std::size_t(kU) * (kV + 1));
  const auto add = [&](const glm::dvec3& p_obj, const glm::dvec3& n_obj) {
    Point pt;
    pt.p = glm::dvec3(eye.model_view * glm::dvec4(p_obj, 1.0));
    pt.n = glm::normalize(eye.normal_matrix * n_obj);
    pt.seen = glm::dot(pt.n, towards_camera(frame, pt.p)) > 0;
    // Only the point on screen (screen_scale's, without its scale).
    const glm::dvec4 clip = frame.projection * glm::dvec4(pt.p, 1.0);
    if (clip.w > 0.0) {
      pt.x = (clip.x / clip.w + 1.0) / 2.0 * scene.width;
      pt.y = (clip.y / clip.w + 1.0) / 2.0 * scene.height;
    } else {
      pt.seen = false;  // behind the eye
    }
    grid.push_back(pt);
  };
  if (cube) {
    // A grid of (kFace + 1)^2 points on each face, linked within the face.
    const double h = cube->size / 2.0;
    for (int axis = 0; axis < 3; ++axis)
      for (const int sign : {-1, 1}) {
        glm::dvec3 n(0.0);
        n[axis] = sign;
        for (int j = 0; j <= kFace; ++j)
          for (int i = 0; i <= kFace; ++i) {
            glm::dvec3 p(0.0);
            p[axis] = sign * h;
            p[(axis + 1) % 3] = h * (2.0 * i / kFace - 1.0);
            p[(axis + 2) % 3] = h * (2.0 * j / kFace - 1.0);
            add(p, n);
          }
      }
  } else {
    std::array<double, kU> cos_u{}, sin_u{};
    for (int i = 0; i < kU; ++i) {
      cos_u[std::size_t(i)] = std::cos(2.0 * kPi * i / kU);
      sin_u[std::size_t(i)] = std::sin(2.0 * kPi * i / kU);
    }
    for (int j = 0; j <= kV; ++j) {
      // A sphere's polar angle, a torus's angle around its tube.
      const double angle = (sphere ? kPi : 2.0 * kPi) * j / kV;
      const double ca = std::cos(angle), sa = std::sin(angle);
      for (std::size_t i = 0; i < kU; ++i) {
        glm::dvec3 p_obj, n_obj;
        if (sphere) {
          n_obj = glm::dvec3(sa * cos_u[i], ca, sa * sin_u[i]);
          p_obj = sphere->radius * n_obj;
        } else {
          n_obj = glm::dvec3(ca * cos_u[i], ca * sin_u[i], sa);
          const double ring = torus->major_radius + torus->minor_radius * ca;
          p_obj = glm::dvec3(ring * cos_u[i], ring * sin_u[i], torus->minor_radius * sa);
        }
        add(p_obj, n_obj);
      }
    }
  }
  // Calls visit(a, b) for every two neighbouring points of the grid.
  const auto for_each_link = [&](const auto& visit) {
    if (cube) {
      for (std::size_t face = 0; face < 6; ++face)
        for (std::size_t j = 0; j < kSide; ++j)
          for (std::size_t i = 0; i < kSide; ++i) {
            const std::size_t k = (face * kSide + j) * kSide + i;
            if (i > 0) visit(k - 1, k);
            if (j > 0) visit(k - kSide, k);
          }
      return;
    }
    // Row kV is a sphere's pole or a torus's row 0 again: only its links to row kV - 1 count.
    for (std::size_t j = 0; j < kV; ++j)
      for (std::size_t i = 0; i < kU; ++i) {
        const std::size_t k = j * kU + i;
        visit(k, j * kU + (i + 1) % kU);
        visit(k, (j + 1) * kU + i);
      }
  };
  Steps sum;
  std::vector<EyeLight> others;
  for (const EyeLight& light : frame.lights) {
    if (light.kind == LightKind::spot) {
      // Where the surface leaves the cone, the light's whole share of the colour ends: the
      // step is the colour with every light against the colour without this one, on the
      // inside point.
      others.clear();
      for (const EyeLight& l : frame.lights)
        if (&l != &light) others.push_back(l);
      const auto inside = [&](const Point& pt) {
        return glm::dot(glm::normalize(pt.p - light.position), light.direction) >= light.cos_cutoff;
      };
      const auto edge = [&](std::size_t a, std::size_t b) {
        const Point &pa = grid[a], &pb = grid[b];
        if (!pa.seen || !pb.seen || inside(pa) == inside(pb)) return;
        const double mx = (pa.x + pb.x) / 2.0, my = (pa.y + pb.y) / 2.0;
        if (!in_frame(scene, mx, my)) return;
        const Point& in = inside(pa) ? pa : pb;
        const glm::dvec3 with = displayed(frame, scene, m, in.p, in.n);
        const glm::dvec3 without = displayed(scene, others, m, in.p, in.n);
        const double step = 255.0 * mean3(glm::abs(with - without));
        sum.spot += step * kPi / 4.0 * std::hypot(pb.x - pa.x, pb.y - pa.y);
      };
      for_each_link(edge);
    }
    if (!terminator) continue;
    const auto n_dot_l = [&](const Point& pt) {
      const glm::dvec3 l = light.kind == LightKind::parallel
                               ? light.direction
                               : glm::normalize(light.position - pt.p);
      return glm::dot(pt.n, l);
    };
    std::vector<double> g(grid.size());
    for (std::size_t k = 0; k < grid.size(); ++k) g[k] = n_dot_l(grid[k]);
    const auto crossing = [&](std::size_t a, std::size_t b) {
      const Point &pa = grid[a], &pb = grid[b];
      if (!pa.seen || !pb.seen || (g[a] > 0) == (g[b] > 0)) return;
      const double mx = (pa.x + pb.x) / 2.0, my = (pa.y + pb.y) / 2.0;
      if (!in_frame(scene, mx, my)) return;
      // The step: the light's colour just on the lit side against just off it.
      const Point& lit = g[a] > 0 ? pa : pb;
      const double t = std::abs(g[a]) / (std::abs(g[a]) + std::abs(g[b]));
      const glm::dvec3 p = pa.p + t * (pb.p - pa.p);
      const glm::dvec3 mid = glm::normalize(pa.n + t * (pb.n - pa.n));
      const glm::dvec3 toward = 1e-3 * (lit.n - (pa.n + pb.n) / 2.0);
      // Every light and the ambient term on both sides, so that what the image clamps away
      // does not count.
      const glm::dvec3 on = displayed(frame, scene, m, p, glm::normalize(mid + toward));
      const glm::dvec3 off = displayed(frame, scene, m, p, glm::normalize(mid - toward));
      const double step = 255.0 * mean3(glm::abs(on - off));
      sum.terminator += step * kPi / 4.0 * std::hypot(pb.x - pa.x, pb.y - pa.y);
    };
    for_each_link(crossing);
  }
  return sum;
}

/// The facets' normals across the disc, for a tessellated sphere or torus (Footprint::
/// facet_samples). A flat facet whose corners lie on the surface lies inside it by h, on
/// average (kappa_a a^2 + kappa_b b^2) / 12 (a, b its sides, kappa the surface's curvatures
/// along them), so a pixel shows the facet t = h / cos(theta) behind the surface along its
/// view ray, and the facet's interpolated normal (exact at its corners) is the normal of a
/// point t sin(theta) across the surface from the one the reference shows there: it tilts by
/// the curvature times that offset, away from the camera, most towards the rim (cos(theta)
/// taken at least 0.15: the outer ring of facets). At 32 x 16 points of the surface facing
/// the camera and in the frame, each weighted by its area on screen, the colour lit at the
/// facet's point with the tilted normal is compared with the true one, at the depths of the
/// 8-, 16- and 32-slice meshes (facet_error interpolates between them). A point light near
/// the surface or a narrow highlight turns the colour fastest: the disc's middle counts too,
/// not only its rim.
void facet_normals(const Frame& frame, const Scene& scene, const EyeObject& eye,
                   const MeshSource& mesh, Footprint& f) {
  constexpr int kU = 32, kV = 16;
  constexpr std::array kReference{8, 16, 32};
  const auto* sphere = std::get_if<SphereMesh>(&mesh);
  const auto* torus = std::get_if<TorusMesh>(&mesh);
  if (!sphere && !torus) return;
  const Material& m = eye.material ? *eye.material : Material{};
  const auto shown = [&](const glm::dvec3& p, const glm::dvec3& n) {
    return displayed(frame, scene, m, p, n);
  };
  const glm::dmat3 linear(eye.model_view);
  const double scale = max_column(eye.model_view);
  for (int j = 0; j < kV; ++j)
    for (int i = 0; i < kU; ++i) {
      const double u = 2.0 * kPi * (i + 0.5) / kU;
      glm::dvec3 p_obj, n_obj, ea, eb;
      double kappa_a = 0, kappa_b = 0, h_a = 0, h_b = 0, area = 0;
      if (sphere) {
        // a: along a parallel (a slice's width r sin v da), b: along a meridian (r db).
        const double v = kPi * (j + 0.5) / kV, r = sphere->radius;
        n_obj = glm::dvec3(std::sin(v) * std::cos(u), std::cos(v), std::sin(v) * std::sin(u));
        p_obj = r * n_obj;
        ea = glm::dvec3(-std::sin(u), 0.0, std::cos(u));
        eb = glm::dvec3(std::cos(v) * std::cos(u), -std::sin(v), std::cos(v) * std::sin(u));
        kappa_a = kappa_b = 1.0 / r;
        h_a = r * std::sin(v) * std::sin(v) / 12.0;
        h_b = r / 12.0;
        area = std::sin(v);
      } else {
        // a: around the axis (the ring's width (R + r cos w) da), b: around the tube (r db).
        const double w = 2.0 * kPi * (j + 0.5) / kV, r = torus->minor_radius;
        const double ring = torus->major_radius + r * std::cos(w);
        n_obj = glm::dvec3(std::cos(w) * std::cos(u), std::cos(w) * std::sin(u), std::sin(w));
        p_obj = glm::dvec3(ring * std::cos(u), ring * std::sin(u), r * std::sin(w));
        ea = glm::dvec3(-std::sin(u), std::cos(u), 0.0);
        eb = glm::dvec3(-std::sin(w) * std::cos(u), -std::sin(w) * std::sin(u), std::cos(w));
        kappa_a = std::cos(w) / ring;
        kappa_b = 1.0 / r;
        h_a = ring * std::cos(w) / 12.0;
        h_b = r / 12.0;
        area = ring;
      }
      const glm::dvec3 p(eye.model_view * glm::dvec4(p_obj, 1.0));
      const glm::dvec3 n = glm::normalize(eye.normal_matrix * n_obj);
      const glm::dvec3 view = towards_camera(frame, p);
      const double facing = glm::dot(n, view);
      if (facing <= 0) continue;
      const ScreenScale ss = screen_scale(frame, scene, p);
      if (!in_frame(scene, ss.x, ss.y)) continue;
      // Curvature and h in object units, the directions in eye space: their product does not
      // depend on the model's scale.
      const glm::dvec3 a_eye = glm::normalize(linear * ea), b_eye = glm::normalize(linear * eb);
      const glm::dvec3 across = (view - facing * n) / std::max(facing, 0.15);
      // Per unit of the facet's depth h: the normal's tilt, and the point's move along the ray.
      const glm::dvec3 tilt =
          -(kappa_a * glm::dot(across, a_eye) * a_eye + kappa_b * glm::dot(across, b_eye) * b_eye);
      const glm::dvec3 move = -view * (scale / std::max(facing, 0.15));
      FacetSample s;
      s.h_a = h_a;
      s.h_b = h_b;
      s.weight = area * facing;
      const glm::dvec3 truth = shown(p, n);
      for (std::size_t k = 0; k < kReference.size(); ++k) {
        const int slices = kReference[k];
        const double da = 2.0 * kPi / slices;
        const double db =
            sphere ? kPi / std::max(slices / 2, 2) : 2.0 * kPi / std::max(slices / 2, 3);
        const double h = h_a * da * da + h_b * db * db;
        s.depth[k] = std::abs(h);
        s.error[k] =
            255.0 * mean3(glm::abs(shown(p + h * move, glm::normalize(n + h * tilt)) - truth));
      }
      f.facet_weight += s.weight;
      f.facet_samples.push_back(s);
    }
}

/// A sphere's silhouette colour and contrast (levels) at each piece of its outline in the
/// frame: the colour where the outer pixels' centres lie, kRimInset px inside the projected
/// circle (what an aliased edge pixel shows, or leaves out), against the background.
/// Orthographic inset: the point whose projection lies at (r - inset) / r of the radius.
void sphere_rim_colours(const Frame& frame, const Scene& scene, const Material& m, Footprint& f,
                        const glm::dvec3& background) {
  const glm::dvec3 c = f.eye_centre;
  const double radius = f.eye_radius;
  const glm::dvec3 d = frame.camera.projection == Projection::orthographic
                           ? glm::dvec3(0.0, 0.0, -1.0)
                           : glm::normalize(c);
  const double distance = glm::length(c);
  const double sin_b = frame.camera.projection == Projection::orthographic
                           ? 0.0
                           : std::min(radius / std::max(distance, 1e-300), 1.0);
  const double cos_b = std::sqrt(1.0 - sin_b * sin_b);
  const double q = std::max(0.0, 1.0 - kRimInset / std::max(f.r, 1e-9));
  const double facing = std::sqrt(1.0 - q * q);
  const double along = std::sqrt(1.0 - facing * facing);
  for (OutlinePiece& piece : f.outline) {
    glm::dvec3 w(piece.x - f.x, piece.y - f.y, 0.0);
    w -= glm::dot(w, d) * d;
    if (glm::length(w) < 1e-12) continue;
    w = glm::normalize(w);
    const glm::dvec3 n0 = -sin_b * d + cos_b * w;  // the silhouette's normal
    const glm::dvec3 t = -cos_b * d - sin_b * w;   // towards the camera, across the rim
    const glm::dvec3 n = glm::normalize(along * n0 + facing * t);
    const glm::dvec3 colour = displayed(frame, scene, m, c + radius * n, n);
    piece.colour = colour;
    piece.contrast = 255.0 * mean3(glm::abs(colour - background));
  }
}

/// The mean contrast of the outline's pieces that have one, weighted by their lengths.
double mean_contrast(const std::vector<OutlinePiece>& outline) {
  double sum = 0, length = 0;
  for (const OutlinePiece& piece : outline) {
    if (piece.contrast < 0) continue;
    sum += piece.length * piece.contrast;
    length += piece.length;
  }
  return length > 0 ? sum / length : 0.0;
}

/// Everything configuration-independent about one object.
Footprint footprint(const Frame& frame, const Scene& scene, const EyeObject& eye) {
  Footprint f;
  const Object& o = *eye.object;
  f.index = std::size_t(&o - scene.objects.data());
  f.shading = eye.shading;
  const bool custom = o.shaders.has_value() || scene.shaders.has_value();
  if (custom || eye.polygon_mode != PolygonMode::fill) return f;

  const double scale = max_column(eye.model_view);
  const glm::dvec3 centre(eye.model_view * glm::dvec4(0.0, 0.0, 0.0, 1.0));
  double bound = 0;  // bounding radius, eye units
  if (const auto* s = std::get_if<SphereMesh>(&o.mesh)) {
    f.kind = Footprint::Kind::sphere;
    bound = s->radius * scale;
    f.given = {s->slices, s->stacks, s->exact};
  } else if (const auto* t = std::get_if<TorusMesh>(&o.mesh)) {
    f.kind = Footprint::Kind::torus;
    bound = (t->major_radius + t->minor_radius) * scale;
    f.given = {t->slices, t->stacks, false};
  } else if (const auto* c = std::get_if<CubeMesh>(&o.mesh)) {
    f.kind = Footprint::Kind::cube;
    bound = c->size * std::sqrt(3.0) / 2.0 * scale;
  } else if (const auto* p = std::get_if<PlaneMesh>(&o.mesh)) {
    f.kind = Footprint::Kind::plane;
    bound = p->size * std::sqrt(2.0) / 2.0 * scale;
    f.given = {p->subdivisions, 0, false};
  } else {
    return f;
  }

  const ScreenScale ss = screen_scale(frame, scene, centre);
  const double limit = 2.0 * std::max(scene.width, scene.height);
  double r = bound * ss.px_per_unit;
  if (frame.camera.projection == Projection::perspective) {
    const double depth = std::max(-centre.z, frame.camera.near);
    r = depth > bound * 1.001
            ? bound / std::sqrt(depth * depth - bound * bound) * depth * ss.px_per_unit
            : limit;
  }
  r = std::min(r, limit);
  const bool all_behind =
      frame.camera.projection == Projection::perspective && -centre.z + bound < frame.camera.near;
  const double share = all_behind ? 0.0 : ss.behind ? 1.0 : visible_share(scene, ss.x, ss.y, r);
  const double frame_px = double(scene.width) * double(scene.height);
  const double unit = r / std::max(bound, 1e-300);  // px per eye unit, at the object
  f.r = r;
  f.x = ss.x;
  f.y = ss.y;
  f.depth = -centre.z;
  f.eye = &eye;
  f.eye_centre = centre;
  f.eye_radius = bound;
  switch (f.kind) {
    // A sphere's and a torus's area and perimeter, and a cube's perimeter, come from their
    // outline (outline_and_area, below); an object wholly behind the eye keeps 0.
    case Footprint::Kind::sphere:
      f.solid = r;
      break;
    case Footprint::Kind::torus: {
      const auto& t = std::get<TorusMesh>(o.mesh);
      f.tube = t.minor_radius * scale * unit;
      f.ring = t.major_radius * scale * unit;
      break;
    }
    case Footprint::Kind::cube: {
      const double edge = std::get<CubeMesh>(o.mesh).size * scale * unit;
      f.solid = edge / 2.0;
      f.area = std::min(kPi * r * r, 1.75 * edge * edge) * share;
      f.curved = f.area;
      break;
    }
    case Footprint::Kind::plane: {
      const double edge = std::get<PlaneMesh>(o.mesh).size * scale * unit;
      f.area = std::min(kPi * r * r, edge * edge) * share;
      f.perimeter = 4.0 * edge * share;
      f.curved = f.area;
      break;
    }
    case Footprint::Kind::unmodelled:
      break;
  }
  if (!all_behind) outline_and_area(frame, scene, eye, centre, f);
  f.area = std::min(f.area, frame_px);

  // Lighting strengths, per light: where the object can be lit at all, at full strength.
  const Material& m = eye.material ? *eye.material : Material{};
  const glm::dvec3 kd = m.diffuse_texture.empty() ? glm::dvec3(m.diffuse) : glm::dvec3(1.0);
  const double levels = 255.0 * std::max(scene.exposure, 0.0);
  f.shininess = m.shininess * (scene.reflection == Reflection::phong ? 4.0 : 1.0);
  for (const EyeLight& light : frame.lights) {
    const Reach rc = reach(light, centre, bound);
    if (!rc.reaches) {
      f.specular.push_back(0.0);
      continue;
    }
    const double spec =
        std::min(levels, levels * mean3(clamp01(m.specular * light.specular)) * rc.att);
    const double diff = std::min(levels, levels * mean3(clamp01(kd * light.diffuse)) * rc.att);
    f.specular.push_back(spec);
    f.diffuse += diff;
    // A plane's spot cone edges, roughly (the other kinds find theirs on the surface).
    if (rc.cone_edge && f.kind == Footprint::Kind::plane)
      f.spot_edges += (spec + diff) * 2.0 * r * std::min(share * 2.0, 1.0);
  }
  f.diffuse = std::min(f.diffuse, levels);
  // The step is the specular term's: none where no light has any on this material.
  const bool specular =
      std::any_of(f.specular.begin(), f.specular.end(), [](double v) { return v > 0; });
  if (f.kind != Footprint::Kind::plane) {
    // Spot cone edges from the surface itself. (A cube's faces are flat: no terminator
    // crosses one.)
    const Steps steps =
        surface_steps(frame, scene, eye, o.mesh, specular && f.kind != Footprint::Kind::cube);
    f.terminator = steps.terminator;
    f.spot_edges = steps.spot;
  }
  if (f.kind == Footprint::Kind::sphere || f.kind == Footprint::Kind::torus)
    facet_normals(frame, scene, eye, o.mesh, f);

  // The silhouette's contrast: the lit colour of grazing surface points against the
  // background (cubes and planes: every visible point, their edges are all silhouettes or
  // creases).
  const glm::dvec3 background = clamp01(glm::dvec3(scene.background));
  double rim_sum = 0, visible_max = 0, visible_sum = 0;
  int visible_count = 0;
  int rim_count = 0;
  double lambert_sum = 0, lambert_weight = 0;
  Material diffuse_only = m;
  diffuse_only.specular = glm::dvec3(0.0);
  diffuse_only.ambient = glm::dvec3(0.0);
  diffuse_only.emission = glm::dvec3(0.0);
  const auto lit = [&](const glm::dvec3& p, const glm::dvec3& n, const Material& mat) {
    return displayed(frame, scene, mat, p, n);
  };
  for (const SurfacePoint& sp : surface_points(o.mesh)) {
    const glm::dvec3 p(eye.model_view * glm::dvec4(sp.p, 1.0));
    const glm::dvec3 n = glm::normalize(eye.normal_matrix * sp.n);
    const double facing = glm::dot(n, -glm::normalize(p));
    if (facing < -0.05) continue;
    const glm::dvec3 colour = lit(p, n, m);
    const double diff = 255.0 * mean3(glm::abs(colour - background));
    visible_max = std::max(visible_max, diff);
    visible_sum += diff;
    f.mean_colour += colour;
    ++visible_count;
    if (facing < 0.35) {
      rim_sum += diff;
      f.rim_colour += colour;
      ++rim_count;
    }
    if (facing > 0) {
      lambert_sum += facing * 255.0 * mean3(lit(p, n, diffuse_only));
      lambert_weight += facing;
    }
  }
  f.lambert = lambert_weight > 0 ? lambert_sum / lambert_weight : 0.0;
  if (visible_count > 0) f.mean_colour /= double(visible_count);
  f.rim_colour = rim_count > 0 ? f.rim_colour / double(rim_count) : f.mean_colour;
  const bool planar = f.kind == Footprint::Kind::cube || f.kind == Footprint::Kind::plane;
  if (f.kind == Footprint::Kind::sphere && !f.outline.empty())
    sphere_rim_colours(frame, scene, m, f, background);
  if ((f.kind == Footprint::Kind::cube || f.kind == Footprint::Kind::sphere) && !f.outline.empty())
    f.contrast = mean_contrast(f.outline);  // per piece (a cube's from outline_and_area)
  else if (planar)
    f.contrast = visible_count > 0 ? visible_sum / visible_count : 0.0;
  else
    f.contrast = rim_count > 0 ? rim_sum / rim_count : visible_max;
  if (f.kind == Footprint::Kind::cube && f.shading == Shading::gouraud)
    f.faces =
        cube_face_error(frame, scene, eye, std::get<CubeMesh>(o.mesh).size, scale * unit) * share;
  return f;
}

/// The sagitta of a chord spanning `angle` on a circle of radius r, px.
double sagitta(double r, double angle) {
  return r * (1.0 - std::cos(std::min(angle, kPi) / 2.0));
}

/// The facets' normals' error (level-pixels) for facet angles da x db: at each of the
/// footprint's facet samples, the colour error at its tilt, interpolated between the
/// 8-, 16- and 32-slice meshes' (linear in the tilt below the 32-slice one, the 8-slice one's
/// above it), averaged by area over the visible surface, times its area.
double facet_error(const Footprint& f, double da, double db) {
  if (f.facet_weight <= 0) return 0;
  double sum = 0;
  for (const FacetSample& s : f.facet_samples) {
    const double x = std::abs(s.h_a * da * da + s.h_b * db * db);
    double e = s.error[0];
    if (x <= s.depth[2]) {
      e = s.depth[2] > 0 ? s.error[2] * x / s.depth[2] : 0.0;
    } else if (x < s.depth[0]) {
      const std::size_t k = x < s.depth[1] ? 1 : 0;  // between depth[k + 1] and depth[k]
      const double span = s.depth[k] - s.depth[k + 1];
      const double t = span > 0 ? (x - s.depth[k + 1]) / span : 1.0;
      e = s.error[k + 1] + t * (s.error[k] - s.error[k + 1]);
    }
    sum += s.weight * e;
  }
  return sum / f.facet_weight * f.area;
}

/// Gouraud's error at the highlights, over the Lambert term and at spot cone edges, in
/// level-pixels, for facets spanning angles da x db on a surface of curvature radii ra x rb
/// px (count: highlights).
void add_gouraud_error(const Footprint& f, double da, double db, double ra, double rb, double count,
                       AccuracyTerms& t) {
  const double s = f.shininess;
  const double facet = da * ra * db * rb;
  for (const double spec : f.specular) {
    if (spec <= 0) continue;
    const double lobe = std::min(f.area, count * 2.0 * kPi * ra * rb / (s + 2.0));
    const double fine = count * 1.16 * da * db * ra * rb * s / (s + 2.0);
    t.highlight += kHighlight * spec * std::min(fine, lobe + count * facet / 3.0);
  }
  t.lambert += kLambert * f.lambert * std::max(da, db) * std::max(da, db) * f.area;
  // A spot cone's edge smeared over one facet on either side.
  t.spot_smear += kSpotSmear * f.spot_edges * std::sqrt(facet);
}

/// One object's predicted error (levels over the whole image) under a configuration, by term.
AccuracyTerms object_error(const Footprint& f, const Config& c, int samples, double frame_px) {
  AccuracyTerms t;
  if (f.kind == Footprint::Kind::unmodelled) return t;
  const double edge = edge_factor(samples, c.exact);
  (c.exact ? t.edge_exact : t.edge) = edge * f.contrast * f.perimeter;  // level-pixels
  // A curved silhouette's pixels, shaded once at their centres, miss the colour's turn
  // across them: the tighter the curve (its radius in px), the more. An exact sphere under
  // MSAA is shaded per sample.
  const double bend = f.kind == Footprint::Kind::sphere  ? f.r
                      : f.kind == Footprint::Kind::torus ? f.tube
                                                         : 0.0;
  if (bend > 0 && (!c.exact || samples == 1))
    t.edge_bend =
        (samples > 1 ? kBendMulti : kBendSingle) * f.contrast * f.perimeter / std::max(bend, 0.5);
  const double spec_total = [&] {
    double sum = 0;
    for (const double s : f.specular) sum += s;
    return sum;
  }();
  // A highlight sampled at pixel centres instead of 16 samples (about 8 pi / e / 24 px of
  // its peak), never more than the lobe itself.
  const double sampling = kSampling * spec_total * (c.exact ? 4.0 / std::max(samples, 4) : 1.0);
  double seams = 0;
  switch (f.kind) {
    case Footprint::Kind::sphere: {
      if (!c.exact) {
        const double da = 2.0 * kPi / std::max(c.slices, 3);
        const double db = kPi / std::max(c.stacks, 2);
        const double sag = std::max(sagitta(f.r, da), sagitta(f.r, db));
        t.chord += kChord * f.contrast * f.perimeter * sag;
        // Its seams with other spheres move by sag / sin(angle), already clipped to what shows.
        seams = kSeam * f.seams * sag;
        // Across the disc, its pixels take the normals of other points of the sphere than the
        // ones they show, most towards the rim.
        t.facets += kFacets * facet_error(f, da, db);
        if (f.shading == Shading::gouraud) {
          add_gouraud_error(f, da, db, f.r, f.r, 1.0, t);
          t.terminator_smear += kTerminatorSmear * f.terminator * std::sqrt(da * db) * f.r;
        }
        if (f.shading == Shading::flat)
          t.flat += (f.diffuse + spec_total) * std::max(da, db) / 3.0 * f.area;
      }
      // Steps inside the disc (a spot cone's edge, the specular cut-off) are aliased like a
      // silhouette, per sample only on an exact sphere.
      const double step_edge = c.exact ? edge : edge_factor(1);
      t.spot += kSpotEdge * step_edge * f.spot_edges;
      t.terminator += kTerminatorEdge * step_edge * f.terminator;
      t.sampling += sampling;
      break;
    }
    case Footprint::Kind::torus: {
      const double da = 2.0 * kPi / std::max(c.slices, 3);
      const double db = 2.0 * kPi / std::max(c.stacks, 3);
      const double sag = sagitta(f.r, da) + sagitta(f.tube, db);
      t.chord += kChord * f.contrast * f.perimeter * sag;
      t.facets += kFacets * facet_error(f, da, db);
      if (f.shading == Shading::gouraud) {
        add_gouraud_error(f, da, db, f.ring + f.tube, f.tube, 2.0, t);
        t.terminator_smear +=
            kTerminatorSmear * f.terminator * std::sqrt(da * (f.ring + f.tube) * db * f.tube);
      }
      if (f.shading == Shading::flat)
        t.flat += (f.diffuse + spec_total) * std::max(da, db) / 3.0 * f.area;
      t.spot += kSpotEdge * edge_factor(1) * f.spot_edges;
      t.terminator += kTerminatorEdge * edge_factor(1) * f.terminator;
      t.sampling += 2.0 * sampling;
      break;
    }
    case Footprint::Kind::cube:
    case Footprint::Kind::plane: {
      // Planar faces: per-vertex lighting over one quad (per subdivision) misses what the
      // changing light and view directions draw on it, the highlight above all.
      const double cells = f.kind == Footprint::Kind::plane ? double(std::max(c.slices, 1)) : 1.0;
      if (f.kind == Footprint::Kind::cube && f.shading == Shading::gouraud)
        t.planar += kFaces * f.faces;
      else if (f.shading != Shading::phong)
        t.planar +=
            (kPlanarDiffuse * f.diffuse + (f.shininess > 0 ? kPlanarSpecular : 0.0) * spec_total) *
            f.curved / (cells * cells);
      else
        t.spot += (f.kind == Footprint::Kind::cube ? kSpotEdge : kSpotCrude) * edge_factor(1) *
                  f.spot_edges;
      t.sampling += sampling;
      break;
    }
    case Footprint::Kind::unmodelled:
      break;
  }
  // What nearer objects hide shows none of its error.
  for (double* v : {&t.edge, &t.edge_exact, &t.edge_bend, &t.chord}) *v *= f.rim_shown / frame_px;
  for (double* v : {&t.facets, &t.highlight, &t.lambert, &t.flat, &t.planar, &t.spot, &t.spot_smear,
                    &t.terminator, &t.terminator_smear, &t.sampling})
    *v *= f.area_seen / frame_px;
  t.chord += seams / frame_px;
  return t;
}

double object_cost(const Footprint& f, const Config& c, int samples) {
  if (f.kind == Footprint::Kind::unmodelled) return 0;
  double triangles = 12;
  if (f.kind == Footprint::Kind::sphere && !c.exact)
    triangles = 2.0 * c.slices * std::max(c.stacks - 1, 1);
  if (f.kind == Footprint::Kind::torus) triangles = 2.0 * c.slices * c.stacks;
  if (f.kind == Footprint::Kind::plane) triangles = 2.0 * c.slices * c.slices;
  const int s = std::max(samples, 1);
  double ms = (kCost.per_triangle + kCost.per_triangle_sample * (s - 1)) * triangles;
  if (c.exact) {
    ms += kCost.exact_draw + (kCost.per_exact_pixel + kCost.per_exact_sample * (s - 1)) * f.area;
  } else {
    ms += (f.shading == Shading::phong ? kCost.per_fragment_phong : kCost.per_fragment_vertex) *
          f.area;
  }
  return ms;
}

double frame_cost(const Scene& scene, int samples, bool any_exact) {
  const double px = double(scene.width) * double(scene.height);
  double ms = kCost.frame + kCost.per_sample * px * samples;
  if (any_exact && samples > 1) ms += kCost.per_float_sample * px * samples;
  return ms;
}

/// The configurations an object may take, given what is free.
std::vector<Config> candidates(const Footprint& f, const AccuracyFreedom& free) {
  std::vector<Config> out;
  const Config g = f.given;
  if (f.kind == Footprint::Kind::sphere || f.kind == Footprint::Kind::torus) {
    const int min_stacks = f.kind == Footprint::Kind::sphere ? 2 : 3;
    const bool exact_given = f.kind == Footprint::Kind::sphere && !free.exact && g.exact;
    if (!exact_given) {
      if (!free.slices && !free.stacks) {
        out.push_back({g.slices, g.stacks, false});
      } else {
        for (const int n : kSliceChoices) {
          Config c{g.slices, g.stacks, false};
          if (free.slices) c.slices = n;
          if (free.stacks) c.stacks = std::max(n / 2, min_stacks);
          out.push_back(c);
        }
      }
    }
    if (f.kind == Footprint::Kind::sphere && (free.exact || g.exact))
      out.push_back({g.slices, g.stacks, true});
  } else {
    out.push_back(g);
  }
  // Drop duplicates (a fixed field repeats the same configuration).
  std::vector<Config> unique;
  for (const Config& c : out)
    if (std::none_of(unique.begin(), unique.end(), [&](const Config& u) {
          return u.slices == c.slices && u.stacks == c.stacks && u.exact == c.exact;
        }))
      unique.push_back(c);
  return unique;
}

std::string primitive_name(Footprint::Kind k) {
  switch (k) {
    case Footprint::Kind::sphere:
      return "sphere";
    case Footprint::Kind::torus:
      return "torus";
    case Footprint::Kind::cube:
      return "cube";
    case Footprint::Kind::plane:
      return "plane";
    case Footprint::Kind::unmodelled:
      break;
  }
  return "mesh";
}

struct Option {
  Config config;
  AccuracyTerms terms;
  double error = 0, cost = 0;
};

/// For one sample count: each object's choice, greedily trading cost for error along the
/// lower convex hull of its options until the sum is within the budget, then backed off.
struct SamplePlan {
  std::vector<std::size_t> pick;  ///< per footprint, index into its hull
  std::vector<Option> chosen;     ///< per footprint, its option after the back-off
  double error = 0, cost = 0;
  bool met = false;
};

std::vector<Option> lower_hull(std::vector<Option> options) {
  std::sort(options.begin(), options.end(), [](const Option& a, const Option& b) {
    return a.cost < b.cost || (a.cost == b.cost && a.error < b.error);
  });
  std::vector<Option> front;  // strictly falling error with cost
  for (const Option& o : options)
    if (front.empty() || o.error < front.back().error) front.push_back(o);
  std::vector<Option> hull;
  for (const Option& o : front) {
    while (hull.size() >= 2) {
      const Option& a = hull[hull.size() - 2];
      const Option& b = hull.back();
      // b is on or above the segment a-o: drop it.
      const double cross =
          (b.cost - a.cost) * (o.error - a.error) - (b.error - a.error) * (o.cost - a.cost);
      if (cross > 0) break;
      hull.pop_back();
    }
    hull.push_back(o);
  }
  return hull;
}

/// Walks each object down its hull, the step buying the most error per cost first, until the
/// sum is within `target`; a step buying less than `min_step` is never taken. Then backs off:
/// the hull's last step can overshoot (an option above the hull, 16 slices between 8 and an
/// exact sphere, may meet the target for less), so while some object has a cheaper option of
/// all its own (`options`, not only the hull's) that keeps the sum within `target`, the one
/// saving the most is taken.
SamplePlan plan_for(const std::vector<std::vector<Option>>& hulls,
                    const std::vector<std::vector<Option>>& options, double target,
                    double min_step) {
  SamplePlan p;
  p.pick.assign(hulls.size(), 0);
  for (std::size_t i = 0; i < hulls.size(); ++i) {
    p.error += hulls[i][0].error;
    p.cost += hulls[i][0].cost;
  }
  while (p.error > target) {
    std::optional<std::size_t> best;
    double best_ratio = 0;
    for (std::size_t i = 0; i < hulls.size(); ++i) {
      if (p.pick[i] + 1 >= hulls[i].size()) continue;
      const Option& now = hulls[i][p.pick[i]];
      const Option& next = hulls[i][p.pick[i] + 1];
      // A step that buys almost nothing is not taken, so a budget out of reach does not
      // drive every object to its most expensive option.
      if (now.error - next.error < min_step) continue;
      const double ratio = (now.error - next.error) / std::max(next.cost - now.cost, 1e-9);
      if (!best || ratio > best_ratio) {
        best = i;
        best_ratio = ratio;
      }
    }
    if (!best) break;
    const Option& now = hulls[*best][p.pick[*best]];
    const Option& next = hulls[*best][p.pick[*best] + 1];
    p.error += next.error - now.error;
    p.cost += next.cost - now.cost;
    ++p.pick[*best];
  }
  p.met = p.error <= target;
  for (std::size_t i = 0; i < hulls.size(); ++i) p.chosen.push_back(hulls[i][p.pick[i]]);
  while (p.met) {
    std::optional<std::pair<std::size_t, std::size_t>> best;
    double best_saving = 0;
    for (std::size_t i = 0; i < options.size(); ++i)
      for (std::size_t j = 0; j < options[i].size(); ++j) {
        const Option& o = options[i][j];
        const double saving = p.chosen[i].cost - o.cost;
        if (saving > best_saving && p.error - p.chosen[i].error + o.error <= target) {
          best = std::pair{i, j};
          best_saving = saving;
        }
      }
    if (!best) break;
    const Option& o = options[best->first][best->second];
    p.error += o.error - p.chosen[best->first].error;
    p.cost -= best_saving;
    p.chosen[best->first] = o;
  }
  return p;
}

std::string fixed2(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

/// The seams where two spheres intersect (Footprint::seams): the circle where both surfaces
/// meet, at 48 points, each seen where it faces the camera on both spheres and lies in the
/// frame, with the two surfaces' lit colours there.
void intersect(const Frame& frame, const Scene& scene, std::vector<Footprint>& fps) {
  constexpr int kPoints = 48;
  const auto lit = [&](const EyeObject& eye, const glm::dvec3& p, const glm::dvec3& n) {
    return displayed(frame, scene, eye.material ? *eye.material : Material{}, p, n);
  };
  for (std::size_t i = 0; i < fps.size(); ++i)
    for (std::size_t j = i + 1; j < fps.size(); ++j) {
      Footprint &a = fps[i], &b = fps[j];
      if (a.kind != Footprint::Kind::sphere || b.kind != Footprint::Kind::sphere) continue;
      const glm::dvec3 axis = b.eye_centre - a.eye_centre;
      const double d = glm::length(axis);
      const double ra = a.eye_radius, rb = b.eye_radius;
      if (d <= std::abs(ra - rb) || d >= ra + rb || d <= 0) continue;
      const double along = (d * d + ra * ra - rb * rb) / (2.0 * d);
      const double rho = std::sqrt(std::max(0.0, ra * ra - along * along));
      const glm::dvec3 u = axis / d;
      const glm::dvec3 w1 =
          glm::normalize(std::abs(u.x) < 0.9 ? glm::cross(u, glm::dvec3(1, 0, 0))
                                             : glm::cross(u, glm::dvec3(0, 1, 0)));
      const glm::dvec3 w2 = glm::cross(u, w1);
      const glm::dvec3 hub = a.eye_centre + along * u;
      double sum = 0;
      for (int k = 0; k < kPoints; ++k) {
        const double phi0 = 2.0 * kPi * k / kPoints, phi1 = 2.0 * kPi * (k + 1) / kPoints;
        const glm::dvec3 p0 = hub + rho * (std::cos(phi0) * w1 + std::sin(phi0) * w2);
        const glm::dvec3 p1 = hub + rho * (std::cos(phi1) * w1 + std::sin(phi1) * w2);
        const glm::dvec3 p = (p0 + p1) / 2.0;
        const glm::dvec3 na = glm::normalize(p - a.eye_centre),
                         nb = glm::normalize(p - b.eye_centre);
        const glm::dvec3 view = towards_camera(frame, p);
        if (glm::dot(na, view) <= 0 || glm::dot(nb, view) <= 0) continue;
        const ScreenScale s0 = screen_scale(frame, scene, p0), s1 = screen_scale(frame, scene, p1);
        const double mx = (s0.x + s1.x) / 2.0, my = (s0.y + s1.y) / 2.0;
        if (!in_frame(scene, mx, my)) continue;
        const double sine = std::sqrt(std::max(0.0, 1.0 - glm::dot(na, nb) * glm::dot(na, nb)));
        const double contrast = 255.0 * mean3(glm::abs(lit(*a.eye, p, na) - lit(*b.eye, p, nb)));
        sum += contrast * std::hypot(s1.x - s0.x, s1.y - s0.y) / std::max(sine, 0.1);
      }
      a.seams += sum;
      b.seams += sum;
    }
}

/// The shares of each object's silhouette and area that nearer objects hide: points on its
/// outline and inside its disc, tested against the discs that nearer spheres and cubes
/// surely cover (tori, planes and unmodelled meshes hide nothing, to stay on the safe side).
void occlude(std::vector<Footprint>& fps) {
  constexpr int kRing = 48, kRadial = 4;
  for (Footprint& f : fps) {
    if (f.kind == Footprint::Kind::unmodelled || f.r <= 0) continue;
    const auto hidden = [&](double px, double py) {
      return std::any_of(fps.begin(), fps.end(), [&](const Footprint& o) {
        if (&o == &f || o.solid <= 0 || o.depth >= f.depth) return false;
        const double dx = px - o.x, dy = py - o.y;
        return dx * dx + dy * dy < o.solid * o.solid;
      });
    };
    // The farther object whose disc lies behind a point, the nearest of them (or none).
    const auto behind = [&](double px, double py) {
      const Footprint* found = nullptr;
      for (const Footprint& o : fps) {
        if (&o == &f || o.solid <= 0 || o.depth <= f.depth) continue;
        const double dx = px - o.x, dy = py - o.y;
        if (dx * dx + dy * dy < o.solid * o.solid && (!found || o.depth < found->depth)) found = &o;
      }
      return found;
    };
    int rim = 0, inside = 0, inside_count = 0;
    double hidden_length = 0, length = 0, shown = 0;
    for (const OutlinePiece& piece : f.outline) {
      length += piece.length;
      if (hidden(piece.x, piece.y)) {
        hidden_length += piece.length;
        continue;
      }
      double contrast = piece.contrast >= 0 ? piece.contrast : f.contrast;
      if (piece.colour || piece.contrast < 0)
        if (const Footprint* o = behind(piece.x, piece.y))
          contrast = 255.0 * mean3(glm::abs(piece.colour.value_or(f.rim_colour) - o->mean_colour));
      shown += contrast * piece.length;
    }
    for (int i = 0; i < kRing; ++i) {
      const double a = 2.0 * kPi * (i + 0.5) / kRing;
      if (hidden(f.x + f.r * std::cos(a), f.y + f.r * std::sin(a))) ++rim;
      for (int j = 0; j < kRadial; ++j) {
        const double d = f.r * std::sqrt((j + 0.5) / kRadial);
        inside += hidden(f.x + d * std::cos(a), f.y + d * std::sin(a)) ? 1 : 0;
        ++inside_count;
      }
    }
    // Without an outline in the frame (nothing to count), the share of a ring no nearer disc
    // covers.
    f.rim_shown = length > 0 && f.contrast > 0 ? shown / (f.contrast * length)
                  : length > 0                 ? 1.0 - hidden_length / length
                                               : 1.0 - double(rim) / kRing;
    f.area_seen = 1.0 - double(inside) / inside_count;
  }
}

Result<std::vector<Footprint>> footprints(const Scene& scene, const Frame& frame) {
  std::vector<Footprint> out(scene.objects.size());
  for (const EyeObject& eye : frame.objects) {
    Footprint f = footprint(frame, scene, eye);
    out[f.index] = std::move(f);
  }
  occlude(out);
  intersect(frame, scene, out);
  return out;
}

void add_unmodelled_warnings(const Scene& scene, const std::vector<Footprint>& fps,
                             AccuracyPlan& plan) {
  for (const Footprint& f : fps) {
    if (f.kind != Footprint::Kind::unmodelled) continue;
    const Object& o = scene.objects[f.index];
    std::string why = "its mesh is not a built-in primitive";
    if (o.shaders || scene.shaders)
      why = "it is drawn with custom shaders";
    else if (o.polygon_mode.value_or(scene.polygon_mode) != PolygonMode::fill)
      why = "its polygon mode is not fill";
    plan.warnings.push_back("/objects/" + std::to_string(f.index) +
                            ": the accuracy model leaves this object out of its prediction (" +
                            why + ")");
  }
}

}  // namespace

Result<AccuracyPlan> predict_accuracy(const Scene& scene) {
  auto frame = detail::prepare_frame(scene);
  if (!frame) return frame.error();
  auto fps = footprints(scene, frame.value());
  if (!fps) return fps.error();
  const double px = double(scene.width) * double(scene.height);
  AccuracyPlan plan;
  plan.msaa = scene.msaa;
  bool any_exact = false;
  for (const Footprint& f : fps.value()) {
    AccuracyObjectChoice c;
    c.object = f.index;
    c.name = scene.objects[f.index].name;
    c.primitive = primitive_name(f.kind);
    c.modelled = f.kind != Footprint::Kind::unmodelled;
    c.slices = f.given.slices;
    c.stacks = f.given.stacks;
    c.exact = f.given.exact;
    any_exact = any_exact || c.exact;
    c.terms = object_error(f, f.given, scene.msaa, px);
    c.predicted_error = c.terms.total();
    c.predicted_ms = object_cost(f, f.given, scene.msaa);
    plan.predicted_error += c.predicted_error;
    plan.predicted_ms += c.predicted_ms;
    plan.objects.push_back(std::move(c));
  }
  plan.predicted_ms += frame_cost(scene, scene.msaa, any_exact);
  plan.budget = plan.predicted_error;
  add_unmodelled_warnings(scene, fps.value(), plan);
  return plan;
}

Result<AccuracyPlan> plan_accuracy(const Scene& scene, const AccuracyRequest& request) {
  auto frame = detail::prepare_frame(scene);
  if (!frame) return frame.error();
  auto fps_result = footprints(scene, frame.value());
  if (!fps_result) return fps_result.error();
  const std::vector<Footprint>& fps = fps_result.value();
  const double px = double(scene.width) * double(scene.height);

  std::vector<int> sample_counts;
  if (request.msaa) {
    for (const int s : kSampleChoices)
      if (s <= std::max(request.max_samples, 1)) sample_counts.push_back(s);
  } else {
    sample_counts.push_back(scene.msaa);
  }

  // Each sample count's options per object, on their lower hulls.
  std::vector<std::vector<std::vector<Option>>> hulls_by_samples, options_by_samples;
  for (const int samples : sample_counts) {
    std::vector<std::vector<Option>> hulls, all;
    for (const Footprint& f : fps) {
      const AccuracyFreedom free =
          f.index < request.objects.size() ? request.objects[f.index] : AccuracyFreedom{};
      std::vector<Option> options;
      for (const Config& c : candidates(f, free)) {
        const AccuracyTerms terms = object_error(f, c, samples, px);
        options.push_back({c, terms, terms.total(), object_cost(f, c, samples)});
      }
      hulls.push_back(lower_hull(options));
      all.push_back(std::move(options));
    }
    hulls_by_samples.push_back(std::move(hulls));
    options_by_samples.push_back(std::move(all));
  }

  const auto make_plan = [&](std::size_t k, const SamplePlan& sp) {
    const int samples = sample_counts[k];
    AccuracyPlan plan;
    plan.budget = request.budget;
    plan.msaa = samples;
    plan.msaa_chosen = request.msaa;
    bool any_exact = false;
    for (std::size_t i = 0; i < fps.size(); ++i) {
      const Footprint& f = fps[i];
      const Option& o = sp.chosen[i];
      const AccuracyFreedom free =
          f.index < request.objects.size() ? request.objects[f.index] : AccuracyFreedom{};
      AccuracyObjectChoice c;
      c.object = f.index;
      c.name = scene.objects[f.index].name;
      c.primitive = primitive_name(f.kind);
      c.modelled = f.kind != Footprint::Kind::unmodelled;
      c.slices = o.config.slices;
      c.stacks = o.config.stacks;
      c.exact = o.config.exact;
      any_exact = any_exact || c.exact;
      if (f.kind == Footprint::Kind::sphere || f.kind == Footprint::Kind::torus) {
        if (free.slices && !c.exact) c.chosen.push_back("slices");
        if (free.stacks && !c.exact) c.chosen.push_back("stacks");
        if (f.kind == Footprint::Kind::sphere && free.exact) c.chosen.push_back("exact");
      }
      c.predicted_error = o.error;
      c.terms = o.terms;
      c.predicted_ms = o.cost;
      plan.objects.push_back(std::move(c));
    }
    plan.predicted_error = sp.error;
    plan.predicted_ms = sp.cost + frame_cost(scene, samples, any_exact);
    plan.met = sp.error <= request.budget;
    return plan;
  };

  // The cheapest sample count whose plan meets `target`.
  const auto cheapest_within = [&](double target) {
    std::optional<AccuracyPlan> best;
    double least = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < sample_counts.size(); ++k) {
      const SamplePlan sp =
          plan_for(hulls_by_samples[k], options_by_samples[k], target, kMinStep * request.budget);
      least = std::min(least, sp.error);
      if (!sp.met) continue;
      AccuracyPlan plan = make_plan(k, sp);
      if (!best || plan.predicted_ms < best->predicted_ms) best = std::move(plan);
    }
    return std::pair{best, least};
  };

  auto [best, least] = cheapest_within(request.budget);
  // Out of reach: not the least predicted error whatever it costs, but the cheapest plan
  // within kUnreachableMargin of it (the model cannot tell such plans apart).
  if (!best) best = cheapest_within(least * (1.0 + kUnreachableMargin)).first;
  AccuracyPlan plan = std::move(*best);
  if (!plan.met)
    plan.warnings.push_back("/accuracy: the budget of " + fixed2(request.budget) +
                            " levels cannot be met with the fields left free; the choice is "
                            "predicted at " +
                            fixed2(plan.predicted_error) + " levels, within " +
                            fixed2(100.0 * kUnreachableMargin) +
                            " % of the least the model can reach");
  add_unmodelled_warnings(scene, fps, plan);
  return plan;
}

void apply_accuracy(Scene& scene, const AccuracyPlan& plan) {
  scene.msaa = plan.msaa;
  for (const AccuracyObjectChoice& c : plan.objects) {
    if (c.object >= scene.objects.size()) continue;
    Object& o = scene.objects[c.object];
    if (auto* s = std::get_if<SphereMesh>(&o.mesh)) {
      s->slices = c.slices;
      s->stacks = c.stacks;
      s->exact = c.exact;
    } else if (auto* t = std::get_if<TorusMesh>(&o.mesh)) {
      t->slices = c.slices;
      t->stacks = c.stacks;
    }
  }
}

Scene accuracy_reference(const Scene& scene) {
  Scene s = scene;
  s.shading = Shading::phong;
  for (Object& o : s.objects) {
    o.shading.reset();
    if (auto* t = std::get_if<TorusMesh>(&o.mesh)) {
      t->slices = kReferenceTorusSlices;
      t->stacks = kReferenceTorusSlices / 2;
    }
  }
  return s;
}

}  // namespace shadepipe
