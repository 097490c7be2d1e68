// The files `shadepipe grade --format F[=PATH]` writes from the results (grade_results.hpp),
// each exactly as the platform that reads it expects (examples/grading/README.md):
//   json          OUT/STUDENT/result.json, the images beside it, OUT/summary.json
//   gradescope    one results.json per submission (Gradescope's autograder format)
//   prairielearn  one results.json per submission (PrairieLearn's external grader format,
//                 images inline, the whole file under 1 MB)
//   junit         one JUnit XML file for the class, the images as attachment files
//   html          one self-contained HTML report for the class
// A format writes one file per submission or one for the class; each writer lives in a
// file of its own (grade_json.cpp, grade_gradescope.cpp, ...).
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <shadepipe/error.hpp>

#include "grading/grade_results.hpp"

namespace shadepipe::server {

enum class GradeFormat { json, gradescope, prairielearn, junit, html };

inline constexpr std::array kGradeFormats{GradeFormat::json, GradeFormat::gradescope,
                                          GradeFormat::prairielearn, GradeFormat::junit,
                                          GradeFormat::html};

/// "json", "gradescope", ...
const char* format_name(GradeFormat format);
std::optional<GradeFormat> parse_grade_format(std::string_view name);

/// Whether the format writes one file per submission (gradescope, prairielearn) rather
/// than one for the class.
bool per_submission(GradeFormat format);

/// Where a format writes when its PATH is not given: under `out_dir`,
/// STUDENT/gradescope.json and STUDENT/prairielearn.json per submission (gradescope.json
/// and prairielearn.json with a single submission), junit.xml, report.html; for json, the
/// folder itself.
std::filesystem::path default_output(GradeFormat format, const std::filesystem::path& out_dir,
                                     const GradeResults& results, const StudentResult* student);

/// json: OUT/STUDENT/result.json for every student (with its images when `images`) and
/// OUT/summary.json.
Status write_json_results(const GradeResults& results, const std::filesystem::path& out_dir,
                          bool images);

/// gradescope: the results.json of one submission.
Status write_gradescope(const GradeResults& results, const StudentResult& student,
                        const std::filesystem::path& file);

/// prairielearn: the results.json of one submission, images as data URLs, under 1 MB.
Status write_prairielearn(const GradeResults& results, const StudentResult& student,
                          const std::filesystem::path& file);

/// junit: one XML file, a testsuite per student and a testcase per scene; the images are
/// written under `out_dir` (as the json format names them) and attached.
Status write_junit(const GradeResults& results, const std::filesystem::path& file,
                   const std::filesystem::path& out_dir);

/// html: the class report, one self-contained file.
Status write_html(const GradeResults& results, const std::filesystem::path& file);

/// What a per-submission platform file says when grading could not start at all (the
/// assignment is unreadable or broken): `message` for the course staff, nothing graded
/// (PrairieLearn: "gradable": false; Gradescope: score 0 and the message as the output).
Status write_gradescope_failure(const std::string& message, const std::filesystem::path& file);
Status write_prairielearn_failure(const std::string& message, const std::filesystem::path& file);

}  // namespace shadepipe::server
