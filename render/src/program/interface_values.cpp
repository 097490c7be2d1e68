// The values the interfaces of custom programs are made of (interface_values.hpp).
#include "program/interface_values.hpp"

#include <cmath>

namespace shadepipe::detail {

bool is_float_vec(const GlslType& t, int n) {
  return (t.base == 'f' || t.base == 'd') && !t.is_matrix() && t.rows == n;
}
bool is_float_mat(const GlslType& t, int n) {
  return (t.base == 'f' || t.base == 'd') && t.columns == n && t.rows == n;
}

void push(std::vector<double>& out, const glm::dvec3& v) {
  out.insert(out.end(), {v.x, v.y, v.z});
}
void push(std::vector<double>& out, const glm::dvec4& v) {
  out.insert(out.end(), {v.x, v.y, v.z, v.w});
}

bool push_matrix(std::vector<double>& out, const GlslType& t, const glm::dmat4& m) {
  const int n = is_float_mat(t, 4) ? 4 : is_float_mat(t, 3) ? 3 : 0;
  if (n == 0) return false;
  for (int c = 0; c < n; ++c)
    for (int r = 0; r < n; ++r) out.push_back(m[c][r]);
  return true;
}
bool push_matrix(std::vector<double>& out, const GlslType& t, const glm::dmat3& m) {
  glm::dmat4 m4(m);
  m4[3][3] = 1.0;
  return push_matrix(out, t, m4);
}

bool push_colour(std::vector<double>& out, const GlslType& t, const glm::dvec3& c, double alpha) {
  if (is_float_vec(t, 3)) {
    push(out, c);
    return true;
  }
  if (is_float_vec(t, 4)) {
    push(out, glm::dvec4(c, alpha));
    return true;
  }
  return false;
}

bool push_position(std::vector<double>& out, const GlslType& t, const glm::dvec4& p) {
  if (is_float_vec(t, 4)) {
    push(out, p);
    return true;
  }
  if (is_float_vec(t, 3)) {
    push(out, glm::dvec3(p));
    return true;
  }
  return false;
}

bool push_vec3(std::vector<double>& out, const GlslType& t, const glm::dvec3& v) {
  if (!is_float_vec(t, 3)) return false;
  push(out, v);
  return true;
}

bool push_scalar(std::vector<double>& out, const GlslType& t, double v) {
  if ((t.base == 'f' || t.base == 'd' || t.base == 'i' || t.base == 'u') && t.components() == 1) {
    out.push_back(v);
    return true;
  }
  return false;
}

glm::dvec4 world_position(const DrawInputs& d, std::size_t i) {
  const Light& l = d.scene->lights[i];
  if (l.space == LightSpace::world)
    return l.position.w == 0.0 ? glm::dvec4(glm::normalize(glm::dvec3(l.position)), 0.0)
                               : l.position;
  const EyeLight& e = d.frame->lights[i];
  const glm::dmat4 inverse_view = glm::inverse(d.frame->view);
  if (e.kind == LightKind::parallel)
    return glm::dvec4(glm::normalize(glm::dmat3(inverse_view) * e.direction), 0.0);
  return inverse_view * glm::dvec4(e.position, 1.0);
}

glm::dvec4 eye_position(const DrawInputs& d, std::size_t i) {
  const EyeLight& e = d.frame->lights[i];
  return e.kind == LightKind::parallel ? glm::dvec4(e.direction, 0.0) : glm::dvec4(e.position, 1.0);
}

glm::dvec3 world_spot_axis(const DrawInputs& d, std::size_t i) {
  if (!d.scene->lights[i].spot) return glm::dvec3(0.0);
  return glm::normalize(glm::dmat3(glm::inverse(d.frame->view)) * d.frame->lights[i].direction);
}

glm::dmat3 normal_matrix_of(const EyeObject& o) {
  const glm::dmat3 mv(o.model_view);
  const double det = glm::determinant(mv);
  return std::abs(det) > 1e-300 ? glm::transpose(glm::inverse(mv)) : o.normal_matrix;
}

}  // namespace shadepipe::detail
