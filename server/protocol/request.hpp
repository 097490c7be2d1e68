// The request layer: a request's JSON (api/REQUEST.md, api/schema/request.schema.json) mapped
// onto the library's scene model, with every value checked on the way in. Whatever passes
// parse_request is a Scene the renderers can draw; whatever fails gets an Error naming the
// offending field by JSON pointer, so a client can fix its request without guessing.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/accuracy.hpp>
#include <shadepipe/error.hpp>
#include <shadepipe/gltf.hpp>
#include <shadepipe/image_codec.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/scene.hpp>

#include "protocol/request/compare_fields.hpp"

namespace shadepipe::server {

/// How the reply carries the rendered image.
struct OutputOptions {
  /// "format": png (today's encoder), exr or tiff (OpenImageIO, from a float colour buffer).
  ImageFormat format = ImageFormat::png;
  bool exr_float = false;      ///< "precision": "float" (exr; default "half")
  bool depth = false;          ///< "depth": true (exr): a Z channel of eye-space distances
  int compression = kPngFast;  ///< "fast" (kPngFast, the default) or a libdeflate level 0..12
  /// "filter"; automatic when not given: adaptive at the fast level, up at a libdeflate level
  PngFilter filter = PngFilter::automatic;
  enum class Encoding {
    binary,  ///< a blob after the reply header
    base64,  ///< a base64 string inside the reply header
  } encoding = Encoding::binary;
};

/// The PNG encoder options an OutputOptions asks for.
PngOptions png_options(const OutputOptions& output);

/// What a request asks the service to do.
enum class Op {
  render,   ///< render the scene, reply with an image
  info,     ///< report version, backend, GL renderer and limits
  compare,  ///< render a candidate and a reference configuration, reply with metrics
  ping,     ///< answered by the supervisor at once, without a worker: is the service up
};

/// Limits on what one request may ask for; the server sets them from its flags
/// (--max-width, --max-height, --max-msaa, --max-triangles, --max-lights, --max-objects).
/// A request past one fails with limit_exceeded.
struct RequestLimits {
  int max_width = 8192;
  int max_height = 8192;
  int max_msaa = 16;
  std::uint64_t max_triangles = 8'000'000;  ///< summed over all objects
  int max_lights = 64;
  int max_objects = 4096;
  std::size_t max_shader_bytes = 64 * 1024;  ///< per custom shader stage (--max-shader-bytes)
  /// A glTF asset (blob or file), each external buffer it names, each texture's PNG, and
  /// the request's textures decoded (4 bytes a pixel, all textures together)
  /// (--max-asset-bytes).
  std::size_t max_asset_bytes = std::size_t{256} << 20;
};

/// The binary blobs that followed the request's header line, in order (PROTOCOL.md,
/// framing); `{"gltf": {"blob": N}}` and a texture's `{"blob": N}` name blobs[N].
using Blobs = std::span<const std::span<const std::uint8_t>>;

/// What a request may reach besides its own JSON. The defaults refuse every file reference
/// and parse each glTF asset afresh.
struct ParseContext {
  /// The server's --asset-root: `{"gltf": {"file": PATH}}`, the external URIs of glTF
  /// assets and a texture's `{"file": PATH}` resolve beneath it (no `..`, no absolute
  /// paths, no symlinks leading out). Empty: file references fail with asset_denied.
  std::string asset_root;
  /// Parsed glTF assets kept between requests, so one model sent for many requests is
  /// parsed once. Owned by the caller (one per worker; not thread-safe); nullptr: no cache.
  GltfCache* gltf_cache = nullptr;
  /// Decode the images of textures, the request's and its glTF assets'
  /// (GltfOptions::decode_images). false: the PNGs are checked up to their header (the
  /// signature, the size the IHDR chunk declares, the limits) but not decoded, libpng never
  /// runs, and Texture::image stays null: the supervisor's validation, which must stay cheap
  /// (the worker that renders decodes).
  bool decode_images = true;
};

/// A parsed, validated request.
struct Request {
  nlohmann::json id;  ///< the client's token (string, number or null), echoed back
  Op op = Op::render;
  Scene scene;
  OutputOptions output;
  std::string backend;  ///< "" = the service's context; "reference" = float64 reference renderer
  std::optional<CompareSpec> compare;  ///< for Op::compare
  /// "accuracy": the budget and the fields left free for the model (api/REQUEST.md,
  /// "Accuracy"); the service plans and applies it before rendering (the compare op's
  /// candidate only). nullopt: nothing is chosen.
  std::optional<AccuracyRequest> accuracy;
  /// For each scene object, the index in the request's "objects" it came from: an object
  /// whose mesh is a glTF asset expands into one scene object per primitive instance.
  std::vector<std::size_t> object_sources;
  /// What the request (or an asset it brings) asks for that is not done, found while
  /// parsing: said in the reply's "warnings" before the render's own.
  std::vector<std::string> warnings;
};

/// Maps a request's JSON onto a Request, checking every field: unknown fields (with a "did
/// you mean" hint), types, array lengths, ranges, references between objects, lights and
/// materials, and `limits`. Absent fields take the defaults of api/REQUEST.md, so `{}` is the
/// default scene (shadepipe::default_scene()).
///
/// glTF meshes are loaded from `blobs` or from files beneath context.asset_root and
/// expanded into one object per primitive instance (api/REQUEST.md, "glTF").
///
/// Textures are read from `blobs` or from files beneath context.asset_root and decoded
/// (api/REQUEST.md, "Textures").
///
/// Fails with invalid_request, or limit_exceeded when a value is well formed but past one
/// of `limits`; Error::path is the JSON pointer of the offending value. A glTF asset can
/// also fail with invalid_gltf (the message names the glTF path at fault, e.g.
/// "/accessors/3/byteOffset"), asset_denied or io_error, with the pointer of its "blob" or
/// "file" field; a texture with image_decode, asset_denied or io_error, the same way.
Result<Request> parse_request(const nlohmann::json& j, const RequestLimits& limits = {},
                              Blobs blobs = {}, const ParseContext& context = {});

/// The request's "id" when it has a usable one (a string or a number), else null: for error
/// replies to requests that parse_request rejected.
nlohmann::json request_id(const nlohmann::json& j);

}  // namespace shadepipe::server
