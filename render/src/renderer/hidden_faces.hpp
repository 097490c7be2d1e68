// Hidden back faces of closed meshes, found on the CPU per frame so that the GPU never
// rasterises them. On llvmpipe, a triangle costs its rasterisation and shading whether or
// not the depth test later rejects every sample (under MSAA the fragment shader runs for
// each covered pixel before the per-sample depth results are used), so the far half of a
// sphere costs as much as the near half: S2 draws in 253 ms with it, 103 ms without.
//
// GL's own back-face culling is not exact enough: at the silhouette, samples exist that
// only a back face covers (S2 loses 8 of them, up to 48 levels), and the reference renderer
// draws them. So only back faces well inside the far side are left out: a triangle goes
// when it faces away by more than the rounding of its vertices' positions allows AND no
// triangle within two rings of shared vertices faces the eye or is close to edge-on. The
// silhouette's neighbourhood is drawn as before, in the same order.
//
// Why the rest is hidden: a closed, consistently oriented surface seen from outside is
// entered before it is left along every ray, so the first hit faces the eye; a back face
// is behind a front face of the same mesh at every sample, at a depth far enough away (away
// from the silhouette) that the depth test is not a tie. That needs the whole mesh inside
// the near and far planes (a cut mesh shows its inside) and a depth buffer fine enough to
// separate the two sides, both checked per frame.
#pragma once

#include <glm/glm.hpp>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace shadepipe::detail {

/// A closed mesh as the GPU draws it.
struct CullMesh {
  /// The positions exactly as uploaded: the first three floats of every `stride` floats.
  std::vector<float> vertices;
  std::size_t stride = 3;
  /// MeshData::same_position: for every vertex, the first vertex at its position.
  std::vector<std::uint32_t> same_position;
  std::vector<std::uint32_t> indices;  ///< three vertices per triangle
  /// The GL vertex of corner k of triangle t is 3t + k (the flat layout, whose vertices
  /// are the triangles' own); otherwise it is indices[3t + k].
  bool deindexed = false;
};

/// Whether the triangles form a closed, consistently oriented surface once vertices at the
/// same position are one: every edge used exactly twice, once in each direction, and no
/// triangle with two equal corners. The primitives the renderer culls are closed by
/// construction; the unit tests hold them to this.
bool is_closed(const std::vector<std::uint32_t>& same_position,
               const std::vector<std::uint32_t>& indices);

struct CullView {
  glm::dmat4 model_view{1.0};
  glm::dmat4 projection{1.0};
  int width = 0, height = 0;
  /// Depth buffer bits (24): how finely the two sides of the mesh must be separable.
  int depth_bits = 24;
};

/// The GL indices of the triangles of a closed outward-facing mesh that are not surely
/// hidden in this view, in their order; nullopt when the view allows no culling: a vertex
/// outside the near or far plane, behind the eye or beyond four viewports aside, or a depth
/// step at the mesh coarser than 1/1000 of its size (or a malformed mesh).
std::optional<std::vector<std::uint32_t>> visible_triangles(const CullMesh& mesh,
                                                            const CullView& view);

}  // namespace shadepipe::detail
