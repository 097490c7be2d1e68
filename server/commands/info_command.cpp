// `shadepipe info`: which backend serves, the GL renderer and version, EGL devices, limits,
// the workers' sandbox on this kernel.
#include <shadepipe/context.hpp>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "commands/commands.hpp"
#include "service/argument_cursor.hpp"
#include "service/cli_options.hpp"
#include "service/exit_codes.hpp"
#include "service/mesa_disk_cache.hpp"
#include "service/sandbox.hpp"
#include "service/version.hpp"

namespace shadepipe::server {

namespace {
constexpr const char* kInfoHelp = R"(Usage: shadepipe info [options]

Creates a context as `render` would and prints, as JSON: the shadepipe version, the
backend that served, the GL vendor, renderer and version, the EGL devices found, the
limits in force, and the sandbox `serve`'s workers get on this kernel ("sandbox": the
seccomp filter, and the Landlock ABI whose file rights apply, 0 without Landlock; SECURITY.md).
Exits 3 when no backend can create a context.

Options:
  -h, --help          this text
)";
}  // namespace

int run_info(std::span<char*> arguments) {
  CommonOptions common;
  ArgumentCursor args(arguments);
  while (!args.done()) {
    const std::string_view a = args.next();
    if (a == "-h" || a == "--help") {
      std::printf("%s\n%s", kInfoHelp, common_options_help().c_str());
      return kExitOk;
    }
    if (!parse_common_option(args, common) || args.failed()) {
      std::fprintf(stderr, "shadepipe info: %s\n",
                   args.failed() ? args.error().c_str()
                                 : ("unknown option \"" + std::string(a) + "\"").c_str());
      return kExitUsage;
    }
  }
  make_mesa_disk_cache_safe();  // before anything GL (mesa_disk_cache.hpp)
  nlohmann::json out;
  out["version"] = version();
  out["osmesa_compiled"] = osmesa_compiled();
  nlohmann::json devices = nlohmann::json::array();
  if (auto list = list_devices()) {
    for (const DeviceInfo& d : list.value())
      devices.push_back({{"index", d.index}, {"software", d.software}, {"drm", d.drm_path}});
  }
  out["egl_devices"] = devices;
  auto context = Context::create(common.context);
  if (!context) {
    out["error"] = context.error().message;
    std::printf("%s\n", out.dump(2).c_str());
    return kExitBackend;
  }
  Context& c = *context.value();
  out["backend"] = std::string(to_string(c.backend()));
  out["gl_vendor"] = c.gl_vendor();
  out["gl_renderer"] = c.gl_renderer();
  out["gl_version"] = c.gl_version();
  out["glsl_version"] = c.glsl_version();
  out["max_samples"] = c.max_samples();
  out["max_image_size"] = c.max_image_size();
  out["limits"] = limits_json(common);
  out["renderer"] = renderer_json(common);
  out["sandbox"] = sandbox_support_json();
  std::printf("%s\n", out.dump(2).c_str());
  return kExitOk;
}

}  // namespace shadepipe::server
