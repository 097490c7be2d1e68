// load_gltf and AssetRoot: assets the tests write themselves (a cube, a hierarchy, lights,
// cameras, every accessor component type), the mappings onto the lecture model, and one
// regression test per known way that tinygltf 2.7.0 misbehaves on hostile input, each
// answered with a typed error and the glTF path.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>
#include <variant>

#include <shadepipe/gltf.hpp>
#include <shadepipe/mesh.hpp>

#include "gltf/asset_root.hpp"
#include "gltf/gltf_document.hpp"
#include "gltf_builder.hpp"
#include "gltf_loading.hpp"

namespace shadepipe {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::bytes_of;
using testing::GltfBuilder;

Result<GltfScene> load(const std::vector<std::uint8_t>& bytes, const GltfOptions& options = {}) {
  return load_gltf(bytes, options);
}

using testing::load_fail;
using testing::load_ok;

#define EXPECT_GLTF_ERROR(bytes, options, expected_code, expected_path)            \
  do {                                                                             \
    const Error e_ = load_fail(bytes, options);                                    \
    EXPECT_EQ(e_.code, expected_code) << to_string(e_.code) << ": " << e_.message; \
    EXPECT_EQ(e_.path, expected_path) << e_.message;                               \
  } while (false)

/// A temporary directory, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "shadepipe-gltf-XXXXXX").string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  void write(const std::string& relative, const std::vector<std::uint8_t>& bytes) const {
    fs::create_directories((path_ / relative).parent_path());
    std::ofstream out(path_ / relative, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }

 private:
  fs::path path_;
};

/// The cube of gltf_builder.hpp with normals, one node named "Cube", one material "Red".
GltfBuilder cube_builder() {
  GltfBuilder b;
  const auto c = testing::cube_arrays();
  const int pos = b.add_vec3(c.positions);
  const int nrm = b.add_vec3(c.normals);
  const int idx = b.add_u16_indices(c.indices);
  const int mat = b.add_material({{"name", "Red"},
                                  {"pbrMetallicRoughness",
                                   {{"baseColorFactor", {0.8, 0.2, 0.1, 1.0}},
                                    {"metallicFactor", 0.0},
                                    {"roughnessFactor", 0.5}}}});
  const int mesh = b.add_mesh(pos, nrm, idx, mat);
  b.add_node({{"name", "Cube"}, {"mesh", mesh}});
  b.add_scene({0});
  return b;
}

InlineMesh cube_inline() {
  const auto c = testing::cube_arrays();
  InlineMesh m;
  m.positions.assign(c.positions.begin(), c.positions.end());
  m.normals.assign(c.normals.begin(), c.normals.end());
  m.indices.assign(c.indices.begin(), c.indices.end());
  return m;
}

void expect_near(const glm::dmat4& a, const glm::dmat4& b, double tolerance = 1e-12) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(a[c][r], b[c][r], tolerance) << "at [" << c << "][" << r << "]";
}

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tolerance = 1e-12) {
  EXPECT_NEAR(a.x, b.x, tolerance);
  EXPECT_NEAR(a.y, b.y, tolerance);
  EXPECT_NEAR(a.z, b.z, tolerance);
}

// ---- meshes --------------------------------------------------------------------------

TEST(Gltf, GlbCubeBecomesTheSameInlineMesh) {
  const GltfScene s = load_ok(cube_builder().glb());
  ASSERT_EQ(s.objects.size(), 1u);
  const GltfObject& o = s.objects[0];
  EXPECT_EQ(o.name, "Cube/0");
  EXPECT_EQ(o.material, "Red");
  EXPECT_EQ(s.scene, 0);
  expect_near(o.model, glm::dmat4(1.0));
  const InlineMesh expected = cube_inline();
  EXPECT_EQ(o.mesh_data.positions, expected.positions);
  EXPECT_EQ(o.mesh_data.normals, expected.normals);
  EXPECT_EQ(o.mesh_data.indices, expected.indices);
  EXPECT_EQ(content_hash(o.mesh_data), content_hash(expected));
  EXPECT_TRUE(build_mesh(o.mesh_data).ok());
}

TEST(Gltf, GltfTextWithDataUriGivesTheSameMeshAsGlb) {
  const GltfBuilder b = cube_builder();
  const GltfScene a = load_ok(b.glb());
  const GltfScene t = load_ok(bytes_of(b.gltf()));
  ASSERT_EQ(t.objects.size(), 1u);
  EXPECT_EQ(content_hash(a.objects[0].mesh_data), content_hash(t.objects[0].mesh_data));
}

TEST(Gltf, MissingNormalsGiveFlatNormals) {
  GltfBuilder b;
  const auto c = testing::cube_arrays();
  const int pos = b.add_vec3(c.positions);
  const int idx = b.add_u16_indices(c.indices);
  b.add_node({{"mesh", b.add_mesh(pos, -1, idx)}});
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.objects.size(), 1u);
  const InlineMesh& m = s.objects[0].mesh_data;
  EXPECT_TRUE(m.normals.empty());
  EXPECT_TRUE(m.indices.empty());
  ASSERT_EQ(m.positions.size(), 36u * 3);  // one vertex per triangle corner
  auto built = build_mesh(m);
  ASSERT_TRUE(built.ok());
  // Every corner carries its face's normal: the cube's axis normals, exactly.
  for (std::size_t v = 0; v < built->normals.size(); ++v) {
    const glm::dvec3 expected(c.normals[3 * c.indices[v]], c.normals[3 * c.indices[v] + 1],
                              c.normals[3 * c.indices[v] + 2]);
    expect_near(built->normals[v], expected);
  }
}

TEST(Gltf, UnindexedPrimitiveKeepsNoIndices) {
  GltfBuilder b;
  const std::vector<float> tri = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<float> n = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  b.add_node({{"mesh", b.add_mesh(b.add_vec3(tri), b.add_vec3(n))}});
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_TRUE(s.objects[0].mesh_data.indices.empty());
  EXPECT_EQ(s.objects[0].mesh_data.positions, std::vector<double>(tri.begin(), tri.end()));
  EXPECT_EQ(s.objects[0].name, "0/0");  // an unnamed node is named by its index
}

template <class T>
std::vector<double> positions_of(int component_type, const std::vector<T>& values,
                                 bool normalized) {
  GltfBuilder b;
  const int pos = b.add_array(values, component_type, "VEC3", 3, normalized);
  b.add_node({{"mesh", b.add_mesh(pos)}});
  const GltfScene s = load_ok(b.glb());
  if (s.objects.size() != 1) return {};
  return s.objects[0].mesh_data.positions;  // de-indexed, so the same order here
}

TEST(Gltf, EveryComponentTypeReadsAsTheSpecSays) {
  EXPECT_EQ(positions_of<std::int8_t>(5120, {-128, 0, 127, 1, 2, 3, 4, 5, 6}, true),
            (std::vector<double>{-1.0, 0.0, 1.0, 1 / 127.0, 2 / 127.0, 3 / 127.0, 4 / 127.0,
                                 5 / 127.0, 6 / 127.0}));
  EXPECT_EQ(positions_of<std::int8_t>(5120, {-128, 0, 127, 1, 2, 3, 4, 5, 6}, false),
            (std::vector<double>{-128, 0, 127, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(positions_of<std::uint8_t>(5121, {255, 0, 51, 1, 2, 3, 4, 5, 6}, true),
            (std::vector<double>{1.0, 0.0, 0.2, 1 / 255.0, 2 / 255.0, 3 / 255.0, 4 / 255.0,
                                 5 / 255.0, 6 / 255.0}));
  EXPECT_EQ(positions_of<std::int16_t>(5122, {-32768, 32767, 0, 1, 2, 3, 4, 5, 6}, true)[0], -1.0);
  EXPECT_EQ(positions_of<std::int16_t>(5122, {-300, 300, 0, 1, 2, 3, 4, 5, 6}, false)[0], -300.0);
  EXPECT_EQ(positions_of<std::uint16_t>(5123, {65535, 0, 0, 1, 2, 3, 4, 5, 6}, true)[0], 1.0);
  EXPECT_EQ(positions_of<std::uint32_t>(5125, {70000, 0, 0, 1, 2, 3, 4, 5, 6}, false)[0], 70000.0);
  EXPECT_EQ(positions_of<float>(5126, {0.5f, -2.25f, 3, 1, 2, 3, 4, 5, 6}, false)[1], -2.25);
}

TEST(Gltf, EveryIndexComponentTypeReads) {
  const std::vector<float> quad = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  const std::vector<float> n = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  const std::vector<std::uint32_t> expected = {0, 1, 2, 0, 2, 3};
  for (const int type : {5121, 5123, 5125}) {
    GltfBuilder b;
    const int pos = b.add_vec3(quad);
    const int nrm = b.add_vec3(n);
    int idx = -1;
    if (type == 5121)
      idx = b.add_array(std::vector<std::uint8_t>{0, 1, 2, 0, 2, 3}, type, "SCALAR", 1);
    if (type == 5123) idx = b.add_u16_indices({0, 1, 2, 0, 2, 3});
    if (type == 5125) idx = b.add_u32_indices({0, 1, 2, 0, 2, 3});
    b.add_node({{"mesh", b.add_mesh(pos, nrm, idx)}});
    const GltfScene s = load_ok(b.glb());
    ASSERT_EQ(s.objects.size(), 1u) << type;
    EXPECT_EQ(s.objects[0].mesh_data.indices, expected) << type;
  }
}

TEST(Gltf, InterleavedStridedAttributesRead) {
  GltfBuilder b;
  // position xyz, normal xyz per vertex: 24-byte stride.
  const std::vector<float> interleaved = {0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1};
  const int view = b.add_view(interleaved.data(), interleaved.size() * 4, 24);
  const int pos = b.add_accessor(view, 5126, 3, "VEC3", 0);
  const int nrm = b.add_accessor(view, 5126, 3, "VEC3", 12);
  b.add_node({{"mesh", b.add_mesh(pos, nrm)}});
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].mesh_data.positions, (std::vector<double>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
  EXPECT_EQ(s.objects[0].mesh_data.normals, (std::vector<double>{0, 0, 1, 0, 0, 1, 0, 0, 1}));
}

TEST(Gltf, SparseAccessorsSubstituteTheirValues) {
  GltfBuilder b;
  const std::vector<float> base = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const int pos = b.add_vec3(base);
  const std::vector<std::uint16_t> which = {2};
  const std::vector<float> values = {0, 5, 0};
  const int iv = b.add_view(which.data(), 2);
  const int vv = b.add_view(values.data(), 12);
  b.doc["accessors"][pos]["sparse"] = {{"count", 1},
                                       {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                       {"values", {{"bufferView", vv}}}};
  // And one with no bufferView at all: zeros, then the substitution.
  const int zeros = b.add_accessor(-1, 5126, 3, "VEC3");
  b.doc["accessors"][zeros]["sparse"] = b.doc["accessors"][pos]["sparse"];
  b.add_node({{"mesh", b.add_mesh(pos)}});
  b.add_node({{"mesh", b.add_mesh(zeros)}});
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].mesh_data.positions, (std::vector<double>{0, 0, 0, 1, 0, 0, 0, 5, 0}));
  EXPECT_EQ(s.objects[1].mesh_data.positions, (std::vector<double>{0, 0, 0, 0, 0, 0, 0, 5, 0}));
}

TEST(Gltf, StripsAndFansBecomeTriangleLists) {
  const std::vector<float> quad = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const std::vector<float> n = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  GltfBuilder b;
  const int pos = b.add_vec3(quad);
  const int nrm = b.add_vec3(n);
  b.add_node({{"mesh", b.add_mesh(pos, nrm, -1, -1, 5)}});  // TRIANGLE_STRIP
  b.add_node({{"mesh", b.add_mesh(pos, nrm, -1, -1, 6)}});  // TRIANGLE_FAN
  b.add_node({{"mesh", b.add_mesh(pos, nrm, -1, -1, 1)}});  // LINES: kept as lines
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.objects.size(), 3u);
  EXPECT_EQ(s.objects[0].mesh_data.indices, (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2}));
  EXPECT_EQ(s.objects[1].mesh_data.indices, (std::vector<std::uint32_t>{1, 2, 0, 2, 3, 0}));
  EXPECT_EQ(s.objects[2].mesh_data.topology, Topology::lines);
}

// ---- hierarchy and scenes ------------------------------------------------------------

TEST(Gltf, TwoNodeHierarchyComposesTrsAndMatricesInDouble) {
  GltfBuilder b = cube_builder();
  b.doc["nodes"] = json::array();
  b.doc["scenes"] = json::array();
  const glm::dmat4 child_matrix = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 2, 0)) *
                                  glm::scale(glm::dmat4(1.0), glm::dvec3(0.5));
  std::vector<double> m(16);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[static_cast<std::size_t>(c * 4 + r)] = child_matrix[c][r];
  const double h = std::sin(std::numbers::pi / 8), w = std::cos(std::numbers::pi / 8);  // 45 deg
  b.add_node({{"name", "Parent"},
              {"mesh", 0},
              {"children", {1}},
              {"translation", {1, 0, 0}},
              {"rotation", {0, h, 0, w}},
              {"scale", {2, 2, 2}}});
  b.add_node({{"name", "Child"}, {"mesh", 0}, {"matrix", m}});
  b.add_scene({0});
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.objects.size(), 2u);
  const glm::dmat4 parent =
      glm::translate(glm::dmat4(1.0), glm::dvec3(1, 0, 0)) *
      glm::rotate(glm::dmat4(1.0), std::numbers::pi / 4, glm::dvec3(0, 1, 0)) *
      glm::scale(glm::dmat4(1.0), glm::dvec3(2));
  EXPECT_EQ(s.objects[0].name, "Parent/0");
  EXPECT_EQ(s.objects[1].name, "Child/0");
  expect_near(s.objects[0].model, parent);
  expect_near(s.objects[1].model, parent * child_matrix);
  // One mesh instanced twice: identical geometry, one content hash.
  EXPECT_EQ(content_hash(s.objects[0].mesh_data), content_hash(s.objects[1].mesh_data));
}

TEST(Gltf, SceneIsChosenByIndexNameOrTheAssetsDefault) {
  GltfBuilder b = cube_builder();
  b.add_node({{"name", "Other"}, {"mesh", 0}});
  b.add_scene({1}, "second");
  b.doc["scene"] = 1;
  EXPECT_EQ(load_ok(b.glb()).objects.at(0).name, "Other/0");
  GltfOptions o;
  o.scene = 0;
  EXPECT_EQ(load_ok(b.glb(), o).objects.at(0).name, "Cube/0");
  o.scene_name = "second";
  EXPECT_EQ(load_ok(b.glb(), o).objects.at(0).name, "Other/0");
  o.scene_name = "secnod";
  EXPECT_GLTF_ERROR(b.glb(), o, ErrorCode::invalid_gltf, "/scenes");
  o.scene_name.clear();
  o.scene = 7;
  EXPECT_GLTF_ERROR(b.glb(), o, ErrorCode::invalid_gltf, "/scenes");
}

TEST(Gltf, WithoutScenesEveryRootNodeIsDrawn) {
  GltfBuilder b = cube_builder();
  b.doc.erase("scenes");
  b.add_node({{"mesh", 0}});
  EXPECT_EQ(load_ok(b.glb()).objects.size(), 2u);
}

TEST(Gltf, NodesMustFormTrees) {
  GltfBuilder b = cube_builder();
  b.add_node({{"children", {0}}});
  b.add_node({{"children", {0}}});
  EXPECT_GLTF_ERROR(b.glb(), GltfOptions{}, ErrorCode::invalid_gltf, "/nodes/2/children/0");
  GltfBuilder cycle = cube_builder();
  cycle.doc["nodes"][0]["children"] = {1};
  cycle.add_node({{"children", {0}}});
  cycle.doc["scenes"] = json::array();
  EXPECT_EQ(load_fail(cycle.glb()).code, ErrorCode::invalid_gltf);
  GltfBuilder self = cube_builder();
  self.doc["nodes"][0]["children"] = {0};
  EXPECT_GLTF_ERROR(self.glb(), GltfOptions{}, ErrorCode::invalid_gltf, "/nodes/0/children/0");
}

// ---- materials, lights, cameras ------------------------------------------------------

TEST(Gltf, MaterialsMapOntoPhong) {
  const GltfScene s = load_ok(cube_builder().glb());
  ASSERT_EQ(s.materials.count("Red"), 1u);
  const Material& m = s.materials.at("Red");
  expect_near(glm::dvec3(m.diffuse), glm::dvec3(0.8, 0.2, 0.1));  // metallic 0: kd = base
  EXPECT_EQ(m.diffuse.a, 1.0);
  expect_near(m.ambient, glm::dvec3(0.8, 0.2, 0.1));
  expect_near(m.specular, glm::dvec3(0.04));
  EXPECT_NEAR(m.shininess, 2.0 / std::pow(0.5, 4) - 2.0, 1e-12);  // 30

  GltfBuilder b = cube_builder();
  b.add_material(
      {{"pbrMetallicRoughness",
        {{"baseColorFactor", {1.0, 0.5, 0.0, 0.25}}, {"metallicFactor", 1.0}}},
       {"alphaMode", "BLEND"},
       {"emissiveFactor", {0.5, 0.0, 0.0}},
       {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 3.0}}}}}});
  const GltfScene t = load_ok(b.glb());
  ASSERT_EQ(t.materials.count("1"), 1u);  // unnamed: its index
  const Material& metal = t.materials.at("1");
  expect_near(glm::dvec3(metal.diffuse), glm::dvec3(0.0));
  EXPECT_EQ(metal.diffuse.a, 0.25);
  expect_near(metal.specular, glm::dvec3(1.0, 0.5, 0.0));
  EXPECT_EQ(metal.shininess, 1.0);  // roughness 1 (the default)
  expect_near(metal.emission, glm::dvec3(1.5, 0.0, 0.0));
}

TEST(Gltf, PunctualLightsMapOntoTheLectureModel) {
  GltfBuilder b = cube_builder();
  const int point =
      b.add_light({{"type", "point"}, {"color", {1.0, 0.5, 0.25}}, {"intensity", 4.0}});
  const int sun = b.add_light({{"type", "directional"}, {"intensity", 2.0}});
  const int spot =
      b.add_light({{"type", "spot"},
                   {"spot", {{"innerConeAngle", 0.0}, {"outerConeAngle", std::numbers::pi / 4}}}});
  b.doc["extensionsUsed"] = {"KHR_lights_punctual"};
  b.add_node({{"name", "Lamp"},
              {"translation", {0, 3, 0}},
              {"extensions", {{"KHR_lights_punctual", {{"light", point}}}}}});
  // Rotated -90 degrees about x: the light's -z axis points down -y.
  const double h = std::sin(-std::numbers::pi / 4), w = std::cos(-std::numbers::pi / 4);
  b.add_node({{"name", "Sun"},
              {"rotation", {h, 0, 0, w}},
              {"extensions", {{"KHR_lights_punctual", {{"light", sun}}}}}});
  b.add_node({{"name", "Spot"},
              {"translation", {1, 2, 3}},
              {"extensions", {{"KHR_lights_punctual", {{"light", spot}}}}}});
  b.doc["scenes"][0]["nodes"] = {0, 1, 2, 3};
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.lights.size(), 3u);
  const Light& p = s.lights[0].light_data;
  EXPECT_EQ(s.lights[0].name, "Lamp");
  EXPECT_EQ(p.position, glm::dvec4(0, 3, 0, 1));
  EXPECT_EQ(p.space, LightSpace::world);
  EXPECT_EQ(p.diffuse, glm::dvec3(1.0, 0.5, 0.25));
  EXPECT_EQ(p.specular, glm::dvec3(1.0, 0.5, 0.25));
  EXPECT_EQ(p.ambient, glm::dvec3(0.0));
  // Exposed for the brightest light on the cube's box: the sun's 2 lux (the lamp gives
  // 4 / 2.5^2 = 0.64 there, the spot 1 / 8.75), so att = (4 / 2) / d^2.
  EXPECT_EQ(s.reference_lux, 2.0);
  EXPECT_EQ(p.attenuation, glm::dvec3(0.0, 0.0, 0.5));
  const Light& d = s.lights[1].light_data;
  EXPECT_EQ(d.position.w, 0.0);
  expect_near(glm::dvec3(d.position), glm::dvec3(0, 1, 0));  // arriving from +y
  EXPECT_EQ(d.diffuse, glm::dvec3(1.0));
  const Light& sp = s.lights[2].light_data;
  ASSERT_TRUE(sp.spot.has_value());
  expect_near(sp.spot->direction, glm::dvec3(0, 0, -1));
  EXPECT_NEAR(sp.spot->cutoff_deg, 45.0, 1e-12);
  // cos^alpha is 1/2 where glTF's falloff is: cos phi = cos 45 + (1 - cos 45) / sqrt 2.
  const double c =
      std::cos(std::numbers::pi / 4) + (1 - std::cos(std::numbers::pi / 4)) / std::sqrt(2.0);
  EXPECT_NEAR(std::pow(c, sp.spot->exponent), 0.5, 1e-12);
}

TEST(Gltf, CamerasArePlacedByTheirNodes) {
  GltfBuilder b = cube_builder();
  const int persp = b.add_camera(
      {{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.25}, {"zfar", 40.0}}}});
  const int ortho = b.add_camera(
      {{"type", "orthographic"},
       {"orthographic", {{"xmag", 2.0}, {"ymag", 1.5}, {"znear", 0.0}, {"zfar", 10.0}}}});
  const int open =
      b.add_camera({{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}});
  b.add_node({{"name", "Cam"}, {"translation", {0, 0, 5}}, {"camera", persp}});
  b.add_node(
      {{"name", "Top"},
       {"translation", {0, 4, 0}},
       {"rotation", {std::sin(-std::numbers::pi / 4), 0, 0, std::cos(-std::numbers::pi / 4)}},
       {"camera", ortho}});
  b.add_node({{"name", "Far"}, {"translation", {0, 0, 100}}, {"camera", open}});
  b.doc["scenes"][0]["nodes"] = {0, 1, 2, 3};
  const GltfScene s = load_ok(b.glb());
  ASSERT_EQ(s.cameras.size(), 3u);
  const Camera& c = s.cameras[0].camera_data;
  EXPECT_EQ(s.cameras[0].name, "Cam");
  EXPECT_EQ(c.projection, Projection::perspective);
  expect_near(c.eye, glm::dvec3(0, 0, 5));
  expect_near(c.target, glm::dvec3(0, 0, 4));
  expect_near(c.up, glm::dvec3(0, 1, 0));
  EXPECT_NEAR(c.fov_y_deg, 0.5 * 180 / std::numbers::pi, 1e-12);
  EXPECT_EQ(c.near, 0.25);
  EXPECT_EQ(c.far, 40.0);
  const Camera& o = s.cameras[1].camera_data;
  EXPECT_EQ(o.projection, Projection::orthographic);
  EXPECT_EQ(o.ortho_height, 3.0);
  expect_near(o.target - o.eye, glm::dvec3(0, -1, 0));
  EXPECT_GT(o.near, 0.0);
  // No zfar: far enough to reach past the cube at the origin from z = 100.
  EXPECT_GE(s.cameras[2].camera_data.far, 100.5);
}

// ---- regression vectors: file references ---------------------------------------------

GltfBuilder external_buffer(const std::string& uri) {
  GltfBuilder b;
  b.doc["buffers"] = json::array({{{"byteLength", 4}, {"uri", uri}}});
  b.doc["bufferViews"] = json::array({{{"buffer", 0}, {"byteLength", 4}}});
  return b;
}

std::vector<std::uint8_t> text_of(const GltfBuilder& b) {
  return bytes_of(b.doc.dump());
}

TEST(GltfSafety, FileReferencesWithoutAnAssetRootAreDenied) {
  EXPECT_GLTF_ERROR(text_of(external_buffer("cube.bin")), GltfOptions{}, ErrorCode::asset_denied,
                    "/buffers/0/uri");
}

TEST(GltfSafety, UrisLeavingTheAssetRootAreDenied) {
  TempDir dir;
  dir.write("root/models/a.bin", {1, 2, 3, 4});
  dir.write("secret.bin", {1, 2, 3, 4});
  dir.write("root/secret.bin", {1, 2, 3, 4});
  GltfOptions o;
  o.asset_root = (dir.path() / "root").string();
  o.base_dir = "models";
  for (const std::string uri :
       {"../secret.bin", "%2e%2e/secret.bin", "%2E%2E/%2e%2E/secret.bin",
        "../../../../etc/hostname", "models/../../secret.bin", "/etc/hostname",
        "file:///etc/hostname", "%2fetc/hostname", "http://example.invalid/a.bin", ".", "./",
        "a.bin%00.png", "data:;base64,AAAA"}) {
    const Error e = load_fail(text_of(external_buffer(uri)), o);
    if (uri.starts_with("data:")) {
      EXPECT_EQ(e.code, ErrorCode::invalid_gltf) << uri << ": " << e.message;
    } else {
      EXPECT_EQ(e.code, ErrorCode::asset_denied) << uri << ": " << e.message;
    }
    EXPECT_EQ(e.path, "/buffers/0/uri") << uri;
  }
  // The same file, named properly, loads.
  EXPECT_TRUE(load(text_of(external_buffer("a.bin")), o).ok());
  EXPECT_TRUE(load(text_of(external_buffer("./a.bin")), o).ok());
}

TEST(GltfSafety, TheCurrentDirectoryIsNeverSearched) {
  // tinygltf tries "./URI" when BASE/URI is missing; the callbacks refuse it.
  TempDir dir;
  fs::create_directories(dir.path() / "root");
  const std::string name = "shadepipe-cwd-probe-" + std::to_string(::getpid()) + ".bin";
  {
    std::ofstream out(name, std::ios::binary);
    out << "abcd";
  }
  GltfOptions o;
  o.asset_root = (dir.path() / "root").string();
  const Error e = load_fail(text_of(external_buffer(name)), o);
  fs::remove(name);
  EXPECT_EQ(e.code, ErrorCode::io_error) << e.message;
  EXPECT_EQ(e.path, "/buffers/0/uri");
}

TEST(GltfSafety, SymlinksOutOfTheRootAndDirectoriesAreDenied) {
  TempDir dir;
  dir.write("outside/secret.bin", {1, 2, 3, 4});
  dir.write("root/inside.bin", {1, 2, 3, 4});
  fs::create_symlink(dir.path() / "outside" / "secret.bin", dir.path() / "root" / "out.bin");
  fs::create_symlink("../outside", dir.path() / "root" / "outdir");
  fs::create_symlink("inside.bin", dir.path() / "root" / "alias.bin");
  fs::create_directories(dir.path() / "root" / "sub");
  GltfOptions o;
  o.asset_root = (dir.path() / "root").string();
  for (const std::string uri : {"out.bin", "outdir/secret.bin", "sub"}) {
    const Error e = load_fail(text_of(external_buffer(uri)), o);
    EXPECT_EQ(e.code, ErrorCode::asset_denied) << uri << ": " << e.message;
    EXPECT_EQ(e.path, "/buffers/0/uri") << uri;
  }
  // A symlink that stays inside is fine.
  EXPECT_TRUE(load(text_of(external_buffer("alias.bin")), o).ok());
}

TEST(GltfSafety, AssetRootFallbackWithoutOpenat2RefusesTheSame) {
  TempDir dir;
  dir.write("outside/secret.bin", {1, 2, 3, 4});
  dir.write("root/inside.bin", {1, 2, 3, 4});
  fs::create_symlink(dir.path() / "outside" / "secret.bin", dir.path() / "root" / "out.bin");
  fs::create_symlink("inside.bin", dir.path() / "root" / "alias.bin");
  fs::create_directories(dir.path() / "root" / "sub");
  ::mkfifo((dir.path() / "root" / "fifo").c_str(), 0600);
  for (const bool openat2 : {true, false}) {
    auto root = AssetRoot::open((dir.path() / "root").string(), openat2);
    ASSERT_TRUE(root.ok());
    EXPECT_TRUE(root->read("inside.bin", 100).ok()) << openat2;
    EXPECT_TRUE(root->read("alias.bin", 100).ok()) << openat2;
    EXPECT_EQ(root->read("out.bin", 100).error().code, ErrorCode::asset_denied) << openat2;
    EXPECT_EQ(root->read("sub", 100).error().code, ErrorCode::asset_denied) << openat2;
    EXPECT_EQ(root->read("fifo", 100).error().code, ErrorCode::asset_denied) << openat2;
    EXPECT_EQ(root->read("../outside/secret.bin", 100).error().code, ErrorCode::asset_denied);
    EXPECT_EQ(root->read("missing.bin", 100).error().code, ErrorCode::io_error);
    EXPECT_EQ(root->read("inside.bin", 3).error().code, ErrorCode::limit_exceeded);
  }
}

TEST(GltfSafety, RelativeReferenceRules) {
  for (const char* ok : {"a.bin", "models/a.bin", "./a.bin", "a..b.bin", "..a", "a b.bin"})
    EXPECT_TRUE(check_relative_reference(ok).ok()) << ok;
  for (const char* no :
       {"", "/a", "..", "../a", "a/../b", "a/..", ".", "a/", "file:a", "C:a", "http://x/a"})
    EXPECT_EQ(check_relative_reference(no).error().code, ErrorCode::asset_denied) << no;
  EXPECT_FALSE(check_relative_reference(std::string("a\0b", 3)).ok());
}

TEST(GltfSafety, LoadGltfFileResolvesBuffersBesideTheFile) {
  TempDir dir;
  GltfBuilder b = cube_builder();
  dir.write("root/models/cube.bin", b.bin);
  dir.write("root/models/cube.gltf", bytes_of(b.gltf("cube.bin")));
  dir.write("root/models/cube.glb", b.glb());
  GltfOptions o;
  o.asset_root = (dir.path() / "root").string();
  auto t = load_gltf_file("models/cube.gltf", o);
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_EQ(t->objects.at(0).mesh_data.positions, cube_inline().positions);
  EXPECT_TRUE(load_gltf_file("models/cube.glb", o).ok());
  EXPECT_EQ(load_gltf_file("../root/models/cube.glb", o).error().code, ErrorCode::asset_denied);
  EXPECT_EQ(load_gltf_file("models/none.glb", o).error().code, ErrorCode::io_error);
  o.asset_root.clear();
  EXPECT_EQ(load_gltf_file("models/cube.glb", o).error().code, ErrorCode::asset_denied);
}

// ---- regression vectors: images, depth, ranges ---------------------------------------

TEST(GltfSafety, ImagesAreNeverHandedToTinygltf) {
  // {"images": [{"uri": "."}]} made tinygltf read the directory and abort with bad_alloc.
  // Images are read by shadepipe, and only those of base colour textures: this one is
  // refused like a buffer URI, the unused one is never opened.
  GltfBuilder b = cube_builder();
  b.doc["images"] = json::array({{{"uri", "."}}, {{"uri", "../../etc/hostname"}}});
  b.doc["textures"] = json::array({{{"source", 0}}});
  b.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
  EXPECT_GLTF_ERROR(b.glb(), GltfOptions{}, ErrorCode::asset_denied, "/images/0/uri");
  TempDir dir;
  GltfOptions rooted;
  rooted.asset_root = dir.path().string();
  EXPECT_GLTF_ERROR(b.glb(), rooted, ErrorCode::asset_denied, "/images/0/uri");
  b.doc["materials"][0]["pbrMetallicRoughness"].erase("baseColorTexture");
  const GltfScene s = load_ok(b.glb());
  EXPECT_EQ(s.objects.size(), 1u);
  EXPECT_TRUE(s.textures.empty());

  // A 261 KB PNG data URI whose header claims 16384 x 16384 RGBA (1 GiB decoded).
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const auto be32 = [&](std::uint32_t v) {
    for (int i = 3; i >= 0; --i) png.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  };
  be32(13);
  png.insert(png.end(), {'I', 'H', 'D', 'R'});
  be32(16384);
  be32(16384);
  png.insert(png.end(), {8, 6, 0, 0, 0, 0, 0, 0, 0});
  png.resize(261 * 1024, 0x78);
  GltfBuilder big = cube_builder();
  big.doc["images"] = json::array({{{"uri", "data:image/png;base64," + testing::base64(png)}}});
  EXPECT_EQ(load_ok(big.glb()).objects.size(), 1u);
}

TEST(GltfSafety, ImageBufferViewOffsetPastItsBufferIsInvalid) {
  // An image bufferView with byteOffset 1e9 made tinygltf read far past the buffer.
  GltfBuilder b = cube_builder();
  b.doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 1000000000}, {"byteLength", 16}});
  b.doc["images"] = json::array({{{"bufferView", 3}, {"mimeType", "image/png"}}});
  EXPECT_GLTF_ERROR(b.glb(), GltfOptions{}, ErrorCode::invalid_gltf, "/bufferViews/3/byteOffset");
}

TEST(GltfSafety, DeeplyNestedExtrasAreRefusedBeforeParsing) {
  // extras nested 20,000 deep overflowed tinygltf's recursive value parser.
  std::string extras(20000, '[');
  extras += std::string(20000, ']');
  const std::string text = "{\"asset\": {\"version\": \"2.0\", \"extras\": " + extras + "}}";
  EXPECT_GLTF_ERROR(bytes_of(text), GltfOptions{}, ErrorCode::invalid_gltf, "");
  // Brackets inside strings do not count.
  const std::string quoted =
      "{\"asset\": {\"version\": \"2.0\", \"extras\": \"" + std::string(1000, '[') + "\\\"\"}}";
  EXPECT_TRUE(load(bytes_of(quoted)).ok());
  EXPECT_EQ(gltf_detail::json_depth("[[[]]]", 64), 3);
  EXPECT_EQ(gltf_detail::json_depth("[\"[[\\\"[\"]", 64), 1);
}

TEST(GltfSafety, AccessorRangesAreCheckedBeforeAnyRead) {
  const auto bad = [](auto edit) {
    GltfBuilder b = cube_builder();
    b.doc["accessors"].push_back(b.doc["accessors"][0]);  // accessor 3, used as POSITION
    b.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 3;
    edit(b.doc["accessors"][3], b.doc);
    return b.glb();
  };
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["byteOffset"] = 4; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/accessors/3/count");
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["byteOffset"] = 1000; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/accessors/3/byteOffset");
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["count"] = 25; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/accessors/3/count");
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["count"] = 9007199254740991ull; }), GltfOptions{},
                    ErrorCode::limit_exceeded, "");
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["byteOffset"] = 4.0; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/accessors/3/byteOffset");
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["bufferView"] = 4294967296ull; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/accessors/3/bufferView");
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["componentType"] = 5130; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/accessors/3/componentType");
  EXPECT_GLTF_ERROR(bad([](json& a, json&) { a["type"] = "VEC2"; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/accessors/3/type");
  EXPECT_GLTF_ERROR(bad([](json&, json& d) { d["bufferViews"][0]["byteLength"] = 1000; }),
                    GltfOptions{}, ErrorCode::invalid_gltf, "/bufferViews/0/byteLength");
  EXPECT_GLTF_ERROR(bad([](json&, json& d) { d["bufferViews"][0]["byteStride"] = 8; }),
                    GltfOptions{}, ErrorCode::invalid_gltf, "/bufferViews/0/byteStride");
  EXPECT_GLTF_ERROR(bad([](json&, json& d) { d["bufferViews"][0]["buffer"] = 1; }), GltfOptions{},
                    ErrorCode::invalid_gltf, "/bufferViews/0/buffer");
  // Sparse ranges and indices.
  const auto sparse = [&](json s) { return bad([s](json& a, json&) { a["sparse"] = s; }); };
  EXPECT_GLTF_ERROR(
      sparse({{"count", 1},
              {"indices", {{"bufferView", 2}, {"byteOffset", 100}, {"componentType", 5123}}},
              {"values", {{"bufferView", 0}}}}),
      GltfOptions{}, ErrorCode::invalid_gltf, "/accessors/3/sparse/indices/byteOffset");
  EXPECT_GLTF_ERROR(sparse({{"count", 24},
                            {"indices", {{"bufferView", 2}, {"componentType", 5123}}},
                            {"values", {{"bufferView", 0}, {"byteOffset", 280}}}}),
                    GltfOptions{}, ErrorCode::invalid_gltf,
                    "/accessors/3/sparse/values/byteOffset");
  // Indices 0, 1, 2, 0: not increasing.
  EXPECT_GLTF_ERROR(sparse({{"count", 4},
                            {"indices", {{"bufferView", 2}, {"componentType", 5123}}},
                            {"values", {{"bufferView", 0}}}}),
                    GltfOptions{}, ErrorCode::invalid_gltf, "/accessors/3/sparse/indices");
  EXPECT_GLTF_ERROR(sparse({{"count", 30},
                            {"indices", {{"bufferView", 2}, {"componentType", 5123}}},
                            {"values", {{"bufferView", 0}}}}),
                    GltfOptions{}, ErrorCode::invalid_gltf, "/accessors/3/sparse/count");
}

TEST(GltfSafety, IndexValuesPastTheVerticesAreInvalid) {
  GltfBuilder b;
  const int pos = b.add_vec3({0, 0, 0, 1, 0, 0, 0, 1, 0});
  const int idx = b.add_u16_indices({0, 1, 3});
  b.add_node({{"mesh", b.add_mesh(pos, -1, idx)}});
  EXPECT_GLTF_ERROR(b.glb(), GltfOptions{}, ErrorCode::invalid_gltf, "/accessors/1");
  GltfBuilder nan;
  nan.add_node({{"mesh", nan.add_mesh(nan.add_vec3({0, 0, 0, 1, 0, 0, 0, NAN, 0}))}});
  EXPECT_GLTF_ERROR(nan.glb(), GltfOptions{}, ErrorCode::invalid_gltf, "/accessors/0");
}

TEST(GltfSafety, MalformedGlbContainersAreInvalid) {
  const auto glb = cube_builder().glb();
  auto truncated = glb;
  truncated.resize(glb.size() - 8);
  EXPECT_EQ(load_fail(truncated).code, ErrorCode::invalid_gltf);
  // The BIN chunk's length claims 8 bytes more than the file holds (tinygltf's own check
  // forgets the chunk header and would read past the end).
  auto long_bin = glb;
  const std::size_t json_length = long_bin[12] | long_bin[13] << 8;
  long_bin[20 + json_length] = static_cast<std::uint8_t>(long_bin[20 + json_length] + 8);
  EXPECT_EQ(load_fail(long_bin).code, ErrorCode::invalid_gltf);
  auto version = glb;
  version[4] = 1;
  EXPECT_EQ(load_fail(version).code, ErrorCode::invalid_gltf);
  EXPECT_EQ(load_fail(std::vector<std::uint8_t>{'g', 'l', 'T', 'F'}).code, ErrorCode::invalid_gltf);
  EXPECT_EQ(load_fail(bytes_of("{\"asset\": ")).code, ErrorCode::invalid_gltf);
  EXPECT_EQ(load_fail(bytes_of("[]")).code, ErrorCode::invalid_gltf);
  EXPECT_GLTF_ERROR(bytes_of("{}"), GltfOptions{}, ErrorCode::invalid_gltf, "/asset");
  EXPECT_GLTF_ERROR(bytes_of(R"({"asset": {"version": "1.0"}})"), GltfOptions{},
                    ErrorCode::invalid_gltf, "/asset/version");
  EXPECT_GLTF_ERROR(bytes_of(R"({"asset": {"version": "2.0"},
                                 "extensionsRequired": ["KHR_draco_mesh_compression"]})"),
                    GltfOptions{}, ErrorCode::invalid_gltf, "/extensionsRequired/0");
}

TEST(GltfSafety, LimitsHold) {
  GltfOptions o;
  o.limits.max_triangles = 11;
  EXPECT_EQ(load_fail(cube_builder().glb(), o).code, ErrorCode::limit_exceeded);
  o = {};
  o.limits.max_bytes = 100;
  EXPECT_EQ(load_fail(cube_builder().glb(), o).code, ErrorCode::limit_exceeded);
  o = {};
  o.limits.max_objects = 1;
  GltfBuilder two = cube_builder();
  two.add_node({{"mesh", 0}});
  two.doc["scenes"][0]["nodes"] = {0, 1};
  EXPECT_EQ(load_fail(two.glb(), o).code, ErrorCode::limit_exceeded);
}

TEST(GltfSafety, RandomCorruptionNeverCrashes) {
  // Not a substitute for a fuzzer, but every byte of a small GLB flipped in turn and a few
  // thousand random corruptions must each give a scene or an Error.
  const std::vector<std::uint8_t> glb = cube_builder().glb();
  std::mt19937 rng(1234);
  for (int round = 0; round < 3000; ++round) {
    std::vector<std::uint8_t> bytes = glb;
    if (round < static_cast<int>(glb.size())) {
      bytes[static_cast<std::size_t>(round)] ^= 0xff;
    } else {
      const int flips = 1 + static_cast<int>(rng() % 8);
      for (int k = 0; k < flips; ++k)
        bytes[rng() % bytes.size()] = static_cast<std::uint8_t>(rng());
    }
    auto r = load_gltf(bytes, GltfOptions{});
    if (!r) {
      EXPECT_NE(r.error().code, ErrorCode::internal) << r.error().message;
    }
  }
}

TEST(GltfSafety, RandomFieldValuesNeverCrash) {
  // Structured corruption: any value of a rich asset (hierarchy, sparse accessor, lights,
  // cameras, materials) replaced by a hostile one. Byte flips mostly break the JSON; this
  // reaches the checks behind the parser.
  GltfBuilder b = cube_builder();
  b.add_node({{"name", "Child"},
              {"mesh", 0},
              {"translation", {1, 2, 3}},
              {"camera", 0},
              {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  b.doc["nodes"][0]["children"] = {1};
  b.add_camera({{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}});
  b.add_light({{"type", "spot"}, {"spot", {{"outerConeAngle", 0.5}}}});
  const std::vector<std::uint16_t> which = {5};
  const std::vector<float> values = {1, 2, 3};
  const int iv = b.add_view(which.data(), 2);
  const int vv = b.add_view(values.data(), 12);
  b.doc["accessors"][0]["sparse"] = {{"count", 1},
                                     {"indices", {{"bufferView", iv}, {"componentType", 5123}}},
                                     {"values", {{"bufferView", vv}}}};
  ASSERT_TRUE(load(b.glb()).ok());
  std::vector<json::json_pointer> leaves;
  const json flat = b.doc.flatten();
  for (const auto& [pointer, value] : flat.items()) leaves.emplace_back(pointer);
  const json hostile[] = {-1,
                          0,
                          1,
                          3,
                          2147483647,
                          2147483648ull,
                          4294967301ull,
                          1000000000,
                          18446744073709551615ull,
                          1.5,
                          1e300,
                          -0.0,
                          "x",
                          "",
                          nullptr,
                          json::array(),
                          json::object(),
                          true};
  std::mt19937 rng(99);
  for (int round = 0; round < 4000; ++round) {
    GltfBuilder m = b;
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int k = 0; k < edits; ++k)
      m.doc[leaves[rng() % leaves.size()]] = hostile[rng() % std::size(hostile)];
    auto r = load(m.glb());
    if (!r) {
      EXPECT_NE(r.error().code, ErrorCode::internal) << r.error().message;
    }
  }
}

// ---- the parse cache -----------------------------------------------------------------

TEST(GltfCache, SameBytesAreParsedOnce) {
  GltfCache cache;
  const auto glb = cube_builder().glb();
  auto a = cache.load(glb, GltfOptions{});
  auto b = cache.load(glb, GltfOptions{});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.value().get(), b.value().get());
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(cache.misses(), 1u);
  GltfOptions other;
  other.scene = 0;
  EXPECT_TRUE(cache.load(glb, other).ok());
  EXPECT_EQ(cache.misses(), 2u);
  GltfBuilder renamed = cube_builder();
  renamed.doc["nodes"][0]["name"] = "Renamed";
  EXPECT_TRUE(cache.load(renamed.glb(), GltfOptions{}).ok());
  EXPECT_EQ(cache.misses(), 3u);
  EXPECT_FALSE(cache.load(std::vector<std::uint8_t>{1, 2, 3}, GltfOptions{}).ok());
  EXPECT_EQ(cache.size(), 3u);  // errors are not kept
}

TEST(GltfCache, EntriesFromExternalFilesAreRevalidated) {
  TempDir dir;
  GltfBuilder b = cube_builder();
  dir.write("root/cube.bin", b.bin);
  dir.write("root/cube.gltf", bytes_of(b.gltf("cube.bin")));
  GltfOptions o;
  o.asset_root = (dir.path() / "root").string();
  GltfCache cache;
  ASSERT_TRUE(cache.load_file("cube.gltf", o).ok());
  ASSERT_TRUE(cache.load_file("cube.gltf", o).ok());
  EXPECT_EQ(cache.hits(), 1u);
  // Rewrite the .bin (a new inode): the entry is stale and the asset is parsed again.
  std::vector<std::uint8_t> moved = b.bin;
  float x = 0.75f;
  std::memcpy(moved.data(), &x, 4);
  fs::remove(dir.path() / "root" / "cube.bin");
  dir.write("root/cube.bin", moved);
  auto again = cache.load_file("cube.gltf", o);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(cache.misses(), 2u);
  EXPECT_EQ(again.value()->objects.at(0).mesh_data.positions[0], 0.75);
}

TEST(GltfCache, EvictsLeastRecentlyUsed) {
  GltfCache cache(2);
  GltfBuilder a = cube_builder(), b = cube_builder(), c = cube_builder();
  b.doc["nodes"][0]["name"] = "B";
  c.doc["nodes"][0]["name"] = "C";
  ASSERT_TRUE(cache.load(a.glb(), {}).ok());
  ASSERT_TRUE(cache.load(b.glb(), {}).ok());
  ASSERT_TRUE(cache.load(a.glb(), {}).ok());  // a is now the most recent
  ASSERT_TRUE(cache.load(c.glb(), {}).ok());  // evicts b
  EXPECT_EQ(cache.size(), 2u);
  ASSERT_TRUE(cache.load(a.glb(), {}).ok());
  EXPECT_EQ(cache.hits(), 2u);
  ASSERT_TRUE(cache.load(b.glb(), {}).ok());
  EXPECT_EQ(cache.misses(), 4u);
}

}  // namespace
}  // namespace shadepipe
