#include "scene/frame.hpp"

#include <algorithm>
#include <cmath>

namespace shadepipe::detail {

glm::dmat3 normal_matrix(const glm::dmat3& m) {
  // Cofactor matrix: cof(M) = det(M) * inverse(M)^T when M is invertible, and still maps
  // normals correctly when M is singular (a zero scale along one axis).
  glm::dmat3 c;
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) {
      const int c0 = (col + 1) % 3, c1 = (col + 2) % 3;
      const int r0 = (row + 1) % 3, r1 = (row + 2) % 3;
      c[col][row] = m[c0][r0] * m[c1][r1] - m[c1][r0] * m[c0][r1];
    }
  }
  const double det = glm::determinant(m);
  if (det < 0.0) c = -c;  // keep normals on the same side under mirroring transforms
  double largest = 0.0;
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) largest = std::max(largest, std::abs(c[col][row]));
  if (largest > 0.0) c /= largest;
  return c;
}

namespace {

// Scaled by the largest component first, so that no square leaves double's range.
glm::dvec3 safe_normalize(const glm::dvec3& v) {
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (!(m > 0.0) || !std::isfinite(m)) return glm::dvec3(0.0);
  const glm::dvec3 u = v / m;
  return u / glm::length(u);
}

}  // namespace

bool bounded_range(const Frame& frame) {
  constexpr double kNear = 1e-6, kFar = 1e12;
  if (!(frame.camera.near >= kNear)) return false;
  const glm::dmat4 eye_of_clip = glm::inverse(frame.projection);
  for (int corner = 0; corner < 8; ++corner) {
    const glm::dvec4 q = eye_of_clip * glm::dvec4(corner & 1 ? 1.0 : -1.0, corner & 2 ? 1.0 : -1.0,
                                                  corner & 4 ? 1.0 : -1.0, 1.0);
    if (!(std::fabs(q.w) > 0.0) || !(glm::length(glm::dvec3(q) / q.w) <= kFar)) return false;
  }
  return std::all_of(frame.lights.begin(), frame.lights.end(), [](const EyeLight& l) {
    return l.kind == LightKind::parallel || glm::length(l.position) <= kFar;
  });
}

Result<Frame> prepare_frame(const Scene& scene) {
  if (auto s = validate(scene); !s) return s.error();
  Frame frame;
  frame.camera = scene.camera;
  if (scene.camera.fit) {
    auto fitted = fit_camera(scene);
    if (!fitted) return fitted.error();
    frame.camera = fitted.value();
  }
  frame.view = view_matrix(frame.camera).value();
  frame.projection =
      projection_matrix(frame.camera, static_cast<double>(scene.width) / scene.height);

  std::vector<EyeObject> opaque, blended;
  for (const Object& o : scene.objects) {
    EyeObject e;
    e.object = &o;
    e.material = scene.material(o.material);
    e.model_view = frame.view * o.model;
    e.normal_matrix = normal_matrix(glm::dmat3(e.model_view));
    e.shading = o.shading.value_or(scene.shading);
    e.polygon_mode = o.polygon_mode.value_or(scene.polygon_mode);
    e.blended = e.material->diffuse.w < 1.0;
    e.sort_depth = e.model_view[3][2];
    (e.blended ? blended : opaque).push_back(e);
  }
  std::stable_sort(blended.begin(), blended.end(), [](const EyeObject& a, const EyeObject& b) {
    return a.sort_depth < b.sort_depth;  // farthest (most negative z) first
  });
  frame.first_blended = opaque.size();
  frame.objects = std::move(opaque);
  frame.objects.insert(frame.objects.end(), blended.begin(), blended.end());

  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    glm::dmat4 to_eye = frame.view;
    if (l.space == LightSpace::view) {
      to_eye = glm::dmat4(1.0);
    } else if (l.space == LightSpace::object) {
      const auto it = std::find_if(scene.objects.begin(), scene.objects.end(),
                                   [&](const Object& o) { return o.name == l.space_object; });
      if (it == scene.objects.end())
        return make_error(ErrorCode::invalid_request,
                          "light space names no object \"" + l.space_object + "\"",
                          "/lights/" + std::to_string(i) + "/space");
      to_eye = frame.view * it->model;
    }
    EyeLight e;
    e.ambient = l.ambient;
    e.diffuse = l.diffuse;
    e.specular = l.specular;
    e.attenuation = l.attenuation;
    if (l.position.w == 0.0) {
      e.kind = LightKind::parallel;
      e.direction = safe_normalize(glm::dmat3(to_eye) * glm::dvec3(l.position));
    } else {
      e.position = glm::dvec3(to_eye * glm::dvec4(glm::dvec3(l.position) / l.position.w, 1.0));
      if (l.spot) {
        e.kind = LightKind::spot;
        e.direction = safe_normalize(glm::dmat3(to_eye) * l.spot->direction);
        e.cos_cutoff = std::cos(glm::radians(l.spot->cutoff_deg));
        e.exponent = l.spot->exponent;
      }
    }
    frame.lights.push_back(e);
  }
  return frame;
}

}  // namespace shadepipe::detail
