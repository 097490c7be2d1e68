// Gouraud shading, vertex stage: the modified Phong (Blinn-Phong) model evaluated once per
// vertex, in eye space; the fragment stage interpolates the result.
#version 120

attribute vec4 aPosition;
attribute vec4 aNormal;

uniform mat4 uscale;
uniform mat4 utranslate;
uniform mat4 urotate;
uniform mat4 uView;
uniform mat4 uProjection;

uniform vec4 light_position;  // world space; w = 0: a direction towards the light
uniform vec3 light_ambient;
uniform vec3 light_diffuse;
uniform vec3 light_specular;
uniform vec3 light_att;

uniform vec3 material_ambient;
uniform vec4 material_diffuse;
uniform vec3 material_specular;
uniform float material_shininess;

varying vec3 vColor;  // unclamped: the fragment stage clamps after interpolation

void main() {
  vec4 eye = uView * utranslate * urotate * uscale * aPosition;
  vec3 inverse_scale = 1.0 / vec3(uscale[0][0], uscale[1][1], uscale[2][2]);
  vec3 N = normalize(mat3(uView) * mat3(urotate) * (inverse_scale * aNormal.xyz));
  vec3 V = normalize(-eye.xyz);
  vec4 light = uView * light_position;
  vec3 L;
  float attenuation = 1.0;
  if (light.w == 0.0) {
    L = normalize(light.xyz);
  } else {
    vec3 to_light = light.xyz / light.w - eye.xyz;
    float d = length(to_light);
    L = to_light / d;
    attenuation = 1.0 / (light_att.x + light_att.y * d + light_att.z * d * d);
  }
  float n_dot_l = dot(N, L);
  vec3 ambient = material_ambient * light_ambient;
  vec3 diffuse = material_diffuse.rgb * light_diffuse * max(n_dot_l, 0.0);
  vec3 specular = vec3(0.0);
  if (n_dot_l > 0.0) {
    vec3 H = normalize(L + V);
    float s = material_shininess == 0.0 ? 1.0 : pow(max(dot(N, H), 0.0), material_shininess);
    specular = material_specular * light_specular * s;
  }
  vColor = ambient + attenuation * (diffuse + specular);
  gl_Position = uProjection * eye;
}
