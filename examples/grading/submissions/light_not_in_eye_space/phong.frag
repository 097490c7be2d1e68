// Phong shading, fragment stage: the modified Phong (Blinn-Phong) model per fragment, in
// eye space, with the lecture's light and material names.
#version 120

uniform mat4 uView;
uniform vec4 light_position;  // world space; w = 0: a direction towards the light
uniform vec3 light_ambient;
uniform vec3 light_diffuse;
uniform vec3 light_specular;
uniform vec3 light_att;       // constant, linear, quadratic

uniform vec3 material_ambient;
uniform vec4 material_diffuse;
uniform vec3 material_specular;
uniform float material_shininess;

varying vec3 vPosition;
varying vec3 vNormal;

void main() {
  vec3 N = normalize(vNormal);
  vec3 V = normalize(-vPosition);
  vec4 light = light_position;  // BUG: a world-space position used as if in eye space
  vec3 L;
  float attenuation = 1.0;
  if (light.w == 0.0) {
    L = normalize(light.xyz);
  } else {
    vec3 to_light = light.xyz / light.w - vPosition;
    float d = length(to_light);
    L = to_light / d;
    attenuation = 1.0 / (light_att.x + light_att.y * d + light_att.z * d * d);
  }
  float n_dot_l = dot(N, L);
  vec3 ambient = material_ambient * light_ambient;
  vec3 diffuse = material_diffuse.rgb * light_diffuse * max(n_dot_l, 0.0);
  vec3 specular = vec3(0.0);
  if (n_dot_l > 0.0) {  // no highlight on the side facing away from the light
    vec3 H = normalize(L + V);
    // pow(0, 0) is undefined in GLSL; the model wants 0^0 = 1.
    float s = material_shininess == 0.0 ? 1.0 : pow(max(dot(N, H), 0.0), material_shininess);
    specular = material_specular * light_specular * s;
  }
  gl_FragColor = vec4(clamp(ambient + attenuation * (diffuse + specular), 0.0, 1.0),
                      material_diffuse.a);
}
