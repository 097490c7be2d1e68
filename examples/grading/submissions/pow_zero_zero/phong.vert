// Phong shading, vertex stage: hands the eye-space position and normal to the fragment
// stage. Written against the lecture's interface (api/SHADERS.md).
#version 120

attribute vec4 aPosition;
attribute vec4 aNormal;

uniform mat4 uscale;
uniform mat4 utranslate;
uniform mat4 urotate;
uniform mat4 uView;
uniform mat4 uProjection;

varying vec3 vPosition;  // eye space
varying vec3 vNormal;    // eye space, not unit length after interpolation

void main() {
  vec4 eye = uView * utranslate * urotate * uscale * aPosition;
  vPosition = eye.xyz;
  // Normals go through the inverse transpose of the model-view matrix: for
  // translate * rotate * scale that is the rotations times the inverse scale.
  vec3 inverse_scale = 1.0 / vec3(uscale[0][0], uscale[1][1], uscale[2][2]);
  vNormal = mat3(uView) * mat3(urotate) * (inverse_scale * aNormal.xyz);
  gl_Position = uProjection * eye;
}
