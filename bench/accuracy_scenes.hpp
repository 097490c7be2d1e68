// The random scenes of the accuracy study (bench/accuracy_study.cpp) and of the accuracy
// test tier (tests/accuracy/), one function of (seed, index) so that both draw the same
// scene for the same number on every platform: the generator is a fixed 64-bit mix
// (splitmix64), not a <random> distribution, whose output the standard leaves open.
//
// A scene: 1 to 4 built-in primitives (spheres about half, tori, cubes) whose projected
// size ranges from a few pixels to the whole frame, at distances 2.5 to 12 (one in five
// cameras orthographic); 1 to 3 lights, each a point, parallel or spot light (spots cut
// off at 8 to 40 degrees, exponents 0 to 20, some point lights attenuated); shininess 0 to
// 1000 (log-uniform, one in eight exactly 0); shading Gouraud or Phong for the whole scene;
// a black or a random background.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <shadepipe/image.hpp>
#include <shadepipe/scene.hpp>

namespace shadepipe::bench {

/// The accuracy budget's measure (api/REQUEST.md, "Accuracy"): the mean absolute difference
/// of two images of one size, in 8-bit levels over every pixel and the three colour channels.
inline double mean_abs_levels(const Image& a, const Image& b) {
  const std::size_t pixels = std::size_t(a.width) * std::size_t(a.height);
  std::uint64_t sum = 0;
  for (std::size_t p = 0; p < pixels; ++p)
    for (std::size_t c = 0; c < 3; ++c)
      sum += std::uint64_t(std::abs(int(a.rgba[p * 4 + c]) - int(b.rgba[p * 4 + c])));
  return double(sum) / (double(pixels) * 3.0);
}

/// A deterministic stream of doubles in [0, 1).
class SceneRandom {
 public:
  explicit SceneRandom(std::uint64_t seed) : state_(seed) {}
  double next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) * 0x1.0p-53;
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * next(); }
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  int integer(int lo, int hi) { return lo + int(next() * (hi - lo + 1)); }  ///< [lo, hi]
  bool chance(double p) { return next() < p; }

 private:
  std::uint64_t state_;
};

inline glm::dvec3 random_colour(SceneRandom& r, double lo, double hi) {
  return {r.uniform(lo, hi), r.uniform(lo, hi), r.uniform(lo, hi)};
}

/// Scene `index` of the study with `seed`, `width` x `height` pixels.
inline Scene accuracy_scene(std::uint64_t seed, int index, int width, int height) {
  SceneRandom r(seed * 1000003ull + std::uint64_t(index) * 7919ull + 17ull);
  Scene s;
  s.width = width;
  s.height = height;
  s.shading = r.chance(0.5) ? Shading::gouraud : Shading::phong;
  if (r.chance(0.5)) s.background = glm::dvec4(random_colour(r, 0.0, 0.8), 1.0);

  const double distance = r.uniform(2.5, 12.0);
  const double azimuth = r.uniform(-1.0, 1.0), elevation = r.uniform(-0.6, 0.6);
  s.camera.eye = distance * glm::dvec3(std::cos(elevation) * std::sin(azimuth), std::sin(elevation),
                                       std::cos(elevation) * std::cos(azimuth));
  s.camera.fov_y_deg = r.uniform(30.0, 60.0);
  // The half-height of the view at the target, in world units.
  double half = distance * std::tan(s.camera.fov_y_deg * 3.141592653589793 / 360.0);
  if (r.chance(0.2)) {
    s.camera.projection = Projection::orthographic;
    s.camera.ortho_height = 2.0 * half;
  }
  s.camera.near = 0.05;
  s.camera.far = 100.0;

  const int lights = r.integer(1, 3);
  for (int i = 0; i < lights; ++i) {
    Light l;
    const double type = r.next();
    // Several draws for one vector are made last component first, each in a statement of its
    // own: C++ leaves the order of a constructor's arguments unspecified, and GCC, which drew
    // the study's scenes, evaluates them last to first (clang first to last, which drew
    // other scenes for the same seed).
    const double wz = r.uniform(-2.0, 8.0), wy = r.uniform(-2.0, 6.0), wx = r.uniform(-5.0, 5.0);
    const glm::dvec3 where(wx, wy, wz);
    l.ambient = random_colour(r, 0.0, 0.2);
    l.diffuse = random_colour(r, 0.3, 1.0);
    l.specular = r.chance(0.7) ? glm::dvec3(r.uniform(0.5, 1.0)) : random_colour(r, 0.2, 1.0);
    if (type < 0.34) {
      l.position = glm::dvec4(where, 1.0);
      if (r.chance(0.3)) l.attenuation = {1.0, r.uniform(0.0, 0.1), r.uniform(0.0, 0.02)};
    } else if (type < 0.67) {
      l.position = glm::dvec4(where, 0.0);
    } else {
      l.position = glm::dvec4(where, 1.0);
      const double az = r.uniform(-0.5, 0.5), ay = r.uniform(-0.5, 0.5), ax = r.uniform(-0.5, 0.5);
      const glm::dvec3 aim(ax, ay, az);
      l.spot = Spot{aim - where, r.uniform(8.0, 40.0), r.uniform(0.0, 20.0)};
    }
    s.lights.push_back(l);
  }

  const int objects = r.integer(1, 4);
  for (int i = 0; i < objects; ++i) {
    Material m;
    m.diffuse = glm::dvec4(random_colour(r, 0.1, 0.9), 1.0);
    m.ambient = glm::dvec3(m.diffuse) * r.uniform(0.1, 0.4);
    m.specular = glm::dvec3(r.uniform(0.0, 1.0));
    m.shininess = r.chance(0.125) ? 0.0 : r.log_uniform(1.0, 1000.0);
    const std::string name = "m" + std::to_string(i);
    s.materials[name] = m;

    Object o;
    o.name = "o" + std::to_string(i);
    o.material = name;
    // Radius from a few pixels to more than the frame: a share of the view's half-height.
    const double size = half * r.log_uniform(0.03, 1.0);
    // Never so near the eye that the camera looks from inside or grazes the object.
    const double depth = std::min(r.uniform(-0.4, 0.25) * half, distance - 1.5 * size - 0.2);
    const double cy = r.uniform(-0.8, 0.8) * half, cx = r.uniform(-0.8, 0.8) * half;
    const glm::dvec3 centre(cx, cy, depth);
    // The offsets are in the camera's frame: along the view direction and across it.
    const glm::dvec3 forward = -glm::normalize(s.camera.eye);
    const glm::dvec3 right = glm::normalize(glm::cross(forward, s.camera.up));
    const glm::dvec3 up = glm::cross(right, forward);
    const glm::dvec3 at = centre.x * right + centre.y * up - centre.z * forward;
    const double kz = r.uniform(-1.0, 1.0), ky = r.uniform(-1.0, 1.0), kx = r.uniform(-1.0, 1.0);
    const glm::dvec3 axis(kx, ky, kz);
    const double angle = r.uniform(0.0, 180.0);
    const double kind = r.next();
    if (kind < 0.55) {
      o.mesh = SphereMesh{size, 64, 32, false};
      o.model = compose_transform(at, axis, angle, glm::dvec3(1.0));
    } else if (kind < 0.85) {
      const double tube = r.uniform(0.15, 0.45);
      o.mesh = TorusMesh{size / (1.0 + tube), size * tube / (1.0 + tube), 48, 24};
      o.model = compose_transform(at, axis, angle, glm::dvec3(1.0));
    } else {
      o.mesh = CubeMesh{size};
      o.model = compose_transform(at, axis, angle, glm::dvec3(1.0));
    }
    s.objects.push_back(o);
  }
  return s;
}

}  // namespace shadepipe::bench
