// The one way GLSL sources become a linked program, for the built-in variants
// (builtin_programs.hpp) and for a caller's custom shaders (custom_program.hpp) alike: ask
// the program binary cache first (program_cache.hpp), else compile both stages, bind the
// attribute locations, link, read every step's info log, and store what linked. What the
// two kinds of program differ in stays with them: the fields of the cache key, how a failed
// step becomes an Error, and the notes a cached binary keeps (custom programs keep their
// compile warnings, which a cache hit must report again).
#pragma once

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <shadepipe/error.hpp>

#include "gl/gl_api.hpp"
#include "gl/handles.hpp"
#include "program/program_cache.hpp"

namespace shadepipe::detail {

/// The steps of building a program from source, in their order.
enum class BuildStep { vertex, fragment, link };

/// An attribute bound to a location before linking (glBindAttribLocation).
struct AttributeBinding {
  GLuint location = 0;
  const char* name = "";
};

/// What a build did with the program binary cache.
struct CacheUse {
  bool hit = false;     ///< the program came from the cache
  bool miss = false;    ///< the cache is on but did not have it (compiled, then stored)
  std::string warning;  ///< a store that failed, once per cache
};

/// The driver's info log of each step ("" when it said nothing or the step did not run).
struct BuildLogs {
  std::string vertex, fragment, link;
};

/// Everything that decides what is built.
struct ProgramSources {
  /// The fields of the program's cache key (ProgramBinaryCache::key), its sources included.
  std::span<const std::string_view> key;
  const std::string& vertex;
  const std::string& fragment;
  std::span<const AttributeBinding> attributes;
};

/// A program as build_program leaves it.
struct ProgramBuild {
  gl::Program program;              ///< linked; empty when a step failed
  std::optional<BuildStep> failed;  ///< the step that failed; its log is in `logs`
  BuildLogs logs;                   ///< compiled here: each step's log; empty on a cache hit
  std::string notes;                ///< a cache hit: the notes stored with the program
};

/// Called once a program linked from source, before it is stored: the notes its cached
/// binary keeps. Null: none.
using BuildNotes = std::function<std::string(const BuildLogs&)>;

/// Builds the program of `sources`. With an enabled `cache`, a program stored under the key
/// is loaded from its binary; otherwise both stages are compiled and linked (the shaders are
/// detached once linked) and, with the cache on, stored with `notes`. A failed compile or
/// link is not an Error here but `failed` with the driver's log, for the caller to word;
/// failures are never cached. Fails with gl_error, before compiling anything, when GL errors
/// were pending before the cache was asked.
Result<ProgramBuild> build_program(const gl::Api& gl, ProgramBinaryCache& cache,
                                   const ProgramSources& sources, CacheUse& use,
                                   const BuildNotes& notes = {});

}  // namespace shadepipe::detail
