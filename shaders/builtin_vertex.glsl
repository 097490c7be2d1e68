// Vertex stage of the built-in models. phong passes eye-space position and normal on;
// gouraud evaluates the model per vertex; flat evaluates it at the triangle's centroid with
// its face normal (both carried by every vertex of the triangle) and passes it flat.

layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec3 aCentroid;

uniform mat4 uModelView;
uniform mat4 uProjection;
uniform mat3 uNormalMatrix;

#if SP_EXACT_SPHERE
sample out vec3 vEyePos;  // Mesa wants the qualifier on both sides
#elif SP_SHADING_PHONG
out vec3 vEyePos;
out vec3 vNormal;
#elif SP_SHADING_GOURAUD
out vec3 vColor;
#else
flat out vec3 vColor;
#endif

void main() {
  vec4 eye = uModelView * vec4(aPos, 1.0);
  gl_Position = uProjection * eye;
#if SP_EXACT_SPHERE
  vEyePos = eye.xyz;
#elif SP_SHADING_PHONG
  vEyePos = eye.xyz;
  vNormal = uNormalMatrix * aNormal;
#elif SP_SHADING_GOURAUD
  // Capped so interpolation never meets an infinity (anything above 1 clamps to 1 anyway).
  vColor = min(sp_shade(eye.xyz, uNormalMatrix * aNormal), vec3(1e30));
#else
  vColor = min(sp_shade((uModelView * vec4(aCentroid, 1.0)).xyz, uNormalMatrix * aNormal),
               vec3(1e30));
#endif
}
