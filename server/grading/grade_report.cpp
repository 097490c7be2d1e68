#include "grading/grade_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <system_error>

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

Status write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) return make_error(ErrorCode::io_error, "cannot write " + path.string());
  return Ok{};
}

std::string score_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::round(v * 100.0) / 100.0);
  return buf;
}

/// The file a reply image of a scene is written to: SCENE.png for the candidate,
/// SCENE.diff.png for the heatmap, SCENE.NAME.png for any other.
std::string image_file(const std::string& scene, const std::string& name) {
  if (name == "image") return scene + ".png";
  return scene + "." + (name == "heatmap" ? std::string("diff") : name) + ".png";
}

}  // namespace

GradeReport::GradeReport(const Assignment& assignment, const std::vector<Submission>& submissions,
                         fs::path out_dir, bool images, bool quiet)
    : assignment_(assignment), out_dir_(std::move(out_dir)), images_(images), quiet_(quiet) {
  for (const Submission& s : submissions) {
    std::error_code ec;
    fs::create_directories(out_dir_ / s.name, ec);
    students_.push_back(
        {s, std::vector<SceneOutcome>(assignment.scenes.size()), ojson::array(), {}});
  }
  total_ = submissions.size() * assignment.scenes.size();
}

void GradeReport::add(const GradingJob& job, const ReplyMessage& reply, double seconds) {
  Student& st = students_[job.submission];
  const std::string& name = st.submission.name;
  const GradedScene& scene = assignment_.scenes[job.scene];
  SceneOutcome o = score_reply(assignment_, scene, reply.header);
  o.seconds = seconds;
  if (images_ && reply.header.value("ok", false)) {
    const ojson& descriptors = reply.header["blobs"];
    for (std::size_t b = 0; b < reply.blobs.size() && b < descriptors.size(); ++b) {
      const std::string blob = descriptors[b].value("name", "");
      const std::string file = image_file(scene.name, blob);
      if (!write_file(out_dir_ / name / file, reply.blobs[b])) continue;
      if (blob == "image") o.candidate_png = name + "/" + file;
      if (blob == "heatmap") o.diff_png = name + "/" + file;
    }
  }
  if (!o.error.is_null() && o.verdict == "error" &&
      st.programs_with_errors.insert(scene.program).second) {
    ojson e = {{"program", scene.program}, {"scene", scene.name}};
    for (const auto& [k, v] : o.error.items()) e[k] = v;
    st.errors.push_back(std::move(e));
  }
  ++done_;
  if (!quiet_) {
    std::string detail;
    if (!o.metrics.is_null())
      detail = "max " + std::to_string(o.metrics.value("max_levels", 0)) + "/255, " +
               score_text(o.metrics.value("fail_percent", 0.0)) + "% over";
    else if (!o.error.is_null())
      detail = o.error.value("code", "") + ": " + o.error.value("message", "").substr(0, 70);
    std::fprintf(stderr, "[%*zu/%zu] %-24s %-18s %-7s %5.2f s  %s\n",
                 static_cast<int>(std::to_string(total_).size()), done_, total_, name.c_str(),
                 scene.name.c_str(), o.verdict.c_str(), o.seconds, detail.c_str());
  }
  st.scenes[job.scene] = std::move(o);
}

void GradeReport::finish(const char* mode) const {
  const Assignment& a = assignment_;
  ojson summary_students = ojson::array();
  for (const Student& st : students_) {
    const std::string& name = st.submission.name;
    double score = 0.0;
    ojson scenes = ojson::array();
    ojson verdicts = ojson::object();
    for (std::size_t k = 0; k < a.scenes.size(); ++k) {
      const GradedScene& scene = a.scenes[k];
      const SceneOutcome& o = st.scenes[k];
      score += o.earned;
      ojson j = {{"name", scene.name},     {"program", scene.program},
                 {"points", scene.points}, {"earned", o.earned},
                 {"verdict", o.verdict},   {"seconds", std::round(o.seconds * 1000) / 1000}};
      if (!o.metrics.is_null()) j["metrics"] = o.metrics;
      if (!o.error.is_null()) j["error"] = o.error;
      if (!o.warnings.empty()) j["warnings"] = o.warnings;
      if (!o.candidate_png.empty()) j["image"] = o.candidate_png;
      if (!o.diff_png.empty()) j["diff"] = o.diff_png;
      if (o.verdict != "pass" && !scene.hint.empty()) j["hint"] = scene.hint;
      scenes.push_back(std::move(j));
      verdicts[scene.name] = o.verdict;
    }
    ojson result = {
        {"student", name},
        {"assignment", a.title},
        {"score", score},
        {"max_score", a.max_score()},
        {"percent", a.max_score() > 0 ? std::round(1000.0 * score / a.max_score()) / 10 : 0.0},
        {"scenes", std::move(scenes)},
        {"errors", st.errors}};
    (void)write_file(out_dir_ / name / "result.json", result.dump(2) + "\n");
    summary_students.push_back({{"student", name},
                                {"score", score},
                                {"max_score", a.max_score()},
                                {"verdicts", verdicts},
                                {"result", name + "/result.json"}});
  }
  const ojson summary = {{"assignment", a.title}, {"mode", mode}, {"students", summary_students}};
  (void)write_file(out_dir_ / "summary.json", summary.dump(2) + "\n");

  std::size_t name_width = 7;
  for (const Student& st : students_) name_width = std::max(name_width, st.submission.name.size());
  std::printf("%-*s %9s", static_cast<int>(name_width), "student", "score");
  for (const GradedScene& s : a.scenes)
    std::printf("  %-*s", static_cast<int>(std::max<std::size_t>(s.name.size(), 7)),
                s.name.c_str());
  std::printf("\n");
  for (const ojson& row : summary_students) {
    const std::string score =
        score_text(row["score"].get<double>()) + "/" + score_text(row["max_score"].get<double>());
    std::printf("%-*s %9s", static_cast<int>(name_width), row["student"].get<std::string>().c_str(),
                score.c_str());
    for (const GradedScene& s : a.scenes) {
      std::string v = row["verdicts"][s.name].get<std::string>();
      if (v != "pass") std::transform(v.begin(), v.end(), v.begin(), ::toupper);
      std::printf("  %-*s", static_cast<int>(std::max<std::size_t>(s.name.size(), 7)), v.c_str());
    }
    std::printf("\n");
  }
}

}  // namespace shadepipe::server
