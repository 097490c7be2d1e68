// `shadepipe render`: one request from a file or stdin, or a glTF model file, to a PNG file
// or stdout.
//
// A model file is rendered through the request parser, as the request
// {"lights": [], "objects": [{"name": STEM, "mesh": {"gltf": {"file": PATH}}}]} with the
// model's directory (or --asset-root) as the asset root, so that it is loaded, limited and
// mapped exactly as a request's asset is; then the camera is fitted (from a raised
// three-quarter view) and, when the asset brings no light, the command's headlight is
// added. Messages name the model file, not the request nobody wrote.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include <shadepipe/json/json_text.hpp>

#include "commands/commands.hpp"
#include "protocol/request.hpp"
#include "protocol/shader_errors.hpp"
#include "service/argument_cursor.hpp"
#include "service/cli_options.hpp"
#include "service/exit_codes.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {

namespace {

constexpr const char* kRenderHelp =
    R"(Usage: shadepipe render [REQUEST.json|-] [-o OUT.png|-] [options]
       shadepipe render MODEL.glb|MODEL.gltf [-o OUT.png|-] [options]

Renders one request (a JSON object, api/REQUEST.md) to a PNG. With no REQUEST the
built-in default scene is drawn (a red sphere lit by one point light); `-` reads the
request from stdin. The PNG goes to OUT.png (default: shadepipe.png), or to stdout with
`-o -`. A summary line (size, backend, timings) goes to stderr unless --quiet.
The request's "output" chooses the format ("png", "exr" with "precision" and "depth",
"tiff"; api/REQUEST.md); when it names none, an OUT ending in .exr, .tif or .tiff asks for
that format (EXR: half, unclamped linear RGBA; TIFF: 16-bit). EXR and TIFF need a build
with OpenImageIO.

A file ending in .glb or .gltf is a glTF 2.0 model, rendered as it is, 512 x 512:
its scene's objects, materials and textures; its KHR_lights_punctual lights or, when it
has none, a white headlight (the default light's colours, parallel, arriving from
view-space direction (0, 1, 2), above the camera); seen from 30 degrees right of and 30
degrees above its front (+z, up +y) by a perspective camera fitted to the model
("camera": {"fit": true}). The model's own cameras are not used. Its external files
(buffers, images) resolve beneath the model's directory, or beneath --asset-root DIR when
given (MODEL must then lie beneath DIR). What the model has that is not drawn
(animations, skins, other textures...) is printed as warnings. For another view, size or
light, write a request naming the model (api/REQUEST.md, "glTF").

Options:
  -o, --output FILE   where to write the image (`-` for stdout; default shadepipe.png)
  -q, --quiet         print nothing on success
  --accuracy L        an accuracy budget of L levels (mean absolute error against the
                      float64 reference, api/REQUEST.md "Accuracy"): sets the request's
                      "accuracy", so the tessellation, msaa and exact fields it leaves out
                      are chosen to meet it; --stats prints the choice
  --stats             also print the per-phase timings and cache counts to stderr
  -h, --help          this text
)";

Result<std::string> read_all(const std::string& path) {
  std::ostringstream text;
  if (path == "-") {
    text << std::cin.rdbuf();
    return text.str();
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "cannot read request file " + path);
  text << in.rdbuf();
  return text.str();
}

bool is_model(std::string_view path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".glb" || ext == ".gltf";
}

/// The model file's request (see the top of this file), or the error to report. `prefixes`
/// gets the texts the parser puts before messages about the asset, which name the request
/// nobody wrote: the caller removes them.
Result<Request> model_request(const std::string& path, const CommonOptions& common,
                              std::vector<std::string>& prefixes) {
  namespace fs = std::filesystem;
  std::string root = common.asset_root, relative;
  if (root.empty()) {
    const fs::path p(path);
    root = p.has_parent_path() ? p.parent_path().string() : ".";
    relative = p.filename().string();
  } else {
    std::error_code ec;
    const fs::path base = fs::absolute(root, ec).lexically_normal();
    const fs::path file = fs::absolute(path, ec).lexically_normal();
    relative = file.lexically_relative(base).generic_string();
    if (ec || relative.empty() || relative == "." || relative.starts_with(".."))
      return make_error(ErrorCode::asset_denied,
                        "the model " + path + " is not beneath --asset-root " + root);
  }
  std::string name = fs::path(path).stem().string();
  if (name.empty()) name = "model";
  const nlohmann::json j = {
      {"lights", nlohmann::json::array()},
      {"objects", {{{"name", name}, {"mesh", {{"gltf", {{"file", relative}}}}}}}}};
  prefixes = {"the glTF asset of /objects/0/mesh/gltf/file: ",
              "object " + nlohmann::json(name).dump() + " (/objects/0): "};
  auto request = parse_request(j, common.limits, {}, ParseContext{root});
  if (!request) return request.error();
  // Seen from 30 degrees to the right and 30 degrees above the front (+z), so that a model's
  // ground plane and top show; the distance comes from the fit.
  const double az = std::numbers::pi / 6, el = std::numbers::pi / 6;
  request->scene.camera.eye =
      glm::dvec3(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
  request->scene.camera.fit = true;
  if (request->scene.lights.empty()) {
    Light headlight;
    // From above the camera: every face the camera sees is lit, the top most.
    headlight.position = glm::dvec4(0.0, 1.0, 2.0, 0.0);
    headlight.space = LightSpace::view;
    request->scene.lights.push_back(headlight);
  }
  return request;
}

/// `text` without the first of `prefixes` it starts with.
std::string without_prefix(const std::string& text, const std::vector<std::string>& prefixes) {
  for (const std::string& p : prefixes)
    if (text.starts_with(p)) return text.substr(p.size());
  return text;
}

int fail(const Error& e, const std::string& source) {
  std::fprintf(stderr, "shadepipe render: %s: %s%s%s\n", std::string(to_string(e.code)).c_str(),
               e.message.c_str(), e.path.empty() ? "" : " (at ",
               e.path.empty() ? "" : (e.path + " in " + source + ")").c_str());
  print_shader_failure(stderr, e);
  return exit_code_for(e.code);
}

/// The format an output file's name asks for: exr for .exr, tiff for .tif and .tiff, else png.
ImageFormat format_for_file(std::string_view path) {
  const auto ends = [&](std::string_view suffix) {
    return path.size() >= suffix.size() && path.substr(path.size() - suffix.size()) == suffix;
  };
  if (ends(".exr")) return ImageFormat::exr;
  if (ends(".tif") || ends(".tiff")) return ImageFormat::tiff;
  return ImageFormat::png;
}

}  // namespace

int run_render(std::span<char*> arguments) {
  CommonOptions common;
  std::string request_path, output = "shadepipe.png";
  bool quiet = false, stats = false;
  std::optional<double> accuracy;
  ArgumentCursor args(arguments);
  while (!args.done()) {
    const std::string_view a = args.next();
    if (a == "-h" || a == "--help") {
      std::printf("%s\n%s", kRenderHelp, common_options_help().c_str());
      return kExitOk;
    } else if (a == "-o" || a == "--output") {
      if (const auto v = args.value("a file name")) output = *v;
    } else if (a == "-q" || a == "--quiet") {
      quiet = true;
    } else if (a == "--stats") {
      stats = true;
    } else if (a == "--accuracy") {
      if (const auto v = args.value("a number of levels > 0")) {
        char* end = nullptr;
        const std::string text(*v);
        const double budget = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(budget) ||
            !(budget > 0)) {
          std::fprintf(stderr,
                       "shadepipe render: --accuracy needs a number of levels > 0, got \"%s\"\n",
                       text.c_str());
          return kExitUsage;
        }
        accuracy = budget;
      }
    } else if (parse_common_option(args, common)) {
    } else if ((a.empty() || a[0] != '-' || a == "-") && request_path.empty()) {
      request_path = a;
    } else {
      std::fprintf(stderr, "shadepipe render: unknown option \"%s\"; see shadepipe render --help\n",
                   std::string(a).c_str());
      return kExitUsage;
    }
    if (args.failed()) {
      std::fprintf(stderr, "shadepipe render: %s\n", args.error().c_str());
      return kExitUsage;
    }
  }

  const auto t0 = std::chrono::steady_clock::now();
  std::string source = request_path.empty() ? "the default scene" : request_path;
  const bool model = is_model(request_path);
  std::vector<std::string> prefixes;
  Result<Request> request = make_error(ErrorCode::internal, "no request was read");
  bool format_given = false;  // the request's "output" names its format
  if (model) {
    request = model_request(request_path, common, prefixes);
    if (!request) {
      Error e = request.error();
      e.message = request_path + ": " + without_prefix(e.message, prefixes);
      e.path.clear();
      return fail(e, source);
    }
  } else {
    std::string text = "{}";
    if (!request_path.empty()) {
      auto read = read_all(request_path);
      if (!read) return fail(read.error(), source);
      text = std::move(read.value());
    }
    auto json = parse_json_text(text, common.json);
    if (!json) return fail(json.error(), source);
    if (accuracy && json.value().is_object()) json.value()["accuracy"] = *accuracy;
    request = parse_request(json.value(), common.limits, {}, ParseContext{common.asset_root});
    if (!request) return fail(request.error(), source);
    const auto out = json->find("output");
    format_given = out != json->end() && out->is_object() && out->contains("format");
  }
  if (accuracy && model)
    request->warnings.push_back(
        "--accuracy: a model file has no built-in primitives for it to tessellate; ignored");
  if (request->op != Op::render)
    return fail(make_error(ErrorCode::invalid_request,
                           "`shadepipe render` only renders; use `shadepipe info` for op info and "
                           "`shadepipe compare REQUEST` for op compare",
                           "/op"),
                source);

  if (!format_given) request->output.format = format_for_file(output);
  if (common.reference) request->backend = "reference";
  const bool needs_gl = request->backend != "reference";
  apply_shader_cache_environment(common);
  auto service = RenderService::create(common.context, needs_gl, common.renderer);
  if (!service) return fail(service.error(), source);
  auto result = service.value()->render(request.value());
  if (!result) return fail(result.error(), source);

  if (output == "-") {
    std::fwrite(result->png.data(), 1, result->png.size(), stdout);
    std::fflush(stdout);
  } else {
    std::ofstream out(output, std::ios::binary);
    out.write(reinterpret_cast<const char*>(result->png.data()),
              static_cast<std::streamsize>(result->png.size()));
    if (!out) return fail(make_error(ErrorCode::io_error, "cannot write " + output), source);
  }
  const double total =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!quiet) {
    for (const std::string& w : result->warnings)
      std::fprintf(stderr, "warning: %s\n", without_prefix(w, prefixes).c_str());
    std::fprintf(stderr, "shadepipe: wrote %s (%dx%d, %zu bytes) with backend %s (%s) in %.0f ms\n",
                 output == "-" ? "the image to stdout" : output.c_str(), result->width,
                 result->height, result->png.size(), result->backend.c_str(),
                 needs_gl ? service.value()->context()->gl_renderer().c_str() : "float64 CPU",
                 total);
  }
  if (stats) {
    const RenderStats& s = result->stats;
    std::fprintf(stderr,
                 "stats: scene %.2f ms, compile %.2f ms, upload %.2f ms, draw %.2f ms, readback "
                 "%.2f ms, encode %.2f ms; shaders %d hit / %d miss, shader cache %d hit / %d "
                 "miss, meshes %d hit / %d miss, %llu triangles (%llu hidden, not drawn), %d draws "
                 "with inlined lighting\n",
                 s.scene_ms, s.compile_ms, s.upload_ms, s.draw_ms, s.readback_ms, result->encode_ms,
                 s.shader_hits, s.shader_misses, s.shader_cache_hits, s.shader_cache_misses,
                 s.mesh_hits, s.mesh_misses, static_cast<unsigned long long>(s.triangles),
                 static_cast<unsigned long long>(s.hidden_triangles), s.inlined_draws);
    if (const auto& plan = result->accuracy) {
      std::fprintf(stderr, "accuracy: budget %g levels, predicted %.3g (%s), msaa %d%s\n",
                   plan->budget, plan->predicted_error, plan->met ? "met" : "not met", plan->msaa,
                   plan->msaa_chosen ? " (chosen)" : " (given)");
      for (const AccuracyObjectChoice& c : plan->objects) {
        std::fprintf(stderr, "accuracy: object %zu \"%s\" (%s): ", c.object, c.name.c_str(),
                     c.primitive.c_str());
        if (c.exact)
          std::fprintf(stderr, "exact");
        else if (c.primitive == "sphere" || c.primitive == "torus")
          std::fprintf(stderr, "%d x %d", c.slices, c.stacks);
        else
          std::fprintf(stderr, "as given");
        std::fprintf(stderr, ", predicted %.3g levels\n", c.predicted_error);
      }
    }
  }
  return kExitOk;
}

}  // namespace shadepipe::server
