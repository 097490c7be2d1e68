// The mesh cache (mesh_cache.hpp): building the three layouts from a MeshData, uploading
// them, and the hidden-face draw of a closed mesh. The cache is bounded by count: when it is
// full it is emptied, and the meshes the next draws need are built again.
#include "renderer/mesh_cache.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "stopwatch.hpp"

namespace shadepipe::detail {

namespace {

/// The bound on meshes kept; past it the whole cache is dropped and rebuilt on demand.
constexpr std::size_t kMaxCachedMeshes = 256;

/// Floats per vertex of `m` in `layout`.
std::size_t vertex_floats(const MeshData& m, MeshLayout layout) {
  const std::size_t base = layout == MeshLayout::custom ? 8 : layout == MeshLayout::smooth ? 6 : 9;
  return base + (m.colors.empty() ? 0 : 4) + (m.texcoords.empty() ? 0 : 2);
}

/// Appends vertex i's colour and texture coordinates, where the mesh has them.
void push_extras(const MeshData& m, std::size_t i, const glm::dvec4* colour,
                 std::vector<float>& vertices) {
  if (!m.colors.empty())
    for (int k = 0; k < 4; ++k)
      vertices.push_back(static_cast<float>(colour != nullptr ? (*colour)[k] : m.colors[i][k]));
  if (!m.texcoords.empty())
    for (int k = 0; k < 2; ++k) vertices.push_back(static_cast<float>(m.texcoords[i][k]));
}

std::size_t vertices_per_primitive(Topology t) {
  return t == Topology::triangles ? 3 : t == Topology::lines ? 2 : 1;
}

/// The vertex data of `m` in `layout`, as uploaded.
std::vector<float> layout_vertices(const MeshData& m, MeshLayout layout) {
  std::vector<float> vertices;
  const std::size_t floats = vertex_floats(m, layout);
  if (layout == MeshLayout::custom) {
    vertices.reserve(m.positions.size() * floats);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.positions[i][k]));
      vertices.push_back(1.0f);
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.normals[i][k]));
      vertices.push_back(0.0f);
      push_extras(m, i, nullptr, vertices);
    }
  } else if (layout == MeshLayout::smooth) {
    vertices.reserve(m.positions.size() * floats);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.positions[i][k]));
      for (int k = 0; k < 3; ++k) vertices.push_back(static_cast<float>(m.normals[i][k]));
      push_extras(m, i, nullptr, vertices);
    }
  } else {
    // De-indexed: every vertex of a primitive carries the primitive's normal, centroid and
    // mean colour, so the vertex stage computes one intensity per primitive. A triangle's
    // normal is its face normal on the side of its vertex normals; a line or a point has no
    // face, so it takes the mean of its vertex normals (zero ones face the viewer).
    const std::size_t per = vertices_per_primitive(m.topology);
    vertices.reserve(m.indices.size() * floats);
    for (std::size_t t = 0; t + per - 1 < m.indices.size(); t += per) {
      glm::dvec3 n(0.0), centroid(0.0), vn(0.0);
      glm::dvec4 colour(0.0);
      for (std::size_t k = 0; k < per; ++k) {
        vn += m.normals[m.indices[t + k]];
        if (!m.colors.empty()) colour += m.colors[m.indices[t + k]];
      }
      colour /= static_cast<double>(per);
      if (per == 3) {
        const glm::dvec3& a = m.positions[m.indices[t]];
        const glm::dvec3& b = m.positions[m.indices[t + 1]];
        const glm::dvec3& c = m.positions[m.indices[t + 2]];
        n = glm::cross(b - a, c - a);
        if (glm::dot(n, vn) < 0.0) n = -n;
        centroid = (a + b + c) / 3.0;
      } else {
        n = vn;
        for (std::size_t k = 0; k < per; ++k) centroid += m.positions[m.indices[t + k]];
        centroid /= static_cast<double>(per);
      }
      const double len = glm::length(n);
      n = len > 0.0 ? n / len : glm::dvec3(0.0);
      for (std::size_t k = 0; k < per; ++k) {
        const std::size_t i = m.indices[t + k];
        for (int j = 0; j < 3; ++j) vertices.push_back(static_cast<float>(m.positions[i][j]));
        for (int j = 0; j < 3; ++j) vertices.push_back(static_cast<float>(n[j]));
        for (int j = 0; j < 3; ++j) vertices.push_back(static_cast<float>(centroid[j]));
        push_extras(m, i, &colour, vertices);
      }
    }
  }
  return vertices;
}

}  // namespace

void GpuMesh::feed(const gl::Api& gl, GLint position, GLint normal, GLint color, GLint texcoord) {
  const std::array<GLint, 4> want{position, normal, color, texcoord};
  if (want != fed) {
    for (GLint old : fed)
      if (old >= 0) gl.DisableVertexAttribArray(static_cast<GLuint>(old));
    gl.BindBuffer(GL_ARRAY_BUFFER, vertices.get());
    const std::size_t floats = 8 + (colors ? 4 : 0) + (texcoords ? 2 : 0);
    const GLsizei stride = static_cast<GLsizei>(floats * sizeof(float));
    struct Feed {
      GLint location;
      std::size_t offset;
      GLint size;
      bool present;
    };
    const Feed feeds[] = {{position, 0, 4, true},
                          {normal, 4, 4, true},
                          {color, 8, 4, colors},
                          {texcoord, colors ? 12u : 8u, 2, texcoords}};
    for (const Feed& f : feeds) {
      if (f.location < 0 || !f.present) continue;
      gl.EnableVertexAttribArray(static_cast<GLuint>(f.location));
      gl.VertexAttribPointer(static_cast<GLuint>(f.location), f.size, GL_FLOAT, GL_FALSE, stride,
                             reinterpret_cast<const void*>(f.offset * sizeof(float)));
    }
    fed = want;
  }
  if (color >= 0 && !colors) gl.VertexAttrib4f(static_cast<GLuint>(color), 1.0f, 1.0f, 1.0f, 1.0f);
  if (texcoord >= 0 && !texcoords)
    gl.VertexAttrib4f(static_cast<GLuint>(texcoord), 0.0f, 0.0f, 0.0f, 1.0f);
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

Result<GpuMesh*> MeshCache::get(const MeshSource& source, MeshLayout layout, RenderStats& stats,
                                const GlSubject& subject) {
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
  g.mode = m.topology == Topology::lines    ? GL_LINES
           : m.topology == Topology::points ? GL_POINTS
                                            : GL_TRIANGLES;
  if (m.topology == Topology::lines) g.lines = m.primitive_count();
  if (m.topology == Topology::points) g.points = m.primitive_count();
  g.colors = !m.colors.empty();
  g.translucent_colors =
      std::any_of(m.colors.begin(), m.colors.end(), [](const glm::dvec4& c) { return c.a < 1.0; });
  g.texcoords = !m.texcoords.empty();
  const bool closed = layout != MeshLayout::custom && cull_hidden_ != HiddenFaces::never &&
                      !m.same_position.empty();
  g.vao = gl::VertexArray::create(gl_);
  gl_.BindVertexArray(g.vao.get());
  g.vertices = gl::Buffer::create(gl_);
  gl_.BindBuffer(GL_ARRAY_BUFFER, g.vertices.get());
  gl_.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(float)),
                 vertices.data(), GL_STATIC_DRAW);
  const std::size_t floats = vertex_floats(m, layout);
  const GLsizei stride = static_cast<GLsizei>(floats * sizeof(float));
  // A custom layout's attributes are enabled at draw time, at the program's locations.
  if (layout != MeshLayout::custom) {
    const auto attribute = [&](GLuint location, GLint size, std::size_t offset) {
      gl_.EnableVertexAttribArray(location);
      gl_.VertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<const void*>(offset * sizeof(float)));
    };
    for (GLuint attr = 0; attr < (flat ? 3u : 2u); ++attr) attribute(attr, 3, attr * 3);
    std::size_t offset = flat ? 9 : 6;
    if (g.colors) {
      attribute(kColorLocation, 4, offset);
      offset += 4;
    }
    if (g.texcoords) attribute(kTexcoordLocation, 2, offset);
  }
  if (!flat) {  // straight from the mesh: no copy (fresh memory costs page faults)
    g.indices = gl::Buffer::create(gl_);
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.indices.get());
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)),
                   m.indices.data(), GL_STATIC_DRAW);
    g.count = static_cast<GLsizei>(m.indices.size());
  } else {
    g.count = static_cast<GLsizei>(vertices.size() / floats);
  }
  if (closed) {  // the positions exactly as uploaded; the mesh is not needed again
    CullMesh& c = g.closed.emplace();
    if (flat) {
      c.vertices.reserve(m.positions.size() * 3);
      for (const glm::dvec3& p : m.positions)
        for (int k = 0; k < 3; ++k) c.vertices.push_back(static_cast<float>(p[k]));
    } else {
      c.vertices = std::move(vertices);
      c.stride = floats;
    }
    c.same_position = std::move(m.same_position);
    c.indices = std::move(m.indices);
    c.deindexed = flat;
  }
  gl_.BindVertexArray(0);
  if (std::vector<GLenum> e = gl::take_errors(gl_); !e.empty())
    return gl_stage_error(e, GlStage::upload, subject);
  stats.upload_ms += t0.ms();
  return &meshes_.emplace(cache_key, std::move(g)).first->second;
}

}  // namespace shadepipe::detail
