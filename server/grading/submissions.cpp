#include "grading/submissions.hpp"

#include <algorithm>
#include <system_error>

namespace shadepipe::server {

namespace fs = std::filesystem;

Result<std::vector<Submission>> find_submissions(const fs::path& dir,
                                                 const std::vector<std::string>& only) {
  std::vector<Submission> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    if (name.starts_with(".")) continue;
    if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
    found.push_back({name, entry.path()});
  }
  if (ec)
    return make_error(ErrorCode::io_error, "cannot list " + dir.string() + ": " + ec.message());
  std::sort(found.begin(), found.end(),
            [](const Submission& x, const Submission& y) { return x.name < y.name; });
  if (found.empty())
    return make_error(ErrorCode::io_error, "no submission folders in " + dir.string());
  return found;
}

bool holds_program_files(const fs::path& dir, const Assignment& assignment) {
  std::error_code ec;
  for (const auto& [name, program] : assignment.programs)
    for (const std::string& file : {program.vertex_file, program.fragment_file})
      if (fs::is_regular_file(dir / file, ec)) return true;
  return false;
}

std::vector<GradingJob> grading_jobs(const Assignment& assignment,
                                     const std::vector<Submission>& submissions,
                                     bool reference_images) {
  std::vector<GradingJob> jobs;
  for (std::size_t s = 0; s < submissions.size(); ++s) {
    for (std::size_t k = 0; k < assignment.scenes.size(); ++k) {
      GradingJob job;
      job.submission = s;
      job.scene = k;
      auto r =
          compare_request(assignment, assignment.scenes[k], submissions[s].dir, reference_images);
      if (r)
        job.request = std::move(r.value());
      else
        job.build_error = r.error();
      jobs.push_back(std::move(job));
    }
  }
  return jobs;
}

}  // namespace shadepipe::server
