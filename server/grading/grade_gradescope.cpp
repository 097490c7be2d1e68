// The gradescope format: the results.json Gradescope's autograder harness reads from
// /autograder/results (examples/grading/README.md#gradescope). One test per scene in the
// assignment's order, its score the points the scene earned; the top-level score is their
// sum, so Gradescope shows the same total as shadepipe.
//
// A test's output is HTML: Gradescope sanitises it, and whether an inline data-URL image
// survives that is not documented. So the text that matters (verdict, metrics, the compile
// error on the student's lines, the hint) is plain text in a <pre>, readable whatever
// the sanitiser keeps, and the three images follow it as data-URL <img> elements that
// are a bonus where they show. The top-level output is plain text with the same feedback
// for every scene. execution_time (whole seconds of rendering) is the one field that
// varies from run to run.
#include <cmath>

#include "grading/grade_formats.hpp"
#include "grading/grade_markup.hpp"
#include "grading/scene_feedback.hpp"
#include "grading/small_png.hpp"

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

/// Largest side of the images shown in a test's output (the example's scenes are 256 x
/// 256: kept at full size, palette-reduced).
constexpr int kImageSide = 256;

/// An <img> of `png` (shrunk and palette-reduced; as given when it does not decode).
std::string image_tag(const std::string& png, const char* label) {
  auto small = small_png(png, kImageSide);
  return std::string("<img alt=\"") + label + "\" title=\"" + label + "\" src=\"" +
         png_data_url(small ? small.value() : png) + "\">";
}

/// The HTML output of the test of scene `k`.
std::string test_output(const GradeResults& results, const StudentResult& st, std::size_t k) {
  std::string html = "<pre>" + markup_text(scene_feedback_text(results, st, k)) + "</pre>";
  const SceneImages& images = st.scenes[k].images;
  std::string tags;
  for (const auto& [png, label] :
       {std::pair{&images.candidate, "your render"}, std::pair{&images.reference, "reference"},
        std::pair{&images.heatmap, "difference heatmap"}})
    if (!png->empty()) tags += (tags.empty() ? "" : " ") + image_tag(*png, label);
  if (!tags.empty())
    html +=
        "<p>Your render, the reference and the difference heatmap (the reference in dim grey "
        "where the images agree, purple to yellow where they do not):</p><p>" +
        tags + "</p>";
  return html;
}

ojson results_file(double score, long long seconds, const std::string& output, ojson tests) {
  return {{"score", score},           {"execution_time", seconds}, {"output", output},
          {"output_format", "text"},  {"visibility", "visible"},   {"stdout_visibility", "hidden"},
          {"tests", std::move(tests)}};
}

}  // namespace

Status write_gradescope(const GradeResults& results, const StudentResult& st,
                        const fs::path& file) {
  const Assignment& a = *results.assignment;
  double seconds = 0.0;
  for (const SceneOutcome& o : st.scenes) seconds += o.seconds;
  const long long execution_time = std::llround(seconds);
  if (!st.gradable()) {
    const ojson doc =
        results_file(0.0, execution_time, ungraded_message(results, st), ojson::array());
    return write_bytes(file, results_text(doc));
  }
  std::string output =
      a.title + ": " + score_text(st.score()) + "/" + score_text(a.max_score()) + " points\n";
  ojson tests = ojson::array();
  ojson verdicts = ojson::object();
  for (std::size_t k = 0; k < a.scenes.size(); ++k) {
    const GradedScene& scene = a.scenes[k];
    const SceneOutcome& o = st.scenes[k];
    output += "\n" + scene_feedback_text(results, st, k);
    const bool passed = o.verdict == "pass" || o.verdict == "warn";
    tests.push_back({{"score", o.earned},
                     {"max_score", scene.points},
                     {"status", passed ? "passed" : "failed"},
                     {"name", scene.name},
                     {"number", std::to_string(k + 1)},
                     {"output", test_output(results, st, k)},
                     {"output_format", "html"},
                     {"tags", ojson::array({scene.program})},
                     {"visibility", "visible"}});
    verdicts[scene.name] = o.verdict;
  }
  ojson doc = results_file(st.score(), execution_time, output, std::move(tests));
  doc["extra_data"] = {
      {"assignment", a.title}, {"student", st.submission.name}, {"verdicts", verdicts}};
  return write_bytes(file, results_text(doc));
}

Status write_gradescope_failure(const std::string& message, const fs::path& file) {
  return write_bytes(file, results_text(results_file(0.0, 0, message, ojson::array())));
}

}  // namespace shadepipe::server
