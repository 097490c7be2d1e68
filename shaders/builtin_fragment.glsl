// Fragment stage of the built-in models: phong evaluates the model per fragment from the
// interpolated (renormalised) normal; gouraud and flat clamp the incoming intensity. An
// exact sphere ray-casts the sphere through the fragment of its proxy box, shades the hit
// point and writes its true depth; `sample` makes that per sample under MSAA, so the
// silhouette is antialiased like a mesh edge.
// With vertex colours or a diffuse texture (SP_SURFACE), phong and the exact sphere
// evaluate the model with this fragment's colours; gouraud and flat add the texel times the
// interpolated diffuse term to the rest. Their alpha counts where the material blends (its
// diffuse alpha below 1); an opaque material writes alpha 1. SP_EXPOSURE scales the
// shaded colour before it is clamped; SP_UNCLAMPED (EXR output, a float target) leaves the
// clamp out.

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

#ifdef SP_DIFFUSE_TEXTURE
uniform sampler2D uDiffuseTexture;
in vec2 vTexCoord;
#endif
#if defined(SP_VERTEX_COLOR) && SP_SHADING_PHONG && !SP_EXACT_SPHERE
in vec4 vVertexColor;
#endif
#if defined(SP_SURFACE) && !SP_EXACT_SPHERE && !SP_SHADING_PHONG
#if SP_SHADING_FLAT
#define SP_PER_VERTEX flat in
#else
#define SP_PER_VERTEX in
#endif
SP_PER_VERTEX float vAlpha;
#ifdef SP_DIFFUSE_TEXTURE
SP_PER_VERTEX vec3 vDiffuse;
#endif
#endif
#ifdef SP_EXPOSURE
uniform float uExposure;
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

#ifdef SP_SURFACE
// The shaded colour of this fragment and its alpha before the material's.
vec3 sp_surface(out float alpha) {
#ifdef SP_DIFFUSE_TEXTURE
  vec4 t = texture(uDiffuseTexture, vTexCoord);
#else
  vec4 t = vec4(1.0);
#endif
#if SP_EXACT_SPHERE || SP_SHADING_PHONG
#if defined(SP_VERTEX_COLOR) && !SP_EXACT_SPHERE
  vec4 c = vVertexColor;
#else
  vec4 c = vec4(1.0);
#endif
  alpha = c.a * t.a;
  sp_ka = uMaterial.ambient * c.rgb;
  sp_kd = uMaterial.diffuse.rgb * c.rgb * t.rgb;
  sp_ks = uMaterial.specular;
  sp_ke = uMaterial.emission;
#if SP_EXACT_SPHERE
  return sp_exact_sphere();
#else
  return sp_shade(vEyePos, vNormal);
#endif
#else
  alpha = vAlpha * t.a;
#ifdef SP_DIFFUSE_TEXTURE
  return vColor + vDiffuse * t.rgb;
#else
  return vColor;
#endif
#endif
}
#endif

void main() {
#ifdef SP_SURFACE
  float a;
  vec3 I = sp_surface(a);
  float alpha = uMaterial.diffuse.a < 1.0 ? uMaterial.diffuse.a * a : 1.0;
#else
#if SP_EXACT_SPHERE
  vec3 I = sp_exact_sphere();
#elif SP_SHADING_PHONG
  vec3 I = sp_shade(vEyePos, vNormal);
#else
  vec3 I = vColor;
#endif
  float alpha = uMaterial.diffuse.a;
#endif
#ifdef SP_EXPOSURE
  I = uExposure > 0.0 ? I * uExposure : vec3(0.0);
#endif
#ifdef SP_UNCLAMPED
  fragColor = vec4(I, alpha);
#else
  fragColor = vec4(clamp(I, 0.0, 1.0), alpha);
#endif
}
