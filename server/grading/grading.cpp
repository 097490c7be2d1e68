// Assignments and scoring for `shadepipe grade` (grading.hpp).
#include "grading/grading.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string_view>

#include <shadepipe/json/json_text.hpp>
#include <shadepipe/json/reader.hpp>

namespace shadepipe::server {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

using json_reader::Field;
using json_reader::Fields;
using json_reader::invalid;
using json_reader::JsonFailure;
using json_reader::plain_field;
using json_reader::wrong_type;
using namespace std::string_view_literals;

constexpr std::array kAssignmentFields{"title"sv,     "programs"sv,    "tolerance"sv,
                                       "reference"sv, "warn_credit"sv, "scenes"sv};
constexpr std::array kProgramFields{"vertex"sv, "fragment"sv, "uniforms"sv, "attributes"sv};
constexpr std::array kSceneFields{"name"sv,      "program"sv,   "points"sv, "request"sv,
                                  "tolerance"sv, "reference"sv, "hint"sv};

Result<std::string> read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(ErrorCode::io_error, "cannot read " + file.string());
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json read_json(const fs::path& file, const std::string& path) {
  auto text = read_text(file);
  if (!text) throw JsonFailure{text.error()};
  auto doc = parse_json_text(text.value());
  if (!doc) {
    Error e = doc.error();
    e.message = file.string() + ": " + e.message;
    if (!path.empty()) e.path = path;
    throw JsonFailure{e};
  }
  return std::move(doc.value());
}

std::string text_at(const Fields& in, const char* key, const std::string& path, bool required) {
  const Field f = in[key];
  if (!f) {
    if (required) invalid(path + " needs \"" + key + "\"", pointer_append(path, key));
    return {};
  }
  if (!f->is_string() || f->get<std::string>().empty()) wrong_type(f, "a non-empty string");
  return f->get<std::string>();
}

/// A file name inside a submission folder: no directories, nothing hidden.
void check_file_name(const std::string& name, const std::string& path) {
  if (name.find('/') != std::string::npos || name.find('\\') != std::string::npos ||
      name.starts_with("."))
    invalid("\"" + name + "\" at " + path + " must be a plain file name", path);
}

}  // namespace

double Assignment::max_score() const {
  double total = 0.0;
  for (const GradedScene& s : scenes) total += s.points;
  return total;
}

Result<Assignment> load_assignment(const fs::path& file) {
  try {
    const json j = read_json(file, "");
    const Fields in(plain_field(j, ""), kAssignmentFields);
    Assignment a;
    a.file = file;
    a.title = j.contains("title") ? text_at(in, "title", "", false) : file.stem().string();
    const auto programs = j.find("programs");
    if (programs == j.end() || !programs->is_object() || programs->empty())
      invalid("an assignment needs \"programs\": the shader files a submission holds", "/programs");
    for (const auto& [name, p] : programs->items()) {
      const std::string path = pointer_append("/programs", name);
      const Fields program(plain_field(p, path), kProgramFields);
      GradedProgram g;
      g.vertex_file = text_at(program, "vertex", path, true);
      g.fragment_file = text_at(program, "fragment", path, true);
      check_file_name(g.vertex_file, path + "/vertex");
      check_file_name(g.fragment_file, path + "/fragment");
      if (p.contains("uniforms")) g.uniforms = p["uniforms"];
      if (p.contains("attributes")) g.attributes = p["attributes"];
      a.programs.emplace(name, std::move(g));
    }
    const json tolerance = j.value("tolerance", json::object());
    if (!tolerance.is_object()) wrong_type(plain_field(tolerance, "/tolerance"), "an object");
    const json reference = j.value("reference", json());
    if (const auto w = j.find("warn_credit"); w != j.end()) {
      if (!w->is_number() || !(w->get<double>() >= 0.0 && w->get<double>() <= 1.0))
        invalid("/warn_credit must be a number in [0, 1]", "/warn_credit");
      a.warn_credit = w->get<double>();
    }
    const auto scenes = j.find("scenes");
    if (scenes == j.end() || !scenes->is_array() || scenes->empty())
      invalid("an assignment needs \"scenes\": a non-empty array", "/scenes");
    std::set<std::string> names;
    for (std::size_t i = 0; i < scenes->size(); ++i) {
      const json& sc = (*scenes)[i];
      const std::string path = pointer_append("/scenes", i);
      const Fields scene(plain_field(sc, path), kSceneFields);
      GradedScene s;
      s.name = text_at(scene, "name", path, true);
      check_file_name(s.name, path + "/name");
      if (!names.insert(s.name).second)
        invalid("scene name \"" + s.name + "\" is used twice", path + "/name");
      s.program = sc.contains("program") ? text_at(scene, "program", path, false)
                                         : a.programs.begin()->first;
      if (!a.programs.contains(s.program))
        invalid("scene " + s.name + " names no program \"" + s.program + "\"", path + "/program");
      if (const auto p = sc.find("points"); p != sc.end()) {
        if (!p->is_number() || !(p->get<double>() >= 0.0))
          invalid(path + "/points must be a non-negative number", path + "/points");
        s.points = p->get<double>();
      }
      const auto request = sc.find("request");
      if (request == sc.end())
        invalid(path + " needs \"request\": an object or a file name", path + "/request");
      if (request->is_string()) {
        s.request = read_json(file.parent_path() / request->get<std::string>(), path + "/request");
      } else {
        s.request = *request;
      }
      if (!s.request.is_object())
        wrong_type(plain_field(s.request, path + "/request"), "a request object");
      for (const char* key : {"op", "shaders", "reference", "tolerance", "heatmap"})
        if (s.request.contains(key))
          invalid("a scene's request must not set \"" + std::string(key) +
                      "\": the grader does (the scene's own fields set tolerance and reference)",
                  path + "/request/" + key);
      s.tolerance = tolerance;
      if (const auto t = sc.find("tolerance"); t != sc.end()) {
        if (!t->is_object()) wrong_type(plain_field(*t, path + "/tolerance"), "an object");
        s.tolerance.merge_patch(*t);
      }
      s.reference = sc.contains("reference") ? sc["reference"] : reference;
      if (!s.reference.is_null() && !s.reference.is_object())
        wrong_type(plain_field(s.reference, path + "/reference"), "an object (a merge patch)");
      s.hint = sc.contains("hint") ? text_at(scene, "hint", path, false) : std::string();
      a.scenes.push_back(std::move(s));
    }
    return a;
  } catch (JsonFailure& f) {
    if (f.error.code == ErrorCode::invalid_request)
      f.error.message = file.string() + ": " + f.error.message;
    return std::move(f.error);
  }
}

Result<json> compare_request(const Assignment& a, const GradedScene& scene,
                             const fs::path& submission, bool reference_image) {
  const GradedProgram& p = a.programs.at(scene.program);
  auto vertex = read_text(submission / p.vertex_file);
  if (!vertex) return make_error(ErrorCode::io_error, "the submission has no " + p.vertex_file);
  auto fragment = read_text(submission / p.fragment_file);
  if (!fragment) return make_error(ErrorCode::io_error, "the submission has no " + p.fragment_file);
  json r = scene.request;
  r["op"] = "compare";
  r["id"] = scene.name;
  json shaders = {{"vertex", vertex.value()}, {"fragment", fragment.value()}};
  if (!p.uniforms.is_null()) shaders["uniforms"] = p.uniforms;
  if (!p.attributes.is_null()) shaders["attributes"] = p.attributes;
  r["shaders"] = std::move(shaders);
  r["tolerance"] = scene.tolerance;
  if (!scene.reference.is_null()) {
    // The assignment's patch applies to the scene; the student's shaders never reach the
    // reference unless the patch brings shaders of its own.
    json patch = scene.reference;
    if (!patch.contains("shaders")) patch["shaders"] = nullptr;
    r["reference"] = std::move(patch);
  }
  r["heatmap"] = true;
  if (reference_image) r["reference_image"] = true;
  return r;
}

SceneOutcome score_reply(const Assignment& a, const GradedScene& scene,
                         const nlohmann::ordered_json& reply) {
  SceneOutcome out;
  if (!reply.value("ok", false)) {
    const nlohmann::ordered_json error = reply.value("error", nlohmann::ordered_json::object());
    out.error = error;
    // These are the grader's, not the shaders': a shader file the assignment names is not
    // in the submission or the service ended (io_error), a service that refuses the grader
    // (unauthorized, overloaded) or has no context (backend_unavailable), a bug (internal).
    // Every failure of the student's shaders has another code.
    const std::string code = error.value("code", "");
    const bool graders = code == "io_error" || code == "unauthorized" || code == "overloaded" ||
                         code == "backend_unavailable" || code == "internal";
    out.verdict = code == "timeout" ? "timeout" : graders ? "ungraded" : "error";
    return out;
  }
  out.verdict = reply.value("verdict", "fail");
  if (const auto m = reply.find("metrics"); m != reply.end()) out.metrics = *m;
  if (const auto w = reply.find("warnings"); w != reply.end() && w->is_array())
    for (const auto& s : *w)
      if (s.is_string()) out.warnings.push_back(s.get<std::string>());
  out.earned = out.verdict == "pass"   ? scene.points
               : out.verdict == "warn" ? scene.points * a.warn_credit
                                       : 0.0;
  return out;
}

}  // namespace shadepipe::server
