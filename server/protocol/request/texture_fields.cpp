// "textures" and the materials' texture fields (texture_fields.hpp).
//
// A PNG is read in two steps: its header first (the signature and the size its IHDR chunk
// declares), so that the bound on decoded bytes is checked before a pixel is allocated,
// and so that the supervisor, which validates every request on its one thread, can refuse
// what is not a PNG or too large without decoding (ParseContext::decode_images); then, where
// the request is rendered, the bounded decoder (decode_png).
#include "protocol/request/texture_fields.hpp"

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include <shadepipe/asset_file.hpp>
#include <shadepipe/png.hpp>

#include "protocol/request/custom_shader_fields.hpp"
#include "protocol/request/scene_sections.hpp"

namespace shadepipe::server::request_detail {

using json_reader::boolean;
using json_reader::choice;
using json_reader::did_you_mean;
using json_reader::fail;
using json_reader::Fields;
using json_reader::in_quotes;
using json_reader::integer_in;
using json_reader::invalid;
using json_reader::number;
using json_reader::numbers;
using json_reader::quoted_list;
using json_reader::text;
using json_reader::wrong_type;

namespace {

constexpr std::array kTextureFields{"blob"sv,       "file"sv,       "wrap"sv,
                                    "wrap_s"sv,     "wrap_t"sv,     "filter"sv,
                                    "mag_filter"sv, "min_filter"sv, "mipmaps"sv};
constexpr std::array kTransformFields{"offset"sv, "rotation"sv, "scale"sv};
constexpr std::array<Choice<TextureWrap>, 3> kWraps{
    {{"repeat", TextureWrap::repeat},
     {"mirrored_repeat", TextureWrap::mirrored_repeat},
     {"clamp_to_edge", TextureWrap::clamp_to_edge}}};
constexpr std::array<Choice<TextureFilter>, 2> kTextureFilters{
    {{"linear", TextureFilter::linear}, {"nearest", TextureFilter::nearest}}};

/// The PNG bytes of one texture: a blob's, or a file's read into `file_bytes`.
struct Source {
  Field at;  ///< the "blob" or "file" field, where its errors point
  std::vector<std::uint8_t> file_bytes;
  std::span<const std::uint8_t> bytes;
};

constexpr std::string_view kLimitNote = " (the server's --max-asset-bytes)";

void read_source(const Fields& in, const std::string& path, const RequestLimits& limits,
                 Blobs blobs, const ParseContext& context, Source& out) {
  const Field blob = in["blob"];
  const Field file = in["file"];
  if (blob && file) invalid(path + " has both \"blob\" and \"file\"; give one", file.path);
  if (!blob && !file) {
    invalid(path + " needs \"blob\" (the index of a blob attached to the message) or " +
                "\"file\" (a path beneath the server's asset root)",
            path);
  }
  if (blob) {
    out.at = blob;
    const int index = integer_in(blob, 0, std::numeric_limits<int>::max());
    if (static_cast<std::size_t>(index) >= blobs.size()) {
      invalid(blob.path + " is " + blob.dump() + ", but the message carries " +
                  std::to_string(blobs.size()) + " blob(s)",
              blob.path);
    }
    out.bytes = blobs[static_cast<std::size_t>(index)];
    if (out.bytes.size() > limits.max_asset_bytes) {
      fail(ErrorCode::limit_exceeded,
           "the texture of " + blob.path + " is " + std::to_string(out.bytes.size()) +
               " bytes, over the limit of " + std::to_string(limits.max_asset_bytes) +
               std::string(kLimitNote),
           blob.path);
    }
    return;
  }
  out.at = file;
  const std::string relative = text(file);
  if (context.asset_root.empty()) {
    fail(ErrorCode::asset_denied,
         file.path + " names the file " + in_quotes(relative) +
             ", but file references are refused: the server has no asset root (start it with "
             "--asset-root DIR), or attach the texture as a blob",
         file.path);
  }
  auto read = read_asset_file(context.asset_root, relative, limits.max_asset_bytes);
  if (!read) {
    const Error& e = read.error();
    fail(e.code,
         "the texture file of " + file.path + ": " + e.message +
             (e.code == ErrorCode::limit_exceeded ? std::string(kLimitNote) : std::string()),
         file.path);
  }
  out.file_bytes = std::move(read.value());
  out.bytes = out.file_bytes;
}

std::uint32_t big_endian32(std::span<const std::uint8_t> b, std::size_t at) {
  return std::uint32_t{b[at]} << 24 | std::uint32_t{b[at + 1]} << 16 |
         std::uint32_t{b[at + 2]} << 8 | std::uint32_t{b[at + 3]};
}

/// The width and height the PNG's IHDR chunk declares (the chunk every PNG starts with, after
/// its 8-byte signature). Fails with image_decode on anything else.
std::pair<std::uint32_t, std::uint32_t> png_size(const Source& source) {
  constexpr std::array<std::uint8_t, 8> kSignature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  constexpr std::array<std::uint8_t, 8> kIhdr{0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  const std::span<const std::uint8_t> b = source.bytes;
  const std::string what = "the texture of " + source.at.path + " ";
  const auto starts = [&](std::size_t at, std::span<const std::uint8_t> expected) {
    if (b.size() < at + expected.size()) return false;
    for (std::size_t i = 0; i < expected.size(); ++i)
      if (b[at + i] != expected[i]) return false;
    return true;
  };
  if (!starts(0, kSignature)) {
    constexpr std::array<std::uint8_t, 3> kJpeg{0xff, 0xd8, 0xff};
    const std::string is = b.empty()          ? "it is empty"
                           : starts(0, kJpeg) ? "it is a JPEG; only PNG is read"
                                              : "it does not start with the PNG signature";
    fail(ErrorCode::image_decode, what + "is not a PNG image (" + is + ")", source.at.path);
  }
  if (!starts(8, kIhdr) || b.size() < 24) {
    fail(ErrorCode::image_decode,
         what + "is not a valid PNG image: its first chunk is not a 13-byte IHDR chunk",
         source.at.path);
  }
  const std::uint32_t width = big_endian32(b, 16);
  const std::uint32_t height = big_endian32(b, 20);
  constexpr std::uint32_t kMaxSide = 0x7fffffff;  // PNG's own bound on each side
  if (width == 0 || height == 0 || width > kMaxSide || height > kMaxSide) {
    fail(ErrorCode::image_decode,
         what + "is not a valid PNG image: its header declares " + std::to_string(width) + " x " +
             std::to_string(height) + " pixels",
         source.at.path);
  }
  return {width, height};
}

/// GLSL names a sampler can have; the message gives the rule and examples.
void check_sampler_name(const std::string& name, const std::string& path) {
  if (name.empty()) invalid("texture names must not be empty (" + path + ")", path);
  if (!valid_uniform_name(name) || name.starts_with("gl_")) {
    invalid(in_quotes(name) + " at " + path +
                " is not a GLSL sampler name: a texture is named after the sampler uniform it "
                "binds to (an identifier, with [index] and .member: \"uTex\", "
                "\"material.diffuse\", \"uTex[1]\"; not gl_...)",
            path);
  }
}

}  // namespace

std::map<std::string, Texture> parse_textures(const Field& f, const RequestLimits& limits,
                                              Blobs blobs, const ParseContext& context) {
  if (!f->is_object()) wrong_type(f, "an object mapping sampler names to textures");
  std::map<std::string, Texture> out;
  std::uint64_t decoded_bytes = 0;
  for (const auto& [name, value] : f->items()) {
    const Field entry{&value, pointer_append(f.path, name), f.wording};
    check_sampler_name(name, entry.path);
    const Fields in(entry, kTextureFields);
    Texture t;
    if (auto v = in["wrap"]) t.wrap_s = t.wrap_t = choice(v, "wrap mode", kWraps);
    if (auto v = in["wrap_s"]) t.wrap_s = choice(v, "wrap mode", kWraps);
    if (auto v = in["wrap_t"]) t.wrap_t = choice(v, "wrap mode", kWraps);
    if (auto v = in["filter"])
      t.mag_filter = t.min_filter = choice(v, "texture filter", kTextureFilters);
    if (auto v = in["mag_filter"]) t.mag_filter = choice(v, "texture filter", kTextureFilters);
    if (auto v = in["min_filter"]) t.min_filter = choice(v, "texture filter", kTextureFilters);
    if (auto v = in["mipmaps"]) t.mipmaps = boolean(v);

    Source source;
    read_source(in, entry.path, limits, blobs, context, source);
    const auto [width, height] = png_size(source);
    const std::uint64_t bytes = std::uint64_t{width} * height * 4;
    decoded_bytes += bytes;
    if (decoded_bytes > limits.max_asset_bytes) {
      fail(ErrorCode::limit_exceeded,
           "the textures decode to " + std::to_string(decoded_bytes) + " bytes of RGBA with " +
               entry.path + " (" + std::to_string(width) + " x " + std::to_string(height) +
               "), over the limit of " + std::to_string(limits.max_asset_bytes) +
               " for all textures together" + std::string(kLimitNote),
           source.at.path);
    }
    if (context.decode_images) {
      auto image = decode_png(source.bytes);
      if (!image) {
        fail(image.error().code, "the texture of " + source.at.path + ": " + image.error().message,
             source.at.path);
      }
      t.image = std::make_shared<const Image>(std::move(image.value()));
    }
    out.emplace(name, std::move(t));
  }
  return out;
}

std::string texture_name(const Field& f, const std::map<std::string, Texture>& textures) {
  if (f->is_null()) return {};
  if (!f->is_string()) wrong_type(f, "a texture name (a key of \"textures\") or null");
  const std::string name = f->get<std::string>();
  if (textures.contains(name)) return name;
  std::vector<std::string_view> known;
  for (const auto& entry : textures) known.push_back(entry.first);
  invalid("unknown texture " + in_quotes(name) + " at " + f.path +
              (known.empty() ? std::string("; the request has no \"textures\"")
                             : "; textures: " + quoted_list(known) + did_you_mean(name, known)),
          f.path);
}

glm::dmat3 parse_texture_transform(const Field& f) {
  const Fields in(f, kTransformFields);
  glm::dvec2 offset(0.0);
  double rotation = 0.0;
  glm::dvec2 scale(1.0);
  if (auto v = in["offset"]) {
    const auto o = numbers(v, 2, 2);
    offset = {o[0], o[1]};
  }
  if (auto v = in["rotation"]) rotation = number(v);
  if (auto v = in["scale"]) {
    const auto s = numbers(v, 2, 2);
    scale = {s[0], s[1]};
  }
  return texture_transform(offset, rotation, scale);
}

}  // namespace shadepipe::server::request_detail
