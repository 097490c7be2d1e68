// The custom programs a renderer keeps, by everything that changes what is compiled or
// linked (both sources and the attribute names the request gives). A grader sends many different
// programs, so they are bounded: past the bound the whole set is dropped and rebuilt on demand, the
// binary cache (program_cache.hpp) making that cheap across processes.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <shadepipe/error.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/shaders.hpp>

#include "gl/gl_api.hpp"
#include "program/custom_program.hpp"
#include "program/program_cache.hpp"

namespace shadepipe::detail {

class CustomPrograms {
 public:
  /// `newest_glsl`: the context's GLSL version (build_custom_program).
  CustomPrograms(const gl::Api& gl, ProgramBinaryCache& cache, int newest_glsl)
      : gl_(gl), cache_(cache), newest_glsl_(newest_glsl) {}

  /// The program of `shaders`: counts a hit, or a miss and builds it, adding to the compile
  /// time and cache counts of `stats` and to `warnings` a failed store. Fails as
  /// build_custom_program does.
  Result<CustomProgram*> get(const CustomShaders& shaders, RenderStats& stats,
                             std::vector<std::string>& warnings);

  /// Whether programs were deleted since the last call (a new program may then reuse the
  /// name of one that was bound).
  bool take_evicted() { return std::exchange(evicted_, false); }

  std::size_t size() const { return programs_.size(); }

 private:
  const gl::Api& gl_;
  ProgramBinaryCache& cache_;
  int newest_glsl_;
  std::map<std::string, CustomProgram> programs_;
  bool evicted_ = false;
};

}  // namespace shadepipe::detail
