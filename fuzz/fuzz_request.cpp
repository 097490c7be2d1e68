// libFuzzer target: a request's header line and blobs through the validation the supervisor
// runs before a request reaches a worker (server/service/client_streams.cpp, on_header and
// on_message): the UTF-8 check, parse_json_text, the object check, request_id,
// declared_blob_lengths and parse_request with an asset root (fuzz_support.hpp) and a glTF
// cache, decoding textures as the worker does (the supervisor only checks their headers).
//
// Input: the header line up to the first "\n" (all of it when there is none), then the
// blob bytes, cut into the lengths the header declares (the last blobs come up short when
// the input does).
//
// What passes parse_request must be drawable: the scene (and a compare's reference) passes
// shadepipe::validate, stays within the limits, every mesh builds (build_mesh) into whole
// primitives of its topology with indices inside its vertices, and every texture holds a
// decoded image, all of them together within --max-asset-bytes. The request's id is what request_id
// reads, and the same request parsed a second time, through the now warm cache, gives the same
// scene size.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/gltf.hpp>
#include <shadepipe/json/json_text.hpp>
#include <shadepipe/mesh.hpp>
#include <shadepipe/scene.hpp>

#include "fuzz_support.hpp"
#include "protocol/reply.hpp"
#include "protocol/request.hpp"

namespace {

using shadepipe::fuzz::check;
using namespace shadepipe;
using namespace shadepipe::server;

/// Fuzzing limits: the service's, with the ones that only cost time made smaller.
RequestLimits fuzz_limits() {
  RequestLimits l;
  l.max_width = 4096;
  l.max_height = 4096;
  l.max_triangles = 50'000;
  l.max_objects = 64;
  l.max_asset_bytes = std::size_t{1} << 20;
  return l;
}

void check_drawable(const Scene& scene, const RequestLimits& limits) {
  check(validate(scene).ok(), "an accepted request's scene passes validate()");
  check(scene.width <= limits.max_width && scene.height <= limits.max_height,
        "width and height within the limits");
  check(scene.lights.size() <= static_cast<std::size_t>(limits.max_lights), "lights within limit");
  check(scene.objects.size() <= static_cast<std::size_t>(limits.max_objects),
        "objects within limit");
  std::uint64_t triangles = 0;
  for (const Object& o : scene.objects) triangles += triangle_count(o.mesh);
  check(triangles <= limits.max_triangles, "triangles within limit");
  for (const Object& o : scene.objects) {
    auto mesh = build_mesh(o.mesh);
    check(mesh.ok(), "an accepted object's mesh builds");
    check(mesh->normals.size() == mesh->positions.size(), "a normal per position");
    const std::size_t per = mesh->topology == Topology::triangles ? 3
                            : mesh->topology == Topology::lines   ? 2
                                                                  : 1;
    check(mesh->indices.size() % per == 0, "whole primitives: 3 indices a triangle, 2 a line");
    for (const std::uint32_t i : mesh->indices)
      check(i < mesh->positions.size(), "indices stay inside the vertices");
  }
  std::uint64_t texture_bytes = 0;
  for (const auto& [name, texture] : scene.textures) {
    check(texture.image != nullptr, "a texture holds its decoded image");
    check(texture.image->rgba.size() ==
              std::size_t(texture.image->width) * std::size_t(texture.image->height) * 4,
          "a texture's image is whole");
    texture_bytes += texture.image->rgba.size();
  }
  check(texture_bytes <= limits.max_asset_bytes, "textures within --max-asset-bytes");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nl = input.find('\n');
  const std::string text(input.substr(0, nl));
  std::string_view rest = nl == std::string_view::npos ? std::string_view() : input.substr(nl + 1);

  if (first_invalid_utf8(text) != text.size()) return 0;
  auto doc = parse_json_text(text);
  if (!doc) {
    check(!doc.error().message.empty(), "a parse error says what is wrong");
    return 0;
  }
  if (!doc->is_object()) return 0;
  const nlohmann::json id = request_id(doc.value());
  check(id.is_null() || id.is_string() || id.is_number(), "request_id is null, text or number");

  std::vector<std::string> blobs;
  for (const std::uint64_t n : declared_blob_lengths(doc.value())) {
    const std::size_t take = static_cast<std::size_t>(std::min<std::uint64_t>(n, rest.size()));
    blobs.emplace_back(rest.substr(0, take));
    rest.remove_prefix(take);
  }
  std::vector<std::span<const std::uint8_t>> views;
  for (const std::string& b : blobs)
    views.emplace_back(reinterpret_cast<const std::uint8_t*>(b.data()), b.size());

  const RequestLimits limits = fuzz_limits();
  GltfCache cache(4, std::size_t{8} << 20);
  const ParseContext context{fuzz::asset_root(), &cache};
  auto request = parse_request(doc.value(), limits, views, context);
  if (!request) {
    const Error& e = request.error();
    check(!e.message.empty(), "a rejected request says why");
    check(e.code != ErrorCode::internal, "no request is an internal error");
    check(e.path.empty() || e.path.front() == '/', "an error path is a JSON pointer");
    return 0;
  }
  check(request->id == id, "the request's id is request_id's");
  check(request->object_sources.size() == request->scene.objects.size(),
        "each scene object has a source");
  check_drawable(request->scene, limits);
  if (request->compare) check_drawable(request->compare->reference, limits);

  auto again = parse_request(doc.value(), limits, views, context);
  check(again.ok(), "a request accepted once is accepted again");
  check(again->scene.objects.size() == request->scene.objects.size() &&
            again->scene.lights.size() == request->scene.lights.size(),
        "the cached parse gives the same scene");
  return 0;
}
