#include "renderer/hidden_faces.hpp"

#include <algorithm>
#include <cmath>

namespace shadepipe::detail {

bool is_closed(const std::vector<std::uint32_t>& same_position,
               const std::vector<std::uint32_t>& indices) {
  if (indices.empty() || indices.size() % 3 != 0) return false;
  const std::size_t nv = same_position.size();
  std::vector<std::uint32_t> corners(indices.size());
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] >= nv || same_position[indices[i]] >= nv) return false;
    corners[i] = same_position[indices[i]];
  }
  // Each directed edge a -> b once, and b -> a once: the edges leaving each vertex, grouped
  // by vertex (compressed rows).
  std::vector<std::uint32_t> first(nv + 1, 0);
  for (std::size_t t = 0; t < corners.size(); t += 3) {
    const std::uint32_t* c = &corners[t];
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) return false;
    for (int k = 0; k < 3; ++k) ++first[c[k] + 1];
  }
  for (std::size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
  std::vector<std::uint32_t> to(corners.size());
  for (std::size_t t = 0; t < corners.size(); t += 3)
    for (int k = 0; k < 3; ++k)
      to[fill[corners[t + std::size_t(k)]]++] = corners[t + std::size_t((k + 1) % 3)];
  auto count = [&](std::uint32_t from, std::uint32_t target) {
    return std::count(to.begin() + first[from], to.begin() + first[from + 1], target);
  };
  for (std::uint32_t a = 0; a < nv; ++a)
    for (std::uint32_t e = first[a]; e < first[a + 1]; ++e)
      if (count(a, to[e]) != 1 || count(to[e], a) != 1) return false;
  return true;
}

std::optional<std::vector<std::uint32_t>> visible_triangles(const CullMesh& mesh,
                                                            const CullView& view) {
  const std::size_t nv = mesh.same_position.size();
  const std::size_t nt = mesh.indices.size() / 3;
  if (mesh.stride < 3 || mesh.vertices.size() < nv * mesh.stride || mesh.indices.size() % 3 != 0)
    return std::nullopt;
  for (std::uint32_t i : mesh.indices)
    if (i >= nv || mesh.same_position[i] >= nv) return std::nullopt;
  auto vertex = [&](std::size_t t, std::size_t k) { return mesh.indices[3 * t + k]; };
  const glm::dmat4 clip_from_object = view.projection * view.model_view;
  // ndc z = (A z + B) / (C z + D) of eye z: its slope gives the eye-space depth step.
  const double A = view.projection[2][2], B = view.projection[3][2];
  const double C = view.projection[2][3], D = view.projection[3][3];
  const double ndc_step = std::ldexp(1.0, 1 - view.depth_bits);
  std::vector<glm::vec2> screen(nv);
  glm::dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  double coarsest = 0.0;  // the largest eye-space depth step at a vertex
  for (std::size_t i = 0; i < nv; ++i) {
    const float* f = &mesh.vertices[i * mesh.stride];
    const glm::dvec4 p(f[0], f[1], f[2], 1.0);
    const glm::dvec4 clip = clip_from_object * p;
    // Inside the near and far planes with a margin, in front of the eye, and within four
    // viewports of the screen (no clipping of any triangle but against the sides).
    const double w = clip.w;
    if (!(w > 0.0) || !(std::abs(clip.z) < w * (1.0 - 1e-6)) || !(std::abs(clip.x) < 4.0 * w) ||
        !(std::abs(clip.y) < 4.0 * w))
      return std::nullopt;
    const glm::dvec3 eye = glm::dvec3(view.model_view * p);
    lo = glm::min(lo, eye);
    hi = glm::max(hi, eye);
    const double denom = C * eye.z + D;
    const double slope = std::abs((A * D - B * C) / (denom * denom));
    if (!(slope > 0.0)) return std::nullopt;
    coarsest = std::max(coarsest, ndc_step / slope);
    screen[i] = {static_cast<float>((clip.x / w + 1.0) * 0.5 * view.width),
                 static_cast<float>((clip.y / w + 1.0) * 0.5 * view.height)};
  }
  const glm::dvec3 extent = hi - lo;
  const double size = std::max({extent.x, extent.y, extent.z});
  if (!(coarsest <= 1e-3 * size)) return std::nullopt;

  // An outward face of a mirrored object winds the other way on screen.
  const double facing = glm::determinant(glm::dmat3(view.model_view)) < 0.0 ? -1.0 : 1.0;
  // Generous against the float transform and the rasteriser's 1/256 pixel snapping.
  const double slack = 1.0 / 64.0 + 1e-6 * std::max(view.width, view.height);
  std::vector<std::uint8_t> keep(nt, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    const glm::dvec2 a(screen[vertex(t, 0)]);
    const glm::dvec2 b(screen[vertex(t, 1)]);
    const glm::dvec2 c(screen[vertex(t, 2)]);
    const glm::dvec2 ab = b - a, ac = c - a, bc = c - b;
    const double area = facing * (ab.x * ac.y - ac.x * ab.y);
    const double doubt = 2.0 * slack * (glm::length(ab) + glm::length(ac) + glm::length(bc));
    keep[t] = area >= -doubt ? 1 : 0;  // facing the eye, edge-on, or too close to tell
  }
  // Two rings of neighbours (by shared position) around every kept triangle are kept too.
  auto corner = [&](std::size_t t, std::size_t k) { return mesh.same_position[vertex(t, k)]; };
  std::vector<std::uint8_t> touched(nv);
  for (int ring = 0; ring < 2; ++ring) {
    std::fill(touched.begin(), touched.end(), std::uint8_t{0});
    for (std::size_t t = 0; t < nt; ++t)
      if (keep[t])
        for (std::size_t k = 0; k < 3; ++k) touched[corner(t, k)] = 1;
    for (std::size_t t = 0; t < nt; ++t)
      if (!keep[t] && (touched[corner(t, 0)] || touched[corner(t, 1)] || touched[corner(t, 2)]))
        keep[t] = 1;
  }
  std::vector<std::uint32_t> visible;
  visible.reserve(3 * static_cast<std::size_t>(std::count(keep.begin(), keep.end(), 1)));
  for (std::size_t t = 0; t < nt; ++t)
    if (keep[t])
      for (std::size_t k = 0; k < 3; ++k)
        visible.push_back(mesh.deindexed ? std::uint32_t(3 * t + k) : vertex(t, k));
  return visible;
}

}  // namespace shadepipe::detail
