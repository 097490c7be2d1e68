// The scene model: everything a render needs, as plain C++ values in double precision.
// Requests (JSON, glTF) are mapped onto these types outside the library's GL code; the GL
// renderer and the float64 reference renderer both read them. Defaults here are the
// documented defaults of the request fields (api/REQUEST.md).
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>
#include <shadepipe/shaders.hpp>

namespace shadepipe {

enum class Projection { perspective, orthographic };

struct Camera {
  Projection projection = Projection::perspective;
  glm::dvec3 eye{0.0, 0.0, 3.0};
  glm::dvec3 target{0.0, 0.0, 0.0};
  glm::dvec3 up{0.0, 1.0, 0.0};
  double fov_y_deg = 45.0;    ///< perspective: full vertical field of view
  double ortho_height = 2.0;  ///< orthographic: full height of the view volume
  double near = 0.1;
  double far = 100.0;
  /// Frame the bounds of everything drawn: keep the direction eye - target (and up), move
  /// the eye back along it and set near and far from the bounds (fit_camera).
  bool fit = false;
};

/// The frame a light's position (and spot direction) is given in.
enum class LightSpace {
  world,   ///< fixed in the scene
  view,    ///< fixed to the camera (eye space): moves with it
  object,  ///< fixed to a named object: moves with its transform
};

struct Spot {
  glm::dvec3 direction{0.0, 0.0, -1.0};  ///< axis A, in the light's space
  double cutoff_deg = 30.0;              ///< theta, in [0, 90]
  double exponent = 0.0;                 ///< alpha
};

struct Light {
  /// Homogeneous: w = 1 point light at xyz, w = 0 parallel light arriving from xyz.
  glm::dvec4 position{2.0, 2.0, 2.0, 1.0};
  LightSpace space = LightSpace::world;
  std::string space_object;  ///< object name when space == object
  glm::dvec3 ambient{0.2, 0.2, 0.2};
  glm::dvec3 diffuse{1.0, 1.0, 1.0};
  glm::dvec3 specular{1.0, 1.0, 1.0};
  glm::dvec3 attenuation{1.0, 0.0, 0.0};  ///< c0, c1, c2 (ignored for w = 0)
  std::optional<Spot> spot;               ///< only for w = 1
};

struct Material {
  glm::dvec3 ambient{0.2, 0.2, 0.2};
  glm::dvec4 diffuse{0.8, 0.3, 0.3, 1.0};  ///< alpha < 1 makes the material blended
  glm::dvec3 specular{1.0, 1.0, 1.0};
  double shininess = 32.0;
  glm::dvec3 emission{0.0, 0.0, 0.0};
  /// Key into Scene::textures: a texture whose RGBA modulates the diffuse colour (kd) at
  /// the vertex's texture coordinates; empty for none.
  std::string diffuse_texture;
  /// Applied to the texture coordinates before sampling (KHR_texture_transform): a 2D
  /// affine map as a 3x3 matrix, (u', v', 1) = M (u, v, 1).
  glm::dmat3 diffuse_texture_transform{1.0};
};

/// How texture coordinates outside [0, 1] map onto the image (GL's wrap modes).
enum class TextureWrap { repeat, mirrored_repeat, clamp_to_edge };
/// Texel filtering (GL's nearest and linear).
enum class TextureFilter { nearest, linear };

/// An image a sampler or a material reads. Texture coordinate (0, 0) is the first texel
/// of the image's top row (the glTF convention: the image is uploaded top row first).
struct Texture {
  std::shared_ptr<const Image> image;  ///< straight 8-bit RGBA; shared so scenes copy cheaply
  TextureWrap wrap_s = TextureWrap::repeat;
  TextureWrap wrap_t = TextureWrap::repeat;
  TextureFilter mag_filter = TextureFilter::linear;
  TextureFilter min_filter = TextureFilter::linear;
  bool mipmaps = true;  ///< minification blends between mipmap levels (GL_*_MIPMAP_LINEAR)
};

enum class Shading { phong, gouraud, flat };
enum class Reflection { blinn_phong, phong };
enum class PolygonMode { fill, line, point };

/// UV sphere centred at the origin, poles on the y axis.
struct SphereMesh {
  double radius = 1.0;
  int slices = 64;  ///< around the y axis, >= 3
  int stacks = 32;  ///< pole to pole, >= 2
  /// Ray-cast the exact sphere per fragment (true depth written) instead of drawing the
  /// tessellation; always shaded per fragment. slices/stacks then only matter to the
  /// reference renderer's and gouraud/flat's fallbacks.
  bool exact = false;
};

/// Axis-aligned cube centred at the origin; `size` is the edge length.
struct CubeMesh {
  double size = 1.0;
};

/// Square in the xz plane centred at the origin, normal +y, split into
/// subdivisions x subdivisions quads.
struct PlaneMesh {
  double size = 2.0;
  int subdivisions = 1;
};

/// Torus around the z axis (it lies in the xy plane, facing the default camera).
struct TorusMesh {
  double major_radius = 1.0;   ///< centre of the tube to the centre of the torus
  double minor_radius = 0.25;  ///< radius of the tube
  int slices = 48;             ///< around the z axis, >= 3
  int stacks = 24;             ///< around the tube, >= 3
};

/// How the vertices (or indices) of an inline mesh form primitives (glTF's modes 0 to 4;
/// strips and fans of triangles are expanded to triangles by whoever reads them).
enum class Topology { triangles, points, lines, line_loop, line_strip };

/// A mesh given as arrays; indices optional (then the vertices in order form the
/// primitives of its topology: every 3 a triangle, every 2 a line, each one a point).
struct InlineMesh {
  std::vector<double> positions;  ///< x, y, z per vertex
  std::vector<double> normals;    ///< empty, or x, y, z per vertex
  std::vector<std::uint32_t> indices;
  Topology topology = Topology::triangles;
  /// Empty, or r, g, b, a per vertex in [0, 1]: modulates the material's diffuse and
  /// ambient colours (glTF COLOR_0).
  std::vector<double> colors{};
  /// Empty, or u, v per vertex (glTF TEXCOORD_0).
  std::vector<double> texcoords{};
};

using MeshSource = std::variant<SphereMesh, CubeMesh, PlaneMesh, TorusMesh, InlineMesh>;

struct Object {
  std::string name;
  MeshSource mesh = SphereMesh{};
  std::string material = "default";         ///< key into Scene::materials
  glm::dmat4 model{1.0};                    ///< object to world, composed in double
  std::optional<PolygonMode> polygon_mode;  ///< overrides Scene::polygon_mode
  std::optional<Shading> shading;           ///< overrides Scene::shading
  std::optional<CustomShaders> shaders;     ///< overrides Scene::shaders
};

struct Scene {
  int width = 512;
  int height = 512;
  glm::dvec4 background{0.0, 0.0, 0.0, 1.0};
  Camera camera;
  Shading shading = Shading::phong;
  Reflection reflection = Reflection::blinn_phong;
  PolygonMode polygon_mode = PolygonMode::fill;
  double line_width = 1.0;
  double point_size = 1.0;
  int msaa = 1;
  glm::dvec3 global_ambient{0.0, 0.0, 0.0};
  std::vector<Light> lights;
  std::map<std::string, Material> materials;
  std::vector<Object> objects;
  /// Caller-supplied GLSL in place of the built-in model (api/SHADERS.md); shading and
  /// reflection then do not apply to the objects it draws.
  std::optional<CustomShaders> shaders;
  /// Textures by name: read by materials (Material::diffuse_texture) and bound to the
  /// sampler uniform of the same name in custom programs.
  std::map<std::string, Texture> textures;
  /// A linear scale of the shaded colour before it is quantised (1: none).
  double exposure = 1.0;

  /// The material an object names; "default" resolves to Material{} unless the scene
  /// defines it. nullptr when the name is unknown.
  const Material* material(const std::string& name) const;
};

/// The built-in default scene (what an empty request `{}` renders): the example of api/REQUEST.md,
/// a red 64 x 32 sphere lit by one white point light at (2, 2, 2), seen from (0, 0, 3).
Scene default_scene();

/// translate * rotate(axis, deg) * scale, in double.
glm::dmat4 compose_transform(const glm::dvec3& translate, const glm::dvec3& axis, double deg,
                             const glm::dvec3& scale);

/// The texture-coordinate map of KHR_texture_transform, (u', v', 1) = T R S (u, v, 1): the
/// scale (su, sv) first, then the rotation by `rotation` radians, then the offset. R maps
/// (u, v) to (cos r u + sin r v, -sin r u + cos r v): counter-clockwise as seen on the image
/// (v points down), as the extension's text, its example (offset [0, 1], rotation pi/2,
/// scale [0.5, 0.5] samples the lower left quadrant), its sample model and its
/// implementations have it; the GLSL listing of the extension has the transpose
/// (KhronosGroup/glTF#1563).
glm::dmat3 texture_transform(const glm::dvec2& offset, double rotation, const glm::dvec2& scale);

/// World to eye (camera at the origin looking down -z). Fails when eye == target or up is
/// parallel to the view direction.
Result<glm::dmat4> view_matrix(const Camera& camera);

/// Eye to clip space, OpenGL conventions (depth -1..1).
glm::dmat4 projection_matrix(const Camera& camera, double aspect);

/// The camera that frames everything the scene draws (what Camera::fit asks for, applied by
/// both renderers when they prepare a frame): the view direction (target - eye), up, the
/// projection and fov_y_deg are kept; target moves to the centre of the world bounding box
/// of all objects, and the eye back along the view direction until every object lies
/// inside the view with a margin (its extent at most 1/1.1 of the half-width and
/// half-height: exact for the shapes drawn, each primitive's surface and every vertex of an
/// inline mesh, under its model matrix). Perspective: near is half the depth of the nearest
/// point, far 1.5 times the depth of the farthest. Orthographic: ortho_height is set, the
/// eye stands one bounding-box radius r before the nearest point, near = r / 2 and far lies
/// r / 2 past the farthest point. Custom vertex shaders are not taken into account. With
/// nothing drawn, the camera is returned as it is. The result has fit = false. Fails when
/// the camera has no valid view (view_matrix) or the bounds are not finite.
Result<Camera> fit_camera(const Scene& scene);

/// Checks the invariants the renderers rely on (sizes, finite numbers, references between
/// objects, materials and lights). Errors carry a JSON-pointer-like path into the scene.
Status validate(const Scene& scene);

}  // namespace shadepipe
