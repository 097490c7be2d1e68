#include "grading/scene_feedback.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <sstream>

#include "grading/grade_markup.hpp"

namespace shadepipe::server {

namespace {

using ojson = nlohmann::ordered_json;

/// `v` with `digits` significant digits ("%.*g").
std::string number(double v, int digits = 3) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

double number_at(const ojson& j, const char* key, double fallback = 0.0) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

}  // namespace

std::vector<FeedbackDiagnostic> scene_diagnostics(const GradeResults& results,
                                                  const StudentResult& student, std::size_t k) {
  const SceneOutcome& o = student.scenes[k];
  std::vector<FeedbackDiagnostic> out;
  if (!o.error.is_object() || o.error.value("code", "") != "shader_compile") return out;
  const std::string stage = o.error.value("stage", "");
  const GradedProgram& p = results.assignment->programs.at(results.assignment->scenes[k].program);
  std::string file;
  if (stage == "vertex") file = p.vertex_file;
  if (stage == "fragment") file = p.fragment_file;
  const auto errors = o.error.find("errors");
  if (file.empty() || errors == o.error.end() || !errors->is_array()) return out;
  const std::vector<std::string> lines = read_lines(student.submission.dir / file);
  for (const ojson& e : *errors) {
    if (!e.is_object()) continue;
    FeedbackDiagnostic d;
    d.file = file;
    d.line = e.value("line", 0);
    d.column = e.value("column", 0);
    d.severity = e.value("severity", "error");
    d.message = e.value("message", "");
    for (int n = d.line - 1; n <= d.line; ++n)
      if (n >= 1 && static_cast<std::size_t>(n) <= lines.size())
        d.source.push_back({n, lines[static_cast<std::size_t>(n) - 1], n == d.line});
    out.push_back(std::move(d));
  }
  return out;
}

std::string verdict_line(const GradeResults& results, const StudentResult& student, std::size_t k) {
  const SceneOutcome& o = student.scenes[k];
  if (!o.gradable()) return "NOT GRADED";
  std::string v = o.verdict;
  std::transform(v.begin(), v.end(), v.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return v + ", " + score_text(o.earned) + "/" + score_text(results.assignment->scenes[k].points) +
         " points";
}

std::vector<std::string> metric_lines(const GradeResults& results, const StudentResult& student,
                                      std::size_t k) {
  const ojson& m = student.scenes[k].metrics;
  std::vector<std::string> out;
  if (!m.is_object()) return out;
  const nlohmann::json& tol = results.assignment->scenes[k].tolerance;
  const int max_levels = static_cast<int>(number_at(m, "max_levels"));
  std::string largest = "largest difference " + std::to_string(max_levels) + "/255";
  if (const auto at = m.find("max_error_at"); max_levels > 0 && at != m.end() && at->is_object())
    largest += " (at x " + std::to_string(at->value("x", 0)) + ", y " +
               std::to_string(at->value("y", 0)) + ", channel " + at->value("channel", "?") + ")";
  out.push_back(largest);
  const auto share = [&](const char* what, const char* pixels, const char* percent) {
    if (!m.contains(percent)) return;
    const auto count = static_cast<long long>(number_at(m, pixels));
    std::string line = count == 0 ? std::string("no pixel differs")
                                  : number(number_at(m, percent)) + "% of the pixels (" +
                                        std::to_string(count) + ") differ";
    line += std::string(" by more than the ") + what + " tolerance";
    if (tol.is_object() && tol.contains(what) && tol[what].is_number())
      line += " " + number(tol[what].get<double>());
    const std::string allowed = std::string(what) + "_percent";
    if (tol.is_object() && tol.contains(allowed) && tol[allowed].is_number())
      line += " (allowed: " + number(tol[allowed].get<double>()) + "%)";
    out.push_back(line);
  };
  share("fail", "fail_pixels", "fail_percent");
  share("warn", "warn_pixels", "warn_percent");
  std::string errors =
      "mean error " + number(number_at(m, "mean_error")) + ", RMSE " + number(number_at(m, "rmse"));
  if (const auto psnr = m.find("psnr"); psnr != m.end() && psnr->is_number())
    errors += ", PSNR " + number(psnr->get<double>(), 4) + " dB";
  out.push_back(errors);
  return out;
}

std::string diagnostic_text(const FeedbackDiagnostic& d) {
  std::string out = d.file + ":" + std::to_string(d.line) + ":" + std::to_string(d.column) + ": " +
                    d.severity + ": " + d.message + "\n";
  for (const SourceLine& s : d.source) {
    char prefix[32];
    std::snprintf(prefix, sizeof prefix, "%s %4d | ", s.marked ? ">" : " ", s.number);
    out += prefix + s.text + "\n";
  }
  return out;
}

std::string scene_feedback_text(const GradeResults& results, const StudentResult& student,
                                std::size_t k) {
  const GradedScene& scene = results.assignment->scenes[k];
  const SceneOutcome& o = student.scenes[k];
  std::string out = scene.name + ": " + verdict_line(results, student, k) + "\n";
  const auto indented = [&out](const std::string& text) {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) out += "  " + line + "\n";
  };
  for (const std::string& line : metric_lines(results, student, k)) indented(line);
  if (o.error.is_object()) {
    const std::vector<FeedbackDiagnostic> diagnostics = scene_diagnostics(results, student, k);
    if (diagnostics.empty()) {
      indented(o.error.value("message", "no image"));
    } else {
      const std::string stage = o.error.value("stage", "");
      indented("the " + stage + " shader does not compile:");
      for (const FeedbackDiagnostic& d : diagnostics) indented(diagnostic_text(d));
    }
  }
  for (const std::string& w : o.warnings) indented("warning: " + w);
  // The hint is about what the image shows: for a scene that rendered but does not pass.
  if ((o.verdict == "fail" || o.verdict == "warn") && !scene.hint.empty())
    indented("hint: " + scene.hint);
  return out;
}

std::string ungraded_message(const GradeResults& results, const StudentResult& student) {
  const std::string reason = student.ungraded_reason();
  std::string out = "Not graded: " + reason + ".";
  // grading.cpp's compare_request names a missing shader file this way.
  if (!reason.starts_with("the submission has no ")) return out;
  std::vector<std::string> files;
  for (const auto& [name, p] : results.assignment->programs)
    for (const std::string* f : {&p.vertex_file, &p.fragment_file})
      if (std::find(files.begin(), files.end(), *f) == files.end()) files.push_back(*f);
  std::string list;
  for (const std::string& f : files) list += (list.empty() ? "" : ", ") + f;
  return out + " Submit every file the assignment names (" + list + ") and grade again.";
}

}  // namespace shadepipe::server
