#include <shadepipe/scene.hpp>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <set>
#include <string>

#include <shadepipe/json/json_text.hpp>

namespace shadepipe {

const Material* Scene::material(const std::string& name) const {
  if (auto it = materials.find(name); it != materials.end()) return &it->second;
  static const Material kDefault{};
  return name == "default" ? &kDefault : nullptr;
}

Scene default_scene() {
  Scene scene;
  scene.lights.push_back(Light{});
  Object ball;
  ball.name = "ball";
  scene.objects.push_back(ball);
  return scene;
}

glm::dmat4 compose_transform(const glm::dvec3& translate, const glm::dvec3& axis, double deg,
                             const glm::dvec3& scale) {
  glm::dmat4 m = glm::translate(glm::dmat4(1.0), translate);
  const double len = glm::length(axis);
  if (deg != 0.0 && len > 0.0) m = glm::rotate(m, glm::radians(deg), axis / len);
  return glm::scale(m, scale);
}

glm::dmat3 texture_transform(const glm::dvec2& offset, double rotation, const glm::dvec2& scale) {
  const double c = std::cos(rotation);
  const double s = std::sin(rotation);
  // Columns: T R S with T = (offset, 1), R's rows (c, s) and (-s, c), S = diag(scale, 1).
  return glm::dmat3(glm::dvec3(c * scale.x, -s * scale.x, 0.0),
                    glm::dvec3(s * scale.y, c * scale.y, 0.0), glm::dvec3(offset, 1.0));
}

Result<glm::dmat4> view_matrix(const Camera& camera) {
  const glm::dvec3 forward = camera.target - camera.eye;
  const double flen = glm::length(forward);
  if (!(flen > 0.0))
    return make_error(ErrorCode::invalid_request, "camera eye and target are the same point",
                      "/camera/target");
  const glm::dvec3 f = forward / flen;
  const glm::dvec3 side = glm::cross(f, camera.up);
  const double slen = glm::length(side);
  if (!(slen > 1e-12 * glm::length(camera.up)))
    return make_error(ErrorCode::invalid_request,
                      "camera up is parallel to the view direction (or zero)", "/camera/up");
  const glm::dvec3 s = side / slen;
  const glm::dvec3 u = glm::cross(s, f);
  glm::dmat4 v(1.0);
  v[0][0] = s.x;
  v[1][0] = s.y;
  v[2][0] = s.z;
  v[0][1] = u.x;
  v[1][1] = u.y;
  v[2][1] = u.z;
  v[0][2] = -f.x;
  v[1][2] = -f.y;
  v[2][2] = -f.z;
  v[3][0] = -glm::dot(s, camera.eye);
  v[3][1] = -glm::dot(u, camera.eye);
  v[3][2] = glm::dot(f, camera.eye);
  return v;
}

glm::dmat4 projection_matrix(const Camera& camera, double aspect) {
  if (camera.projection == Projection::orthographic) {
    const double h = camera.ortho_height / 2.0;
    const double w = h * aspect;
    return glm::ortho(-w, w, -h, h, camera.near, camera.far);
  }
  return glm::perspective(glm::radians(camera.fov_y_deg), aspect, camera.near, camera.far);
}

namespace {

bool finite(const glm::dvec3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool finite(const glm::dvec4& v) {
  return finite(glm::dvec3(v)) && std::isfinite(v.w);
}
bool non_negative(const glm::dvec3& v) {
  return v.x >= 0.0 && v.y >= 0.0 && v.z >= 0.0;
}

Error invalid(std::string message, std::string path) {
  return make_error(ErrorCode::invalid_request, std::move(message), std::move(path));
}

Status validate_colour(const glm::dvec3& c, const std::string& path) {
  if (!finite(c) || !non_negative(c))
    return invalid("colour components must be finite and non-negative", path);
  return Ok{};
}

}  // namespace

Status validate(const Scene& scene) {
  if (scene.width < 1 || scene.height < 1)
    return invalid("width and height must be at least 1", scene.width < 1 ? "/width" : "/height");
  if (scene.msaa != 1 && scene.msaa != 2 && scene.msaa != 4 && scene.msaa != 8 && scene.msaa != 16)
    return invalid("msaa must be 1, 2, 4, 8 or 16", "/msaa");
  if (!finite(scene.background)) return invalid("background must be finite", "/background");
  if (auto s = validate_colour(scene.global_ambient, "/global_ambient"); !s) return s;
  if (!(scene.line_width > 0.0) || !std::isfinite(scene.line_width))
    return invalid("line_width must be positive", "/line_width");
  if (!(scene.point_size > 0.0) || !std::isfinite(scene.point_size))
    return invalid("point_size must be positive", "/point_size");

  const Camera& cam = scene.camera;
  if (!finite(cam.eye) || !finite(cam.target) || !finite(cam.up))
    return invalid("camera vectors must be finite", "/camera");
  if (!(cam.near > 0.0) || !std::isfinite(cam.near))
    return invalid("camera near must be positive", "/camera/near");
  if (!(cam.far > cam.near) || !std::isfinite(cam.far))
    return invalid("camera far must be greater than near", "/camera/far");
  if (cam.projection == Projection::perspective && !(cam.fov_y_deg > 0.0 && cam.fov_y_deg < 180.0))
    return invalid("camera fov_y_deg must be in (0, 180)", "/camera/fov_y_deg");
  if (cam.projection == Projection::orthographic &&
      (!(cam.ortho_height > 0.0) || !std::isfinite(cam.ortho_height)))
    return invalid("camera ortho_height must be positive", "/camera/ortho_height");
  if (auto v = view_matrix(cam); !v) return v.error();

  std::set<std::string> names;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const Object& o = scene.objects[i];
    const std::string path = "/objects/" + std::to_string(i);
    if (!o.name.empty() && !names.insert(o.name).second)
      return invalid("object name \"" + o.name + "\" is used twice", path + "/name");
    if (scene.material(o.material) == nullptr)
      return invalid("unknown material \"" + o.material + "\"", path + "/material");
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        if (!std::isfinite(o.model[c][r]))
          return invalid("transform must be finite", path + "/transform");
  }
  for (const auto& [name, m] : scene.materials) {
    const std::string path = pointer_append("/materials", name);
    if (auto s = validate_colour(m.ambient, path + "/ambient"); !s) return s;
    if (auto s = validate_colour(glm::dvec3(m.diffuse), path + "/diffuse"); !s) return s;
    if (!(m.diffuse.w >= 0.0 && m.diffuse.w <= 1.0))
      return invalid("diffuse alpha must be in [0, 1]", path + "/diffuse");
    if (auto s = validate_colour(m.specular, path + "/specular"); !s) return s;
    if (auto s = validate_colour(m.emission, path + "/emission"); !s) return s;
    if (!(m.shininess >= 0.0) || !std::isfinite(m.shininess))
      return invalid("shininess must be finite and non-negative", path + "/shininess");
    if (!m.diffuse_texture.empty() && !scene.textures.contains(m.diffuse_texture))
      return invalid("material \"" + name + "\" names the texture \"" + m.diffuse_texture +
                         "\", which the scene's textures do not have",
                     path + "/texture");
    for (int c = 0; c < 3; ++c)
      if (!finite(m.diffuse_texture_transform[c]))
        return invalid("the texture transform must be finite", path + "/texture");
  }
  for (const auto& [name, t] : scene.textures) {
    const std::string path = pointer_append("/textures", name);
    if (!t.image) return invalid("texture \"" + name + "\" has no image", path);
    if (t.image->width < 1 || t.image->height < 1 ||
        t.image->rgba.size() != std::size_t(t.image->width) * std::size_t(t.image->height) * 4)
      return invalid("texture \"" + name + "\" has an image of " + std::to_string(t.image->width) +
                         "x" + std::to_string(t.image->height) + " texels with " +
                         std::to_string(t.image->rgba.size()) +
                         " bytes: it needs at least 1x1 and 4 bytes (RGBA) per texel",
                     path);
  }
  if (!(scene.exposure >= 0.0) || !std::isfinite(scene.exposure))
    return invalid("exposure must be finite and non-negative", "/exposure");
  for (std::size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    const std::string path = "/lights/" + std::to_string(i);
    if (!finite(l.position)) return invalid("light position must be finite", path + "/position");
    if (l.position.w == 0.0 && glm::dvec3(l.position) == glm::dvec3(0.0))
      return invalid("a parallel light (w = 0) needs a non-zero direction", path + "/position");
    if (auto s = validate_colour(l.ambient, path + "/ambient"); !s) return s;
    if (auto s = validate_colour(l.diffuse, path + "/diffuse"); !s) return s;
    if (auto s = validate_colour(l.specular, path + "/specular"); !s) return s;
    if (!finite(l.attenuation) || !non_negative(l.attenuation))
      return invalid("attenuation must be finite and non-negative", path + "/attenuation");
    if (l.attenuation == glm::dvec3(0.0))
      return invalid("attenuation must not be all zero", path + "/attenuation");
    if (l.space == LightSpace::object && !names.contains(l.space_object))
      return invalid("light space names no object \"" + l.space_object + "\"", path + "/space");
    if (l.spot) {
      if (l.position.w == 0.0)
        return invalid("a parallel light (w = 0) cannot be a spotlight", path + "/spot");
      if (!finite(l.spot->direction) || l.spot->direction == glm::dvec3(0.0))
        return invalid("spot direction must be finite and non-zero", path + "/spot/direction");
      if (!(l.spot->cutoff_deg >= 0.0 && l.spot->cutoff_deg <= 90.0))
        return invalid("spot cutoff_deg must be in [0, 90]", path + "/spot/cutoff_deg");
      if (!(l.spot->exponent >= 0.0) || !std::isfinite(l.spot->exponent))
        return invalid("spot exponent must be finite and non-negative", path + "/spot/exponent");
    }
  }
  return Ok{};
}

}  // namespace shadepipe
