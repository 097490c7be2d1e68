// The interface presets of custom programs (api/SHADERS.md): Angel's textbook names
// ("Interactive Computer Graphics": ModelView, AmbientProduct, LightPosition, ...) and
// LearnOpenGL's lighting chapters (model, lightPos, material.*, light.*, dirLight,
// pointLights[i], spotLight), computed on the CPU in double like the lecture's and the
// modern names (custom_interface.hpp), which ask this file for any name of theirs.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "program/custom_interface.hpp"
#include "scene/frame.hpp"

namespace shadepipe::detail {

/// A preset's value of a uniform for one draw.
struct PresetValue {
  bool known = false;  ///< the name is a preset's
  /// The value; nullopt (with `known`) when the declared type is not one the name takes.
  std::optional<InterfaceValue> value;
  std::string_view expected;  ///< the types the name takes, e.g. "vec4 or vec3"
};
PresetValue preset_value(const DeclaredUniform& uniform, const DrawInputs& draw);

/// Whether the name is one of the presets' single-light names (Angel's products and light
/// position, LearnOpenGL's lightPos, lightColor and light.*), which take light 0.
bool preset_takes_light_zero(std::string_view name);

/// Why a preset name is left unbound, or "" when it is bound (or no preset's):
/// LearnOpenGL's outerCutOff, which the model has no soft spot edge for.
std::string_view preset_unbound_reason(std::string_view name);

/// A stage that multiplies Angel's light position by a matrix itself (some of Angel's
/// examples compute ModelView * LightPosition): the warning the draw gets when the
/// interface binds that uniform, which is in eye space already.
struct LightProduct {
  std::string uniform;  ///< "LightPosition", "lightPosition" or "uLightPosition"
  std::string warning;
};
std::vector<LightProduct> angel_light_products(const std::string& vertex,
                                               const std::string& fragment);

/// The lights of LearnOpenGL's multiple-lights chapter a program declares room for:
/// dirLight takes the scene's first parallel light, spotLight its first spot light,
/// pointLights[i] its i-th point light (without a spot).
struct TypedLightRoom {
  bool parallel = false;
  bool spot = false;
  int points = 0;  ///< the largest pointLights index declared, plus one
  bool any() const { return parallel || spot || points > 0; }
};
TypedLightRoom typed_light_room(const std::vector<DeclaredUniform>& uniforms);

/// The warning for the scene's lights that none of the program's light names takes (those
/// from `capacity` on, less those the typed room takes); "" when every light is taken or the
/// program takes no light at all.
std::string lights_left_out(int capacity, const TypedLightRoom& room, const Frame& frame);

}  // namespace shadepipe::detail
