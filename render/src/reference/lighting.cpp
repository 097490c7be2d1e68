// Each guard below is one of the documented extreme rules (api/NUMERICS.md); the products
// are ordered so that a zero factor is never multiplied by an overflowed one (0 * inf would
// be NaN): zero-weight terms are skipped instead of multiplied.
#include "reference/lighting.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace shadepipe::detail {
namespace {

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// Length of v without overflow for huge finite components.
double safe_length(const glm::dvec3& v) {
  const double len = glm::length(v);
  if (std::isfinite(len)) return len;
  const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
  return m * glm::length(v / m);
}

}  // namespace

double powz(double x, double e) {
  if (e == 0.0) return 1.0;
  if (!(x > 0.0)) return 0.0;
  return std::pow(std::min(x, 1.0), e);
}

glm::dvec3 lighting_intensity(const glm::dvec3& p, const glm::dvec3& n, const Material& material,
                              std::span<const EyeLight> lights, const glm::dvec3& global_ambient,
                              Reflection reflection) {
  const double p_len = safe_length(p);
  const glm::dvec3 v = p_len > 0.0 ? -p / p_len : glm::dvec3(0.0, 0.0, 1.0);

  glm::dvec3 normal = v;  // a degenerate normal faces the viewer
  if (finite(n)) {
    const double n_len = safe_length(n);
    if (n_len > kDegenerateNormal) normal = n / n_len;
  }

  const glm::dvec3 ka = material.ambient;
  const glm::dvec3 kd = glm::dvec3(material.diffuse);
  const glm::dvec3 ks = material.specular;
  glm::dvec3 intensity = material.emission + ka * global_ambient;

  for (const EyeLight& light : lights) {
    intensity += ka * light.ambient;

    glm::dvec3 l = light.direction;
    double att = 1.0;
    if (light.kind != LightKind::parallel) {
      const glm::dvec3 to_light = light.position - p;
      double d = safe_length(to_light);
      if (d <= kLightOnSurface * p_len) {
        l = normal;  // the light sits on the surface point: L is undefined, take L = N
        d = 0.0;
      } else {
        l = to_light / d;
      }
      const glm::dvec3& c = light.attenuation;
      att = 1.0 / std::max(c.x + c.y * d + c.z * d * d, kMinAttenuationDenominator);
    }

    double spot = 1.0;
    if (light.kind == LightKind::spot) {
      const double cos_phi = glm::dot(-l, light.direction);
      spot = cos_phi >= light.cos_cutoff ? powz(std::max(cos_phi, 0.0), light.exponent) : 0.0;
    }

    const double weight = spot * att;
    const double n_dot_l = glm::dot(normal, l);
    if (!(weight > 0.0) || !(n_dot_l > 0.0)) continue;  // no diffuse and no specular

    glm::dvec3 term = kd * (light.diffuse * n_dot_l);
    double highlight = 0.0;
    if (reflection == Reflection::blinn_phong) {
      const glm::dvec3 h = l + v;
      const double h_len = glm::length(h);
      if (h_len > kDegenerateHalfway)  // else L = -V: H is undefined, the limit taken is 0
        highlight = powz(std::max(glm::dot(normal, h / h_len), 0.0), material.shininess);
    } else {
      const glm::dvec3 r = 2.0 * n_dot_l * normal - l;
      highlight = powz(std::max(glm::dot(r, v), 0.0), material.shininess);
    }
    if (highlight > 0.0) term += ks * (light.specular * highlight);
    intensity += weight * term;
  }
  assert(!std::isnan(intensity.x) && !std::isnan(intensity.y) && !std::isnan(intensity.z) &&
         "the lighting model produced NaN");
  return intensity;
}

glm::dvec4 lighting_colour(const glm::dvec3& intensity, const Material& material) {
  assert(!std::isnan(intensity.x) && !std::isnan(intensity.y) && !std::isnan(intensity.z) &&
         "NaN intensity");
  return glm::dvec4(glm::clamp(intensity, glm::dvec3(0.0), glm::dvec3(1.0)), material.diffuse.w);
}

glm::dvec4 shade_point(const glm::dvec3& p, const glm::dvec3& n, const Material& material,
                       std::span<const EyeLight> lights, const glm::dvec3& global_ambient,
                       Reflection reflection) {
  return lighting_colour(lighting_intensity(p, n, material, lights, global_ambient, reflection),
                         material);
}

}  // namespace shadepipe::detail
