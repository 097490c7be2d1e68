// The gradescope format (placeholder until it is written).
#include "grading/grade_formats.hpp"

namespace shadepipe::server {

Status write_gradescope(const GradeResults&, const StudentResult&, const std::filesystem::path&) {
  return make_error(ErrorCode::internal, "--format gradescope is not written yet");
}

Status write_gradescope_failure(const std::string&, const std::filesystem::path&) {
  return make_error(ErrorCode::internal, "--format gradescope is not written yet");
}

}  // namespace shadepipe::server
