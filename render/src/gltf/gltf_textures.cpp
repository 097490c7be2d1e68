// Reading and decoding the images of base colour textures (gltf_textures.hpp).
//
// An image is decoded at most once per asset, however many textures share it, and only
// when a material's baseColorTexture reaches it. The decoded size is known from the PNG's
// IHDR before libpng allocates anything, so GltfLimits::max_texture_bytes is checked
// first; decode_png's own pixel bound still holds beneath it. The format is told by the
// bytes (the PNG signature), not by mimeType or the URI's media type, which are only
// quoted in notes.
#include "gltf/gltf_textures.hpp"

#include <array>
#include <map>
#include <memory>
#include <optional>

#include <shadepipe/json/reader.hpp>
#include <shadepipe/png.hpp>

namespace shadepipe::gltf_detail {
namespace {

[[noreturn]] void bad(const std::string& path, const std::string& message) {
  json_reader::kGltfWording.refuse(path, message);
}

constexpr std::array<std::uint8_t, 8> kPngSignature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

bool is_png(std::span<const std::uint8_t> b) {
  return b.size() >= kPngSignature.size() &&
         std::equal(kPngSignature.begin(), kPngSignature.end(), b.begin());
}

bool is_jpeg(std::span<const std::uint8_t> b) {
  return b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF;
}

std::uint32_t be32(std::span<const std::uint8_t> b, std::size_t offset) {
  return std::uint32_t{b[offset]} << 24 | std::uint32_t{b[offset + 1]} << 16 |
         std::uint32_t{b[offset + 2]} << 8 | std::uint32_t{b[offset + 3]};
}

/// The size the PNG declares in its IHDR chunk (the first chunk, by the PNG specification);
/// nullopt when the header is not there.
std::optional<std::pair<std::uint32_t, std::uint32_t>> png_size(std::span<const std::uint8_t> b) {
  if (b.size() < 24 || be32(b, 12) != 0x49484452u) return std::nullopt;  // "IHDR"
  return std::make_pair(be32(b, 16), be32(b, 20));
}

TextureWrap wrap_of(int gl) {
  switch (gl) {
    case 33071:
      return TextureWrap::clamp_to_edge;
    case 33648:
      return TextureWrap::mirrored_repeat;
    default:
      return TextureWrap::repeat;  // 10497
  }
}

/// glTF's sampler on Texture's fields. Undefined filters take Texture's defaults (linear,
/// mipmapped); the MIPMAP_NEAREST modes blend between levels (Texture has no other mode).
void apply_sampler(const SamplerEntry& s, Texture& t) {
  t.wrap_s = wrap_of(s.wrap_s);
  t.wrap_t = wrap_of(s.wrap_t);
  if (s.mag_filter == 9728) t.mag_filter = TextureFilter::nearest;
  switch (s.min_filter) {
    case 9728:  // NEAREST
      t.min_filter = TextureFilter::nearest;
      t.mipmaps = false;
      break;
    case 9729:  // LINEAR
      t.mipmaps = false;
      break;
    case 9984:  // NEAREST_MIPMAP_NEAREST
    case 9986:  // NEAREST_MIPMAP_LINEAR
      t.min_filter = TextureFilter::nearest;
      break;
    default:  // LINEAR_MIPMAP_NEAREST, LINEAR_MIPMAP_LINEAR, undefined
      break;
  }
}

class ImageReader {
 public:
  ImageReader(const Document& doc, const ImageAccess& access, std::vector<Note>& notes)
      : doc_(doc), access_(access), notes_(notes) {}

  /// The decoded image (null when ImageAccess::decode is false), or nullopt when its format
  /// is not decoded (noted once).
  std::optional<std::shared_ptr<const Image>> get(int index) {
    const auto it = decoded_.find(index);
    if (it != decoded_.end()) return it->second;
    auto image = load(index);
    decoded_.emplace(index, image);
    return image;
  }

 private:
  std::optional<std::shared_ptr<const Image>> load(int index) {
    const ImageEntry& entry = doc_.images[static_cast<std::size_t>(index)];
    const std::string p = pointer_append("/images", static_cast<std::size_t>(index));
    const std::vector<std::uint8_t> bytes = read(entry, p);
    if (!is_png(bytes)) {
      std::string what = is_jpeg(bytes) ? "a JPEG" : "not a PNG";
      if (!entry.mime_type.empty()) what += " (mimeType \"" + entry.mime_type + "\")";
      notes_.push_back({p, "the image is " + what +
                               ", and only PNG images are decoded: the textures using it are "
                               "left out (their materials keep their factors)"});
      return std::nullopt;
    }
    const auto size = png_size(bytes);
    if (!size) bad(p, "the PNG has no IHDR chunk after its signature");
    const std::uint64_t need = std::uint64_t{size->first} * size->second * 4;
    const std::uint64_t limit = access_.limits->max_texture_bytes;
    if (need > limit || used_ > limit - need)
      json_reader::fail(ErrorCode::limit_exceeded,
                        p + ": the image is " + std::to_string(size->first) + " x " +
                            std::to_string(size->second) + ", which brings the asset's decoded " +
                            "images to more than " + std::to_string(limit) +
                            " bytes (the limit on texture bytes)",
                        p);
    used_ += need;
    if (!access_.decode) return std::shared_ptr<const Image>();
    auto image = decode_png(bytes);
    if (!image) bad(p, "the PNG does not decode: " + image.error().message);
    return std::make_shared<const Image>(std::move(image.value()));
  }

  std::vector<std::uint8_t> read(const ImageEntry& entry, const std::string& p) {
    const std::size_t max_bytes = access_.limits->max_bytes;
    if (entry.buffer_view >= 0) {
      const std::string vp =
          pointer_append("/bufferViews", static_cast<std::size_t>(entry.buffer_view));
      const auto& v = doc_.model.bufferViews[static_cast<std::size_t>(entry.buffer_view)];
      if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= doc_.model.buffers.size())
        bad(pointer_append(vp, "buffer"), "no such buffer");
      const auto& data = doc_.model.buffers[static_cast<std::size_t>(v.buffer)].data;
      if (v.byteOffset > data.size() || v.byteLength > data.size() - v.byteOffset)
        bad(pointer_append(vp, "byteLength"), "runs past the end of its buffer");
      const auto first = data.begin() + static_cast<std::ptrdiff_t>(v.byteOffset);
      return std::vector<std::uint8_t>(first, first + static_cast<std::ptrdiff_t>(v.byteLength));
    }
    const std::string up = pointer_append(p, "uri");
    const std::string_view uri = entry.uri;
    if (uri.starts_with("data:")) {
      const std::size_t comma = uri.find(',');
      if (comma == std::string_view::npos || !uri.substr(0, comma).ends_with(";base64"))
        bad(up, "a data: URI of an image must be base64 (data:MEDIA-TYPE;base64,...)");
      const std::string_view payload = uri.substr(comma + 1);
      if (payload.size() / 4 * 3 > max_bytes)
        json_reader::fail(ErrorCode::limit_exceeded,
                          up + ": the data: URI holds more than " + std::to_string(max_bytes) +
                              " bytes (the limit)",
                          up);
      auto bytes = decode_base64(payload);
      if (!bytes) bad(up, "the data: URI's payload is not base64");
      return std::move(*bytes);
    }
    if (access_.root == nullptr)
      json_reader::fail(ErrorCode::asset_denied,
                        up + ": the image refers to the file \"" + entry.uri +
                            "\", but file references are refused: no asset root is configured "
                            "(the server's --asset-root DIR); embed the image in a GLB or a "
                            "data: URI",
                        up);
    const std::string decoded = url_decode(uri);
    if (auto s = check_relative_reference(decoded); !s)
      json_reader::fail(ErrorCode::asset_denied, up + ": " + s.error().message, up);
    FileStamp stamp;
    auto bytes = access_.root->read(join_relative(access_.base_dir, decoded), max_bytes, &stamp);
    if (!bytes) json_reader::fail(bytes.error().code, up + ": " + bytes.error().message, up);
    access_.files->push_back(std::move(stamp));
    return std::move(bytes.value());
  }

  const Document& doc_;
  const ImageAccess& access_;
  std::vector<Note>& notes_;
  std::map<int, std::optional<std::shared_ptr<const Image>>> decoded_;
  std::uint64_t used_ = 0;
};

}  // namespace

std::optional<std::vector<std::uint8_t>> decode_base64(std::string_view text) {
  const auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  if (text.size() % 4 == 0 && text.ends_with("==")) {
    text.remove_suffix(2);
  } else if (text.size() % 4 == 0 && text.ends_with("=")) {
    text.remove_suffix(1);
  }
  if (text.size() % 4 == 1) return std::nullopt;
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3 + 2);
  std::uint32_t bits = 0;
  int have = 0;
  for (const char c : text) {
    const int v = value(c);
    if (v < 0) return std::nullopt;
    bits = bits << 6 | static_cast<std::uint32_t>(v);
    have += 6;
    if (have >= 8) {
      have -= 8;
      out.push_back(static_cast<std::uint8_t>(bits >> have));
    }
  }
  return out;
}

void attach_textures(const Document& doc, const std::vector<std::string>& material_names,
                     const std::vector<std::string>& texture_names, const ImageAccess& access,
                     GltfScene& scene, std::vector<Note>& notes) {
  ImageReader images(doc, access, notes);
  std::map<int, bool> texture_ok;  // per texture: noted already, or present in scene.textures
  for (std::size_t m = 0; m < doc.material_textures.size(); ++m) {
    const MaterialTextures& uses = doc.material_textures[m];
    for (const std::string& slot : uses.others)
      notes.push_back({slot, "the texture is not applied (only base colour textures are drawn)"});
    if (!uses.base_color) continue;
    const TextureRef& ref = *uses.base_color;
    if (ref.tex_coord != 0) {
      notes.push_back({ref.pointer, "the texture reads TEXCOORD_" + std::to_string(ref.tex_coord) +
                                        ", and only TEXCOORD_0 is read: it is left out (the "
                                        "material keeps its factors)"});
      continue;
    }
    const auto t = static_cast<std::size_t>(ref.texture);
    const auto [known, fresh] = texture_ok.emplace(ref.texture, false);
    if (fresh) {
      const TextureEntry& entry = doc.textures[t];
      const std::string tp = pointer_append("/textures", t);
      std::optional<std::shared_ptr<const Image>> image;
      if (entry.source < 0) {
        notes.push_back({tp,
                         "the texture has no PNG or JPEG source (only an extension's), so "
                         "it is left out"});
      } else {
        image = images.get(entry.source);
      }
      if (image) {
        Texture texture;
        texture.image = std::move(*image);
        if (entry.sampler >= 0)
          apply_sampler(doc.samplers[static_cast<std::size_t>(entry.sampler)], texture);
        scene.textures.emplace(texture_names[t], std::move(texture));
        known->second = true;
      }
    }
    if (!known->second) continue;
    if (doc.model.materials[m].alphaMode == "MASK")
      notes.push_back({pointer_append(pointer_append("/materials", m), "alphaMode"),
                       "MASK cuts by baseColorFactor's alpha only, not by the texture's"});
    Material& material = scene.materials.at(material_names[m]);
    material.diffuse_texture = texture_names[t];
    material.diffuse_texture_transform = ref.transform;
  }
}

}  // namespace shadepipe::gltf_detail
