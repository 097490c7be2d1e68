// Tessellation of the built-in primitives and completion of inline meshes.
//
// Conventions every renderer relies on: triangles are counter-clockwise seen from the side
// their normals point to (front faces outward on closed shapes), normals are unit length or
// exactly zero, and seams are duplicated vertices with bit-identical positions (angles for
// the last column reuse the first column's sines and cosines), so no crack opens between
// the first and last slice.
//
// Face normals are accumulated from positions scaled by a power of two chosen from the
// mesh's largest coordinate. The scale is exact, keeps the area weighting, and stops cross
// products of very large meshes from overflowing (or of very small ones from underflowing
// to zero), so no infinity or NaN can come out of repair_normals.
#include <shadepipe/mesh.hpp>

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>

namespace shadepipe {
namespace {

constexpr std::uint64_t kMaxVertices = std::numeric_limits<std::uint32_t>::max();

Error invalid(std::string message, std::string path) {
  return make_error(ErrorCode::invalid_request, std::move(message), std::move(path));
}

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// Unit vector along v, or zero when v is zero or not finite. Scales by a power of two first
/// so that neither tiny nor huge components lose the direction.
glm::dvec3 safe_normalize(glm::dvec3 v) {
  if (!finite(v)) return glm::dvec3(0.0);
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  if (m == 0.0) return glm::dvec3(0.0);
  const int e = std::ilogb(m);
  v = glm::dvec3(std::ldexp(v.x, -e), std::ldexp(v.y, -e), std::ldexp(v.z, -e));
  return v / std::sqrt(glm::dot(v, v));
}

/// Checks a tessellation count against [lo, kMaxTessellation].
Status check_count(int value, int lo, const char* name) {
  if (value >= lo && value <= kMaxTessellation) return Ok{};
  return invalid(std::string(name) + " is " + std::to_string(value) + ": it must be between " +
                     std::to_string(lo) + " and " + std::to_string(kMaxTessellation),
                 std::string("/") + name);
}

/// Checks that a size is a finite number above zero.
Status check_positive(double value, const char* name) {
  if (value > 0.0 && std::isfinite(value)) return Ok{};
  return invalid(
      std::string(name) + " must be a finite number above 0 (it is " + std::to_string(value) + ")",
      std::string("/") + name);
}

Status check_vertex_count(std::uint64_t count) {
  if (count <= kMaxVertices) return Ok{};
  return invalid("the tessellation gives " + std::to_string(count) +
                     " vertices, more than the 4294967295 a mesh can index: lower it",
                 "");
}

/// Sines and cosines of 2 pi k / n for k = 0..n, the last equal to the first (seam).
void circle_table(int n, std::vector<double>& s, std::vector<double>& c) {
  s.resize(std::size_t(n) + 1);
  c.resize(std::size_t(n) + 1);
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * k / n;
    s[std::size_t(k)] = std::sin(a);
    c[std::size_t(k)] = std::cos(a);
  }
  s[std::size_t(n)] = s[0];
  c[std::size_t(n)] = c[0];
}

/// Appends the two triangles (a, b, c) and (a, c, d) of a quad given counter-clockwise.
void push_quad(std::vector<std::uint32_t>& idx, std::uint32_t a, std::uint32_t b, std::uint32_t c,
               std::uint32_t d) {
  idx.insert(idx.end(), {a, b, c, a, c, d});
}

std::size_t count_of(const SphereMesh& s) {
  if (s.slices < 3 || s.stacks < 2 || s.slices > kMaxTessellation || s.stacks > kMaxTessellation)
    return 0;
  return std::size_t(s.slices) * std::size_t(s.stacks - 1) * 2;
}
std::size_t count_of(const CubeMesh&) {
  return 12;
}
std::size_t count_of(const PlaneMesh& p) {
  if (p.subdivisions < 1 || p.subdivisions > kMaxTessellation) return 0;
  return std::size_t(p.subdivisions) * std::size_t(p.subdivisions) * 2;
}
std::size_t count_of(const TorusMesh& t) {
  if (t.slices < 3 || t.stacks < 3 || t.slices > kMaxTessellation || t.stacks > kMaxTessellation)
    return 0;
  return std::size_t(t.slices) * std::size_t(t.stacks) * 2;
}
/// Triangles, or for lines and points the primitives they form (each counts as one).
std::size_t count_of(const InlineMesh& m) {
  const std::size_t given = m.indices.empty() ? m.positions.size() / 3 : m.indices.size();
  switch (m.topology) {
    case Topology::triangles:
      return given / 3;
    case Topology::lines:
      return given / 2;
    case Topology::points:
      return given;
    case Topology::line_strip:
      return given > 0 ? given - 1 : 0;
    case Topology::line_loop:
      return given > 2 ? given : given > 0 ? given - 1 : 0;
  }
  return 0;
}

Result<MeshData> build(const SphereMesh& s) {
  if (auto st = check_positive(s.radius, "radius"); !st) return st.error();
  if (auto st = check_count(s.slices, 3, "slices"); !st) return st.error();
  if (auto st = check_count(s.stacks, 2, "stacks"); !st) return st.error();
  const auto cols = std::uint64_t(s.slices) + 1;
  const auto rings = std::uint64_t(s.stacks) + 1;
  if (auto st = check_vertex_count(cols * rings); !st) return st.error();

  std::vector<double> sin_phi, cos_phi;
  circle_table(s.slices, sin_phi, cos_phi);
  MeshData mesh;
  mesh.positions.reserve(cols * rings);
  mesh.normals.reserve(cols * rings);
  for (int i = 0; i <= s.stacks; ++i) {
    // theta from 0 (north pole, +y) to pi (south pole); exact at the poles.
    const double theta = std::numbers::pi * i / s.stacks;
    const double sin_t = (i == 0 || i == s.stacks) ? 0.0 : std::sin(theta);
    const double cos_t = i == 0 ? 1.0 : i == s.stacks ? -1.0 : std::cos(theta);
    for (int j = 0; j <= s.slices; ++j) {
      const glm::dvec3 dir(sin_t * sin_phi[std::size_t(j)], cos_t, sin_t * cos_phi[std::size_t(j)]);
      const glm::dvec3 p = dir * s.radius;
      mesh.positions.push_back(p);
      mesh.normals.push_back(p / s.radius);
    }
  }
  // Ring i lies above ring i + 1 and phi grows towards +x from +z, so (upper left, lower
  // left, lower right, upper right) is counter-clockwise seen from outside.
  mesh.indices.reserve(count_of(s) * 3);
  const auto v = [&](int i, int j) { return std::uint32_t(std::uint64_t(i) * cols + j); };
  for (int i = 0; i < s.stacks; ++i) {
    for (int j = 0; j < s.slices; ++j) {
      const std::uint32_t a = v(i, j), b = v(i + 1, j), c = v(i + 1, j + 1), d = v(i, j + 1);
      if (i != 0) mesh.indices.insert(mesh.indices.end(), {a, c, d});             // not at +y
      if (i != s.stacks - 1) mesh.indices.insert(mesh.indices.end(), {a, b, c});  // not at -y
    }
  }
  // The poles are one point each; the last column is the first one again (the seam).
  mesh.same_position.reserve(cols * rings);
  for (int i = 0; i <= s.stacks; ++i)
    for (int j = 0; j <= s.slices; ++j)
      mesh.same_position.push_back(i == 0 || i == s.stacks || j == s.slices ? v(i, 0) : v(i, j));
  return mesh;
}

Result<MeshData> build(const CubeMesh& cube) {
  if (auto st = check_positive(cube.size, "size"); !st) return st.error();
  const double h = cube.size / 2.0;
  struct Face {
    glm::dvec3 n, u, v;  // u x v == n, so (-u-v, +u-v, +u+v, -u+v) is CCW seen from n
  };
  const glm::dvec3 x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  const Face faces[6] = {{x, y, z}, {-x, z, y}, {y, z, x}, {-y, x, z}, {z, x, y}, {-z, y, x}};
  MeshData mesh;
  mesh.positions.reserve(24);
  mesh.normals.reserve(24);
  mesh.indices.reserve(36);
  for (const Face& f : faces) {
    const auto base = std::uint32_t(mesh.positions.size());
    const glm::dvec3 corners[4] = {-f.u - f.v, f.u - f.v, f.u + f.v, -f.u + f.v};
    for (const glm::dvec3& c : corners) {
      mesh.positions.push_back((f.n + c) * h);
      mesh.normals.push_back(f.n);
    }
    push_quad(mesh.indices, base, base + 1, base + 2, base + 3);
  }
  // Each corner of the cube is a corner of three faces.
  for (std::uint32_t i = 0; i < mesh.positions.size(); ++i) {
    std::uint32_t first = 0;
    while (mesh.positions[first] != mesh.positions[i]) ++first;
    mesh.same_position.push_back(first);
  }
  return mesh;
}

Result<MeshData> build(const PlaneMesh& plane) {
  if (auto st = check_positive(plane.size, "size"); !st) return st.error();
  if (auto st = check_count(plane.subdivisions, 1, "subdivisions"); !st) return st.error();
  const int n = plane.subdivisions;
  const auto cols = std::uint64_t(n) + 1;
  if (auto st = check_vertex_count(cols * cols); !st) return st.error();
  MeshData mesh;
  mesh.positions.reserve(cols * cols);
  for (int i = 0; i <= n; ++i) {
    const double zc = plane.size * (double(i) / n - 0.5);
    for (int j = 0; j <= n; ++j)
      mesh.positions.emplace_back(plane.size * (double(j) / n - 0.5), 0.0, zc);
  }
  mesh.normals.assign(mesh.positions.size(), glm::dvec3(0.0, 1.0, 0.0));
  // x grows with j, z with i: seen from +y, (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1) is CCW.
  mesh.indices.reserve(count_of(plane) * 3);
  const auto v = [&](int i, int j) { return std::uint32_t(std::uint64_t(i) * cols + j); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      push_quad(mesh.indices, v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
  return mesh;
}

Result<MeshData> build(const TorusMesh& t) {
  if (auto st = check_positive(t.minor_radius, "minor_radius"); !st) return st.error();
  if (!(t.major_radius > t.minor_radius) || !std::isfinite(t.major_radius))
    return invalid("major_radius (" + std::to_string(t.major_radius) +
                       ") must be a finite number above minor_radius (" +
                       std::to_string(t.minor_radius) + ")",
                   "/major_radius");
  if (auto st = check_count(t.slices, 3, "slices"); !st) return st.error();
  if (auto st = check_count(t.stacks, 3, "stacks"); !st) return st.error();
  const auto cols = std::uint64_t(t.stacks) + 1;
  const auto rings = std::uint64_t(t.slices) + 1;
  if (auto st = check_vertex_count(cols * rings); !st) return st.error();

  std::vector<double> sin_phi, cos_phi, sin_theta, cos_theta;
  circle_table(t.slices, sin_phi, cos_phi);
  circle_table(t.stacks, sin_theta, cos_theta);
  MeshData mesh;
  mesh.positions.reserve(cols * rings);
  mesh.normals.reserve(cols * rings);
  for (int i = 0; i <= t.slices; ++i) {  // phi: around z
    const double cp = cos_phi[std::size_t(i)], sp = sin_phi[std::size_t(i)];
    for (int j = 0; j <= t.stacks; ++j) {  // theta: around the tube, 0 on the outer equator
      const double ct = cos_theta[std::size_t(j)], st = sin_theta[std::size_t(j)];
      const glm::dvec3 n(ct * cp, ct * sp, st);
      const double ring = t.major_radius + t.minor_radius * ct;
      mesh.positions.emplace_back(ring * cp, ring * sp, t.minor_radius * st);
      mesh.normals.push_back(n);
    }
  }
  // d/dphi x d/dtheta points outward, so (i,j) -> (i+1,j) -> (i+1,j+1) -> (i,j+1) is CCW.
  mesh.indices.reserve(count_of(t) * 3);
  const auto v = [&](int i, int j) { return std::uint32_t(std::uint64_t(i) * cols + j); };
  for (int i = 0; i < t.slices; ++i)
    for (int j = 0; j < t.stacks; ++j)
      push_quad(mesh.indices, v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
  // The last ring and the last column around the tube are the first ones again.
  mesh.same_position.reserve(cols * rings);
  for (int i = 0; i <= t.slices; ++i)
    for (int j = 0; j <= t.stacks; ++j)
      mesh.same_position.push_back(v(i == t.slices ? 0 : i, j == t.stacks ? 0 : j));
  return mesh;
}

/// First index of a non-finite number in values, or values.size().
std::size_t first_non_finite(const std::vector<double>& values) {
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k])) return k;
  return values.size();
}

/// Vertices (or indices) per primitive of a topology; loops and strips take any count >= 2.
std::size_t per_primitive(Topology t) {
  switch (t) {
    case Topology::triangles:
      return 3;
    case Topology::lines:
      return 2;
    case Topology::points:
      return 1;
    case Topology::line_loop:
    case Topology::line_strip:
      break;
  }
  return 0;
}

const char* topology_name(Topology t) {
  switch (t) {
    case Topology::triangles:
      return "triangles";
    case Topology::points:
      return "points";
    case Topology::lines:
      return "lines";
    case Topology::line_loop:
      return "line_loop";
    case Topology::line_strip:
      return "line_strip";
  }
  return "?";
}

/// Checks an optional per-vertex array of `per` numbers per vertex.
Status check_per_vertex(const std::vector<double>& values, std::size_t vertices, std::size_t per,
                        const std::string& field, const char* what, bool unit_range) {
  if (values.empty()) return Ok{};
  if (values.size() != vertices * per)
    return invalid(field + " has " + std::to_string(values.size()) + " numbers but the mesh has " +
                       std::to_string(vertices) + " vertices: give " + std::to_string(per) + " (" +
                       what + ") per vertex, or none",
                   "/" + field);
  if (const std::size_t k = first_non_finite(values); k != values.size())
    return invalid(field + "[" + std::to_string(k) + "] is not a finite number",
                   "/" + field + "/" + std::to_string(k));
  if (unit_range)
    for (std::size_t k = 0; k < values.size(); ++k)
      if (values[k] < 0.0 || values[k] > 1.0)
        return invalid(field + "[" + std::to_string(k) + "] is " + std::to_string(values[k]) +
                           ", outside [0, 1]",
                       "/" + field + "/" + std::to_string(k));
  return Ok{};
}

/// The mesh's element list as given (its indices, or 0..vertices-1), loops and strips
/// expanded to line pairs.
std::vector<std::uint32_t> elements_of(const InlineMesh& m, std::size_t vertices) {
  std::vector<std::uint32_t> given = m.indices;
  if (given.empty()) {
    given.resize(vertices);
    for (std::size_t i = 0; i < vertices; ++i) given[i] = std::uint32_t(i);
  }
  if (m.topology != Topology::line_loop && m.topology != Topology::line_strip) return given;
  std::vector<std::uint32_t> lines;
  lines.reserve(given.size() * 2);
  for (std::size_t i = 0; i + 1 < given.size(); ++i)
    lines.insert(lines.end(), {given[i], given[i + 1]});
  if (m.topology == Topology::line_loop && given.size() > 2)
    lines.insert(lines.end(), {given.back(), given.front()});
  return lines;
}

Result<MeshData> build(const InlineMesh& m) {
  const bool triangles = m.topology == Topology::triangles;
  if (m.positions.empty())
    return invalid(triangles ? "an inline mesh needs at least one triangle, but positions is empty"
                             : "an inline mesh needs at least one vertex, but positions is empty",
                   "/positions");
  if (m.positions.size() % 3 != 0)
    return invalid("positions has " + std::to_string(m.positions.size()) +
                       " numbers, which is not a multiple of 3 (x, y, z per vertex)",
                   "/positions");
  const std::size_t vertices = m.positions.size() / 3;
  if (vertices > kMaxVertices)
    return invalid("the mesh has " + std::to_string(vertices) +
                       " vertices, more than the 4294967295 indices can address",
                   "/positions");
  if (const std::size_t k = first_non_finite(m.positions); k != m.positions.size())
    return invalid("positions[" + std::to_string(k) + "] is not a finite number",
                   "/positions/" + std::to_string(k));
  if (!m.normals.empty()) {
    if (m.normals.size() != m.positions.size())
      return invalid("normals has " + std::to_string(m.normals.size()) +
                         " numbers but positions has " + std::to_string(m.positions.size()) +
                         ": give one normal per vertex, or none to compute them",
                     "/normals");
    if (const std::size_t k = first_non_finite(m.normals); k != m.normals.size())
      return invalid("normals[" + std::to_string(k) + "] is not a finite number",
                     "/normals/" + std::to_string(k));
  }
  if (auto st = check_per_vertex(m.colors, vertices, 4, "colors", "r, g, b, a", true); !st)
    return st.error();
  if (auto st = check_per_vertex(m.texcoords, vertices, 2, "texcoords", "u, v", false); !st)
    return st.error();
  const std::size_t per = per_primitive(m.topology);
  const std::size_t given = m.indices.empty() ? vertices : m.indices.size();
  if (per == 0 && given < 2)
    return invalid(std::string("a ") + topology_name(m.topology) + " needs at least 2 " +
                       (m.indices.empty() ? "vertices" : "indices") + ", but the mesh has " +
                       std::to_string(given),
                   m.indices.empty() ? "/positions" : "/indices");
  if (m.indices.empty()) {
    if (triangles && vertices % 3 != 0)
      return invalid("without indices every 3 vertices form a triangle, but the mesh has " +
                         std::to_string(vertices) + " vertices: add indices or complete the " +
                         "last triangle",
                     "/positions");
    if (m.topology == Topology::lines && vertices % 2 != 0)
      return invalid("without indices every 2 vertices form a line, but the mesh has " +
                         std::to_string(vertices) + " vertices: add indices or complete the " +
                         "last line",
                     "/positions");
  } else {
    if (per > 1 && m.indices.size() % per != 0)
      return invalid("indices has " + std::to_string(m.indices.size()) +
                         " entries, which is not a multiple of " + std::to_string(per) + " (" +
                         std::to_string(per) + " per " + (triangles ? "triangle" : "line") + ")",
                     "/indices");
    for (std::size_t k = 0; k < m.indices.size(); ++k)
      if (m.indices[k] >= vertices)
        return invalid("index " + std::to_string(m.indices[k]) + " at /indices/" +
                           std::to_string(k) + " is out of range: the mesh has " +
                           std::to_string(vertices) + " vertices",
                       "/indices/" + std::to_string(k));
  }

  MeshData mesh;
  mesh.topology = triangles                        ? Topology::triangles
                  : m.topology == Topology::points ? Topology::points
                                                   : Topology::lines;
  mesh.positions.resize(vertices);
  for (std::size_t i = 0; i < vertices; ++i)
    mesh.positions[i] =
        glm::dvec3(m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]);
  mesh.indices = elements_of(m, vertices);
  mesh.normals.assign(vertices, glm::dvec3(0.0));
  if (!m.normals.empty())
    for (std::size_t i = 0; i < vertices; ++i)
      mesh.normals[i] = glm::dvec3(m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]);
  if (!m.colors.empty()) {
    mesh.colors.resize(vertices);
    for (std::size_t i = 0; i < vertices; ++i)
      mesh.colors[i] = glm::dvec4(m.colors[4 * i], m.colors[4 * i + 1], m.colors[4 * i + 2],
                                  m.colors[4 * i + 3]);
  }
  if (!m.texcoords.empty()) {
    mesh.texcoords.resize(vertices);
    for (std::size_t i = 0; i < vertices; ++i)
      mesh.texcoords[i] = glm::dvec2(m.texcoords[2 * i], m.texcoords[2 * i + 1]);
  }
  if (triangles) {
    repair_normals(mesh);
  } else {
    // Lines and points have no faces to take a normal from: a missing one stays zero (the
    // shaders then face the vertex towards the viewer), a given one is made unit length.
    for (glm::dvec3& n : mesh.normals) n = safe_normalize(n);
  }
  return mesh;
}

/// Sums the unnormalised face normals (twice the area times the unit normal) of the
/// triangles around each vertex, in the power-of-two-scaled frame described atop the file.
std::vector<glm::dvec3> face_normal_sums(const MeshData& mesh) {
  double largest = 0.0;
  for (const glm::dvec3& p : mesh.positions)
    largest = std::max({largest, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  double scale = 1.0;
  if (largest > 0.0 && std::isfinite(largest))
    scale = std::ldexp(1.0, -std::max(std::ilogb(largest), -1022));

  std::vector<glm::dvec3> sums(mesh.positions.size(), glm::dvec3(0.0));
  const std::size_t n = mesh.positions.size();
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const std::uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
    assert(i0 < n && i1 < n && i2 < n && "MeshData index out of range");
    if (i0 >= n || i1 >= n || i2 >= n) continue;
    const glm::dvec3 p0 = mesh.positions[i0] * scale;
    const glm::dvec3 face =
        glm::cross(mesh.positions[i1] * scale - p0, mesh.positions[i2] * scale - p0);
    sums[i0] += face;
    sums[i1] += face;
    sums[i2] += face;
  }
  return sums;
}

/// A 64-bit streaming hash: a multiply-rotate round per word and a splitmix64 finaliser.
class Hasher {
 public:
  void add(std::uint64_t word) {
    h_ ^= word * 0x9e3779b97f4a7c15ull;
    h_ = std::rotl(h_, 31) * 0xbf58476d1ce4e5b9ull + 0x94d049bb133111ebull;
  }
  /// Hashes the value, not the bits: -0.0 and +0.0 hash the same.
  void add(double value) { add(std::bit_cast<std::uint64_t>(value == 0.0 ? 0.0 : value)); }
  void add(int value) { add(std::uint64_t(std::int64_t{value})); }
  void add(const std::vector<double>& values) {
    add(std::uint64_t(values.size()));
    for (double v : values) add(v);
  }
  void add(const std::vector<std::uint32_t>& values) {
    add(std::uint64_t(values.size()));
    std::size_t k = 0;
    for (; k + 1 < values.size(); k += 2) add(std::uint64_t(values[k]) << 32 | values[k + 1]);
    if (k < values.size()) add(std::uint64_t(values[k]));
  }
  std::uint64_t finish() const {
    std::uint64_t z = h_;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t h_ = 0x243f6a8885a308d3ull;
};

}  // namespace

Result<MeshData> build_mesh(const MeshSource& source) {
  return std::visit([](const auto& s) { return build(s); }, source);
}

std::size_t triangle_count(const MeshSource& source) {
  return std::visit([](const auto& s) { return count_of(s); }, source);
}

void repair_normals(MeshData& mesh) {
  assert(mesh.normals.size() == mesh.positions.size() && "one normal per position");
  mesh.normals.resize(mesh.positions.size(), glm::dvec3(0.0));
  const auto broken = [](const glm::dvec3& n) { return !finite(n) || n == glm::dvec3(0.0); };
  std::vector<glm::dvec3> sums;
  if (std::any_of(mesh.normals.begin(), mesh.normals.end(), broken)) sums = face_normal_sums(mesh);
  for (std::size_t i = 0; i < mesh.normals.size(); ++i) {
    glm::dvec3& n = mesh.normals[i];
    if (broken(n)) {
      n = safe_normalize(sums[i]);
    } else if (std::abs(glm::dot(n, n) - 1.0) > 1e-12) {
      n = safe_normalize(n);
    }
  }
}

std::uint64_t content_hash(const MeshSource& source) {
  Hasher h;
  h.add(std::uint64_t(source.index()));
  std::visit(
      [&h](const auto& s) {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, SphereMesh>) {
          h.add(s.radius);
          h.add(s.slices);
          h.add(s.stacks);
        } else if constexpr (std::is_same_v<T, CubeMesh>) {
          h.add(s.size);
        } else if constexpr (std::is_same_v<T, PlaneMesh>) {
          h.add(s.size);
          h.add(s.subdivisions);
        } else if constexpr (std::is_same_v<T, TorusMesh>) {
          h.add(s.major_radius);
          h.add(s.minor_radius);
          h.add(s.slices);
          h.add(s.stacks);
        } else {
          static_assert(std::is_same_v<T, InlineMesh>, "content_hash misses a MeshSource type");
          h.add(s.positions);
          h.add(s.normals);
          h.add(s.indices);
          h.add(std::uint64_t(s.topology));
          h.add(s.colors);
          h.add(s.texcoords);
        }
      },
      source);
  return h.finish();
}

}  // namespace shadepipe
