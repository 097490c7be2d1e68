// The float64 reference renderer against geometry worked out in the test: eye rays through
// pixel centres, their exact hits on the default sphere, the lighting at those points; and
// its modelling choices (rasterised modes, supersampling, blending, extremes, errors).
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <numbers>
#include <optional>

#include <shadepipe/mesh.hpp>
#include <shadepipe/reference.hpp>

#include "reference/lighting.hpp"
#include "scene/frame.hpp"

namespace shadepipe {
namespace {

constexpr double kTol = 1e-9;

FloatImage render(const Scene& scene, const ReferenceOptions& options = {}) {
  Result<FloatImage> r = render_reference(scene, options);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : FloatImage{};
}

glm::dvec4 pixel(const FloatImage& image, int x, int y) {
  const double* p = image.pixel(x, y);
  return {p[0], p[1], p[2], p[3]};
}

void expect_pixel(const FloatImage& image, int x, int y, const glm::dvec4& expected,
                  double tol = kTol) {
  const glm::dvec4 p = pixel(image, x, y);
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(p[k], expected[k], tol) << "pixel (" << x << ", " << y << ") channel " << k;
}

/// The eye-space direction through window point (xw, yw) (y up) of a perspective camera
/// with the eye at the origin, from the field of view alone.
glm::dvec3 eye_ray(const Scene& scene, double xw, double yw) {
  const double t = std::tan(scene.camera.fov_y_deg * std::numbers::pi / 360.0);
  const double aspect = static_cast<double>(scene.width) / scene.height;
  const double nx = 2.0 * xw / scene.width - 1.0, ny = 2.0 * yw / scene.height - 1.0;
  return glm::normalize(glm::dvec3(nx * t * aspect, ny * t, -1.0));
}

/// The centre of pixel (x, y), y counted from the top, in window coordinates (y up).
glm::dvec3 pixel_ray(const Scene& scene, int x, int y) {
  return eye_ray(scene, x + 0.5, scene.height - (y + 0.5));
}

/// Ray parameters of the two hits of a unit-direction ray from the origin with a sphere.
std::optional<std::pair<double, double>> hit_sphere(const glm::dvec3& d, const glm::dvec3& c,
                                                    double r) {
  const double b = glm::dot(d, c);
  const double disc = b * b - (glm::dot(c, c) - r * r);
  if (disc < 0.0) return std::nullopt;
  return std::make_pair(b - std::sqrt(disc), b + std::sqrt(disc));
}

const glm::dvec3 kCentre(0.0, 0.0, -3.0);  // the default sphere, in eye space

bool all_finite_in_range(const FloatImage& image) {
  for (const double v : image.rgba)
    if (!(v >= 0.0 && v <= 1.0)) return false;
  return true;
}

TEST(Reference, DefaultSceneCornersShowTheBackground) {
  const FloatImage image = render(default_scene());
  ASSERT_EQ(image.width, 512);
  ASSERT_EQ(image.height, 512);
  for (const auto& [x, y] : {std::pair{0, 0}, {511, 0}, {0, 511}, {511, 511}})
    expect_pixel(image, x, y, {0.0, 0.0, 0.0, 1.0}, 0.0);
}

TEST(Reference, DefaultSceneCentrePixelByHand) {
  const Scene scene = default_scene();
  const FloatImage image = render(scene);
  // The ray through the centre of pixel (256, 256), its first hit on the unit sphere at
  // (0, 0, -3), and Blinn-Phong there with the light (2, 2, 2) seen from (0, 0, 3): in eye
  // space the light is at (2, 2, -1).
  const glm::dvec3 d = pixel_ray(scene, 256, 256);
  const auto t = hit_sphere(d, kCentre, 1.0);
  ASSERT_TRUE(t.has_value());
  const glm::dvec3 p = t->first * d;
  const glm::dvec3 n = p - kCentre;  // unit: the radius is 1
  const glm::dvec3 l = glm::normalize(glm::dvec3(2.0, 2.0, -1.0) - p);
  const glm::dvec3 v = -d;
  const glm::dvec3 h = glm::normalize(l + v);
  const glm::dvec3 kd(0.8, 0.3, 0.3);
  const glm::dvec3 i = glm::dvec3(0.2 * 0.2) + kd * std::max(glm::dot(n, l), 0.0) +
                       glm::dvec3(std::pow(std::max(glm::dot(n, h), 0.0), 32.0));
  const glm::dvec3 c = glm::clamp(i, 0.0, 1.0);
  expect_pixel(image, 256, 256, {c, 1.0});
  EXPECT_LT(c.x, 1.0);  // a point where nothing saturates, so the check means something
}

TEST(Reference, DefaultSceneMatchesLightingAtAnalyticHits) {
  const Scene scene = default_scene();
  const FloatImage image = render(scene);
  Result<detail::Frame> frame = detail::prepare_frame(scene);
  ASSERT_TRUE(frame.ok());
  const Material& m = *scene.material("default");
  int checked = 0;
  for (const auto& [x, y] :
       {std::pair{200, 300}, {300, 180}, {256, 100}, {120, 256}, {400, 400}, {340, 260}}) {
    const glm::dvec3 d = pixel_ray(scene, x, y);
    const auto t = hit_sphere(d, kCentre, 1.0);
    ASSERT_TRUE(t.has_value()) << x << ", " << y;
    const glm::dvec3 p = t->first * d;
    const glm::dvec4 expected = detail::shade_point(p, p - kCentre, m, frame->lights,
                                                    scene.global_ambient, scene.reflection);
    expect_pixel(image, x, y, expected);
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

TEST(Reference, GouraudOnACoarseSphereDiffersFromPhong) {
  Scene scene = default_scene();
  scene.width = scene.height = 128;
  scene.objects[0].mesh = SphereMesh{1.0, 8, 4};
  const FloatImage phong = render(scene);
  scene.shading = Shading::gouraud;
  const FloatImage gouraud = render(scene);
  scene.shading = Shading::flat;
  const FloatImage flat = render(scene);
  double gouraud_diff = 0.0, flat_diff = 0.0;
  for (std::size_t i = 0; i < phong.rgba.size(); ++i) {
    gouraud_diff = std::max(gouraud_diff, std::abs(phong.rgba[i] - gouraud.rgba[i]));
    flat_diff = std::max(flat_diff, std::abs(phong.rgba[i] - flat.rgba[i]));
  }
  EXPECT_GT(gouraud_diff, 0.1);
  EXPECT_GT(flat_diff, 0.1);
  EXPECT_TRUE(all_finite_in_range(gouraud));
  EXPECT_TRUE(all_finite_in_range(flat));
}

TEST(Reference, FlatShadingUsesTheFaceAtItsCentroid) {
  Scene scene = default_scene();
  scene.shading = Shading::flat;
  scene.objects[0].mesh = CubeMesh{1.0};
  const FloatImage image = render(scene);
  // The +z face's first triangle is (-h,-h,h), (h,-h,h), (h,h,h): the half below y = x.
  // Take the pixel whose centre is near (0.25, -0.25, 0.5).
  const glm::dvec3 q(0.25, -0.25, 0.5 - 3.0);  // eye space
  const double t = std::tan(std::numbers::pi / 8.0);
  const int px = static_cast<int>(std::floor((q.x / -q.z / t + 1.0) / 2.0 * 512.0));
  const int py = 511 - static_cast<int>(std::floor((q.y / -q.z / t + 1.0) / 2.0 * 512.0));
  Result<detail::Frame> frame = detail::prepare_frame(scene);
  ASSERT_TRUE(frame.ok());
  const glm::dvec3 centroid(1.0 / 6.0, -1.0 / 6.0, 0.5 - 3.0);
  const glm::dvec4 expected = detail::lighting_colour(
      detail::lighting_intensity(centroid, {0.0, 0.0, 1.0}, *scene.material("default"),
                                 frame->lights, scene.global_ambient, scene.reflection),
      *scene.material("default"));
  expect_pixel(image, px, py, expected);
}

TEST(Reference, FlatFaceNormalFollowsTheVertexNormals) {
  // The same triangle wound both ways, vertex normals towards the camera: the clockwise one's
  // cross product points away and is flipped, so both are lit alike.
  Scene scene = default_scene();
  scene.width = scene.height = 64;
  scene.shading = Shading::flat;
  InlineMesh ccw{{-1, -1, 0, 1, -1, 0, 0, 1, 0}, {0, 0, 1, 0, 0, 1, 0, 0, 1}, {}};
  InlineMesh cw = ccw;
  cw.indices = {0, 2, 1};
  scene.objects[0].mesh = ccw;
  const FloatImage a = render(scene);
  scene.objects[0].mesh = cw;
  const FloatImage b = render(scene);
  const glm::dvec4 centre = pixel(a, 32, 32);
  EXPECT_GT(centre.x, 0.3);
  expect_pixel(b, 32, 32, centre, 0.0);

  // Turned away from the viewer, then the whole scene shrunk by 1e-12: the face normal (the
  // edges' cross product is ~1e-24) is still the triangle's direction, not a degenerate
  // normal facing the viewer, so the picture is the same.
  scene.objects[0].model = compose_transform({0, 0, 0}, {0, 1, 0}, 50.0, {1, 1, 1});
  const glm::dvec4 turned = pixel(render(scene), 32, 32);
  EXPECT_GT(std::abs(turned.x - centre.x), 0.05);
  const double s = 1e-12;
  scene.objects[0].model = compose_transform({0, 0, 0}, {0, 1, 0}, 50.0, {s, s, s});
  scene.camera.eye *= s;
  scene.camera.near *= s;
  scene.camera.far *= s;
  scene.lights[0].position = glm::dvec4(glm::dvec3(scene.lights[0].position) * s, 1.0);
  expect_pixel(render(scene), 32, 32, turned);
}

/// Renders a plane primitive (ray-cast) and the same square as an inline mesh (rasterised)
/// and checks they agree wherever both hit; returns the number of such pixels.
int compare_plane_renders(Scene scene, const PlaneMesh& primitive) {
  scene.objects[0].mesh = primitive;
  const FloatImage exact = render(scene);

  const MeshData mesh = build_mesh(primitive).value();
  InlineMesh inline_mesh;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      inline_mesh.positions.push_back(mesh.positions[i][k]);
      inline_mesh.normals.push_back(mesh.normals[i][k]);
    }
  inline_mesh.indices = mesh.indices;
  scene.objects[0].mesh = inline_mesh;
  const FloatImage raster = render(scene);

  int both = 0, differ = 0;
  for (int y = 0; y < scene.height; ++y) {
    for (int x = 0; x < scene.width; ++x) {
      const glm::dvec4 e = pixel(exact, x, y), r = pixel(raster, x, y);
      const bool hit_e = e != scene.background, hit_r = r != scene.background;
      if (hit_e != hit_r) {
        ++differ;
      } else if (hit_e) {
        ++both;
        expect_pixel(raster, x, y, e);
      }
    }
  }
  EXPECT_EQ(differ, 0);
  return both;
}

TEST(Reference, RasterisedPlaneMatchesRayCastPlane) {
  // A large ground plane reaching behind the eye: rasterised it needs near-plane clipping
  // and perspective-correct interpolation; ray-cast it is exact. A plane is its own
  // tessellation, so the two must agree wherever both hit.
  Scene scene = default_scene();
  scene.width = scene.height = 96;
  scene.lights[0].position = glm::dvec4(0.5, 1.0, 0.0, 1.0);
  scene.lights[0].attenuation = glm::dvec3(1.0, 0.2, 0.05);
  scene.objects[0].model = glm::translate(glm::dmat4(1.0), glm::dvec3(0.0, -1.0, 0.0));
  EXPECT_GT(compare_plane_renders(scene, PlaneMesh{100.0, 1}), 96 * 96 / 3);

  // The bottom row is covered: those pixels come from triangles cut by the near plane.
  scene.objects[0].mesh = InlineMesh{{-50, 0, -50, -50, 0, 50, 50, 0, 50}, {}, {}};
  EXPECT_NE(pixel(render(scene), 48, 95), scene.background);
}

TEST(Reference, OrthographicCamera) {
  Scene scene = default_scene();
  scene.width = scene.height = 65;
  scene.camera.projection = Projection::orthographic;
  scene.camera.ortho_height = 3.0;
  // The centre ray runs along the axis and meets the sphere at (0, 0, 1), eye z = -2.
  Result<detail::Frame> frame = detail::prepare_frame(scene);
  ASSERT_TRUE(frame.ok());
  const FloatImage image = render(scene);
  expect_pixel(image, 32, 32,
               detail::shade_point({0.0, 0.0, -2.0}, {0.0, 0.0, 1.0}, *scene.material("default"),
                                   frame->lights, scene.global_ambient, scene.reflection));
  expect_pixel(image, 0, 0, scene.background, 0.0);

  // A tilted square, rasterised and ray-cast, through the orthographic projection.
  scene.objects[0].model = compose_transform({0, 0, 0}, {1, 0.3, 0}, 60.0, {1, 1, 1});
  EXPECT_GT(compare_plane_renders(scene, PlaneMesh{2.0, 3}), 100);
}

TEST(Reference, EyeInsideARasterisedSphere) {
  Scene scene = default_scene();
  scene.width = scene.height = 48;
  scene.shading = Shading::gouraud;
  scene.background = glm::dvec4(1.0, 0.0, 1.0, 1.0);
  scene.objects[0].mesh = SphereMesh{10.0, 32, 16};
  const FloatImage image = render(scene);
  for (int y = 0; y < scene.height; ++y)
    for (int x = 0; x < scene.width; ++x)
      ASSERT_NE(pixel(image, x, y), scene.background) << x << ", " << y;
}

TEST(Reference, SupersampleTwoAveragesTheSamples) {
  // Samples of supersample 2 at W x H sit exactly on the pixel centres of W2 x H2 at
  // supersample 1, so each pixel must be the mean of a 2 x 2 block.
  Scene scene = default_scene();
  scene.width = scene.height = 64;
  const FloatImage coarse = render(scene, {2});
  scene.width = scene.height = 128;
  const FloatImage fine = render(scene, {1});
  const glm::dvec4 background(0.0, 0.0, 0.0, 1.0);
  int edges = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      glm::dvec4 sum(0.0);
      int covered = 0;
      for (int s = 0; s < 4; ++s) {
        const glm::dvec4 v = pixel(fine, 2 * x + s % 2, 2 * y + s / 2);
        sum += v;
        covered += v != background;
      }
      expect_pixel(coarse, x, y, sum / 4.0, 1e-12);
      edges += covered > 0 && covered < 4;
    }
  }
  EXPECT_GT(edges, 20);  // the silhouette blends sphere and background
}

TEST(Reference, SupersampleDerivesFromMsaa) {
  Scene scene = default_scene();
  scene.width = scene.height = 32;
  scene.msaa = 4;
  const FloatImage derived = render(scene);
  scene.msaa = 1;
  const FloatImage explicit_two = render(scene, {2});
  EXPECT_EQ(derived.rgba, explicit_two.rgba);
}

TEST(Reference, BlendedSphereOverBackground) {
  Scene scene = default_scene();
  scene.background = glm::dvec4(0.0, 0.0, 1.0, 0.0);
  Material glass;
  glass.diffuse.w = 0.5;
  scene.materials["glass"] = glass;
  scene.objects[0].material = "glass";
  const FloatImage image = render(scene);
  expect_pixel(image, 0, 0, scene.background, 0.0);

  // Centre: the far (back-facing) surface blends first, then the near one.
  Result<detail::Frame> frame = detail::prepare_frame(scene);
  ASSERT_TRUE(frame.ok());
  const glm::dvec3 d = pixel_ray(scene, 256, 256);
  const auto t = hit_sphere(d, kCentre, 1.0);
  ASSERT_TRUE(t.has_value());
  const auto shade = [&](double s) {
    const glm::dvec3 p = s * d;
    return detail::shade_point(p, p - kCentre, glass, frame->lights, scene.global_ambient,
                               scene.reflection);
  };
  const glm::dvec4 back = shade(t->second), front = shade(t->first);
  glm::dvec3 rgb = glm::dvec3(back) * 0.5 + glm::dvec3(scene.background) * 0.5;
  rgb = glm::dvec3(front) * 0.5 + rgb * 0.5;
  expect_pixel(image, 256, 256, {rgb, 0.75});  // alpha: 0.5 + 0.5 * (0.5 + 0 * 0.5)

  // Rasterised (gouraud) the centre also sees two layers.
  scene.shading = Shading::gouraud;
  const FloatImage gouraud = render(scene);
  EXPECT_NEAR(pixel(gouraud, 256, 256).w, 0.75, 1e-12);
  expect_pixel(gouraud, 0, 0, scene.background, 0.0);
}

TEST(Reference, BlendedObjectIsHiddenBehindOpaque) {
  Scene scene = default_scene();
  scene.width = scene.height = 64;
  Material glass;
  glass.diffuse = glm::dvec4(0.0, 1.0, 0.0, 0.5);
  scene.materials["glass"] = glass;
  Object behind = scene.objects[0];
  behind.name = "behind";
  behind.material = "glass";
  behind.model = glm::translate(glm::dmat4(1.0), glm::dvec3(0.0, 0.0, -3.0));
  const FloatImage alone = render(scene);
  scene.objects.push_back(behind);
  const FloatImage both = render(scene);
  expect_pixel(both, 32, 32, pixel(alone, 32, 32), 0.0);
}

TEST(Reference, LightOnTheSurfaceAtAnExactSample) {
  // A plane facing the camera through the origin, the light at the origin, and an odd
  // image size so that the centre pixel's ray passes exactly through it.
  Scene scene = default_scene();
  scene.width = scene.height = 63;
  Material m;
  m.ambient = glm::dvec3(0.0);
  m.diffuse = glm::dvec4(0.3, 0.2, 0.1, 1.0);
  m.specular = glm::dvec3(0.1);
  scene.materials["m"] = m;
  scene.objects[0].material = "m";
  scene.objects[0].mesh = PlaneMesh{2.0, 1};
  scene.objects[0].model = compose_transform({0, 0, 0}, {1, 0, 0}, 90.0, {1, 1, 1});
  scene.lights[0].position = glm::dvec4(0.0, 0.0, 0.0, 1.0);
  scene.lights[0].attenuation = glm::dvec3(1.0, 5.0, 5.0);  // d = 0: att = 1
  // L = N = V: full diffuse, H = N: full specular.
  expect_pixel(render(scene), 31, 31, {0.4, 0.3, 0.2, 1.0});
  scene.shading = Shading::gouraud;  // the plane's vertices are not at the light
  EXPECT_TRUE(all_finite_in_range(render(scene)));
}

TEST(Reference, ExtremesGiveNoNaN) {
  Scene scene = default_scene();
  scene.width = scene.height = 96;
  scene.msaa = 4;
  Material dull;
  dull.shininess = 0.0;
  scene.materials["dull"] = dull;
  // A light exactly on a vertex of the sphere (theta = pi/2, phi = 0 is (0, ~0, 1)).
  scene.lights[0].position = glm::dvec4(0.0, 0.0, 1.0, 1.0);
  Light parallel;
  parallel.position = glm::dvec4(0.0, 0.0, 1.0, 0.0);
  scene.lights.push_back(parallel);
  scene.objects[0].material = "dull";
  scene.objects[0].shading = Shading::gouraud;
  Object zero = scene.objects[0];
  zero.name = "zero";
  zero.model = compose_transform({1, 1, 0}, {0, 1, 0}, 0.0, {0, 0, 0});
  Object disc = scene.objects[0];  // flattened to a disc facing the camera
  disc.name = "disc";
  disc.shading = Shading::phong;
  disc.model = compose_transform({-1, -1, 0.5}, {1, 0, 0}, 90.0, {0.5, 0, 0.5});
  Object ring;
  ring.name = "ring";
  ring.mesh = TorusMesh{};
  ring.material = "dull";
  ring.shading = Shading::flat;
  ring.model = compose_transform({1, -1, 0}, {0, 0, 1}, 0.0, {0.5, 0.5, 0.5});
  Object plane;
  plane.name = "plane";
  plane.mesh = PlaneMesh{};
  plane.material = "dull";
  plane.model = compose_transform({-1, 1, 0}, {1, 0, 0}, 90.0, {0.5, 0.5, 0.5});
  scene.objects.insert(scene.objects.end(), {zero, disc, ring, plane});
  for (const Reflection r : {Reflection::blinn_phong, Reflection::phong}) {
    scene.reflection = r;
    const FloatImage image = render(scene);
    ASSERT_EQ(image.rgba.size(), 96u * 96u * 4u);
    EXPECT_TRUE(all_finite_in_range(image));
  }
}

TEST(Reference, PolygonModesOtherThanFillAreRejected) {
  Scene scene = default_scene();
  scene.polygon_mode = PolygonMode::line;
  Result<FloatImage> r = render_reference(scene);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(r.error().path, "/polygon_mode");
  scene.polygon_mode = PolygonMode::fill;
  scene.objects[0].polygon_mode = PolygonMode::point;
  r = render_reference(scene);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/objects/0/polygon_mode");
}

TEST(Reference, BadInputsAreErrors) {
  Scene scene = default_scene();
  EXPECT_FALSE(render_reference(scene, {-1}).ok());
  EXPECT_FALSE(render_reference(scene, {17}).ok());
  scene.objects[0].mesh = SphereMesh{1.0, 2, 2};
  Result<FloatImage> r = render_reference(scene);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/objects/0/mesh/slices");
}

TEST(Reference, ExposureScalesTheIntensityBeforeTheClamp) {
  Scene scene = default_scene();
  scene.width = scene.height = 33;
  const FloatImage full = render(scene);
  scene.exposure = 0.5;
  const FloatImage half = render(scene);
  // The centre pixel is below 1 in every channel at exposure 1, so it halves exactly.
  const glm::dvec4 c = pixel(full, 16, 16);
  ASSERT_LT(std::max({c.r, c.g, c.b}), 1.0);
  expect_pixel(half, 16, 16, {c.r * 0.5, c.g * 0.5, c.b * 0.5, c.a});
  expect_pixel(half, 0, 0, scene.background, 0.0);  // the background is not scaled
  // The clamp to [0, 1] comes after the scale: a high exposure saturates.
  scene.exposure = 8.0;
  EXPECT_EQ(pixel(render(scene), 16, 16).r, 1.0);
}

TEST(Reference, WhatItDoesNotModelIsAnErrorNamingIt) {
  Scene scene = default_scene();
  InlineMesh lines{{0, 0, 0, 1, 0, 0}, {}, {}};
  lines.topology = Topology::lines;
  scene.objects[0].mesh = lines;
  Result<FloatImage> r = render_reference(scene);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::invalid_request);
  EXPECT_EQ(r.error().path, "/objects/0/mesh");
  EXPECT_EQ(r.error().message,
            "the float64 reference renderer does not model lines; render it with the GL backend");

  InlineMesh coloured{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {}};
  coloured.colors = {1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1};
  scene.objects[0].mesh = coloured;
  r = render_reference(scene);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/objects/0/mesh/colors");

  scene = default_scene();
  Texture t;
  t.image = std::make_shared<const Image>(Image{1, 1, {255, 255, 255, 255}});
  scene.textures["checker"] = t;
  scene.materials["default"].diffuse_texture = "checker";
  r = render_reference(scene);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/materials/default/texture");
  EXPECT_EQ(r.error().message,
            "the float64 reference renderer does not model textures; render it with the GL "
            "backend");
}

}  // namespace
}  // namespace shadepipe
