// Custom programs on GL: compiling and linking caller-supplied GLSL with failures mapped to
// structured diagnostics, asking the linked program what it declares (active attributes and
// uniforms), and setting every declared uniform for one draw from the request's values and
// the documented interface (custom_interface.hpp). CustomPrograms (custom_programs.hpp) keeps
// them by their sources.
#pragma once

#include <string>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/shaders.hpp>

#include "gl/gl_api.hpp"
#include "gl/handles.hpp"
#include "program/custom_interface.hpp"
#include "program/interface_names.hpp"
#include "program/preset_interfaces.hpp"
#include "program/program_builder.hpp"
#include "program/program_cache.hpp"
#include "program/samplers.hpp"

namespace shadepipe::detail {

/// One active uniform: its declaration, the location of each array element, and the value
/// each element had right after linking (its GLSL initialiser, or zero), so that a value a
/// request set once does not leak into the next request that leaves it alone.
struct UniformSlot {
  DeclaredUniform decl;
  std::vector<GLint> locations;              ///< per element
  std::vector<std::vector<double>> initial;  ///< per element, decl.type.components() values
  std::vector<bool> dirty;                   ///< per element: set since the initial value
};

struct CustomProgram {
  gl::Program program;
  std::vector<UniformSlot> uniforms;
  int light_capacity = 0;
  TypedLightRoom typed_lights;               ///< LearnOpenGL's dirLight, pointLights[i], spotLight
  std::vector<LightProduct> light_products;  ///< Angel's light position times a matrix
  /// The interfaces detected from what the program declares (detect_interfaces).
  std::vector<Interface> interfaces;
  GLint position = -1;  ///< attribute locations the mesh is fed at (-1: not declared)
  GLint normal = -1;
  GLint color = -1, texcoord = -1;
  /// Every active sampler (array element), each on a unit of its own (samplers.hpp); the
  /// units are set at the program's first draw (units_assigned).
  std::vector<SamplerSlot> samplers;
  bool units_assigned = false;
  /// Said once per render that uses the program: compile warnings, attributes nothing
  /// feeds, uniform blocks.
  std::vector<std::string> warnings;
};

/// Compiles and links the sources, binding the position, normal, colour and texture
/// coordinate attributes to locations 0 to 3 unless the program places them itself. Each
/// semantic is fed through the request's name for it, else through the first of its
/// default and preset names (attribute_names) that the program declares. Fails with
/// shader_compile and an Error::shader detail (stage, diagnostics on the caller's lines, the
/// driver's log; a source without #version says first which version its syntax needs); the
/// path is the stage's source ("/shaders/fragment") or the shaders for a link failure.
/// `newest_glsl` (e.g. 450; 0 for no limit) lowers a newer #version to it, with a warning.
/// With an enabled `cache`, a program linked before (same sources, attribute names and
/// driver) is loaded from its binary instead, with the compile warnings it had then;
/// failures are never cached (program_builder.hpp). Fails with gl_error when GL errors were
/// pending before the cache was asked.
Result<CustomProgram> build_custom_program(const gl::Api& gl, const CustomShaders& shaders,
                                           int newest_glsl, ProgramBinaryCache& cache,
                                           CacheUse& use);

/// Sets every active uniform of the (bound) program for one draw: a value the request gives
/// by the uniform's name (or one element's, "name[i]") first, else the documented
/// interface, else the initial value. Fails with invalid_request naming the uniform when a
/// request value does not fit its declared type. Appends to `warnings` what nothing set
/// (with the interface name it is a near miss of), request uniforms the program does not
/// declare (with the declared name they are a near miss of), interface names declared with
/// another type, and lights left out.
Status bind_custom_uniforms(const gl::Api& gl, CustomProgram& program, const CustomShaders& shaders,
                            const DrawInputs& draw, std::vector<std::string>& warnings);

}  // namespace shadepipe::detail
