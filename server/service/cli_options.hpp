// Options shared by the commands that create a context and accept requests: backend choice,
// renderer options, the asset root and request limits. One table of them (common_options()),
// from which the help text, the parser, `info` (the command and the service's op) and the
// arguments of a child `shadepipe serve` all come, so that every command spells them the
// same way.
#pragma once

#include <cstdint>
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
#include "service/argument_cursor.hpp"

namespace shadepipe::server {

struct CommonOptions {
  ContextOptions context;
  /// `--backend reference`: render with the float64 CPU reference renderer, no GL context.
  bool reference = false;
  RequestLimits limits;
  JsonLimits json;
  /// --asset-root: where glTF and texture file references resolve; empty refuses them
  /// (asset_denied).
  std::string asset_root;
  /// --shader-cache DIR (its programs/ subdirectory), --shader-cache-max-mb,
  /// --inline-lighting and --cull-hidden.
  RendererOptions renderer;
  std::string shader_cache;  ///< DIR as given; empty: no shader cache
};

/// Where `info` reports a common option: under "limits", under "renderer", or not at all.
enum class InfoSection { none, limits, renderer };

/// One row of the table of common options: the flag, the word its help shows for the value,
/// the help heading it is listed under, where and under which key `info` reports it, its
/// help text, and how it reads, reports and passes on the member of CommonOptions it sets.
/// Defaults are the members' own initialisers: value(CommonOptions{}).
struct CommonOption {
  std::string_view flag;     ///< "--max-width"
  std::string_view arg;      ///< "N": the help's "--max-width N"
  std::string_view heading;  ///< the help section it is listed in: "Context", "Assets", "Limits"
  InfoSection info;          ///< where `info` reports it
  std::string_view key;      ///< its field there ("max_width"); "" when `info` leaves it out
  /// Help text. With show_default, one paragraph that the help wraps and ends with
  /// "(default V)"; without, lines as they are shown, "\n" between them.
  std::string_view help;
  bool show_default;
  /// Reads the value after the flag into the options; a bad value is recorded in the cursor.
  void (*parse)(ArgumentCursor& args, CommonOptions& options);
  /// The value as `info` reports it (and as the help shows the default).
  nlohmann::ordered_json (*value)(const CommonOptions& options);
  /// The value to hand a child `shadepipe serve` after the flag; nullopt leaves the flag
  /// out (the child's default is the same).
  std::optional<std::string> (*argument)(const CommonOptions& options);
};

/// Every common option, in the order of the help text; `info` and common_arguments list
/// them in the same order.
std::span<const CommonOption> common_options();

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
/// one field per row of common_options() reported under "limits", in its order. `message_limits`
/// are the fields of a caller that also bound one message (serve's "max_header_bytes"); they follow
/// "max_request_bytes", the bound on its size.
nlohmann::ordered_json limits_json(
    const CommonOptions& options,
    const nlohmann::ordered_json& message_limits = nlohmann::ordered_json::object());

/// {"inline_lighting": "auto"|"always"|"never", "cull_hidden": "auto"|"never",
/// "shader_cache": DIR or null}: what `info` reports of the renderer options, one field per
/// row of common_options() reported under "renderer".
nlohmann::ordered_json renderer_json(const CommonOptions& options);

/// The command-line arguments that pass every common option (context, assets, limits,
/// shader cache, --inline-lighting, --cull-hidden) on to a child `shadepipe serve`, so that
/// it renders as the parent would.
std::vector<std::string> common_arguments(const CommonOptions& options);

}  // namespace shadepipe::server
