// `shadepipe grade ASSIGNMENT.json SUBMISSIONS_DIR`: every submission folder graded scene by
// scene with "op": "compare" requests (grading.hpp). The command line is read here; the
// submissions and their requests come from submissions.hpp, go to the service through
// grading_client.hpp (a child `shadepipe serve`, or `--in-process`), and become results
// and a table in grade_report.hpp.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "commands/commands.hpp"
#include "grading/grade_report.hpp"
#include "grading/grading.hpp"
#include "grading/grading_client.hpp"
#include "grading/submissions.hpp"
#include "service/argument_cursor.hpp"
#include "service/cli_options.hpp"
#include "service/exit_codes.hpp"

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;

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
written next to it (SCENE.png, the student's render; SCENE.diff.png, the diff heatmap;
SCENE.reference.png, the reference, for a scene that sets "reference_image").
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

int usage(const char* message) {
  std::fprintf(stderr, "shadepipe grade: %s; see shadepipe grade --help\n", message);
  return kExitUsage;
}

/// grade's command line.
struct GradeArguments {
  CommonOptions common;
  std::vector<std::string> positional, only;
  fs::path out_dir = "grading-results";
  int jobs = 2, timeout_ms = 10000, memory_mb = 0;
  bool in_process_mode = false, images = true, quiet = false;
};

/// Reads the command line into `g`. Returns the exit code when grade is to stop there
/// (--help, a usage error), nullopt when it is to grade.
std::optional<int> parse_grade_arguments(std::span<char*> arguments, GradeArguments& g) {
  ArgumentCursor args(arguments);
  // --jobs, --timeout-ms, --worker-memory-mb: 1 to 10^9 in strtol's syntax.
  auto count = [&args](int& target) {
    args.read(target, "a positive integer", [](std::string_view v) -> std::optional<int> {
      const std::string text(v);
      char* end = nullptr;
      const long n = std::strtol(text.c_str(), &end, 10);
      if (end == text.c_str() || *end != '\0' || n < 1 || n > 1'000'000'000) return std::nullopt;
      return static_cast<int>(n);
    });
  };
  while (!args.done()) {
    const std::string_view a = args.next();
    if (a == "-h" || a == "--help") {
      std::printf("%s\n%s", kGradeHelp, common_options_help().c_str());
      return kExitOk;
    } else if (a == "-o" || a == "--output") {
      if (const auto v = args.value()) g.out_dir = *v;
    } else if (a == "--only") {
      if (const auto v = args.value()) g.only.emplace_back(*v);
    } else if (a == "--jobs") {
      count(g.jobs);
    } else if (a == "--timeout-ms") {
      count(g.timeout_ms);
    } else if (a == "--worker-memory-mb") {
      count(g.memory_mb);
    } else if (a == "--in-process") {
      g.in_process_mode = true;
    } else if (a == "--no-images") {
      g.images = false;
    } else if (a == "-q" || a == "--quiet") {
      g.quiet = true;
    } else if (parse_common_option(args, g.common)) {
    } else if (a.empty() || a[0] != '-') {
      g.positional.emplace_back(a);
    } else {
      return usage(("unknown option \"" + std::string(a) + "\"").c_str());
    }
    if (args.failed()) return usage(args.error().c_str());
  }
  if (g.positional.size() != 2) return usage("give ASSIGNMENT.json and SUBMISSIONS_DIR");
  if (g.common.reference) return usage("--backend reference cannot run custom shaders");
  return std::nullopt;
}

}  // namespace

int run_grade(std::span<char*> args) {
  GradeArguments g;
  if (const std::optional<int> stop = parse_grade_arguments(args, g)) return *stop;

  auto assignment = load_assignment(g.positional[0]);
  if (!assignment) {
    std::fprintf(stderr, "shadepipe grade: %s\n", assignment.error().message.c_str());
    return exit_code_for(assignment.error().code);
  }
  const Assignment& a = assignment.value();

  auto submissions = find_submissions(g.positional[1], g.only);
  if (!submissions) {
    std::fprintf(stderr, "shadepipe grade: %s\n", submissions.error().message.c_str());
    return kExitIo;
  }
  std::error_code ec;
  fs::create_directories(g.out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "shadepipe grade: cannot create %s: %s\n", g.out_dir.c_str(),
                 ec.message().c_str());
    return kExitIo;
  }
  GradeReport report(a, submissions.value(), g.out_dir, g.images, g.quiet);
  std::vector<GradingJob> jobs = grading_jobs(a, submissions.value());

  auto client =
      GradingClient::start({g.in_process_mode, g.jobs, g.timeout_ms, g.memory_mb, g.common});
  if (!client) {
    std::fprintf(stderr, "shadepipe grade: %s\n", client.error().message.c_str());
    return g.in_process_mode ? kExitBackend : kExitIo;
  }
  if (!g.quiet)
    std::fprintf(stderr, "shadepipe grade: %s: %zu submissions x %zu scenes, %s\n", a.title.c_str(),
                 submissions->size(), a.scenes.size(),
                 g.in_process_mode ? "in this process (no timeout)"
                                   : ("through shadepipe serve (" + std::to_string(g.jobs) +
                                      " workers, " + std::to_string(g.timeout_ms) + " ms deadline)")
                                         .c_str());
  client.value()->run(std::move(jobs), [&](const GradingJob& job, const ReplyMessage& reply,
                                           double seconds) { report.add(job, reply, seconds); });
  const bool service_lost = client.value()->service_lost();
  client.value().reset();

  report.finish(g.in_process_mode ? "in-process" : "serve");
  if (!g.quiet) std::fprintf(stderr, "shadepipe grade: results in %s\n", g.out_dir.c_str());
  return service_lost ? kExitIo : kExitOk;
}

}  // namespace shadepipe::server
