#include "grading/grade_report.hpp"

#include <algorithm>
#include <cstdio>
#include <set>
#include <string>

namespace shadepipe::server {

namespace {

using ojson = nlohmann::ordered_json;

}  // namespace

GradeReport::GradeReport(const Assignment& assignment, const std::vector<Submission>& submissions,
                         bool single, bool keep_images, bool quiet)
    : assignment_(assignment), keep_images_(keep_images), quiet_(quiet) {
  results_.assignment = &assignment;
  results_.single = single;
  for (const Submission& s : submissions)
    results_.students.push_back(
        {s, std::vector<SceneOutcome>(assignment.scenes.size()), nlohmann::ordered_json::array()});
  total_ = submissions.size() * assignment.scenes.size();
}

void GradeReport::add(const GradingJob& job, const ReplyMessage& reply, double seconds) {
  StudentResult& st = results_.students[job.submission];
  const std::string& name = st.submission.name;
  const GradedScene& scene = assignment_.scenes[job.scene];
  SceneOutcome o = score_reply(assignment_, scene, reply.header);
  o.seconds = seconds;
  if (keep_images_ && reply.header.value("ok", false)) {
    const ojson& descriptors = reply.header["blobs"];
    for (std::size_t b = 0; b < reply.blobs.size() && b < descriptors.size(); ++b) {
      const std::string blob = descriptors[b].value("name", "");
      if (blob == "image") o.images.candidate = reply.blobs[b];
      if (blob == "heatmap") o.images.heatmap = reply.blobs[b];
      if (blob == "reference") o.images.reference = reply.blobs[b];
    }
  }
  if (!o.error.is_null() && o.verdict == "error") {
    bool first = true;
    for (const ojson& e : st.errors)
      if (e.value("program", "") == scene.program) first = false;
    if (first) {
      ojson e = {{"program", scene.program}, {"scene", scene.name}};
      for (const auto& [k, v] : o.error.items()) e[k] = v;
      st.errors.push_back(std::move(e));
    }
  }
  ++done_;
  if (!quiet_) {
    std::string detail;
    if (!o.metrics.is_null())
      detail = "max " + std::to_string(o.metrics.value("max_levels", 0)) + "/255, " +
               score_text(o.metrics.value("fail_percent", 0.0)) + "% over";
    else if (!o.error.is_null())
      detail = o.error.value("code", "") + ": " + o.error.value("message", "").substr(0, 70);
    std::fprintf(stderr, "[%*zu/%zu] %-24s %-18s %-8s %5.2f s  %s\n",
                 static_cast<int>(std::to_string(total_).size()), done_, total_, name.c_str(),
                 scene.name.c_str(), o.verdict.c_str(), o.seconds, detail.c_str());
  }
  st.scenes[job.scene] = std::move(o);
}

void GradeReport::print_table() const {
  const Assignment& a = assignment_;
  std::size_t name_width = 7;
  for (const StudentResult& st : results_.students)
    name_width = std::max(name_width, st.submission.name.size());
  std::printf("%-*s %9s", static_cast<int>(name_width), "student", "score");
  for (const GradedScene& s : a.scenes)
    std::printf("  %-*s", static_cast<int>(std::max<std::size_t>(s.name.size(), 8)),
                s.name.c_str());
  std::printf("\n");
  for (const StudentResult& st : results_.students) {
    const std::string score = score_text(st.score()) + "/" + score_text(a.max_score());
    std::printf("%-*s %9s", static_cast<int>(name_width), st.submission.name.c_str(),
                score.c_str());
    for (std::size_t k = 0; k < a.scenes.size(); ++k) {
      std::string v = st.scenes[k].verdict;
      if (v != "pass") std::transform(v.begin(), v.end(), v.begin(), ::toupper);
      std::printf("  %-*s", static_cast<int>(std::max<std::size_t>(a.scenes[k].name.size(), 8)),
                  v.c_str());
    }
    std::printf("\n");
  }
}

}  // namespace shadepipe::server
