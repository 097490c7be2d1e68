// How `shadepipe grade` collects the replies: per scene a verdict, points and (when a
// format shows them) the reply's PNGs, into GradeResults (grade_results.hpp); a progress
// line per scene on stderr, and at the end the table on stdout: one row per student, one
// column per scene (examples/grading/README.md). The files come from grade_formats.hpp.
#pragma once

#include <cstddef>
#include <vector>

#include "grading/grade_results.hpp"
#include "grading/grading.hpp"
#include "grading/submissions.hpp"
#include "protocol/reply.hpp"

namespace shadepipe::server {

class GradeReport {
 public:
  /// `keep_images`: keep the PNGs of the replies; `quiet`: no progress lines.
  GradeReport(const Assignment& assignment, const std::vector<Submission>& submissions, bool single,
              bool keep_images, bool quiet);

  /// Scores one job's reply, keeps its images and prints its progress line.
  void add(const GradingJob& job, const ReplyMessage& reply, double seconds);

  /// The results so far; `mode` is "serve" or "in-process".
  GradeResults& results() { return results_; }

  /// Prints the table: one row per student, one column per scene.
  void print_table() const;

 private:
  const Assignment& assignment_;
  bool keep_images_, quiet_;
  GradeResults results_;
  std::size_t total_ = 0, done_ = 0;
};

}  // namespace shadepipe::server
