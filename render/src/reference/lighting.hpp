// The modified Phong reflection model of docs/MODEL.md#the-reflection-model, in double precision:
// the one definition of "what colour is this eye-space point" that the float64 reference renderer
// and the tests use, and that the built-in GLSL shaders mirror rule for rule.
//
// Why the rules below are spelled out so precisely: the GL renderer is compared against this
// code pixel by pixel, so every place where the textbook formula is undefined (0^0, a zero
// normal, a light sitting on the surface, L = -V, an infinite attenuation) has one chosen
// answer here, and the shaders must choose the same one. api/NUMERICS.md explains each.
#pragma once

#include <glm/glm.hpp>

#include <span>

#include <shadepipe/scene.hpp>

#include "scene/frame.hpp"

namespace shadepipe::detail {

/// Below this length a normal is degenerate and replaced by V (it faces the viewer).
inline constexpr double kDegenerateNormal = 1e-20;
/// A point or spot light closer to the surface point than this fraction of the point's
/// distance from the eye sits on the surface: L = N and d = 0.
inline constexpr double kLightOnSurface = 1e-6;
/// Below this length L + V is treated as zero (L = -V): the Blinn-Phong specular is 0.
inline constexpr double kDegenerateHalfway = 1e-6;
/// The attenuation denominator is at least this, so att is at most 1e30 (never infinite).
inline constexpr double kMinAttenuationDenominator = 1e-30;

/// x^e with the conventions of the shading model: 0^0 = 1 exactly (e == 0 gives 1 for
/// every x), x <= 0 gives 0 otherwise, and x is clamped to at most 1 (bases are cosines; a
/// rounding excess over 1 must not blow up under a huge exponent).
double powz(double x, double e);

/// The unclamped intensity I of docs/MODEL.md#the-reflection-model at eye-space point `p` (camera
/// at the origin) with normal `n` (any length; zero or non-finite faces the viewer), for the
/// eye-space lights of a prepared Frame. This is what Gouraud shading evaluates per vertex before
/// interpolation; each component is >= 0 and never NaN (it may be +inf only when colours
/// are so large that their products overflow).
glm::dvec3 lighting_intensity(const glm::dvec3& p, const glm::dvec3& n, const Material& material,
                              std::span<const EyeLight> lights, const glm::dvec3& global_ambient,
                              Reflection reflection);

/// The output colour for an intensity: RGB = clamp(I, 0, 1), alpha = kd.a.
glm::dvec4 lighting_colour(const glm::dvec3& intensity, const Material& material);

/// lighting_colour(lighting_intensity(...)): the per-fragment colour of Phong shading.
glm::dvec4 shade_point(const glm::dvec3& p, const glm::dvec3& n, const Material& material,
                       std::span<const EyeLight> lights, const glm::dvec3& global_ambient,
                       Reflection reflection);

}  // namespace shadepipe::detail
