// What `shadepipe grade` makes of the replies: per scene a verdict, points and the images
// on disk (SCENE.png, SCENE.diff.png, SCENE.reference.png), a progress line on stderr; at
// the end OUT/STUDENT/result.json, OUT/summary.json and the table on stdout
// (examples/grading/README.md).
#pragma once

#include <cstddef>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grading/grading.hpp"
#include "grading/submissions.hpp"
#include "protocol/reply.hpp"

namespace shadepipe::server {

class GradeReport {
 public:
  /// Creates OUT/STUDENT for every submission (OUT itself must exist). `images`: write the
  /// PNGs of the replies; `quiet`: no progress lines.
  GradeReport(const Assignment& assignment, const std::vector<Submission>& submissions,
              std::filesystem::path out_dir, bool images, bool quiet);

  /// Scores one job's reply, writes its images and prints its progress line.
  void add(const GradingJob& job, const ReplyMessage& reply, double seconds);

  /// Writes every result.json and summary.json (`mode`: "serve" or "in-process") and
  /// prints the table: one row per student, one column per scene.
  void finish(const char* mode) const;

 private:
  struct Student {
    Submission submission;
    std::vector<SceneOutcome> scenes;
    nlohmann::ordered_json errors = nlohmann::ordered_json::array();
    std::set<std::string> programs_with_errors;
  };

  const Assignment& assignment_;
  std::filesystem::path out_dir_;
  bool images_, quiet_;
  std::vector<Student> students_;
  std::size_t total_ = 0, done_ = 0;
};

}  // namespace shadepipe::server
