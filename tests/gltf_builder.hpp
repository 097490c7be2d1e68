// Small glTF 2.0 assets written by the tests themselves (never downloaded): a builder that
// packs typed arrays into one buffer, adds bufferViews, accessors, meshes, nodes, images,
// samplers and textures, and writes the result as a GLB or as a .gltf with a data: URI (or
// an external .bin).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace shadepipe::testing {

inline std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* const kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v =
        std::uint32_t{bytes[i]} << 16 | std::uint32_t{bytes[i + 1]} << 8 | bytes[i + 2];
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    const std::uint32_t v = std::uint32_t{bytes[i]} << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const std::uint32_t v = std::uint32_t{bytes[i]} << 16 | std::uint32_t{bytes[i + 1]} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

inline void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

/// A GLB from a JSON text and a BIN payload (no BIN chunk when `bin` is empty).
inline std::vector<std::uint8_t> make_glb(const std::string& json_text,
                                          const std::vector<std::uint8_t>& bin) {
  std::string text = json_text;
  while (text.size() % 4 != 0) text += ' ';
  std::vector<std::uint8_t> payload = bin;
  while (payload.size() % 4 != 0) payload.push_back(0);
  const std::size_t total = 12 + 8 + text.size() + (bin.empty() ? 0 : 8 + payload.size());
  std::vector<std::uint8_t> out;
  put_u32(out, 0x46546C67);
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(total));
  put_u32(out, static_cast<std::uint32_t>(text.size()));
  put_u32(out, 0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {
    put_u32(out, static_cast<std::uint32_t>(payload.size()));
    put_u32(out, 0x004E4942);
    out.insert(out.end(), payload.begin(), payload.end());
  }
  return out;
}

inline std::vector<std::uint8_t> bytes_of(const std::string& s) {
  return std::vector<std::uint8_t>(s.begin(), s.end());
}

class GltfBuilder {
 public:
  using json = nlohmann::json;

  json doc = {{"asset", {{"version", "2.0"}}}};
  std::vector<std::uint8_t> bin;

  /// Appends raw bytes (4-byte aligned) as a bufferView of buffer 0; its index.
  int add_view(const void* data, std::size_t size, int stride = 0) {
    while (bin.size() % 4 != 0) bin.push_back(0);
    const std::size_t offset = bin.size();
    const auto* p = static_cast<const std::uint8_t*>(data);
    bin.insert(bin.end(), p, p + size);
    json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", size}};
    if (stride != 0) view["byteStride"] = stride;
    doc["bufferViews"].push_back(view);
    return static_cast<int>(doc["bufferViews"].size()) - 1;
  }

  int add_accessor(int view, int component_type, std::size_t count, const std::string& type,
                   std::size_t offset = 0, bool normalized = false) {
    json a = {{"componentType", component_type}, {"count", count}, {"type", type}};
    if (view >= 0) a["bufferView"] = view;
    if (offset != 0) a["byteOffset"] = offset;
    if (normalized) a["normalized"] = true;
    doc["accessors"].push_back(a);
    return static_cast<int>(doc["accessors"].size()) - 1;
  }

  template <class T>
  int add_array(const std::vector<T>& values, int component_type, const std::string& type,
                std::size_t components, bool normalized = false) {
    const int view = add_view(values.data(), values.size() * sizeof(T));
    return add_accessor(view, component_type, values.size() / components, type, 0, normalized);
  }

  int add_vec3(const std::vector<float>& v) { return add_array(v, 5126, "VEC3", 3); }
  int add_u16_indices(const std::vector<std::uint16_t>& v) {
    return add_array(v, 5123, "SCALAR", 1);
  }
  int add_u32_indices(const std::vector<std::uint32_t>& v) {
    return add_array(v, 5125, "SCALAR", 1);
  }

  /// A mesh with one triangle primitive; its index.
  int add_mesh(int position, int normal = -1, int indices = -1, int material = -1, int mode = -1) {
    json prim = {{"attributes", {{"POSITION", position}}}};
    if (normal >= 0) prim["attributes"]["NORMAL"] = normal;
    if (indices >= 0) prim["indices"] = indices;
    if (material >= 0) prim["material"] = material;
    if (mode >= 0) prim["mode"] = mode;
    doc["meshes"].push_back({{"primitives", json::array({prim})}});
    return static_cast<int>(doc["meshes"].size()) - 1;
  }

  /// A mesh with one primitive given whole (attributes, indices, mode, material, targets);
  /// its index.
  int add_primitive(json primitive) {
    doc["meshes"].push_back({{"primitives", json::array({std::move(primitive)})}});
    return static_cast<int>(doc["meshes"].size()) - 1;
  }

  /// An image whose bytes lie in a bufferView of buffer 0; its index.
  int add_image(const std::vector<std::uint8_t>& bytes, const std::string& mime_type) {
    const int view = add_view(bytes.data(), bytes.size());
    doc["images"].push_back({{"bufferView", view}, {"mimeType", mime_type}});
    return static_cast<int>(doc["images"].size()) - 1;
  }

  int add_sampler(json sampler) {
    doc["samplers"].push_back(std::move(sampler));
    return static_cast<int>(doc["samplers"].size()) - 1;
  }

  int add_texture(json texture) {
    doc["textures"].push_back(std::move(texture));
    return static_cast<int>(doc["textures"].size()) - 1;
  }

  int add_node(json node) {
    doc["nodes"].push_back(std::move(node));
    return static_cast<int>(doc["nodes"].size()) - 1;
  }

  void add_scene(std::vector<int> roots, const std::string& name = {}) {
    json scene = {{"nodes", roots}};
    if (!name.empty()) scene["name"] = name;
    doc["scenes"].push_back(scene);
  }

  int add_material(json material) {
    doc["materials"].push_back(std::move(material));
    return static_cast<int>(doc["materials"].size()) - 1;
  }

  int add_light(json light) {
    doc["extensions"]["KHR_lights_punctual"]["lights"].push_back(std::move(light));
    return static_cast<int>(doc["extensions"]["KHR_lights_punctual"]["lights"].size()) - 1;
  }

  int add_camera(json camera) {
    doc["cameras"].push_back(std::move(camera));
    return static_cast<int>(doc["cameras"].size()) - 1;
  }

  /// The asset as a GLB (buffer 0 is the BIN chunk).
  std::vector<std::uint8_t> glb() const {
    json d = doc;
    if (!bin.empty()) d["buffers"] = json::array({{{"byteLength", bin.size()}}});
    return make_glb(d.dump(), bin);
  }

  /// The asset as .gltf text, buffer 0 a data: URI (or `uri` when given).
  std::string gltf(const std::string& uri = {}) const {
    json d = doc;
    if (!bin.empty()) {
      d["buffers"] = json::array(
          {{{"byteLength", bin.size()},
            {"uri", uri.empty() ? "data:application/octet-stream;base64," + base64(bin) : uri}}});
    }
    return d.dump();
  }
};

/// A unit cube (edge 1, centred) with 24 vertices, normals and 36 ushort indices, in the
/// vertex order of shadepipe's own CubeMesh faces (+x, -x, +y, -y, +z, -z).
struct CubeArrays {
  std::vector<float> positions, normals;
  std::vector<std::uint16_t> indices;
};

inline CubeArrays cube_arrays() {
  CubeArrays c;
  struct Face {
    float n[3], u[3], v[3];
  };
  const Face faces[6] = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                         {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}}, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
                         {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}, {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}};
  const float su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
  for (const Face& f : faces) {
    const auto base = static_cast<std::uint16_t>(c.positions.size() / 3);
    for (int k = 0; k < 4; ++k) {
      for (int a = 0; a < 3; ++a) {
        c.positions.push_back(0.5f * (f.n[a] + su[k] * f.u[a] + sv[k] * f.v[a]));
        c.normals.push_back(f.n[a]);
      }
    }
    for (const int i : {0, 1, 2, 0, 2, 3})
      c.indices.push_back(static_cast<std::uint16_t>(base + i));
  }
  return c;
}

}  // namespace shadepipe::testing
