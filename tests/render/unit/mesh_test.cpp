// Mesh building: counts, orientation (front faces outward), normals, inline validation with
// paths, normal repair and content hashing.
#include <shadepipe/mesh.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace shadepipe {
namespace {

MeshData build_ok(const MeshSource& source) {
  auto mesh = build_mesh(source);
  EXPECT_TRUE(mesh.ok()) << (mesh.ok() ? "" : mesh.error().message + " at " + mesh.error().path);
  if (!mesh.ok()) return {};
  return std::move(mesh).value();
}

Error build_error(const MeshSource& source) {
  auto mesh = build_mesh(source);
  EXPECT_FALSE(mesh.ok());
  if (mesh.ok()) return {};
  return mesh.error();
}

struct Triangle {
  glm::dvec3 p0, p1, p2;
  glm::dvec3 face() const { return glm::cross(p1 - p0, p2 - p0); }
  glm::dvec3 centroid() const { return (p0 + p1 + p2) / 3.0; }
};

Triangle triangle(const MeshData& mesh, std::size_t t) {
  return {mesh.positions[mesh.indices[3 * t]], mesh.positions[mesh.indices[3 * t + 1]],
          mesh.positions[mesh.indices[3 * t + 2]]};
}

/// Every index in range, one normal per position, and every normal unit length.
void expect_well_formed(const MeshData& mesh) {
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  ASSERT_EQ(mesh.indices.size() % 3, 0u);
  for (std::uint32_t i : mesh.indices) ASSERT_LT(i, mesh.positions.size());
  for (const glm::dvec3& n : mesh.normals) ASSERT_NEAR(glm::length(n), 1.0, 1e-12);
}

/// Every triangle is non-degenerate and faces away from `inside(centroid)`.
template <class Inside>
void expect_outward(const MeshData& mesh, Inside inside) {
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Triangle tri = triangle(mesh, t);
    const glm::dvec3 face = tri.face();
    ASSERT_GT(glm::length(face), 0.0) << "triangle " << t << " is degenerate";
    ASSERT_GT(glm::dot(face, tri.centroid() - inside(tri.centroid())), 0.0)
        << "triangle " << t << " faces inward";
    // The vertex normals agree with the winding.
    for (int k = 0; k < 3; ++k)
      ASSERT_GT(glm::dot(face, mesh.normals[mesh.indices[3 * t + std::size_t(k)]]), 0.0)
          << "triangle " << t << " vertex " << k;
  }
}

const auto kOrigin = [](const glm::dvec3&) { return glm::dvec3(0.0); };

TEST(Mesh, SphereCountsNormalsAndOrientation) {
  const SphereMesh sphere{2.5, 12, 7};
  const MeshData mesh = build_ok(sphere);
  EXPECT_EQ(mesh.positions.size(), std::size_t(13 * 8));
  EXPECT_EQ(mesh.triangle_count(), std::size_t(12 * 6 * 2));
  EXPECT_EQ(triangle_count(sphere), mesh.triangle_count());
  expect_well_formed(mesh);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    EXPECT_EQ(mesh.normals[i], mesh.positions[i] / 2.5);
    EXPECT_NEAR(glm::length(mesh.positions[i]), 2.5, 1e-12);
  }
  // Poles on y.
  EXPECT_EQ(mesh.positions.front(), glm::dvec3(0.0, 2.5, 0.0));
  EXPECT_EQ(mesh.positions.back(), glm::dvec3(0.0, -2.5, 0.0));
  expect_outward(mesh, kOrigin);
}

TEST(Mesh, SphereOfTheDefaultsAndTheSmallestTessellation) {
  EXPECT_EQ(build_ok(SphereMesh{}).triangle_count(), std::size_t(64 * 31 * 2));
  const MeshData tiny = build_ok(SphereMesh{1.0, 3, 2});
  EXPECT_EQ(tiny.triangle_count(), std::size_t(3 * 1 * 2));
  expect_outward(tiny, kOrigin);
}

TEST(Mesh, SphereSeamIsBitIdentical) {
  const int slices = 10;
  const MeshData mesh = build_ok(SphereMesh{1.0, slices, 5});
  for (int i = 0; i <= 5; ++i) {
    const std::size_t row = std::size_t(i) * (slices + 1);
    EXPECT_EQ(mesh.positions[row], mesh.positions[row + slices]);
  }
}

TEST(Mesh, CubeCountsNormalsAndOrientation) {
  const MeshData mesh = build_ok(CubeMesh{3.0});
  EXPECT_EQ(mesh.positions.size(), 24u);
  EXPECT_EQ(mesh.triangle_count(), 12u);
  EXPECT_EQ(triangle_count(CubeMesh{}), 12u);
  expect_well_formed(mesh);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::dvec3 p = mesh.positions[i];
    EXPECT_EQ(std::abs(p.x), 1.5);
    EXPECT_EQ(std::abs(p.y), 1.5);
    EXPECT_EQ(std::abs(p.z), 1.5);
    EXPECT_EQ(glm::dot(mesh.normals[i], p), 1.5);  // face normal: one axis, pointing out
  }
  expect_outward(mesh, kOrigin);
}

TEST(Mesh, PlaneCountsNormalsAndOrientation) {
  const PlaneMesh plane{4.0, 3};
  const MeshData mesh = build_ok(plane);
  EXPECT_EQ(mesh.positions.size(), 16u);
  EXPECT_EQ(mesh.triangle_count(), 18u);
  EXPECT_EQ(triangle_count(plane), 18u);
  expect_well_formed(mesh);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    EXPECT_EQ(mesh.normals[i], glm::dvec3(0.0, 1.0, 0.0));
    EXPECT_EQ(mesh.positions[i].y, 0.0);
    EXPECT_LE(std::abs(mesh.positions[i].x), 2.0);
    EXPECT_LE(std::abs(mesh.positions[i].z), 2.0);
  }
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
    EXPECT_GT(triangle(mesh, t).face().y, 0.0) << "triangle " << t << " is not CCW from +y";
  // Corners are exact.
  EXPECT_EQ(mesh.positions.front(), glm::dvec3(-2.0, 0.0, -2.0));
  EXPECT_EQ(mesh.positions.back(), glm::dvec3(2.0, 0.0, 2.0));
}

TEST(Mesh, TorusCountsNormalsAndOrientation) {
  const TorusMesh torus{1.5, 0.5, 16, 9};
  const MeshData mesh = build_ok(torus);
  EXPECT_EQ(mesh.positions.size(), std::size_t(17 * 10));
  EXPECT_EQ(mesh.triangle_count(), std::size_t(16 * 9 * 2));
  EXPECT_EQ(triangle_count(torus), mesh.triangle_count());
  expect_well_formed(mesh);
  // Lies in the xy plane: |z| <= minor radius, distance from the tube's centre circle is r.
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::dvec3 p = mesh.positions[i];
    const glm::dvec3 centre = 1.5 * glm::normalize(glm::dvec3(p.x, p.y, 0.0));
    EXPECT_NEAR(glm::length(p - centre), 0.5, 1e-12);
    EXPECT_NEAR(glm::length(mesh.normals[i] - (p - centre) / 0.5), 0.0, 1e-12);
  }
  // Outward from the tube: the inside point is the nearest point of the centre circle, so
  // faces on the hole's side count too (dot with the centroid alone would be negative there).
  expect_outward(
      mesh, [](const glm::dvec3& c) { return 1.5 * glm::normalize(glm::dvec3(c.x, c.y, 0.0)); });
}

TEST(Mesh, PrimitiveParametersOutOfRange) {
  struct Case {
    MeshSource source;
    const char* path;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {
      {SphereMesh{0.0, 8, 8}, "/radius"},
      {SphereMesh{nan, 8, 8}, "/radius"},
      {SphereMesh{1.0, 2, 8}, "/slices"},
      {SphereMesh{1.0, 8, 1}, "/stacks"},
      {SphereMesh{1.0, (1 << 20) + 1, 8}, "/slices"},
      {CubeMesh{-1.0}, "/size"},
      {CubeMesh{std::numeric_limits<double>::infinity()}, "/size"},
      {PlaneMesh{0.0, 1}, "/size"},
      {PlaneMesh{1.0, 0}, "/subdivisions"},
      {TorusMesh{1.0, 0.0, 8, 8}, "/minor_radius"},
      {TorusMesh{0.5, 0.5, 8, 8}, "/major_radius"},
      {TorusMesh{1.0, 0.25, 2, 8}, "/slices"},
      {TorusMesh{1.0, 0.25, 8, 2}, "/stacks"},
  };
  for (const Case& c : cases) {
    const Error error = build_error(c.source);
    EXPECT_EQ(error.code, ErrorCode::invalid_request);
    EXPECT_EQ(error.path, c.path) << error.message;
    EXPECT_FALSE(error.message.empty());
  }
  EXPECT_EQ(triangle_count(SphereMesh{1.0, 2, 8}), 0u);
}

TEST(Mesh, TooManyVerticesIsAnErrorNotAnOverflow) {
  // Each count is within its bound, but (2^20 + 1)^2 vertices cannot be indexed in 32 bits.
  const Error error = build_error(PlaneMesh{1.0, 1 << 20});
  EXPECT_EQ(error.code, ErrorCode::invalid_request);
  EXPECT_EQ(triangle_count(PlaneMesh{1.0, 1 << 20}), std::size_t(1) << 41);
}

TEST(Mesh, InlineTriangleInXyGetsPlusZNormals) {
  const InlineMesh tri{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {}};
  EXPECT_EQ(triangle_count(tri), 1u);
  const MeshData mesh = build_ok(tri);
  ASSERT_EQ(mesh.positions.size(), 3u);
  EXPECT_EQ(mesh.indices, (std::vector<std::uint32_t>{0, 1, 2}));
  for (const glm::dvec3& n : mesh.normals) EXPECT_EQ(n, glm::dvec3(0.0, 0.0, 1.0));
}

TEST(Mesh, InlineComputedNormalsAreAreaWeighted) {
  // Two triangles sharing vertex 0: a large one facing +z, a small one facing +x.
  const InlineMesh m{{0, 0, 0, 4, 0, 0, 0, 4, 0, 0, 1, 0, 0, 0, 1}, {}, {0, 1, 2, 0, 3, 4}};
  const MeshData mesh = build_ok(m);
  const glm::dvec3 expected = glm::normalize(glm::dvec3(1.0, 0.0, 16.0));
  EXPECT_NEAR(glm::length(mesh.normals[0] - expected), 0.0, 1e-15);
  EXPECT_EQ(mesh.normals[1], glm::dvec3(0.0, 0.0, 1.0));
  EXPECT_EQ(mesh.normals[3], glm::dvec3(1.0, 0.0, 0.0));
}

TEST(Mesh, InlineGivenNormalsAreKeptOrNormalised) {
  const InlineMesh m{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 0, 0, 2, 0.6, 0, 0.8}, {}};
  const MeshData mesh = build_ok(m);
  EXPECT_EQ(mesh.normals[0], glm::dvec3(0.0, 0.0, 1.0));
  EXPECT_EQ(mesh.normals[1], glm::dvec3(0.0, 0.0, 1.0));
  EXPECT_NEAR(glm::length(mesh.normals[2] - glm::dvec3(0.6, 0.0, 0.8)), 0.0, 1e-15);
}

TEST(Mesh, InlineZeroNormalsAreRepairedFromFaces) {
  const InlineMesh m{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 0, 1, 0, 0, 0, 0, 0}, {}};
  const MeshData mesh = build_ok(m);
  EXPECT_EQ(mesh.normals[0], glm::dvec3(0.0, 0.0, 1.0));
  EXPECT_EQ(mesh.normals[1], glm::dvec3(1.0, 0.0, 0.0));  // given and unit: kept
  EXPECT_EQ(mesh.normals[2], glm::dvec3(0.0, 0.0, 1.0));
}

TEST(Mesh, DegenerateTriangleKeepsZeroNormal) {
  // Collinear points: no face normal to take, so the normals stay zero.
  const MeshData mesh = build_ok(InlineMesh{{0, 0, 0, 1, 1, 1, 2, 2, 2}, {}, {}});
  for (const glm::dvec3& n : mesh.normals) EXPECT_EQ(n, glm::dvec3(0.0));
}

TEST(Mesh, RepairNormalsHandlesNonFiniteAndExtremeScales) {
  MeshData mesh;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double s : {1e-300, 1e300}) {
    mesh.positions = {{0, 0, 0}, {s, 0, 0}, {0, s, 0}};
    mesh.normals = {{nan, 0, 0}, {0, 0, 0}, {0, 0, 3 * s}};
    mesh.indices = {0, 1, 2};
    repair_normals(mesh);
    for (const glm::dvec3& n : mesh.normals) EXPECT_EQ(n, glm::dvec3(0.0, 0.0, 1.0)) << s;
  }
}

TEST(Mesh, InlineIndexOutOfRangeNamesTheIndex) {
  InlineMesh m;
  m.positions.assign(8 * 3, 0.0);
  m.indices = {0, 1, 2, 3, 4, 5, 6, 12, 7};
  const Error error = build_error(m);
  EXPECT_EQ(error.code, ErrorCode::invalid_request);
  EXPECT_EQ(error.path, "/indices/7");
  EXPECT_EQ(error.message, "index 12 at /indices/7 is out of range: the mesh has 8 vertices");
}

TEST(Mesh, InlineArrayErrorsHavePaths) {
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    InlineMesh mesh;
    const char* path;
  };
  const Case cases[] = {
      {{{}, {}, {}}, "/positions"},
      {{{0, 0, 0, 1}, {}, {}}, "/positions"},
      {{{0, 0, 0, 1, 0, 0}, {}, {}}, "/positions"},  // 2 vertices, no indices
      {{{0, 0, 0, 1, 0, inf, 0, 1, 0}, {}, {}}, "/positions/5"},
      {{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1}, {}}, "/normals"},
      {{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 0, 0, 1, 0, 0, inf}, {}}, "/normals/8"},
      {{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {0, 1}}, "/indices"},
  };
  for (const Case& c : cases) {
    const Error error = build_error(c.mesh);
    EXPECT_EQ(error.code, ErrorCode::invalid_request);
    EXPECT_EQ(error.path, c.path) << error.message;
  }
}

TEST(Mesh, ContentHashIsEqualForEqualSourcesAndDiffersOtherwise) {
  EXPECT_EQ(content_hash(SphereMesh{}), content_hash(SphereMesh{}));
  EXPECT_EQ(content_hash(TorusMesh{}), content_hash(TorusMesh{}));
  EXPECT_EQ(content_hash(InlineMesh{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {0, 1, 2}}),
            content_hash(InlineMesh{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {0, 1, 2}}));
  EXPECT_EQ(content_hash(CubeMesh{0.0 + 1.0}), content_hash(CubeMesh{1.0}));

  const std::vector<MeshSource> distinct = {
      SphereMesh{},
      SphereMesh{1.0, 64, 31},
      SphereMesh{1.0, 63, 32},
      SphereMesh{1.5, 64, 32},
      CubeMesh{1.0},
      CubeMesh{2.0},
      PlaneMesh{1.0, 1},  // same numbers as CubeMesh{1.0} plus one: the type must count
      PlaneMesh{2.0, 1},
      PlaneMesh{2.0, 2},
      TorusMesh{},
      TorusMesh{1.0, 0.3, 48, 24},
      TorusMesh{1.0, 0.25, 48, 23},
      InlineMesh{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {}},
      InlineMesh{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {0, 1, 2}},
      InlineMesh{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {0, 2, 1}},
      InlineMesh{{0, 0, 0, 1, 0, 0, 0, 1, 1}, {}, {}},
      InlineMesh{{0, 0, 0, 1, 0, 0}, {0, 1, 0}, {}},  // arrays split differently
      InlineMesh{{0, 0, 0}, {1, 0, 0, 0, 1, 0}, {}},
  };
  for (std::size_t i = 0; i < distinct.size(); ++i)
    for (std::size_t j = i + 1; j < distinct.size(); ++j)
      EXPECT_NE(content_hash(distinct[i]), content_hash(distinct[j])) << i << " vs " << j;
}

}  // namespace
}  // namespace shadepipe

namespace shadepipe {
namespace {

InlineMesh with_topology(std::vector<double> positions, std::vector<std::uint32_t> indices,
                         Topology topology) {
  InlineMesh m;
  m.positions = std::move(positions);
  m.indices = std::move(indices);
  m.topology = topology;
  return m;
}

const std::vector<double> kSquare{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};

TEST(MeshTopology, LinesPointsLoopsAndStripsBuildTheirElements) {
  const MeshData lines = build_ok(with_topology(kSquare, {}, Topology::lines));
  EXPECT_EQ(lines.topology, Topology::lines);
  EXPECT_EQ(lines.indices, (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(lines.primitive_count(), 2u);
  EXPECT_EQ(lines.triangle_count(), 0u);

  const MeshData loop = build_ok(with_topology(kSquare, {}, Topology::line_loop));
  EXPECT_EQ(loop.topology, Topology::lines);
  EXPECT_EQ(loop.indices, (std::vector<std::uint32_t>{0, 1, 1, 2, 2, 3, 3, 0}));
  EXPECT_EQ(triangle_count(with_topology(kSquare, {}, Topology::line_loop)), 4u);

  const MeshData strip = build_ok(with_topology(kSquare, {3, 1, 2}, Topology::line_strip));
  EXPECT_EQ(strip.indices, (std::vector<std::uint32_t>{3, 1, 1, 2}));
  EXPECT_EQ(triangle_count(with_topology(kSquare, {3, 1, 2}, Topology::line_strip)), 2u);

  const MeshData points = build_ok(with_topology(kSquare, {2}, Topology::points));
  EXPECT_EQ(points.topology, Topology::points);
  EXPECT_EQ(points.indices, (std::vector<std::uint32_t>{2}));
  EXPECT_EQ(points.primitive_count(), 1u);
  // No faces to take normals from: they stay zero (the shaders face them to the viewer).
  for (const glm::dvec3& n : points.normals) EXPECT_EQ(n, glm::dvec3(0.0));
}

TEST(MeshTopology, CountsThatFormNoPrimitiveAreErrorsWithPaths) {
  Error e = build_error(with_topology({0, 0, 0, 1, 0, 0, 1, 1, 0}, {}, Topology::lines));
  EXPECT_EQ(e.path, "/positions");
  EXPECT_EQ(e.message,
            "without indices every 2 vertices form a line, but the mesh has 3 vertices: add "
            "indices or complete the last line");
  e = build_error(with_topology(kSquare, {0, 1, 2}, Topology::lines));
  EXPECT_EQ(e.path, "/indices");
  EXPECT_EQ(e.message, "indices has 3 entries, which is not a multiple of 2 (2 per line)");
  e = build_error(with_topology(kSquare, {1}, Topology::line_strip));
  EXPECT_EQ(e.path, "/indices");
  EXPECT_EQ(e.message, "a line_strip needs at least 2 indices, but the mesh has 1");
  e = build_error(with_topology(kSquare, {4}, Topology::points));
  EXPECT_EQ(e.path, "/indices/0");
}

TEST(MeshTopology, ColoursAndTexcoordsAreCarriedPerVertex) {
  InlineMesh m{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {}};
  m.colors = {1, 0, 0, 1, 0, 1, 0, 0.5, 0, 0, 1, 0};
  m.texcoords = {0, 0, 1, 0, 0, 1};
  const MeshData mesh = build_ok(m);
  ASSERT_EQ(mesh.colors.size(), 3u);
  EXPECT_EQ(mesh.colors[1], glm::dvec4(0.0, 1.0, 0.0, 0.5));
  ASSERT_EQ(mesh.texcoords.size(), 3u);
  EXPECT_EQ(mesh.texcoords[2], glm::dvec2(0.0, 1.0));
  EXPECT_NE(content_hash(m), content_hash(InlineMesh{m.positions, {}, {}}));
}

TEST(MeshTopology, BadColoursAndTexcoordsNameTheirElement) {
  InlineMesh m{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {}};
  m.colors = {1, 0, 0, 1, 0, 1, 0, 1};
  Error e = build_error(m);
  EXPECT_EQ(e.path, "/colors");
  EXPECT_EQ(e.message,
            "colors has 8 numbers but the mesh has 3 vertices: give 4 (r, g, b, a) per vertex, or "
            "none");
  m.colors = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1.5, 1};
  e = build_error(m);
  EXPECT_EQ(e.path, "/colors/10");
  m.colors.clear();
  m.texcoords = {0, 0, 1, 0, 0, std::numeric_limits<double>::infinity()};
  e = build_error(m);
  EXPECT_EQ(e.path, "/texcoords/5");
  EXPECT_EQ(e.message, "texcoords[5] is not a finite number");
}

}  // namespace
}  // namespace shadepipe
