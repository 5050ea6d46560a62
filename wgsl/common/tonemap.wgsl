// Display transforms for people's pictures (never for the float images, which stay linear).
// The same formulas, constant for constant, are in vsgl_wgpu/apps/tonemap.py (numpy, for PNG
// files); tests/test_tonemap.py checks that both agree on a ramp.
//
//   TONEMAP_CLAMP: clamp to [0, 1] (lit faces burn out to white at high exposure).
//   TONEMAP_ACES:  Stephen Hill's fit of the ACES RRT + sRGB ODT (BakingLab, ACES.hlsl, 2016):
//                  sRGB → ACES AP1-ish input matrix, a rational curve, output matrix.
//   TONEMAP_AGX:   Troy Sobotka's AgX base look through Benjamin Wrensch's "Minimal AgX
//                  implementation" (iolite engine blog, 2023): inset matrix, log2 encoding over
//                  [−12.47, 4.03] EV, a 6th-order polynomial fit of the sigmoid, outset matrix and
//                  the 2.2 display EOTF back to linear.
// Every operator returns linear display values in [0, 1]; srgb_encode then applies the sRGB
// transfer function (or the target's -srgb format does).

const TONEMAP_CLAMP: u32 = 0u;
const TONEMAP_ACES: u32 = 1u;
const TONEMAP_AGX: u32 = 2u;

fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
  let lo = c * 12.92;
  let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
  return select(hi, lo, c <= vec3<f32>(0.0031308));
}

// WGSL's `v * M` is dot(v, column i) per component i: the columns below are Hill's HLSL rows,
// so `v * ACES_IN` is his mul(ACESInputMat, v).
const ACES_IN = mat3x3<f32>(vec3<f32>(0.59719, 0.35458, 0.04823),
                            vec3<f32>(0.07600, 0.90834, 0.01566),
                            vec3<f32>(0.02840, 0.13383, 0.83777));
const ACES_OUT = mat3x3<f32>(vec3<f32>(1.60475, -0.53108, -0.07367),
                             vec3<f32>(-0.10208, 1.10813, -0.00605),
                             vec3<f32>(-0.00327, -0.07276, 1.07602));

fn tonemap_aces(c: vec3<f32>) -> vec3<f32> {
  let v = c * ACES_IN;
  let a = v * (v + 0.0245786) - 0.000090537;
  let b = v * (0.983729 * v + 0.4329510) + 0.238081;
  return clamp((a / b) * ACES_OUT, vec3<f32>(0.0), vec3<f32>(1.0));
}

// Wrensch's GLSL mat3(...) constructors are column-major, as WGSL's: M * v as written there.
const AGX_IN = mat3x3<f32>(vec3<f32>(0.842479062253094, 0.0423282422610123, 0.0423756549057051),
                           vec3<f32>(0.0784335999999992, 0.878468636469772, 0.0784336),
                           vec3<f32>(0.0792237451477643, 0.0791661274605434, 0.879142973793104));
const AGX_OUT = mat3x3<f32>(vec3<f32>(1.19687900512017, -0.0528968517574562, -0.0529716355144438),
                            vec3<f32>(-0.0980208811401368, 1.15190312990417, -0.0980434501171241),
                            vec3<f32>(-0.0990297440797205, -0.0989611768448433, 1.15107367264116));
const AGX_MIN_EV: f32 = -12.47393;
const AGX_MAX_EV: f32 = 4.026069;

fn tonemap_agx(c: vec3<f32>) -> vec3<f32> {
  // log2(0) is −inf: floor the input where the clamp to MIN_EV would put it anyway
  let v = AGX_IN * max(c, vec3<f32>(1e-10));
  let x = (clamp(log2(v), vec3<f32>(AGX_MIN_EV), vec3<f32>(AGX_MAX_EV)) - AGX_MIN_EV)
          / (AGX_MAX_EV - AGX_MIN_EV);
  let x2 = x * x;
  let x4 = x2 * x2;
  let s = 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2
          + 0.1191 * x - 0.00232;
  return clamp(pow(max(AGX_OUT * s, vec3<f32>(0.0)), vec3<f32>(2.2)), vec3<f32>(0.0),
               vec3<f32>(1.0));
}

// Linear radiance × exposure → linear display values in [0, 1].
fn tone_map(c: vec3<f32>, op: u32) -> vec3<f32> {
  let x = max(c, vec3<f32>(0.0));
  if (op == TONEMAP_ACES) {
    return tonemap_aces(x);
  }
  if (op == TONEMAP_AGX) {
    return tonemap_agx(x);
  }
  return clamp(x, vec3<f32>(0.0), vec3<f32>(1.0));
}
