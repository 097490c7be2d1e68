// Gouraud shading, fragment stage: the interpolated intensity, clamped.
#version 120

uniform vec4 material_diffuse;

varying vec3 vColor;

void main() {
  gl_FragColor = vec4(clamp(vColor, 0.0, 1.0), material_diffuse.a);
}
