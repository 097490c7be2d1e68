// What the two markup formats (junit: grade_junit.cpp, html: grade_html.cpp) share.
//
// Everything they print that comes from a student (a folder name, a shader source line, a
// driver's message that quotes the source) is arbitrary bytes: markup_text() and
// markup_attribute() make it text that XML 1.0 and HTML accept (valid UTF-8, no control
// characters but tab and newline) and escape it (attributes are always written in double
// quotes), so that no name or message can end an attribute, open an element or a CDATA
// section, or make the file unreadable. And both show a compile error on the student's own
// lines: compile_diagnostics() reads the failing file of the submission back.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "grading/grade_results.hpp"

namespace shadepipe::server {

/// `text` as the content of an element: invalid UTF-8 and control characters other than
/// tab, newline and carriage return replaced by U+FFFD, and & < > (and a carriage return,
/// which XML would fold into a newline) as character references. The same for XML and
/// HTML.
std::string markup_text(std::string_view text);

/// The lines of a student's `file` (a trailing carriage return dropped from each), or none
/// when it cannot be read.
std::vector<std::string> read_lines(const std::filesystem::path& file);

/// `text` as the value of an attribute in double quotes: as markup_text(), and " as well as
/// tab and newline (which an XML parser would turn into spaces) as character references.
std::string markup_attribute(std::string_view text);

/// One diagnostic of the driver, where the student's file has it.
struct SourceDiagnostic {
  int line = 0;          ///< 1-based; 0 when the driver gave none (link errors)
  int column = 0;        ///< 1-based; 0 when none
  std::string severity;  ///< "error" or "warning"
  std::string message;
};

/// A compile or link error of one program of one submission, with the source it points at.
struct CompileDiagnostics {
  std::string program;  ///< the assignment's name for it
  std::string stage;    ///< "vertex", "fragment" or "link"
  std::string file;     ///< the shader file's name ("phong.frag"); empty for a link error
  std::string message;  ///< the reply's message
  std::vector<std::string> source;  ///< the file's lines; empty when unreadable or a link error
  std::vector<SourceDiagnostic> diagnostics;
};

/// The compile or link error `error` (an entry of StudentResult::errors, or the error
/// object of a scene of `program`) of `student`, its file read back from the submission;
/// nullopt when `error` is not a shader_compile or shader_link error.
std::optional<CompileDiagnostics> compile_diagnostics(const GradeResults& results,
                                                      const StudentResult& student,
                                                      const std::string& program,
                                                      const nlohmann::ordered_json& error);

/// The number `key` of the metrics `m`; nullopt when it is absent or not a number (the
/// PSNR of two identical images is null).
std::optional<double> metric(const nlohmann::ordered_json& m, const char* key);

/// The string `key` of the object `j`; `fallback` when `j` is not an object or has no such
/// string.
std::string string_field(const nlohmann::ordered_json& j, const char* key,
                         const std::string& fallback = "");

/// "max 219/255, 5.07% of the pixels over the fail tolerance (6.58% over warn)": the metrics
/// a grader reads first; "" for null metrics.
std::string metrics_summary(const nlohmann::ordered_json& metrics);

/// `title` as a dotted-name part: lower case letters and digits, runs of anything else as
/// one "-" ("Phong and Gouraud shading (lecture exercise)" ->
/// "phong-and-gouraud-shading-lecture-exercise"); "assignment" when nothing is left.
std::string slug(std::string_view title);

}  // namespace shadepipe::server
