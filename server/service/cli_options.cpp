#include "service/cli_options.hpp"

#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <type_traits>

#include "service/mesa_disk_cache.hpp"

namespace shadepipe::server {

const char* const kCommonOptionsHelp =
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
  --max-width N       largest image width (default 8192)
  --max-height N      largest image height (default 8192)
  --max-msaa N        most MSAA samples (default 16)
  --max-triangles N   most triangles in one scene (default 8000000)
  --max-lights N      most lights in one scene (default 64)
  --max-objects N     most objects in one scene (default 4096)
  --max-shader-bytes N  longest custom shader source, per stage (default 65536)
  --max-asset-bytes N  largest glTF asset, and largest file an asset reads (default
                      268435456)
  --max-request-bytes N  largest request text (default 67108864)
  --max-json-depth N  deepest JSON nesting (default 64)
)";

namespace {

template <class T>
bool parse_number(std::string_view s, T& out) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end;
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

/// Sets `out` to the value spelled `v`, or `error` to "FLAG needs a, b or c, got "v"".
template <class E, std::size_t N>
void parse_choice(std::string_view flag, std::string_view v, const Choice<E> (&choices)[N], E& out,
                  std::string& error) {
  for (const Choice<E>& c : choices)
    if (v == c.name) {
      out = c.value;
      return;
    }
  error = std::string(flag) + " needs ";
  for (std::size_t i = 0; i < N; ++i)
    error += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + choices[i].name;
  error += ", got \"" + std::string(v) + "\"";
}

template <class E, std::size_t N>
std::string choice_name(const Choice<E> (&choices)[N], E value) {
  for (const Choice<E>& c : choices)
    if (c.value == value) return c.name;
  return choices[0].name;
}

}  // namespace

bool parse_common_option(std::span<char*> args, std::size_t& i, CommonOptions& options,
                         std::string& error) {
  const std::string_view name = args[i];
  auto value = [&]() -> std::optional<std::string_view> {
    if (i + 1 >= args.size()) {
      error = std::string(name) + " needs a value";
      return std::nullopt;
    }
    return std::string_view(args[++i]);
  };
  auto positive = [&](auto& target) {
    auto v = value();
    if (!v) return true;
    std::remove_reference_t<decltype(target)> n{};
    if (!parse_number(*v, n) || n < 1)
      error = std::string(name) + " needs a positive integer, got \"" + std::string(*v) + "\"";
    else
      target = n;
    return true;
  };
  if (name == "--backend") {
    auto v = value();
    if (!v) return true;
    if (*v == "reference") {
      options.reference = true;
      return true;
    }
    auto b = parse_backend(*v);
    if (!b)
      error = b.error().message;
    else
      options.context.backend = b.value();
    return true;
  }
  if (name == "--device") {
    auto v = value();
    if (!v) return true;
    int n = 0;
    if (!parse_number(*v, n) || n < 0)
      error = "--device needs a device index (0, 1, ...), got \"" + std::string(*v) + "\"";
    else
      options.context.device = n;
    return true;
  }
  if (name == "--asset-root") {
    auto v = value();
    if (!v) return true;
    if (v->empty())
      error = "--asset-root needs a directory";
    else
      options.asset_root = std::string(*v);
    return true;
  }
  if (name == "--shader-cache") {
    auto v = value();
    if (!v) return true;
    if (v->empty()) {
      error = "--shader-cache needs a directory";
    } else {
      options.shader_cache = std::string(*v);
      options.renderer.shader_cache_dir = options.shader_cache + "/programs";
    }
    return true;
  }
  if (name == "--inline-lighting") {
    if (auto v = value())
      parse_choice(name, *v, kInlineLightingChoices, options.renderer.inline_lighting, error);
    return true;
  }
  if (name == "--cull-hidden") {
    if (auto v = value())
      parse_choice(name, *v, kCullHiddenChoices, options.renderer.cull_hidden, error);
    return true;
  }
  if (name == "--shader-cache-max-mb") {
    int mb = 0;
    positive(mb);
    if (error.empty()) options.renderer.shader_cache_max_bytes = std::uint64_t(mb) << 20;
    return true;
  }
  if (name == "--max-width") return positive(options.limits.max_width);
  if (name == "--max-height") return positive(options.limits.max_height);
  if (name == "--max-msaa") return positive(options.limits.max_msaa);
  if (name == "--max-triangles") return positive(options.limits.max_triangles);
  if (name == "--max-lights") return positive(options.limits.max_lights);
  if (name == "--max-objects") return positive(options.limits.max_objects);
  if (name == "--max-shader-bytes") return positive(options.limits.max_shader_bytes);
  if (name == "--max-asset-bytes") return positive(options.limits.max_asset_bytes);
  if (name == "--max-request-bytes") return positive(options.json.max_bytes);
  if (name == "--max-json-depth") return positive(options.json.max_depth);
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
  auto add = [&args](const char* name, const auto& value) {
    args.emplace_back(name);
    if constexpr (std::is_convertible_v<decltype(value), std::string>)
      args.emplace_back(value);
    else
      args.push_back(std::to_string(value));
  };
  if (options.reference)
    add("--backend", std::string("reference"));
  else if (options.context.backend != Backend::automatic)
    add("--backend", std::string(to_string(options.context.backend)));
  if (options.context.device != 0) add("--device", options.context.device);
  if (!options.asset_root.empty()) add("--asset-root", options.asset_root);
  const RequestLimits& l = options.limits;
  add("--max-width", l.max_width);
  add("--max-height", l.max_height);
  add("--max-msaa", l.max_msaa);
  add("--max-triangles", l.max_triangles);
  add("--max-lights", l.max_lights);
  add("--max-objects", l.max_objects);
  add("--max-shader-bytes", l.max_shader_bytes);
  add("--max-asset-bytes", l.max_asset_bytes);
  add("--max-request-bytes", options.json.max_bytes);
  add("--max-json-depth", options.json.max_depth);
  if (!options.shader_cache.empty())
    args.insert(args.end(), {"--shader-cache", options.shader_cache, "--shader-cache-max-mb",
                             std::to_string(options.renderer.shader_cache_max_bytes >> 20)});
  add("--inline-lighting", choice_name(kInlineLightingChoices, options.renderer.inline_lighting));
  add("--cull-hidden", choice_name(kCullHiddenChoices, options.renderer.cull_hidden));
  return args;
}

}  // namespace shadepipe::server
