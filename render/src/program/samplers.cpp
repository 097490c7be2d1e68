// The sampler uniforms of a custom program (samplers.hpp); api/SHADERS.md ("Samplers and
// textures") documents the units and the defaults this file describes.
#include "program/samplers.hpp"

#include <algorithm>
#include <array>

#include "program/custom_interface.hpp"

namespace shadepipe::detail {

namespace {

using K = TexelKind;

constexpr std::array kSamplers{
    SamplerType{GL_SAMPLER_1D, "sampler1D", GL_TEXTURE_1D, K::floating},
    SamplerType{GL_SAMPLER_2D, "sampler2D", GL_TEXTURE_2D, K::floating},
    SamplerType{GL_SAMPLER_3D, "sampler3D", GL_TEXTURE_3D, K::floating},
    SamplerType{GL_SAMPLER_CUBE, "samplerCube", GL_TEXTURE_CUBE_MAP, K::floating},
    SamplerType{GL_SAMPLER_1D_ARRAY, "sampler1DArray", GL_TEXTURE_1D_ARRAY, K::floating},
    SamplerType{GL_SAMPLER_2D_ARRAY, "sampler2DArray", GL_TEXTURE_2D_ARRAY, K::floating},
    SamplerType{GL_SAMPLER_CUBE_MAP_ARRAY, "samplerCubeArray", GL_TEXTURE_CUBE_MAP_ARRAY,
                K::floating},
    SamplerType{GL_SAMPLER_2D_RECT, "sampler2DRect", GL_TEXTURE_RECTANGLE, K::floating},
    SamplerType{GL_SAMPLER_BUFFER, "samplerBuffer", GL_TEXTURE_BUFFER, K::floating},
    SamplerType{GL_SAMPLER_2D_MULTISAMPLE, "sampler2DMS", GL_TEXTURE_2D_MULTISAMPLE, K::floating},
    SamplerType{GL_SAMPLER_2D_MULTISAMPLE_ARRAY, "sampler2DMSArray",
                GL_TEXTURE_2D_MULTISAMPLE_ARRAY, K::floating},
    SamplerType{GL_SAMPLER_1D_SHADOW, "sampler1DShadow", GL_TEXTURE_1D, K::shadow},
    SamplerType{GL_SAMPLER_2D_SHADOW, "sampler2DShadow", GL_TEXTURE_2D, K::shadow},
    SamplerType{GL_SAMPLER_CUBE_SHADOW, "samplerCubeShadow", GL_TEXTURE_CUBE_MAP, K::shadow},
    SamplerType{GL_SAMPLER_1D_ARRAY_SHADOW, "sampler1DArrayShadow", GL_TEXTURE_1D_ARRAY, K::shadow},
    SamplerType{GL_SAMPLER_2D_ARRAY_SHADOW, "sampler2DArrayShadow", GL_TEXTURE_2D_ARRAY, K::shadow},
    SamplerType{GL_SAMPLER_CUBE_MAP_ARRAY_SHADOW, "samplerCubeArrayShadow",
                GL_TEXTURE_CUBE_MAP_ARRAY, K::shadow},
    SamplerType{GL_SAMPLER_2D_RECT_SHADOW, "sampler2DRectShadow", GL_TEXTURE_RECTANGLE, K::shadow},
    SamplerType{GL_INT_SAMPLER_1D, "isampler1D", GL_TEXTURE_1D, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_2D, "isampler2D", GL_TEXTURE_2D, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_3D, "isampler3D", GL_TEXTURE_3D, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_CUBE, "isamplerCube", GL_TEXTURE_CUBE_MAP, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_1D_ARRAY, "isampler1DArray", GL_TEXTURE_1D_ARRAY, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_2D_ARRAY, "isampler2DArray", GL_TEXTURE_2D_ARRAY, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_CUBE_MAP_ARRAY, "isamplerCubeArray", GL_TEXTURE_CUBE_MAP_ARRAY,
                K::signed_integer},
    SamplerType{GL_INT_SAMPLER_2D_RECT, "isampler2DRect", GL_TEXTURE_RECTANGLE, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_BUFFER, "isamplerBuffer", GL_TEXTURE_BUFFER, K::signed_integer},
    SamplerType{GL_INT_SAMPLER_2D_MULTISAMPLE, "isampler2DMS", GL_TEXTURE_2D_MULTISAMPLE,
                K::signed_integer},
    SamplerType{GL_INT_SAMPLER_2D_MULTISAMPLE_ARRAY, "isampler2DMSArray",
                GL_TEXTURE_2D_MULTISAMPLE_ARRAY, K::signed_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_1D, "usampler1D", GL_TEXTURE_1D, K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_2D, "usampler2D", GL_TEXTURE_2D, K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_3D, "usampler3D", GL_TEXTURE_3D, K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_CUBE, "usamplerCube", GL_TEXTURE_CUBE_MAP,
                K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_1D_ARRAY, "usampler1DArray", GL_TEXTURE_1D_ARRAY,
                K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_2D_ARRAY, "usampler2DArray", GL_TEXTURE_2D_ARRAY,
                K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_CUBE_MAP_ARRAY, "usamplerCubeArray",
                GL_TEXTURE_CUBE_MAP_ARRAY, K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_2D_RECT, "usampler2DRect", GL_TEXTURE_RECTANGLE,
                K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_BUFFER, "usamplerBuffer", GL_TEXTURE_BUFFER,
                K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_2D_MULTISAMPLE, "usampler2DMS", GL_TEXTURE_2D_MULTISAMPLE,
                K::unsigned_integer},
    SamplerType{GL_UNSIGNED_INT_SAMPLER_2D_MULTISAMPLE_ARRAY, "usampler2DMSArray",
                GL_TEXTURE_2D_MULTISAMPLE_ARRAY, K::unsigned_integer},
};

}  // namespace

std::optional<SamplerType> sampler_type(GLenum type) {
  for (const SamplerType& s : kSamplers)
    if (s.gl == type) return s;
  return std::nullopt;
}

std::string default_texture_text(const SamplerType& type) {
  switch (type.kind) {
    case TexelKind::floating:
      return "opaque white (1, 1, 1, 1)";
    case TexelKind::signed_integer:
    case TexelKind::unsigned_integer:
      return "zero (0, 0, 0, 0)";
    case TexelKind::shadow:
      return "depth 1 compared with GL_LEQUAL: 1 (lit) for any reference depth up to 1";
  }
  return {};
}

void add_sampler(const gl::Api& gl, GLuint program, const std::string& reported, GLint size,
                 const SamplerType& type, std::vector<SamplerSlot>& slots) {
  const bool array = reported.ends_with("[0]");
  const std::string base = array ? reported.substr(0, reported.size() - 3) : reported;
  const GLint elements = array ? std::max(size, 1) : 1;
  for (GLint e = 0; e < elements; ++e) {
    SamplerSlot slot;
    slot.name = array ? base + "[" + std::to_string(e) + "]" : base;
    slot.type = type;
    slot.location = gl.GetUniformLocation(program, slot.name.c_str());
    slot.unit = static_cast<GLint>(slots.size());
    slots.push_back(std::move(slot));
  }
}

void assign_units(const gl::Api& gl, const std::vector<SamplerSlot>& slots) {
  for (const SamplerSlot& s : slots)
    if (s.location >= 0) gl.Uniform1i(s.location, s.unit);
}

Status check_sampler_uniforms(const std::vector<SamplerSlot>& slots, const CustomShaders& shaders) {
  for (const SamplerSlot& s : slots) {
    // The slot's own name, and for an array's first element the array's name.
    std::string names[2] = {s.name, {}};
    if (s.name.ends_with("[0]")) names[1] = s.name.substr(0, s.name.size() - 3);
    for (const std::string& n : names) {
      if (n.empty() || !shaders.uniforms.contains(n)) continue;
      return make_error(ErrorCode::invalid_request,
                        "uniform \"" + n + "\" is a sampler (" + std::string(s.type.name) +
                            "): shadepipe gives every sampler a texture unit of its own; give "
                            "its texture in \"textures\": {\"" +
                            s.name + "\": ...} instead of a value in \"uniforms\"",
                        shaders.path + "/uniforms/" + pointer_token(n));
    }
  }
  return Ok{};
}

const Texture* texture_for(const SamplerSlot& slot, const Scene& scene,
                           std::vector<std::string>& warnings) {
  const std::string reads = "it reads the default texture, " + default_texture_text(slot.type);
  const auto it = scene.textures.find(slot.name);
  if (it == scene.textures.end()) {
    warnings.push_back("sampler \"" + slot.name + "\" (" + std::string(slot.type.name) +
                       ") has no texture: " + reads + "; give one with \"textures\": {\"" +
                       slot.name + "\": {\"blob\": N}} in the request");
    return nullptr;
  }
  if (slot.type.gl != GL_SAMPLER_2D) {
    warnings.push_back("texture \"" + slot.name + "\" is a 2D image, but sampler \"" + slot.name +
                       "\" is declared " + std::string(slot.type.name) +
                       ": only sampler2D reads a request's textures, so " + reads);
    return nullptr;
  }
  return &it->second;
}

}  // namespace shadepipe::detail
