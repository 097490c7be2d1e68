// The checks that stand between client bytes and tinygltf (see gltf_document.hpp).
//
// The checks throw the JSON reader's JsonFailure (shadepipe/json/reader.hpp), which
// parse_document turns into its Error, as the request parser does: the JSON has dozens of
// places where a value can be refused. Every check names the JSON pointer of the value it
// refuses, first ("/accessors/3/count: must be at least 1": json_reader::kGltfWording).
// Integer fields must be written as integers (`12`, not `12.0` or `1.2e1`): tinygltf reads those as
// absent, so accepting them would let the checked value and the parsed one differ.
#include "gltf/gltf_document.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <new>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include <shadepipe/json/reader.hpp>

namespace shadepipe::gltf_detail {
namespace {

using json = nlohmann::json;
using namespace std::string_view_literals;

using json_reader::fail;
using json_reader::JsonFailure;
using json_reader::kGltfWording;

/// The refusal of the value at `path`: "PATH: MESSAGE" ("glTF: MESSAGE" at the root),
/// invalid_gltf.
[[noreturn]] void bad(const std::string& path, const std::string& message) {
  kGltfWording.refuse(path, message);
}

/// The value `v` at `path`, for the library's readers.
json_reader::Field field(const json& v, const std::string& path) {
  return json_reader::Field{&v, path, &kGltfWording};
}

// ---- the GLB container ---------------------------------------------------------------

constexpr std::uint32_t kGlbMagic = 0x46546C67;  // "glTF"
constexpr std::uint32_t kChunkJson = 0x4E4F534A;
constexpr std::uint32_t kChunkBin = 0x004E4942;

std::uint32_t le32(std::span<const std::uint8_t> b, std::size_t offset) {
  return std::uint32_t{b[offset]} | std::uint32_t{b[offset + 1]} << 8 |
         std::uint32_t{b[offset + 2]} << 16 | std::uint32_t{b[offset + 3]} << 24;
}

void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

struct Container {
  bool binary = false;
  std::string_view json;
  std::span<const std::uint8_t> bin;
  bool has_bin = false;
};

bool is_glb(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= 4 && le32(bytes, 0) == kGlbMagic;
}

Container split(std::span<const std::uint8_t> bytes) {
  Container c;
  if (!is_glb(bytes)) {
    c.json = std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    return c;
  }
  c.binary = true;
  if (bytes.size() < 20) bad("", "a GLB needs a 12-byte header and a JSON chunk");
  if (le32(bytes, 4) != 2)
    bad("", "GLB version " + std::to_string(le32(bytes, 4)) + " is not supported (only 2)");
  const std::uint64_t length = le32(bytes, 8);
  if (length != bytes.size())
    bad("", "the GLB header says " + std::to_string(length) + " bytes but there are " +
                std::to_string(bytes.size()));
  const std::uint64_t json_length = le32(bytes, 12);
  if (le32(bytes, 16) != kChunkJson) bad("", "the first GLB chunk is not JSON");
  if (json_length == 0 || 20 + json_length > length)
    bad("",
        "the GLB JSON chunk (" + std::to_string(json_length) + " bytes) does not fit in the file");
  c.json = std::string_view(reinterpret_cast<const char*>(bytes.data()) + 20,
                            static_cast<std::size_t>(json_length));
  // The chunk is padded with spaces; some writers pad with NULs, which JSON does not allow.
  while (!c.json.empty() && (c.json.back() == '\0' || c.json.back() == ' '))
    c.json.remove_suffix(1);
  const std::uint64_t next = (20 + json_length + 3) / 4 * 4;
  if (next + 8 <= length) {
    const std::uint64_t bin_length = le32(bytes, static_cast<std::size_t>(next));
    const std::uint32_t type = le32(bytes, static_cast<std::size_t>(next + 4));
    if (type == kChunkBin) {
      if (next + 8 + bin_length > length)
        bad("", "the GLB BIN chunk (" + std::to_string(bin_length) +
                    " bytes) runs past the end of the file");
      c.bin =
          bytes.subspan(static_cast<std::size_t>(next + 8), static_cast<std::size_t>(bin_length));
      c.has_bin = true;
    }
  }
  return c;
}

/// A GLB built from checked parts, so tinygltf's own header arithmetic meets only
/// well-formed input.
std::vector<std::uint8_t> assemble_glb(const std::string& json_text,
                                       std::span<const std::uint8_t> bin, bool has_bin) {
  const std::size_t json_padded = (json_text.size() + 3) / 4 * 4;
  const std::size_t bin_padded = has_bin ? std::max<std::size_t>(4, (bin.size() + 3) / 4 * 4) : 0;
  const std::size_t total = 12 + 8 + json_padded + (has_bin ? 8 + bin_padded : 0);
  if (total > std::numeric_limits<std::uint32_t>::max())
    fail(ErrorCode::limit_exceeded, "the GLB is larger than 4 GiB", "");
  std::vector<std::uint8_t> out;
  out.reserve(total);
  put32(out, kGlbMagic);
  put32(out, 2);
  put32(out, static_cast<std::uint32_t>(total));
  put32(out, static_cast<std::uint32_t>(json_padded));
  put32(out, kChunkJson);
  out.insert(out.end(), json_text.begin(), json_text.end());
  out.resize(20 + json_padded, ' ');
  if (has_bin) {
    put32(out, static_cast<std::uint32_t>(bin_padded));
    put32(out, kChunkBin);
    out.insert(out.end(), bin.begin(), bin.end());
    out.resize(total, 0);
  }
  return out;
}

// ---- field readers -------------------------------------------------------------------

[[noreturn]] void wrong_type(const json& v, const std::string& path, std::string_view expected) {
  json_reader::wrong_type(field(v, path), expected);
}

const json* member(const json& o, std::string_view key) {
  const auto it = o.find(key);
  return it == o.end() ? nullptr : &*it;
}

void expect_object(const json& v, const std::string& path) {
  json_reader::expect_object(field(v, path));
}

/// A non-negative integer written as one, at most `max`.
std::uint64_t uint_value(const json& v, const std::string& path, std::uint64_t max) {
  if (v.is_number_integer() && !v.is_number_unsigned())
    bad(path, "must not be negative, got " + v.dump());
  if (v.is_number_float())
    bad(path, "must be an integer written without a fraction or exponent, got " + v.dump());
  if (!v.is_number_unsigned()) wrong_type(v, path, "an integer");
  const auto u = v.get<std::uint64_t>();
  if (u > max)
    bad(path, "is " + std::to_string(u) + ", over the maximum of " + std::to_string(max));
  return u;
}

std::optional<std::uint64_t> uint_field(const json& o, std::string_view key,
                                        const std::string& path, std::uint64_t max) {
  const json* v = member(o, key);
  if (v == nullptr) return std::nullopt;
  return uint_value(*v, pointer_append(path, key), max);
}

std::uint64_t required_uint(const json& o, std::string_view key, const std::string& path,
                            std::uint64_t max) {
  const auto v = uint_field(o, key, path, max);
  if (!v) bad(pointer_append(path, key), "is required");
  return *v;
}

/// An index into a section of `count` elements ("an accessor" names it in messages).
int index_value(const json& v, const std::string& path, std::size_t count, std::string_view what) {
  const std::uint64_t i = uint_value(v, path, INT_MAX);
  if (i >= count)
    bad(path, "names " + std::string(what) + " " + std::to_string(i) + ", but the asset has " +
                  std::to_string(count));
  return static_cast<int>(i);
}

int index_field(const json& o, std::string_view key, const std::string& path, std::size_t count,
                std::string_view what, bool required = false) {
  const json* v = member(o, key);
  if (v == nullptr) {
    if (required) bad(pointer_append(path, key), "is required");
    return -1;
  }
  return index_value(*v, pointer_append(path, key), count, what);
}

double number_value(const json& v, const std::string& path) {
  return json_reader::number(field(v, path));
}

std::optional<double> number_field(const json& o, std::string_view key, const std::string& path,
                                   double lo, double hi) {
  const json* v = member(o, key);
  if (v == nullptr) return std::nullopt;
  const std::string p = pointer_append(path, key);
  const double x = number_value(*v, p);
  if (x < lo || x > hi)
    bad(p, "must be in [" + json(lo).dump() + ", " + json(hi).dump() + "], got " + v->dump());
  return x;
}

/// An array of exactly `n` finite numbers, each in [lo, hi].
void numbers_field(const json& o, std::string_view key, const std::string& path, std::size_t n,
                   double lo = -std::numeric_limits<double>::max(),
                   double hi = std::numeric_limits<double>::max()) {
  const json* v = member(o, key);
  if (v == nullptr) return;
  const std::string p = pointer_append(path, key);
  if (!v->is_array() || v->size() != n)
    bad(p, "expected an array of " + std::to_string(n) + " numbers, got " +
               (v->is_array() ? std::to_string(v->size()) + " elements"
                              : std::string(json_reader::type_name(*v))));
  for (std::size_t i = 0; i < n; ++i) {
    const double x = number_value((*v)[i], pointer_append(p, i));
    if (x < lo || x > hi)
      bad(pointer_append(p, i),
          "must be in [" + json(lo).dump() + ", " + json(hi).dump() + "], got " + (*v)[i].dump());
  }
}

void string_field(const json& o, std::string_view key, const std::string& path) {
  const json* v = member(o, key);
  if (v != nullptr && !v->is_string()) wrong_type(*v, pointer_append(path, key), "a string");
}

void bool_field(const json& o, std::string_view key, const std::string& path) {
  const json* v = member(o, key);
  if (v != nullptr && !v->is_boolean()) wrong_type(*v, pointer_append(path, key), "a boolean");
}

std::string enum_field(const json& o, std::string_view key, const std::string& path,
                       std::span<const std::string_view> allowed, bool required) {
  const json* v = member(o, key);
  const std::string p = pointer_append(path, key);
  if (v == nullptr) {
    if (required) bad(p, "is required");
    return {};
  }
  if (!v->is_string()) wrong_type(*v, p, "a string");
  const auto s = v->get<std::string>();
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end()) {
    std::string list;
    for (std::size_t i = 0; i < allowed.size(); ++i)
      list += (i > 0 ? ", \"" : "\"") + std::string(allowed[i]) + "\"";
    bad(p, "is " + v->dump() + ", expected one of " + list);
  }
  return s;
}

/// The array `key` of `o` (absent: nullptr); every element must be an object when
/// `objects` is set.
const json* array_field(const json& o, std::string_view key, const std::string& path,
                        bool objects) {
  const json* v = member(o, key);
  if (v == nullptr) return nullptr;
  const std::string p = pointer_append(path, key);
  if (!v->is_array()) wrong_type(*v, p, "an array");
  if (objects)
    for (std::size_t i = 0; i < v->size(); ++i) expect_object((*v)[i], pointer_append(p, i));
  return v;
}

std::size_t count_of(const json* array) {
  return array == nullptr ? 0 : array->size();
}

// ---- URIs ----------------------------------------------------------------------------

/// The data: URI prefixes tinygltf decodes. Anything else starting with "data:" it would
/// treat as a file name, so it is refused here.
constexpr std::array kDataPrefixes{"data:application/octet-stream;base64,"sv,
                                   "data:application/gltf-buffer;base64,"sv,
                                   "data:image/jpeg;base64,"sv,
                                   "data:image/png;base64,"sv,
                                   "data:image/bmp;base64,"sv,
                                   "data:image/gif;base64,"sv,
                                   "data:text/plain;base64,"sv};

/// Bytes tinygltf's base64 decoder produces from `payload` (it stops at the first '=' or
/// non-alphabet character).
std::uint64_t base64_length(std::string_view payload) {
  std::uint64_t n = 0;
  for (const char c : payload) {
    const bool alphabet = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                          (c >= '0' && c <= '9') || c == '+' || c == '/';
    if (!alphabet) break;
    ++n;
  }
  const std::uint64_t r = n % 4;
  return n / 4 * 3 + (r == 2 ? 1 : r == 3 ? 2 : 0);
}

// ---- the document checks -------------------------------------------------------------

constexpr std::array kSupportedRequired{
    "KHR_lights_punctual"sv,   "KHR_materials_emissive_strength"sv,
    "KHR_mesh_quantization"sv, "KHR_texture_transform"sv,
    "KHR_texture_basisu"sv,    "EXT_texture_webp"sv};
constexpr std::array kComponentTypes{5120, 5121, 5122, 5123, 5125, 5126};
constexpr std::array kAccessorTypes{"SCALAR"sv, "VEC2"sv, "VEC3"sv, "VEC4"sv,
                                    "MAT2"sv,   "MAT3"sv, "MAT4"sv};
constexpr std::array kCameraTypes{"perspective"sv, "orthographic"sv};
constexpr std::array kAlphaModes{"OPAQUE"sv, "MASK"sv, "BLEND"sv};
constexpr std::array kLightTypes{"directional"sv, "point"sv, "spot"sv};
/// Extensions whose content is drawn (or, for KHR_mesh_quantization, read); every other name
/// in extensionsUsed gets a note.
constexpr std::array kSupportedUsed{"KHR_lights_punctual"sv, "KHR_materials_emissive_strength"sv,
                                    "KHR_mesh_quantization"sv, "KHR_texture_transform"sv};
/// Sections tinygltf never sees: textures, samplers and images are read by the checks here
/// (tinygltf's image loading trusts its offsets), animations and skins are not drawn.
constexpr std::array kUnusedSections{"images"sv, "textures"sv, "samplers"sv, "animations"sv,
                                     "skins"sv};
constexpr std::array kMagFilters{9728, 9729};
constexpr std::array kMinFilters{9728, 9729, 9984, 9985, 9986, 9987};
constexpr std::array kWraps{33071, 33648, 10497};

struct Counts {
  std::size_t buffers = 0, views = 0, accessors = 0, meshes = 0, nodes = 0, scenes = 0, cameras = 0,
              materials = 0, lights = 0, textures = 0, samplers = 0, images = 0;
};

class Checker {
 public:
  Checker(const json& doc, const Container& container, const GltfOptions& options,
          const AssetRoot* root)
      : doc_(doc), container_(container), options_(options), root_(root) {}

  /// Decoded external URI -> the pointer of the buffer that names it (for FsCallback errors).
  std::map<std::string, std::string> external_uris;
  /// Read from the sections tinygltf does not see (gltf_document.hpp).
  std::vector<MaterialTextures> material_textures;
  std::vector<TextureEntry> textures;
  std::vector<SamplerEntry> samplers;
  std::vector<ImageEntry> images;
  std::vector<Note> notes;

  void run() {
    expect_object(doc_, "");
    check_asset();
    check_extensions_required();
    buffers_ = array_field(doc_, "buffers", "", true);
    views_ = array_field(doc_, "bufferViews", "", true);
    accessors_ = array_field(doc_, "accessors", "", true);
    meshes_ = array_field(doc_, "meshes", "", true);
    nodes_ = array_field(doc_, "nodes", "", true);
    scenes_ = array_field(doc_, "scenes", "", true);
    cameras_ = array_field(doc_, "cameras", "", true);
    materials_ = array_field(doc_, "materials", "", true);
    lights_ = lights_array();
    textures_ = array_field(doc_, "textures", "", true);
    samplers_ = array_field(doc_, "samplers", "", true);
    images_ = array_field(doc_, "images", "", true);
    n_ = Counts{count_of(buffers_), count_of(views_),    count_of(accessors_), count_of(meshes_),
                count_of(nodes_),   count_of(scenes_),   count_of(cameras_),   count_of(materials_),
                count_of(lights_),  count_of(textures_), count_of(samplers_),  count_of(images_)};
    check_buffers();
    check_views();
    check_accessors();
    check_meshes();
    check_nodes();
    check_scenes();
    check_cameras();
    check_materials();
    check_lights();
    check_samplers();
    check_images();
    check_textures();
    note_left_out();
  }

 private:
  void check_asset() {
    const json* asset = member(doc_, "asset");
    if (asset == nullptr) bad("/asset", "is required");
    expect_object(*asset, "/asset");
    const json* version = member(*asset, "version");
    if (version == nullptr) bad("/asset/version", "is required");
    if (!version->is_string()) wrong_type(*version, "/asset/version", "a string");
    const auto v = version->get<std::string>();
    if (!v.starts_with("2.")) bad("/asset/version", "is \"" + v + "\"; only glTF 2.x is supported");
    if (const json* min = member(*asset, "minVersion")) {
      if (!min->is_string()) wrong_type(*min, "/asset/minVersion", "a string");
      if (min->get<std::string>() != "2.0")
        bad("/asset/minVersion", "is " + min->dump() + "; only glTF 2.0 is supported");
    }
  }

  void check_extensions_required() {
    const json* used = array_field(doc_, "extensionsUsed", "", false);
    for (std::size_t i = 0; i < count_of(used); ++i)
      if (!(*used)[i].is_string())
        wrong_type((*used)[i], pointer_append("/extensionsUsed", i), "a string");
    const json* required = array_field(doc_, "extensionsRequired", "", false);
    for (std::size_t i = 0; i < count_of(required); ++i) {
      const std::string p = pointer_append("/extensionsRequired", i);
      if (!(*required)[i].is_string()) wrong_type((*required)[i], p, "a string");
      const auto name = (*required)[i].get<std::string>();
      if (std::find(kSupportedRequired.begin(), kSupportedRequired.end(), name) ==
          kSupportedRequired.end())
        bad(p, "the asset requires the extension \"" + name +
                   "\", which shadepipe does not "
                   "support (supported: KHR_lights_punctual, KHR_materials_emissive_strength, "
                   "KHR_mesh_quantization, KHR_texture_transform; KHR_texture_basisu and "
                   "EXT_texture_webp are accepted, their textures left out)");
    }
  }

  const json* lights_array() {
    const json* ext = member(doc_, "extensions");
    if (ext == nullptr) return nullptr;
    expect_object(*ext, "/extensions");
    const json* khr = member(*ext, "KHR_lights_punctual");
    if (khr == nullptr) return nullptr;
    expect_object(*khr, "/extensions/KHR_lights_punctual");
    return array_field(*khr, "lights", "/extensions/KHR_lights_punctual", true);
  }

  void check_buffers() {
    for (std::size_t i = 0; i < n_.buffers; ++i) {
      const json& b = (*buffers_)[i];
      const std::string p = pointer_append("/buffers", i);
      const std::uint64_t length = required_uint(b, "byteLength", p, options_.limits.max_bytes);
      if (length == 0) bad(pointer_append(p, "byteLength"), "must be at least 1");
      string_field(b, "name", p);
      const json* uri = member(b, "uri");
      if (uri == nullptr) {
        if (!container_.binary)
          bad(pointer_append(p, "uri"),
              "is required in a .gltf (only a GLB's buffer 0 may omit it)");
        if (i != 0)
          bad(pointer_append(p, "uri"),
              "is required: only buffer 0 of a GLB refers to its BIN chunk");
        if (!container_.has_bin) bad(p, "refers to the GLB's BIN chunk, but the GLB has none");
        if (length > container_.bin.size())
          bad(pointer_append(p, "byteLength"),
              "is " + std::to_string(length) + ", but the BIN chunk has " +
                  std::to_string(container_.bin.size()) + " bytes");
        continue;
      }
      const std::string up = pointer_append(p, "uri");
      if (!uri->is_string()) wrong_type(*uri, up, "a string");
      const auto text = uri->get<std::string>();
      if (text.starts_with("data:")) {
        const auto prefix = std::find_if(kDataPrefixes.begin(), kDataPrefixes.end(),
                                         [&](std::string_view d) { return text.starts_with(d); });
        if (prefix == kDataPrefixes.end())
          bad(up,
              "a data: URI must be base64 with the media type application/octet-stream "
              "or application/gltf-buffer");
        const std::uint64_t decoded = base64_length(std::string_view(text).substr(prefix->size()));
        if (decoded != length)
          bad(pointer_append(p, "byteLength"), "is " + std::to_string(length) +
                                                   ", but the data: URI holds " +
                                                   std::to_string(decoded) + " bytes");
        continue;
      }
      if (root_ == nullptr)
        fail(ErrorCode::asset_denied,
             up + ": the buffer refers to the file " + uri->dump() +
                 ", but file references are refused: no asset root is configured (the server's "
                 "--asset-root DIR); embed the data in a GLB or a data: URI",
             up);
      const std::string decoded = url_decode(text);
      if (auto s = check_relative_reference(decoded, up); !s) {
        const std::string decoded_note =
            decoded == text ? std::string() : " (percent-decoded from " + uri->dump() + ")";
        fail(ErrorCode::asset_denied, up + ": " + s.error().message + decoded_note, up);
      }
      external_uris.emplace(decoded, up);
    }
  }

  void check_views() {
    for (std::size_t i = 0; i < n_.views; ++i) {
      const json& v = (*views_)[i];
      const std::string p = pointer_append("/bufferViews", i);
      const int buffer = index_field(v, "buffer", p, n_.buffers, "buffer", true);
      const std::uint64_t offset = uint_field(v, "byteOffset", p, UINT64_MAX / 4).value_or(0);
      const std::uint64_t length = required_uint(v, "byteLength", p, UINT64_MAX / 4);
      if (length == 0) bad(pointer_append(p, "byteLength"), "must be at least 1");
      if (const auto stride = uint_field(v, "byteStride", p, 252)) {
        if (*stride < 4 || *stride % 4 != 0)
          bad(pointer_append(p, "byteStride"),
              "must be a multiple of 4 in [4, 252], got " + std::to_string(*stride));
      }
      (void)uint_field(v, "target", p, INT_MAX);
      string_field(v, "name", p);
      const std::uint64_t size = (*buffers_)[static_cast<std::size_t>(buffer)]["byteLength"];
      if (offset >= size)
        bad(pointer_append(p, "byteOffset"),
            "is " + std::to_string(offset) + ", beyond the end of buffer " +
                std::to_string(buffer) + " (" + std::to_string(size) + " bytes)");
      if (length > size - offset)
        bad(pointer_append(p, "byteLength"),
            "is " + std::to_string(length) + ": offset " + std::to_string(offset) +
                " + length runs past the end of "
                "buffer " +
                std::to_string(buffer) + " (" + std::to_string(size) + " bytes)");
    }
  }

  void check_accessors() {
    for (std::size_t i = 0; i < n_.accessors; ++i) {
      const json& a = (*accessors_)[i];
      const std::string p = pointer_append("/accessors", i);
      (void)index_field(a, "bufferView", p, n_.views, "bufferView");
      (void)uint_field(a, "byteOffset", p, UINT64_MAX / 4);
      const std::uint64_t type = required_uint(a, "componentType", p, INT_MAX);
      if (std::find(kComponentTypes.begin(), kComponentTypes.end(), type) == kComponentTypes.end())
        bad(pointer_append(p, "componentType"),
            "is " + std::to_string(type) +
                ", not one of 5120 (BYTE), "
                "5121 (UNSIGNED_BYTE), 5122 (SHORT), 5123 "
                "(UNSIGNED_SHORT), 5125 (UNSIGNED_INT), 5126 (FLOAT)");
      bool_field(a, "normalized", p);
      const std::uint64_t count = required_uint(a, "count", p, UINT64_MAX / 4);
      if (count == 0) bad(pointer_append(p, "count"), "must be at least 1");
      (void)enum_field(a, "type", p, kAccessorTypes, true);
      string_field(a, "name", p);
      check_bounds_array(a, "min", p);
      check_bounds_array(a, "max", p);
      if (const json* sparse = member(a, "sparse"))
        check_sparse(*sparse, pointer_append(p, "sparse"), count);
    }
  }

  void check_bounds_array(const json& a, std::string_view key, const std::string& p) {
    const json* v = member(a, key);
    if (v == nullptr) return;
    if (!v->is_array() || v->size() > 16)
      wrong_type(*v, pointer_append(p, key), "an array of 1 to 16 numbers");
    for (std::size_t k = 0; k < v->size(); ++k)
      (void)number_value((*v)[k], pointer_append(pointer_append(p, key), k));
  }

  void check_sparse(const json& s, const std::string& p, std::uint64_t accessor_count) {
    expect_object(s, p);
    const std::uint64_t count = required_uint(s, "count", p, INT_MAX);
    if (count == 0 || count > accessor_count)
      bad(pointer_append(p, "count"), "must be in [1, " + std::to_string(accessor_count) +
                                          "] (the accessor's count), got " + std::to_string(count));
    const json* indices = member(s, "indices");
    if (indices == nullptr) bad(pointer_append(p, "indices"), "is required");
    const std::string ip = pointer_append(p, "indices");
    expect_object(*indices, ip);
    (void)index_field(*indices, "bufferView", ip, n_.views, "bufferView", true);
    (void)uint_field(*indices, "byteOffset", ip, INT_MAX);
    const std::uint64_t type = required_uint(*indices, "componentType", ip, INT_MAX);
    if (type != 5121 && type != 5123 && type != 5125)
      bad(pointer_append(ip, "componentType"), "is " + std::to_string(type) +
                                                   ", not one of 5121 "
                                                   "(UNSIGNED_BYTE), 5123 (UNSIGNED_SHORT), 5125 "
                                                   "(UNSIGNED_INT)");
    const json* values = member(s, "values");
    if (values == nullptr) bad(pointer_append(p, "values"), "is required");
    const std::string vp = pointer_append(p, "values");
    expect_object(*values, vp);
    (void)index_field(*values, "bufferView", vp, n_.views, "bufferView", true);
    (void)uint_field(*values, "byteOffset", vp, INT_MAX);
  }

  void check_meshes() {
    for (std::size_t m = 0; m < n_.meshes; ++m) {
      const json& mesh = (*meshes_)[m];
      const std::string p = pointer_append("/meshes", m);
      string_field(mesh, "name", p);
      const json* prims = array_field(mesh, "primitives", p, true);
      if (prims == nullptr || prims->empty())
        bad(pointer_append(p, "primitives"), "needs at least one primitive");
      for (std::size_t k = 0; k < prims->size(); ++k) {
        const json& prim = (*prims)[k];
        const std::string pp = pointer_append(pointer_append(p, "primitives"), k);
        const json* attributes = member(prim, "attributes");
        if (attributes == nullptr) bad(pointer_append(pp, "attributes"), "is required");
        expect_object(*attributes, pointer_append(pp, "attributes"));
        for (const auto& [name, value] : attributes->items())
          (void)index_value(value, pointer_append(pointer_append(pp, "attributes"), name),
                            n_.accessors, "accessor");
        (void)index_field(prim, "indices", pp, n_.accessors, "accessor");
        (void)index_field(prim, "material", pp, n_.materials, "material");
        if (const auto mode = uint_field(prim, "mode", pp, INT_MAX); mode && *mode > 6)
          bad(pointer_append(pp, "mode"), "must be in [0, 6], got " + std::to_string(*mode));
        if (const json* targets = array_field(prim, "targets", pp, true)) {
          for (std::size_t t = 0; t < targets->size(); ++t)
            for (const auto& [name, value] : (*targets)[t].items())
              (void)index_value(
                  value, pointer_append(pointer_append(pointer_append(pp, "targets"), t), name),
                  n_.accessors, "accessor");
        }
      }
    }
  }

  void check_nodes() {
    for (std::size_t n = 0; n < n_.nodes; ++n) {
      const json& node = (*nodes_)[n];
      const std::string p = pointer_append("/nodes", n);
      string_field(node, "name", p);
      if (const json* children = array_field(node, "children", p, false)) {
        for (std::size_t c = 0; c < children->size(); ++c)
          (void)index_value((*children)[c], pointer_append(pointer_append(p, "children"), c),
                            n_.nodes, "node");
      }
      (void)index_field(node, "mesh", p, n_.meshes, "mesh");
      (void)index_field(node, "camera", p, n_.cameras, "camera");
      (void)uint_field(node, "skin", p, INT_MAX);
      numbers_field(node, "matrix", p, 16);
      numbers_field(node, "translation", p, 3);
      numbers_field(node, "rotation", p, 4, -1.0, 1.0);
      numbers_field(node, "scale", p, 3);
      if (member(node, "matrix") != nullptr &&
          (member(node, "translation") || member(node, "rotation") || member(node, "scale")))
        bad(pointer_append(p, "matrix"),
            "a node has either a matrix or translation/rotation/scale, not both");
      if (const json* ext = member(node, "extensions")) {
        expect_object(*ext, pointer_append(p, "extensions"));
        if (const json* khr = member(*ext, "KHR_lights_punctual")) {
          const std::string kp =
              pointer_append(pointer_append(p, "extensions"), "KHR_lights_punctual");
          expect_object(*khr, kp);
          (void)index_field(*khr, "light", kp, n_.lights, "light", true);
        }
      }
    }
  }

  void check_scenes() {
    for (std::size_t s = 0; s < n_.scenes; ++s) {
      const json& scene = (*scenes_)[s];
      const std::string p = pointer_append("/scenes", s);
      string_field(scene, "name", p);
      if (const json* roots = array_field(scene, "nodes", p, false)) {
        for (std::size_t r = 0; r < roots->size(); ++r)
          (void)index_value((*roots)[r], pointer_append(pointer_append(p, "nodes"), r), n_.nodes,
                            "node");
      }
    }
    (void)index_field(doc_, "scene", "", n_.scenes, "scene");
  }

  void check_cameras() {
    constexpr double kMax = std::numeric_limits<double>::max();
    for (std::size_t c = 0; c < n_.cameras; ++c) {
      const json& cam = (*cameras_)[c];
      const std::string p = pointer_append("/cameras", c);
      string_field(cam, "name", p);
      const std::string type = enum_field(cam, "type", p, kCameraTypes, true);
      const json* params = member(cam, type);
      const std::string pp = pointer_append(p, type);
      if (params == nullptr) bad(pp, "is required for a camera of type \"" + type + "\"");
      expect_object(*params, pp);
      if (type == "perspective") {
        const auto yfov = number_field(*params, "yfov", pp, 0.0, kMax);
        if (!yfov || !(*yfov > 0.0 && *yfov < std::numbers::pi))
          bad(pointer_append(pp, "yfov"), "is required and must be in (0, pi) radians");
        const auto znear = number_field(*params, "znear", pp, 0.0, kMax);
        if (!znear || !(*znear > 0.0))
          bad(pointer_append(pp, "znear"), "is required and must be above 0");
        const auto zfar = number_field(*params, "zfar", pp, 0.0, kMax);
        if (zfar && !(*zfar > *znear))
          bad(pointer_append(pp, "zfar"), "must be greater than znear");
        const auto aspect = number_field(*params, "aspectRatio", pp, 0.0, kMax);
        if (aspect && !(*aspect > 0.0)) bad(pointer_append(pp, "aspectRatio"), "must be above 0");
      } else {
        const auto xmag = number_field(*params, "xmag", pp, -kMax, kMax);
        const auto ymag = number_field(*params, "ymag", pp, -kMax, kMax);
        if (!xmag || *xmag == 0.0) bad(pointer_append(pp, "xmag"), "is required and must not be 0");
        if (!ymag || *ymag == 0.0) bad(pointer_append(pp, "ymag"), "is required and must not be 0");
        const auto znear = number_field(*params, "znear", pp, 0.0, kMax);
        if (!znear) bad(pointer_append(pp, "znear"), "is required");
        const auto zfar = number_field(*params, "zfar", pp, 0.0, kMax);
        if (!zfar || !(*zfar > *znear))
          bad(pointer_append(pp, "zfar"), "is required and must be greater than znear");
      }
    }
  }

  void check_materials() {
    constexpr double kMax = std::numeric_limits<double>::max();
    for (std::size_t m = 0; m < n_.materials; ++m) {
      const json& mat = (*materials_)[m];
      const std::string p = pointer_append("/materials", m);
      string_field(mat, "name", p);
      MaterialTextures uses;
      if (const json* pbr = member(mat, "pbrMetallicRoughness")) {
        const std::string pp = pointer_append(p, "pbrMetallicRoughness");
        expect_object(*pbr, pp);
        numbers_field(*pbr, "baseColorFactor", pp, 4, 0.0, 1.0);
        (void)number_field(*pbr, "metallicFactor", pp, 0.0, 1.0);
        (void)number_field(*pbr, "roughnessFactor", pp, 0.0, 1.0);
        uses.base_color = texture_info(*pbr, "baseColorTexture", pp);
        if (texture_info(*pbr, "metallicRoughnessTexture", pp))
          uses.others.push_back(pointer_append(pp, "metallicRoughnessTexture"));
      }
      for (const std::string_view slot :
           {"normalTexture"sv, "occlusionTexture"sv, "emissiveTexture"sv})
        if (texture_info(mat, slot, p)) uses.others.push_back(pointer_append(p, slot));
      material_textures.push_back(std::move(uses));
      numbers_field(mat, "emissiveFactor", p, 3, 0.0, 1.0);
      (void)enum_field(mat, "alphaMode", p, kAlphaModes, false);
      (void)number_field(mat, "alphaCutoff", p, 0.0, kMax);
      bool_field(mat, "doubleSided", p);
      if (const json* ext = member(mat, "extensions")) {
        expect_object(*ext, pointer_append(p, "extensions"));
        if (const json* strength = member(*ext, "KHR_materials_emissive_strength")) {
          const std::string sp =
              pointer_append(pointer_append(p, "extensions"), "KHR_materials_emissive_strength");
          expect_object(*strength, sp);
          (void)number_field(*strength, "emissiveStrength", sp, 0.0, kMax);
        }
      }
    }
  }

  /// The textureInfo `key` of `o`, checked (index, texCoord, KHR_texture_transform).
  std::optional<TextureRef> texture_info(const json& o, std::string_view key,
                                         const std::string& path) {
    const json* info = member(o, key);
    if (info == nullptr) return std::nullopt;
    TextureRef out;
    out.pointer = pointer_append(path, key);
    expect_object(*info, out.pointer);
    out.texture = index_field(*info, "index", out.pointer, n_.textures, "texture", true);
    out.tex_coord = uint_field(*info, "texCoord", out.pointer, INT_MAX).value_or(0);
    const json* ext = member(*info, "extensions");
    if (ext == nullptr) return out;
    const std::string ep = pointer_append(out.pointer, "extensions");
    expect_object(*ext, ep);
    const json* t = member(*ext, "KHR_texture_transform");
    if (t == nullptr) return out;
    const std::string tp = pointer_append(ep, "KHR_texture_transform");
    expect_object(*t, tp);
    numbers_field(*t, "offset", tp, 2);
    numbers_field(*t, "scale", tp, 2);
    const double rotation = number_field(*t, "rotation", tp, -std::numeric_limits<double>::max(),
                                         std::numeric_limits<double>::max())
                                .value_or(0.0);
    if (const auto set = uint_field(*t, "texCoord", tp, INT_MAX)) out.tex_coord = *set;
    const auto pair = [&](std::string_view name, double fallback) {
      const json* v = member(*t, name);
      return v == nullptr ? glm::dvec2(fallback)
                          : glm::dvec2((*v)[0].get<double>(), (*v)[1].get<double>());
    };
    const glm::dvec2 offset = pair("offset", 0.0), scale = pair("scale", 1.0);
    out.transform = texture_transform(offset, rotation, scale);  // T * R * S
    return out;
  }

  void check_samplers() {
    for (std::size_t i = 0; i < n_.samplers; ++i) {
      const json& v = (*samplers_)[i];
      const std::string p = pointer_append("/samplers", i);
      string_field(v, "name", p);
      SamplerEntry out;
      out.mag_filter = enum_code(v, "magFilter", p, kMagFilters, 0);
      out.min_filter = enum_code(v, "minFilter", p, kMinFilters, 0);
      out.wrap_s = enum_code(v, "wrapS", p, kWraps, 10497);
      out.wrap_t = enum_code(v, "wrapT", p, kWraps, 10497);
      samplers.push_back(out);
    }
  }

  /// An integer field that must be one of `allowed` (GL enumerations), or `fallback`.
  template <std::size_t N>
  int enum_code(const json& o, std::string_view key, const std::string& path,
                const std::array<int, N>& allowed, int fallback) {
    const auto v = uint_field(o, key, path, INT_MAX);
    if (!v) return fallback;
    if (std::find(allowed.begin(), allowed.end(), static_cast<int>(*v)) == allowed.end()) {
      std::string list;
      for (std::size_t k = 0; k < N; ++k) list += (k > 0 ? ", " : "") + std::to_string(allowed[k]);
      bad(pointer_append(path, key), "is " + std::to_string(*v) + ", not one of " + list);
    }
    return static_cast<int>(*v);
  }

  void check_images() {
    for (std::size_t i = 0; i < n_.images; ++i) {
      const json& v = (*images_)[i];
      const std::string p = pointer_append("/images", i);
      string_field(v, "name", p);
      string_field(v, "mimeType", p);
      ImageEntry out;
      out.buffer_view = index_field(v, "bufferView", p, n_.views, "bufferView");
      if (const json* mime = member(v, "mimeType")) out.mime_type = mime->get<std::string>();
      const json* uri = member(v, "uri");
      if (uri != nullptr) {
        if (!uri->is_string()) wrong_type(*uri, pointer_append(p, "uri"), "a string");
        out.uri = uri->get<std::string>();
      }
      if ((uri != nullptr) == (out.buffer_view >= 0))
        bad(p, "an image needs exactly one of \"uri\" and \"bufferView\"");
      images.push_back(std::move(out));
    }
  }

  void check_textures() {
    for (std::size_t i = 0; i < n_.textures; ++i) {
      const json& v = (*textures_)[i];
      const std::string p = pointer_append("/textures", i);
      string_field(v, "name", p);
      TextureEntry out;
      if (const json* name = member(v, "name")) out.name = name->get<std::string>();
      out.sampler = index_field(v, "sampler", p, n_.samplers, "sampler");
      out.source = index_field(v, "source", p, n_.images, "image");
      textures.push_back(std::move(out));
    }
  }

  /// Notes on the sections that are removed unread, and on extensions not supported.
  void note_left_out() {
    if (const json* animations = array_field(doc_, "animations", "", false))
      for (std::size_t i = 0; i < animations->size(); ++i)
        notes.push_back({pointer_append("/animations", i),
                         "animations are not played; the asset is drawn in its rest pose"});
    if (const json* used = member(doc_, "extensionsUsed")) {
      for (std::size_t i = 0; i < used->size(); ++i) {
        const auto name = (*used)[i].get<std::string>();
        if (std::find(kSupportedUsed.begin(), kSupportedUsed.end(), name) == kSupportedUsed.end())
          notes.push_back({pointer_append("/extensionsUsed", i),
                           "the extension \"" + name +
                               "\" is not supported; what it adds to the asset is left out"});
      }
    }
  }

  void check_lights() {
    constexpr double kMax = std::numeric_limits<double>::max();
    const std::string base = "/extensions/KHR_lights_punctual/lights";
    for (std::size_t l = 0; l < n_.lights; ++l) {
      const json& light = (*lights_)[l];
      const std::string p = pointer_append(base, l);
      string_field(light, "name", p);
      const std::string type = enum_field(light, "type", p, kLightTypes, true);
      numbers_field(light, "color", p, 3, 0.0, kMax);
      (void)number_field(light, "intensity", p, 0.0, kMax);
      if (const auto range = number_field(light, "range", p, 0.0, kMax); range && !(*range > 0.0))
        bad(pointer_append(p, "range"), "must be above 0");
      if (type == "spot") {
        const json* spot = member(light, "spot");
        if (spot == nullptr) bad(pointer_append(p, "spot"), "is required for a spot light");
        const std::string sp = pointer_append(p, "spot");
        expect_object(*spot, sp);
        const double inner =
            number_field(*spot, "innerConeAngle", sp, 0.0, std::numbers::pi / 2).value_or(0.0);
        const double outer = number_field(*spot, "outerConeAngle", sp, 0.0, std::numbers::pi / 2)
                                 .value_or(std::numbers::pi / 4);
        if (!(outer > 0.0)) bad(pointer_append(sp, "outerConeAngle"), "must be above 0");
        if (!(inner < outer))
          bad(pointer_append(sp, "innerConeAngle"), "must be less than outerConeAngle");
      }
    }
  }

  const json& doc_;
  const Container& container_;
  const GltfOptions& options_;
  const AssetRoot* root_;
  const json* buffers_ = nullptr;
  const json* views_ = nullptr;
  const json* accessors_ = nullptr;
  const json* meshes_ = nullptr;
  const json* nodes_ = nullptr;
  const json* scenes_ = nullptr;
  const json* cameras_ = nullptr;
  const json* materials_ = nullptr;
  const json* lights_ = nullptr;
  const json* textures_ = nullptr;
  const json* samplers_ = nullptr;
  const json* images_ = nullptr;
  Counts n_;
};

// ---- the filesystem callbacks --------------------------------------------------------

/// The base directory handed to tinygltf. It joins URIs to it as "<marker>/<uri>" and then
/// also tries "./<uri>" (the process's current directory); only the first form is honoured.
constexpr std::string_view kMarker = "shadepipe-asset-base";

struct FsState {
  const AssetRoot* root = nullptr;
  std::string base_dir;
  std::size_t max_bytes = 0;
  const std::map<std::string, std::string>* uris = nullptr;
  std::optional<Error> error;
  std::vector<FileStamp> files;

  /// The URI tinygltf asks for, or nullopt for its current-directory fallback.
  std::optional<std::string> uri_of(const std::string& joined) const {
    if (joined.size() <= kMarker.size() + 1 || !joined.starts_with(kMarker) ||
        joined[kMarker.size()] != '/')
      return std::nullopt;
    return joined.substr(kMarker.size() + 1);
  }

  void record(Error e, const std::string& uri) {
    if (error) return;
    if (const auto it = uris->find(uri); it != uris->end()) {
      e.path = it->second;
      e.message = it->second + ": " + e.message;
    }
    error = std::move(e);
  }
};

bool fs_exists(const std::string& path, void* user) {
  auto& state = *static_cast<FsState*>(user);
  const auto uri = state.uri_of(path);
  if (!uri) return false;
  if (state.root == nullptr) {
    state.record(make_error(ErrorCode::asset_denied, "file references need an asset root"), *uri);
    return false;
  }
  auto stamp = state.root->stamp(join_relative(state.base_dir, *uri));
  if (!stamp) {
    state.record(stamp.error(), *uri);
    return false;
  }
  return true;
}

std::string fs_expand(const std::string& path, void*) {
  return path;
}

bool fs_read(std::vector<unsigned char>* out, std::string* err, const std::string& path,
             void* user) {
  auto& state = *static_cast<FsState*>(user);
  const auto uri = state.uri_of(path);
  if (!uri || state.root == nullptr) return false;
  FileStamp stamp;
  auto bytes = state.root->read(join_relative(state.base_dir, *uri), state.max_bytes, &stamp);
  if (!bytes) {
    if (err != nullptr) *err = bytes.error().message;
    state.record(bytes.error(), *uri);
    return false;
  }
  *out = std::move(bytes.value());
  state.files.push_back(std::move(stamp));
  return true;
}

bool fs_write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) {
  return false;
}

/// Images were removed from the document; should one reach tinygltf anyway, it is not
/// decoded.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
  return true;
}

Document load(std::span<const std::uint8_t> bytes, const GltfOptions& options,
              const AssetRoot* root) {
  if (bytes.size() > options.limits.max_bytes)
    fail(ErrorCode::limit_exceeded,
         "the glTF asset has " + std::to_string(bytes.size()) + " bytes, over the limit of " +
             std::to_string(options.limits.max_bytes),
         "");
  const Container container = split(bytes);
  if (container.json.size() > options.limits.max_json_bytes)
    fail(ErrorCode::limit_exceeded,
         "the glTF JSON has " + std::to_string(container.json.size()) +
             " bytes, over the limit of " + std::to_string(options.limits.max_json_bytes),
         "");
  if (json_depth(container.json, options.limits.max_json_depth) > options.limits.max_json_depth)
    bad("", "the JSON nests deeper than " + std::to_string(options.limits.max_json_depth) +
                " arrays/objects");
  json doc;
  try {
    doc = json::parse(container.json.begin(), container.json.end());
  } catch (const json::parse_error& e) {
    bad("", std::string("the JSON does not parse: ") + e.what());
  }
  Checker checker(doc, container, options, root);
  checker.run();
  for (const std::string_view section : kUnusedSections) doc.erase(std::string(section));
  const std::string text = doc.dump(-1, ' ', false, json::error_handler_t::replace);

  FsState state;
  state.root = root;
  state.base_dir = options.base_dir;
  state.max_bytes = options.limits.max_bytes;
  state.uris = &checker.external_uris;
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks(tinygltf::FsCallbacks{&fs_exists, &fs_expand, &fs_read, &fs_write, &state});
  loader.SetImageLoader(&skip_image, nullptr);
  Document out;
  std::string err, warn;
  bool ok = false;
  if (container.binary) {
    const std::vector<std::uint8_t> glb = assemble_glb(text, container.bin, container.has_bin);
    ok = loader.LoadBinaryFromMemory(&out.model, &err, &warn, glb.data(),
                                     static_cast<unsigned>(glb.size()), std::string(kMarker),
                                     tinygltf::REQUIRE_VERSION);
  } else {
    if (text.size() > std::numeric_limits<unsigned>::max())
      fail(ErrorCode::limit_exceeded, "the glTF JSON is larger than 4 GiB", "");
    ok = loader.LoadASCIIFromString(&out.model, &err, &warn, text.data(),
                                    static_cast<unsigned>(text.size()), std::string(kMarker),
                                    tinygltf::REQUIRE_VERSION);
  }
  if (state.error) throw JsonFailure{*state.error};
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    bad("", "tinygltf refused the asset: " + err);
  }
  out.files = std::move(state.files);
  out.material_textures = std::move(checker.material_textures);
  out.textures = std::move(checker.textures);
  out.samplers = std::move(checker.samplers);
  out.images = std::move(checker.images);
  out.notes = std::move(checker.notes);

  // tinygltf must have kept every element, in order, and loaded each buffer in full: the
  // JSON pointers of later errors rely on it.
  const auto same = [&](std::size_t parsed, const char* key) {
    const json* v = member(doc, key);
    if (parsed != count_of(v != nullptr && v->is_array() ? v : nullptr))
      bad(std::string("/") + key, "tinygltf parsed " + std::to_string(parsed) + " elements");
  };
  same(out.model.buffers.size(), "buffers");
  same(out.model.bufferViews.size(), "bufferViews");
  same(out.model.accessors.size(), "accessors");
  same(out.model.meshes.size(), "meshes");
  same(out.model.nodes.size(), "nodes");
  same(out.model.scenes.size(), "scenes");
  same(out.model.cameras.size(), "cameras");
  same(out.model.materials.size(), "materials");
  std::size_t lights = 0;
  if (const json* ext = member(doc, "extensions"))
    if (const json* khr = member(*ext, "KHR_lights_punctual"))
      lights = count_of(member(*khr, "lights"));
  if (out.model.lights.size() != lights)
    bad("/extensions/KHR_lights_punctual/lights",
        "tinygltf parsed " + std::to_string(out.model.lights.size()) + " lights");
  for (std::size_t i = 0; i < out.model.buffers.size(); ++i) {
    const std::uint64_t declared = doc["buffers"][i]["byteLength"];
    if (out.model.buffers[i].data.size() != declared)
      bad(pointer_append(pointer_append("/buffers", i), "byteLength"),
          "is " + std::to_string(declared) + ", but " +
              std::to_string(out.model.buffers[i].data.size()) + " bytes were loaded");
  }
  for (std::size_t m = 0; m < out.model.meshes.size(); ++m)
    if (out.model.meshes[m].primitives.size() != doc["meshes"][m]["primitives"].size())
      bad(pointer_append(pointer_append("/meshes", m), "primitives"),
          "tinygltf dropped a primitive");
  return out;
}

}  // namespace

std::string url_decode(std::string_view s) {
  const auto hex = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return 0;
  };
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '+') {
      out += ' ';
    } else if (s[i] == '%' && s.size() > i + 2) {
      out += static_cast<char>(hex(s[i + 1]) << 4 | hex(s[i + 2]));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

int json_depth(std::string_view text, int limit) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

Result<Document> parse_document(std::span<const std::uint8_t> bytes, const GltfOptions& options,
                                const AssetRoot* root) {
  try {
    return load(bytes, options, root);
  } catch (JsonFailure& f) {
    return std::move(f.error);
  } catch (const std::bad_alloc&) {
    return make_error(ErrorCode::limit_exceeded,
                      "not enough memory to load the glTF asset (it is too large)");
  } catch (const std::exception& e) {
    return make_error(ErrorCode::invalid_gltf,
                      std::string("the glTF asset could not be parsed: ") + e.what());
  }
}

}  // namespace shadepipe::gltf_detail
