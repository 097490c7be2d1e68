// What a student is told about one scene on a grading platform (Gradescope, PrairieLearn):
// the verdict and points, the metrics in words, the error (a compile error shown on the
// student's own source lines, the offending line marked), the warnings and the hint.
// Built from the results alone, so both platform writers say the same thing and the same
// results give the same text.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "grading/grade_results.hpp"

namespace shadepipe::server {

/// One line of a student's source file, as shown under a diagnostic.
struct SourceLine {
  int number = 0;
  std::string text;
  bool marked = false;  ///< the line the diagnostic is on
};

/// One compile diagnostic on a student's own file.
struct FeedbackDiagnostic {
  std::string file;  ///< the file name the assignment gives the stage, e.g. "phong.frag"
  int line = 0, column = 0;
  std::string severity, message;
  std::vector<SourceLine> source;  ///< the line before and the line itself, when readable
};

/// The diagnostics of scene `k` of `student` when it failed to compile (error code
/// shader_compile with a vertex or fragment stage); empty otherwise.
std::vector<FeedbackDiagnostic> scene_diagnostics(const GradeResults& results,
                                                  const StudentResult& student, std::size_t k);

/// "PASS, 2/2 points", "FAIL, 0/2 points", "NOT GRADED", ...
std::string verdict_line(const GradeResults& results, const StudentResult& student, std::size_t k);

/// The metrics of scene `k` in words, one entry per line (empty when it has no image):
/// the largest difference, the share of pixels past the tolerances, mean error, RMSE, PSNR.
std::vector<std::string> metric_lines(const GradeResults& results, const StudentResult& student,
                                      std::size_t k);

/// `d` as text: "phong.frag:35:2: error: MESSAGE" and the source lines under it, the
/// marked one prefixed with ">".
std::string diagnostic_text(const FeedbackDiagnostic& d);

/// Everything about scene `k` as plain text: the verdict line, then indented by two
/// spaces the metrics, the error (diagnostics on the student's lines where it is a compile
/// error), the warnings and, for a scene that rendered but failed or warned, the hint.
std::string scene_feedback_text(const GradeResults& results, const StudentResult& student,
                                std::size_t k);

/// The message of an ungraded submission: what is missing and what to do.
std::string ungraded_message(const GradeResults& results, const StudentResult& student);

}  // namespace shadepipe::server
