// The programs of the built-in shading models: one per shader variant (FeatureKey,
// shader_variant.hpp), built from shaders/*.glsl with the variant's #define preamble, and
// the uniforms a draw sets on them. Variants whose lighting is compiled in (a key with
// constants, inline_lighting.hpp) serve only draws with exactly those values, so a service
// with changing lights makes many; they are bounded here, the uniform variants are not (a
// handful of keys covers every scene).
#pragma once

#include <glm/glm.hpp>

#include <cstddef>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include "gl/gl_api.hpp"
#include "gl/handles.hpp"
#include "program/program_cache.hpp"
#include "program/shader_variant.hpp"
#include "scene/frame.hpp"

namespace shadepipe::detail {

/// A linked built-in program and the uniform locations asked of it so far. The setters
/// write to the bound program.
class BuiltinProgram {
 public:
  BuiltinProgram(const gl::Api& gl, gl::Program program) : gl_(&gl), program_(std::move(program)) {}

  GLuint name() const { return program_.get(); }

  /// uModelView, uProjection and uNormalMatrix.
  void set_transforms(const glm::dmat4& model_view, const glm::dmat4& projection,
                      const glm::dmat3& normal_matrix);
  /// uMaterial.
  void set_material(const Material& material);
  /// uGlobalAmbient and the frame's lights, each kind in its array (uPoint, uParallel,
  /// uSpot) in the scene's order.
  void set_lights(const Frame& frame, const glm::dvec3& global_ambient);
  /// What the ray cast of an exact sphere needs: uInvModelView, uSphereRadius and
  /// uOrthographic.
  void set_exact_sphere(const glm::dmat4& model_view, double radius, bool orthographic);
  /// uTexTransform: the material's texture coordinate transform (SP_DIFFUSE_TEXTURE). The
  /// texture itself is read from unit 0.
  void set_texture_transform(const glm::dmat3& transform);
  /// uExposure (SP_EXPOSURE).
  void set_exposure(double exposure);

 private:
  GLint location(const std::string& name);
  void set_vec3(const std::string& name, const glm::dvec3& v);
  void set_float(const std::string& name, double v);

  const gl::Api* gl_;
  gl::Program program_;
  std::unordered_map<std::string, GLint> locations_;
};

/// The built-in programs by feature key, built on first use (program_builder.hpp).
class BuiltinPrograms {
 public:
  /// Reads the shader sources from SHADEPIPE_SHADER_DIR when it is set (shader_sources.hpp).
  BuiltinPrograms(const gl::Api& gl, ProgramBinaryCache& cache);

  /// The program of `key`: counts a hit, or a miss and builds it (from the binary cache
  /// when it has it), adding to the compile time and cache counts of `stats` and to
  /// `warnings` a failed store. Fails with shader_compile when a built-in shader does not
  /// compile or link (only edited sources can), with gl_error on pending GL errors.
  Result<BuiltinProgram*> get(const FeatureKey& key, RenderStats& stats,
                              std::vector<std::string>& warnings);

  /// Whether programs were deleted since the last call (a new program may then reuse the
  /// name of one that was bound).
  bool take_evicted() { return std::exchange(evicted_, false); }

  std::size_t size() const { return programs_.size(); }

 private:
  BuiltinProgram& insert(const FeatureKey& key, BuiltinProgram program);

  const gl::Api& gl_;
  ProgramBinaryCache& cache_;
  std::string shader_dir_;
  std::map<FeatureKey, BuiltinProgram> programs_;
  std::size_t inlined_ = 0;  ///< of programs_, those with compiled-in lighting
  bool evicted_ = false;
};

}  // namespace shadepipe::detail
