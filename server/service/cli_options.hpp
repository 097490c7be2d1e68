// Options shared by the commands that create a context and accept requests: backend choice
// and request limits. One parser, so `render`, `info` and `serve` spell them the same way.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/context.hpp>
#include <shadepipe/json/json_text.hpp>
#include <shadepipe/renderer.hpp>

#include "protocol/request.hpp"

namespace shadepipe::server {

struct CommonOptions {
  ContextOptions context;
  /// `--backend reference`: render with the float64 CPU reference renderer, no GL context.
  bool reference = false;
  RequestLimits limits;
  JsonLimits json;
  /// --asset-root: where glTF file references resolve; empty refuses them (asset_denied).
  std::string asset_root;
  /// --shader-cache DIR (its programs/ subdirectory), --shader-cache-max-mb,
  /// --inline-lighting and --cull-hidden.
  RendererOptions renderer;
  std::string shader_cache;  ///< DIR as given; empty: no shader cache
};

/// Help text for the options CommonOptions understands.
extern const char* const kCommonOptionsHelp;

/// If args[i] is one of the common options, consumes it (and its value), advancing i, and
/// returns true. On a malformed value returns true and sets `error`.
bool parse_common_option(std::span<char*> args, std::size_t& i, CommonOptions& options,
                         std::string& error);

/// With --shader-cache DIR: points Mesa's own disk cache at DIR/mesa (MESA_SHADER_CACHE_DIR,
/// and MESA_SHADER_CACHE_MAX_SIZE at the same bound), unless the environment already sets
/// them. Call once, before any GL context of the process (or of its children) exists: Mesa
/// reads them when it first initialises.
void apply_shader_cache_environment(const CommonOptions& options);

/// {"inline_lighting": "auto"|"always"|"never", "cull_hidden": "auto"|"never",
/// "shader_cache": DIR or null}: what `info` reports of the renderer options.
nlohmann::ordered_json renderer_json(const CommonOptions& options);

/// The command-line arguments that pass every common option (context, assets, limits,
/// shader cache, --inline-lighting, --cull-hidden) on to a child `shadepipe serve`, so that
/// it renders as the parent would.
std::vector<std::string> common_arguments(const CommonOptions& options);

}  // namespace shadepipe::server
