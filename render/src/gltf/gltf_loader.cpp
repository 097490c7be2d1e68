// glTF model -> GltfScene: node hierarchy, accessor data, and the mappings of materials,
// KHR_lights_punctual lights and cameras onto the lecture model (api/REQUEST.md, "glTF").
//
// gltf_document.cpp has already checked every index and the types of every field read
// here, so this file trusts the *shape* of the tinygltf::Model but not its *data*: every
// accessor read is preceded by a range check, in 64-bit arithmetic that cannot overflow,
// against the bytes tinygltf actually holds, and every index value read from a buffer is
// checked against the vertex count before it is used.
//
// Node transforms are composed in double from the scene roots down, iteratively (a deep
// hierarchy cannot exhaust the stack), after checking that the nodes form disjoint trees.
// Each primitive is built once per mesh and copied to each node that instances it, so
// identical geometry gives identical InlineMeshes and hence equal content hashes.
#include <shadepipe/gltf.hpp>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <list>
#include <new>
#include <numbers>
#include <optional>
#include <unordered_map>
#include <utility>

#include <shadepipe/json/reader.hpp>

#include "gltf/asset_root.hpp"
#include "gltf/gltf_document.hpp"
#include "gltf/gltf_textures.hpp"

namespace shadepipe {
namespace {

using gltf_detail::Document;
using gltf_detail::Note;

/// "PATH: MESSAGE", invalid_gltf (every path here names a value, none is the root).
[[noreturn]] void bad(const std::string& path, const std::string& message) {
  json_reader::kGltfWording.refuse(path, message);
}

[[noreturn]] void over_limit(const std::string& message) {
  json_reader::fail(ErrorCode::limit_exceeded, message, "");
}

std::string accessor_path(std::size_t i) {
  return pointer_append("/accessors", i);
}

// ---- accessors -----------------------------------------------------------------------

std::uint64_t component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    default:
      return 4;  // UNSIGNED_INT, FLOAT (gltf_document.cpp admits no others)
  }
}

std::uint64_t component_count(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
    case TINYGLTF_TYPE_MAT2:
      return 4;
    case TINYGLTF_TYPE_MAT3:
      return 9;
    default:
      return 16;  // MAT4
  }
}

/// Bytes of one element; matrix columns start on 4-byte boundaries (glTF 2.0, 3.6.2.4).
std::uint64_t element_size(const tinygltf::Accessor& a) {
  const std::uint64_t c = component_size(a.componentType);
  const auto column = [&](std::uint64_t rows) { return (rows * c + 3) / 4 * 4; };
  switch (a.type) {
    case TINYGLTF_TYPE_MAT2:
      return 2 * column(2);
    case TINYGLTF_TYPE_MAT3:
      return 3 * column(3);
    case TINYGLTF_TYPE_MAT4:
      return 4 * column(4);
    default:
      return component_count(a.type) * c;
  }
}

/// Checked bytes of a bufferView: the view must lie within the data tinygltf loaded.
std::span<const std::uint8_t> view_bytes(const tinygltf::Model& model, int index) {
  const std::string p = pointer_append("/bufferViews", static_cast<std::size_t>(index));
  if (index < 0 || static_cast<std::size_t>(index) >= model.bufferViews.size())
    bad(p, "no such bufferView");
  const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(index)];
  if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model.buffers.size())
    bad(pointer_append(p, "buffer"), "no such buffer");
  const std::vector<unsigned char>& data = model.buffers[static_cast<std::size_t>(v.buffer)].data;
  if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset)
    bad(pointer_append(p, "byteLength"),
        "offset " + std::to_string(v.byteOffset) + " + length " + std::to_string(v.byteLength) +
            " runs past the end of buffer " + std::to_string(v.buffer) + " (" +
            std::to_string(data.size()) + " bytes)");
  return std::span<const std::uint8_t>(data.data() + v.byteOffset, v.byteLength);
}

/// Where an accessor's elements lie, all ranges checked.
struct Layout {
  std::span<const std::uint8_t> bytes;  ///< from the first element's first byte; empty: zeros
  std::uint64_t stride = 0, element = 0, count = 0;
  bool sparse = false;
  std::span<const std::uint8_t> sparse_indices, sparse_values;
};

/// Checks `count` elements of `element` bytes, `stride` apart, from `offset` into `view`.
void check_range(std::uint64_t view_length, std::uint64_t offset, std::uint64_t element,
                 std::uint64_t stride, std::uint64_t count, const std::string& offset_path,
                 const std::string& count_path, const std::string& what) {
  if (offset > view_length || view_length - offset < element)
    bad(offset_path, "byteOffset " + std::to_string(offset) + " leaves no room for one " +
                         std::to_string(element) + "-byte element of " + what + " in its " +
                         std::to_string(view_length) + "-byte bufferView");
  // (count - 1) * stride + element <= view_length - offset, without overflow.
  if (count > 0 &&
      (count - 1) > (view_length - offset - element) / std::max<std::uint64_t>(stride, 1))
    bad(count_path, std::to_string(count) + " elements of " + what + ", " + std::to_string(stride) +
                        " bytes apart from byteOffset " + std::to_string(offset) +
                        ", run past the end of the " + std::to_string(view_length) +
                        "-byte bufferView");
}

Layout layout_of(const tinygltf::Model& model, std::size_t index) {
  const tinygltf::Accessor& a = model.accessors[index];
  const std::string p = accessor_path(index);
  Layout out;
  out.element = element_size(a);
  out.count = a.count;
  out.stride = out.element;
  if (a.bufferView >= 0) {
    const auto view = view_bytes(model, a.bufferView);
    const auto& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    if (v.byteStride != 0) {
      if (v.byteStride < out.element)
        bad(pointer_append(pointer_append("/bufferViews", static_cast<std::size_t>(a.bufferView)),
                           "byteStride"),
            "is " + std::to_string(v.byteStride) + ", smaller than the " +
                std::to_string(out.element) + "-byte elements of accessor " +
                std::to_string(index));
      out.stride = v.byteStride;
    }
    check_range(view.size(), a.byteOffset, out.element, out.stride, out.count,
                pointer_append(p, "byteOffset"), pointer_append(p, "count"),
                "accessor " + std::to_string(index));
    out.bytes = view.subspan(static_cast<std::size_t>(a.byteOffset));
  }
  if (a.sparse.isSparse) {
    out.sparse = true;
    const std::string sp = pointer_append(p, "sparse");
    const auto n = static_cast<std::uint64_t>(a.sparse.count);
    const std::uint64_t isize = component_size(a.sparse.indices.componentType);
    const auto iview = view_bytes(model, a.sparse.indices.bufferView);
    const auto ioffset = static_cast<std::uint64_t>(a.sparse.indices.byteOffset);
    check_range(iview.size(), ioffset, isize, isize, n,
                pointer_append(pointer_append(sp, "indices"), "byteOffset"),
                pointer_append(sp, "count"),
                "the sparse indices of accessor " + std::to_string(index));
    out.sparse_indices =
        iview.subspan(static_cast<std::size_t>(ioffset), static_cast<std::size_t>(n * isize));
    const auto vview = view_bytes(model, a.sparse.values.bufferView);
    const auto voffset = static_cast<std::uint64_t>(a.sparse.values.byteOffset);
    check_range(vview.size(), voffset, out.element, out.element, n,
                pointer_append(pointer_append(sp, "values"), "byteOffset"),
                pointer_append(sp, "count"),
                "the sparse values of accessor " + std::to_string(index));
    out.sparse_values =
        vview.subspan(static_cast<std::size_t>(voffset), static_cast<std::size_t>(n * out.element));
  }
  return out;
}

template <class T>
T load_as(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

/// One component at `p` as a double; integers normalised when `normalized` (glTF 2.0,
/// 3.11: signed values map to max(c / (2^(b-1) - 1), -1), unsigned to c / (2^b - 1)).
double component(const std::uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double c = load_as<std::int8_t>(p);
      return normalized ? std::max(c / 127.0, -1.0) : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const double c = load_as<std::uint8_t>(p);
      return normalized ? c / 255.0 : c;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const double c = load_as<std::int16_t>(p);
      return normalized ? std::max(c / 32767.0, -1.0) : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const double c = load_as<std::uint16_t>(p);
      return normalized ? c / 65535.0 : c;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      const double c = load_as<std::uint32_t>(p);
      return normalized ? c / 4294967295.0 : c;
    }
    default:
      return static_cast<double>(load_as<float>(p));
  }
}

std::uint64_t sparse_index(const std::uint8_t* p, int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return load_as<std::uint8_t>(p);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return load_as<std::uint16_t>(p);
    default:
      return load_as<std::uint32_t>(p);
  }
}

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return "SCALAR";
    case TINYGLTF_TYPE_VEC2:
      return "VEC2";
    case TINYGLTF_TYPE_VEC3:
      return "VEC3";
    case TINYGLTF_TYPE_VEC4:
      return "VEC4";
    default:
      return "a matrix";
  }
}

/// All components of a SCALAR or VECn accessor, sparse substitution applied.
std::vector<double> read_accessor(const tinygltf::Model& model, std::size_t index,
                                  int expected_type, const GltfLimits& limits) {
  const tinygltf::Accessor& a = model.accessors[index];
  const std::string p = accessor_path(index);
  if (a.type != expected_type)
    bad(pointer_append(p, "type"),
        std::string("is ") + type_name(a.type) + ", expected " + type_name(expected_type));
  if (a.count > limits.max_vertices)
    over_limit(p + " has " + std::to_string(a.count) + " elements, over the limit of " +
               std::to_string(limits.max_vertices));
  const Layout l = layout_of(model, index);
  const std::uint64_t n = component_count(a.type);
  const std::uint64_t csize = component_size(a.componentType);
  std::vector<double> out(static_cast<std::size_t>(l.count * n), 0.0);
  if (!l.bytes.empty()) {
    for (std::uint64_t e = 0; e < l.count; ++e) {
      const std::uint8_t* element = l.bytes.data() + e * l.stride;
      for (std::uint64_t c = 0; c < n; ++c)
        out[static_cast<std::size_t>(e * n + c)] =
            component(element + c * csize, a.componentType, a.normalized);
    }
  }
  if (l.sparse) {
    const std::uint64_t isize = component_size(a.sparse.indices.componentType);
    const auto count = static_cast<std::uint64_t>(a.sparse.count);
    std::uint64_t previous = 0;
    for (std::uint64_t k = 0; k < count; ++k) {
      const std::uint64_t target =
          sparse_index(l.sparse_indices.data() + k * isize, a.sparse.indices.componentType);
      if (target >= l.count || (k > 0 && target <= previous))
        bad(pointer_append(pointer_append(p, "sparse"), "indices"),
            "sparse index " + std::to_string(target) + " (element " + std::to_string(k) +
                ") must be below the accessor's count " + std::to_string(l.count) +
                " and above the previous index");
      previous = target;
      const std::uint8_t* element = l.sparse_values.data() + k * l.element;
      for (std::uint64_t c = 0; c < n; ++c)
        out[static_cast<std::size_t>(target * n + c)] =
            component(element + c * csize, a.componentType, a.normalized);
    }
  }
  return out;
}

// ---- primitives ----------------------------------------------------------------------

/// What a primitive draws, counted as the limits count it: triangles (after strips and fans
/// are expanded), line segments and points, from its accessors' counts alone.
std::uint64_t elements_of(const tinygltf::Model& model, const tinygltf::Primitive& prim) {
  std::uint64_t n = 0;
  if (prim.indices >= 0) {
    n = model.accessors[static_cast<std::size_t>(prim.indices)].count;
  } else if (const auto it = prim.attributes.find("POSITION"); it != prim.attributes.end()) {
    n = model.accessors[static_cast<std::size_t>(it->second)].count;
  }
  switch (prim.mode) {
    case TINYGLTF_MODE_TRIANGLES:
      return n / 3;
    case TINYGLTF_MODE_POINTS:
    case TINYGLTF_MODE_LINE_LOOP:
      return n;
    case TINYGLTF_MODE_LINE:
      return n / 2;
    case TINYGLTF_MODE_LINE_STRIP:
      return n >= 2 ? n - 1 : 0;
    default:  // TRIANGLE_STRIP, TRIANGLE_FAN
      return n >= 3 ? n - 2 : 0;
  }
}

/// An attribute accessor of `prim` checked to hold one element per vertex, or nullopt when
/// the primitive has no such attribute.
std::optional<std::size_t> attribute(const tinygltf::Primitive& prim, const std::string& name) {
  const auto it = prim.attributes.find(name);
  if (it == prim.attributes.end()) return std::nullopt;
  return static_cast<std::size_t>(it->second);
}

void check_count(const tinygltf::Model& model, std::size_t index, std::size_t vertices,
                 const std::string& attribute_path) {
  const std::uint64_t count = model.accessors[index].count;
  if (count != vertices)
    bad(attribute_path,
        "has " + std::to_string(count) + " elements but POSITION has " + std::to_string(vertices));
}

/// COLOR_0 as RGBA in [0, 1]: FLOAT, or normalized UNSIGNED_BYTE or UNSIGNED_SHORT; VEC3 (alpha
/// 1) or VEC4 (glTF 2.0, 3.7.2.1).
std::vector<double> read_colours(const tinygltf::Model& model, std::size_t index,
                                 std::size_t vertices, const std::string& attribute_path,
                                 const GltfLimits& limits) {
  const tinygltf::Accessor& a = model.accessors[index];
  const std::string ap = accessor_path(index);
  if (a.type != TINYGLTF_TYPE_VEC3 && a.type != TINYGLTF_TYPE_VEC4)
    bad(pointer_append(ap, "type"),
        std::string("is ") + type_name(a.type) + ", but COLOR_0 must be VEC3 or VEC4");
  const bool integer = a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                       a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
  if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT && !integer)
    bad(pointer_append(ap, "componentType"),
        "COLOR_0 must be FLOAT, UNSIGNED_BYTE or UNSIGNED_SHORT, got " +
            std::to_string(a.componentType));
  if (integer && !a.normalized)
    bad(pointer_append(ap, "normalized"),
        "COLOR_0 of UNSIGNED_BYTE or UNSIGNED_SHORT must be "
        "normalized");
  check_count(model, index, vertices, attribute_path);
  const std::vector<double> values = read_accessor(model, index, a.type, limits);
  const std::size_t n = a.type == TINYGLTF_TYPE_VEC3 ? 3 : 4;
  std::vector<double> rgba;
  rgba.reserve(vertices * 4);
  for (std::size_t v = 0; v < vertices; ++v) {
    for (std::size_t c = 0; c < 4; ++c) {
      const double x = c < n ? values[v * n + c] : 1.0;
      if (!std::isfinite(x)) bad(ap, "COLOR_0 element " + std::to_string(v) + " is not finite");
      rgba.push_back(std::clamp(x, 0.0, 1.0));
    }
  }
  return rgba;
}

/// TEXCOORD_0 as (u, v) per vertex: FLOAT, or (KHR_mesh_quantization) any integer type,
/// normalized or not.
std::vector<double> read_texcoords(const tinygltf::Model& model, std::size_t index,
                                   std::size_t vertices, const std::string& attribute_path,
                                   const GltfLimits& limits) {
  check_count(model, index, vertices, attribute_path);
  std::vector<double> uv = read_accessor(model, index, TINYGLTF_TYPE_VEC2, limits);
  for (std::size_t k = 0; k < uv.size(); ++k)
    if (!std::isfinite(uv[k]))
      bad(accessor_path(index), "TEXCOORD_0 element " + std::to_string(k / 2) + " is not finite");
  return uv;
}

/// The vertex sequence of a primitive: its indices, checked against the vertex count, or
/// 0, 1, 2, ... without them.
std::vector<std::uint32_t> vertex_order(const tinygltf::Model& model,
                                        const tinygltf::Primitive& prim, std::size_t vertices,
                                        const std::string& p, const GltfLimits& limits) {
  std::vector<std::uint32_t> order;
  if (prim.indices < 0) {
    order.resize(vertices);
    for (std::size_t k = 0; k < vertices; ++k) order[k] = static_cast<std::uint32_t>(k);
    return order;
  }
  const auto index = static_cast<std::size_t>(prim.indices);
  const tinygltf::Accessor& a = model.accessors[index];
  if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    bad(pointer_append(accessor_path(index), "componentType"),
        "indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
  if (a.normalized)
    bad(pointer_append(accessor_path(index), "normalized"), "indices cannot be normalized");
  const std::vector<double> values = read_accessor(model, index, TINYGLTF_TYPE_SCALAR, limits);
  order.reserve(values.size());
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (!(values[k] < static_cast<double>(vertices)))
      bad(accessor_path(index), "index " + json_reader::format_number(values[k]) + " at element " +
                                    std::to_string(k) + " is not below the vertex count " +
                                    std::to_string(vertices) + " of " + p);
    order.push_back(static_cast<std::uint32_t>(values[k]));
  }
  return order;
}

Topology topology_of(int mode) {
  switch (mode) {
    case TINYGLTF_MODE_POINTS:
      return Topology::points;
    case TINYGLTF_MODE_LINE:
      return Topology::lines;
    case TINYGLTF_MODE_LINE_LOOP:
      return Topology::line_loop;
    case TINYGLTF_MODE_LINE_STRIP:
      return Topology::line_strip;
    default:
      return Topology::triangles;
  }
}

/// The primitive as an inline mesh. `textured`: its material has a base colour texture (a
/// primitive without TEXCOORD_0 then gets a note). Notes on what it has that is not drawn
/// go to `notes`.
InlineMesh build_primitive(const tinygltf::Model& model, std::size_t mesh_index,
                           std::size_t prim_index, bool textured, const GltfLimits& limits,
                           std::vector<Note>& notes) {
  const tinygltf::Primitive& prim = model.meshes[mesh_index].primitives[prim_index];
  const std::string p = pointer_append(
      pointer_append(pointer_append("/meshes", mesh_index), "primitives"), prim_index);
  const std::string attributes_path = pointer_append(p, "attributes");
  const auto position = attribute(prim, "POSITION");
  if (!position) bad(attributes_path, "has no POSITION");
  std::vector<double> positions = read_accessor(model, *position, TINYGLTF_TYPE_VEC3, limits);
  for (std::size_t k = 0; k < positions.size(); ++k)
    if (!std::isfinite(positions[k]))
      bad(accessor_path(*position), "POSITION element " + std::to_string(k / 3) + " is not finite");
  const std::size_t vertices = positions.size() / 3;

  std::vector<double> normals;
  if (const auto normal = attribute(prim, "NORMAL")) {
    normals = read_accessor(model, *normal, TINYGLTF_TYPE_VEC3, limits);
    if (normals.size() != positions.size())
      bad(pointer_append(attributes_path, "NORMAL"), "has " + std::to_string(normals.size() / 3) +
                                                         " elements but POSITION has " +
                                                         std::to_string(vertices));
    // A broken normal becomes zero, which build_mesh replaces by the face normal.
    for (double& x : normals)
      if (!std::isfinite(x)) x = 0.0;
  }
  std::vector<double> colours, texcoords;
  if (const auto colour = attribute(prim, "COLOR_0"))
    colours =
        read_colours(model, *colour, vertices, pointer_append(attributes_path, "COLOR_0"), limits);
  if (const auto uv = attribute(prim, "TEXCOORD_0"))
    texcoords =
        read_texcoords(model, *uv, vertices, pointer_append(attributes_path, "TEXCOORD_0"), limits);
  if (textured && texcoords.empty())
    notes.push_back({attributes_path,
                     "the primitive has no TEXCOORD_0, so its material's base colour texture "
                     "cannot be mapped onto it"});
  if (!prim.targets.empty())
    notes.push_back(
        {pointer_append(p, "targets"), "morph targets are not applied; the base shape is drawn"});

  std::vector<std::uint32_t> order = vertex_order(model, prim, vertices, p, limits);
  InlineMesh mesh;
  mesh.topology = topology_of(prim.mode);
  if (mesh.topology != Topology::triangles) {
    // Points and lines are kept as they are stored; loops and strips are expanded by
    // build_mesh.
    if (mesh.topology == Topology::lines && order.size() % 2 != 0)
      bad(p, "LINES needs an even number of vertices, got " + std::to_string(order.size()));
    if (mesh.topology != Topology::points && order.size() < 2)
      bad(p, "has fewer than 2 vertices: no line to draw");
    mesh.positions = std::move(positions);
    mesh.normals = std::move(normals);
    mesh.colors = std::move(colours);
    mesh.texcoords = std::move(texcoords);
    if (prim.indices >= 0) mesh.indices = std::move(order);
    return mesh;
  }

  std::vector<std::uint32_t> triangles;
  switch (prim.mode) {
    case TINYGLTF_MODE_TRIANGLES:
      if (order.size() % 3 != 0)
        bad(p, "TRIANGLES needs a multiple of 3 vertices, got " + std::to_string(order.size()));
      triangles = std::move(order);
      break;
    case TINYGLTF_MODE_TRIANGLE_STRIP:
      // glTF 2.0, 3.7.2.1: triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}).
      for (std::size_t i = 0; i + 2 < order.size(); ++i)
        triangles.insert(triangles.end(), {order[i], order[i + 1 + i % 2], order[i + 2 - i % 2]});
      break;
    default:  // TRIANGLE_FAN: triangle i is (v_{i+1}, v_{i+2}, v_0).
      for (std::size_t i = 0; i + 2 < order.size(); ++i)
        triangles.insert(triangles.end(), {order[i + 1], order[i + 2], order[0]});
      break;
  }
  if (triangles.empty()) bad(p, "has fewer than 3 vertices: no triangle to draw");

  if (normals.empty()) {
    // glTF 2.0, 3.7.2.1: without normals, flat normals. Unshared corners make the face
    // normals build_mesh computes the flat ones; colours and texture coordinates follow
    // their corners.
    const auto copy = [&](const std::vector<double>& from, std::size_t n, std::vector<double>& to) {
      if (from.empty()) return;
      to.reserve(triangles.size() * n);
      for (const std::uint32_t v : triangles)
        to.insert(to.end(), from.begin() + static_cast<std::ptrdiff_t>(n * v),
                  from.begin() + static_cast<std::ptrdiff_t>(n * v + n));
    };
    copy(positions, 3, mesh.positions);
    copy(colours, 4, mesh.colors);
    copy(texcoords, 2, mesh.texcoords);
    return mesh;
  }
  mesh.positions = std::move(positions);
  mesh.normals = std::move(normals);
  mesh.colors = std::move(colours);
  mesh.texcoords = std::move(texcoords);
  const bool identity =
      prim.indices < 0 && prim.mode == TINYGLTF_MODE_TRIANGLES;  // 0, 1, 2, ... as in the file
  if (!identity) mesh.indices = std::move(triangles);
  return mesh;
}

// ---- names ---------------------------------------------------------------------------

/// Names of a section's elements as they appear in shadepipe's names: the element's own
/// name when it is non-empty, unique in the section, has no '/' and is not all digits;
/// otherwise its index.
std::vector<std::string> segment_names(const std::vector<std::string>& names) {
  std::unordered_map<std::string, int> uses;
  for (const std::string& n : names) ++uses[n];
  std::vector<std::string> out;
  out.reserve(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    const bool digits =
        std::all_of(n.begin(), n.end(), [](char c) { return c >= '0' && c <= '9'; });
    const bool usable = !n.empty() && !digits && n.find('/') == std::string::npos && uses[n] == 1;
    out.push_back(usable ? n : std::to_string(i));
  }
  return out;
}

// ---- materials, lights, cameras ------------------------------------------------------

/// glTF metallic-roughness factors -> Phong (api/REQUEST.md, "glTF materials").
Material map_material(const tinygltf::Material& m) {
  const auto& pbr = m.pbrMetallicRoughness;
  glm::dvec4 base(1.0);
  if (pbr.baseColorFactor.size() == 4)
    base = glm::dvec4(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2],
                      pbr.baseColorFactor[3]);
  const double metal = pbr.metallicFactor;
  const double rough = pbr.roughnessFactor;
  Material out;
  const glm::dvec3 kd = glm::dvec3(base) * (1.0 - metal);
  double alpha = 1.0;
  if (m.alphaMode == "BLEND") alpha = base.a;
  if (m.alphaMode == "MASK") alpha = base.a >= m.alphaCutoff ? 1.0 : 0.0;
  out.diffuse = glm::dvec4(kd, alpha);
  out.ambient = kd;
  out.specular = glm::dvec3(0.04 * (1.0 - metal)) + glm::dvec3(base) * metal;
  // Blinn-Phong exponent of the Beckmann-like lobe with alpha = roughness^2: 2 / alpha^2 - 2.
  const double r4 = rough * rough * rough * rough;
  out.shininess = std::clamp(r4 > 0.0 ? 2.0 / r4 - 2.0 : 1024.0, 1.0, 1024.0);
  double strength = 1.0;
  if (const auto it = m.extensions.find("KHR_materials_emissive_strength");
      it != m.extensions.end() && it->second.Has("emissiveStrength"))
    strength = it->second.Get("emissiveStrength").GetNumberAsDouble();
  if (m.emissiveFactor.size() == 3)
    out.emission =
        glm::dvec3(m.emissiveFactor[0], m.emissiveFactor[1], m.emissiveFactor[2]) * strength;
  return out;
}

glm::dvec3 transform_direction(const glm::dmat4& m, const glm::dvec3& d) {
  return glm::dvec3(m * glm::dvec4(d, 0.0));
}

/// The asset's world bounding box (of its primitives' boxes), for the light rule.
struct Bounds {
  bool empty = true;
  glm::dvec3 lo{0.0}, hi{0.0};
  void add(const glm::dvec3& p) {
    lo = empty ? p : glm::min(lo, p);
    hi = empty ? p : glm::max(hi, p);
    empty = false;
  }
};

/// The distance at which a point or spot light's intensity is judged: from the light to the
/// surface of the asset's box (from outside, to the box; from inside, to its nearest face),
/// but at least 1/20 of the box's diagonal; 1 when there is no box (or both are 0).
double reference_distance(const glm::dvec3& light, const Bounds& b) {
  if (b.empty) return 1.0;
  const glm::dvec3 outside = glm::max(glm::max(b.lo - light, glm::dvec3(0.0)), light - b.hi);
  double d = glm::length(outside);
  if (!(d > 0.0)) {
    const glm::dvec3 in = glm::min(light - b.lo, b.hi - light);
    d = std::min({in.x, in.y, in.z});
  }
  d = std::max(d, glm::length(b.hi - b.lo) / 20.0);
  return d > 0.0 && std::isfinite(d) ? d : 1.0;
}

/// The illuminance in lux that a light delivers at its reference distance (directional:
/// its intensity, which is in lux; point and spot: candela / d^2).
double light_lux(const tinygltf::Light& l, const glm::dmat4& world, const Bounds& b) {
  if (l.type == "directional") return l.intensity;
  const double d = reference_distance(glm::dvec3(world[3]), b);
  return l.intensity / (d * d);
}

/// KHR_lights_punctual -> lecture light, in world space, for an asset exposed so that
/// `reference_lux` is the unit light (api/REQUEST.md, "glTF lights").
Light map_light(const tinygltf::Light& l, const glm::dmat4& world, const std::string& node_path,
                double reference_lux) {
  glm::dvec3 color(1.0);
  if (l.color.size() == 3) color = glm::dvec3(l.color[0], l.color[1], l.color[2]);
  const double intensity = l.intensity;
  Light out;
  out.space = LightSpace::world;
  out.ambient = glm::dvec3(0.0);
  const glm::dvec3 axis = transform_direction(world, glm::dvec3(0.0, 0.0, -1.0));
  if (l.type == "directional") {
    if (!(glm::length(axis) > 0.0) || !std::isfinite(glm::length(axis)))
      bad(node_path, "the node's transform leaves its directional light no direction");
    out.position = glm::dvec4(-glm::normalize(axis), 0.0);
    const double scale = reference_lux > 0.0 ? intensity / reference_lux : 0.0;
    out.diffuse = out.specular = color * (std::isfinite(scale) ? scale : 0.0);
    return out;
  }
  out.position = world * glm::dvec4(0.0, 0.0, 0.0, 1.0);
  // (intensity / reference_lux) / d^2: the inverse-square law in candela, exposed for the
  // reference: attenuation 1 / (c2 d^2) with c2 = reference_lux / intensity.
  const double c2 = intensity > 0.0 ? reference_lux / intensity : 0.0;
  if (c2 > 0.0 && std::isfinite(c2)) {
    out.diffuse = out.specular = color;
    out.attenuation = glm::dvec3(0.0, 0.0, c2);
  } else {
    out.diffuse = out.specular = glm::dvec3(0.0);
  }
  if (l.type == "spot") {
    if (!(glm::length(axis) > 0.0) || !std::isfinite(glm::length(axis)))
      bad(node_path, "the node's transform leaves its spot light no direction");
    Spot spot;
    spot.direction = glm::normalize(axis);
    const double inner = l.spot.innerConeAngle, outer = l.spot.outerConeAngle;
    spot.cutoff_deg = std::clamp(outer * 180.0 / std::numbers::pi, 0.0, 90.0);
    // The lecture's cos^alpha falls to 1/2 where glTF's recommended falloff
    // ((cos phi - cos outer) / (cos inner - cos outer))^2 does.
    const double cos_half =
        std::cos(outer) + (std::cos(inner) - std::cos(outer)) / std::numbers::sqrt2;
    spot.exponent = cos_half > 0.0 && cos_half < 1.0 ? std::log(0.5) / std::log(cos_half) : 0.0;
    out.spot = spot;
  }
  return out;
}

struct CameraInfo {
  Camera camera;
  bool infinite = false;
};

CameraInfo map_camera(const tinygltf::Camera& c) {
  CameraInfo out;
  Camera& cam = out.camera;
  cam.eye = glm::dvec3(0.0);
  cam.target = glm::dvec3(0.0, 0.0, -1.0);
  cam.up = glm::dvec3(0.0, 1.0, 0.0);
  if (c.type == "perspective") {
    cam.projection = Projection::perspective;
    cam.fov_y_deg = c.perspective.yfov * 180.0 / std::numbers::pi;
    cam.near = c.perspective.znear;
    out.infinite = !(c.perspective.zfar > 0.0);
    cam.far = out.infinite ? cam.near * 1000.0 : c.perspective.zfar;
  } else {
    cam.projection = Projection::orthographic;
    cam.ortho_height = 2.0 * std::abs(c.orthographic.ymag);
    cam.far = c.orthographic.zfar;
    // The lecture model needs near > 0; an orthographic depth range is linear, so a tiny
    // near costs no precision.
    cam.near = c.orthographic.znear > 0.0 ? c.orthographic.znear : cam.far * 1e-6;
  }
  return out;
}

glm::dmat4 local_matrix(const tinygltf::Node& node, const std::string& path) {
  if (node.matrix.size() == 16) {
    glm::dmat4 m(1.0);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = node.matrix[static_cast<std::size_t>(c * 4 + r)];
    return m;
  }
  glm::dmat4 t(1.0), r(1.0), s(1.0);
  if (node.translation.size() == 3)
    t = glm::translate(glm::dmat4(1.0),
                       glm::dvec3(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4) {
    // glTF stores x, y, z, w; glm's constructor takes w first.
    glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    const double len = glm::length(q);
    if (!(len > 0.0)) bad(pointer_append(path, "rotation"), "is the zero quaternion");
    r = glm::mat4_cast(q / len);
  }
  if (node.scale.size() == 3)
    s = glm::scale(glm::dmat4(1.0), glm::dvec3(node.scale[0], node.scale[1], node.scale[2]));
  return t * r * s;
}

int light_of(const tinygltf::Node& node) {
  const auto it = node.extensions.find("KHR_lights_punctual");
  if (it == node.extensions.end() || !it->second.Has("light")) return -1;
  return it->second.Get("light").GetNumberAsInt();
}

/// The roots of the scene to load and its index (-1: no scenes, every parentless node).
std::pair<std::vector<int>, int> scene_roots(const tinygltf::Model& model, const GltfOptions& o,
                                             const std::vector<int>& parent) {
  int chosen = -1;
  if (!o.scene_name.empty()) {
    std::string names;
    for (std::size_t s = 0; s < model.scenes.size(); ++s) {
      if (model.scenes[s].name == o.scene_name) chosen = static_cast<int>(s);
      names += (s > 0 ? ", \"" : "\"") + model.scenes[s].name + "\"";
    }
    if (chosen < 0)
      bad("/scenes",
          "no scene is named \"" + o.scene_name + "\"" +
              (names.empty() ? std::string(" (the asset has no scenes)") : "; scenes: " + names));
  } else if (o.scene >= 0) {
    if (static_cast<std::size_t>(o.scene) >= model.scenes.size())
      bad("/scenes", "scene " + std::to_string(o.scene) + " was asked for, but the asset has " +
                         std::to_string(model.scenes.size()));
    chosen = o.scene;
  } else if (model.defaultScene >= 0) {
    chosen = model.defaultScene;
  } else if (!model.scenes.empty()) {
    chosen = 0;
  }
  std::vector<int> roots;
  if (chosen < 0) {
    for (std::size_t n = 0; n < model.nodes.size(); ++n)
      if (parent[n] < 0) roots.push_back(static_cast<int>(n));
    return {roots, chosen};
  }
  const std::string sp = pointer_append("/scenes", static_cast<std::size_t>(chosen));
  std::vector<bool> seen(model.nodes.size(), false);
  const auto& nodes = model.scenes[static_cast<std::size_t>(chosen)].nodes;
  for (std::size_t r = 0; r < nodes.size(); ++r) {
    const auto n = static_cast<std::size_t>(nodes[r]);
    if (parent[n] >= 0)
      bad(pointer_append(pointer_append(sp, "nodes"), r),
          "node " + std::to_string(n) + " is a child of node " + std::to_string(parent[n]) +
              ", not a root");
    if (seen[n])
      bad(pointer_append(pointer_append(sp, "nodes"), r),
          "node " + std::to_string(n) + " is listed twice");
    seen[n] = true;
    roots.push_back(static_cast<int>(n));
  }
  return {roots, chosen};
}

/// Parent of every node, after checking that the nodes form disjoint trees.
std::vector<int> parents(const tinygltf::Model& model) {
  const std::size_t n = model.nodes.size();
  std::vector<int> parent(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& children = model.nodes[i].children;
    for (std::size_t c = 0; c < children.size(); ++c) {
      const auto child = static_cast<std::size_t>(children[c]);
      const std::string p =
          pointer_append(pointer_append(pointer_append("/nodes", i), "children"), c);
      if (child == i) bad(p, "node " + std::to_string(i) + " lists itself as a child");
      if (parent[child] >= 0)
        bad(p, "node " + std::to_string(child) + " already has the parent " +
                   std::to_string(parent[child]) + " (glTF nodes form trees)");
      parent[child] = static_cast<int>(i);
    }
  }
  // With one parent each, a cycle is a chain of parents that comes back to itself.
  std::vector<char> state(n, 0);  // 0 unseen, 1 on the chain being walked, 2 reaches a root
  std::vector<std::size_t> chain;
  for (std::size_t i = 0; i < n; ++i) {
    chain.clear();
    for (std::size_t k = i; state[k] != 2;) {
      if (state[k] == 1)
        bad(pointer_append(pointer_append("/nodes", k), "children"),
            "the node hierarchy has a cycle through node " + std::to_string(k));
      state[k] = 1;
      chain.push_back(k);
      if (parent[k] < 0) break;
      k = static_cast<std::size_t>(parent[k]);
    }
    for (const std::size_t c : chain) state[c] = 2;
  }
  return parent;
}

bool finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

/// Notes as GltfScene::warnings: one line per text, "glTF P1, P2, P3 and N more: TEXT", in
/// the order the texts first appear; at most kMaxWarnings lines.
std::vector<std::string> group_notes(const std::vector<Note>& notes) {
  constexpr std::size_t kMaxWarnings = 32, kMaxPointers = 3;
  struct Group {
    std::string text;
    std::vector<std::string> pointers;
    std::size_t count = 0;
  };
  std::vector<Group> groups;
  std::unordered_map<std::string, std::size_t> index;
  for (const Note& n : notes) {
    const auto [it, fresh] = index.emplace(n.text, groups.size());
    if (fresh) groups.push_back({n.text, {}, 0});
    Group& g = groups[it->second];
    if (std::find(g.pointers.begin(), g.pointers.end(), n.pointer) != g.pointers.end()) continue;
    if (g.pointers.size() < kMaxPointers) g.pointers.push_back(n.pointer);
    ++g.count;
  }
  std::vector<std::string> out;
  for (const Group& g : groups) {
    if (out.size() + 1 == kMaxWarnings && groups.size() > kMaxWarnings) {
      out.push_back("glTF: " + std::to_string(groups.size() - out.size()) +
                    " more kinds of warning about the asset are left out");
      break;
    }
    const std::size_t more = g.count - g.pointers.size();
    std::string line = "glTF ";
    for (std::size_t k = 0; k < g.pointers.size(); ++k) {
      const bool last = k + 1 == g.pointers.size() && more == 0;
      if (k > 0) line += last ? " and " : ", ";
      line += g.pointers[k];
    }
    if (more > 0) line += " and " + std::to_string(more) + " more";
    out.push_back(line + ": " + g.text);
  }
  return out;
}

GltfScene build_scene(const Document& doc, const GltfOptions& options,
                      const gltf_detail::ImageAccess& access) {
  const tinygltf::Model& model = doc.model;
  const GltfLimits& limits = options.limits;
  GltfScene out;
  std::vector<Note> notes = doc.notes;

  std::vector<std::string> names;
  for (const auto& m : model.materials) names.push_back(m.name);
  const std::vector<std::string> material_names = segment_names(names);
  for (std::size_t m = 0; m < model.materials.size(); ++m)
    out.materials.emplace(material_names[m], map_material(model.materials[m]));
  names.clear();
  for (const auto& t : doc.textures) names.push_back(t.name);
  gltf_detail::attach_textures(doc, material_names, segment_names(names), access, out, notes);
  names.clear();
  for (const auto& n : model.nodes) names.push_back(n.name);
  const std::vector<std::string> node_names = segment_names(names);

  const std::vector<int> parent = parents(model);
  auto [roots, chosen] = scene_roots(model, options, parent);
  out.scene = chosen;

  // Pre-order, children in file order; iterative, so depth costs no stack.
  struct Visit {
    int node;
    glm::dmat4 parent_world;
  };
  struct PendingLight {
    GltfLight light;
    glm::dmat4 world;
    std::string node_path;
  };
  std::vector<Visit> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, glm::dmat4(1.0)});
  std::map<std::pair<std::size_t, std::size_t>, InlineMesh> built;
  std::uint64_t elements = 0;
  std::vector<std::pair<glm::dvec3, glm::dvec3>> bounds;  // world boxes of the instances
  Bounds box;
  std::vector<std::size_t> infinite_cameras;
  std::vector<PendingLight> lights;
  while (!stack.empty()) {
    const Visit v = stack.back();
    stack.pop_back();
    const auto n = static_cast<std::size_t>(v.node);
    const tinygltf::Node& node = model.nodes[n];
    const std::string np = pointer_append("/nodes", n);
    const glm::dmat4 world = v.parent_world * local_matrix(node, np);
    if (!finite(world)) bad(np, "the node's world transform is not finite");
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c)
      stack.push_back({*c, world});

    if (node.mesh >= 0) {
      if (node.skin >= 0)
        notes.push_back({pointer_append(np, "skin"),
                         "the skin is not applied; the mesh is drawn in its bind pose"});
      const auto m = static_cast<std::size_t>(node.mesh);
      const auto& prims = model.meshes[m].primitives;
      for (std::size_t p = 0; p < prims.size(); ++p) {
        elements += elements_of(model, prims[p]);
        if (elements > limits.max_triangles)
          over_limit("the glTF scene has more than " + std::to_string(limits.max_triangles) +
                     " triangles (the limit; points and line segments count as one each)");
        if (out.objects.size() >= limits.max_objects)
          over_limit("the glTF scene has more than " + std::to_string(limits.max_objects) +
                     " primitive instances (the object limit)");
        std::string material;
        if (prims[p].material >= 0)
          material = material_names[static_cast<std::size_t>(prims[p].material)];
        auto key = std::make_pair(m, p);
        auto it = built.find(key);
        if (it == built.end()) {
          const bool textured =
              !material.empty() && !out.materials.at(material).diffuse_texture.empty();
          it = built.emplace(key, build_primitive(model, m, p, textured, limits, notes)).first;
        }
        GltfObject o;
        o.name = node_names[n] + "/" + std::to_string(p);
        o.node = static_cast<int>(n);
        o.mesh = static_cast<int>(m);
        o.primitive = static_cast<int>(p);
        o.mesh_data = it->second;
        o.model = world;
        o.material = std::move(material);
        glm::dvec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        const auto& pos = o.mesh_data.positions;
        for (std::size_t k = 0; k + 2 < pos.size(); k += 3) {
          const glm::dvec3 q(pos[k], pos[k + 1], pos[k + 2]);
          lo = glm::min(lo, q);
          hi = glm::max(hi, q);
        }
        for (int corner = 0; corner < 8; ++corner) {
          const glm::dvec3 c((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y,
                             (corner & 4) ? hi.z : lo.z);
          const glm::dvec3 w(world * glm::dvec4(c, 1.0));
          bounds.emplace_back(w, w);
          box.add(w);
        }
        out.objects.push_back(std::move(o));
      }
    }
    if (node.camera >= 0) {
      const auto c = static_cast<std::size_t>(node.camera);
      CameraInfo info = map_camera(model.cameras[c]);
      GltfCamera cam;
      cam.name = node_names[n];
      cam.node = static_cast<int>(n);
      cam.camera = static_cast<int>(c);
      cam.camera_data = place_camera(info.camera, world);
      const glm::dvec3 forward = cam.camera_data.target - cam.camera_data.eye;
      const glm::dvec3 side = glm::cross(forward, cam.camera_data.up);
      if (!(glm::length(side) > 0.0) || !std::isfinite(glm::length(side)) ||
          !(cam.camera_data.near > 0.0) || !(cam.camera_data.far > cam.camera_data.near))
        bad(np, "the node's transform leaves camera " + std::to_string(c) +
                    " without a view direction, an up direction or a depth range");
      if (info.infinite) infinite_cameras.push_back(out.cameras.size());
      out.cameras.push_back(std::move(cam));
    }
    if (const int l = light_of(node); l >= 0) {
      if (static_cast<std::size_t>(l) >= model.lights.size())
        bad(pointer_append(pointer_append(pointer_append(np, "extensions"), "KHR_lights_punctual"),
                           "light"),
            "names light " + std::to_string(l) + ", but tinygltf parsed " +
                std::to_string(model.lights.size()));
      GltfLight light;
      light.name = node_names[n];
      light.node = static_cast<int>(n);
      light.light = l;
      lights.push_back({std::move(light), world, np});
    }
  }
  // No zfar: far enough to see every instance's box, and at least 1000 x near.
  for (const std::size_t c : infinite_cameras) {
    Camera& cam = out.cameras[c].camera_data;
    const glm::dvec3 view = glm::normalize(cam.target - cam.eye);
    double deepest = 0.0;
    for (const auto& b : bounds) deepest = std::max(deepest, glm::dot(b.first - cam.eye, view));
    cam.far = std::max(cam.far, 1.5 * deepest);
  }
  // The lights are exposed together, for the brightest (api/REQUEST.md, "glTF lights").
  for (const PendingLight& p : lights) {
    const double lux =
        light_lux(model.lights[static_cast<std::size_t>(p.light.light)], p.world, box);
    if (lux > out.reference_lux) out.reference_lux = lux;
  }
  std::vector<char> range_noted(model.lights.size(), 0);
  for (PendingLight& p : lights) {
    const auto l = static_cast<std::size_t>(p.light.light);
    const tinygltf::Light& source = model.lights[l];
    p.light.light_data = map_light(source, p.world, p.node_path, out.reference_lux);
    if (source.range > 0.0 && source.type != "directional" && !range_noted[l]) {
      range_noted[l] = 1;
      notes.push_back(
          {pointer_append(pointer_append("/extensions/KHR_lights_punctual/lights", l), "range"),
           "the range is not applied: the light falls off with the inverse square of the "
           "distance at every distance"});
    }
    out.lights.push_back(std::move(p.light));
  }
  out.warnings = group_notes(notes);
  return out;
}

Result<GltfScene> load_checked(std::span<const std::uint8_t> bytes, const GltfOptions& options,
                               std::vector<FileStamp>* files) {
  std::optional<AssetRoot> root;
  if (!options.asset_root.empty()) {
    auto r = AssetRoot::open(options.asset_root);
    if (!r) return r.error();
    root.emplace(std::move(r.value()));
  }
  auto doc = gltf_detail::parse_document(bytes, options, root ? &*root : nullptr);
  if (!doc) return doc.error();
  try {
    gltf_detail::ImageAccess access;
    access.root = root ? &*root : nullptr;
    access.base_dir = options.base_dir;
    access.limits = &options.limits;
    access.files = &doc->files;
    access.decode = options.decode_images;
    GltfScene scene = build_scene(doc.value(), options, access);
    if (files != nullptr) *files = std::move(doc->files);
    return scene;
  } catch (json_reader::JsonFailure& f) {
    return std::move(f.error);
  } catch (const std::bad_alloc&) {
    return make_error(ErrorCode::limit_exceeded,
                      "not enough memory to load the glTF asset (it is too large)");
  } catch (const std::exception& e) {
    return make_error(ErrorCode::internal,
                      std::string("unexpected failure while loading a glTF asset: ") + e.what());
  }
}

/// Everything the cache key must distinguish besides the bytes.
std::string options_key(const GltfOptions& o) {
  const GltfLimits& l = o.limits;
  std::string key = o.asset_root;
  for (const std::string& part :
       {o.base_dir, std::to_string(o.scene), o.scene_name,
        std::string(o.decode_images ? "decode" : "headers"), std::to_string(l.max_bytes),
        std::to_string(l.max_json_bytes), std::to_string(l.max_json_depth),
        std::to_string(l.max_triangles), std::to_string(l.max_objects),
        std::to_string(l.max_vertices), std::to_string(l.max_texture_bytes)}) {
    key += '\0';
    key += part;
  }
  return key;
}

/// A 64-bit hash of the bytes, eight at a time (the key of the cache's index; hits are
/// confirmed by comparing the bytes themselves).
std::uint64_t hash_bytes(std::span<const std::uint8_t> bytes) {
  std::uint64_t h = 0x243f6a8885a308d3ull ^ bytes.size();
  const auto mix = [&h](std::uint64_t w) {
    h ^= w * 0x9e3779b97f4a7c15ull;
    h = std::rotl(h, 31) * 0xbf58476d1ce4e5b9ull;
  };
  std::size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    mix(w);
  }
  if (i < bytes.size()) {
    std::uint64_t last = 0;
    std::memcpy(&last, bytes.data() + i, bytes.size() - i);
    mix(last);
  }
  h ^= h >> 31;
  return h * 0x94d049bb133111ebull;
}

std::size_t scene_bytes(const GltfScene& s) {
  std::size_t n = sizeof s;
  for (const GltfObject& o : s.objects) {
    const InlineMesh& m = o.mesh_data;
    n += sizeof o +
         8 * (m.positions.size() + m.normals.size() + m.colors.size() + m.texcoords.size()) +
         4 * m.indices.size();
  }
  // Textures sharing an image count it each time: an upper bound is enough.
  for (const auto& [name, t] : s.textures) n += t.image ? t.image->rgba.size() : 0;
  for (const std::string& w : s.warnings) n += w.size();
  return n + 256 * (s.materials.size() + s.textures.size() + s.lights.size() + s.cameras.size());
}

}  // namespace

Camera place_camera(const Camera& camera, const glm::dmat4& model) {
  Camera out = camera;
  const glm::dvec3 view = camera.target - camera.eye;
  out.eye = glm::dvec3(model * glm::dvec4(camera.eye, 1.0));
  out.target = glm::dvec3(model * glm::dvec4(camera.target, 1.0));
  const glm::dvec3 up = transform_direction(model, camera.up);
  const double up_length = glm::length(camera.up);
  if (glm::length(up) > 0.0) out.up = up / glm::length(up);
  const double view_length = glm::length(view);
  if (view_length > 0.0) {
    const double scale = glm::length(out.target - out.eye) / view_length;
    if (scale > 0.0 && std::isfinite(scale)) {
      out.near = camera.near * scale;
      out.far = camera.far * scale;
    }
  }
  if (up_length > 0.0) {
    const double scale = glm::length(up) / up_length;
    if (scale > 0.0 && std::isfinite(scale)) out.ortho_height = camera.ortho_height * scale;
  }
  return out;
}

Light place_light(const Light& light, const glm::dmat4& model) {
  Light out = light;
  if (light.position.w == 0.0) {
    out.position = glm::dvec4(transform_direction(model, glm::dvec3(light.position)), 0.0);
  } else {
    out.position = model * glm::dvec4(glm::dvec3(light.position) / light.position.w, 1.0);
  }
  if (light.spot) out.spot->direction = transform_direction(model, light.spot->direction);
  return out;
}

Result<GltfScene> load_gltf(std::span<const std::uint8_t> bytes, const GltfOptions& options) {
  return load_checked(bytes, options, nullptr);
}

Result<GltfScene> load_gltf_file(std::string_view relative, const GltfOptions& options) {
  auto root = AssetRoot::open(options.asset_root);
  if (!root) return root.error();
  auto bytes = root->read(relative, options.limits.max_bytes);
  if (!bytes) return bytes.error();
  GltfOptions o = options;
  o.base_dir = parent_of(relative);
  return load_gltf(bytes.value(), o);
}

// ---- GltfCache -----------------------------------------------------------------------

struct GltfCache::Impl {
  struct Entry {
    std::uint64_t hash = 0;
    std::vector<std::uint8_t> bytes;
    std::string options;
    std::vector<FileStamp> files;
    std::string asset_root;
    std::shared_ptr<const GltfScene> scene;
    std::size_t cost = 0;
  };
  std::size_t max_entries, max_bytes;
  std::list<Entry> entries;  // most recently used first
  std::size_t bytes_kept = 0;
  std::uint64_t hits = 0, misses = 0;

  /// True while every external file the entry was built from is unchanged.
  static bool fresh(const Entry& e) {
    if (e.files.empty()) return true;
    auto root = AssetRoot::open(e.asset_root);
    if (!root) return false;
    for (const FileStamp& f : e.files) {
      auto now = root->stamp(f.path);
      if (!now || !(now.value() == f)) return false;
    }
    return true;
  }

  void evict() {
    while (!entries.empty() && (entries.size() > max_entries || bytes_kept > max_bytes)) {
      bytes_kept -= entries.back().cost;
      entries.pop_back();
    }
  }

  Result<std::shared_ptr<const GltfScene>> load(std::span<const std::uint8_t> bytes,
                                                const GltfOptions& options) {
    const std::uint64_t hash = hash_bytes(bytes);
    const std::string key = options_key(options);
    for (auto it = entries.begin(); it != entries.end(); ++it) {
      if (it->hash != hash || it->options != key || it->bytes.size() != bytes.size() ||
          !std::equal(bytes.begin(), bytes.end(), it->bytes.begin()))
        continue;
      if (!fresh(*it)) {
        bytes_kept -= it->cost;
        entries.erase(it);
        break;
      }
      entries.splice(entries.begin(), entries, it);
      ++hits;
      return entries.front().scene;
    }
    ++misses;
    std::vector<FileStamp> files;
    auto scene = load_checked(bytes, options, &files);
    if (!scene) return scene.error();
    auto shared = std::make_shared<const GltfScene>(std::move(scene.value()));
    Entry e;
    e.hash = hash;
    e.options = key;
    e.files = std::move(files);
    e.asset_root = options.asset_root;
    e.scene = shared;
    e.cost = bytes.size() + scene_bytes(*shared);
    if (e.cost <= max_bytes && max_entries > 0) {
      e.bytes.assign(bytes.begin(), bytes.end());
      bytes_kept += e.cost;
      entries.push_front(std::move(e));
      evict();
    }
    return shared;
  }
};

GltfCache::GltfCache(std::size_t max_entries, std::size_t max_bytes)
    : impl_(std::make_unique<Impl>()) {
  impl_->max_entries = max_entries;
  impl_->max_bytes = max_bytes;
}
GltfCache::~GltfCache() = default;
GltfCache::GltfCache(GltfCache&&) noexcept = default;
GltfCache& GltfCache::operator=(GltfCache&&) noexcept = default;

Result<std::shared_ptr<const GltfScene>> GltfCache::load(std::span<const std::uint8_t> bytes,
                                                         const GltfOptions& options) {
  return impl_->load(bytes, options);
}

Result<std::shared_ptr<const GltfScene>> GltfCache::load_file(std::string_view relative,
                                                              const GltfOptions& options) {
  auto root = AssetRoot::open(options.asset_root);
  if (!root) return root.error();
  auto bytes = root->read(relative, options.limits.max_bytes);
  if (!bytes) return bytes.error();
  GltfOptions o = options;
  o.base_dir = parent_of(relative);
  return impl_->load(bytes.value(), o);
}

std::size_t GltfCache::size() const {
  return impl_->entries.size();
}
std::uint64_t GltfCache::hits() const {
  return impl_->hits;
}
std::uint64_t GltfCache::misses() const {
  return impl_->misses;
}
void GltfCache::clear() {
  impl_->entries.clear();
  impl_->bytes_kept = 0;
}

}  // namespace shadepipe
