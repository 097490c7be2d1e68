// The request's "textures" (api/REQUEST.md, "Textures") and the texture fields of its
// materials: PNG images from blobs or from files beneath the asset root, with their wrap and
// filter options, mapped onto the scene model's Texture. Private to the request parser
// (request.cpp and scene_sections.cpp).
//
// Every reader here throws json_reader::JsonFailure, which parse_request catches.
#pragma once

#include <map>
#include <string>

#include <glm/glm.hpp>

#include <shadepipe/json/reader.hpp>
#include <shadepipe/scene.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server::request_detail {

/// "textures": name -> texture. Each name is a GLSL uniform name (the sampler it binds
/// to); each image is a PNG from a blob or a file beneath context.asset_root, checked up to
/// its header and decoded (unless context.decode_images is false). Every texture's PNG, and
/// the decoded RGBA of all of them together, is at most limits.max_asset_bytes.
std::map<std::string, Texture> parse_textures(const json_reader::Field& f,
                                              const RequestLimits& limits, Blobs blobs,
                                              const ParseContext& context);

/// A material's "texture": the name of one of `textures`, or null for none ("").
std::string texture_name(const json_reader::Field& f,
                         const std::map<std::string, Texture>& textures);

/// A material's "texture_transform" ({"offset", "rotation", "scale"}) as the matrix of
/// shadepipe::texture_transform.
glm::dmat3 parse_texture_transform(const json_reader::Field& f);

}  // namespace shadepipe::server::request_detail
