// Meshes on the GPU, by content hash and layout. Built meshes are expensive (a tessellated
// sphere, a glTF import) and a service renders the same ones again and again, so each is
// uploaded once per layout it is drawn with:
// - smooth: position and normal per vertex, indexed (the built-in gouraud and phong draws);
// - flat: de-indexed, every vertex of a primitive carrying the primitive's normal (a
//   triangle's face normal) and centroid, so that the vertex stage computes one intensity
//   per primitive;
// - custom: position (w = 1) and normal (w = 0) as vec4s, fed at whatever locations the
//   custom program that draws it declares.
// A mesh with per-vertex colours or texture coordinates carries them in every layout
// (flat: the primitive's mean colour); one without has the same vertex data as before they
// existed. Lines and points are drawn as such (GpuMesh::mode).
// A closed primitive in a built-in layout also keeps its surface for the hidden-face test
// (hidden_faces.hpp) and the visible triangles of the last view it was drawn in.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <utility>

#include <glm/glm.hpp>

#include <shadepipe/error.hpp>
#include <shadepipe/mesh.hpp>
#include <shadepipe/renderer.hpp>

#include "gl/gl_api.hpp"
#include "gl/handles.hpp"
#include "renderer/draw_errors.hpp"
#include "renderer/hidden_faces.hpp"

namespace shadepipe::detail {

/// How a mesh's vertices are laid out for the programs that draw it.
/// Built-in layouts add the colour (RGBA) at location 3 and the texture coordinates at 4
/// when the mesh has them.
enum class MeshLayout {
  smooth,  ///< position, normal (vec3 each) at locations 0, 1
  flat,    ///< de-indexed: position, primitive normal, centroid at 0, 1, 2
  custom,  ///< position (w = 1), normal (w = 0) as vec4s, at the locations a custom program uses
};

/// The built-in layouts' locations of the colour and the texture coordinates.
inline constexpr GLuint kColorLocation = 3;
inline constexpr GLuint kTexcoordLocation = 4;

/// One uploaded mesh. Its vertex array is bound by the caller before any draw.
struct GpuMesh {
  gl::VertexArray vao;
  gl::Buffer vertices;
  gl::Buffer indices;
  GLsizei count = 0;
  GLenum mode = GL_TRIANGLES;  ///< GL_LINES or GL_POINTS for meshes of those
  std::uint64_t triangles = 0, lines = 0, points = 0;
  bool colors = false;              ///< per-vertex RGBA uploaded
  bool translucent_colors = false;  ///< some vertex colour has alpha below 1
  bool texcoords = false;           ///< per-vertex (u, v) uploaded
  /// Custom layout: the locations of position, normal, colour and texcoord enabled now.
  std::array<GLint, 4> fed{-1, -1, -1, -1};
  /// A closed primitive drawn with the built-in layouts while culling is on: its surface for
  /// finding hidden back faces (hidden_faces.hpp), and the visible triangles of the last view
  /// it was drawn in, kept for the next frame with the same view.
  std::optional<CullMesh> closed;
  gl::Buffer visible_indices;
  GLsizei visible_count = 0;  ///< indices in visible_indices; -1: that view allows no culling
  /// model_view, projection, width, height of that view, as the GPU gets them.
  std::optional<std::array<float, 34>> visible_view;

  /// Draws every primitive.
  void draw(const gl::Api& gl) const {
    if (indices)
      gl.DrawElements(mode, count, GL_UNSIGNED_INT, nullptr);
    else
      gl.DrawArrays(mode, 0, count);
  }

  /// Custom layout: feeds positions, normals, colours and texture coordinates at a
  /// program's attribute locations (-1: not declared), enabling the arrays when they are
  /// not the ones enabled already. A mesh without colours feeds the colour location the
  /// constant (1, 1, 1, 1), one without texture coordinates (0, 0, 0, 1): generic attribute
  /// values are context state, so they are set again on every call.
  void feed(const gl::Api& gl, GLint position, GLint normal, GLint color, GLint texcoord);

  /// Built-in layouts: the constant (0, 0, 0, 1) at the texture coordinates' location when
  /// the mesh has none (a textured material on it samples at (0, 0)).
  void feed_missing_texcoords(const gl::Api& gl) const {
    if (!texcoords) gl.VertexAttrib4f(kTexcoordLocation, 0.0f, 0.0f, 0.0f, 1.0f);
  }

  /// A closed mesh: draws the triangles that are not surely hidden in this view, when the
  /// view allows leaving any out (hidden_faces.hpp), and adds those left out to
  /// `hidden_triangles`; false: nothing drawn, draw the whole mesh.
  bool draw_visible(const gl::Api& gl, const glm::dmat4& model_view, const glm::dmat4& projection,
                    int width, int height, std::uint64_t& hidden_triangles);
};

class MeshCache {
 public:
  /// `cull_hidden`: whether closed primitives keep their surface for draw_visible.
  MeshCache(const gl::Api& gl, HiddenFaces cull_hidden) : gl_(gl), cull_hidden_(cull_hidden) {}

  /// The mesh of `source` in `layout`: counts a hit, or a miss and builds and uploads it,
  /// adding to the scene (building) and upload times of `stats`. Fails as build_mesh does,
  /// and with gl_error naming `subject` (the object it is drawn for) when the upload raises
  /// GL errors.
  Result<GpuMesh*> get(const MeshSource& source, MeshLayout layout, RenderStats& stats,
                       const GlSubject& subject);

  std::size_t size() const { return meshes_.size(); }

 private:
  const gl::Api& gl_;
  HiddenFaces cull_hidden_;
  std::map<std::pair<std::uint64_t, MeshLayout>, GpuMesh> meshes_;
};

}  // namespace shadepipe::detail
