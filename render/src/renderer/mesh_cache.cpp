// The mesh cache (mesh_cache.hpp): building the three layouts from a MeshData, uploading
// them, and the hidden-face draw of a closed mesh. The cache is bounded by count: when it is
// full it is emptied, and the meshes the next draws need are built again.
#include "renderer/mesh_cache.hpp"

#include <string>
#include <vector>

#include "stopwatch.hpp"

namespace shadepipe::detail {

namespace {

/// The bound on meshes kept; past it the whole cache is dropped and rebuilt on demand.
constexpr std::size_t kMaxCachedMeshes = 256;

/// The vertex data of `m` in `layout`, as uploaded.
std::vector<float> layout_vertices(const MeshData& m, MeshLayout layout) {
  std::vector<float> vertices;
  if (layout == MeshLayout::custom) {
    vertices.reserve(m.positions.size() * 8);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.positions[i][k]));
      vertices.push_back(1.0f);
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.normals[i][k]));
      vertices.push_back(0.0f);
    }
  } else if (layout == MeshLayout::smooth) {
    vertices.reserve(m.positions.size() * 6);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.positions[i][k]));
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.normals[i][k]));
    }
  } else {
    // De-indexed: every vertex of a triangle carries the triangle's face normal and
    // centroid, so the vertex stage computes one intensity per triangle.
    vertices.reserve(m.indices.size() * 9);
    for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
      const glm::dvec3& a = m.positions[m.indices[t]];
      const glm::dvec3& b = m.positions[m.indices[t + 1]];
      const glm::dvec3& c = m.positions[m.indices[t + 2]];
      glm::dvec3 n = glm::cross(b - a, c - a);
      const glm::dvec3 vn =
          m.normals[m.indices[t]] + m.normals[m.indices[t + 1]] + m.normals[m.indices[t + 2]];
      if (glm::dot(n, vn) < 0.0) n = -n;
      const double len = glm::length(n);
      n = len > 0.0 ? n / len : glm::dvec3(0.0);
      const glm::dvec3 centroid = (a + b + c) / 3.0;
      for (const glm::dvec3* p : {&a, &b, &c}) {
        for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>((*p)[k]));
        for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(n[k]));
        for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(centroid[k]));
      }
    }
  }
  return vertices;
}

}  // namespace

void GpuMesh::feed(const gl::Api& gl, GLint position, GLint normal) {
  if (fed_position == position && fed_normal == normal) return;
  for (GLint old : {fed_position, fed_normal})
    if (old >= 0) gl.DisableVertexAttribArray(static_cast<GLuint>(old));
  gl.BindBuffer(GL_ARRAY_BUFFER, vertices.get());
  const GLsizei stride = static_cast<GLsizei>(8 * sizeof(float));
  const std::pair<GLint, std::size_t> feeds[] = {{position, 0}, {normal, 4}};
  for (const auto& [loc, offset] : feeds) {
    if (loc < 0) continue;
    gl.EnableVertexAttribArray(static_cast<GLuint>(loc));
    gl.VertexAttribPointer(static_cast<GLuint>(loc), 4, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<const void*>(offset * sizeof(float)));
  }
  fed_position = position;
  fed_normal = normal;
}

bool GpuMesh::draw_visible(const gl::Api& gl, const glm::dmat4& model_view,
                           const glm::dmat4& projection, int width, int height,
                           std::uint64_t& hidden_triangles) {
  std::array<float, 34> view;
  for (int i = 0; i < 16; ++i) view[i] = static_cast<float>(model_view[i / 4][i % 4]);
  for (int i = 0; i < 16; ++i) view[16 + i] = static_cast<float>(projection[i / 4][i % 4]);
  view[32] = static_cast<float>(width);
  view[33] = static_cast<float>(height);
  if (view != visible_view) {
    visible_view = view;
    auto visible = visible_triangles(*closed, {model_view, projection, width, height, 24});
    visible_count = -1;
    if (!visible) return false;
    if (!visible_indices) visible_indices = gl::Buffer::create(gl);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, visible_indices.get());
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                  static_cast<GLsizeiptr>(visible->size() * sizeof(std::uint32_t)), visible->data(),
                  GL_DYNAMIC_DRAW);
    visible_count = static_cast<GLsizei>(visible->size());
  } else if (visible_count < 0) {
    return false;
  } else {
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, visible_indices.get());
  }
  gl.DrawElements(GL_TRIANGLES, visible_count, GL_UNSIGNED_INT, nullptr);
  // The element buffer is the vertex array's state: give it back its own.
  gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices ? indices.get() : 0);
  hidden_triangles += triangles - static_cast<std::uint64_t>(visible_count) / 3;
  return true;
}

Result<GpuMesh*> MeshCache::get(const MeshSource& source, MeshLayout layout, RenderStats& stats) {
  const bool flat = layout == MeshLayout::flat;
  const auto cache_key = std::make_pair(content_hash(source), layout);
  if (auto it = meshes_.find(cache_key); it != meshes_.end()) {
    ++stats.mesh_hits;
    return &it->second;
  }
  ++stats.mesh_misses;
  const Stopwatch t_build;
  auto built = build_mesh(source);
  if (!built) return built.error();
  MeshData& m = built.value();
  stats.scene_ms += t_build.ms();

  const Stopwatch t0;
  std::vector<float> vertices = layout_vertices(m, layout);
  if (meshes_.size() >= kMaxCachedMeshes) meshes_.clear();
  GpuMesh g;
  g.triangles = m.triangle_count();
  const bool closed = layout != MeshLayout::custom && cull_hidden_ != HiddenFaces::never &&
                      !m.same_position.empty();
  g.vao = gl::VertexArray::create(gl_);
  gl_.BindVertexArray(g.vao.get());
  g.vertices = gl::Buffer::create(gl_);
  gl_.BindBuffer(GL_ARRAY_BUFFER, g.vertices.get());
  gl_.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
                 vertices.data(), GL_STATIC_DRAW);
  const GLsizei stride = static_cast<GLsizei>((flat ? 9 : 6) * sizeof(float));
  // A custom layout's attributes are enabled at draw time, at the program's locations.
  for (GLuint attr = 0; layout != MeshLayout::custom && attr < (flat ? 3u : 2u); ++attr) {
    gl_.EnableVertexAttribArray(attr);
    gl_.VertexAttribPointer(attr, 3, GL_FLOAT, GL_FALSE, stride,
                            reinterpret_cast<const void*>(attr * 3 * sizeof(float)));
  }
  if (!flat) {  // straight from the mesh: no copy (fresh memory costs page faults)
    g.indices = gl::Buffer::create(gl_);
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices.get());
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)),
                   m.indices.data(), GL_STATIC_DRAW);
    g.count = static_cast<GLsizei>(m.indices.size());
  } else {
    g.count = static_cast<GLsizei>(vertices.size() / 9);
  }
  if (closed) {  // the positions exactly as uploaded; the mesh is not needed again
    CullMesh& c = g.closed.emplace();
    if (flat) {
      c.vertices.reserve(m.positions.size() * 3);
      for (const glm::dvec3& p : m.positions)
        for (int k = 0; k < 3; ++k) c.vertices.push_back(static_cast<float>(p[k]));
    } else {
      c.vertices = std::move(vertices);
      c.stride = 6;
    }
    c.same_position = std::move(m.same_position);
    c.indices = std::move(m.indices);
    c.deindexed = flat;
  }
  gl_.BindVertexArray(0);
  if (std::string e = gl::drain_errors(gl_); !e.empty())
    return make_error(ErrorCode::gl_error, "uploading a mesh failed: " + e);
  stats.upload_ms += t0.ms();
  return &meshes_.emplace(cache_key, std::move(g)).first->second;
}

}  // namespace shadepipe::detail
