// What a grading run came to, kept in memory until every scene is in, so that each output
// format (grade_formats.hpp) writes from the same results: per student the outcome of every
// scene in the assignment's order (verdict, points, metrics, errors, and the PNGs of the
// reply when a format shows them), the compile errors once per program, and the score.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>

#include "grading/grading.hpp"
#include "grading/submissions.hpp"

namespace shadepipe::server {

/// One student's graded submission.
struct StudentResult {
  Submission submission;
  std::vector<SceneOutcome> scenes;  ///< in the assignment's order
  /// The first error reply of each program that has one (a compile error is reported once,
  /// not once per scene): {"program", "scene", then the reply's error fields}.
  nlohmann::ordered_json errors = nlohmann::ordered_json::array();

  double score() const;
  /// Whether every scene was graded (none "ungraded").
  bool gradable() const;
  /// Why not: the message of the first ungraded scene's error, or "" when gradable.
  std::string ungraded_reason() const;
};

/// Everything a run of `shadepipe grade` came to.
struct GradeResults {
  const Assignment* assignment = nullptr;
  std::vector<StudentResult> students;  ///< sorted by name
  std::string mode;                     ///< "serve" or "in-process"
  bool single = false;                  ///< one submission (the platforms' way)
};

/// The image files of one scene of one student, relative to the output folder
/// (STUDENT/SCENE.png, STUDENT/SCENE.diff.png, STUDENT/SCENE.reference.png); empty where
/// the reply had no such image.
struct SceneImageFiles {
  std::string candidate, heatmap, reference;
};

/// The file names scene `k` of `student` has (or would have) under the output folder.
SceneImageFiles scene_image_files(const GradeResults& results, const StudentResult& student,
                                  std::size_t k);

/// Writes the images of scene `k` of `student` under `out_dir` (the same bytes every time:
/// two formats that both want the files share them). Fails with io_error naming the file.
Status write_scene_images(const std::filesystem::path& out_dir, const GradeResults& results,
                          const StudentResult& student, std::size_t k);

/// Writes `bytes` to `path`, creating its parent folders. Fails with io_error naming the
/// file.
Status write_bytes(const std::filesystem::path& path, const std::string& bytes);

/// A results file's text: `doc` indented by 2, then a newline. Bytes that are not UTF-8
/// (a student's Latin-1 comment, a folder's name) become U+FFFD instead of failing.
std::string results_text(const nlohmann::ordered_json& doc);

/// A score as text: at most two decimals, no trailing zeros ("7", "7.5", "6.67").
std::string score_text(double v);

}  // namespace shadepipe::server
