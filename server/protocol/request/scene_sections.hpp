// The sections of a request's scene (api/REQUEST.md): camera, lights, materials, objects and
// their meshes and transforms, and the output options; with the field tables and the names
// of the enumerated values they accept. Private to the request parser (request.cpp and
// gltf_import.cpp).
//
// Every reader here throws json_reader::JsonFailure, which parse_request catches.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include <shadepipe/json/reader.hpp>
#include <shadepipe/scene.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server::request_detail {

using json_reader::Choice;
using json_reader::Field;
using namespace std::string_view_literals;

// ---- field tables and names ----------------------------------------------------------

inline constexpr std::array kCameraFields{"projection"sv, "eye"sv,          "target"sv, "up"sv,
                                          "fov_y_deg"sv,  "ortho_height"sv, "near"sv,   "far"sv,
                                          "gltf"sv,       "fit"sv};
inline constexpr std::array kObjectFields{
    "name"sv, "mesh"sv, "material"sv, "transform"sv, "polygon_mode"sv, "shading"sv, "shaders"sv};

inline constexpr std::array<Choice<Shading>, 3> kShadings{
    {{"phong", Shading::phong}, {"gouraud", Shading::gouraud}, {"flat", Shading::flat}}};
inline constexpr std::array<Choice<PolygonMode>, 3> kPolygonModes{
    {{"fill", PolygonMode::fill}, {"line", PolygonMode::line}, {"point", PolygonMode::point}}};

// ---- values --------------------------------------------------------------------------

/// Three finite numbers.
glm::dvec3 vec3(const Field& f);
/// RGB, each component >= 0 (no upper bound: lights may be brighter than 1).
glm::dvec3 colour3(const Field& f);
/// RGB or RGBA; alpha in [0, 1], 1 when absent.
glm::dvec4 colour34(const Field& f);

/// A positive integer (pixels, samples...) at most `limit`, the server's flag `flag`
/// (limit_exceeded past it).
int limited(const Field& f, int limit, std::string_view flag);
/// 1, 2, 4, 8 or 16 samples, at most `limit` (the server's --max-msaa).
int msaa_samples(const Field& f, int limit);
/// An array of at most `limit` elements (`what` and `flag` name them in the message).
void check_count(const Field& f, std::string_view what, int limit, std::string_view flag);

// ---- sections ------------------------------------------------------------------------

/// "camera"; fields absent from the request keep `c`'s values (the defaults, or the glTF
/// camera its "gltf" chose, which the caller reads: gltf_camera).
Camera parse_camera(const Field& f, Camera c = {});

/// A material; fields absent from the request keep `m`'s values (the defaults, or an
/// imported glTF material's). Its "texture" names one of `textures`.
Material parse_material(const Field& f, const std::map<std::string, Texture>& textures,
                        Material m = {});

/// An object's "transform" as a model matrix.
glm::dmat4 parse_transform(const Field& f);

/// An object's "material": "default" or a name among scene.materials.
std::string material_name(const Field& f, const Scene& scene);

/// One entry of "objects" whose mesh is not a glTF asset.
Object parse_object(const Field& f, const Scene& scene);

/// A light; fields absent from the request keep `l`'s values (the defaults, or an imported
/// glTF light's). Its "space" may name an object of `scene`.
Light parse_light(const Field& f, const Scene& scene, Light l = {});

/// A light's "name", or "" when it has none (parse_light checks it).
std::string light_name(const Field& f);

/// "output".
OutputOptions parse_output(const Field& f);

}  // namespace shadepipe::server::request_detail
