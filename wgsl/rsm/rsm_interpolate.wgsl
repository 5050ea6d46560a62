// Screen-space interpolation of the low-resolution gather (Dachsbacher & Stamminger 2005, §4):
// each pixel looks at the 4 low-res samples around it; a sample is suitable if its normal is
// similar and it lies close to the pixel's tangent plane. With ≥ 3 suitable, their bilinear weights (renormalised)
// interpolate; otherwise the pixel is appended to the refine list for a full evaluation.
#include "common/frame.wgsl"
#include "common/rsm_gather_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: GatherParams;
@group(0) @binding(2) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(4) var indirect_low: texture_2d<f32>;
@group(0) @binding(5) var indirect_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(6) var refined_out: texture_storage_2d<rgba8unorm, write>;  // debug: 1 = refined
// [count, dispatch x, y, z, packed pixels...]; cleared to zeros before the pass
@group(0) @binding(7) var<storage, read_write> refine_list: array<atomic<u32>>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let screen = vec2<i32>(frame.screen.xy);
  let px = vec2<i32>(gid.xy);
  if (any(px >= screen)) {
    return;
  }
  let p = textureLoad(gbuffer_position, px, 0);
  if (p.w == 0.0) {
    textureStore(indirect_out, px, vec4<f32>(0.0, 0.0, 0.0, 1.0));
    textureStore(refined_out, px, vec4<f32>(0.0));
    return;
  }
  let n = textureLoad(gbuffer_normal, px, 0).xyz;
  let k = i32(params.low_factor);
  let low_size = vec2<i32>(textureDimensions(indirect_low));
  // position in low-res sample units (sample ij sits at pixel ij·k + k/2)
  let u = (vec2<f32>(px) - f32(k / 2)) / f32(k);
  let base = vec2<i32>(floor(u));
  let t = u - vec2<f32>(base);
  // a sample is close if it lies within `distance_rel` × the world size of k pixels of this
  // pixel's tangent plane (distance along the normal: a foreshortened floor stays one surface)
  let pixel_angle = 2.0 * length(frame.cam_up.xyz) / frame.screen.y;
  let max_dist = params.distance_rel * distance(frame.eye.xyz, p.xyz) * pixel_angle * f32(k);
  var sum = vec3<f32>(0.0);
  var weight = 0.0;
  var suitable = 0;
  for (var c = 0; c < 4; c++) {
    let o = vec2<i32>(c & 1, c >> 1u);
    let ij = clamp(base + o, vec2<i32>(0), low_size - vec2<i32>(1));
    let q = low_res_pixel(ij, k, screen);
    let pq = textureLoad(gbuffer_position, q, 0);
    let nq = textureLoad(gbuffer_normal, q, 0).xyz;
    if (pq.w > 0.0 && dot(n, nq) >= params.normal_cos && abs(dot(n, pq.xyz - p.xyz)) <= max_dist) {
      let w = select(1.0 - t.x, t.x, o.x == 1) * select(1.0 - t.y, t.y, o.y == 1);
      sum += max(w, 1e-4) * textureLoad(indirect_low, ij, 0).rgb;
      weight += max(w, 1e-4);
      suitable += 1;
    }
  }
  if (suitable >= 3) {
    textureStore(indirect_out, px, vec4<f32>(sum / weight, 1.0));
    textureStore(refined_out, px, vec4<f32>(0.0));
  } else {
    let slot = atomicAdd(&refine_list[0], 1u);
    atomicStore(&refine_list[4u + slot], u32(px.x) | (u32(px.y) << 16u));
    atomicMax(&refine_list[1], slot / 64u + 1u);  // workgroups of the refine dispatch
    atomicMax(&refine_list[2], 1u);
    atomicMax(&refine_list[3], 1u);
    textureStore(refined_out, px, vec4<f32>(1.0));
  }
}
