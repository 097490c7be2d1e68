#include "service/cli_options.hpp"

#include <cstdint>
#include <cstdlib>
#include <limits>
#include <optional>
#include <type_traits>

#include "service/mesa_disk_cache.hpp"

namespace shadepipe::server {

namespace {

constexpr const char* kContextAndAssetsHelp =
    R"(Context:
  --backend NAME      auto (default), egl-device, egl-surfaceless or osmesa; auto tries
                      them in that order and reports which one served. `reference`
                      renders with the float64 CPU reference renderer instead (no GL)
  --device N          EGL device index for egl-device (default 0; see `shadepipe info`)
  --shader-cache DIR  keep linked shader programs in DIR/programs (GL program binaries)
                      and Mesa's own shader cache in DIR/mesa, so that the next process
                      skips GLSL compilation; processes may share DIR. Created if
                      missing; a DIR that cannot be written costs a warning, not a render.
                      The driver loads what it finds there: keep DIR private
  --shader-cache-max-mb N  bound of each of the two caches (default 64)
  --inline-lighting WHEN  compile the material and lights of built-in shaders in as
                      constants: auto (default: per-fragment draws when width x height x
                      lights >= 2^21 per distinct material, up to 8 materials), always,
                      or never. Compiled in, a many-light phong draw costs about half;
                      each new set of values costs a compile
  --cull-hidden WHEN  leave out the triangles of closed primitives (tessellated spheres,
                      cubes, tori) that are surely hidden behind their own near side:
                      auto (default) or never. The image is the same; a sphere draws in
                      about half the time
Assets:
  --asset-root DIR    glTF file references ({"gltf": {"file": PATH}} and the external
                      URIs of glTF assets) resolve beneath DIR only (no `..`, absolute
                      paths or symlinks leading out); without it they get asset_denied
Limits (a request past one gets a limit_exceeded error naming the field):
)";

/// The row of the limit `Group::*Member` of CommonOptions (e.g. limits.max_width).
template <auto Group, auto Member>
constexpr LimitOption limit(std::string_view flag, std::string_view key, std::string_view help) {
  using T = std::remove_cvref_t<decltype(std::declval<CommonOptions&>().*Group.*Member)>;
  static_assert(std::is_integral_v<T> && sizeof(T) <= sizeof(std::uint64_t));
  return {flag,
          key,
          help,
          static_cast<std::uint64_t>(std::numeric_limits<T>::max()),
          [](const CommonOptions& o) { return static_cast<std::uint64_t>(o.*Group.*Member); },
          [](CommonOptions& o, std::uint64_t v) { o.*Group.*Member = static_cast<T>(v); }};
}

constexpr auto kRequest = &CommonOptions::limits;
constexpr auto kJson = &CommonOptions::json;

constexpr LimitOption kLimitOptions[] = {
    limit<kRequest, &RequestLimits::max_width>("--max-width", "max_width", "largest image width"),
    limit<kRequest, &RequestLimits::max_height>("--max-height", "max_height",
                                                "largest image height"),
    limit<kRequest, &RequestLimits::max_msaa>("--max-msaa", "max_msaa", "most MSAA samples"),
    limit<kRequest, &RequestLimits::max_triangles>("--max-triangles", "max_triangles",
                                                   "most triangles in one scene"),
    limit<kRequest, &RequestLimits::max_lights>("--max-lights", "max_lights",
                                                "most lights in one scene"),
    limit<kRequest, &RequestLimits::max_objects>("--max-objects", "max_objects",
                                                 "most objects in one scene"),
    limit<kRequest, &RequestLimits::max_shader_bytes>("--max-shader-bytes", "max_shader_bytes",
                                                      "longest custom shader source, per stage"),
    limit<kRequest, &RequestLimits::max_asset_bytes>(
        "--max-asset-bytes", "max_asset_bytes",
        "largest glTF asset, and largest file an asset reads"),
    limit<kJson, &JsonLimits::max_bytes>("--max-request-bytes", "max_request_bytes",
                                         "largest request text"),
    limit<kJson, &JsonLimits::max_depth>("--max-json-depth", "max_json_depth",
                                         "deepest JSON nesting"),
};

/// The help lines of one option: "  FLAG ARG" in a 20-column field (or longer, then two
/// blanks), its text from column 22, wrapped at column 90 with continuation lines indented
/// to column 22, as the hand-written lines above are.
std::string option_help(std::string_view usage, std::string_view text) {
  constexpr std::size_t kIndent = 22, kWidth = 90;
  std::string out = "  " + std::string(usage);
  out.append(out.size() < kIndent - 2 ? kIndent - out.size() : 2, ' ');
  std::size_t line_start = 0, column = out.size();
  bool first_word = true;
  while (!text.empty()) {
    const std::size_t blank = text.find(' ');
    const std::string_view word = text.substr(0, blank);
    text = blank == std::string_view::npos ? std::string_view() : text.substr(blank + 1);
    if (!first_word && column + 1 + word.size() > kWidth) {
      out += '\n';
      line_start = out.size();
      out.append(kIndent, ' ');
    } else if (!first_word) {
      out += ' ';
    }
    out += word;
    column = out.size() - line_start;
    first_word = false;
  }
  return out + '\n';
}

/// The spellings of an option's enumerated values, for parsing and for naming them back.
template <class E>
struct Choice {
  const char* name;
  E value;
};
constexpr Choice<InlineLighting> kInlineLightingChoices[] = {{"auto", InlineLighting::automatic},
                                                             {"always", InlineLighting::always},
                                                             {"never", InlineLighting::never}};
constexpr Choice<HiddenFaces> kCullHiddenChoices[] = {{"auto", HiddenFaces::automatic},
                                                      {"never", HiddenFaces::never}};

/// Reads the value of args.flag() as one of `choices`, or records
/// "FLAG needs a, b or c, got "v"".
template <class E, std::size_t N>
void parse_choice(ArgumentCursor& args, const Choice<E> (&choices)[N], E& out) {
  std::string need;
  for (std::size_t i = 0; i < N; ++i)
    need += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + choices[i].name;
  args.read(out, need, [&choices](std::string_view v) -> std::optional<E> {
    for (const Choice<E>& c : choices)
      if (v == c.name) return c.value;
    return std::nullopt;
  });
}

template <class E, std::size_t N>
std::string choice_name(const Choice<E> (&choices)[N], E value) {
  for (const Choice<E>& c : choices)
    if (c.value == value) return c.name;
  return choices[0].name;
}

}  // namespace

std::span<const LimitOption> limit_options() {
  return kLimitOptions;
}

std::string common_options_help() {
  std::string help = kContextAndAssetsHelp;
  const CommonOptions defaults;
  for (const LimitOption& row : kLimitOptions)
    help += option_help(std::string(row.flag) + " N", std::string(row.help) + " (default " +
                                                          std::to_string(row.get(defaults)) + ")");
  return help;
}

bool parse_common_option(ArgumentCursor& args, CommonOptions& options) {
  const std::string_view name = args.flag();
  for (const LimitOption& row : kLimitOptions) {
    if (name != row.flag) continue;
    std::uint64_t n = 0;
    if (args.integer(n, std::uint64_t{1}, "a positive integer", row.max)) row.set(options, n);
    return true;
  }
  if (name == "--backend") {
    const std::optional<std::string_view> v = args.value();
    if (!v) return true;
    if (*v == "reference") {
      options.reference = true;
      return true;
    }
    auto b = parse_backend(*v);
    if (!b)
      args.fail(b.error().message);
    else
      options.context.backend = b.value();
    return true;
  }
  if (name == "--device") {
    args.integer(options.context.device, 0, "a device index (0, 1, ...)");
    return true;
  }
  if (name == "--asset-root" || name == "--shader-cache") {
    const std::optional<std::string_view> v = args.value();
    if (!v) return true;
    if (v->empty()) {
      args.fail(std::string(name) + " needs a directory");
    } else if (name == "--asset-root") {
      options.asset_root = std::string(*v);
    } else {
      options.shader_cache = std::string(*v);
      options.renderer.shader_cache_dir = options.shader_cache + "/programs";
    }
    return true;
  }
  if (name == "--inline-lighting") {
    parse_choice(args, kInlineLightingChoices, options.renderer.inline_lighting);
    return true;
  }
  if (name == "--cull-hidden") {
    parse_choice(args, kCullHiddenChoices, options.renderer.cull_hidden);
    return true;
  }
  if (name == "--shader-cache-max-mb") {
    int mb = 0;
    if (args.integer(mb, 1, "a positive integer"))
      options.renderer.shader_cache_max_bytes = std::uint64_t(mb) << 20;
    return true;
  }
  return false;
}

void apply_shader_cache_environment(const CommonOptions& options) {
  if (!options.shader_cache.empty()) {
    const std::string mesa = options.shader_cache + "/mesa";
    const std::string size = std::to_string(options.renderer.shader_cache_max_bytes >> 20) + "M";
    // The process environment is Mesa's only configuration; 0: a value already set wins.
    ::setenv("MESA_SHADER_CACHE_DIR", mesa.c_str(), 0);
    ::setenv("MESA_SHADER_CACHE_MAX_SIZE", size.c_str(), 0);
  }
  // With or without --shader-cache: a full disk under Mesa's cache must not cost a SIGBUS.
  make_mesa_disk_cache_safe();
}

nlohmann::ordered_json limits_json(const CommonOptions& options,
                                   const nlohmann::ordered_json& message_limits) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const LimitOption& row : kLimitOptions) {
    out[std::string(row.key)] = row.get(options);
    if (row.key == "max_request_bytes")
      for (const auto& [key, value] : message_limits.items()) out[key] = value;
  }
  return out;
}

nlohmann::ordered_json renderer_json(const CommonOptions& options) {
  using ojson = nlohmann::ordered_json;
  return {
      {"inline_lighting", choice_name(kInlineLightingChoices, options.renderer.inline_lighting)},
      {"cull_hidden", choice_name(kCullHiddenChoices, options.renderer.cull_hidden)},
      {"shader_cache",
       options.shader_cache.empty() ? ojson(nullptr) : ojson(options.shader_cache)}};
}

std::vector<std::string> common_arguments(const CommonOptions& options) {
  std::vector<std::string> args;
  auto add = [&args](std::string_view name, std::string value) {
    args.emplace_back(name);
    args.push_back(std::move(value));
  };
  if (options.reference)
    add("--backend", "reference");
  else if (options.context.backend != Backend::automatic)
    add("--backend", std::string(to_string(options.context.backend)));
  if (options.context.device != 0) add("--device", std::to_string(options.context.device));
  if (!options.asset_root.empty()) add("--asset-root", options.asset_root);
  for (const LimitOption& row : kLimitOptions) add(row.flag, std::to_string(row.get(options)));
  if (!options.shader_cache.empty()) {
    add("--shader-cache", options.shader_cache);
    add("--shader-cache-max-mb", std::to_string(options.renderer.shader_cache_max_bytes >> 20));
  }
  add("--inline-lighting", choice_name(kInlineLightingChoices, options.renderer.inline_lighting));
  add("--cull-hidden", choice_name(kCullHiddenChoices, options.renderer.cull_hidden));
  return args;
}

}  // namespace shadepipe::server
