// Options shared by the commands that create a context and accept requests: backend choice
// and request limits. One parser, so `render`, `info` and `serve` spell them the same way.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <shadepipe/context.hpp>

#include "json_text.hpp"
#include "request.hpp"

namespace shadepipe::server {

struct CommonOptions {
  ContextOptions context;
  /// `--backend reference`: render with the float64 CPU reference renderer, no GL context.
  bool reference = false;
  RequestLimits limits;
  JsonLimits json;
  /// --asset-root: where glTF file references resolve; empty refuses them (asset_denied).
  std::string asset_root;
};

/// Help text for the options CommonOptions understands.
extern const char* const kCommonOptionsHelp;

/// If args[i] is one of the common options, consumes it (and its value), advancing i, and
/// returns true. On a malformed value returns true and sets `error`.
bool parse_common_option(std::span<char*> args, std::size_t& i, CommonOptions& options,
                         std::string& error);

}  // namespace shadepipe::server
