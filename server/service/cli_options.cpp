#include "service/cli_options.hpp"

#include <cstdint>
#include <cstdlib>
#include <limits>
#include <optional>
#include <type_traits>

#include "service/mesa_disk_cache.hpp"

namespace shadepipe::server {

namespace {

/// The help lines of one option: "  FLAG ARG" in a 20-column field (or longer, then two
/// blanks), its text from column 22, wrapped at column 90 with continuation lines indented
/// to column 22, as laid_out_help lays out the rows whose lines are written by hand.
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

constexpr std::string_view kContext = "Context:";
constexpr std::string_view kAssets = "Assets:";
constexpr std::string_view kLimits =
    "Limits (a request past one gets a limit_exceeded error naming the field):";

using ojson = nlohmann::ordered_json;
using Argument = std::optional<std::string>;

/// The row of the limit `Group::*Member` of CommonOptions (e.g. limits.max_width): a
/// positive integer no larger than its member's type holds.
template <auto Group, auto Member>
constexpr CommonOption limit(std::string_view flag, std::string_view key, std::string_view help) {
  using T = std::remove_cvref_t<decltype(std::declval<CommonOptions&>().*Group.*Member)>;
  static_assert(std::is_integral_v<T> && sizeof(T) <= sizeof(std::uint64_t));
  return {
      flag,
      "N",
      kLimits,
      InfoSection::limits,
      key,
      help,
      true,
      [](ArgumentCursor& args, CommonOptions& o) {
        constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<T>::max());
        std::uint64_t n = 0;
        if (args.integer(n, std::uint64_t{1}, "a positive integer", kMax))
          o.*Group.*Member = static_cast<T>(n);
      },
      [](const CommonOptions& o) { return ojson(static_cast<std::uint64_t>(o.*Group.*Member)); },
      [](const CommonOptions& o) -> Argument { return std::to_string(o.*Group.*Member); }};
}

/// Reads a directory argument ("--asset-root DIR"); an empty one is refused.
std::optional<std::string> directory(ArgumentCursor& args) {
  const std::optional<std::string_view> v = args.value();
  if (!v) return std::nullopt;
  if (v->empty()) {
    args.fail(std::string(args.flag()) + " needs a directory");
    return std::nullopt;
  }
  return std::string(*v);
}

constexpr auto kRequest = &CommonOptions::limits;
constexpr auto kJson = &CommonOptions::json;

constexpr CommonOption kCommonOptions[] = {
    {"--backend", "NAME", kContext, InfoSection::none, "",
     "auto (default), egl-device, egl-surfaceless or osmesa; auto tries\n"
     "them in that order and reports which one served. `reference`\n"
     "renders with the float64 CPU reference renderer instead (no GL)",
     false,
     [](ArgumentCursor& args, CommonOptions& o) {
       const std::optional<std::string_view> v = args.value();
       if (!v) return;
       if (*v == "reference") {
         o.reference = true;
         return;
       }
       auto b = parse_backend(*v);
       if (!b)
         args.fail(b.error().message);
       else
         o.context.backend = b.value();
     },
     [](const CommonOptions& o) {
       return ojson(o.reference ? "reference" : std::string(to_string(o.context.backend)));
     },
     [](const CommonOptions& o) -> Argument {
       if (o.reference) return "reference";
       if (o.context.backend == Backend::automatic) return std::nullopt;
       return std::string(to_string(o.context.backend));
     }},
    {"--device", "N", kContext, InfoSection::none, "",
     "EGL device index for egl-device (default 0; see `shadepipe info`)", false,
     [](ArgumentCursor& args, CommonOptions& o) {
       args.integer(o.context.device, 0, "a device index (0, 1, ...)");
     },
     [](const CommonOptions& o) { return ojson(o.context.device); },
     [](const CommonOptions& o) -> Argument {
       if (o.context.device == 0) return std::nullopt;
       return std::to_string(o.context.device);
     }},
    {"--inline-lighting", "WHEN", kContext, InfoSection::renderer, "inline_lighting",
     "compile the material and lights of built-in shaders in as\n"
     "constants: auto (default: per-fragment draws, up to 8 materials,\n"
     "once width x height x lights drawn with the same values reaches\n"
     "2^21 per material, summed over requests), always, or never.\n"
     "Compiled in, a phong draw costs a third to two thirds; each new\n"
     "set of values costs a compile. Both paths draw the same image",
     false,
     [](ArgumentCursor& args, CommonOptions& o) {
       parse_choice(args, kInlineLightingChoices, o.renderer.inline_lighting);
     },
     [](const CommonOptions& o) {
       return ojson(choice_name(kInlineLightingChoices, o.renderer.inline_lighting));
     },
     [](const CommonOptions& o) -> Argument {
       return choice_name(kInlineLightingChoices, o.renderer.inline_lighting);
     }},
    {"--cull-hidden", "WHEN", kContext, InfoSection::renderer, "cull_hidden",
     "leave out the triangles of closed primitives (tessellated spheres,\n"
     "cubes, tori) that are surely hidden behind their own near side:\n"
     "auto (default) or never. The image is the same; a sphere draws in\n"
     "about half the time",
     false,
     [](ArgumentCursor& args, CommonOptions& o) {
       parse_choice(args, kCullHiddenChoices, o.renderer.cull_hidden);
     },
     [](const CommonOptions& o) {
       return ojson(choice_name(kCullHiddenChoices, o.renderer.cull_hidden));
     },
     [](const CommonOptions& o) -> Argument {
       return choice_name(kCullHiddenChoices, o.renderer.cull_hidden);
     }},
    {"--shader-cache", "DIR", kContext, InfoSection::renderer, "shader_cache",
     "keep linked shader programs in DIR/programs (GL program binaries)\n"
     "and Mesa's own shader cache in DIR/mesa, so that the next process\n"
     "skips GLSL compilation; processes may share DIR. Created if\n"
     "missing; a DIR that cannot be written costs a warning, not a render.\n"
     "The driver loads what it finds there: keep DIR private",
     false,
     [](ArgumentCursor& args, CommonOptions& o) {
       if (auto dir = directory(args)) {
         o.shader_cache = std::move(*dir);
         o.renderer.shader_cache_dir = o.shader_cache + "/programs";
       }
     },
     [](const CommonOptions& o) {
       return o.shader_cache.empty() ? ojson(nullptr) : ojson(o.shader_cache);
     },
     [](const CommonOptions& o) -> Argument {
       if (o.shader_cache.empty()) return std::nullopt;
       return o.shader_cache;
     }},
    {"--shader-cache-max-mb", "N", kContext, InfoSection::none, "",
     "bound of each of the two caches", true,
     [](ArgumentCursor& args, CommonOptions& o) {
       int mb = 0;
       if (args.integer(mb, 1, "a positive integer"))
         o.renderer.shader_cache_max_bytes = std::uint64_t(mb) << 20;
     },
     [](const CommonOptions& o) { return ojson(o.renderer.shader_cache_max_bytes >> 20); },
     [](const CommonOptions& o) -> Argument {
       if (o.shader_cache.empty()) return std::nullopt;
       return std::to_string(o.renderer.shader_cache_max_bytes >> 20);
     }},
    {"--asset-root", "DIR", kAssets, InfoSection::none, "",
     "file references ({\"gltf\": {\"file\": PATH}}, the external URIs of\n"
     "glTF assets, a texture's {\"file\": PATH}) resolve beneath DIR only\n"
     "(no `..`, absolute paths or symlinks leading out); without it they\n"
     "get asset_denied",
     false,
     [](ArgumentCursor& args, CommonOptions& o) {
       if (auto dir = directory(args)) o.asset_root = std::move(*dir);
     },
     [](const CommonOptions& o) {
       return o.asset_root.empty() ? ojson(nullptr) : ojson(o.asset_root);
     },
     [](const CommonOptions& o) -> Argument {
       if (o.asset_root.empty()) return std::nullopt;
       return o.asset_root;
     }},
    limit<kRequest, &RequestLimits::max_width>("--max-width", "max_width", "largest image width"),
    limit<kRequest, &RequestLimits::max_height>("--max-height", "max_height",
                                                "largest image height"),
    limit<kRequest, &RequestLimits::max_msaa>("--max-msaa", "max_msaa", "most MSAA samples"),
    limit<kRequest, &RequestLimits::max_triangles>(
        "--max-triangles", "max_triangles",
        "most triangles in one scene; a line or point of an inline mesh counts as one"),
    limit<kRequest, &RequestLimits::max_lights>("--max-lights", "max_lights",
                                                "most lights in one scene"),
    limit<kRequest, &RequestLimits::max_objects>("--max-objects", "max_objects",
                                                 "most objects in one scene"),
    limit<kRequest, &RequestLimits::max_shader_bytes>("--max-shader-bytes", "max_shader_bytes",
                                                      "longest custom shader source, per stage"),
    limit<kRequest, &RequestLimits::max_asset_bytes>(
        "--max-asset-bytes", "max_asset_bytes",
        "largest glTF asset, file an asset reads or texture PNG, and most bytes the "
        "request's textures decode to together, 4 a pixel"),
    limit<kJson, &JsonLimits::max_bytes>("--max-request-bytes", "max_request_bytes",
                                         "largest request text"),
    limit<kJson, &JsonLimits::max_depth>("--max-json-depth", "max_json_depth",
                                         "deepest JSON nesting"),
};

/// A value as the help shows it: numbers and strings without quotes.
std::string shown(const ojson& v) {
  return v.is_string() ? v.get<std::string>() : v.dump();
}

/// The help lines of a row whose text is laid out by hand: the usage in a 20-column field
/// (or longer, then two blanks), each line of the text from column 22.
std::string laid_out_help(std::string_view usage, std::string_view text) {
  constexpr std::size_t kIndent = 22;
  std::string out = "  " + std::string(usage);
  out.append(out.size() < kIndent - 2 ? kIndent - out.size() : 2, ' ');
  for (std::size_t start = 0;;) {
    const std::size_t end = text.find('\n', start);
    out += text.substr(start, end - start);
    out += '\n';
    if (end == std::string_view::npos) return out;
    out.append(kIndent, ' ');
    start = end + 1;
  }
}

}  // namespace

std::span<const CommonOption> common_options() {
  return kCommonOptions;
}

std::string common_options_help() {
  std::string help;
  std::string_view heading;
  const CommonOptions defaults;
  for (const CommonOption& row : kCommonOptions) {
    if (row.heading != heading) {
      heading = row.heading;
      help += std::string(heading) + "\n";
    }
    const std::string usage = std::string(row.flag) + " " + std::string(row.arg);
    help += row.show_default ? option_help(usage, std::string(row.help) + " (default " +
                                                      shown(row.value(defaults)) + ")")
                             : laid_out_help(usage, row.help);
  }
  return help;
}

bool parse_common_option(ArgumentCursor& args, CommonOptions& options) {
  for (const CommonOption& row : kCommonOptions) {
    if (args.flag() != row.flag) continue;
    row.parse(args, options);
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

namespace {

/// The fields of the rows `info` reports in `section`, in the table's order.
nlohmann::ordered_json info_fields(const CommonOptions& options, InfoSection section,
                                   const nlohmann::ordered_json& after_request_bytes) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const CommonOption& row : kCommonOptions) {
    if (row.info != section) continue;
    out[std::string(row.key)] = row.value(options);
    if (row.key == "max_request_bytes")
      for (const auto& [key, value] : after_request_bytes.items()) out[key] = value;
  }
  return out;
}

}  // namespace

nlohmann::ordered_json limits_json(const CommonOptions& options,
                                   const nlohmann::ordered_json& message_limits) {
  return info_fields(options, InfoSection::limits, message_limits);
}

nlohmann::ordered_json renderer_json(const CommonOptions& options) {
  return info_fields(options, InfoSection::renderer, nlohmann::ordered_json::object());
}

std::vector<std::string> common_arguments(const CommonOptions& options) {
  std::vector<std::string> args;
  for (const CommonOption& row : kCommonOptions) {
    if (std::optional<std::string> value = row.argument(options)) {
      args.emplace_back(row.flag);
      args.push_back(std::move(*value));
    }
  }
  return args;
}
}  // namespace shadepipe::server
