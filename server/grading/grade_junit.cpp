// The junit format (placeholder until it is written).
#include "grading/grade_formats.hpp"

namespace shadepipe::server {

Status write_junit(const GradeResults&, const std::filesystem::path&,
                   const std::filesystem::path&) {
  return make_error(ErrorCode::internal, "--format junit is not written yet");
}

}  // namespace shadepipe::server
