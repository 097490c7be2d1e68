// shadepipe_accuracy_study: the validation of the accuracy budget (api/REQUEST.md,
// "Accuracy"; BENCHMARKS.md, "Issue 21").
//
// For each random scene (accuracy_scenes.hpp) it renders the accuracy reference once (the
// float64 reference renderer at 4 x 4 supersampling, per-fragment shading, exact surfaces,
// tori at 1024 x 512), then every cell of the trade-off grid restricted to what the model
// can choose (one tessellation for all spheres and tori, 8 to 512 slices with stacks =
// slices / 2; spheres exact or not; msaa 1 or 4; the scene's shading), and the model's
// choice for each budget. Each image is compared with the reference (mean absolute error
// in 8-bit levels over RGB, the budget's measure) and each configuration timed: the fastest
// of --reps warm Renderer::render calls, back to back after a warm-up (the fastest, not
// the median: the study runs on a shared machine, where others only ever add time). Per scene and
// budget, the cheapest grid cell whose error is within the budget is found by exhaustive search and
// compared with the model's choice.
//
// Why a second, head-to-head timing: most cheapest cells take 0.02-0.3 ms, where one pass of
// back-to-back renders per configuration is at the mercy of what the machine did meanwhile,
// and the cheapest of some 28 such timings is biased low (the luckiest of many). So the
// model's choices and every grid cell that meets a budget within --window x the first pass's
// cheapest are timed again together, in --rounds interleaved rounds (each visit a warm-up
// render, which also absorbs the switch of framebuffer between sample counts, then --reps
// timed renders; the fastest over all rounds counts); the cheapest grid cell is then chosen
// again among those from the new times. Both timings go to the CSV and the summary.
//
// Output: --cells FILE (every grid cell: measured and predicted error, time, and the
// prediction by term for bench/fit_accuracy.py; with --model-only, the prediction alone,
// no reference or render), --csv FILE
// (every scene and budget: the model's choice, predicted and measured error, its time, the
// best grid cell and its time), a summary on stdout, progress on stderr.
// bench/plot_accuracy.py draws predicted against measured error from both.
//
// --phase FILE replaces the study: every grid cell measured (not timed) at 4 sub-pixel shifts
// of the camera, for bench/choice_bound.py's bound on what any model could choose
// (BENCHMARKS.md, Issue 21, "Seventh pass").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <shadepipe/accuracy.hpp>
#include <shadepipe/context.hpp>
#include <shadepipe/error.hpp>
#include <shadepipe/image.hpp>
#include <shadepipe/reference.hpp>
#include <shadepipe/renderer.hpp>
#include <shadepipe/scene.hpp>

#include "accuracy_scenes.hpp"

namespace shadepipe::bench {
namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kHelp =
    R"(Usage: shadepipe_accuracy_study [options]

Validates the accuracy model on random scenes: the model's choice for each budget against
the cheapest cell of the trade-off grid that meets it, both measured against the float64
reference (4 x 4 supersampling).

Options:
  --scenes N        how many scenes (default 200)
  --first N         the index of the first scene (default 0)
  --seed N          the scene generator's seed (default 21)
  --size WxH        image size (default 128x128)
  --budgets LIST    comma-separated budgets in levels (default 2,0.5,0.1)
  --reps N          timed renders per configuration (default 5); the fastest is reported
                    (and per visit of the head-to-head timing)
  --rounds N        interleaved rounds of the head-to-head timing (default 10; 0: none)
  --window X        grid cells within X times the first pass's cheapest join it (default 3)
  --cells FILE      write every grid cell as CSV
  --csv FILE        write every scene and budget as CSV
  --threads N       reference renderer threads (default: all cores)
  --model-only      no reference, no renders: --cells gets the predictions alone (for
                    bench/fit_accuracy.py, with the measurements of an earlier run)
  --phase FILE      instead of the study: every grid cell of each scene measured at 4
                    sub-pixel shifts of the camera, each against the reference of its own
                    shift, as CSV (what the error does that no model of projected sizes
                    sees; bench/choice_bound.py reads it)
  -h, --help        this text
)";

struct Options {
  int scenes = 200;
  int first = 0;
  std::uint64_t seed = 21;
  int width = 128, height = 128;
  std::vector<double> budgets{2.0, 0.5, 0.1};
  int reps = 5;
  int rounds = 10;
  double window = 3.0;
  std::string cells_file, csv_file, phase_file;
  int threads = 0;
  bool model_only = false;
};

/// One configuration to render: a grid cell or a model's choice.
struct Config {
  std::string label;  ///< "64", "exact+64", or "model@0.5"
  Scene scene;
  int msaa = 1;
  double measured = 0, predicted = 0, predicted_ms = 0, ms = 0;
  double ms2 = -1;      ///< the head-to-head timing's fastest (< 0: not timed again)
  AccuracyTerms terms;  ///< the prediction by term, summed over the objects
  std::vector<double> times;
};

void set_grid(Scene& s, int slices, bool exact, int msaa) {
  s.msaa = msaa;
  for (Object& o : s.objects) {
    if (auto* sp = std::get_if<SphereMesh>(&o.mesh)) {
      sp->slices = slices;
      sp->stacks = std::max(slices / 2, 2);
      sp->exact = exact;
    } else if (auto* t = std::get_if<TorusMesh>(&o.mesh)) {
      t->slices = slices;
      t->stacks = std::max(slices / 2, 3);
    }
  }
}

/// A configuration as the study names it, per object: "exact", the slices, or "-".
std::string scene_label(const Scene& scene) {
  std::string text;
  for (const Object& o : scene.objects) {
    if (!text.empty()) text += ' ';
    if (const auto* sp = std::get_if<SphereMesh>(&o.mesh))
      text += sp->exact ? "exact" : std::to_string(sp->slices) + "/" + std::to_string(sp->stacks);
    else if (const auto* t = std::get_if<TorusMesh>(&o.mesh))
      text += std::to_string(t->slices) + "/" + std::to_string(t->stacks);
    else
      text += "-";
  }
  return text;
}

std::string plan_label(const AccuracyPlan& plan) {
  std::string text;
  for (const AccuracyObjectChoice& c : plan.objects) {
    if (!text.empty()) text += ' ';
    if (c.exact)
      text += "exact";
    else if (c.primitive == "sphere" || c.primitive == "torus")
      text += std::to_string(c.slices);
    else
      text += "-";
  }
  return text;
}

bool parse_args(int argc, char** argv, Options& o, int& exit_code) {
  exit_code = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "-h" || a == "--help") {
      std::fputs(kHelp, stdout);
      exit_code = 0;
      return false;
    }
    if (a == "--model-only") {
      o.model_only = true;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "shadepipe_accuracy_study: %s needs a value\n", argv[i]);
      return false;
    }
    const std::string v = argv[++i];
    if (a == "--scenes") {
      o.scenes = std::atoi(v.c_str());
    } else if (a == "--first") {
      o.first = std::atoi(v.c_str());
    } else if (a == "--seed") {
      o.seed = std::strtoull(v.c_str(), nullptr, 10);
    } else if (a == "--size") {
      if (std::sscanf(v.c_str(), "%dx%d", &o.width, &o.height) != 2) return false;
    } else if (a == "--budgets") {
      o.budgets.clear();
      std::stringstream in(v);
      std::string part;
      while (std::getline(in, part, ',')) o.budgets.push_back(std::atof(part.c_str()));
    } else if (a == "--reps") {
      o.reps = std::max(1, std::atoi(v.c_str()));
    } else if (a == "--rounds") {
      o.rounds = std::max(0, std::atoi(v.c_str()));
    } else if (a == "--window") {
      o.window = std::max(1.0, std::atof(v.c_str()));
    } else if (a == "--cells") {
      o.cells_file = v;
    } else if (a == "--csv") {
      o.csv_file = v;
    } else if (a == "--phase") {
      o.phase_file = v;
    } else if (a == "--threads") {
      o.threads = std::atoi(v.c_str());
    } else {
      std::fprintf(stderr, "shadepipe_accuracy_study: unknown option %s\n", argv[i - 1]);
      return false;
    }
  }
  return o.scenes > 0 && o.width > 0 && o.height > 0 && !o.budgets.empty();
}

std::string fmt(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// The prediction for a configuration as it stands: total, by term (summed over the
/// objects), and time.
void predict(Config& c) {
  auto p = predict_accuracy(c.scene);
  c.predicted = p ? p.value().predicted_error : -1.0;
  c.predicted_ms = p ? p.value().predicted_ms : -1.0;
  if (!p) return;
  for (const AccuracyObjectChoice& o : p.value().objects) c.terms += o.terms;
}

std::string terms_csv(const AccuracyTerms& t) {
  std::string out;
  for (const AccuracyTermField& f : accuracy_terms())
    out += (out.empty() ? "" : ",") + fmt(t.*f.value);
  return out;
}

/// The grid cells of a scene as the study names them.
std::vector<Config> grid_configs(const Scene& base, const std::vector<int>& msaa_list) {
  bool has_sphere = false, has_torus = false;
  for (const Object& o : base.objects) {
    has_sphere = has_sphere || std::holds_alternative<SphereMesh>(o.mesh);
    has_torus = has_torus || std::holds_alternative<TorusMesh>(o.mesh);
  }
  std::vector<Config> configs;
  for (const int msaa : msaa_list)
    for (const bool exact : {false, true}) {
      if (exact && !has_sphere) continue;
      for (const int slices : {8, 16, 32, 64, 128, 256, 512}) {
        // With exact spheres and no torus, the tessellation changes nothing.
        if (exact && !has_torus && slices != 8) continue;
        Config c;
        c.label = exact ? (has_torus ? "exact+" + std::to_string(slices) : "exact")
                        : std::to_string(slices);
        c.scene = base;
        c.msaa = msaa;
        set_grid(c.scene, slices, exact, msaa);
        configs.push_back(std::move(c));
      }
    }
  return configs;
}

/// --model-only: a scene's grid cells with their predictions and nothing measured.
void write_model_cells(std::ofstream& out, int index, const Scene& base,
                       const std::vector<int>& msaa_list) {
  const char* shading = base.shading == Shading::gouraud ? "gouraud" : "phong";
  for (Config& c : grid_configs(base, msaa_list)) {
    predict(c);
    out << index << ',' << shading << ',' << c.label << ',' << c.msaa << ",," << fmt(c.predicted)
        << ",," << fmt(c.predicted_ms) << ',' << terms_csv(c.terms) << ",\n";
  }
}

/// The accuracy reference of a scene (4 x 4 supersampling), quantised as the images it is
/// compared with; nullopt, said on stderr, where it fails.
std::optional<Image> accuracy_truth(const Scene& scene, int index, int threads) {
  ReferenceOptions ref_options;
  ref_options.supersample = 4;
  ref_options.threads = threads;
  auto truth = render_reference(accuracy_reference(scene), ref_options);
  if (!truth) {
    std::fprintf(stderr, "scene %d: reference: %s\n", index, truth.error().message.c_str());
    return std::nullopt;
  }
  return quantize(truth.value());
}

/// The scene with its camera moved across the view by (dx, dy) pixels at the target's depth
/// (objects nearer or farther move a little more or less): the same scene to any model of
/// projected sizes, a new phase of every edge against the pixel grid.
Scene shifted(const Scene& base, double dx, double dy) {
  Scene s = base;
  const glm::dvec3 forward = glm::normalize(s.camera.target - s.camera.eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, s.camera.up));
  const glm::dvec3 up = glm::cross(right, forward);
  const double view_height = s.camera.projection == Projection::orthographic
                                 ? s.camera.ortho_height
                                 : 2.0 * glm::length(s.camera.target - s.camera.eye) *
                                       std::tan(s.camera.fov_y_deg * std::numbers::pi / 360.0);
  const double per_pixel = view_height / double(s.height);
  const glm::dvec3 move = per_pixel * (dx * right + dy * up);
  s.camera.eye += move;
  s.camera.target += move;
  return s;
}

/// --phase: each scene's grid cells at 4 sub-pixel shifts, measured and predicted.
int run_phase(const Options& options, Renderer& renderer, const std::vector<int>& msaa_list) {
  std::ofstream out(options.phase_file);
  if (!out) {
    std::fprintf(stderr, "shadepipe_accuracy_study: cannot write %s\n", options.phase_file.c_str());
    return 1;
  }
  out << "scene,shading,config,msaa,shift,measured,predicted\n";
  const std::pair<double, double> shifts[] = {{0.0, 0.0}, {0.5, 0.25}, {0.25, 0.5}, {0.75, 0.75}};
  for (int index = options.first; index < options.first + options.scenes; ++index) {
    const Scene original = accuracy_scene(options.seed, index, options.width, options.height);
    const char* shading = original.shading == Shading::gouraud ? "gouraud" : "phong";
    for (std::size_t k = 0; k < std::size(shifts); ++k) {
      const Scene base = shifted(original, shifts[k].first, shifts[k].second);
      const std::optional<Image> truth = accuracy_truth(base, index, options.threads);
      if (!truth) return 1;
      for (Config& c : grid_configs(base, msaa_list)) {
        predict(c);
        auto image = renderer.render(c.scene);
        if (!image) {
          std::fprintf(stderr, "scene %d %s: %s\n", index, c.label.c_str(),
                       image.error().message.c_str());
          return 1;
        }
        out << index << ',' << shading << ',' << c.label << ',' << c.msaa << ',' << k << ','
            << fmt(mean_abs_levels(image.value().image, *truth)) << ',' << fmt(c.predicted) << '\n';
      }
    }
    out.flush();
    std::fprintf(stderr, "scene %d: %zu shifts\n", index, std::size(shifts));
  }
  return 0;
}

int run(const Options& options) {
  const auto started = Clock::now();
  auto context = Context::create({});
  if (!context) {
    std::fprintf(stderr, "no GL context: %s\n", context.error().message.c_str());
    return 1;
  }
  // Uniforms in every render, the path a one-off request of these sizes takes and the one
  // the cost constants were measured on: `auto` compiles repeated values in once they have
  // drawn 2^21 of width x height x lights, which a cell's timed repeats would reach part way.
  RendererOptions renderer_options;
  renderer_options.inline_lighting = InlineLighting::never;
  Renderer renderer(*context.value(), renderer_options);
  const int max_samples = std::min(4, context.value()->max_samples());
  std::vector<int> msaa_list{1};
  if (max_samples >= 4) msaa_list.push_back(4);
  if (!options.phase_file.empty()) return run_phase(options, renderer, msaa_list);

  std::ofstream cells_out, csv_out;
  if (!options.cells_file.empty()) {
    cells_out.open(options.cells_file);
    cells_out << "scene,shading,config,msaa,measured,predicted,min_ms,predicted_ms,";
    for (const AccuracyTermField& f : accuracy_terms()) cells_out << f.name << ',';
    cells_out << "retimed_ms\n";
  }
  if (!options.csv_file.empty()) {
    csv_out.open(options.csv_file);
    csv_out
        << "scene,shading,objects,budget,model_config,model_msaa,predicted,measured,"
           "within,model_ms,model_predicted_ms,best_grid_config,best_grid_msaa,best_grid_measured,"
           "best_grid_ms,time_ratio,model_retimed_ms,retimed_best_grid_config,"
           "retimed_best_grid_msaa,retimed_best_grid_ms,retimed_time_ratio,same_config\n";
  }

  struct Tally {
    int cases = 0, within = 0, feasible = 0, time_ok = 0, feasible_within = 0, time_ok2 = 0;
    std::vector<double> ratios, ratios2;
    std::vector<double> same,
        same2;  ///< the ratios where the model chose the best cell's configuration
  };
  std::map<double, Tally> tallies;

  for (int index = options.first; index < options.first + options.scenes; ++index) {
    const Scene base = accuracy_scene(options.seed, index, options.width, options.height);
    if (options.model_only) {
      if (cells_out) write_model_cells(cells_out, index, base, msaa_list);
      continue;
    }
    const auto ref_start = Clock::now();
    const std::optional<Image> reference = accuracy_truth(base, index, options.threads);
    if (!reference) return 1;
    const Image& truth = *reference;
    const double ref_ms =
        std::chrono::duration<double, std::milli>(Clock::now() - ref_start).count();
    std::vector<Config> configs = grid_configs(base, msaa_list);
    const std::size_t grid_cells = configs.size();
    std::vector<AccuracyPlan> plans;
    for (const double budget : options.budgets) {
      AccuracyRequest request;
      request.budget = budget;
      request.max_samples = max_samples;
      auto plan = plan_accuracy(base, request);
      if (!plan) {
        std::fprintf(stderr, "scene %d: plan: %s\n", index, plan.error().message.c_str());
        return 1;
      }
      Config c;
      c.label = "model@" + fmt(budget);
      c.scene = base;
      apply_accuracy(c.scene, plan.value());
      c.msaa = plan.value().msaa;
      c.predicted = plan.value().predicted_error;
      c.predicted_ms = plan.value().predicted_ms;
      plans.push_back(plan.value());
      configs.push_back(std::move(c));
    }
    for (std::size_t i = 0; i < grid_cells; ++i) predict(configs[i]);

    // Render and time, one msaa at a time (they share the framebuffer), interleaved.
    for (const int msaa : msaa_list) {
      std::vector<Config*> group;
      for (Config& c : configs)
        if (c.msaa == msaa) group.push_back(&c);
      for (Config* c : group) {
        auto out = renderer.render(c->scene);
        if (!out) {
          std::fprintf(stderr, "scene %d %s: %s\n", index, c->label.c_str(),
                       out.error().message.c_str());
          return 1;
        }
        c->measured = mean_abs_levels(out.value().image, truth);
      }
      // Each configuration's renders back to back, after a warm-up of its own: a render
      // after another configuration pays for the switch (caches, state), and the first
      // model configuration would always follow the grid's most expensive one. The fastest
      // counts: other processes on a shared machine only ever add time.
      for (Config* c : group) {
        (void)renderer.render(c->scene);
        for (int rep = 0; rep < options.reps; ++rep) {
          const auto t0 = Clock::now();
          (void)renderer.render(c->scene);
          c->times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        }
        c->ms = *std::min_element(c->times.begin(), c->times.end());
      }
    }

    // The head-to-head timing: the model's choices and the grid cells near each budget's
    // cheapest, interleaved.
    const auto first_best = [&](double budget) {
      const Config* best = nullptr;
      for (std::size_t i = 0; i < grid_cells; ++i)
        if (configs[i].measured <= budget && (!best || configs[i].ms < best->ms))
          best = &configs[i];
      return best;
    };
    if (options.rounds > 0) {
      std::vector<Config*> again;
      for (std::size_t i = 0; i < grid_cells; ++i)
        for (const double budget : options.budgets) {
          const Config* best = first_best(budget);
          if (best && configs[i].measured <= budget && configs[i].ms <= options.window * best->ms) {
            again.push_back(&configs[i]);
            break;
          }
        }
      for (std::size_t b = 0; b < options.budgets.size(); ++b)
        again.push_back(&configs[grid_cells + b]);
      for (int round = 0; round < options.rounds; ++round)
        for (Config* c : again) {
          (void)renderer.render(c->scene);
          for (int rep = 0; rep < options.reps; ++rep) {
            const auto t0 = Clock::now();
            (void)renderer.render(c->scene);
            const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
            c->ms2 = c->ms2 < 0 ? ms : std::min(c->ms2, ms);
          }
        }
    }

    const char* shading = base.shading == Shading::gouraud ? "gouraud" : "phong";
    for (std::size_t i = 0; i < grid_cells; ++i) {
      const Config& c = configs[i];
      if (cells_out)
        cells_out << index << ',' << shading << ',' << c.label << ',' << c.msaa << ','
                  << fmt(c.measured) << ',' << fmt(c.predicted) << ',' << fmt(c.ms) << ','
                  << fmt(c.predicted_ms) << ',' << terms_csv(c.terms) << ','
                  << (c.ms2 < 0 ? "" : fmt(c.ms2)) << '\n';
    }
    std::string line = "scene " + std::to_string(index) + " (" + shading + ", " +
                       std::to_string(base.objects.size()) + " objects, reference " +
                       fmt(ref_ms / 1000.0, 2) + " s):";
    for (std::size_t b = 0; b < options.budgets.size(); ++b) {
      const double budget = options.budgets[b];
      const Config& model = configs[grid_cells + b];
      const Config* best = first_best(budget);
      const Config* best2 = nullptr;
      for (std::size_t i = 0; i < grid_cells; ++i)
        if (configs[i].measured <= budget && configs[i].ms2 >= 0 &&
            (!best2 || configs[i].ms2 < best2->ms2))
          best2 = &configs[i];
      Tally& t = tallies[budget];
      ++t.cases;
      const bool within = model.measured <= budget;
      if (within) ++t.within;
      double ratio = 0;
      if (best) {
        ++t.feasible;
        if (within) ++t.feasible_within;
        ratio = model.ms / best->ms;
        t.ratios.push_back(ratio);
        if (ratio <= 1.25) ++t.time_ok;
      }
      double ratio2 = 0;
      if (best2 && model.ms2 > 0) {
        ratio2 = model.ms2 / best2->ms2;
        t.ratios2.push_back(ratio2);
        if (ratio2 <= 1.25) ++t.time_ok2;
      }
      const bool same = best2 && model.msaa == best2->msaa &&
                        scene_label(model.scene) == scene_label(best2->scene);
      if (same) {
        t.same.push_back(model.ms / best2->ms);
        t.same2.push_back(ratio2);
      }
      if (csv_out)
        csv_out << index << ',' << shading << ',' << base.objects.size() << ',' << fmt(budget)
                << ',' << plan_label(plans[b]) << ',' << model.msaa << ',' << fmt(model.predicted)
                << ',' << fmt(model.measured) << ',' << (within ? 1 : 0) << ',' << fmt(model.ms)
                << ',' << fmt(model.predicted_ms) << ',' << (best ? best->label : "none") << ','
                << (best ? best->msaa : 0) << ',' << (best ? fmt(best->measured) : "") << ','
                << (best ? fmt(best->ms) : "") << ',' << (best ? fmt(ratio, 3) : "") << ','
                << (model.ms2 < 0 ? "" : fmt(model.ms2)) << ',' << (best2 ? best2->label : "none")
                << ',' << (best2 ? best2->msaa : 0) << ',' << (best2 ? fmt(best2->ms2) : "") << ','
                << (best2 ? fmt(ratio2, 3) : "") << ',' << (same ? 1 : 0) << '\n';
      line +=
          " [" + fmt(budget) + ": model " + plan_label(plans[b]) + " msaa " +
          std::to_string(model.msaa) + " pred " + fmt(model.predicted, 3) + " meas " +
          fmt(model.measured, 3) + (within ? "" : " MISS") + ", " + fmt(model.ms, 3) +
          " ms; grid " +
          (best ? best->label + "/" + std::to_string(best->msaa) + " " + fmt(best->ms, 3) + " ms"
                : std::string("none")) +
          (best2 ? "; again " + fmt(model.ms2, 3) + " ms against " + best2->label + "/" +
                       std::to_string(best2->msaa) + " " + fmt(best2->ms2, 3) + " ms"
                 : std::string()) +
          "]";
    }
    std::fprintf(stderr, "%s\n", line.c_str());
    cells_out.flush();
    csv_out.flush();
  }

  std::printf("accuracy study: %d scenes from %d, seed %llu, %dx%d, %d reps; GL %s; %.0f s\n",
              options.scenes, options.first, static_cast<unsigned long long>(options.seed),
              options.width, options.height, options.reps, context.value()->gl_renderer().c_str(),
              std::chrono::duration<double>(Clock::now() - started).count());
  if (options.model_only) return 0;
  const auto spread = [](std::vector<double> r) {
    std::sort(r.begin(), r.end());
    if (r.empty()) return std::string("-");
    return "median " + fmt(r[r.size() / 2], 3) + ", p90 " +
           fmt(r[std::min(r.size() - 1, r.size() * 9 / 10)], 3) + ", max " + fmt(r.back(), 3);
  };
  Tally all;
  for (const auto& [budget, t] : tallies) {
    std::printf(
        "budget %s: within %d/%d (%.1f%%); grid meets it in %d, model within there %d; "
        "time within 1.25x of the best grid cell %d/%d (%.1f%%), ratio %s; timed again "
        "head-to-head %d/%zu (%.1f%%), ratio %s\n",
        fmt(budget).c_str(), t.within, t.cases, 100.0 * t.within / t.cases, t.feasible,
        t.feasible_within, t.time_ok, t.feasible, t.feasible ? 100.0 * t.time_ok / t.feasible : 0.0,
        spread(t.ratios).c_str(), t.time_ok2, t.ratios2.size(),
        t.ratios2.empty() ? 0.0 : 100.0 * t.time_ok2 / double(t.ratios2.size()),
        spread(t.ratios2).c_str());
    all.feasible += t.feasible;
    all.feasible_within += t.feasible_within;
    all.time_ok += t.time_ok;
    all.time_ok2 += t.time_ok2;
    for (auto [to, from] : {std::pair{&all.ratios, &t.ratios},
                            {&all.ratios2, &t.ratios2},
                            {&all.same, &t.same},
                            {&all.same2, &t.same2}})
      to->insert(to->end(), from->begin(), from->end());
  }
  std::printf(
      "all: grid meets it in %d, model within there %d (%.1f%%); time within 1.25x %d (%.1f%%), "
      "ratio %s; timed again %d/%zu (%.1f%%), ratio %s\n",
      all.feasible, all.feasible_within,
      all.feasible ? 100.0 * all.feasible_within / all.feasible : 0.0, all.time_ok,
      all.feasible ? 100.0 * all.time_ok / all.feasible : 0.0, spread(all.ratios).c_str(),
      all.time_ok2, all.ratios2.size(),
      all.ratios2.empty() ? 0.0 : 100.0 * all.time_ok2 / double(all.ratios2.size()),
      spread(all.ratios2).c_str());
  std::printf(
      "noise: in %zu cases the model chose the best grid cell's configuration; its time over "
      "the cell's: first pass %s; timed again %s\n",
      all.same.size(), spread(all.same).c_str(), spread(all.same2).c_str());
  return 0;
}

}  // namespace
}  // namespace shadepipe::bench

int main(int argc, char** argv) {
  shadepipe::bench::Options options;
  int exit_code = 0;
  if (!shadepipe::bench::parse_args(argc, argv, options, exit_code)) {
    if (exit_code != 0)
      std::fputs("shadepipe_accuracy_study: bad arguments (see --help)\n", stderr);
    return exit_code;
  }
  return shadepipe::bench::run(options);
}
