// The prairielearn format: the results.json a PrairieLearn external grader writes to
// /grade/results (examples/grading/README.md#prairielearn). One test per scene with
// points and max_points (PrairieLearn shows per-test points only when every test has
// both), the scene's feedback as its message, and the student's render, the reference
// and the heatmap inline as data URLs.
//
// PrairieLearn rejects a results file of 1 MB or more, so the images are shrunk (box
// filter to a largest side of kImageSide, an 8-bit palette PNG: small_png.hpp); with many
// scenes that may still not be enough, so the images of the last tests are dropped, one
// test at a time, until the file fits, and the top-level message says how many were. An
// ungraded submission (a file missing) is "gradable": false with the reason: PrairieLearn
// then records no score and the student may submit again.
#include <algorithm>

#include "grading/grade_formats.hpp"
#include "grading/scene_feedback.hpp"
#include "grading/small_png.hpp"

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

/// Largest side of an inline image: 256 x 256 scenes become 160 x 160, about 40 KB of
/// base64 for a scene's three images.
constexpr int kImageSide = 160;
/// The size the file must stay below (PrairieLearn's limit, 1 MB, counted in bytes).
constexpr std::size_t kMaxFileBytes = 1'000'000;

std::string serialise(const ojson& doc) {
  return results_text(doc);
}

/// The images of scene `k` as {"label", "url"} entries.
ojson test_images(const SceneImages& images) {
  ojson out = ojson::array();
  for (const auto& [png, label] :
       {std::pair{&images.candidate, "your render"}, std::pair{&images.reference, "reference"},
        std::pair{&images.heatmap, "difference heatmap"}}) {
    if (png->empty()) continue;
    auto small = small_png(*png, kImageSide);
    out.push_back({{"label", label}, {"url", png_data_url(small ? small.value() : *png)}});
  }
  return out;
}

ojson not_gradable(const std::string& message) {
  return {{"gradable", false}, {"score", 0.0}, {"message", message}, {"output", message}};
}

}  // namespace

Status write_prairielearn(const GradeResults& results, const StudentResult& st,
                          const fs::path& file) {
  const Assignment& a = *results.assignment;
  if (!st.gradable())
    return write_bytes(file, serialise(not_gradable(ungraded_message(results, st))));

  const double max = a.max_score();
  const std::string message =
      a.title + ": " + score_text(st.score()) + "/" + score_text(max) + " points";
  std::string output = message + "\n";
  ojson tests = ojson::array();
  for (std::size_t k = 0; k < a.scenes.size(); ++k) {
    const GradedScene& scene = a.scenes[k];
    const SceneOutcome& o = st.scenes[k];
    const GradedProgram& p = a.programs.at(scene.program);
    const std::string feedback = scene_feedback_text(results, st, k);
    output += "\n" + feedback;
    ojson t = {{"name", scene.name},
               {"description", "the " + scene.program + " program (" + p.vertex_file + ", " +
                                   p.fragment_file + ") against the reference"},
               {"points", o.earned},
               {"max_points", scene.points},
               {"message", feedback},
               {"output", o.error.is_object() ? o.error.value("log", "") : std::string()}};
    ojson images = test_images(o.images);
    if (!images.empty()) t["images"] = std::move(images);
    tests.push_back(std::move(t));
  }
  ojson doc = {{"gradable", true},
               {"score", max > 0 ? std::clamp(st.score() / max, 0.0, 1.0) : 0.0},
               {"message", message},
               {"output", output},
               {"tests", std::move(tests)}};
  std::string text = serialise(doc);
  // Over the limit: drop the images of the last tests that have any, one test at a time.
  std::size_t dropped = 0;
  for (std::size_t k = a.scenes.size(); k-- > 0 && text.size() >= kMaxFileBytes;) {
    ojson& t = doc["tests"][k];
    if (!t.contains("images")) continue;
    t.erase("images");
    ++dropped;
    doc["message"] = message + " (the images of the last " + std::to_string(dropped) + " of " +
                     std::to_string(a.scenes.size()) +
                     " scenes are left out: PrairieLearn takes results files under 1 MB)";
    text = serialise(doc);
  }
  if (text.size() >= kMaxFileBytes)
    text = serialise(not_gradable("The feedback on " + st.submission.name +
                                  " is over PrairieLearn's 1 MB even without images (" +
                                  std::to_string(text.size()) + " bytes); ask the course staff."));
  return write_bytes(file, text);
}

Status write_prairielearn_failure(const std::string& message, const fs::path& file) {
  return write_bytes(file, serialise(not_gradable(message)));
}

}  // namespace shadepipe::server
