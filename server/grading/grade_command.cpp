// `shadepipe grade ASSIGNMENT.json SUBMISSIONS_DIR`: every submission folder graded scene by
// scene with "op": "compare" requests (grading.hpp).
//
// Isolation: by default the requests go to a child `shadepipe serve` on pipes (this same
// executable), so a student's endless loop or a shader that takes minutes to link costs one
// worker and one `timeout` verdict, never the grader. `--in-process` renders here instead
// (faster to start, but an endless loop then hangs the grader). Requests are pipelined a
// few ahead of the replies, so `--jobs N` workers render N scenes at once.
#include <fcntl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <shadepipe/json/json_text.hpp>

#include "commands/commands.hpp"
#include "grading/grading.hpp"
#include "protocol/compare_report.hpp"
#include "protocol/request.hpp"
#include "protocol/shader_errors.hpp"
#include "service/cli_options.hpp"
#include "service/exit_codes.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ojson = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr const char* kGradeHelp =
    R"(Usage: shadepipe grade ASSIGNMENT.json SUBMISSIONS_DIR [options]

Grades shader submissions. ASSIGNMENT.json lists the programs a submission holds (vertex
and fragment file names), the scenes each is rendered in, the reference configuration,
tolerances and points (format: examples/grading/README.md). Every folder in
SUBMISSIONS_DIR is one student's submission. Each scene is an "op": "compare" request
(api/COMPARE.md): the student's shaders against the built-in model unless the scene says
otherwise.

For each student, OUT/STUDENT/result.json holds the score, the verdict and metrics per
scene, compile errors on the student's own lines, warnings, and the paths of the images
written next to it (SCENE.png, the student's render; SCENE.diff.png, the diff heatmap).
OUT/summary.json and a table on stdout sum up; progress goes to stderr.

The requests go to a child `shadepipe serve`, so a shader that never finishes costs a
`timeout` verdict, not the grader. The context, asset, limit, shader cache,
--inline-lighting and --cull-hidden options below are passed on to it.

Options:
  -o, --output DIR      where results go (default: grading-results)
  --only NAME           grade only this submission (repeatable)
  --jobs N              render workers of the child service (default 2)
  --timeout-ms N        deadline of one scene, compile included (default 10000)
  --worker-memory-mb N  address-space cap of each worker (passed to serve)
  --in-process          render in this process instead of a child service (no timeout:
                        for trusted submissions only)
  --no-images           write no PNGs
  -q, --quiet           no progress lines
  -h, --help            this text
)";

/// One message of the protocol: a header and its blobs.
struct Message {
  ojson header;
  std::vector<std::string> blobs;
};

/// A `shadepipe serve` child on two pipes.
class ServeChild {
 public:
  static Result<std::unique_ptr<ServeChild>> start(const std::vector<std::string>& args) {
    int in[2], out[2];
    if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0)
      return make_error(ErrorCode::io_error, std::string("pipe: ") + std::strerror(errno));
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0)
      return make_error(ErrorCode::io_error, std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {
      ::dup2(in[0], STDIN_FILENO);
      ::dup2(out[1], STDOUT_FILENO);
      ::execv("/proc/self/exe", argv.data());
      std::fprintf(stderr, "shadepipe grade: cannot start the service: %s\n", std::strerror(errno));
      ::_exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    auto child = std::make_unique<ServeChild>();
    child->pid_ = pid;
    child->to_ = in[1];
    child->from_ = out[0];
    return child;
  }

  ~ServeChild() {
    if (to_ >= 0) ::close(to_);  // end of input: the service answers what it has and exits
    if (from_ >= 0) ::close(from_);
    if (pid_ > 0) {
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }

  Status send(const json& header) {
    std::string line = header.dump(-1, ' ', false, json::error_handler_t::replace);
    line.push_back('\n');
    std::string_view rest = line;
    while (!rest.empty()) {
      const ssize_t n = ::write(to_, rest.data(), rest.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return make_error(ErrorCode::io_error, "the service stopped reading requests");
      rest.remove_prefix(static_cast<std::size_t>(n));
    }
    return Ok{};
  }

  Result<Message> receive() {
    Message m;
    std::size_t eol;
    while ((eol = buffer_.find('\n')) == std::string::npos)
      if (auto s = fill(); !s) return s.error();
    // Our own service's reply: parsed keeping its key order, for the results on disk.
    m.header = ojson::parse(std::string_view(buffer_).substr(0, eol), nullptr, false);
    buffer_.erase(0, eol + 1);
    if (m.header.is_discarded() || !m.header.is_object())
      return make_error(ErrorCode::io_error, "the service sent a malformed reply");
    if (const auto blobs = m.header.find("blobs"); blobs != m.header.end() && blobs->is_array()) {
      for (const auto& b : *blobs) {
        const std::size_t bytes = b.is_object() ? b.value("bytes", std::size_t{0}) : 0;
        while (buffer_.size() < bytes)
          if (auto s = fill(); !s) return s.error();
        m.blobs.push_back(buffer_.substr(0, bytes));
        buffer_.erase(0, bytes);
      }
    }
    return m;
  }

 private:
  Status fill() {
    char chunk[1 << 16];
    for (;;) {
      const ssize_t n = ::read(from_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return make_error(ErrorCode::io_error, "the grading service ended unexpectedly");
      buffer_.append(chunk, static_cast<std::size_t>(n));
      return Ok{};
    }
  }

  pid_t pid_ = -1;
  int to_ = -1, from_ = -1;
  std::string buffer_;
};

/// The reply the service would give, produced in this process.
Message in_process(RenderService& service, const json& request_json, const RequestLimits& limits) {
  Message m;
  const auto error_reply = [&](const Error& e) {
    ojson error = {{"code", std::string(to_string(e.code))}, {"message", e.message}};
    if (!e.path.empty()) error["path"] = e.path;
    add_shader_failure(error, e);
    m.header = {{"id", request_json.value("id", json())}, {"ok", false}, {"error", error}};
    return m;
  };
  auto request = parse_request(request_json, limits);
  if (!request) return error_reply(request.error());
  auto outcome = service.compare(request.value());
  if (!outcome) return error_reply(outcome.error());
  CompareReplyParts parts =
      compare_reply_parts(outcome.value(), *request->compare, OutputOptions::Encoding::binary);
  m.header = {{"id", request_json.value("id", json())}, {"ok", true}};
  for (const auto& [key, value] : parts.header.items()) m.header[key] = value;
  m.blobs = std::move(parts.blobs);
  return m;
}

Status write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) return make_error(ErrorCode::io_error, "cannot write " + path.string());
  return Ok{};
}

std::string score_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::round(v * 100.0) / 100.0);
  return buf;
}

struct Job {
  std::size_t student = 0, scene = 0;
  json request;       ///< null when it could not be built (missing file)
  Error build_error;  ///< why
  Clock::time_point sent;
};

struct StudentResult {
  std::string name;
  fs::path dir;
  std::vector<SceneOutcome> scenes;
  ojson errors = ojson::array();
  std::set<std::string> programs_with_errors;
};

int usage(const char* message) {
  std::fprintf(stderr, "shadepipe grade: %s; see shadepipe grade --help\n", message);
  return kExitUsage;
}

}  // namespace

int run_grade(std::span<char*> args) {
  CommonOptions common;
  std::vector<std::string> positional, only;
  fs::path out_dir = "grading-results";
  int jobs = 2, timeout_ms = 10000, memory_mb = 0;
  bool in_process_mode = false, images = true, quiet = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view a = args[i];
    std::string error;
    auto value = [&]() -> const char* {
      if (i + 1 >= args.size()) {
        error = std::string(a) + " needs a value";
        return nullptr;
      }
      return args[++i];
    };
    auto number = [&](int& target) {
      const char* v = value();
      if (!v) return;
      char* end = nullptr;
      const long n = std::strtol(v, &end, 10);
      if (end == v || *end != '\0' || n < 1 || n > 1'000'000'000)
        error = std::string(a) + " needs a positive integer, got \"" + v + "\"";
      else
        target = static_cast<int>(n);
    };
    if (a == "-h" || a == "--help") {
      std::printf("%s\n%s", kGradeHelp, kCommonOptionsHelp);
      return kExitOk;
    } else if (a == "-o" || a == "--output") {
      if (const char* v = value()) out_dir = v;
    } else if (a == "--only") {
      if (const char* v = value()) only.emplace_back(v);
    } else if (a == "--jobs") {
      number(jobs);
    } else if (a == "--timeout-ms") {
      number(timeout_ms);
    } else if (a == "--worker-memory-mb") {
      number(memory_mb);
    } else if (a == "--in-process") {
      in_process_mode = true;
    } else if (a == "--no-images") {
      images = false;
    } else if (a == "-q" || a == "--quiet") {
      quiet = true;
    } else if (parse_common_option(args, i, common, error)) {
    } else if (a.empty() || a[0] != '-') {
      positional.emplace_back(a);
    } else {
      return usage(("unknown option \"" + std::string(a) + "\"").c_str());
    }
    if (!error.empty()) return usage(error.c_str());
  }
  if (positional.size() != 2) return usage("give ASSIGNMENT.json and SUBMISSIONS_DIR");
  if (common.reference) return usage("--backend reference cannot run custom shaders");

  auto assignment = load_assignment(positional[0]);
  if (!assignment) {
    std::fprintf(stderr, "shadepipe grade: %s\n", assignment.error().message.c_str());
    return exit_code_for(assignment.error().code);
  }
  const Assignment& a = assignment.value();

  std::vector<StudentResult> students;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(positional[1], ec)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    if (name.starts_with(".")) continue;
    if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
    students.push_back({name, entry.path(), {}, ojson::array(), {}});
  }
  if (ec) {
    std::fprintf(stderr, "shadepipe grade: cannot list %s: %s\n", positional[1].c_str(),
                 ec.message().c_str());
    return kExitIo;
  }
  std::sort(students.begin(), students.end(),
            [](const StudentResult& x, const StudentResult& y) { return x.name < y.name; });
  if (students.empty()) {
    std::fprintf(stderr, "shadepipe grade: no submission folders in %s\n", positional[1].c_str());
    return kExitIo;
  }
  fs::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "shadepipe grade: cannot create %s: %s\n", out_dir.c_str(),
                 ec.message().c_str());
    return kExitIo;
  }

  std::deque<Job> pending;
  for (std::size_t s = 0; s < students.size(); ++s) {
    students[s].scenes.resize(a.scenes.size());
    fs::create_directories(out_dir / students[s].name, ec);
    for (std::size_t k = 0; k < a.scenes.size(); ++k) {
      Job job;
      job.student = s;
      job.scene = k;
      auto r = compare_request(a, a.scenes[k], students[s].dir);
      if (r)
        job.request = std::move(r.value());
      else
        job.build_error = r.error();
      pending.push_back(std::move(job));
    }
  }
  const std::size_t total = pending.size();

  std::unique_ptr<ServeChild> child;
  std::unique_ptr<RenderService> service;
  if (in_process_mode) {
    apply_shader_cache_environment(common);
    auto created = RenderService::create(common.context, true, common.renderer);
    if (!created) {
      std::fprintf(stderr, "shadepipe grade: %s\n", created.error().message.c_str());
      return kExitBackend;
    }
    service = std::move(created.value());
  } else {
    std::vector<std::string> serve_args = {"shadepipe",
                                           "serve",
                                           "--quiet",
                                           "--workers",
                                           std::to_string(jobs),
                                           "--timeout-ms",
                                           std::to_string(timeout_ms)};
    if (memory_mb > 0) {
      serve_args.push_back("--worker-memory-mb");
      serve_args.push_back(std::to_string(memory_mb));
    }
    for (std::string& arg : common_arguments(common)) serve_args.push_back(std::move(arg));
    auto started = ServeChild::start(serve_args);
    if (!started) {
      std::fprintf(stderr, "shadepipe grade: %s\n", started.error().message.c_str());
      return kExitIo;
    }
    child = std::move(started.value());
  }
  if (!quiet)
    std::fprintf(stderr, "shadepipe grade: %s: %zu submissions x %zu scenes, %s\n", a.title.c_str(),
                 students.size(), a.scenes.size(),
                 in_process_mode ? "in this process (no timeout)"
                                 : ("through shadepipe serve (" + std::to_string(jobs) +
                                    " workers, " + std::to_string(timeout_ms) + " ms deadline)")
                                       .c_str());

  std::size_t done = 0;
  std::deque<Job> in_flight;
  const std::size_t window = in_process_mode ? 1 : static_cast<std::size_t>(2 * jobs);
  bool service_lost = false;
  const auto finish = [&](Job& job, const Message& reply) {
    StudentResult& st = students[job.student];
    const GradedScene& scene = a.scenes[job.scene];
    SceneOutcome o = score_reply(a, scene, reply.header);
    o.seconds = std::chrono::duration<double>(Clock::now() - job.sent).count();
    if (images && reply.header.value("ok", false)) {
      const ojson& descriptors = reply.header["blobs"];
      for (std::size_t b = 0; b < reply.blobs.size() && b < descriptors.size(); ++b) {
        const std::string name = descriptors[b].value("name", "");
        const std::string file =
            scene.name + (name == "image"
                              ? ".png"
                              : "." + (name == "heatmap" ? std::string("diff") : name) + ".png");
        if (write_file(out_dir / st.name / file, reply.blobs[b]))
          (name == "image" ? o.candidate_png : o.diff_png) = st.name + "/" + file;
      }
    }
    if (!o.error.is_null() && o.verdict == "error" &&
        st.programs_with_errors.insert(scene.program).second) {
      ojson e = {{"program", scene.program}, {"scene", scene.name}};
      for (const auto& [k, v] : o.error.items()) e[k] = v;
      st.errors.push_back(std::move(e));
    }
    ++done;
    if (!quiet) {
      std::string detail;
      if (!o.metrics.is_null())
        detail = "max " + std::to_string(o.metrics.value("max_levels", 0)) + "/255, " +
                 score_text(o.metrics.value("fail_percent", 0.0)) + "% over";
      else if (!o.error.is_null())
        detail = o.error.value("code", "") + ": " + o.error.value("message", "").substr(0, 70);
      std::fprintf(stderr, "[%*zu/%zu] %-24s %-18s %-7s %5.2f s  %s\n",
                   static_cast<int>(std::to_string(total).size()), done, total, st.name.c_str(),
                   scene.name.c_str(), o.verdict.c_str(), o.seconds, detail.c_str());
    }
    st.scenes[job.scene] = std::move(o);
  };
  while (!pending.empty() || !in_flight.empty()) {
    // Send ahead up to the window; requests that could not be built finish at once.
    while (!pending.empty() && in_flight.size() < window) {
      Job job = std::move(pending.front());
      pending.pop_front();
      job.sent = Clock::now();
      if (job.request.is_null() || service_lost) {
        Message m;
        const Error e = job.request.is_null()
                            ? job.build_error
                            : make_error(ErrorCode::io_error, "the grading service ended");
        m.header = {{"ok", false},
                    {"error", {{"code", std::string(to_string(e.code))}, {"message", e.message}}}};
        finish(job, m);
        continue;
      }
      if (service) {
        finish(job, in_process(*service, job.request, common.limits));
        continue;
      }
      if (auto s = child->send(job.request); !s) {
        service_lost = true;
        pending.push_front(std::move(job));
        continue;
      }
      in_flight.push_back(std::move(job));
    }
    if (in_flight.empty()) continue;
    auto reply = child->receive();
    Job job = std::move(in_flight.front());
    in_flight.pop_front();
    if (!reply) {
      service_lost = true;
      Message m;
      m.header = {{"ok", false},
                  {"error", {{"code", "io_error"}, {"message", reply.error().message}}}};
      finish(job, m);
      continue;
    }
    finish(job, reply.value());
  }
  child.reset();

  // Results.
  ojson summary_students = ojson::array();
  for (const StudentResult& st : students) {
    double score = 0.0;
    ojson scenes = ojson::array();
    ojson verdicts = ojson::object();
    for (std::size_t k = 0; k < a.scenes.size(); ++k) {
      const GradedScene& scene = a.scenes[k];
      const SceneOutcome& o = st.scenes[k];
      score += o.earned;
      ojson j = {{"name", scene.name},     {"program", scene.program},
                 {"points", scene.points}, {"earned", o.earned},
                 {"verdict", o.verdict},   {"seconds", std::round(o.seconds * 1000) / 1000}};
      if (!o.metrics.is_null()) j["metrics"] = o.metrics;
      if (!o.error.is_null()) j["error"] = o.error;
      if (!o.warnings.empty()) j["warnings"] = o.warnings;
      if (!o.candidate_png.empty()) j["image"] = o.candidate_png;
      if (!o.diff_png.empty()) j["diff"] = o.diff_png;
      if (o.verdict != "pass" && !scene.hint.empty()) j["hint"] = scene.hint;
      scenes.push_back(std::move(j));
      verdicts[scene.name] = o.verdict;
    }
    ojson result = {
        {"student", st.name},
        {"assignment", a.title},
        {"score", score},
        {"max_score", a.max_score()},
        {"percent", a.max_score() > 0 ? std::round(1000.0 * score / a.max_score()) / 10 : 0.0},
        {"scenes", std::move(scenes)},
        {"errors", st.errors}};
    (void)write_file(out_dir / st.name / "result.json", result.dump(2) + "\n");
    summary_students.push_back({{"student", st.name},
                                {"score", score},
                                {"max_score", a.max_score()},
                                {"verdicts", verdicts},
                                {"result", st.name + "/result.json"}});
  }
  const ojson summary = {{"assignment", a.title},
                         {"mode", in_process_mode ? "in-process" : "serve"},
                         {"students", summary_students}};
  (void)write_file(out_dir / "summary.json", summary.dump(2) + "\n");

  // The table: one row per student, one column per scene.
  std::size_t name_width = 7;
  for (const StudentResult& st : students) name_width = std::max(name_width, st.name.size());
  std::printf("%-*s %9s", static_cast<int>(name_width), "student", "score");
  for (const GradedScene& s : a.scenes)
    std::printf("  %-*s", static_cast<int>(std::max<std::size_t>(s.name.size(), 7)),
                s.name.c_str());
  std::printf("\n");
  for (const ojson& row : summary_students) {
    const std::string score =
        score_text(row["score"].get<double>()) + "/" + score_text(row["max_score"].get<double>());
    std::printf("%-*s %9s", static_cast<int>(name_width), row["student"].get<std::string>().c_str(),
                score.c_str());
    for (const GradedScene& s : a.scenes) {
      std::string v = row["verdicts"][s.name].get<std::string>();
      if (v != "pass") std::transform(v.begin(), v.end(), v.begin(), ::toupper);
      std::printf("  %-*s", static_cast<int>(std::max<std::size_t>(s.name.size(), 7)), v.c_str());
    }
    std::printf("\n");
  }
  if (!quiet) std::fprintf(stderr, "shadepipe grade: results in %s\n", out_dir.c_str());
  return service_lost ? kExitIo : kExitOk;
}

}  // namespace shadepipe::server
