// RSM gather (Dachsbacher & Stamminger 2005): indirect light at each shaded pixel from the RSM's
// VPLs, either from every texel (`gather_full`, the method's convergence limit) or from N
// samples of the polar pattern around the pixel's projection into the RSM (`gather_sampled`,
// at full or low resolution), and `refine`: the sampled gather at the pixels that screen-space
// interpolation listed as not interpolable (rsm_interpolate.wgsl), dispatched indirectly.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/rsm_gather_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: GatherParams;
@group(0) @binding(2) var<storage, read> pattern: array<vec4<f32>>;  // ξ1, ξ2, weight, 0
@group(0) @binding(3) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(4) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(5) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(6) var rsm_position: texture_2d<f32>;
@group(0) @binding(7) var rsm_normal: texture_2d<f32>;
@group(0) @binding(8) var rsm_flux: texture_2d<f32>;
@group(0) @binding(9) var indirect_out: texture_storage_2d<rgba32float, write>;
// refine only: [count, dispatch x, y, z, packed pixels (x | y << 16)...]
@group(1) @binding(0) var<storage, read> refine_list: array<u32>;

const TWO_PI: f32 = 6.28318530717959;

fn guard() -> VplGuard {
  return VplGuard(params.vpl_offset, params.vpl_clamp);
}

fn shaded_pixel(gid: vec2<u32>) -> vec2<i32> {
  return low_res_pixel(vec2<i32>(gid), i32(params.low_factor), vec2<i32>(frame.screen.xy));
}

// A 4×4 ordered-dither index: neighbouring pixels get 16 different rotations of the pattern.
fn interleave_rotation(px: vec2<i32>) -> f32 {
  let b = array<f32, 16>(0.0, 8.0, 2.0, 10.0, 12.0, 4.0, 14.0, 6.0,
                         3.0, 11.0, 1.0, 9.0, 15.0, 7.0, 13.0, 5.0);
  return b[(px.y & 3) * 4 + (px.x & 3)] / 16.0;
}

fn gather_pattern(s: Surface, v: vec3<f32>, rotation: f32) -> vec3<f32> {
  let size = vec2<i32>(textureDimensions(rsm_position));
  let centre = rsm_coords(frame, s.position);  // the centre of the pattern
  let g = guard();
  var sum = vec3<f32>(0.0);
  // the bound in a let: llvmpipe reloads a storage-buffer bound on every iteration
  // (tools/roofline.py, loop_bound_load: ~15 ns per iteration)
  let samples = params.samples;
  for (var i = 0u; i < samples; i++) {
    let smp = pattern[i];
    let angle = TWO_PI * (smp.y + rotation);
    // smp.x is ξ1 scaled by r_max in texels (vsgl_wgpu/methods/rsm/rsm_gather.py)
    let texel = vec2<i32>(floor(centre + smp.x * vec2<f32>(sin(angle), cos(angle))));
    if (any(texel < vec2<i32>(0)) || any(texel >= size)) {
      continue;
    }
    let vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, texel, frame);
    if (vpl.covered) {
      sum += smp.z * vpl_radiance(vpl, light_dir_at(frame, vpl.position), s, v, g);
    }
  }
  return sum;
}

// VPL `texel` of the full gather (nothing past the map's right edge).
fn full_vpl(texel: vec2<i32>, size: vec2<i32>, s: Surface, v: vec3<f32>, g: VplGuard) -> vec3<f32> {
  if (texel.x >= size.x) {
    return vec3<f32>(0.0);
  }
  let vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, texel, frame);
  return select(vec3<f32>(0.0), vpl_radiance(vpl, light_dir_at(frame, vpl.position), s, v, g), vpl.covered);
}

// Indirect radiance of full-resolution pixel px; `cell` picks the pattern's rotation.
fn shade(px: vec2<i32>, cell: vec2<i32>, full: bool, rotate: bool) -> vec3<f32> {
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  var radiance = vec3<f32>(0.0);
  if (s.covered) {
    let v = normalize(frame.eye.xyz - s.position);
    if (full) {
      let size = vec2<i32>(textureDimensions(rsm_position));
      let g = guard();
      // four VPLs per iteration: lavapipe ends every loop of an invocation after 65535
      // iterations in total (Gpu.loop_cap), and R + R²/4 stays below that up to R = 256
      for (var ty = 0; ty < size.y; ty++) {
        for (var tx = 0; tx < size.x; tx += 4) {
          radiance += full_vpl(vec2<i32>(tx, ty), size, s, v, g)
                    + full_vpl(vec2<i32>(tx + 1, ty), size, s, v, g)
                    + full_vpl(vec2<i32>(tx + 2, ty), size, s, v, g)
                    + full_vpl(vec2<i32>(tx + 3, ty), size, s, v, g);
        }
      }
    } else {
      let rotation = select(0.0, interleave_rotation(cell), rotate);
      radiance = gather_pattern(s, v, rotation);
    }
  }
  return radiance;
}

@compute @workgroup_size(8, 8)
fn gather_full(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (any(gid.xy >= textureDimensions(indirect_out))) {
    return;
  }
  let cell = vec2<i32>(gid.xy);
  let radiance = shade(shaded_pixel(gid.xy), cell, true, false);
  textureStore(indirect_out, cell, vec4<f32>(radiance, 1.0));
}

@compute @workgroup_size(8, 8)
fn gather_sampled(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (any(gid.xy >= textureDimensions(indirect_out))) {
    return;
  }
  let cell = vec2<i32>(gid.xy);
  let radiance = shade(shaded_pixel(gid.xy), cell, false, params.rotate != 0u);
  textureStore(indirect_out, cell, vec4<f32>(radiance, 1.0));
}

// Refined pixels use the fixed pattern: they are too sparse for the interleave's blur.
@compute @workgroup_size(64)
fn refine(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x >= refine_list[0]) {
    return;
  }
  let packed = refine_list[4u + gid.x];
  let px = vec2<i32>(i32(packed & 0xffffu), i32(packed >> 16u));
  textureStore(indirect_out, px, vec4<f32>(shade(px, px, false, false), 1.0));
}
