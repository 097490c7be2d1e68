#include "grading/grade_formats.hpp"

namespace shadepipe::server {

namespace fs = std::filesystem;

const char* format_name(GradeFormat format) {
  switch (format) {
    case GradeFormat::json:
      return "json";
    case GradeFormat::gradescope:
      return "gradescope";
    case GradeFormat::prairielearn:
      return "prairielearn";
    case GradeFormat::junit:
      return "junit";
    case GradeFormat::html:
      return "html";
  }
  return "json";
}

std::optional<GradeFormat> parse_grade_format(std::string_view name) {
  for (GradeFormat f : kGradeFormats)
    if (name == format_name(f)) return f;
  return std::nullopt;
}

bool per_submission(GradeFormat format) {
  return format == GradeFormat::gradescope || format == GradeFormat::prairielearn;
}

fs::path default_output(GradeFormat format, const fs::path& out_dir, const GradeResults& results,
                        const StudentResult* student) {
  switch (format) {
    case GradeFormat::json:
      return out_dir;
    case GradeFormat::junit:
      return out_dir / "junit.xml";
    case GradeFormat::html:
      return out_dir / "report.html";
    case GradeFormat::gradescope:
    case GradeFormat::prairielearn: {
      const std::string file = std::string(format_name(format)) + ".json";
      if (results.single || student == nullptr) return out_dir / file;
      return out_dir / student->submission.name / file;
    }
  }
  return out_dir;
}

}  // namespace shadepipe::server
