// Hidden back faces (render/src/renderer/hidden_faces.*): welding, the closedness of the primitives
// the renderer culls, and what visible_triangles keeps and refuses. The images themselves
// are compared byte for byte in tests/render/gl/hidden_faces_test.cpp.
#include "renderer/hidden_faces.hpp"

#include <shadepipe/mesh.hpp>
#include <shadepipe/scene.hpp>

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <set>
#include <vector>

namespace shadepipe::detail {
namespace {

MeshData built(const MeshSource& source) {
  auto mesh = build_mesh(source);
  EXPECT_TRUE(mesh.ok());
  return mesh.ok() ? std::move(mesh).value() : MeshData{};
}

/// The mesh as the renderer keeps it for the smooth layout (positions as uploaded floats).
CullMesh cull_mesh(const MeshSource& source) {
  const MeshData m = built(source);
  CullMesh c;
  for (const glm::dvec3& p : m.positions)
    for (int k = 0; k < 3; ++k) c.vertices.push_back(static_cast<float>(p[k]));
  c.same_position = m.same_position;
  c.indices = m.indices;
  return c;
}

TEST(HiddenFaces, SamePositionJoinsSeamsPolesAndCorners) {
  const std::vector<MeshSource> sources = {SphereMesh{1.0, 8, 4, false}, CubeMesh{1.0},
                                           TorusMesh{1.0, 0.25, 6, 5}};
  const std::size_t distinct[] = {2 + 8 * 3, 8, 6 * 5};
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const MeshData m = built(sources[s]);
    ASSERT_EQ(m.same_position.size(), m.positions.size());
    std::set<std::uint32_t> firsts;
    for (std::size_t v = 0; v < m.positions.size(); ++v) {
      const std::uint32_t f = m.same_position[v];
      ASSERT_LE(f, v);
      EXPECT_EQ(m.same_position[f], f) << "the first vertex at a place is its own";
      EXPECT_TRUE(m.positions[f] == m.positions[v]) << "vertex " << v << " of mesh " << s;
      firsts.insert(f);
    }
    EXPECT_EQ(firsts.size(), distinct[s]) << "mesh " << s;
  }
  EXPECT_TRUE(built(PlaneMesh{2.0, 4}).same_position.empty()) << "not closed";
  InlineMesh inline_mesh;
  inline_mesh.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  EXPECT_TRUE(built(inline_mesh).same_position.empty()) << "not known to be closed";
}

TEST(HiddenFaces, CulledPrimitivesAreClosed) {
  std::vector<MeshSource> sources = {CubeMesh{1.0}, CubeMesh{0.3}};
  for (int slices : {3, 4, 7, 64, 512})
    for (int stacks : {2, 3, 32, 256}) sources.push_back(SphereMesh{1.0, slices, stacks, false});
  for (int slices : {3, 5, 48})
    for (int stacks : {3, 4, 24}) sources.push_back(TorusMesh{1.0, 0.25, slices, stacks});
  for (const MeshSource& source : sources) {
    const MeshData m = built(source);
    EXPECT_TRUE(is_closed(m.same_position, m.indices)) << "variant " << source.index();
  }
}

TEST(HiddenFaces, OpenOrInconsistentMeshesAreNotClosed) {
  const MeshData plane = built(PlaneMesh{2.0, 4});
  std::vector<std::uint32_t> identity(plane.positions.size());
  for (std::size_t i = 0; i < identity.size(); ++i) identity[i] = std::uint32_t(i);
  EXPECT_FALSE(is_closed(identity, plane.indices));
  const MeshData cube = built(CubeMesh{1.0});
  EXPECT_TRUE(is_closed(cube.same_position, cube.indices));
  std::vector<std::uint32_t> one_missing(cube.indices.begin(), cube.indices.end() - 3);
  EXPECT_FALSE(is_closed(cube.same_position, one_missing));
  std::vector<std::uint32_t> one_flipped = cube.indices;
  std::swap(one_flipped[1], one_flipped[2]);
  EXPECT_FALSE(is_closed(cube.same_position, one_flipped));
  std::vector<std::uint32_t> doubled = cube.indices;
  doubled.insert(doubled.end(), cube.indices.begin(), cube.indices.begin() + 3);
  EXPECT_FALSE(is_closed(cube.same_position, doubled));
  EXPECT_FALSE(is_closed(cube.same_position, {}));
  // Without knowing which corners coincide, the cube's faces do not meet.
  std::vector<std::uint32_t> apart(cube.positions.size());
  for (std::size_t i = 0; i < apart.size(); ++i) apart[i] = std::uint32_t(i);
  EXPECT_FALSE(is_closed(apart, cube.indices));
}

CullView view_of(const Camera& camera, const glm::dmat4& model, int width, int height) {
  auto view = view_matrix(camera);
  EXPECT_TRUE(view.ok());
  CullView v;
  v.model_view = view.value() * model;
  v.projection = projection_matrix(camera, double(width) / height);
  v.width = width;
  v.height = height;
  return v;
}

/// The signed screen area of each triangle (positive: towards the eye), as the GPU sees it.
std::vector<double> screen_areas(const CullMesh& u, const CullView& v) {
  std::vector<double> areas;
  const glm::dmat4 m = v.projection * v.model_view;
  const double facing = glm::determinant(glm::dmat3(v.model_view)) < 0 ? -1.0 : 1.0;
  for (std::size_t t = 0; t < u.indices.size(); t += 3) {
    glm::dvec2 s[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t i = u.indices[t + std::size_t(k)];
      const glm::dvec4 c =
          m * glm::dvec4(u.vertices[3 * i], u.vertices[3 * i + 1], u.vertices[3 * i + 2], 1.0);
      s[k] = glm::dvec2(c.x / c.w * v.width, c.y / c.w * v.height) * 0.5;
    }
    const glm::dvec2 a = s[1] - s[0], b = s[2] - s[0];
    areas.push_back(facing * (a.x * b.y - b.x * a.y));
  }
  return areas;
}

std::set<std::size_t> kept_triangles(const CullMesh& u, const std::vector<std::uint32_t>& kept) {
  // Triangles of a smooth mesh are identified by their index triple.
  std::set<std::vector<std::uint32_t>> triples;
  for (std::size_t i = 0; i < kept.size(); i += 3)
    triples.insert({kept[i], kept[i + 1], kept[i + 2]});
  std::set<std::size_t> result;
  for (std::size_t t = 0; t < u.indices.size(); t += 3)
    if (triples.count({u.indices[t], u.indices[t + 1], u.indices[t + 2]})) result.insert(t / 3);
  return result;
}

TEST(HiddenFaces, KeepsEveryFrontFaceAndHidesOnlyBackFaces) {
  const CullMesh u = cull_mesh(SphereMesh{1.0, 64, 32, false});
  for (bool mirrored : {false, true}) {
    const glm::dmat4 model = compose_transform({0.2, -0.1, 0.0}, {0.3, 1.0, 0.2}, 40.0,
                                               {mirrored ? -1.0 : 1.0, 0.8, 1.3});
    const CullView v = view_of(Camera{}, model, 320, 240);
    auto kept = visible_triangles(u, v);
    ASSERT_TRUE(kept.has_value());
    ASSERT_EQ(kept->size() % 3, 0u);
    const std::set<std::size_t> set = kept_triangles(u, *kept);
    EXPECT_EQ(set.size(), kept->size() / 3) << "each kept triangle once";
    const std::vector<double> areas = screen_areas(u, v);
    std::size_t front = 0, hidden = 0;
    for (std::size_t t = 0; t < areas.size(); ++t) {
      if (areas[t] > 0) {
        ++front;
        EXPECT_TRUE(set.count(t)) << "front face " << t << " left out";
      } else if (!set.count(t)) {
        ++hidden;
      }
    }
    EXPECT_GT(front, areas.size() / 4);
    EXPECT_GT(hidden, areas.size() / 4) << "most of the far side goes";
    // Kept triangles keep the mesh's order (ties in depth resolve as without culling).
    std::vector<std::size_t> order;
    for (std::size_t t = 0; t < u.indices.size(); t += 3)
      if (set.count(t / 3)) order.push_back(t / 3);
    for (std::size_t i = 0; i < order.size(); ++i)
      EXPECT_EQ((*kept)[3 * i], u.indices[3 * order[i]]);
  }
}

TEST(HiddenFaces, DeindexedMeshesGiveTheirOwnVertexNumbers) {
  CullMesh d = cull_mesh(SphereMesh{1.0, 32, 16, false});
  const CullMesh indexed = d;
  d.deindexed = true;
  const CullView v = view_of(Camera{}, glm::dmat4(1.0), 100, 100);
  auto kept = visible_triangles(d, v);
  auto kept_indexed = visible_triangles(indexed, v);
  ASSERT_TRUE(kept.has_value() && kept_indexed.has_value());
  ASSERT_EQ(kept->size(), kept_indexed->size());
  EXPECT_LT(kept->size(), d.indices.size());
  for (std::size_t i = 0; i < kept->size(); i += 3) {
    const std::uint32_t t = (*kept)[i] / 3;
    EXPECT_EQ((*kept)[i], 3 * t);
    EXPECT_EQ((*kept)[i + 1], 3 * t + 1);
    EXPECT_EQ((*kept)[i + 2], 3 * t + 2);
    EXPECT_EQ((*kept_indexed)[i], d.indices[3 * t]) << "the same triangles";
  }
}

TEST(HiddenFaces, TwoRingsOfACubeReachItsBackFace) {
  // Seen straight on, only the front face faces the eye; its four neighbours share its
  // corners, and the back face shares theirs: nothing of a cube is far enough to go.
  const CullMesh u = cull_mesh(CubeMesh{1.0});
  auto kept = visible_triangles(u, view_of(Camera{}, glm::dmat4(1.0), 100, 100));
  ASSERT_TRUE(kept.has_value());
  EXPECT_EQ(*kept, u.indices);
}

TEST(HiddenFaces, RefusesViewsWhereTheFarSideCanShow) {
  const CullMesh u = cull_mesh(SphereMesh{1.0, 32, 16, false});
  auto culls = [&](const Camera& camera, const glm::dmat4& model = glm::dmat4(1.0)) {
    return visible_triangles(u, view_of(camera, model, 64, 64)).has_value();
  };
  Camera camera;
  EXPECT_TRUE(culls(camera));
  // The near plane cuts the sphere: its inside shows through the cut.
  camera.near = 2.5;
  EXPECT_FALSE(culls(camera));
  // The eye inside the sphere.
  camera = Camera{};
  camera.eye = {0.0, 0.0, 0.5};
  EXPECT_FALSE(culls(camera));
  // Beyond the far plane in part.
  camera = Camera{};
  camera.far = 3.5;
  EXPECT_FALSE(culls(camera));
  // Far away with a tiny near plane: the 24-bit depth buffer cannot separate the sides.
  camera = Camera{};
  camera.near = 1e-4;
  camera.far = 1e6;
  camera.eye = {0.0, 0.0, 3000.0};
  camera.fov_y_deg = 0.1;
  EXPECT_FALSE(culls(camera));
  camera.near = 1000.0;  // the same view with a sensible near plane
  EXPECT_TRUE(culls(camera));
  // Far off to the side (more than four viewports): clipped, not culled.
  EXPECT_FALSE(culls(Camera{}, glm::translate(glm::dmat4(1.0), {20.0, 0.0, 0.0})));
  // Orthographic views are culled as well.
  camera = Camera{};
  camera.projection = Projection::orthographic;
  camera.ortho_height = 3.0;
  EXPECT_TRUE(culls(camera));
  // Malformed meshes are refused, not read past.
  CullMesh bad = u;
  bad.indices.back() = std::uint32_t(bad.same_position.size());
  EXPECT_FALSE(visible_triangles(bad, view_of(Camera{}, glm::dmat4(1.0), 64, 64)));
  bad = u;
  bad.vertices.pop_back();
  EXPECT_FALSE(visible_triangles(bad, view_of(Camera{}, glm::dmat4(1.0), 64, 64)));
}

}  // namespace
}  // namespace shadepipe::detail
