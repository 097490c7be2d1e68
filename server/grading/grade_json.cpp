// The json format: shadepipe's own result.json per student and summary.json
// (examples/grading/README.md#results).
#include <cmath>

#include "grading/grade_formats.hpp"

namespace shadepipe::server {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

Status write_json_results(const GradeResults& results, const fs::path& out_dir, bool images) {
  const Assignment& a = *results.assignment;
  ojson summary_students = ojson::array();
  for (const StudentResult& st : results.students) {
    const std::string& name = st.submission.name;
    ojson scenes = ojson::array();
    ojson verdicts = ojson::object();
    for (std::size_t k = 0; k < a.scenes.size(); ++k) {
      const GradedScene& scene = a.scenes[k];
      const SceneOutcome& o = st.scenes[k];
      ojson j = {{"name", scene.name},     {"program", scene.program},
                 {"points", scene.points}, {"earned", o.earned},
                 {"verdict", o.verdict},   {"seconds", std::round(o.seconds * 1000) / 1000}};
      if (!o.metrics.is_null()) j["metrics"] = o.metrics;
      if (!o.error.is_null()) j["error"] = o.error;
      if (!o.warnings.empty()) j["warnings"] = o.warnings;
      if (images) {
        if (auto s = write_scene_images(out_dir, results, st, k); !s) return s;
        const SceneImageFiles files = scene_image_files(results, st, k);
        if (!files.candidate.empty()) j["image"] = files.candidate;
        if (!files.heatmap.empty()) j["diff"] = files.heatmap;
        if (!files.reference.empty()) j["reference"] = files.reference;
      }
      if (o.verdict != "pass" && !scene.hint.empty()) j["hint"] = scene.hint;
      scenes.push_back(std::move(j));
      verdicts[scene.name] = o.verdict;
    }
    const double score = st.score();
    ojson result = {
        {"student", name},
        {"assignment", a.title},
        {"score", score},
        {"max_score", a.max_score()},
        {"percent", a.max_score() > 0 ? std::round(1000.0 * score / a.max_score()) / 10 : 0.0},
        {"gradable", st.gradable()},
        {"scenes", std::move(scenes)},
        {"errors", st.errors}};
    if (auto s = write_bytes(out_dir / name / "result.json", results_text(result)); !s) return s;
    summary_students.push_back({{"student", name},
                                {"score", score},
                                {"max_score", a.max_score()},
                                {"gradable", st.gradable()},
                                {"verdicts", verdicts},
                                {"result", name + "/result.json"}});
  }
  const ojson summary = {
      {"assignment", a.title}, {"mode", results.mode}, {"students", summary_students}};
  return write_bytes(out_dir / "summary.json", results_text(summary));
}

}  // namespace shadepipe::server
