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

/// Compiles and links the sources, binding the position attribute to location 0 and the
/// normal to 1 unless the program places them itself. Fails with shader_compile and an
/// Error::shader detail (stage, diagnostics on the caller's lines, the driver's log); the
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
/// request value does not fit its declared type. Appends to `warnings` what nothing set,
/// request uniforms the program does not declare, and interface names declared with
/// another type.
Status bind_custom_uniforms(const gl::Api& gl, CustomProgram& program, const CustomShaders& shaders,
                            const DrawInputs& draw, std::vector<std::string>& warnings);

}  // namespace shadepipe::detail
