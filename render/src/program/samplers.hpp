// The sampler uniforms of a custom program. GL gives every sampler uniform the value 0, so
// unless the renderer intervenes all of them read texture unit 0; two samplers of different
// types on one unit (a sampler1D and a sampler2D, as course templates declare) make every
// draw fail with GL_INVALID_OPERATION, and a sampler whose unit holds no texture of its
// type reads an incomplete texture. So each active sampler (each element of a sampler
// array) gets a unit of its own, set once after linking, and every draw binds a defined
// texture of the sampler's type to it: the scene's texture of the sampler's name
// (Scene::textures) when there is one, else a default (default_texture_text). This file
// holds what needs no texture objects: the table of sampler types, the units, and the
// choice of texture with its warnings; renderer/texture_cache.hpp makes the textures.
#pragma once

#include <GL/glcorearb.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/scene.hpp>
#include <shadepipe/shaders.hpp>

#include "gl/gl_api.hpp"

namespace shadepipe::detail {

/// What a sampler's texels are: floats (normalised), signed or unsigned integers, or depths
/// compared against a reference (shadow samplers).
enum class TexelKind { floating, signed_integer, unsigned_integer, shadow };

/// One GLSL sampler type.
struct SamplerType {
  GLenum gl = 0;                  ///< GL_SAMPLER_2D
  std::string_view name;          ///< "sampler2D"
  GLenum target = GL_TEXTURE_2D;  ///< the texture target it reads
  TexelKind kind = TexelKind::floating;
};

/// The sampler type of a uniform type enum; nullopt for anything that is not a sampler
/// (images and atomic counters included).
std::optional<SamplerType> sampler_type(GLenum type);

/// What the default texture of a sampler type holds, for warnings and the docs:
/// "opaque white (1, 1, 1, 1)", "zero (0, 0, 0, 0)", "depth 1 ...".
std::string default_texture_text(const SamplerType& type);

/// One sampler, or one element of a sampler array, and the unit it reads.
struct SamplerSlot {
  std::string name;  ///< as textures are keyed: "uTex", "material.diffuse", "uTex[1]"
  SamplerType type;
  GLint location = -1;
  GLint unit = 0;
};

/// Adds the slots of an active sampler uniform as GL reports it (`reported` may end in
/// "[0]" for an array of `size` elements) to `slots`, each with the next free unit.
void add_sampler(const gl::Api& gl, GLuint program, const std::string& reported, GLint size,
                 const SamplerType& type, std::vector<SamplerSlot>& slots);

/// Points every slot's sampler at its unit (glUniform1i); the program must be bound.
void assign_units(const gl::Api& gl, const std::vector<SamplerSlot>& slots);

/// Fails with invalid_request at `shaders.path`/uniforms/NAME when the request's uniforms
/// give a value to a sampler: its unit is shadepipe's, its texture comes from "textures".
Status check_sampler_uniforms(const std::vector<SamplerSlot>& slots, const CustomShaders& shaders);

/// The scene texture a slot reads: the one of its name when its type can read it (a 2D
/// image: sampler2D), else nullptr for the default of its type, with a warning that says
/// what it reads and how to give it a texture.
const Texture* texture_for(const SamplerSlot& slot, const Scene& scene,
                           std::vector<std::string>& warnings);

}  // namespace shadepipe::detail
