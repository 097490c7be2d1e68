// Grading shader submissions (`shadepipe grade`, examples/grading/README.md): an assignment
// file names the programs a submission holds (vertex and fragment files), the scenes each
// program is rendered in, the reference configuration, tolerances and points; every
// submission folder is graded scene by scene with "op": "compare" requests, and each
// student gets one JSON result (score, verdict per scene, metrics, compile errors, image
// paths).
//
// This file holds what needs no process or GL: reading the assignment, building the compare
// requests, and scoring replies. submissions.hpp finds what to grade, grading_client.hpp
// sends the requests (to a child `shadepipe serve`, or in-process) and grade_report.hpp
// writes the results.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/error.hpp>

namespace shadepipe::server {

struct GradedProgram {
  std::string vertex_file;  ///< file name inside a submission folder
  std::string fragment_file;
  nlohmann::json uniforms;    ///< "uniforms" sent with the program (may be null)
  nlohmann::json attributes;  ///< "attributes" (may be null)
};

struct GradedScene {
  std::string name;
  std::string program;  ///< key into Assignment::programs
  double points = 1.0;
  nlohmann::json request;    ///< the scene: a render request (REQUEST.md)
  nlohmann::json tolerance;  ///< the scene's own, else the assignment's
  nlohmann::json reference;  ///< merge patch for the reference; null: built-in model
  std::string hint;          ///< shown with a failing verdict
};

struct Assignment {
  std::string title;
  std::filesystem::path file;  ///< where it was read from; scene files are relative to it
  std::map<std::string, GradedProgram> programs;
  std::vector<GradedScene> scenes;
  double warn_credit = 1.0;  ///< share of a scene's points a "warn" verdict earns
  double max_score() const;
};

/// Reads and checks an assignment file (format in examples/grading/README.md). Scene
/// requests may be inline objects or file names relative to the assignment. Fails with
/// io_error for unreadable files and invalid_request (with a JSON pointer into the
/// assignment) for anything malformed.
Result<Assignment> load_assignment(const std::filesystem::path& file);

/// The compare request of one scene for one submission folder; `reference_image` asks for
/// the reference image as well (the report formats show it). Fails with io_error naming
/// the missing shader file.
Result<nlohmann::json> compare_request(const Assignment& assignment, const GradedScene& scene,
                                       const std::filesystem::path& submission,
                                       bool reference_image = false);

/// The PNG files of one scene's reply, as bytes (empty when the reply had none).
struct SceneImages {
  std::string candidate;  ///< the student's render
  std::string heatmap;    ///< the diff heatmap
  std::string reference;  ///< the reference render
};

/// What one scene came to.
struct SceneOutcome {
  /// "pass", "warn", "fail", "error" (no image: a compile error, a crash...), "timeout", or
  /// "ungraded": the scene could not be graded through no fault of the shaders (a file the
  /// assignment names is missing from the submission, the grading service was lost,
  /// refused the grader or had no context).
  std::string verdict;
  double earned = 0.0;
  nlohmann::ordered_json metrics;  ///< the reply's, when there was an image
  nlohmann::ordered_json error;    ///< the reply's error object, when there was none
  std::vector<std::string> warnings;
  SceneImages images;    ///< kept only when some report shows images
  double seconds = 0.0;  ///< wall time of the request (the one field that varies run to run)

  bool gradable() const { return verdict != "ungraded"; }
};

/// Scores one reply header: verdict and points from "verdict", or "error" / "timeout" from
/// an error reply.
SceneOutcome score_reply(const Assignment& assignment, const GradedScene& scene,
                         const nlohmann::ordered_json& reply);

}  // namespace shadepipe::server
