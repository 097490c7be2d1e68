// Options shared by the commands that create a context and accept requests: backend choice
// and request limits. One parser, so `render`, `info` and `serve` spell them the same way;
// one table of the limits (limit_options()), from which the help text, the parser, `info`'s
// "limits" and the arguments of a child `shadepipe serve` all come.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/context.hpp>
#include <shadepipe/renderer.hpp>

#include "protocol/json_text.hpp"
#include "protocol/request.hpp"
#include "service/argument_cursor.hpp"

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

/// One row of the table of limits: `--max-width N` (a positive integer) sets one member of
/// CommonOptions, which `info` reports as "max_width". The members differ in type (int,
/// std::uint64_t, std::size_t); the row reaches its member through get and set, which
/// carry every value as std::uint64_t, and `max` is the largest value the member holds.
/// The default is the member's own initialiser: get(CommonOptions{}).
struct LimitOption {
  std::string_view flag;  ///< "--max-width"
  std::string_view key;   ///< "max_width": its field in `info`'s "limits"
  std::string_view help;  ///< "largest image width"; the help text adds "(default 8192)"
  std::uint64_t max;      ///< the member type's largest value
  std::uint64_t (*get)(const CommonOptions&);
  void (*set)(CommonOptions&, std::uint64_t);
};

/// The limits, in the order in which the help text, `info` and common_arguments list them.
std::span<const LimitOption> limit_options();

/// Help text for the options CommonOptions understands (the tail of every command's --help).
std::string common_options_help();

/// If the argument `args` took last is one of the common options, reads its value and
/// returns true; a malformed or missing value is recorded in args.error(). Returns false
/// for any other argument, taking nothing.
bool parse_common_option(ArgumentCursor& args, CommonOptions& options);

/// With --shader-cache DIR: points Mesa's own disk cache at DIR/mesa (MESA_SHADER_CACHE_DIR,
/// and MESA_SHADER_CACHE_MAX_SIZE at the same bound), unless the environment already sets
/// them. Call once, before any GL context of the process (or of its children) exists: Mesa
/// reads them when it first initialises.
void apply_shader_cache_environment(const CommonOptions& options);

/// {"max_width": N, ..., "max_json_depth": N}: the limits in force as `info` reports them,
/// one field per row of limit_options(), in its order. `message_limits` are the fields of a
/// caller that also bound one message (serve's "max_header_bytes"); they follow
/// "max_request_bytes", the bound on its size.
nlohmann::ordered_json limits_json(
    const CommonOptions& options,
    const nlohmann::ordered_json& message_limits = nlohmann::ordered_json::object());

/// {"inline_lighting": "auto"|"always"|"never", "cull_hidden": "auto"|"never",
/// "shader_cache": DIR or null}: what `info` reports of the renderer options.
nlohmann::ordered_json renderer_json(const CommonOptions& options);

/// The command-line arguments that pass every common option (context, assets, limits,
/// shader cache, --inline-lighting, --cull-hidden) on to a child `shadepipe serve`, so that
/// it renders as the parent would.
std::vector<std::string> common_arguments(const CommonOptions& options);

}  // namespace shadepipe::server
