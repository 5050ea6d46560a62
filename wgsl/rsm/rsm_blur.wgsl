// Geometry-aware blur after the interleaved gather: each cell averages the 4×4 cells around it
// (one of each of the 16 pattern rotations), keeping only those on similar geometry (the same
// normal and distance criteria as the interpolation), so the interleave's pattern averages out
// without blurring light across edges.
// Near a crease the 4×4 window loses whole classes (a cell by a wall–floor corner keeps as few
// as 1 of its 4 rows), and the mean of what is left carries those classes' sampling error: streaks
// and the 4×4 pattern along corners and block bases (issue #14). A class the 4×4 window does
// not keep is taken as the mean of its kept cells in the 6×6 window around (up to 3 more of
// each), and the classes are averaged with equal weights; where all 16 are kept this is the 4×4
// mean. Measured (tools/contacts.py, Cornell box 96²; relMSE less the reference's noise within
// 4 px of a crease): ISM 0.0086 → 0.0082, VSGL with ISM visibility 0.0078 → 0.0072 (an 8×8
// window: 0.0081, 0.0072, but each ISM lookup that flips spreads to more pixels). Averaging all
// cells of every class in an 8×8 window wherever one is rejected (ISM 0.0070) blurs the light's
// gradient: the Cornell box's VSGL+ISM relMSE at 64×48 rose 0.0113 → 0.0121.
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
  var near: array<vec3<f32>, 16>;    // per class: its one cell in the 4×4 window, if kept
  var near_kept: array<bool, 16>;
  var far: array<vec3<f32>, 16>;     // ... and its kept cells in the rest of the 6×6 window
  var far_count: array<f32, 16>;
  for (var dy = -3; dy < 3; dy++) {
    for (var dx = -3; dx < 3; dx++) {
      let c = cell + vec2<i32>(dx, dy);
      if (any(c < vec2<i32>(0)) || any(c >= size)) {
        continue;
      }
      let q = low_res_pixel(c, k, screen);
      let pq = textureLoad(gbuffer_position, q, 0);
      let nq = textureLoad(gbuffer_normal, q, 0).xyz;
      if (pq.w > 0.0 && dot(n, nq) >= params.normal_cos && abs(dot(n, pq.xyz - p.xyz)) <= max_dist) {
        let cls = (c.y & 3) * 4 + (c.x & 3);
        let l = textureLoad(indirect_in, c, 0).rgb;
        if (all(vec2<i32>(dx, dy) >= vec2<i32>(-2)) && all(vec2<i32>(dx, dy) < vec2<i32>(2))) {
          near[cls] = l;
          near_kept[cls] = true;
        } else {
          far[cls] += l;
          far_count[cls] += 1.0;
        }
      }
    }
  }
  var sum = vec3<f32>(0.0);
  var count = 0.0;
  for (var i = 0; i < 16; i++) {
    if (near_kept[i]) {
      sum += near[i];
      count += 1.0;
    } else if (far_count[i] > 0.0) {
      sum += far[i] / far_count[i];
      count += 1.0;
    }
  }
  textureStore(indirect_out, cell, vec4<f32>(sum / max(count, 1.0), 1.0));
}
