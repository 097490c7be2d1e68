// The request layer: a request's JSON (api/REQUEST.md, api/schema/request.schema.json) mapped
// onto the library's scene model, with every value checked on the way in. Whatever passes
// parse_request is a Scene the renderers can draw; whatever fails gets an Error naming the
// offending field by JSON pointer, so a client can fix its request without guessing.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>
#include <shadepipe/png.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe::server {

/// How the reply carries the rendered image.
struct OutputOptions {
  std::string format = "png";  ///< the only format so far
  int compression = 1;         ///< libdeflate level, 0..12
  PngFilter filter = PngFilter::up;
  enum class Encoding {
    binary,  ///< a blob after the reply header
    base64,  ///< a base64 string inside the reply header
  } encoding = Encoding::binary;
};

/// The PNG encoder options an OutputOptions asks for.
PngOptions png_options(const OutputOptions& output);

/// What a request asks the service to do.
enum class Op {
  render,  ///< render the scene, reply with an image
  info,    ///< report version, backend, GL renderer and limits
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
};

/// A parsed, validated request.
struct Request {
  nlohmann::json id;  ///< the client's token (string, number or null), echoed back
  Op op = Op::render;
  Scene scene;
  OutputOptions output;
  std::string backend;  ///< "" = the service's context; "reference" = float64 reference renderer
};

/// Maps a request's JSON onto a Request, checking every field: unknown fields (with a "did
/// you mean" hint), types, array lengths, ranges, references between objects, lights and
/// materials, and `limits`. Absent fields take the defaults of api/REQUEST.md, so `{}` is the
/// default scene (shadepipe::default_scene()).
///
/// Fails with invalid_request, or limit_exceeded when a value is well formed but past one
/// of `limits`; Error::path is the JSON pointer of the offending value.
Result<Request> parse_request(const nlohmann::json& j, const RequestLimits& limits = {});

/// The request's "id" when it has a usable one (a string or a number), else null: for error
/// replies to requests that parse_request rejected.
nlohmann::json request_id(const nlohmann::json& j);

}  // namespace shadepipe::server
