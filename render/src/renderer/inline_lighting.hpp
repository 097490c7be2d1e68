// Inlined lighting: the material and the lights of one draw written as GLSL constants, so
// that the compiler folds every product and comparison of them. On llvmpipe that halves the
// per-fragment cost of the built-in phong shader with several lights (BENCHMARKS.md); the
// price is one program per distinct set of values, which is why the renderer only does it
// for draws where the shading work outweighs a compile (RendererOptions::inline_lighting).
#pragma once

#include <glm/glm.hpp>

#include <optional>
#include <string>
#include <vector>

#include <shadepipe/scene.hpp>

#include "scene/frame.hpp"

namespace shadepipe::detail {

/// The body of the SP_CONSTANTS macro (one line) declaring uMaterial, uGlobalAmbient,
/// uPoint, uParallel and uSpot as constants with exactly the float values the uniforms would
/// hold (each double rounded to float, then written as the shortest decimal that reads back
/// as that float): material_constants() followed by light_constants(). nullopt when some
/// value cannot be compiled in without changing what the shader computes: not finite in
/// float, subnormal (llvmpipe flushes those at run time, constant folding may not), or so
/// large or small that a folded product could overflow or underflow where the run-time
/// order of operations does not (outside 1e-12..1e12).
std::optional<std::string> lighting_constants(const Material& material,
                                              const glm::dvec3& global_ambient,
                                              const std::vector<EyeLight>& lights);

/// The uMaterial and uGlobalAmbient part, as above (one per object).
std::optional<std::string> material_constants(const Material& material,
                                              const glm::dvec3& global_ambient);
/// The uPoint, uParallel and uSpot part, as above (one per frame); empty without lights.
std::optional<std::string> light_constants(const std::vector<EyeLight>& lights);

}  // namespace shadepipe::detail
