#include "renderer/inline_lighting.hpp"

#include <charconv>
#include <cmath>

namespace shadepipe::detail {

namespace {

/// Builds the declarations; `ok` turns false on the first value that cannot be compiled in.
class ConstantWriter {
 public:
  bool ok = true;
  std::string text;

  void number(double v) {
    const float f = static_cast<float>(v);
    if (!std::isfinite(f) || std::fpclassify(f) == FP_SUBNORMAL ||
        (f != 0.0f && (std::fabs(f) < 1e-12f || std::fabs(f) > 1e12f))) {
      ok = false;
      return;
    }
    char buf[32];
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, f);
    if (ec != std::errc()) {
      ok = false;
      return;
    }
    std::string s(buf, end);
    // A GLSL float literal needs a point or an exponent; "-0" must stay negative zero.
    if (s.find_first_of(".e") == std::string::npos) s += ".0";
    text += s;
  }
  void vec3(const glm::dvec3& v) {
    text += "vec3(";
    for (int i = 0; i < 3; ++i) {
      if (i) text += ", ";
      number(v[i]);
    }
    text += ')';
  }
  void sep() { text += ", "; }
};

}  // namespace

std::optional<std::string> material_constants(const Material& material,
                                              const glm::dvec3& global_ambient) {
  ConstantWriter w;
  w.text = "const SpMaterial uMaterial = SpMaterial(";
  w.vec3(material.ambient);
  w.text += ", vec4(";
  for (int i = 0; i < 4; ++i) {
    if (i) w.sep();
    // Alpha goes straight to the output: any value in [0, 1] is exact as a constant.
    w.number(material.diffuse[i]);
  }
  w.text += "), ";
  w.vec3(material.specular);
  w.sep();
  w.number(material.shininess);
  w.sep();
  w.vec3(material.emission);
  w.text += "); const vec3 uGlobalAmbient = ";
  w.vec3(global_ambient);
  w.text += ';';
  if (!w.ok) return std::nullopt;
  return std::move(w.text);
}

std::optional<std::string> light_constants(const std::vector<EyeLight>& lights) {
  ConstantWriter w;
  auto array = [&](LightKind kind, const char* type, const char* name, auto member) {
    std::size_t n = 0;
    for (const EyeLight& l : lights) n += l.kind == kind ? 1 : 0;
    if (n == 0) return;
    const std::string count = std::to_string(n);
    w.text += std::string(" const ") + type + ' ' + name + '[' + count + "] = " + type + '[' +
              count + "](";
    bool first = true;
    for (const EyeLight& l : lights) {
      if (l.kind != kind) continue;
      if (!first) w.sep();
      first = false;
      w.text += type;
      w.text += '(';
      member(l);
      w.text += ')';
    }
    w.text += ");";
  };
  auto colours = [&](const EyeLight& l) {
    w.vec3(l.ambient);
    w.sep();
    w.vec3(l.diffuse);
    w.sep();
    w.vec3(l.specular);
  };
  // Member order as the structs in shaders/lighting.glsl declare them.
  array(LightKind::point, "SpPointLight", "uPoint", [&](const EyeLight& l) {
    w.vec3(l.position);
    w.sep();
    colours(l);
    w.sep();
    w.vec3(l.attenuation);
  });
  array(LightKind::parallel, "SpParallelLight", "uParallel", [&](const EyeLight& l) {
    w.vec3(l.direction);
    w.sep();
    colours(l);
  });
  array(LightKind::spot, "SpSpotLight", "uSpot", [&](const EyeLight& l) {
    w.vec3(l.position);
    w.sep();
    w.vec3(l.direction);
    w.sep();
    w.number(l.cos_cutoff);
    w.sep();
    w.number(l.exponent);
    w.sep();
    colours(l);
    w.sep();
    w.vec3(l.attenuation);
  });
  if (!w.ok) return std::nullopt;
  return std::move(w.text);
}

std::optional<std::string> lighting_constants(const Material& material,
                                              const glm::dvec3& global_ambient,
                                              const std::vector<EyeLight>& lights) {
  auto m = material_constants(material, global_ambient);
  auto l = light_constants(lights);
  if (!m || !l) return std::nullopt;
  return *m + *l;
}

}  // namespace shadepipe::detail
