// The float64 reference renderer (see reference.hpp and api/NUMERICS.md).
//
// How it is organised, and why:
// - Everything is computed in eye space from detail::prepare_frame, like the GL renderer, so
//   the two differ only where the GPU rounds in float or approximates; the lighting is the
//   one function in lighting.cpp.
// - Analytic primitives under per-fragment shading are intersected exactly (a ray per
//   sample, transformed into object space by the inverse model-view, so any invertible
//   affine transform works); that is the truth the tessellated GL render approximates. All
//   other objects are rasterised from build_mesh's triangles, clipped against the near plane
//   in eye space, with perspective-correct interpolation and coverage decided at sample
//   centres. Shared edges are evaluated in a canonical vertex order with a consistent tie
//   rule, so a sample on an edge belongs to exactly one of the two triangles.
// - Opaque surfaces are resolved first with a depth buffer and shaded once per sample (the
//   nearest fragment is all that survives GL_LESS, so deferring the shading changes nothing
//   but the cost). Blended objects then follow in the frame's back-to-front order, each in
//   two passes (back faces, then front faces), tested against the opaque depth and blended
//   fragment by fragment in draw order.
// - The image is cut into bands of rows; worker threads take bands from a counter local to
//   the call and write disjoint rows of the output, so there is no shared mutable state.
#include <shadepipe/mesh.hpp>
#include <shadepipe/reference.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <shadepipe/json/json_text.hpp>

#include "reference/lighting.hpp"
#include "scene/frame.hpp"

namespace shadepipe {
namespace {

using detail::EyeObject;
using detail::Frame;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// How one object is drawn.
enum class Method { ray_sphere, ray_cube, ray_plane, raster };

/// An axis-aligned rectangle in window coordinates (y up, pixels).
struct WindowRect {
  double xmin = -kInf, xmax = kInf, ymin = -kInf, ymax = kInf;
};

/// A vertex after near-plane clipping and projection.
struct ScreenVertex {
  double x = 0.0, y = 0.0;  ///< window coordinates, y up, in pixels
  double inv_w = 1.0;       ///< 1 / clip w (perspective-correct interpolation)
  glm::dvec3 p{0.0};        ///< eye-space position
  glm::dvec3 a{0.0};        ///< phong: eye-space normal; gouraud: intensity I; flat: unused
};

/// A triangle ready for scan conversion, counter-clockwise in window space.
struct ScreenTriangle {
  std::array<std::uint32_t, 3> v{};
  std::uint32_t face = 0;  ///< the source triangle (flat shading's intensity)
  bool front = true;       ///< faces the viewer (the side its normals point to)
  WindowRect rect;         ///< bounding rectangle
};

/// Per-object data shared read-only by the workers.
struct PreparedObject {
  const EyeObject* eye = nullptr;
  Method method = Method::raster;
  // Ray casting.
  glm::dmat4 inverse_model_view{1.0};
  double half_size = 0.0;  ///< sphere radius, half the cube's edge, half the plane's side
  WindowRect rect;         ///< where on screen the primitive can be (unbounded if unknown)
  // Rasterisation.
  std::vector<ScreenVertex> vertices;
  std::vector<ScreenTriangle> triangles;
  std::vector<glm::dvec3> face_intensity;        ///< flat: I per source triangle
  std::vector<std::vector<std::uint32_t>> bins;  ///< triangles overlapping each band
};

/// What every worker reads.
struct Job {
  const Scene* scene = nullptr;
  const Frame* frame = nullptr;
  std::vector<PreparedObject> objects;  ///< in frame order
  std::size_t first_blended = 0;
  glm::dmat4 inverse_projection{1.0};
  int n = 1;          ///< samples per pixel along each axis
  int band_rows = 1;  ///< pixel rows per band
  int bands = 1;
  glm::dvec4 background{0.0};  ///< clamped to [0, 1], as a unorm colour buffer stores it
  bool clamp = true;           ///< ReferenceOptions::clamp
};

/// The nearest opaque fragment of one sample, shaded after all opaque objects are drawn.
struct Fragment {
  double depth = kInf;         ///< eye-space distance along -z
  int object = -1;             ///< index into Job::objects, -1 for none
  bool has_intensity = false;  ///< a holds I (gouraud, flat) rather than a normal
  glm::dvec3 p{0.0};
  glm::dvec3 a{0.0};
};

/// One surface point produced by a ray or a rasterised triangle.
struct Hit {
  double depth = 0.0;
  glm::dvec3 p{0.0};
  glm::dvec3 a{0.0};
  bool has_intensity = false;
};

int derive_supersample(int msaa) {
  if (msaa >= 8) return 4;
  if (msaa >= 2) return 2;
  return 1;
}

std::size_t object_index(const Scene& scene, const EyeObject& e) {
  return static_cast<std::size_t>(e.object - scene.objects.data());
}

// ---------------------------------------------------------------------------------------
// Ray casting

/// An intersection in object space: the ray parameter, the object-space normal and whether
/// the surface faces the ray (its normal points against the ray direction).
struct RayHit {
  double t = 0.0;
  glm::dvec3 normal{0.0};
  bool front = true;
};

/// Up to two hits, nearest first.
struct RayHits {
  std::array<RayHit, 2> hit{};
  int count = 0;
};

RayHits intersect_sphere(const glm::dvec3& o, const glm::dvec3& d, double r) {
  RayHits out;
  const double a = glm::dot(d, d);
  const double b = glm::dot(o, d);  // half the linear coefficient
  // b^2 - a c computed from the distance of the line to the centre, which keeps its
  // precision near the silhouette where the textbook form cancels.
  const glm::dvec3 perp = o - (b / a) * d;
  const double disc = a * (r * r - glm::dot(perp, perp));
  if (!(disc >= 0.0)) return out;
  const double c = glm::dot(o, o) - r * r;
  const double q = -(b + std::copysign(std::sqrt(disc), b));
  double t0 = q / a;
  double t1 = q != 0.0 ? c / q : t0;
  if (t0 > t1) std::swap(t0, t1);
  for (const double t : {t0, t1}) {
    const glm::dvec3 x = o + t * d;
    out.hit[static_cast<std::size_t>(out.count++)] = RayHit{t, x, glm::dot(x, d) < 0.0};
  }
  return out;
}

RayHits intersect_cube(const glm::dvec3& o, const glm::dvec3& d, double h) {
  RayHits out;
  double t_near = -kInf, t_far = kInf;
  int near_axis = -1, far_axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (std::abs(o[k]) > h) return out;
      continue;
    }
    double t0 = (-h - o[k]) / d[k], t1 = (h - o[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      near_axis = k;
    }
    if (t1 < t_far) {
      t_far = t1;
      far_axis = k;
    }
  }
  if (!(t_near <= t_far) || near_axis < 0 || far_axis < 0) return out;
  glm::dvec3 n_in(0.0), n_out(0.0);
  n_in[near_axis] = d[near_axis] > 0.0 ? -1.0 : 1.0;
  n_out[far_axis] = d[far_axis] > 0.0 ? 1.0 : -1.0;
  out.hit[0] = RayHit{t_near, n_in, true};
  out.hit[1] = RayHit{t_far, n_out, false};
  out.count = 2;
  return out;
}

RayHits intersect_plane(const glm::dvec3& o, const glm::dvec3& d, double h) {
  RayHits out;
  if (d.y == 0.0) return out;  // edge-on: zero area, as for the rasterised square
  const double t = -o.y / d.y;
  const glm::dvec3 x = o + t * d;
  if (std::abs(x.x) > h || std::abs(x.z) > h) return out;
  out.hit[0] = RayHit{t, glm::dvec3(0.0, 1.0, 0.0), d.y < 0.0};
  out.count = 1;
  return out;
}

/// The eye-space ray of a sample: from the near plane (t = 0) to the far plane (t = 1).
struct Ray {
  glm::dvec3 origin, direction;
};

Ray sample_ray(const Job& job, double xw, double yw) {
  const double nx = 2.0 * xw / job.scene->width - 1.0;
  const double ny = 2.0 * yw / job.scene->height - 1.0;
  const glm::dvec4 a = job.inverse_projection * glm::dvec4(nx, ny, -1.0, 1.0);
  const glm::dvec4 b = job.inverse_projection * glm::dvec4(nx, ny, 1.0, 1.0);
  const glm::dvec3 o = glm::dvec3(a) / a.w;
  return Ray{o, glm::dvec3(b) / b.w - o};
}

RayHits cast(const PreparedObject& obj, const Ray& ray) {
  const glm::dvec3 o = glm::dvec3(obj.inverse_model_view * glm::dvec4(ray.origin, 1.0));
  const glm::dvec3 d = glm::dvec3(obj.inverse_model_view * glm::dvec4(ray.direction, 0.0));
  switch (obj.method) {
    case Method::ray_sphere:
      return intersect_sphere(o, d, obj.half_size);
    case Method::ray_cube:
      return intersect_cube(o, d, obj.half_size);
    case Method::ray_plane:
      return intersect_plane(o, d, obj.half_size);
    case Method::raster:
      break;
  }
  assert(false && "cast() on a rasterised object");
  return {};
}

/// The eye-space surface point of a ray hit; false when outside the near/far range.
bool to_hit(const PreparedObject& obj, const Ray& ray, const RayHit& rh, const Camera& cam,
            Hit& out) {
  out.p = ray.origin + rh.t * ray.direction;
  out.depth = -out.p.z;
  if (!(out.depth >= cam.near && out.depth <= cam.far)) return false;
  out.a = obj.eye->normal_matrix * rh.normal;
  out.has_intensity = false;
  return true;
}

// ---------------------------------------------------------------------------------------
// Triangle preparation: eye space, near-plane clipping, projection, binning

struct EyeVertex {
  glm::dvec3 p{0.0};
  glm::dvec3 a{0.0};
};

ScreenVertex project(const Job& job, const EyeVertex& e) {
  const glm::dvec4 clip = job.frame->projection * glm::dvec4(e.p, 1.0);
  ScreenVertex s;
  s.inv_w = 1.0 / clip.w;
  s.x = (clip.x * s.inv_w + 1.0) / 2.0 * job.scene->width;
  s.y = (clip.y * s.inv_w + 1.0) / 2.0 * job.scene->height;
  s.p = e.p;
  s.a = e.a;
  return s;
}

/// Adds a triangle over three vertices of obj.vertices: drops zero-area and off-screen
/// ones, orients it counter-clockwise and records its facing.
void add_triangle(const Job& job, PreparedObject& obj, std::array<std::uint32_t, 3> v,
                  std::uint32_t face, bool mirrored) {
  const ScreenVertex& a = obj.vertices[v[0]];
  const ScreenVertex& b = obj.vertices[v[1]];
  const ScreenVertex& c = obj.vertices[v[2]];
  const double area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
  if (!(area != 0.0) || !std::isfinite(area)) return;
  ScreenTriangle t;
  t.face = face;
  t.front = (area > 0.0) != mirrored;
  if (area < 0.0) std::swap(v[1], v[2]);
  t.v = v;
  t.rect = {std::min({a.x, b.x, c.x}), std::max({a.x, b.x, c.x}), std::min({a.y, b.y, c.y}),
            std::max({a.y, b.y, c.y})};
  if (t.rect.xmax < 0.0 || t.rect.ymax < 0.0 || t.rect.xmin > job.scene->width ||
      t.rect.ymin > job.scene->height)
    return;
  obj.triangles.push_back(t);
}

/// Clips the eye-space triangle against z <= -near and adds what is left. Points on a cut
/// edge are always interpolated from the inside vertex towards the outside one, so two
/// triangles sharing the edge produce bit-identical vertices.
void clip_and_add(const Job& job, PreparedObject& obj, const std::array<EyeVertex, 3>& tri,
                  std::uint32_t face, bool mirrored) {
  const double near = job.frame->camera.near;
  std::array<double, 3> dist{};
  for (int k = 0; k < 3; ++k) dist[k] = -near - tri[k].p.z;  // >= 0 inside
  std::array<EyeVertex, 4> poly{};
  int count = 0;
  for (int k = 0; k < 3; ++k) {
    const int j = (k + 1) % 3;
    const bool in_k = dist[k] >= 0.0, in_j = dist[j] >= 0.0;
    if (in_k) poly[static_cast<std::size_t>(count++)] = tri[k];
    if (in_k != in_j) {
      const int i = in_k ? k : j, o = in_k ? j : k;  // inside, outside
      const double s = dist[i] / (dist[i] - dist[o]);
      EyeVertex x;
      x.p = tri[i].p + s * (tri[o].p - tri[i].p);
      x.p.z = -near;  // exactly on the plane
      x.a = tri[i].a + s * (tri[o].a - tri[i].a);
      poly[static_cast<std::size_t>(count++)] = x;
    }
  }
  if (count < 3) return;
  const auto base = static_cast<std::uint32_t>(obj.vertices.size());
  for (int k = 0; k < count; ++k)
    obj.vertices.push_back(project(job, poly[static_cast<std::size_t>(k)]));
  for (int k = 1; k + 1 < count; ++k)
    add_triangle(
        job, obj,
        {base, base + static_cast<std::uint32_t>(k), base + static_cast<std::uint32_t>(k + 1)},
        face, mirrored);
}

/// The unit normal of a triangle, zero only when its vertices are exactly collinear. The edges
/// are rescaled first, so a tiny (or huge) triangle keeps its direction: whether a face is
/// degenerate must not depend on its size.
glm::dvec3 face_normal(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  glm::dvec3 e1 = b - a, e2 = c - a;
  const double m = std::max({std::abs(e1.x), std::abs(e1.y), std::abs(e1.z), std::abs(e2.x),
                             std::abs(e2.y), std::abs(e2.z)});
  if (!(m > 0.0) || !std::isfinite(m)) return glm::dvec3(0.0);
  e1 /= m;
  e2 /= m;
  const glm::dvec3 n = glm::cross(e1, e2);
  const double len = glm::length(n);
  return len > 0.0 ? n / len : glm::dvec3(0.0);
}

/// Intensities that are interpolated are capped at 1e30 (as the GL vertex stage does):
/// anything above 1 clamps to 1 anyway, and a zero weight must never meet an infinity.
glm::dvec3 cap(const glm::dvec3& intensity) {
  return glm::min(intensity, glm::dvec3(1e30));
}

void prepare_raster(const Job& job, PreparedObject& obj, const MeshData& mesh) {
  const EyeObject& e = *obj.eye;
  const Scene& scene = *job.scene;
  const std::span<const detail::EyeLight> lights(job.frame->lights);
  const double near = job.frame->camera.near;
  const bool mirrored = glm::determinant(glm::dmat3(e.model_view)) < 0.0;

  std::vector<EyeVertex> eye(mesh.positions.size());
  for (std::size_t i = 0; i < eye.size(); ++i) {
    eye[i].p = glm::dvec3(e.model_view * glm::dvec4(mesh.positions[i], 1.0));
    eye[i].a = e.normal_matrix * mesh.normals[i];
  }
  if (e.shading == Shading::flat) {
    obj.face_intensity.resize(mesh.triangle_count());
    for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
      const EyeVertex& a = eye[mesh.indices[3 * t]];
      const EyeVertex& b = eye[mesh.indices[3 * t + 1]];
      const EyeVertex& c = eye[mesh.indices[3 * t + 2]];
      glm::dvec3 normal = face_normal(a.p, b.p, c.p);
      const glm::dvec3 sum = a.a + b.a + c.a;
      if (glm::dot(normal, sum) < 0.0) normal = -normal;
      obj.face_intensity[t] =
          cap(detail::lighting_intensity((a.p + b.p + c.p) / 3.0, normal, *e.material, lights,
                                         scene.global_ambient, scene.reflection));
    }
  } else if (e.shading == Shading::gouraud) {
    for (EyeVertex& v : eye)
      v.a = cap(detail::lighting_intensity(v.p, v.a, *e.material, lights, scene.global_ambient,
                                           scene.reflection));
  }

  // Vertices wholly in front of the near plane are projected once and shared; clipped
  // triangles get vertices of their own.
  obj.vertices.reserve(eye.size());
  for (const EyeVertex& v : eye)
    obj.vertices.push_back(-near - v.p.z >= 0.0 ? project(job, v) : ScreenVertex{});
  obj.triangles.reserve(mesh.triangle_count());
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::array<std::uint32_t, 3> idx{mesh.indices[3 * t], mesh.indices[3 * t + 1],
                                           mesh.indices[3 * t + 2]};
    const std::array<EyeVertex, 3> tri{eye[idx[0]], eye[idx[1]], eye[idx[2]]};
    const auto face = static_cast<std::uint32_t>(t);
    if (std::all_of(tri.begin(), tri.end(),
                    [&](const EyeVertex& v) { return -near - v.p.z >= 0.0; }))
      add_triangle(job, obj, idx, face, mirrored);
    else
      clip_and_add(job, obj, tri, face, mirrored);
  }

  // Bin by band: band b covers window y in [H - (b + 1) * rows, H - b * rows].
  obj.bins.assign(static_cast<std::size_t>(job.bands), {});
  const double height = scene.height;
  for (std::size_t t = 0; t < obj.triangles.size(); ++t) {
    const ScreenTriangle& tri = obj.triangles[t];
    const double top = std::max(0.0, height - tri.rect.ymax);
    const double bottom = std::min(height, height - tri.rect.ymin);  // no int overflow below
    const int b0 = static_cast<int>(std::floor(top / job.band_rows));
    const int b1 = std::min(job.bands - 1, static_cast<int>(std::floor(bottom / job.band_rows)));
    for (int b = std::max(b0, 0); b <= b1; ++b)
      obj.bins[static_cast<std::size_t>(b)].push_back(static_cast<std::uint32_t>(t));
  }
}

// ---------------------------------------------------------------------------------------
// Per-band rendering

/// Edge function of the directed edge a -> b at (x, y), positive to its left. It is
/// evaluated with the endpoints in a canonical order and negated when needed, so the two
/// triangles sharing an edge get exactly opposite values.
struct Edge {
  const ScreenVertex* lo;
  const ScreenVertex* hi;
  double sign;
  bool owns_ties;  ///< a sample exactly on the edge belongs to this triangle

  Edge(const ScreenVertex& a, const ScreenVertex& b) {
    const bool ordered = a.x < b.x || (a.x == b.x && a.y < b.y);
    lo = ordered ? &a : &b;
    hi = ordered ? &b : &a;
    sign = ordered ? 1.0 : -1.0;
    const double dx = b.x - a.x, dy = b.y - a.y;
    owns_ties = dy > 0.0 || (dy == 0.0 && dx < 0.0);
  }
  double operator()(double x, double y) const {
    return sign * ((hi->x - lo->x) * (y - lo->y) - (hi->y - lo->y) * (x - lo->x));
  }
  bool inside(double e) const { return e > 0.0 || (e == 0.0 && owns_ties); }
};

class BandRenderer {
 public:
  explicit BandRenderer(const Job& job)
      : job_(job),
        cols_(job.scene->width * job.n),
        rows_(job.band_rows * job.n),
        fragments_(static_cast<std::size_t>(cols_) * static_cast<std::size_t>(rows_)),
        colour_(fragments_.size()) {}

  void render(int band, FloatImage& out) {
    const Scene& scene = *job_.scene;
    band_ = band;
    py0_ = band * job_.band_rows;
    const int py1 = std::min(scene.height, py0_ + job_.band_rows);
    sample_rows_ = (py1 - py0_) * job_.n;
    std::fill(fragments_.begin(), fragments_.end(), Fragment{});

    for (std::size_t i = 0; i < job_.first_blended; ++i) draw_opaque(static_cast<int>(i));
    resolve_opaque();
    for (std::size_t i = job_.first_blended; i < job_.objects.size(); ++i) {
      draw_blended(job_.objects[i], false);
      draw_blended(job_.objects[i], true);
    }

    const int n = job_.n;
    const double inv = 1.0 / (n * n);
    for (int py = py0_; py < py1; ++py) {
      for (int px = 0; px < scene.width; ++px) {
        glm::dvec4 sum(0.0);
        for (int sy = 0; sy < n; ++sy)
          for (int sx = 0; sx < n; ++sx) sum += colour_[index((py - py0_) * n + sy, px * n + sx)];
        const glm::dvec4 c = sum * inv;
        double* dst = out.pixel(px, py);
        for (int k = 0; k < 4; ++k) dst[k] = c[k];
      }
    }
  }

 private:
  /// The intensity scaled by the scene's exposure, before the clamp of lighting_colour.
  glm::dvec3 exposed(const glm::dvec3& intensity) const { return intensity * job_.scene->exposure; }
  /// lighting_colour, or without its clamp (ReferenceOptions::clamp).
  glm::dvec4 colour(const glm::dvec3& intensity, const Material& m) const {
    return job_.clamp ? detail::lighting_colour(intensity, m) : glm::dvec4(intensity, m.diffuse.w);
  }
  std::size_t index(int row, int col) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(cols_) +
           static_cast<std::size_t>(col);
  }
  /// Window coordinates (y up) of a sample of this band.
  double sample_x(int col) const { return (col + 0.5) / job_.n; }
  double sample_y(int row) const { return job_.scene->height - (py0_ + (row + 0.5) / job_.n); }

  /// The samples of this band whose centres lie in the rectangle: columns [c0, c1], rows
  /// [r0, r1] (empty when c0 > c1 or r0 > r1).
  struct SampleRange {
    int c0, c1, r0, r1;
  };
  SampleRange samples_in(const WindowRect& r) const {
    // Clamped in double first: a triangle grazing the near plane can reach far off screen.
    const auto to_int = [](double v, int lo, int hi) {
      return static_cast<int>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
    };
    const int n = job_.n;
    const double height = job_.scene->height;
    const double top = static_cast<double>(py0_) * n;
    return {to_int(std::ceil(r.xmin * n - 0.5), 0, cols_),
            to_int(std::floor(r.xmax * n - 0.5), -1, cols_ - 1),
            to_int(std::ceil((height - r.ymax) * n - 0.5) - top, 0, sample_rows_),
            to_int(std::floor((height - r.ymin) * n - 0.5) - top, -1, sample_rows_ - 1)};
  }

  void draw_opaque(int object) {
    const PreparedObject& obj = job_.objects[static_cast<std::size_t>(object)];
    const auto keep = [&](int row, int col, const Hit& h) {
      Fragment& f = fragments_[index(row, col)];
      if (!(h.depth < f.depth)) return;
      f.depth = h.depth;
      f.object = object;
      f.has_intensity = h.has_intensity;
      f.p = h.p;
      f.a = h.a;
    };
    if (obj.method == Method::raster) {
      for (const std::uint32_t t : obj.bins[static_cast<std::size_t>(band_)])
        rasterise(obj, obj.triangles[t], keep);
      return;
    }
    const Camera& cam = job_.frame->camera;
    const SampleRange s = samples_in(obj.rect);
    for (int row = s.r0; row <= s.r1; ++row) {
      for (int col = s.c0; col <= s.c1; ++col) {
        const Ray ray = sample_ray(job_, sample_x(col), sample_y(row));
        const RayHits hits = cast(obj, ray);
        for (int k = 0; k < hits.count; ++k) {
          Hit h;
          if (to_hit(obj, ray, hits.hit[static_cast<std::size_t>(k)], cam, h)) {
            keep(row, col, h);
            break;  // the nearest hit inside the depth range
          }
        }
      }
    }
  }

  void resolve_opaque() {
    const Scene& scene = *job_.scene;
    const std::span<const detail::EyeLight> lights(job_.frame->lights);
    for (int row = 0; row < sample_rows_; ++row) {
      for (int col = 0; col < cols_; ++col) {
        const std::size_t i = index(row, col);
        const Fragment& f = fragments_[i];
        if (f.object < 0) {
          colour_[i] = job_.background;
          continue;
        }
        const Material& m = *job_.objects[static_cast<std::size_t>(f.object)].eye->material;
        colour_[i] = colour(exposed(f.has_intensity ? f.a
                                                    : detail::lighting_intensity(
                                                          f.p, f.a, m, lights, scene.global_ambient,
                                                          scene.reflection)),
                            m);
      }
    }
  }

  void blend(int row, int col, const PreparedObject& obj, const Hit& h) {
    const std::size_t i = index(row, col);
    if (!(h.depth < fragments_[i].depth)) return;  // depth test, no depth write
    const Scene& scene = *job_.scene;
    const Material& m = *obj.eye->material;
    const glm::dvec4 src =
        colour(exposed(h.has_intensity
                           ? h.a
                           : detail::lighting_intensity(h.p, h.a, m, std::span(job_.frame->lights),
                                                        scene.global_ambient, scene.reflection)),
               m);
    glm::dvec4& dst = colour_[i];
    const double a = src.w;
    dst = glm::dvec4(glm::dvec3(src) * a + glm::dvec3(dst) * (1.0 - a), a + dst.w * (1.0 - a));
  }

  void draw_blended(const PreparedObject& obj, bool front) {
    if (obj.method == Method::raster) {
      for (const std::uint32_t t : obj.bins[static_cast<std::size_t>(band_)]) {
        const ScreenTriangle& tri = obj.triangles[t];
        if (tri.front != front) continue;
        rasterise(obj, tri, [&](int row, int col, const Hit& h) { blend(row, col, obj, h); });
      }
      return;
    }
    const Camera& cam = job_.frame->camera;
    const SampleRange s = samples_in(obj.rect);
    for (int row = s.r0; row <= s.r1; ++row) {
      for (int col = s.c0; col <= s.c1; ++col) {
        const Ray ray = sample_ray(job_, sample_x(col), sample_y(row));
        const RayHits hits = cast(obj, ray);
        for (int k = 0; k < hits.count; ++k) {
          const RayHit& rh = hits.hit[static_cast<std::size_t>(k)];
          Hit h;
          if (rh.front == front && to_hit(obj, ray, rh, cam, h)) blend(row, col, obj, h);
        }
      }
    }
  }

  /// Calls emit(row, col, hit) for every sample of this band the triangle covers, with
  /// eye-space position, depth and attribute interpolated perspective-correctly.
  template <class Emit>
  void rasterise(const PreparedObject& obj, const ScreenTriangle& tri, Emit&& emit) {
    const Camera& cam = job_.frame->camera;
    const auto [c0, c1, r0, r1] = samples_in(tri.rect);
    if (c0 > c1 || r0 > r1) return;

    const ScreenVertex& v0 = obj.vertices[tri.v[0]];
    const ScreenVertex& v1 = obj.vertices[tri.v[1]];
    const ScreenVertex& v2 = obj.vertices[tri.v[2]];
    const Edge e12(v1, v2), e20(v2, v0), e01(v0, v1);
    const bool flat = obj.eye->shading == Shading::flat;
    const bool intensity = obj.eye->shading != Shading::phong;
    const glm::dvec3 face_i = flat ? obj.face_intensity[tri.face] : glm::dvec3(0.0);

    for (int row = r0; row <= r1; ++row) {
      const double y = sample_y(row);
      for (int col = c0; col <= c1; ++col) {
        const double x = sample_x(col);
        const double w0 = e12(x, y), w1 = e20(x, y), w2 = e01(x, y);
        if (!e12.inside(w0) || !e20.inside(w1) || !e01.inside(w2)) continue;
        // Perspective-correct weights: screen barycentrics over clip w, renormalised.
        const double q0 = w0 * v0.inv_w, q1 = w1 * v1.inv_w, q2 = w2 * v2.inv_w;
        const double sum = q0 + q1 + q2;
        if (!(sum > 0.0)) continue;
        const double b0 = q0 / sum, b1 = q1 / sum, b2 = q2 / sum;
        Hit h;
        h.p = b0 * v0.p + b1 * v1.p + b2 * v2.p;
        h.depth = -h.p.z;
        if (!(h.depth >= cam.near && h.depth <= cam.far)) continue;
        h.has_intensity = intensity;
        h.a = flat ? face_i : b0 * v0.a + b1 * v1.a + b2 * v2.a;
        emit(row, col, h);
      }
    }
  }

  const Job& job_;
  int cols_ = 0;  ///< sample columns
  int rows_ = 0;  ///< sample rows of a full band
  int band_ = 0;
  int py0_ = 0;          ///< first pixel row of the band
  int sample_rows_ = 0;  ///< sample rows of this band (the last one may be short)
  std::vector<Fragment> fragments_;
  std::vector<glm::dvec4> colour_;
};

/// The window rectangle of the projected bounding box of a ray-cast primitive; unbounded
/// when part of the box is behind the near plane (its projection is then not bounded by
/// the projected corners).
WindowRect primitive_rect(const Job& job, const PreparedObject& obj) {
  const double h = obj.half_size;
  const double hy = obj.method == Method::ray_plane ? 0.0 : h;
  WindowRect r{kInf, -kInf, kInf, -kInf};
  for (int k = 0; k < 8; ++k) {
    const glm::dvec3 corner(k & 1 ? h : -h, k & 2 ? hy : -hy, k & 4 ? h : -h);
    EyeVertex v;
    v.p = glm::dvec3(obj.eye->model_view * glm::dvec4(corner, 1.0));
    if (!(-job.frame->camera.near - v.p.z >= 0.0)) return WindowRect{};
    const ScreenVertex s = project(job, v);
    r = {std::min(r.xmin, s.x), std::max(r.xmax, s.x), std::min(r.ymin, s.y),
         std::max(r.ymax, s.y)};
  }
  return r;
}

/// What the reference does not model is an error naming it, never a silent difference from
/// the GL renderer: lines and points, vertex colours and textures.
Status check_modelled(const Scene& scene, const EyeObject& e, const MeshData& mesh,
                      const std::string& path) {
  const auto refuse = [](const std::string& what, std::string where) {
    return make_error(
        ErrorCode::invalid_request,
        "the float64 reference renderer does not model " + what + "; render it with the GL backend",
        std::move(where));
  };
  if (mesh.topology != Topology::triangles)
    return refuse(mesh.topology == Topology::points ? "points" : "lines", path + "/mesh");
  if (!mesh.colors.empty()) return refuse("vertex colours", path + "/mesh/colors");
  if (!e.material->diffuse_texture.empty()) {
    for (const auto& [name, material] : scene.materials)
      if (&material == e.material)
        return refuse("textures", pointer_append("/materials", name) + "/texture");
    return refuse("textures", path + "/material");
  }
  return Ok{};
}

Status prepare_objects(const Scene& scene, Job& job) {
  for (const EyeObject& e : job.frame->objects) {
    const std::string path = "/objects/" + std::to_string(object_index(scene, e));
    if (e.polygon_mode != PolygonMode::fill)
      return make_error(ErrorCode::invalid_request,
                        "the reference renderer models polygon_mode fill only",
                        e.object->polygon_mode ? path + "/polygon_mode" : "/polygon_mode");
    PreparedObject obj;
    obj.eye = &e;
    const glm::dmat3 m3(e.model_view);
    const double det = glm::determinant(m3);
    const double scale = glm::length(m3[0]) * glm::length(m3[1]) * glm::length(m3[2]);
    // A singular (zero-scale) transform has no inverse to carry rays into object space;
    // such an object is rasterised like everything else.
    const bool invertible = std::abs(det) > 1e-12 * scale && std::isfinite(det);
    const auto* exact = std::get_if<SphereMesh>(&e.object->mesh);
    const bool exact_sphere = exact != nullptr && exact->exact;  // always per fragment in GL
    if ((e.shading == Shading::phong || exact_sphere) && invertible) {
      if (const auto* s = std::get_if<SphereMesh>(&e.object->mesh)) {
        obj.method = Method::ray_sphere;
        obj.half_size = s->radius;
      } else if (const auto* c = std::get_if<CubeMesh>(&e.object->mesh)) {
        obj.method = Method::ray_cube;
        obj.half_size = c->size / 2.0;
      } else if (const auto* p = std::get_if<PlaneMesh>(&e.object->mesh)) {
        obj.method = Method::ray_plane;
        obj.half_size = p->size / 2.0;
      }
    }
    // Built even for ray-cast primitives, so that parameters GL would reject fail here too.
    Result<MeshData> mesh = build_mesh(e.object->mesh);
    if (!mesh) {
      Error err = mesh.error();
      err.path = path + "/mesh" + err.path;
      return err;
    }
    if (auto s = check_modelled(scene, e, *mesh, path); !s) return s.error();
    if (obj.method == Method::ray_sphere || obj.method == Method::ray_cube ||
        obj.method == Method::ray_plane) {
      obj.inverse_model_view = glm::inverse(e.model_view);
      obj.rect = primitive_rect(job, obj);
    } else {
      prepare_raster(job, obj, *mesh);
    }
    job.objects.push_back(std::move(obj));
  }
  return Ok{};
}

}  // namespace

Result<FloatImage> render_reference(const Scene& scene, const ReferenceOptions& options) {
  if (options.supersample < 0 || options.supersample > 16)
    return make_error(ErrorCode::invalid_request,
                      "supersample must be between 0 (derive from msaa) and 16", "/supersample");
  Result<Frame> frame = detail::prepare_frame(scene);
  if (!frame) return frame.error();

  Job job;
  job.scene = &scene;
  job.frame = &*frame;
  job.first_blended = frame->first_blended;
  job.inverse_projection = glm::inverse(frame->projection);
  job.n = options.supersample > 0 ? options.supersample : derive_supersample(scene.msaa);
  // About 32 sample rows per band, and at most ~half a million samples (some 50 MB of
  // per-thread buffers) unless a single pixel row is wider than that.
  const long long samples_per_row = static_cast<long long>(scene.width) * job.n * job.n;
  job.band_rows = static_cast<int>(
      std::max(1LL, std::min<long long>(32 / job.n, (1LL << 19) / samples_per_row)));
  job.bands = (scene.height + job.band_rows - 1) / job.band_rows;
  job.background = glm::clamp(scene.background, glm::dvec4(0.0), glm::dvec4(1.0));
  job.clamp = options.clamp;
  if (auto s = prepare_objects(scene, job); !s) return s.error();

  FloatImage image;
  image.width = scene.width;
  image.height = scene.height;
  image.rgba.assign(
      static_cast<std::size_t>(scene.width) * static_cast<std::size_t>(scene.height) * 4, 0.0);

  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads =
      std::clamp(options.threads > 0 ? options.threads : static_cast<int>(hw), 1, job.bands);
  std::atomic<int> next{0};
  const auto work = [&] {
    BandRenderer band(job);
    for (int b = next++; b < job.bands; b = next++) band.render(b, image);
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads - 1));
  try {
    for (int i = 1; i < threads; ++i) pool.emplace_back(work);
  } catch (const std::system_error&) {
    // No more threads to be had: the ones started (and this one) share the bands.
  }
  work();
  for (std::thread& t : pool) t.join();
  return image;
}

}  // namespace shadepipe
