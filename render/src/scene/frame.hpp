// A scene prepared for one frame, in eye space and double precision: the shared front half of
// the GL renderer and the float64 reference renderer. Everything camera-relative is composed
// here on the CPU in double (view * model, lights moved into eye space), so that neither
// renderer ever handles large world coordinates in float.
#pragma once

#include <glm/glm.hpp>

#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe::detail {

enum class LightKind { point, parallel, spot };

/// A light in eye space.
struct EyeLight {
  LightKind kind = LightKind::point;
  glm::dvec3 position{0.0};   ///< point and spot: eye-space position
  glm::dvec3 direction{0.0};  ///< parallel: unit vector towards the light; spot: unit axis A
  double cos_cutoff = -1.0;   ///< spot: cos(theta), computed in double
  double exponent = 0.0;      ///< spot: alpha
  glm::dvec3 ambient{0.0}, diffuse{0.0}, specular{0.0};
  glm::dvec3 attenuation{1.0, 0.0, 0.0};
};

/// An object in eye space.
struct EyeObject {
  const Object* object = nullptr;
  const Material* material = nullptr;
  glm::dmat4 model_view{1.0};
  /// Transforms object-space normals to eye space: the cofactor matrix of model_view's upper
  /// 3x3 (well defined for singular transforms such as a zero scale, and equal to the
  /// inverse transpose up to a positive factor), scaled so its largest entry is 1.
  glm::dmat3 normal_matrix{1.0};
  Shading shading = Shading::phong;
  PolygonMode polygon_mode = PolygonMode::fill;
  bool blended = false;     ///< diffuse alpha < 1
  double sort_depth = 0.0;  ///< eye-space z of the object's origin (more negative = farther)
};

struct Frame {
  /// The camera the frame is seen from: the scene's, or fit_camera's when Camera::fit is
  /// set. Renderers read it here, never from the scene.
  Camera camera;
  glm::dmat4 view{1.0};
  glm::dmat4 projection{1.0};
  std::vector<EyeLight> lights;    ///< in the scene's order
  std::vector<EyeObject> objects;  ///< opaque first (scene order), then blended back to front
  std::size_t first_blended = 0;   ///< index of the first blended object in `objects`
};

/// Prepares the frame; fails on invalid scenes (see shadepipe::validate) and on an
/// "object:NAME" light space naming no object.
Result<Frame> prepare_frame(const Scene& scene);

/// Whether per-fragment lighting may take plain lengths (SP_BOUNDED_RANGE, shaders/lighting.glsl):
/// the near plane is at least 1e-6 from the eye, every corner of the view volume at most 1e12,
/// and every point and spot light at most 1e12. The view volume is convex, so its corners bound
/// every point inside it.
bool bounded_range(const Frame& frame);

/// Cofactor normal matrix as described at EyeObject::normal_matrix.
glm::dmat3 normal_matrix(const glm::dmat3& m);

}  // namespace shadepipe::detail
