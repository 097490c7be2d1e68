// GL tier: the worked grading example (examples/grading), in-process. Every example
// submission gets, scene by scene, the verdict examples/grading/expected.json records (the
// endless loop is left to the protocol tier, which has a service to stop it), and the
// compile error comes back on the student's own line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "gl_fixture.hpp"
#include "grading/grading.hpp"
#include "protocol/request.hpp"
#include "protocol/shader_errors.hpp"
#include "service/render_service.hpp"

namespace shadepipe::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kExample = fs::path(SHADEPIPE_SOURCE_DIR) / "examples" / "grading";

TEST(GradingExample, EveryClassicMistakeGetsItsVerdict) {
  ContextOptions options;
  options.backend = Backend::egl_surfaceless;
  auto service = RenderService::create(options);
  if (!service) {
    if (shadepipe::testing::require_gl()) FAIL() << service.error().message;
    GTEST_SKIP() << "no GL context";
  }
  auto assignment = load_assignment(kExample / "assignment.json");
  ASSERT_TRUE(assignment.ok()) << assignment.error().message;
  std::ifstream in(kExample / "expected.json");
  const json expected = json::parse(in)["verdicts"];
  for (const auto& [student, verdicts] : expected.items()) {
    if (student == "endless_loop") continue;
    for (const GradedScene& scene : assignment->scenes) {
      SCOPED_TRACE(student + " / " + scene.name);
      const std::string want = verdicts.value(scene.name, "pass");
      auto request_json = compare_request(*assignment, scene, kExample / "submissions" / student);
      ASSERT_TRUE(request_json.ok()) << request_json.error().message;
      auto request = parse_request(request_json.value());
      ASSERT_TRUE(request.ok()) << request.error().message;
      auto outcome = service.value()->compare(request.value());
      if (want == "error") {
        ASSERT_FALSE(outcome.ok());
        EXPECT_EQ(outcome.error().code, ErrorCode::shader_compile);
        ASSERT_TRUE(outcome.error().shader);
        EXPECT_EQ(outcome.error().shader->stage, "fragment");
        // phong.frag line 34 lacks its semicolon; the parser stops at "vec3" on line 35.
        EXPECT_EQ(outcome.error().shader->errors.at(0).line, 35);
        continue;
      }
      ASSERT_TRUE(outcome.ok()) << outcome.error().message;
      EXPECT_EQ(std::string(to_string(outcome->metrics.verdict)), want)
          << "max error " << outcome->metrics.max_error * 255 << " levels, "
          << outcome->metrics.fail_percent << "% of pixels over";
    }
  }
}

TEST(GradingExample, AssignmentErrorsNameTheField) {
  const fs::path dir = fs::path(SHADEPIPE_BINARY_DIR) / "grading_bad";
  fs::create_directories(dir);
  const auto load = [&](const json& j) {
    std::ofstream(dir / "a.json") << j.dump();
    return load_assignment(dir / "a.json");
  };
  const json program = {{"p", {{"vertex", "a.vert"}, {"fragment", "a.frag"}}}};
  auto r = load({{"programs", program}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/scenes");
  r = load({{"programs", program},
            {"scenes", {{{"name", "s"}, {"program", "q"}, {"request", json::object()}}}}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/scenes/0/program");
  r = load({{"programs", program},
            {"scenes", {{{"name", "s"}, {"request", {{"shaders", json::object()}}}}}}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/scenes/0/request/shaders");
  r = load({{"programs", {{"p", {{"vertex", "../x.vert"}, {"fragment", "a.frag"}}}}},
            {"scenes", {{{"name", "s"}, {"request", json::object()}}}}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().path, "/programs/p/vertex");
  r = load({{"programs", program}, {"scenes", {{{"name", "s"}, {"request", json::object()}}}}});
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto missing = compare_request(r.value(), r->scenes[0], dir);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::io_error);
  EXPECT_NE(missing.error().message.find("a.vert"), std::string::npos);
}

}  // namespace
}  // namespace shadepipe::server
