// Fragment stage of the built-in models: phong evaluates the model per fragment from the
// interpolated (renormalised) normal; gouraud and flat clamp the incoming intensity. An
// exact sphere ray-casts the sphere through the fragment of its proxy box, shades the hit
// point and writes its true depth; `sample` makes that per sample under MSAA, so the
// silhouette is antialiased like a mesh edge.

#if SP_EXACT_SPHERE
sample in vec3 vEyePos;
uniform mat4 uInvModelView;  // eye to object space, inverted in double on the CPU
uniform float uSphereRadius;
uniform int uOrthographic;
#elif SP_SHADING_PHONG
in vec3 vEyePos;
in vec3 vNormal;
#elif SP_SHADING_GOURAUD
in vec3 vColor;
#else
flat in vec3 vColor;
#endif

out vec4 fragColor;

#if SP_EXACT_SPHERE
uniform mat4 uProjection;
uniform mat3 uNormalMatrix;

vec3 sp_exact_sphere() {
  vec3 ro = uOrthographic != 0 ? vec3(vEyePos.xy, 0.0) : vec3(0.0);
  vec3 rd = uOrthographic != 0 ? vec3(0.0, 0.0, -1.0) : normalize(vEyePos);
  vec3 o = (uInvModelView * vec4(ro, 1.0)).xyz;
  vec3 d = mat3(uInvModelView) * rd;
  float a = dot(d, d);
  float b = dot(o, d);
  float c = dot(o, o) - uSphereRadius * uSphereRadius;
  float disc = b * b - a * c;
  if (disc < 0.0) discard;
  float root = sqrt(disc);
  float t = (-b - root) / a;
  if (t <= 0.0) t = (-b + root) / a;  // the eye is inside the sphere: its far side
  if (t <= 0.0) discard;
  vec3 hit = ro + t * rd;
  vec4 clip = uProjection * vec4(hit, 1.0);
  float ndc_z = clip.z / clip.w;
  if (ndc_z < -1.0 || ndc_z > 1.0) discard;
  gl_FragDepth = ndc_z * 0.5 + 0.5;
  return sp_shade(hit, uNormalMatrix * (o + t * d));
}
#endif

void main() {
#if SP_EXACT_SPHERE
  vec3 I = sp_exact_sphere();
#elif SP_SHADING_PHONG
  vec3 I = sp_shade(vEyePos, vNormal);
#else
  vec3 I = vColor;
#endif
  fragColor = vec4(clamp(I, 0.0, 1.0), uMaterial.diffuse.a);
}
