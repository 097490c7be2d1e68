#include "program/shader_variant.hpp"

namespace shadepipe::detail {

std::string FeatureKey::preamble() const {
  std::string p;
  auto def = [&p](const char* name, int value) {
    p += "#define ";
    p += name;
    p += ' ';
    p += std::to_string(value);
    p += '\n';
  };
  def("SP_SHADING_PHONG", shading == Shading::phong);
  def("SP_SHADING_GOURAUD", shading == Shading::gouraud);
  def("SP_SHADING_FLAT", shading == Shading::flat);
  def("SP_REFLECTION_BLINN", reflection == Reflection::blinn_phong);
  def("SP_NUM_POINT", point_lights);
  def("SP_NUM_PARALLEL", parallel_lights);
  def("SP_NUM_SPOT", spot_lights);
  def("SP_SPECULAR", specular);
  def("SP_EXACT_SPHERE", exact_sphere);
  def("SP_CONST_LIGHTING", !constants.empty());
  if (!constants.empty()) p += "#define SP_CONSTANTS " + constants + "\n";
  if (vertex_color) def("SP_VERTEX_COLOR", 1);
  if (diffuse_texture) def("SP_DIFFUSE_TEXTURE", 1);
  if (exposure) def("SP_EXPOSURE", 1);
  if (unclamped) def("SP_UNCLAMPED", 1);
  if (bounded_range) def("SP_BOUNDED_RANGE", 1);
  return p;
}

std::string FeatureKey::name() const {
  const char* s = shading == Shading::phong     ? "phong"
                  : shading == Shading::gouraud ? "gouraud"
                                                : "flat";
  return std::string(s) + (reflection == Reflection::blinn_phong ? "/blinn/" : "/phong/") + "p" +
         std::to_string(point_lights) + "d" + std::to_string(parallel_lights) + "s" +
         std::to_string(spot_lights) + (specular ? "/spec" : "/nospec") +
         (exact_sphere ? "/exact" : "") + (blended ? "/blend" : "") +
         (constants.empty() ? "" : "/inline") + (bounded_range ? "/bounded" : "") +
         (vertex_color ? "/color" : "") + (diffuse_texture ? "/texture" : "") +
         (exposure ? "/exposure" : "") + (unclamped ? "/unclamped" : "");
}

}  // namespace shadepipe::detail
