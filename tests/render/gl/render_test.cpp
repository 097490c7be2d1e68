// GL tier: the built-in renderer on each backend against float64 hand computation, backends
// against each other, determinism, caches, alpha, MSAA, and every backend failure mode.
#include <gtest/gtest.h>

#include <shadepipe/mesh.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "gl_fixture.hpp"

namespace shadepipe {
namespace {

using testing::difference;

const Backend kBackends[] = {Backend::egl_device, Backend::egl_surfaceless, Backend::osmesa};

std::string backend_name(const ::testing::TestParamInfo<Backend>& info) {
  std::string s(to_string(info.param));
  for (char& c : s)
    if (c == '-') c = '_';
  return s;
}

class BackendTest : public ::testing::TestWithParam<Backend> {};

struct Hit {
  glm::dvec3 position;
  glm::dvec3 normal;
};

// Ray from the eye (origin) along `dir` against the eye-space triangles of the tessellated
// sphere; the normal is interpolated barycentrically, which is what perspective-correct
// interpolation of a per-vertex attribute gives at that point of the triangle.
std::optional<Hit> trace_mesh(const MeshData& mesh, const glm::dvec3& offset,
                              const glm::dvec3& dir) {
  std::optional<Hit> best;
  double best_t = 1e300;
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    const glm::dvec3 a = mesh.positions[mesh.indices[t]] + offset;
    const glm::dvec3 b = mesh.positions[mesh.indices[t + 1]] + offset;
    const glm::dvec3 c = mesh.positions[mesh.indices[t + 2]] + offset;
    const glm::dvec3 e1 = b - a, e2 = c - a;
    const glm::dvec3 pv = glm::cross(dir, e2);
    const double det = glm::dot(e1, pv);
    if (std::abs(det) < 1e-15) continue;
    const glm::dvec3 tv = -a;
    const double u = glm::dot(tv, pv) / det;
    const glm::dvec3 qv = glm::cross(tv, e1);
    const double v = glm::dot(dir, qv) / det;
    const double dist = glm::dot(e2, qv) / det;
    if (u < 0 || v < 0 || u + v > 1 || dist <= 0 || dist >= best_t) continue;
    best_t = dist;
    const glm::dvec3 n = (1 - u - v) * mesh.normals[mesh.indices[t]] +
                         u * mesh.normals[mesh.indices[t + 1]] +
                         v * mesh.normals[mesh.indices[t + 2]];
    best = Hit{dist * dir, n};
  }
  return best;
}

// docs/MODEL.md#the-reflection-model for one point light and Blinn-Phong, written out by hand.
std::array<int, 3> hand_shade(const Hit& hit, const Light& light, const Material& m,
                              const glm::dvec3& light_eye) {
  const glm::dvec3 N = glm::normalize(hit.normal);
  const glm::dvec3 V = glm::normalize(-hit.position);
  const glm::dvec3 L = glm::normalize(light_eye - hit.position);
  const glm::dvec3 H = glm::normalize(L + V);
  const double nl = glm::dot(N, L);
  std::array<int, 3> out{};
  for (int c = 0; c < 3; ++c) {
    double I =
        m.ambient[c] * light.ambient[c] + m.diffuse[c] * light.diffuse[c] * std::max(nl, 0.0);
    if (nl > 0)
      I += m.specular[c] * light.specular[c] * std::pow(std::max(glm::dot(N, H), 0.0), m.shininess);
    out[c] = static_cast<int>(std::lround(255.0 * std::clamp(I, 0.0, 1.0)));
  }
  return out;
}

TEST_P(BackendTest, SpherePixelsMatchHandComputationWithinOneLevel) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  const Scene scene = default_scene();  // 512x512, 64x32 sphere, eye (0,0,3), fov 45
  ASSERT_EQ(scene.width, 512);
  Renderer renderer(*ctx);
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  const Image& img = out->image;

  auto mesh = build_mesh(scene.objects[0].mesh);
  ASSERT_TRUE(mesh);
  const glm::dvec3 offset(0, 0, -3);  // the view matrix is a translation here
  const glm::dvec3 light_eye = glm::dvec3(2, 2, 2) + offset;
  const double tan_half = std::tan(glm::radians(scene.camera.fov_y_deg) / 2);
  const int points[][2] = {{256, 256}, {350, 160}, {330, 150}, {150, 350}, {400, 300},
                           {256, 100}, {100, 256}, {300, 420}, {420, 200}, {200, 200}};
  for (const auto& pt : points) {
    const double nx = (pt[0] + 0.5) / scene.width * 2 - 1;
    const double ny = 1 - (pt[1] + 0.5) / scene.height * 2;
    const glm::dvec3 dir = glm::normalize(glm::dvec3(nx * tan_half, ny * tan_half, -1));
    auto hit = trace_mesh(mesh.value(), offset, dir);
    ASSERT_TRUE(hit) << "pixel " << pt[0] << "," << pt[1] << " should be on the sphere";
    const auto expected = hand_shade(*hit, scene.lights[0], *scene.material("default"), light_eye);
    const std::uint8_t* px = img.pixel(pt[0], pt[1]);
    for (int c = 0; c < 3; ++c)
      EXPECT_LE(std::abs(px[c] - expected[c]), 1)
          << "pixel " << pt[0] << "," << pt[1] << " channel " << c << ": got " << int(px[c])
          << ", hand computation " << expected[c];
    EXPECT_EQ(px[3], 255);
  }
  for (const auto& corner :
       {std::array{0, 0}, std::array{511, 0}, std::array{0, 511}, std::array{511, 511}}) {
    const std::uint8_t* px = img.pixel(corner[0], corner[1]);
    EXPECT_EQ(px[0], 0);
    EXPECT_EQ(px[1], 0);
    EXPECT_EQ(px[2], 0);
    EXPECT_EQ(px[3], 255);
  }
}

TEST_P(BackendTest, SameRequestTwiceGivesIdenticalPngBytesAndHitsTheCaches) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.msaa = 4;
  auto first = renderer.render(scene);
  ASSERT_TRUE(first) << first.error().message;
  EXPECT_EQ(first->stats.shader_misses, 1);
  EXPECT_EQ(first->stats.mesh_misses, 1);
  auto second = renderer.render(scene);
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_EQ(second->stats.shader_misses, 0);
  EXPECT_EQ(second->stats.shader_hits, 1);
  EXPECT_EQ(second->stats.mesh_misses, 0);
  EXPECT_EQ(second->stats.mesh_hits, 1);
  EXPECT_EQ(second->stats.compile_ms, 0.0);
  EXPECT_EQ(second->stats.upload_ms, 0.0);
  auto a = encode_png(first->image), b = encode_png(second->image);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a.value(), b.value());
}

TEST_P(BackendTest, HalfTransparentObjectKeepsItsAlphaThroughPng) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.width = scene.height = 64;
  scene.background = {0, 0, 0, 0};
  Material glass;
  glass.diffuse = {0.8, 0.3, 0.3, 0.4};
  glass.specular = {0, 0, 0};
  glass.ambient = {0, 0, 0};
  glass.emission = {1.0, 0.5, 0.25};  // constant colour: 0.4 * emission after blending
  scene.materials["glass"] = glass;
  scene.objects[0].material = "glass";
  scene.lights.clear();
  auto out = renderer.render(scene);
  ASSERT_TRUE(out) << out.error().message;
  // Over a transparent background, src-alpha blending of the back faces and then the
  // front faces gives alpha 0.4 + 0.4 * 0.6 = 0.64 and RGB 0.4 * E + 0.6 * 0.4 * E.
  const std::uint8_t* centre = out->image.pixel(32, 32);
  EXPECT_NEAR(centre[3], std::lround(0.64 * 255), 1);
  EXPECT_NEAR(centre[0], std::lround(0.64 * 255), 1);
  EXPECT_NEAR(centre[1], std::lround(0.32 * 255), 1);
  EXPECT_EQ(out->image.pixel(0, 0)[3], 0);
  auto png = encode_png(out->image);
  ASSERT_TRUE(png);
  auto back = decode_png(png.value());
  ASSERT_TRUE(back);
  EXPECT_EQ(back->rgba, out->image.rgba);
}

TEST_P(BackendTest, MsaaOnlyChangesSilhouettePixels) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.width = scene.height = 128;
  auto plain = renderer.render(scene);
  scene.msaa = 4;
  auto msaa = renderer.render(scene);
  ASSERT_TRUE(plain && msaa);
  std::size_t changed = 0;
  // Pixels changed by more than 2 levels must lie on the silhouette. The sphere's radius in pixels:
  // r / (d tan(fov/2)) * half height, with the sphere's angular radius asin(1/3) (eye at distance
  // 3).
  const double radius_px = std::tan(std::asin(1.0 / 3)) / std::tan(glm::radians(22.5)) * 64;
  for (int y = 0; y < 128; ++y) {
    for (int x = 0; x < 128; ++x) {
      int d = 0;
      for (int c = 0; c < 4; ++c)
        d = std::max(d, std::abs(plain->image.pixel(x, y)[c] - msaa->image.pixel(x, y)[c]));
      if (d == 0) continue;
      ++changed;
      // Inside the sphere, samples straddling two triangles of the mesh shift by a level.
      if (d <= 2) continue;
      const double r = std::hypot(x + 0.5 - 64, y + 0.5 - 64);
      EXPECT_NEAR(r, radius_px, 2.0) << "pixel " << x << "," << y << " changed by " << d;
    }
  }
  EXPECT_GT(changed, 100u);
}

TEST_P(BackendTest, GouraudShowsTessellationWherePhongIsSmooth) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.width = scene.height = 128;
  scene.objects[0].mesh = SphereMesh{1.0, 12, 6};
  auto phong = renderer.render(scene);
  scene.shading = Shading::gouraud;
  auto gouraud = renderer.render(scene);
  scene.shading = Shading::flat;
  auto flat = renderer.render(scene);
  ASSERT_TRUE(phong && gouraud && flat);
  // The highlight falls inside a triangle: Phong resolves it, Gouraud interpolates it away.
  EXPECT_GT(difference(phong->image, gouraud->image, 8).over, 50u);
  EXPECT_GT(difference(gouraud->image, flat->image, 8).over, 50u);
}

TEST_P(BackendTest, MsaaAboveTheContextsSamplesIsALimitError) {
  SHADEPIPE_CONTEXT_OR_SKIP(ctx, GetParam());
  Renderer renderer(*ctx);
  Scene scene = default_scene();
  scene.width = scene.height = 16;
  scene.msaa = 16;
  auto out = renderer.render(scene);
  if (ctx->max_samples() >= 16) {
    EXPECT_TRUE(out);
  } else {
    ASSERT_FALSE(out);
    EXPECT_EQ(out.error().code, ErrorCode::limit_exceeded);
    EXPECT_EQ(out.error().path, "/msaa");
  }
}

INSTANTIATE_TEST_SUITE_P(Backends, BackendTest, ::testing::ValuesIn(kBackends), backend_name);

TEST(Backends, AllBackendsAgreeWithinOneLevel) {
  std::optional<Image> first;
  std::string first_name;
  int compared = 0;
  for (Backend b : kBackends) {
    auto ctx = testing::make_context(b);
    if (!ctx) continue;
    Renderer renderer(*ctx);
    Scene scene = default_scene();
    scene.msaa = 4;
    auto out = renderer.render(scene);
    ASSERT_TRUE(out) << to_string(b) << ": " << out.error().message;
    if (!first) {
      first = out->image;
      first_name = std::string(to_string(b));
      continue;
    }
    ++compared;
    EXPECT_LE(difference(*first, out->image, 1).max, 1)
        << to_string(b) << " differs from " << first_name;
  }
  if (compared == 0) GTEST_SKIP() << "fewer than two backends available";
}

TEST(BackendFailures, DeviceIndexOutOfRangeNamesTheDevices) {
  ContextOptions o;
  o.backend = Backend::egl_device;
  o.device = 99;
  auto ctx = Context::create(o);
  ASSERT_FALSE(ctx);
  EXPECT_EQ(ctx.error().code, ErrorCode::backend_unavailable);
  EXPECT_NE(ctx.error().message.find("egl-device"), std::string::npos) << ctx.error().message;
  EXPECT_TRUE(ctx.error().message.find("device 99 does not exist") != std::string::npos ||
              ctx.error().message.find("EGL") != std::string::npos)
      << ctx.error().message;
}

TEST(BackendFailures, OsmesaMissingFromTheBuildIsATypedError) {
  if (osmesa_compiled()) GTEST_SKIP() << "this build has the OSMesa backend";
  ContextOptions o;
  o.backend = Backend::osmesa;
  auto ctx = Context::create(o);
  ASSERT_FALSE(ctx);
  EXPECT_EQ(ctx.error().code, ErrorCode::backend_unavailable);
  EXPECT_NE(ctx.error().message.find("osmesa"), std::string::npos);
}

TEST(BackendFailures, UnknownBackendNameListsTheChoices) {
  auto b = parse_backend("vulkan");
  ASSERT_FALSE(b);
  EXPECT_EQ(b.error().code, ErrorCode::invalid_request);
  EXPECT_NE(b.error().message.find("egl-surfaceless"), std::string::npos);
}

// Runs the real executable with no EGL vendor library (glvnd finds none), which is how EGL
// fails on a machine without Mesa's or a GPU's EGL: named backends fail with exit code 3 and
// a message naming the backend; auto falls through to OSMesa when it is compiled in.
struct ProcessResult {
  int status = -1;
  std::string output;
};
ProcessResult run(const std::string& command) {
  ProcessResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

const std::string kNoEgl = "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent/egl_vendor.json ";
const std::string kBin = SHADEPIPE_BIN;

TEST(BackendFailures, EglWithoutAVendorFailsWithExitCode3) {
  for (const char* b : {"egl-device", "egl-surfaceless"}) {
    ProcessResult r = run(kNoEgl + kBin + " render --quiet -o /dev/null --backend " + b);
    EXPECT_EQ(r.status, 3) << r.output;
    EXPECT_NE(r.output.find(std::string("backend_unavailable: ") + b), std::string::npos)
        << r.output;
  }
}

TEST(BackendFailures, AutoFallsBackToOsmesaWhenEglFails) {
  if (!osmesa_compiled()) GTEST_SKIP() << "this build has no OSMesa backend";
  ProcessResult r = run(kNoEgl + kBin + " render -o /dev/null");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("with backend osmesa"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace shadepipe
