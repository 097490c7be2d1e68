// The modified Phong reflection model of docs/MODEL.md, in eye space. Shared by the
// vertex stage (gouraud, flat) and the fragment stage (phong). Every extreme has the answer
// api/NUMERICS.md gives, identical to the float64 reference (render/src/reference/lighting.hpp).
//
// The uniform path and the compiled-in one (SP_CONST_LIGHTING) give the same bits: the same
// operations in the same order, and the sum of the lights is `precise`, so that the compiler
// neither reassociates nor fuses what it can fold with constants differently from what it
// cannot. (A renderer may draw the same request either way, InlineLighting::automatic.)
#if __VERSION__ >= 400
#define SP_PRECISE precise
#elif defined(GL_ARB_gpu_shader5)
#extension GL_ARB_gpu_shader5 : enable
#define SP_PRECISE precise
#else
#define SP_PRECISE
#endif

struct SpMaterial {
  vec3 ambient;
  vec4 diffuse;
  vec3 specular;
  float shininess;
  vec3 emission;
};

#if SP_NUM_POINT > 0
struct SpPointLight {
  vec3 position;
  vec3 ambient;
  vec3 diffuse;
  vec3 specular;
  vec3 attenuation;
};
#endif

#if SP_NUM_PARALLEL > 0
struct SpParallelLight {
  vec3 direction;  // unit, towards the light
  vec3 ambient;
  vec3 diffuse;
  vec3 specular;
};
#endif

#if SP_NUM_SPOT > 0
struct SpSpotLight {
  vec3 position;
  vec3 axis;  // unit
  float cos_cutoff;
  float exponent;
  vec3 ambient;
  vec3 diffuse;
  vec3 specular;
  vec3 attenuation;
};
#endif

#if SP_CONST_LIGHTING
// The material and the lights compiled in: SP_CONSTANTS declares uMaterial, uGlobalAmbient,
// uPoint, uParallel and uSpot as constants of these types, so the compiler folds every
// product and test of them (render/src/renderer/inline_lighting.cpp).
SP_CONSTANTS
#else
uniform SpMaterial uMaterial;
uniform vec3 uGlobalAmbient;
#if SP_NUM_POINT > 0
uniform SpPointLight uPoint[SP_NUM_POINT];
#endif
#if SP_NUM_PARALLEL > 0
uniform SpParallelLight uParallel[SP_NUM_PARALLEL];
#endif
#if SP_NUM_SPOT > 0
uniform SpSpotLight uSpot[SP_NUM_SPOT];
#endif
#endif

// The surface colours the model reads: the material's, or with vertex colours or a diffuse
// texture (SP_SURFACE) the per-vertex or per-fragment ones the stage writes into sp_ka,
// sp_kd, sp_ks and sp_ke before it calls sp_shade.
#if defined(SP_VERTEX_COLOR) || defined(SP_DIFFUSE_TEXTURE)
#define SP_SURFACE 1
vec3 sp_ka, sp_kd, sp_ks, sp_ke;
#define SP_KA sp_ka
#define SP_KD sp_kd
#define SP_KS sp_ks
#define SP_KE sp_ke
#else
#define SP_KA uMaterial.ambient
#define SP_KD uMaterial.diffuse.rgb
#define SP_KS uMaterial.specular
#define SP_KE uMaterial.emission
#endif

// y^e for a whole e in [1, 2047] by repeated squaring, one bit of e a step. Compiled in, e is
// a constant: every test folds, and what is left is at most 20 multiplications where
// llvmpipe's pow is exp2(e log2 y), two polynomials. (Written out: Mesa does not unroll it as
// a loop.) With uniforms the tests run, for the same bits. The relative error stays under
// e * 2^-24, 6e-5 at e = 1024.
float sp_ipow(float y, int e) {
  float r = (e & 1) != 0 ? y : 1.0;
#define SP_IPOW_STEP(bit) \
  y *= y;                 \
  if ((e & bit) != 0) r *= y;
  SP_IPOW_STEP(2)
  SP_IPOW_STEP(4)
  SP_IPOW_STEP(8)
  SP_IPOW_STEP(16)
  SP_IPOW_STEP(32)
  SP_IPOW_STEP(64)
  SP_IPOW_STEP(128)
  SP_IPOW_STEP(256)
  SP_IPOW_STEP(512)
  SP_IPOW_STEP(1024)
#undef SP_IPOW_STEP
  return r;
}

// x^e with 0^0 = 1 exactly: pow(0, 0) is undefined in GLSL (llvmpipe gives 0 at run time
// and 1 when constant-folded), so it is never evaluated. Bases are cosines: a rounding
// excess over 1 is clamped so that a huge exponent cannot blow it up.
float sp_powz(float x, float e) {
  if (e == 0.0) return 1.0;
  if (x <= 0.0) return 0.0;
  if (e == floor(e) && e >= 1.0 && e <= 2047.0) return sp_ipow(min(x, 1.0), int(e));
  return pow(min(x, 1.0), e);
}

// length(v) without squaring past float's range: scaled by the largest component first.
float sp_length(vec3 v) {
  float m = max(max(abs(v.x), abs(v.y)), abs(v.z));
  return m > 0.0 ? m * length(v / m) : 0.0;
}

// Diffuse + specular of one light, before spot and attenuation.
vec3 sp_direct(vec3 N, vec3 V, vec3 L, vec3 Ld, vec3 Ls) {
  float ndotl = dot(N, L);
  if (!(ndotl > 0.0)) return vec3(0.0);  // nothing on the unlit side (and no 0 * inf)
  vec3 c = SP_KD * (Ld * ndotl);
#if SP_SPECULAR
  if (ndotl > 0.0) {
#if SP_REFLECTION_BLINN
    vec3 h = L + V;
    float hlen = length(h);  // L and V are unit: |h| <= 2, nothing to rescale (sp_length)
    if (hlen > 1e-6)  // L = -V leaves H undefined: the documented limit is no highlight
      c += SP_KS * Ls * sp_powz(max(dot(N, h) / hlen, 0.0), uMaterial.shininess);
#else
    vec3 r = 2.0 * ndotl * N - L;
    c += SP_KS * Ls * sp_powz(max(dot(r, V), 0.0), uMaterial.shininess);
#endif
  }
#endif
  return c;
}

// Direction to a positional light and its distance; a light on the surface point itself
// (relative to the distance from the eye, so the rule is scale-invariant) shines along N.
#if SP_BOUNDED_RANGE
// SP_BOUNDED_RANGE (per-fragment shading only): the renderer has found the view volume
// between 1e-6 and 1e12 from the eye and every positional light within 1e12 of it
// (bounded_range, render/src/scene/frame.hpp), and sp_shade clamps p to 1e13. No square
// below can overflow, and none that decides the answer underflows (a light farther than
// 1e-6 |p| >= 1e-12 from the point), so the plain lengths give the scaled ones' answers
// without their divisions.
vec3 sp_to_light(vec3 P, vec3 p, vec3 N, out float d) {
  vec3 lv = P - p;
  d = length(lv);
  if (d <= 1e-6 * length(p)) {
    d = 0.0;
    return N;
  }
  return lv * (1.0 / d);
}
#else
vec3 sp_to_light(vec3 P, vec3 p, vec3 N, out float d) {
  vec3 lv = P - p;
  float m = max(max(abs(lv.x), abs(lv.y)), abs(lv.z));
  vec3 u = m > 0.0 ? lv / m : lv;
  float lu = length(u);
  d = m * lu;
  if (d <= 1e-6 * sp_length(p)) {
    d = 0.0;
    return N;
  }
  return u / lu;
}
#endif

// 1 / (c0 + c1 d + c2 d^2), saturating at 1e30 where the denominator vanishes.
float sp_attenuation(vec3 c, float d) { return 1.0 / max(c.x + c.y * d + c.z * d * d, 1e-30); }

vec3 sp_shade(vec3 p, vec3 n) {
#if SP_BOUNDED_RANGE
  // Under MSAA a pixel whose centre its triangle misses extrapolates the position, which can
  // then lie anywhere on the pixel's ray: it is clamped to 1e13 a component, within
  // sp_to_light's range (a position within the view volume is left as it is), and one that
  // comes out at the eye (within 1e-19 of it) looks along -z as below.
  p = clamp(p, vec3(-1e13), vec3(1e13));
  vec3 V = dot(p, p) > 0.0 ? normalize(-p) : vec3(0.0, 0.0, 1.0);
  // Unit mesh normals through a normal matrix whose least singular value is at least 1e-6:
  // |n| <= 3, and only a cancelling interpolation makes it shorter than 1e-6, where its
  // direction is rounding noise. Below 1e-18 it counts as degenerate.
  float nlen = length(n);
  vec3 N = nlen > 1e-18 ? n * (1.0 / nlen) : V;
#else
  float pm = max(max(abs(p.x), abs(p.y)), abs(p.z));
  vec3 V = pm > 0.0 ? normalize(-p / pm) : vec3(0.0, 0.0, 1.0);
  float nlen = sp_length(n);
  vec3 N = nlen > 1e-20 ? n / nlen : V;  // a degenerate normal faces the viewer
#endif
  SP_PRECISE vec3 I = SP_KE + SP_KA * uGlobalAmbient;
#if SP_NUM_POINT > 0
  for (int i = 0; i < SP_NUM_POINT; ++i) {
    float d;
    vec3 L = sp_to_light(uPoint[i].position, p, N, d);
    I += SP_KA * uPoint[i].ambient;
    I += sp_attenuation(uPoint[i].attenuation, d) *
         sp_direct(N, V, L, uPoint[i].diffuse, uPoint[i].specular);
  }
#endif
#if SP_NUM_PARALLEL > 0
  for (int i = 0; i < SP_NUM_PARALLEL; ++i) {
    I += SP_KA * uParallel[i].ambient;
    I += sp_direct(N, V, uParallel[i].direction, uParallel[i].diffuse, uParallel[i].specular);
  }
#endif
#if SP_NUM_SPOT > 0
  for (int i = 0; i < SP_NUM_SPOT; ++i) {
    float d;
    vec3 L = sp_to_light(uSpot[i].position, p, N, d);
    I += SP_KA * uSpot[i].ambient;
    float cos_phi = dot(-L, uSpot[i].axis);
    float spot = cos_phi >= uSpot[i].cos_cutoff ? sp_powz(max(cos_phi, 0.0), uSpot[i].exponent)
                                                : 0.0;
    // (spot * att) first: both finite, so a zero factor can never meet an infinity.
    float w = spot * sp_attenuation(uSpot[i].attenuation, d);
    if (w > 0.0) I += w * sp_direct(N, V, L, uSpot[i].diffuse, uSpot[i].specular);
  }
#endif
  return I;
}
