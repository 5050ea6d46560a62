// Geometry-aware blur after the interleaved gather: each cell averages the 4×4 cells around it
// (one of each of the 16 pattern rotations), keeping only those on similar geometry (the same
// normal and distance criteria as the interpolation), so the interleave's pattern averages out
// without blurring light across edges.
#include "common/frame.wgsl"
#include "common/rsm_gather_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: GatherParams;
@group(0) @binding(2) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(4) var indirect_in: texture_2d<f32>;
@group(0) @binding(5) var indirect_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = vec2<i32>(textureDimensions(indirect_out));
  let cell = vec2<i32>(gid.xy);
  if (any(cell >= size)) {
    return;
  }
  let screen = vec2<i32>(frame.screen.xy);
  let k = i32(params.low_factor);
  let px = low_res_pixel(cell, k, screen);
  let p = textureLoad(gbuffer_position, px, 0);
  if (p.w == 0.0) {
    textureStore(indirect_out, cell, vec4<f32>(0.0, 0.0, 0.0, 1.0));
    return;
  }
  let n = textureLoad(gbuffer_normal, px, 0).xyz;
  let pixel_angle = 2.0 * length(frame.cam_up.xyz) / frame.screen.y;
  let max_dist = params.distance_rel * distance(frame.eye.xyz, p.xyz) * pixel_angle * f32(k);
  var sum = vec3<f32>(0.0);
  var count = 0.0;
  for (var dy = -2; dy < 2; dy++) {
    for (var dx = -2; dx < 2; dx++) {
      let c = cell + vec2<i32>(dx, dy);
      if (any(c < vec2<i32>(0)) || any(c >= size)) {
        continue;
      }
      let q = low_res_pixel(c, k, screen);
      let pq = textureLoad(gbuffer_position, q, 0);
      let nq = textureLoad(gbuffer_normal, q, 0).xyz;
      if (pq.w > 0.0 && dot(n, nq) >= params.normal_cos && abs(dot(n, pq.xyz - p.xyz)) <= max_dist) {
        sum += textureLoad(indirect_in, c, 0).rgb;
        count += 1.0;
      }
    }
  }
  textureStore(indirect_out, cell, vec4<f32>(sum / max(count, 1.0), 1.0));
}
