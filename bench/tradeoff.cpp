// shadepipe_tradeoff: the speed/accuracy trade-off of the GL renderer, measured.
//
// For each scene it renders every cell of shading {flat, gouraud, phong} x tessellation (UV
// sphere and torus slices, stacks = slices / 2) x msaa, times the warm Renderer::render call
// (median of several repetitions after warm-ups; PNG encoding is not part of it), and compares
// the image with the float64 reference renderer's "truth": the same scene under per-fragment
// shading at 4 x 4 supersampling. For spheres the reference ray-casts the exact surface, so
// the error includes the tessellation error; a torus has no analytic form in the reference, so
// its truth is rasterised from a mesh finer than any cell (--truth-tess). The truth is computed
// once per scene. Cells whose msaa exceeds the context's GL_MAX_SAMPLES are left out (and
// said so), since the renderer refuses them with limit_exceeded.
//
// Output: a Markdown table on stdout (and --markdown FILE), a CSV (--csv FILE) that
// bench/plot_tradeoff.py turns into the error-versus-time plot, progress on stderr. Per scene,
// the cells no other cell beats in both time and error form the Pareto front, marked in both.
// This is a benchmark, not a test: nothing here asserts a timing.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <shadepipe/context.hpp>
#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>
#include <shadepipe/json/json_text.hpp>
#include <shadepipe/reference.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include "protocol/request.hpp"

namespace shadepipe::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kHelp =
    R"(Usage: shadepipe_tradeoff [options]

Measures render time against error for shading x tessellation x msaa, against the float64
reference renderer at 4 x 4 supersampling. Without --scene, runs the fixed scene set
(default sphere 512x512; sphere with point light and spotlight 256x256; torus 256x256).

Options:
  --scene FILE         study a request JSON (api/REQUEST.md) instead of the fixed set; the
                       tessellation of its sphere and torus objects is varied
  --csv FILE           write every cell as CSV
  --markdown FILE      write the Markdown report (it is printed on stdout as well)
  --reps N             timed renders per cell (default 11); the median is reported
  --warmup N           untimed renders per cell before those (default 2)
  --shading LIST       comma-separated subset of flat,gouraud,phong (default all)
  --tess LIST          slices to try (default 8,16,32,64,128,256,512), each >= 6;
                       stacks = slices / 2
  --msaa LIST          sample counts to try (default 1,4,16); those above the context's
                       maximum are left out with a note
  --supersample N      reference supersampling, N x N per pixel (default 4)
  --truth-tess N       slices of the torus meshes in the truth (default 1024)
  --threads N          reference renderer threads (default: all cores)
  --backend NAME       auto, egl-device, egl-surfaceless, osmesa (default auto)
  -h, --help           this text
)";

struct Options {
  std::string scene_file;
  std::string csv_file;
  std::string markdown_file;
  int reps = 11;
  int warmup = 2;
  std::vector<Shading> shadings{Shading::flat, Shading::gouraud, Shading::phong};
  std::vector<int> tess{8, 16, 32, 64, 128, 256, 512};
  std::vector<int> msaa{1, 4, 16};
  int supersample = 4;
  int truth_tess = 1024;
  int threads = 0;
  Backend backend = Backend::automatic;
};

/// One scene of the study: the scene every cell starts from, and what it is for the report.
struct Study {
  std::string name;
  std::string description;
  Scene scene;
};

struct Metrics {
  int max_diff = 0;       ///< largest |gl - truth| over RGB, in 8-bit levels
  double mean_abs = 0;    ///< mean |gl - truth| over RGB, in levels
  double psnr_db = 0;     ///< over RGB; infinity when identical
  double pct_over_2 = 0;  ///< % of pixels with some channel more than 2 levels off
};

struct Cell {
  std::string scene;
  Shading shading = Shading::phong;
  int slices = 0;  ///< 0: the scene's own meshes (nothing to tessellate)
  int stacks = 0;
  int msaa = 1;
  bool exact = false;  ///< spheres ray-cast in the fragment shader (mesh.exact)
  std::uint64_t triangles = 0;
  double median_ms = 0;
  double min_ms = 0;
  Metrics error;
  bool pareto_mean = false;  ///< on the time / mean-abs-error Pareto front of its scene
  bool pareto_pct = false;   ///< on the time / %-pixels-over-2 Pareto front of its scene
};

struct SceneReport {
  std::string name;
  std::string description;
  int width = 0, height = 0;
  double reference_ms = 0;
  std::vector<Cell> cells;
};

std::string_view shading_name(Shading s) {
  switch (s) {
    case Shading::flat:
      return "flat";
    case Shading::gouraud:
      return "gouraud";
    case Shading::phong:
      return "phong";
  }
  return "?";
}

std::string fixed(double v, int digits) {
  if (std::isinf(v)) return "inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string tess_label(const Cell& c) {
  if (c.exact) return "exact sphere";
  return c.slices == 0 ? std::string("as given")
                       : std::to_string(c.slices) + "x" + std::to_string(c.stacks);
}

bool parse_int(std::string_view text, int& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  const std::string s(text);
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || v < 0 || v > 1'000'000) return false;
  out = static_cast<int>(v);
  return true;
}

std::vector<std::string> split(std::string_view text) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    parts.emplace_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return parts;
}

bool parse_int_list(std::string_view text, std::vector<int>& out, int min_value) {
  out.clear();
  for (const auto& part : split(text)) {
    int v = 0;
    if (!parse_int(part, v) || v < min_value) return false;
    out.push_back(v);
  }
  return !out.empty();
}

bool parse_shading_list(std::string_view text, std::vector<Shading>& out) {
  out.clear();
  for (const auto& part : split(text)) {
    if (part == "flat") {
      out.push_back(Shading::flat);
    } else if (part == "gouraud") {
      out.push_back(Shading::gouraud);
    } else if (part == "phong") {
      out.push_back(Shading::phong);
    } else {
      return false;
    }
  }
  return !out.empty();
}

/// Parses argv; nullopt after printing why (or the help, with *exit_code 0).
std::optional<Options> parse_options(int argc, char** argv, int* exit_code) {
  Options o;
  *exit_code = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kHelp, stdout);
      *exit_code = 0;
      return std::nullopt;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "shadepipe_tradeoff: %s needs a value (see --help)\n", argv[i]);
      return std::nullopt;
    }
    const std::string_view v = argv[++i];
    bool good = true;
    if (a == "--scene") {
      o.scene_file = v;
    } else if (a == "--csv") {
      o.csv_file = v;
    } else if (a == "--markdown") {
      o.markdown_file = v;
    } else if (a == "--reps") {
      good = parse_int(v, o.reps) && o.reps >= 1;
    } else if (a == "--warmup") {
      good = parse_int(v, o.warmup);
    } else if (a == "--shading") {
      good = parse_shading_list(v, o.shadings);
    } else if (a == "--tess") {
      good = parse_int_list(v, o.tess, 6);
    } else if (a == "--msaa") {
      good = parse_int_list(v, o.msaa, 1);
    } else if (a == "--supersample") {
      good = parse_int(v, o.supersample) && o.supersample >= 1 && o.supersample <= 16;
    } else if (a == "--truth-tess") {
      good = parse_int(v, o.truth_tess) && o.truth_tess >= 3;
    } else if (a == "--threads") {
      good = parse_int(v, o.threads);
    } else if (a == "--backend") {
      auto b = parse_backend(v);
      good = b.ok();
      if (good) o.backend = b.value();
    } else {
      std::fprintf(stderr, "shadepipe_tradeoff: unknown option %s (see --help)\n", argv[i - 1]);
      return std::nullopt;
    }
    if (!good) {
      std::fprintf(stderr, "shadepipe_tradeoff: bad value '%s' for %s (see --help)\n", argv[i],
                   argv[i - 1]);
      return std::nullopt;
    }
  }
  return o;
}

// --- the scenes -----------------------------------------------------------------------------

std::vector<Study> fixed_studies() {
  std::vector<Study> studies;

  studies.push_back({"default",
                     "the default scene: 512x512 red sphere, one point light at (2, 2, 2)",
                     default_scene()});

  {
    Scene s = default_scene();
    s.width = s.height = 256;
    s.lights[0].diffuse = {0.5, 0.5, 0.5};
    s.lights[0].specular = {0.6, 0.6, 0.6};
    Light spot;
    spot.position = {-1.5, 1.0, 2.5, 1.0};
    spot.ambient = {0.0, 0.0, 0.0};
    spot.diffuse = {0.9, 0.9, 0.6};
    spot.specular = {1.0, 1.0, 1.0};
    spot.spot = Spot{glm::dvec3(1.5, -1.0, -2.5), 12.0, 8.0};
    s.lights.push_back(spot);
    Material m;
    m.diffuse = {0.3, 0.45, 0.8, 1.0};
    m.shininess = 64.0;
    s.materials["blue"] = m;
    s.objects[0].material = "blue";
    studies.push_back({"spot",
                       "256x256 blue sphere, a point light plus a spotlight (cutoff 12 deg, "
                       "exponent 8) whose cone edge falls on the sphere",
                       s});
  }

  {
    Scene s = default_scene();
    s.width = s.height = 256;
    s.camera.eye = {0.0, 0.0, 4.0};
    Object& torus = s.objects[0];
    torus.name = "torus";
    torus.mesh = TorusMesh{1.0, 0.35, 48, 24};
    torus.model = compose_transform({0, 0, 0}, {1, 0, 0}, -60.0, {1, 1, 1});
    studies.push_back({"torus",
                       "256x256 red torus (radii 1 and 0.35) tilted 60 deg about x, one point "
                       "light",
                       s});
  }
  return studies;
}

Result<std::string> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "cannot read " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Result<Study> load_study(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  auto json = parse_json_text(text.value());
  if (!json) return json.error();
  auto request = server::parse_request(json.value());
  if (!request) return request.error();
  std::string name = path;
  if (const auto slash = name.find_last_of('/'); slash != std::string::npos)
    name = name.substr(slash + 1);
  if (name.size() > 5 && name.ends_with(".json")) name.resize(name.size() - 5);
  Scene& scene = request.value().scene;
  return Study{name,
               path + ": " + std::to_string(scene.width) + "x" + std::to_string(scene.height) +
                   ", " + std::to_string(scene.objects.size()) + " object(s), " +
                   std::to_string(scene.lights.size()) + " light(s)",
               std::move(scene)};
}

bool has_tessellated(const Scene& scene) {
  return std::any_of(scene.objects.begin(), scene.objects.end(), [](const Object& o) {
    return std::holds_alternative<SphereMesh>(o.mesh) || std::holds_alternative<TorusMesh>(o.mesh);
  });
}

/// Sets every sphere and torus to `slices` x slices / 2 (at least the primitive's minimum).
void set_tessellation(Scene& scene, int slices) {
  for (Object& o : scene.objects) {
    if (auto* s = std::get_if<SphereMesh>(&o.mesh)) {
      s->slices = slices;
      s->stacks = std::max(slices / 2, 2);
    } else if (auto* t = std::get_if<TorusMesh>(&o.mesh)) {
      t->slices = slices;
      t->stacks = std::max(slices / 2, 3);
    }
  }
}

void set_shading(Scene& scene, Shading shading) {
  scene.shading = shading;
  for (Object& o : scene.objects) o.shading.reset();
}

// --- measuring ------------------------------------------------------------------------------

Metrics compare(const Image& actual, const Image& truth) {
  Metrics m;
  const std::size_t pixels = std::size_t(truth.width) * std::size_t(truth.height);
  std::uint64_t sum_abs = 0, sum_sq = 0, over = 0;
  for (std::size_t p = 0; p < pixels; ++p) {
    int worst = 0;
    for (std::size_t c = 0; c < 3; ++c) {
      const int d = std::abs(int(actual.rgba[p * 4 + c]) - int(truth.rgba[p * 4 + c]));
      worst = std::max(worst, d);
      sum_abs += std::uint64_t(d);
      sum_sq += std::uint64_t(d * d);
    }
    m.max_diff = std::max(m.max_diff, worst);
    if (worst > 2) ++over;
  }
  const double n = double(pixels) * 3.0;
  m.mean_abs = double(sum_abs) / n;
  const double mse = double(sum_sq) / n;
  m.psnr_db =
      mse == 0.0 ? std::numeric_limits<double>::infinity() : 10.0 * std::log10(255.0 * 255.0 / mse);
  m.pct_over_2 = 100.0 * double(over) / double(pixels);
  return m;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// Marks, per scene, the cells that no other cell beats in both time and error.
template <class ErrorOf, class Mark>
void mark_pareto(std::vector<Cell>& cells, ErrorOf error_of, Mark mark) {
  for (Cell& a : cells) {
    const bool dominated = std::any_of(cells.begin(), cells.end(), [&](const Cell& b) {
      const double ea = error_of(a), eb = error_of(b);
      return b.median_ms <= a.median_ms && eb <= ea && (b.median_ms < a.median_ms || eb < ea);
    });
    mark(a, !dominated);
  }
}

// --- reporting ------------------------------------------------------------------------------

std::string csv_text(const std::vector<SceneReport>& reports) {
  std::ostringstream out;
  out << "scene,width,height,shading,slices,stacks,msaa,triangles,median_ms,min_ms,max_diff,"
         "mean_abs,psnr_db,pct_over_2,pareto_mean_abs,pareto_pct_over_2\n";
  for (const auto& r : reports)
    for (const auto& c : r.cells)
      out << r.name << ',' << r.width << ',' << r.height << ','
          << (c.exact ? std::string_view("phong-exact") : shading_name(c.shading)) << ','
          << c.slices << ',' << c.stacks << ',' << c.msaa << ',' << c.triangles << ','
          << fixed(c.median_ms, 3) << ',' << fixed(c.min_ms, 3) << ',' << c.error.max_diff << ','
          << fixed(c.error.mean_abs, 4) << ',' << fixed(c.error.psnr_db, 2) << ','
          << fixed(c.error.pct_over_2, 3) << ',' << (c.pareto_mean ? 1 : 0) << ','
          << (c.pareto_pct ? 1 : 0) << '\n';
  return out.str();
}

std::string markdown_text(const std::vector<SceneReport>& reports, const std::string& header) {
  std::ostringstream out;
  out << header;
  for (const auto& r : reports) {
    out << "\n### " << r.name << "\n\n"
        << r.description << ". Truth: float64 reference, " << fixed(r.reference_ms / 1000.0, 1)
        << " s.\n\n"
        << "| shading | tessellation | triangles | msaa | median ms | max | mean abs | PSNR dB "
           "| % > 2 | Pareto |\n"
        << "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
    for (const auto& c : r.cells) {
      std::string front;
      if (c.pareto_mean) front += "mean";
      if (c.pareto_pct) front += front.empty() ? "%>2" : ", %>2";
      out << "| " << shading_name(c.shading) << " | " << tess_label(c) << " | " << c.triangles
          << " | " << c.msaa << " | " << fixed(c.median_ms, 2) << " | " << c.error.max_diff << " | "
          << fixed(c.error.mean_abs, 3) << " | " << fixed(c.error.psnr_db, 1) << " | "
          << fixed(c.error.pct_over_2, 2) << " | " << (front.empty() ? "" : "**" + front + "**")
          << " |\n";
    }
  }
  return out.str();
}

bool write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) {
    std::fprintf(stderr, "shadepipe_tradeoff: cannot write %s\n", path.c_str());
    return false;
  }
  return true;
}

void print_error(const char* what, const Error& e) {
  std::fprintf(stderr, "shadepipe_tradeoff: %s: %s: %s%s%s\n", what,
               std::string(to_string(e.code)).c_str(), e.message.c_str(),
               e.path.empty() ? "" : " at ", e.path.c_str());
}

/// Cells measured so far, for the progress lines.
struct Progress {
  std::size_t done = 0;
  std::size_t total = 0;
};

/// The truth a scene's cells are compared with: per-fragment shading, exact spheres, the
/// finest torus, supersampled; quantised to 8 bits. Sets `ms` to the time it took.
Result<Image> reference_truth(const Study& study, const Options& options, double& ms) {
  Scene truth_scene = study.scene;
  set_shading(truth_scene, Shading::phong);
  for (Object& o : truth_scene.objects)
    if (auto* t = std::get_if<TorusMesh>(&o.mesh)) {
      t->slices = options.truth_tess;
      t->stacks = std::max(options.truth_tess / 2, 3);
    }
  std::fprintf(stderr, "%s: computing the float64 reference (supersample %d)...\n",
               study.name.c_str(), options.supersample);
  const auto start = Clock::now();
  ReferenceOptions ref_options;
  ref_options.supersample = options.supersample;
  ref_options.threads = options.threads;
  auto truth = render_reference(truth_scene, ref_options);
  if (!truth) return truth.error();
  ms = ms_since(start);
  std::fprintf(stderr, "%s: reference took %.1f s\n", study.name.c_str(), ms / 1000.0);
  return quantize(truth.value());
}

/// Renders, times and compares every cell of one scene, in report order (shading,
/// tessellation, msaa). Fails (after saying why) when the renderer does.
///
/// Cells of one msaa share the renderer's framebuffer, so they are timed together: each is
/// rendered `warmup` times first (the first render gives the image), then every cell once per
/// round for `reps` rounds. Interleaving spreads a burst of load from other processes over
/// all the cells of a group instead of skewing one of them.
Result<std::vector<Cell>> measure_cells(Renderer& renderer, const Study& study, const Image& truth,
                                        const std::vector<int>& msaa_list, const Options& options,
                                        Progress& progress) {
  const std::vector<int> tess_list =
      has_tessellated(study.scene) ? options.tess : std::vector<int>{0};
  struct Pending {
    std::size_t order = 0;  ///< the cell's place in the report
    Cell cell;
    Scene scene;
    std::vector<double> times;
    bool has_image = false;
  };
  std::vector<std::pair<std::size_t, Cell>> finished;
  for (std::size_t mi = 0; mi < msaa_list.size(); ++mi) {
    std::vector<Pending> group;
    for (std::size_t si = 0; si < options.shadings.size(); ++si)
      for (std::size_t ti = 0; ti < tess_list.size(); ++ti) {
        Pending p;
        p.order = (si * tess_list.size() + ti) * msaa_list.size() + mi;
        p.scene = study.scene;
        set_shading(p.scene, options.shadings[si]);
        if (tess_list[ti] > 0) set_tessellation(p.scene, tess_list[ti]);
        p.scene.msaa = msaa_list[mi];
        p.cell.scene = study.name;
        p.cell.shading = options.shadings[si];
        p.cell.slices = tess_list[ti];
        p.cell.stacks = tess_list[ti] > 0 ? std::max(tess_list[ti] / 2, 2) : 0;
        p.cell.msaa = msaa_list[mi];
        group.push_back(std::move(p));
      }
    // One more point on the curve: the exact-sphere mode, where the scene has spheres.
    bool has_sphere = false;
    for (const Object& o : study.scene.objects)
      has_sphere = has_sphere || std::holds_alternative<SphereMesh>(o.mesh);
    if (has_sphere) {
      Pending p;
      p.order = options.shadings.size() * tess_list.size() * msaa_list.size() + mi;
      p.scene = study.scene;
      set_shading(p.scene, Shading::phong);
      for (Object& o : p.scene.objects)
        if (auto* sphere = std::get_if<SphereMesh>(&o.mesh)) sphere->exact = true;
      p.scene.msaa = msaa_list[mi];
      p.cell.scene = study.name;
      p.cell.shading = Shading::phong;
      p.cell.exact = true;
      p.cell.msaa = msaa_list[mi];
      group.push_back(std::move(p));
    }

    std::optional<Error> failure;
    auto render_once = [&](Pending& p, bool timed) {
      const auto t0 = Clock::now();
      auto out = renderer.render(p.scene);
      const double ms = ms_since(t0);
      if (!out) {
        failure = out.error();
        return false;
      }
      if (timed) p.times.push_back(ms);
      if (!p.has_image) {
        p.has_image = true;
        p.cell.triangles = out.value().stats.triangles;
        p.cell.error = compare(out.value().image, truth);
      }
      return true;
    };
    auto failed = [&] {
      print_error((study.name + ": render").c_str(), *failure);
      return *failure;
    };
    for (Pending& p : group)
      for (int w = 0; w < options.warmup; ++w)
        if (!render_once(p, false)) return failed();
    for (int round = 0; round < options.reps; ++round) {
      const auto round_start = Clock::now();
      for (Pending& p : group)
        if (!render_once(p, true)) return failed();
      std::fprintf(stderr, "%s msaa %d: round %d/%d over %zu cells, %.0f ms\n", study.name.c_str(),
                   msaa_list[mi], round + 1, options.reps, group.size(), ms_since(round_start));
    }
    for (Pending& p : group) {
      Cell& cell = p.cell;
      cell.median_ms = median(p.times);
      cell.min_ms = *std::min_element(p.times.begin(), p.times.end());
      ++progress.done;
      std::fprintf(stderr,
                   "[%zu/%zu] %s %s %s msaa %d: %.2f ms, max %d, mean %.3f, PSNR %s dB, "
                   "%.2f%% > 2\n",
                   progress.done, progress.total, study.name.c_str(),
                   std::string(shading_name(cell.shading)).c_str(), tess_label(cell).c_str(),
                   cell.msaa, cell.median_ms, cell.error.max_diff, cell.error.mean_abs,
                   fixed(cell.error.psnr_db, 1).c_str(), cell.error.pct_over_2);
      finished.emplace_back(p.order, cell);
    }
  }
  std::sort(finished.begin(), finished.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Cell> cells;
  for (auto& f : finished) cells.push_back(std::move(f.second));
  return cells;
}

int run(const Options& options) {
  const auto started = Clock::now();

  std::vector<Study> studies;
  if (options.scene_file.empty()) {
    studies = fixed_studies();
  } else {
    auto study = load_study(options.scene_file);
    if (!study) {
      print_error(options.scene_file.c_str(), study.error());
      return 2;
    }
    studies.push_back(std::move(study.value()));
  }

  ContextOptions context_options;
  context_options.backend = options.backend;
  auto context = Context::create(context_options);
  if (!context) {
    print_error("no GL context", context.error());
    return 1;
  }
  // Uniforms throughout: the path a one-off request of these sizes takes. `auto` compiles
  // repeated values in once they have drawn 2^21 of width x height x lights, which the
  // repeats of one configuration would reach part way through its timings.
  RendererOptions renderer_options;
  renderer_options.inline_lighting = InlineLighting::never;
  Renderer renderer(*context.value(), renderer_options);
  const int max_samples = context.value()->max_samples();

  std::vector<int> msaa_list;
  std::vector<int> left_out;
  for (int m : options.msaa) (m <= max_samples ? msaa_list : left_out).push_back(m);
  std::string note;
  if (!left_out.empty()) {
    note = "Left out: msaa";
    for (int m : left_out) note += " " + std::to_string(m);
    note += " (n/a: the context's GL_MAX_SAMPLES is " + std::to_string(max_samples) +
            ", so the renderer refuses them with limit_exceeded).\n";
    std::fprintf(stderr, "%s", note.c_str());
  }
  if (msaa_list.empty()) {
    std::fprintf(stderr, "shadepipe_tradeoff: no msaa value within the context's %d samples\n",
                 max_samples);
    return 2;
  }

  Progress progress;
  for (const auto& s : studies)
    progress.total += options.shadings.size() * msaa_list.size() *
                      (has_tessellated(s.scene) ? options.tess.size() : 1);

  std::vector<SceneReport> reports;
  for (const Study& study : studies) {
    SceneReport report{study.name, study.description, study.scene.width, study.scene.height, 0, {}};

    auto truth = reference_truth(study, options, report.reference_ms);
    if (!truth) {
      print_error((study.name + ": reference").c_str(), truth.error());
      return 2;
    }
    auto cells = measure_cells(renderer, study, truth.value(), msaa_list, options, progress);
    if (!cells) return 1;
    report.cells = std::move(cells.value());
    mark_pareto(
        report.cells, [](const Cell& c) { return c.error.mean_abs; },
        [](Cell& c, bool on) { c.pareto_mean = on; });
    mark_pareto(
        report.cells, [](const Cell& c) { return c.error.pct_over_2; },
        [](Cell& c, bool on) { c.pareto_pct = on; });
    reports.push_back(std::move(report));
  }

  const double total_s = ms_since(started) / 1000.0;
  std::ostringstream header;
  header << "GL: " << context.value()->gl_renderer() << " (" << context.value()->gl_version()
         << ", backend " << to_string(context.value()->backend()) << ", GL_MAX_SAMPLES "
         << max_samples << "). Times: median of " << options.reps << " warm Renderer::render calls"
         << " after " << options.warmup
         << " warm-ups, in interleaved rounds per msaa (render + readback, no PNG). Error: "
         << "8-bit RGB against the float64 reference at " << options.supersample << "x"
         << options.supersample << " supersampling, per-fragment shading (exact spheres; tori at "
         << options.truth_tess << "x" << std::max(options.truth_tess / 2, 3)
         << "). Pareto: no other cell of the scene is both faster and more accurate (mean = by "
            "mean abs error, %>2 = by % of pixels more than 2 levels off). Whole run: "
         << fixed(total_s, 1) << " s.\n";
  if (!note.empty()) header << "\n" << note;
  const std::string markdown = markdown_text(reports, header.str());
  std::fputs(markdown.c_str(), stdout);
  bool wrote = true;
  if (!options.markdown_file.empty()) wrote = write_text(options.markdown_file, markdown) && wrote;
  if (!options.csv_file.empty()) wrote = write_text(options.csv_file, csv_text(reports)) && wrote;
  std::fprintf(stderr, "done: %zu cells in %.1f s\n", progress.done, total_s);
  return wrote ? 0 : 1;
}

}  // namespace
}  // namespace shadepipe::bench

int main(int argc, char** argv) {
  int exit_code = 0;
  const auto options = shadepipe::bench::parse_options(argc, argv, &exit_code);
  if (!options) return exit_code;
  return shadepipe::bench::run(*options);
}
