#include "grading/grade_results.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <system_error>

namespace shadepipe::server {

namespace fs = std::filesystem;

double StudentResult::score() const {
  double s = 0.0;
  for (const SceneOutcome& o : scenes) s += o.earned;
  return s;
}

bool StudentResult::gradable() const {
  for (const SceneOutcome& o : scenes)
    if (!o.gradable()) return false;
  return true;
}

std::string StudentResult::ungraded_reason() const {
  for (const SceneOutcome& o : scenes)
    if (!o.gradable()) return o.error.value("message", std::string("not graded"));
  return {};
}

SceneImageFiles scene_image_files(const GradeResults& results, const StudentResult& student,
                                  std::size_t k) {
  const std::string base = student.submission.name + "/" + results.assignment->scenes[k].name;
  const SceneImages& images = student.scenes[k].images;
  SceneImageFiles files;
  if (!images.candidate.empty()) files.candidate = base + ".png";
  if (!images.heatmap.empty()) files.heatmap = base + ".diff.png";
  if (!images.reference.empty()) files.reference = base + ".reference.png";
  return files;
}

Status write_scene_images(const fs::path& out_dir, const GradeResults& results,
                          const StudentResult& student, std::size_t k) {
  const SceneImageFiles files = scene_image_files(results, student, k);
  const SceneImages& images = student.scenes[k].images;
  for (const auto& [file, bytes] :
       {std::pair{&files.candidate, &images.candidate}, std::pair{&files.heatmap, &images.heatmap},
        std::pair{&files.reference, &images.reference}}) {
    if (file->empty()) continue;
    if (auto s = write_bytes(out_dir / *file, *bytes); !s) return s;
  }
  return Ok{};
}

Status write_bytes(const fs::path& path, const std::string& bytes) {
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return make_error(ErrorCode::io_error, "cannot write " + path.string());
  return Ok{};
}

std::string results_text(const nlohmann::ordered_json& doc) {
  return doc.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

std::string score_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::round(v * 100.0) / 100.0);
  return buf;
}

}  // namespace shadepipe::server
