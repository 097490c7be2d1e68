#include "cli_options.hpp"

#include <charconv>
#include <cstdint>

namespace shadepipe::server {

const char* const kCommonOptionsHelp =
    R"(Context:
  --backend NAME      auto (default), egl-device, egl-surfaceless or osmesa; auto tries
                      them in that order and reports which one served. `reference`
                      renders with the float64 CPU reference renderer instead (no GL)
  --device N          EGL device index for egl-device (default 0; see `shadepipe info`)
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

}  // namespace shadepipe::server
