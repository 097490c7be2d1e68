// Fragment stage of the built-in models: phong evaluates the model per fragment from the
// interpolated (renormalised) normal; gouraud and flat clamp the incoming intensity.

#if SP_SHADING_PHONG
in vec3 vEyePos;
in vec3 vNormal;
#elif SP_SHADING_GOURAUD
in vec3 vColor;
#else
flat in vec3 vColor;
#endif

out vec4 fragColor;

void main() {
#if SP_SHADING_PHONG
  vec3 I = sp_shade(vEyePos, vNormal);
#else
  vec3 I = vColor;
#endif
  fragColor = vec4(clamp(I, 0.0, 1.0), uMaterial.diffuse.a);
}
