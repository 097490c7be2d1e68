// What `shadepipe grade` grades: the submission folders of a directory, and the compare
// request of every scene for every submission, in the order they are sent.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>

#include "grading/grading.hpp"

namespace shadepipe::server {

/// One student's submission: a folder of shader files.
struct Submission {
  std::string name;  ///< the folder's name, or the name given to a single submission
  std::filesystem::path dir;
};

/// Whether `dir` is one submission rather than a folder of them: it holds, directly, a file
/// named like one of the assignment's vertex or fragment files.
bool holds_program_files(const std::filesystem::path& dir, const Assignment& assignment);

/// The folders of `dir` (not those whose name starts with "."), sorted by name; with `only`
/// non-empty, just the ones it names. Fails with io_error when `dir` cannot be listed or
/// holds no submission folder; the message says which.
Result<std::vector<Submission>> find_submissions(const std::filesystem::path& dir,
                                                 const std::vector<std::string>& only);

/// One scene of one submission to grade.
struct GradingJob {
  std::size_t submission = 0;  ///< index into the submissions
  std::size_t scene = 0;       ///< index into Assignment::scenes
  nlohmann::json request;      ///< the compare request; null when it could not be built
  Error build_error;           ///< why it could not (a missing shader file)
};

/// Every scene of every submission, submission by submission, scenes in the assignment's
/// order; `reference_images` asks each compare for the reference image too.
std::vector<GradingJob> grading_jobs(const Assignment& assignment,
                                     const std::vector<Submission>& submissions,
                                     bool reference_images);

}  // namespace shadepipe::server
