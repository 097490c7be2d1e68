// Vertex stage of the built-in models. phong passes eye-space position and normal on;
// gouraud evaluates the model per vertex; flat evaluates it at the primitive's centroid with
// its normal (both carried by every vertex of the primitive) and passes it flat.
// Vertex colours (SP_VERTEX_COLOR) modulate the material's ambient and diffuse colours:
// phong passes them on, gouraud and flat evaluate the model with them. A diffuse texture
// (SP_DIFFUSE_TEXTURE) is sampled per fragment, so gouraud and flat pass the diffuse term
// apart from the rest for the texel to multiply (sp_surface_shade).

layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec3 aCentroid;
#ifdef SP_VERTEX_COLOR
layout(location = 3) in vec4 aColor;
#endif
#ifdef SP_DIFFUSE_TEXTURE
layout(location = 4) in vec2 aTexCoord;
uniform mat3 uTexTransform;
out vec2 vTexCoord;
#endif

uniform mat4 uModelView;
uniform mat4 uProjection;
uniform mat3 uNormalMatrix;

#if SP_EXACT_SPHERE
sample out vec3 vEyePos;  // Mesa wants the qualifier on both sides
#elif SP_SHADING_PHONG
out vec3 vEyePos;
out vec3 vNormal;
#ifdef SP_VERTEX_COLOR
out vec4 vVertexColor;
#endif
#elif SP_SHADING_GOURAUD
out vec3 vColor;
#else
flat out vec3 vColor;
#endif

#if defined(SP_SURFACE) && !SP_EXACT_SPHERE && !SP_SHADING_PHONG
#if SP_SHADING_FLAT
#define SP_PER_VERTEX flat out
#else
#define SP_PER_VERTEX out
#endif
SP_PER_VERTEX float vAlpha;  // the vertex colour's alpha
#ifdef SP_DIFFUSE_TEXTURE
SP_PER_VERTEX vec3 vDiffuse;  // the diffuse term, which the texel multiplies per fragment
#endif

// The model at a vertex with its colour; with a texture, the diffuse term goes to vDiffuse
// and the rest (emission, ambient, specular) is returned. Capped like vColor.
vec3 sp_surface_shade(vec3 p, vec3 n) {
#ifdef SP_VERTEX_COLOR
  vec4 c = aColor;
#else
  vec4 c = vec4(1.0);
#endif
  vAlpha = c.a;
  sp_ka = uMaterial.ambient * c.rgb;
  sp_kd = uMaterial.diffuse.rgb * c.rgb;
  sp_ks = uMaterial.specular;
  sp_ke = uMaterial.emission;
#ifdef SP_DIFFUSE_TEXTURE
  vec3 kd = sp_kd;
  sp_kd = vec3(0.0);
  vec3 rest = sp_shade(p, n);
  sp_ka = vec3(0.0);
  sp_ks = vec3(0.0);
  sp_ke = vec3(0.0);
  sp_kd = kd;
  vDiffuse = min(sp_shade(p, n), vec3(1e30));
  return min(rest, vec3(1e30));
#else
  return min(sp_shade(p, n), vec3(1e30));
#endif
}
#endif

void main() {
  vec4 eye = uModelView * vec4(aPos, 1.0);
  gl_Position = uProjection * eye;
#ifdef SP_DIFFUSE_TEXTURE
  vTexCoord = (uTexTransform * vec3(aTexCoord, 1.0)).xy;
#endif
#if SP_EXACT_SPHERE
  vEyePos = eye.xyz;
#elif SP_SHADING_PHONG
  vEyePos = eye.xyz;
  vNormal = uNormalMatrix * aNormal;
#ifdef SP_VERTEX_COLOR
  vVertexColor = aColor;
#endif
#elif SP_SHADING_GOURAUD
#ifdef SP_SURFACE
  vColor = sp_surface_shade(eye.xyz, uNormalMatrix * aNormal);
#else
  // Capped so interpolation never meets an infinity (anything above 1 clamps to 1 anyway).
  vColor = min(sp_shade(eye.xyz, uNormalMatrix * aNormal), vec3(1e30));
#endif
#else
#ifdef SP_SURFACE
  vColor = sp_surface_shade((uModelView * vec4(aCentroid, 1.0)).xyz, uNormalMatrix * aNormal);
#else
  vColor = min(sp_shade((uModelView * vec4(aCentroid, 1.0)).xyz, uNormalMatrix * aNormal),
               vec3(1e30));
#endif
#endif
}
