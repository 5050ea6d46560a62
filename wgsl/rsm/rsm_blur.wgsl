// Geometry-aware blurs after an interleaved gather: each cell averages the cells around it, one
// class (pattern rotation, or subset of VPLs or VSGLs) at a time, keeping only those on similar
// geometry (the same normal and distance criteria as the interpolation), so the interleave's
// pattern averages out without blurring light across edges. Two reconstructions of the 16
// classes' sub-images (each every 4th cell in both axes), then averaged with equal weights:
//
// `box` (RSM's rotated pattern): each class's one cell in the 4×4 window, i.e. each sub-image
// taken at its nearest cell. Near a crease the 4×4 window loses whole classes (a cell by a
// wall–floor corner keeps as few as 1 of its 4 rows), and the mean of what is left carries those
// classes' sampling error: streaks and the 4×4 pattern along corners and block bases (issue
// #14). A class the 4×4 window does not keep is taken as the mean of its kept cells in the 6×6
// window around (up to 3 more of each). Measured (tools/contacts.py, Cornell box 96²; relMSE
// less the reference's noise within 4 px of a crease): ISM 0.0086 → 0.0082, VSGL with ISM
// visibility 0.0078 → 0.0072 (an 8×8 window: 0.0081, 0.0072, but each ISM lookup that flips
// spreads to more pixels). Averaging all cells of every class in an 8×8 window wherever one is
// rejected (ISM 0.0070) blurs the light's gradient: the Cornell box's VSGL+ISM relMSE at 64×48
// rose 0.0113 → 0.0121.
//
// `tent` (ISM's VPL subsets, VSGL's visibility classes): each sub-image interpolated bilinearly
// at the cell from its 2 × 2 cells around it (weights 1 − |d|/4 per axis over the 7 × 7 window,
// renormalised over the kept ones), so the interleave's stride-4 steps do not show. A class's
// error changes by its sampling error from one of its cells to the next; taking the nearest one
// puts that change at a fixed phase of the 4-cell grid, a visible lattice where each class holds
// 16 of 256 VPLs (the Cornell box at 128²: ISM's light on flat faces 0.058 RMS from its 9 × 9
// mean with the box, 0.043 with the tent, VSGL's without an interleave 0.031; metrics.ripple,
// tests/test_ism.py). The
// interleaved estimates that hold few lights per class gain (the sweep's references at 128²,
// noise-corrected relMSE, box → tent: ISM Cornell box 0.00172 → 0.00150, glossy scene 0.00511 →
// 0.00326, glossy receiver 0.0631 → 0.0319, VPL corner 0.00039 → 0.00028); RSM, whose classes
// each take 256 samples at half resolution, loses with the tent's 7 × 7 (Cornell box 0.00260 →
// 0.00290, thin geometry 0.00057 → 0.00068) and keeps the box.
#include "common/frame.wgsl"
#include "common/rsm_gather_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: GatherParams;
@group(0) @binding(2) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(4) var indirect_in: texture_2d<f32>;
@group(0) @binding(5) var indirect_out: texture_storage_2d<rgba32float, write>;

// The receiver of cell `cell`: its G-buffer sample and the distance beyond its tangent plane at
// which a neighbour counts as other geometry.
struct BlurCentre {
  p: vec4<f32>,
  n: vec3<f32>,
  max_dist: f32,
  k: i32,
  screen: vec2<i32>,
}

fn blur_centre(cell: vec2<i32>) -> BlurCentre {
  let screen = vec2<i32>(frame.screen.xy);
  let k = i32(params.low_factor);
  let px = low_res_pixel(cell, k, screen);
  let p = textureLoad(gbuffer_position, px, 0);
  let n = textureLoad(gbuffer_normal, px, 0).xyz;
  let pixel_angle = 2.0 * length(frame.cam_up.xyz) / frame.screen.y;
  let max_dist = params.distance_rel * distance(frame.eye.xyz, p.xyz) * pixel_angle * f32(k);
  return BlurCentre(p, n, max_dist, k, screen);
}

// Whether cell c (inside the image) shows the centre's geometry.
fn kept(b: BlurCentre, c: vec2<i32>) -> bool {
  let q = low_res_pixel(c, b.k, b.screen);
  let pq = textureLoad(gbuffer_position, q, 0);
  let nq = textureLoad(gbuffer_normal, q, 0).xyz;
  return pq.w > 0.0 && dot(b.n, nq) >= params.normal_cos
      && abs(dot(b.n, pq.xyz - b.p.xyz)) <= b.max_dist;
}

// The mean of the 16 classes in the box reconstruction (the header).
fn box_mean(b: BlurCentre, cell: vec2<i32>, size: vec2<i32>) -> vec3<f32> {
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
      if (kept(b, c)) {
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
  return sum / max(count, 1.0);
}

// The mean of the 16 classes in the tent reconstruction (the header).
fn tent_mean(b: BlurCentre, cell: vec2<i32>, size: vec2<i32>) -> vec3<f32> {
  var light: array<vec3<f32>, 16>;  // per class: its kept cells' light × their weights
  var weight: array<f32, 16>;
  for (var dy = -3; dy <= 3; dy++) {
    for (var dx = -3; dx <= 3; dx++) {
      let c = cell + vec2<i32>(dx, dy);
      if (any(c < vec2<i32>(0)) || any(c >= size)) {
        continue;
      }
      if (kept(b, c)) {
        let cls = (c.y & 3) * 4 + (c.x & 3);
        let w = (1.0 - 0.25 * f32(abs(dx))) * (1.0 - 0.25 * f32(abs(dy)));
        light[cls] += w * textureLoad(indirect_in, c, 0).rgb;
        weight[cls] += w;
      }
    }
  }
  var sum = vec3<f32>(0.0);
  var count = 0.0;
  for (var i = 0; i < 16; i++) {
    if (weight[i] > 0.0) {
      sum += light[i] / weight[i];
      count += 1.0;
    }
  }
  return sum / max(count, 1.0);
}

// `tent` is a constant at each entry point, so each keeps only its own reconstruction.
fn blur(gid: vec3<u32>, tent: bool) {
  let size = vec2<i32>(textureDimensions(indirect_out));
  let cell = vec2<i32>(gid.xy);
  if (any(cell >= size)) {
    return;
  }
  let b = blur_centre(cell);
  var light = vec3<f32>(0.0);
  if (b.p.w > 0.0) {
    if (tent) {
      light = tent_mean(b, cell, size);
    } else {
      light = box_mean(b, cell, size);
    }
  }
  textureStore(indirect_out, cell, vec4<f32>(light, 1.0));
}

@compute @workgroup_size(8, 8)
fn box(@builtin(global_invocation_id) gid: vec3<u32>) {
  blur(gid, false);
}

@compute @workgroup_size(8, 8)
fn tent(@builtin(global_invocation_id) gid: vec3<u32>) {
  blur(gid, true);
}
