// Triangle meshes built from a MeshSource: the one place where primitives are tessellated
// and missing or zero-length normals are computed, shared by the GL renderer, the float64
// reference renderer and the tests.
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe {

/// An indexed mesh in object space, double precision: triangles, or (inline meshes only)
/// lines or points.
struct MeshData {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;     ///< one per position, unit length or zero (degenerate)
  std::vector<std::uint32_t> indices;  ///< 3 per triangle, 2 per line, 1 per point
  /// triangles, lines or points: loops and strips are expanded to lines when built.
  Topology topology = Topology::triangles;
  std::vector<glm::dvec4> colors;     ///< empty, or one RGBA per position
  std::vector<glm::dvec2> texcoords;  ///< empty, or one (u, v) per position
  /// Closed primitives (the tessellated sphere, the cube, the torus): for every vertex, the
  /// first vertex at exactly the same position (itself when it is the first), so that the
  /// triangles on both sides of a seam, around a pole or at a cube's corner are known to
  /// meet. Empty for the plane and inline meshes, which are not known to be closed.
  std::vector<std::uint32_t> same_position;

  /// Triangles; 0 for lines and points.
  std::size_t triangle_count() const {
    return topology == Topology::triangles ? indices.size() / 3 : 0;
  }
  /// Triangles, lines or points, whichever the topology makes.
  std::size_t primitive_count() const {
    return indices.size() / (topology == Topology::triangles ? 3
                             : topology == Topology::lines   ? 2
                                                             : 1);
  }
};

/// Upper bound on slices, stacks and subdivisions, so that counts cannot overflow. A
/// primitive must also stay within 2^32 - 1 vertices (32-bit indices).
inline constexpr int kMaxTessellation = 1 << 20;

/// Tessellates a primitive or validates and completes an inline mesh. Fails (with a path
/// relative to the mesh, e.g. "/indices/7") on out-of-range indices, ragged arrays or
/// tessellation parameters out of range.
Result<MeshData> build_mesh(const MeshSource& source);

/// Number of triangles build_mesh would produce, without building (for limits). 0 for a
/// primitive whose tessellation counts are out of range; for an inline mesh, the count its
/// arrays imply (build_mesh may still reject it), where each line or point counts as one.
std::size_t triangle_count(const MeshSource& source);

/// Replaces every zero-length or non-finite normal by the area-weighted average of the
/// normals of the faces around the vertex; vertices whose faces are all degenerate keep a
/// zero normal (the shaders then face them towards the viewer). Non-unit normals are
/// normalised.
void repair_normals(MeshData& mesh);

/// A 64-bit content hash of the source (for caches): equal sources hash equal.
std::uint64_t content_hash(const MeshSource& source);

}  // namespace shadepipe
