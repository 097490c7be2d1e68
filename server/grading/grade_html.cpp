// The html format (placeholder until it is written).
#include "grading/grade_formats.hpp"

namespace shadepipe::server {

Status write_html(const GradeResults&, const std::filesystem::path&) {
  return make_error(ErrorCode::internal, "--format html is not written yet");
}

}  // namespace shadepipe::server
