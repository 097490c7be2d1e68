// The prairielearn format (placeholder until it is written).
#include "grading/grade_formats.hpp"

namespace shadepipe::server {

Status write_prairielearn(const GradeResults&, const StudentResult&, const std::filesystem::path&) {
  return make_error(ErrorCode::internal, "--format prairielearn is not written yet");
}

Status write_prairielearn_failure(const std::string&, const std::filesystem::path&) {
  return make_error(ErrorCode::internal, "--format prairielearn is not written yet");
}

}  // namespace shadepipe::server
