// The values every interface of custom programs is made of (custom_interface.hpp,
// preset_interfaces.hpp): a double-precision matrix, colour, position or number appended as
// the type the program declared, and a light's position in world or eye space.
#pragma once

#include <cstddef>
#include <vector>

#include <glm/glm.hpp>

#include "program/custom_interface.hpp"

namespace shadepipe::detail {

bool is_float_vec(const GlslType& t, int n);
bool is_float_mat(const GlslType& t, int n);

void push(std::vector<double>& out, const glm::dvec3& v);
void push(std::vector<double>& out, const glm::dvec4& v);

/// Appends a mat4 as the declared mat4 or (upper left) mat3; false for another type.
bool push_matrix(std::vector<double>& out, const GlslType& t, const glm::dmat4& m);
bool push_matrix(std::vector<double>& out, const GlslType& t, const glm::dmat3& m);
/// An RGB colour as vec3, or vec4 with `alpha`.
bool push_colour(std::vector<double>& out, const GlslType& t, const glm::dvec3& c, double alpha);
/// A homogeneous position as vec4, or its xyz as vec3.
bool push_position(std::vector<double>& out, const GlslType& t, const glm::dvec4& p);
/// A direction or other 3-vector as vec3 only.
bool push_vec3(std::vector<double>& out, const GlslType& t, const glm::dvec3& v);
/// A number as a float, double, int or uint scalar.
bool push_scalar(std::vector<double>& out, const GlslType& t, double v);

/// Light i's position in world space, homogeneous: w = 1 a point, w = 0 the unit direction
/// towards the light. Lights given in view or object space are carried into world space.
glm::dvec4 world_position(const DrawInputs& d, std::size_t i);
/// Light i's position in eye space, homogeneous as above.
glm::dvec4 eye_position(const DrawInputs& d, std::size_t i);
/// Light i's spot axis in world space (unit); (0, 0, 0) for a light without a spot.
glm::dvec3 world_spot_axis(const DrawInputs& d, std::size_t i);

/// The inverse transpose of the upper 3x3 of the object's model-view matrix; where that is
/// singular, its cofactor matrix (the same directions).
glm::dmat3 normal_matrix_of(const EyeObject& o);

}  // namespace shadepipe::detail
