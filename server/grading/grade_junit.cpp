// The junit format: one JUnit XML file for the class, as GitLab, Jenkins and most CI
// graders read it (examples/grading/README.md#junit-gitlab-and-jenkins).
//
//   testsuites(name = the assignment's title, tests, failures, errors, skipped, time)
//     testsuite(name = student, tests, failures, errors, skipped, time)   one per student
//       properties > property(score, max_score, gradable)
//       testcase(name = scene, classname = TITLE-SLUG.STUDENT, time)     one per scene
//         failure(message, type)   fail, timeout, or an error of the student's shaders
//                                  (type = the error code: shader_compile, worker_crashed..)
//         error(message, type = "ungraded")   not graded: a file the assignment names is
//                                  missing, or the service was lost (not the student's result)
//         system-out               verdict and points, metrics, hint, warnings, and one
//                                  [[ATTACHMENT|OUT/STUDENT/SCENE....png]] line per image
//
// Pass and warn have no failure element (warn says so in system-out). The `time`
// attributes are wall times and the only part that differs from one run to the next. The
// attachment paths are the -o folder joined with the image's name, so a relative -o gives
// paths relative to where grade ran (GitLab resolves them against the project folder) and
// an absolute one absolute paths (Jenkins' junit-attachments plugin). The heatmap comes
// first: GitLab shows only the first attachment of a test case.
#include <cstdio>

#include "grading/grade_formats.hpp"
#include "grading/grade_markup.hpp"

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", s);
  return buf;
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

/// The failure text of a compile or link error: one line per diagnostic in the compiler's
/// FILE:LINE:COLUMN form, each followed by the student's line it points at.
std::string compile_error_text(const CompileDiagnostics& d) {
  std::string text = d.message + "\n";
  const std::string where = d.file.empty() ? d.stage : d.file;
  for (const SourceDiagnostic& s : d.diagnostics) {
    text += where;
    if (s.line > 0) text += ":" + std::to_string(s.line);
    if (s.column > 0) text += ":" + std::to_string(s.column);
    text += ": " + s.severity + ": " + s.message + "\n";
    if (s.line > 0 && static_cast<std::size_t>(s.line) <= d.source.size()) {
      char number[16];
      std::snprintf(number, sizeof number, "%5d | ", s.line);
      text += number + d.source[static_cast<std::size_t>(s.line) - 1] + "\n";
    }
  }
  return text;
}

/// What one testcase says.
struct TestCase {
  std::string element;  ///< "failure", "error" or "" (pass, warn)
  std::string type, message, text, out;
};

TestCase test_case(const GradeResults& results, const StudentResult& st, std::size_t k,
                   const fs::path& out_dir) {
  const GradedScene& scene = results.assignment->scenes[k];
  const SceneOutcome& o = st.scenes[k];
  TestCase t;
  const std::string error_message = string_field(o.error, "message");
  if (o.verdict == "fail") {
    t = {"failure", "fail", metrics_summary(o.metrics), {}, {}};
    t.text = scene.name + " differs from the reference: " + t.message;
    if (const auto at = o.metrics.find("max_error_at"); at != o.metrics.end() && at->is_object())
      t.text += "; the largest difference at x " + number_text(metric(*at, "x").value_or(0)) +
                ", y " + number_text(metric(*at, "y").value_or(0)) + ", channel " +
                string_field(*at, "channel", "?");
    t.text += "\n";
  } else if (o.verdict == "timeout" || o.verdict == "error") {
    t = {"failure",
         o.verdict == "timeout" ? "timeout" : string_field(o.error, "code", "error"),
         error_message,
         error_message + "\n",
         {}};
    if (const auto d = compile_diagnostics(results, st, scene.program, o.error))
      t.text = compile_error_text(*d);
  } else if (o.verdict == "ungraded") {
    t = {"error",
         "ungraded",
         error_message,
         "not graded (not the student's result): " + error_message + "\n",
         {}};
  }

  t.out = "verdict: " + o.verdict + ", " + score_text(o.earned) + "/" + score_text(scene.points) +
          " points\n";
  if (o.metrics.is_object()) {
    t.out += metrics_summary(o.metrics) + "\n";
    const auto psnr = metric(o.metrics, "psnr");
    t.out += "mean error " + number_text(metric(o.metrics, "mean_error").value_or(0)) + ", rmse " +
             number_text(metric(o.metrics, "rmse").value_or(0)) + ", psnr " +
             (psnr ? number_text(*psnr) + " dB" : std::string("infinite (identical)")) + "\n";
  }
  if (!error_message.empty())
    t.out += string_field(o.error, "code", "error") + ": " + error_message + "\n";
  if (o.verdict != "pass" && o.verdict != "ungraded" && !scene.hint.empty())
    t.out += "hint: " + scene.hint + "\n";
  for (const std::string& w : o.warnings) t.out += "warning: " + w + "\n";
  const SceneImageFiles files = scene_image_files(results, st, k);
  for (const std::string* f : {&files.heatmap, &files.candidate, &files.reference})
    if (!f->empty()) t.out += "[[ATTACHMENT|" + (out_dir / *f).string() + "]]\n";
  return t;
}

}  // namespace

Status write_junit(const GradeResults& results, const fs::path& file, const fs::path& out_dir) {
  const Assignment& a = *results.assignment;
  const std::string classbase = slug(a.title);
  std::size_t all_tests = 0, all_failures = 0, all_errors = 0;
  double all_seconds = 0.0;
  std::string suites;
  for (const StudentResult& st : results.students) {
    std::size_t failures = 0, errors = 0;
    double seconds = 0.0;
    std::string cases;
    for (std::size_t k = 0; k < a.scenes.size(); ++k) {
      if (auto s = write_scene_images(out_dir, results, st, k); !s) return s;
      const TestCase t = test_case(results, st, k, out_dir);
      failures += t.element == "failure";
      errors += t.element == "error";
      seconds += st.scenes[k].seconds;
      cases += "    <testcase name=\"" + markup_attribute(a.scenes[k].name) + "\" classname=\"" +
               markup_attribute(classbase + "." + st.submission.name) + "\" time=\"" +
               seconds_text(st.scenes[k].seconds) + "\">\n";
      if (!t.element.empty())
        cases += "      <" + t.element + " message=\"" + markup_attribute(t.message) +
                 "\" type=\"" + markup_attribute(t.type) + "\">" + markup_text(t.text) + "</" +
                 t.element + ">\n";
      cases += "      <system-out>" + markup_text(t.out) + "</system-out>\n    </testcase>\n";
    }
    suites += "  <testsuite name=\"" + markup_attribute(st.submission.name) + "\" tests=\"" +
              std::to_string(a.scenes.size()) + "\" failures=\"" + std::to_string(failures) +
              "\" errors=\"" + std::to_string(errors) + "\" skipped=\"0\" time=\"" +
              seconds_text(seconds) + "\">\n    <properties>\n" +
              "      <property name=\"score\" value=\"" + score_text(st.score()) + "\"/>\n" +
              "      <property name=\"max_score\" value=\"" + score_text(a.max_score()) +
              "\"/>\n      <property name=\"gradable\" value=\"" +
              (st.gradable() ? "true" : "false") + "\"/>\n    </properties>\n" + cases +
              "  </testsuite>\n";
    all_tests += a.scenes.size();
    all_failures += failures;
    all_errors += errors;
    all_seconds += seconds;
  }
  const std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"" +
                          markup_attribute(a.title) + "\" tests=\"" + std::to_string(all_tests) +
                          "\" failures=\"" + std::to_string(all_failures) + "\" errors=\"" +
                          std::to_string(all_errors) + "\" skipped=\"0\" time=\"" +
                          seconds_text(all_seconds) + "\">\n" + suites + "</testsuites>\n";
  return write_bytes(file, xml);
}

}  // namespace shadepipe::server
