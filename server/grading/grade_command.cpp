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
#include "grading/grade_formats.hpp"
#include "grading/grade_report.hpp"
#include "grading/grading.hpp"
#include "grading/grading_client.hpp"
#include "grading/submissions.hpp"
#include "service/access_token.hpp"
#include "service/argument_cursor.hpp"
#include "service/cli_options.hpp"
#include "service/exit_codes.hpp"

namespace shadepipe::server {

namespace {

namespace fs = std::filesystem;

constexpr const char* kGradeHelp =
    R"(Usage: shadepipe grade ASSIGNMENT.json SUBMISSIONS_DIR [options]
       shadepipe grade ASSIGNMENT.json SUBMISSION [--single] [options]

Grades shader submissions. ASSIGNMENT.json lists the programs a submission holds (vertex
and fragment file names), the scenes each is rendered in, the reference configuration,
tolerances and points (format: examples/grading/README.md). Every folder in
SUBMISSIONS_DIR is one student's submission; a folder that holds the program files itself
is one submission (single-submission mode, as Gradescope and PrairieLearn run a grader:
detected, or forced with --single). Each scene is an "op": "compare" request
(api/COMPARE.md): the student's shaders against the built-in model unless the scene says
otherwise.

Formats (--format F or F=PATH, repeatable; default json):
  json          OUT/STUDENT/result.json (score, verdict and metrics per scene, compile
                errors on the student's own lines, warnings, image paths), the images
                beside it (SCENE.png the student's render, SCENE.diff.png the diff
                heatmap, SCENE.reference.png the reference) and OUT/summary.json
  gradescope    Gradescope's results.json, one per submission (default
                OUT/STUDENT/gradescope.json; with one submission OUT/gradescope.json or
                PATH, e.g. gradescope=/autograder/results/results.json)
  prairielearn  PrairieLearn's results.json, one per submission, images inline, shrunk
                to keep it under 1 MB (default as for gradescope, e.g.
                prairielearn=/grade/results/results.json)
  junit         JUnit XML for the class (default OUT/junit.xml), images as attachments
  html          a self-contained HTML report for the class (default OUT/report.html)
A table on stdout sums up; progress goes to stderr. A compile error, a timeout or a crash
is a graded result (no points for the scene); a shader file missing from a submission is
not (verdict "ungraded"; PrairieLearn "gradable": false). With one submission, grade
exits 0 whenever a results file was written, also for an assignment it cannot read (the
platform files then say so).

The requests go to a child `shadepipe serve`, so a shader that never finishes costs a
`timeout` verdict, not the grader. The context, asset, limit, shader cache,
--inline-lighting and --cull-hidden options below are passed on to it.

Options:
  -o, --output DIR      where results go (default: grading-results)
  --format F[=PATH]     write format F (above); repeatable
  --single              SUBMISSION is one submission, not a folder of them
  --student NAME        the name of a single submission (default: its folder's name)
  --only NAME           grade only this submission (repeatable)
  --jobs N              render workers of the child service (default 2)
  --timeout-ms N        deadline of one scene, compile included (default 10000)
  --worker-memory-mb N  address-space cap of each worker (passed to serve)
  --in-process          render in this process instead of a child service (no timeout:
                        for trusted submissions only)
  --connect ADDR        use a running `shadepipe serve` at unix:PATH or tcp:HOST:PORT
                        (or a load balancer in front of several: deploy/haproxy/)
                        instead of a child; its own deadline, workers and options apply
                        (--jobs still sets how many requests are sent ahead). A lost
                        connection is made again and the requests without a reply are
                        sent again; after 5 connections in a row without a reply the
                        scenes left get an io_error
  --auth-token-file FILE  the token of a service started with --auth-token-file (sent
                        first on the connection)
  --no-images           write and show no images
  -q, --quiet           no progress lines
  -h, --help            this text
)";

int usage(const std::string& message) {
  std::fprintf(stderr, "shadepipe grade: %s; see shadepipe grade --help\n", message.c_str());
  return kExitUsage;
}

/// One --format: the format and where it goes (empty: its default).
struct FormatChoice {
  GradeFormat format;
  fs::path path;
};

/// grade's command line.
struct GradeArguments {
  CommonOptions common;
  std::vector<std::string> positional, only;
  std::vector<FormatChoice> formats;
  fs::path out_dir = "grading-results";
  std::string student, connect, token_file;
  int jobs = 2, timeout_ms = 10000, memory_mb = 0;
  bool in_process_mode = false, images = true, quiet = false, single = false;
};

/// F or F=PATH.
std::optional<FormatChoice> parse_format(std::string_view v) {
  const std::size_t eq = v.find('=');
  const auto format = parse_grade_format(v.substr(0, eq));
  if (!format) return std::nullopt;
  FormatChoice c{*format, {}};
  if (eq != std::string_view::npos) {
    if (eq + 1 == v.size()) return std::nullopt;
    c.path = std::string(v.substr(eq + 1));
  }
  return c;
}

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
    } else if (a == "--format") {
      FormatChoice c{GradeFormat::json, {}};
      if (args.read(c, "json, gradescope, prairielearn, junit or html, optionally =PATH",
                    parse_format)) {
        for (const FormatChoice& seen : g.formats)
          if (seen.format == c.format)
            return usage(std::string("--format ") + format_name(c.format) + " given twice");
        g.formats.push_back(std::move(c));
      }
    } else if (a == "--single") {
      g.single = true;
    } else if (a == "--student") {
      if (const auto v = args.value()) g.student = *v;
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
    } else if (a == "--connect") {
      if (const auto v = args.value("unix:PATH or tcp:HOST:PORT")) g.connect = *v;
    } else if (a == "--auth-token-file") {
      if (const auto v = args.value("a file")) g.token_file = *v;
    } else if (a == "--no-images") {
      g.images = false;
    } else if (a == "-q" || a == "--quiet") {
      g.quiet = true;
    } else if (parse_common_option(args, g.common)) {
    } else if (a.empty() || a[0] != '-') {
      g.positional.emplace_back(a);
    } else {
      return usage("unknown option \"" + std::string(a) + "\"");
    }
    if (args.failed()) return usage(args.error());
  }
  if (g.positional.size() != 2) return usage("give ASSIGNMENT.json and SUBMISSIONS_DIR");
  if (g.common.reference) return usage("--backend reference cannot run custom shaders");
  if (g.formats.empty()) g.formats.push_back({GradeFormat::json, {}});
  if (g.single && !g.only.empty()) return usage("--only needs a folder of submissions");
  if (!g.connect.empty() && g.in_process_mode)
    return usage("--connect and --in-process exclude each other");
  if (!g.token_file.empty() && g.connect.empty())
    return usage("--auth-token-file needs --connect (a child service needs no token)");
  for (const FormatChoice& c : g.formats)
    if (c.format == GradeFormat::json && !c.path.empty())
      return usage("--format json writes into the -o folder; it takes no =PATH");
  return std::nullopt;
}

/// Where a per-submission format goes for `student`.
fs::path output_of(const FormatChoice& c, const GradeArguments& g, const GradeResults& results,
                   const StudentResult* student) {
  return c.path.empty() ? default_output(c.format, g.out_dir, results, student) : c.path;
}

/// With one submission and an assignment that cannot be graded: the platform files say so.
/// Returns whether one was written.
bool write_failure_files(const GradeArguments& g, const std::string& message) {
  GradeResults none;
  none.single = true;
  bool written = false;
  for (const FormatChoice& c : g.formats) {
    if (!per_submission(c.format)) continue;
    const fs::path file = output_of(c, g, none, nullptr);
    const Status s = c.format == GradeFormat::gradescope
                         ? write_gradescope_failure(message, file)
                         : write_prairielearn_failure(message, file);
    if (s)
      written = true;
    else
      std::fprintf(stderr, "shadepipe grade: %s\n", s.error().message.c_str());
  }
  return written;
}

/// Writes every format asked for. Returns whether all were written.
bool write_formats(const GradeArguments& g, const GradeResults& results) {
  bool ok = true;
  auto check = [&ok](const Status& s) {
    if (s) return;
    std::fprintf(stderr, "shadepipe grade: %s\n", s.error().message.c_str());
    ok = false;
  };
  for (const FormatChoice& c : g.formats) {
    switch (c.format) {
      case GradeFormat::json:
        check(write_json_results(results, g.out_dir, g.images));
        break;
      case GradeFormat::junit:
        check(write_junit(results, output_of(c, g, results, nullptr), g.out_dir));
        break;
      case GradeFormat::html:
        check(write_html(results, output_of(c, g, results, nullptr)));
        break;
      case GradeFormat::gradescope:
      case GradeFormat::prairielearn:
        for (const StudentResult& st : results.students) {
          const fs::path file = output_of(c, g, results, &st);
          check(c.format == GradeFormat::gradescope ? write_gradescope(results, st, file)
                                                    : write_prairielearn(results, st, file));
        }
        break;
    }
  }
  return ok;
}

}  // namespace

int run_grade(std::span<char*> args) {
  GradeArguments g;
  if (const std::optional<int> stop = parse_grade_arguments(args, g)) return *stop;

  auto assignment = load_assignment(g.positional[0]);
  if (!assignment) {
    const std::string message = assignment.error().message;
    std::fprintf(stderr, "shadepipe grade: %s\n", message.c_str());
    if (g.single && write_failure_files(g, "The assignment cannot be graded: " + message))
      return kExitOk;
    return exit_code_for(assignment.error().code);
  }
  const Assignment& a = assignment.value();

  const fs::path dir = g.positional[1];
  const bool single = g.single || (g.only.empty() && holds_program_files(dir, a));
  for (const FormatChoice& c : g.formats)
    if (!single && per_submission(c.format) && !c.path.empty())
      return usage(std::string("--format ") + format_name(c.format) +
                   "=PATH needs a single submission (without PATH, each submission gets "
                   "OUT/STUDENT/" +
                   format_name(c.format) + ".json)");
  std::vector<Submission> submissions;
  if (single) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      const std::string message = "the submission " + dir.string() + " is not a folder";
      std::fprintf(stderr, "shadepipe grade: %s\n", message.c_str());
      return write_failure_files(g, message) ? kExitOk : kExitIo;
    }
    std::string name = g.student;
    if (name.empty()) name = fs::absolute(dir, ec).lexically_normal().filename().string();
    if (name.empty()) name = fs::absolute(dir, ec).lexically_normal().parent_path().filename();
    if (name.empty()) name = "submission";
    submissions.push_back({name, dir});
  } else {
    auto found = find_submissions(dir, g.only);
    if (!found) {
      std::fprintf(stderr, "shadepipe grade: %s\n", found.error().message.c_str());
      return kExitIo;
    }
    submissions = std::move(found.value());
  }
  // With one submission, a grading that cannot start still leaves the platform its file.
  auto cannot_grade = [&](const std::string& message, int code) -> int {
    std::fprintf(stderr, "shadepipe grade: %s\n", message.c_str());
    if (single && write_failure_files(g, "The submission could not be graded: " + message))
      return kExitOk;
    return code;
  };
  std::error_code ec;
  fs::create_directories(g.out_dir, ec);
  if (ec) return cannot_grade("cannot create " + g.out_dir.string() + ": " + ec.message(), kExitIo);
  GradeReport report(a, submissions, single, g.images, g.quiet);
  std::vector<GradingJob> jobs = grading_jobs(a, submissions, g.images);

  std::string token;
  if (!g.token_file.empty()) {
    auto read = read_token_file(g.token_file);
    if (!read) return cannot_grade(read.error().message, exit_code_for(read.error().code));
    token = std::move(read.value());
  }
  auto client = GradingClient::start(
      {g.in_process_mode, g.jobs, g.timeout_ms, g.memory_mb, g.common, g.connect, token});
  if (!client)
    return cannot_grade(client.error().message, g.in_process_mode ? kExitBackend : kExitIo);
  if (!g.quiet)
    std::fprintf(
        stderr, "shadepipe grade: %s: %zu submission%s x %zu scenes, %s\n", a.title.c_str(),
        submissions.size(), submissions.size() == 1 ? "" : "s", a.scenes.size(),
        g.in_process_mode    ? "in this process (no timeout)"
        : !g.connect.empty() ? ("through the service at " + g.connect).c_str()
                             : ("through shadepipe serve (" + std::to_string(g.jobs) +
                                " workers, " + std::to_string(g.timeout_ms) + " ms deadline)")
                                   .c_str());
  client.value()->run(std::move(jobs), [&](const GradingJob& job, const ReplyMessage& reply,
                                           double seconds) { report.add(job, reply, seconds); });
  const bool service_lost = client.value()->service_lost();
  client.value().reset();

  report.results().mode = g.in_process_mode ? "in-process" : "serve";
  const bool written = write_formats(g, report.results());
  report.print_table();
  if (!g.quiet) std::fprintf(stderr, "shadepipe grade: results in %s\n", g.out_dir.c_str());
  if (single) return written ? kExitOk : kExitIo;
  return service_lost || !written ? kExitIo : kExitOk;
}

}  // namespace shadepipe::server
