// shadepipe: the command-line entry point. Dispatches to the subcommands; each lives in its
// own file and talks to the render library only through its public headers.
#include <cstdio>
#include <cstring>
#include <span>
#include <string_view>

#include "commands/commands.hpp"
#include "service/exit_codes.hpp"
#include "service/version.hpp"

namespace {

constexpr const char* kUsage =
    R"(shadepipe - a headless OpenGL rendering service (Gouraud / Phong shading)

Usage:
  shadepipe render [REQUEST.json|-] [-o OUT.png|-] [options]   render one request (PNG, EXR, TIFF)
  shadepipe render MODEL.glb|MODEL.gltf [-o OUT.png|-] [options]
                                                               a glTF model, framed and lit
  shadepipe info [options]                                     backend, GL renderer, limits
  shadepipe serve [--listen unix:PATH|tcp:HOST:PORT]... [options]
                                                               the service (api/PROTOCOL.md)
  shadepipe compare A B | REQUEST.json [options]               compare images, idiff-style
  shadepipe grade ASSIGNMENT.json SUBMISSIONS_DIR [options]    grade shader submissions
  shadepipe client unix:PATH|tcp:HOST:PORT [options]           stdin requests to a running
                                                               service, replies to stdout,
                                                               resent when it dies
  shadepipe --help | --version
  shadepipe COMMAND --help                                     options of one command

A request is a JSON object (api/REQUEST.md); with no request file, `render` draws the
built-in default scene (a lit red sphere). Rendering needs no X server or DISPLAY.

Exit codes:
  0  success
  1  the request was invalid or past a limit (the message names the field)
  2  bad command line
  3  no OpenGL context could be created (no backend available)
  4  the render failed (GL error, shader compile error)
  5  a file could not be read or written
)";

}  // namespace

int main(int argc, char** argv) {
  std::span<char*> args(argv + 1, static_cast<std::size_t>(argc > 0 ? argc - 1 : 0));
  if (args.empty()) {
    std::fputs(kUsage, stderr);
    return shadepipe::server::kExitUsage;
  }
  const std::string_view cmd = args[0];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::fputs(kUsage, stdout);
    return shadepipe::server::kExitOk;
  }
  if (cmd == "--version") {
    std::printf("shadepipe %s\n", shadepipe::server::version());
    return shadepipe::server::kExitOk;
  }
  const auto rest = args.subspan(1);
  if (cmd == "render") return shadepipe::server::run_render(rest);
  if (cmd == "info") return shadepipe::server::run_info(rest);
  if (cmd == "serve") return shadepipe::server::run_serve(rest);
  if (cmd == "compare") return shadepipe::server::run_compare(rest);
  if (cmd == "grade") return shadepipe::server::run_grade(rest);
  if (cmd == "client") return shadepipe::server::run_client(rest);
  std::fprintf(stderr, "shadepipe: unknown command \"%s\"; see shadepipe --help\n", argv[1]);
  return shadepipe::server::kExitUsage;
}
