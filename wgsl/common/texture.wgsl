// Albedo textures read by hand from the `surface` storage buffer (vsgl_wgpu/scene/textures.py
// explains why not texture bindings, and the layout: per texture its mip levels one after the
// other, RGBA8 sRGB texels, repeat wrap). The including shader declares
//   var<storage, read> surface: array<u32>;
// Filters: bilinear within a level, linear between levels (trilinear), in linear light. The
// fragment passes pick the level from the UV derivatives (texture_lod); the reference, whose
// jittered samples integrate the pixel themselves, reads level 0 like Mitsuba's bitmap.
#include "common/brdf.wgsl"

// Whether the scene has any texture (set per pipeline: GpuScene.constants). llvmpipe (lavapipe)
// runs both sides of an `if` under an execution mask, so without it an untextured scene paid for
// the filter in every fragment (G-buffer 3×, RSM 3-4× slower, measured); false folds it away.
override textured: bool = true;

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
  return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

fn tex_texel(base: u32, size: vec2<i32>, p: vec2<i32>) -> vec3<f32> {
  let q = ((p % size) + size) % size;  // repeat; WGSL's % keeps the dividend's sign
  let word = surface[base + u32(q.y * size.x + q.x)];
  return srgb_to_linear(unpack4x8unorm(word).rgb);
}

fn tex_bilinear(base: u32, size: vec2<i32>, uv: vec2<f32>) -> vec3<f32> {
  // texel centres at (i + 0.5) / size; fract first keeps huge UVs precise
  let st = fract(uv) * vec2<f32>(size) - 0.5;
  let i0 = vec2<i32>(floor(st));
  let f = st - floor(st);
  let a = mix(tex_texel(base, size, i0), tex_texel(base, size, i0 + vec2<i32>(1, 0)), f.x);
  let b = mix(tex_texel(base, size, i0 + vec2<i32>(0, 1)), tex_texel(base, size, i0 + vec2<i32>(1, 1)), f.x);
  return mix(a, b, f.y);
}

// The mip level whose texels match the pixel's footprint in the texture (isotropic: the
// longer of the two screen axes), from the UV derivatives.
fn texture_lod(m: Material, duv_dx: vec2<f32>, duv_dy: vec2<f32>) -> f32 {
  let size = vec2<f32>(f32(m.tex_width), f32(m.tex_height));
  let rho = max(length(duv_dx * size), length(duv_dy * size));
  return log2(max(rho, 1e-8));
}

// The material's albedo at uv: the constant times the texture filtered at level `lod`.
fn albedo_at(m: Material, uv: vec2<f32>, lod: f32) -> vec3<f32> {
  if (!textured || m.tex_width == 0u) {
    return m.albedo;
  }
  let top = u32(floor(log2(f32(max(m.tex_width, m.tex_height)))));  // the 1×1 level
  let l = clamp(lod, 0.0, f32(top));
  let l0 = u32(floor(l));
  let t = l - f32(l0);
  var base = m.tex_offset;
  var size = vec2<i32>(i32(m.tex_width), i32(m.tex_height));
  for (var k = 0u; k < l0; k++) {
    base += u32(size.x * size.y);
    size = max(size / 2, vec2<i32>(1));
  }
  var c = tex_bilinear(base, size, uv);
  if (t > 0.0 && l0 < top) {
    let next = max(size / 2, vec2<i32>(1));
    c = mix(c, tex_bilinear(base + u32(size.x * size.y), next, uv), t);
  }
  return m.albedo * c;
}
