// Shader variants of the built-in models. A FeatureKey says exactly what a draw needs
// (shading mode, reflection model, how many lights of each type, whether any specular term
// can be non-zero); it becomes a #define preamble (documented in shaders/README.md) and is
// the key of the program cache, so a one-light scene runs a one-light shader.
#pragma once

#include <compare>
#include <cstdint>
#include <string>

#include <shadepipe/scene.hpp>

namespace shadepipe::detail {

struct FeatureKey {
  Shading shading = Shading::phong;
  Reflection reflection = Reflection::blinn_phong;
  std::uint16_t point_lights = 0;
  std::uint16_t parallel_lights = 0;
  std::uint16_t spot_lights = 0;
  bool specular = true;
  /// The object is an exact sphere: its proxy box is drawn and the fragment stage ray-casts
  /// the sphere (GLSL 4.00 for per-sample evaluation under MSAA).
  bool exact_sphere = false;
  /// Pipeline state rather than GLSL: blended objects draw without depth writes in two
  /// culled passes. Kept in the key so statistics and caches see the whole variant.
  bool blended = false;
  /// The mesh has per-vertex colours: they modulate the material's diffuse (with alpha) and
  /// ambient colours (SP_VERTEX_COLOR).
  bool vertex_color = false;
  /// The material has a diffuse texture: sampled at the transformed texture coordinates, it
  /// modulates the diffuse colour (SP_DIFFUSE_TEXTURE).
  bool diffuse_texture = false;
  /// The scene's exposure is not 1: the shaded colour is scaled by uExposure (SP_EXPOSURE).
  bool exposure = false;
  /// The colour is written unclamped, into a float target (RenderOptions::unclamped;
  /// SP_UNCLAMPED).
  bool unclamped = false;
  /// Per-fragment lighting of a mesh within bounded_range (scene/frame.hpp) through a normal
  /// matrix that is far from singular: plain lengths (SP_BOUNDED_RANGE).
  bool bounded_range = false;
  /// Non-empty: the material and lights compiled in as constants (inline_lighting.hpp), the
  /// body of SP_CONSTANTS; such a program serves only draws with exactly these values.
  std::string constants;

  auto operator<=>(const FeatureKey&) const = default;

  /// The #define lines for this key (after the #version line). The defines of the features
  /// added since the first variants (vertex colours, textures, exposure) are only written
  /// when on, so a key without them has the very preamble it always had.
  std::string preamble() const;
  /// A short human-readable name, e.g. "phong/blinn/p1d0s0/spec", with "/inline" when
  /// the lighting is compiled in, "/bounded" within bounded_range, "/color", "/texture",
  /// "/exposure" for those features.
  std::string name() const;
};

}  // namespace shadepipe::detail
