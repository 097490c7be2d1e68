// fit_camera (scene.hpp): framing everything a scene draws.
//
// Every object is described by its support function h(n) = max over the object of n . p in
// world space, exact for each kind of mesh: an ellipsoid (a sphere under its model matrix),
// a box, a square, a torus (a circle swept by a ball) and the vertices of an inline mesh.
// Four of the directions are the outward normals of the view frustum's side planes through
// the eye; an object lies inside the plane when h(n) <= n . eye, which, with the eye on the
// line through the bounds' centre c along the kept view direction, gives the least distance
// from c directly: D >= (h(n) - n . c) / sin(half angle). So the framing is exact for the
// shapes drawn, not for a bounding sphere around them, and costs one pass over the vertices.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <variant>

#include <shadepipe/scene.hpp>

namespace shadepipe {
namespace {

/// The fitted bounds fill at most 1 / kMargin of the view's half-width and half-height.
constexpr double kMargin = 1.1;

constexpr std::size_t kDirections = 12;
using Directions = std::array<glm::dvec3, kDirections>;
using Support = std::array<double, kDirections>;

/// The support of one object along each direction: max over its points of n . p.
void add_support(const Object& o, const Directions& dirs, Support& h) {
  const glm::dmat3 linear(o.model);
  const glm::dvec3 origin(o.model[3]);
  const glm::dmat3 transposed = glm::transpose(linear);
  for (std::size_t k = 0; k < kDirections; ++k) {
    const glm::dvec3& n = dirs[k];
    const glm::dvec3 m = transposed * n;  // n in object space (support of L K is h_K(L^T n))
    double s = -std::numeric_limits<double>::infinity();
    if (const auto* sphere = std::get_if<SphereMesh>(&o.mesh)) {
      s = glm::dot(n, origin) + sphere->radius * glm::length(m);
    } else if (const auto* cube = std::get_if<CubeMesh>(&o.mesh)) {
      s = glm::dot(n, origin) + cube->size / 2.0 * (std::abs(m.x) + std::abs(m.y) + std::abs(m.z));
    } else if (const auto* plane = std::get_if<PlaneMesh>(&o.mesh)) {
      s = glm::dot(n, origin) + plane->size / 2.0 * (std::abs(m.x) + std::abs(m.z));
    } else if (const auto* torus = std::get_if<TorusMesh>(&o.mesh)) {
      s = glm::dot(n, origin) + torus->major_radius * std::hypot(m.x, m.y) +
          torus->minor_radius * glm::length(m);
    } else {
      continue;  // inline meshes: below, in one pass for all directions
    }
    h[k] = std::max(h[k], s);
  }
  const auto* mesh = std::get_if<InlineMesh>(&o.mesh);
  if (mesh == nullptr) return;
  const std::vector<double>& p = mesh->positions;
  for (std::size_t i = 0; i + 2 < p.size(); i += 3) {
    const glm::dvec3 w = linear * glm::dvec3(p[i], p[i + 1], p[i + 2]) + origin;
    for (std::size_t k = 0; k < kDirections; ++k) h[k] = std::max(h[k], glm::dot(dirs[k], w));
  }
}

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

}  // namespace

Result<Camera> fit_camera(const Scene& scene) {
  Camera cam = scene.camera;
  cam.fit = false;
  if (auto v = view_matrix(cam); !v) return v.error();
  bool any = false;
  for (const Object& o : scene.objects) {
    const auto* mesh = std::get_if<InlineMesh>(&o.mesh);
    if (mesh == nullptr || mesh->positions.size() >= 3) any = true;
  }
  if (!any) return cam;  // nothing drawn: nothing to frame

  const glm::dvec3 f = glm::normalize(cam.target - cam.eye);
  const glm::dvec3 s = glm::normalize(glm::cross(f, cam.up));
  const glm::dvec3 u = glm::cross(s, f);
  const glm::dvec3 b = -f;  // towards the eye
  const double aspect = static_cast<double>(scene.width) / scene.height;
  const double ty = std::tan(glm::radians(cam.fov_y_deg) / 2.0) / kMargin;
  const double hy = std::atan(ty), hx = std::atan(ty * aspect);
  // 0-5: the world axes (the bounding box), 6-9: the frustum's right, left, top and bottom
  // plane normals, 10-11: towards and away from the eye. Orthographic views use 6-9 as the
  // view's own +s, -s, +u, -u.
  const bool ortho = cam.projection == Projection::orthographic;
  const Directions dirs{glm::dvec3(1, 0, 0),
                        glm::dvec3(-1, 0, 0),
                        glm::dvec3(0, 1, 0),
                        glm::dvec3(0, -1, 0),
                        glm::dvec3(0, 0, 1),
                        glm::dvec3(0, 0, -1),
                        ortho ? s : s * std::cos(hx) + b * std::sin(hx),
                        ortho ? -s : -s * std::cos(hx) + b * std::sin(hx),
                        ortho ? u : u * std::cos(hy) + b * std::sin(hy),
                        ortho ? -u : -u * std::cos(hy) + b * std::sin(hy),
                        b,
                        -b};
  Support h;
  h.fill(-std::numeric_limits<double>::infinity());
  for (const Object& o : scene.objects) add_support(o, dirs, h);

  const glm::dvec3 hi(h[0], h[2], h[4]), lo(-h[1], -h[3], -h[5]);
  const glm::dvec3 centre = (hi + lo) / 2.0;
  double radius = glm::length(hi - lo) / 2.0;
  if (!finite(centre) || !std::isfinite(radius))
    return make_error(ErrorCode::invalid_request,
                      "camera fit: the bounds of what the scene draws are not finite", "/camera");
  if (!(radius > 0.0)) radius = 1.0;                   // everything drawn is one point
  const double towards = h[10] - glm::dot(b, centre);  // extent from the centre to the eye
  const double away = h[11] + glm::dot(b, centre);

  double distance = 0.0, near = 0.0, far = 0.0;
  if (ortho) {
    const double half =
        std::max({h[8] - glm::dot(u, centre), h[9] + glm::dot(u, centre),
                  (h[6] - glm::dot(s, centre)) / aspect, (h[7] + glm::dot(s, centre)) / aspect});
    cam.ortho_height = 2.0 * kMargin * (half > 0.0 ? half : radius);
    distance = towards + radius;
    near = radius / 2.0;
    far = distance + away + radius / 2.0;
  } else {
    const std::array<double, 4> sines{std::sin(hx), std::sin(hx), std::sin(hy), std::sin(hy)};
    for (std::size_t k = 0; k < 4; ++k)
      distance = std::max(distance, (h[6 + k] - glm::dot(dirs[6 + k], centre)) / sines[k]);
    // The eye stays in front of the nearest point even when nothing spreads sideways.
    distance = std::max({distance, towards + radius / 100.0, radius / 100.0});
    near = (distance - towards) / 2.0;
    far = 1.5 * (distance + away);
  }
  cam.target = centre;
  cam.eye = centre + b * distance;
  cam.near = near;
  cam.far = far;
  if (!finite(cam.eye) || !(near > 0.0) || !(far > near) || !std::isfinite(far) ||
      !std::isfinite(cam.ortho_height))
    return make_error(ErrorCode::invalid_request,
                      "camera fit: the bounds of what the scene draws are too large to frame",
                      "/camera");
  return cam;
}

}  // namespace shadepipe
