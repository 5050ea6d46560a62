// Temporal accumulation of the indirect image: each pixel's indirect light is an exponential
// moving average over its recent frames, I_t = I_{t-1} + a (J_t − I_{t-1}), with J_t this frame's
// estimate. Every method's estimate jumps a little when the light moves: the RSM's sampling
// pattern slides over other texels, ISM's VPLs cross onto other surfaces, the VSGL cut takes
// other clusters. The average spreads those jumps over frames, while the blend weight keeps what
// the average lags behind a moving light below TemporalSettings.lag (vsgl_wgpu/frame/temporal.py).
// `lit_motion` (once per light view, after its RSM) measures how far the view's light moved
// against the distance at which its flux lands; `accumulate_still` (a still camera) or
// `accumulate_moving` (which reprojects last frame's average through the camera's motion) keeps
// the average only where the same surface was seen and blends; `keep` stores the average and
// the G-buffer positions for the next frame.
#include "common/frame.wgsl"

struct TemporalParams {
  prev_view_proj: mat4x4<f32>,  // the camera of the previous frame
  alpha: f32,                   // the smallest blend weight from the camera: max(1/N, χ_cam/lag)
  max_frames: f32,              // N, the most frames the average holds
  follow_camera: u32,           // 1: the method's estimate depends on the pixel grid (Method.
                                // pixel_grid): under camera motion only glossy light shortens
                                // the average, the history clamped to this frame's range
}

// One light view's motion since the previous frame, written by the host; lit_motion fills in
// the rest.
struct ViewMotion {
  moved: f32,      // δ/lag: how far its light moved [world units] over the lag bound
  turned: f32,     // θ/lag: how far it turned [rad], or its relative change of intensity
  inv_r: f32,      // out: the flux-weighted mean of 1/distance over the RSM's texels
  chi: f32,        // out: max(δ/r, θ)/lag, this view's share of the blend weight
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> params: TemporalParams;
@group(0) @binding(2) var indirect_in: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(4) var history_in: texture_2d<f32>;         // rgb, w = frames it holds
@group(0) @binding(5) var history_position: texture_2d<f32>;   // last frame's G-buffer positions
@group(0) @binding(6) var filtered_out: texture_storage_2d<rgba32float, write>;
// the largest χ of the frame's light views, lit_motion's light_weight_out
@group(0) @binding(7) var<storage, read> light_weight: array<f32>;
// keep only
@group(0) @binding(8) var filtered_in: texture_2d<f32>;
@group(0) @binding(9) var history_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(10) var history_position_out: texture_storage_2d<rgba32float, write>;
// lit_motion only
@group(0) @binding(11) var rsm_position: texture_2d<f32>;
@group(0) @binding(12) var rsm_flux: texture_2d<f32>;
@group(0) @binding(13) var<storage, read_write> view_motion: ViewMotion;
// zeroed before the first view's dispatch; each view's raises it to its χ
@group(0) @binding(14) var<storage, read_write> light_weight_out: array<f32>;
// accumulate_moving only: the receivers' diffuse weight (w), 1 − it their glossy share
@group(0) @binding(15) var gbuffer_normal: texture_2d<f32>;

const LIT_LANES: u32 = 256u;
const LIT_SUBSET: u32 = 128u;  // at most LIT_SUBSET² texels of a map
var<workgroup> lit_sums: array<vec2<f32>, LIT_LANES>;

// r of frame/temporal.py: where the light's flux lands, from what the light sees (its RSM, so
// visibility included): 1/r = Σ Φ_t / d_t / Σ Φ_t over the texels t. A light moving by δ shifts
// the lit pattern by δ/r of its own scale. One workgroup; at most LIT_SUBSET² texels (a strided
// subset of larger maps, plenty for a mean, and each lane's loop stays short).
@compute @workgroup_size(256)
fn lit_motion(@builtin(local_invocation_index) lane: u32) {
  let size = textureDimensions(rsm_position);
  let stride = max(size.x / LIT_SUBSET, 1u);
  let side = size.x / stride;
  var sum = vec2<f32>(0.0);
  for (var t = lane; t < side * side; t += LIT_LANES) {
    let texel = vec2<i32>(vec2<u32>(t % side, t / side) * stride);
    let p = textureLoad(rsm_position, texel, 0);
    if (p.w > 0.0) {
      let f = textureLoad(rsm_flux, texel, 0).rgb;
      let w = f.r + f.g + f.b;
      sum += vec2<f32>(w / max(distance(p.xyz, frame.light_pos.xyz), 1e-30), w);
    }
  }
  lit_sums[lane] = sum;
  workgroupBarrier();
  for (var k = LIT_LANES / 2u; k > 0u; k >>= 1u) {
    if (lane < k) {
      lit_sums[lane] += lit_sums[lane + k];
    }
    workgroupBarrier();
  }
  if (lane == 0u) {
    let total = lit_sums[0];
    // a directional light's view moves only by turning (moved = 0)
    let inv_r = select(0.0, total.x / total.y, total.y > 0.0 && !view_is_ortho(frame));
    let chi = max(view_motion.moved * inv_r, view_motion.turned);
    view_motion.inv_r = inv_r;
    view_motion.chi = chi;
    light_weight_out[0] = max(light_weight_out[0], chi);
  }
}

// The size of a pixel on a surface at p facing the camera [world units].
fn pixel_footprint(p: vec3<f32>) -> f32 {
  return 2.0 * distance(p, frame.eye.xyz) * length(frame.cam_up.xyz) * frame.screen.w;
}

// Last frame's average at texel t if it saw the surface at p there: within two pixel footprints
// (a disocclusion or another surface lies farther), else zeros (w = 0: no frames).
fn history_at(t: vec2<i32>, p: vec3<f32>, footprint: f32) -> vec4<f32> {
  let size = vec2<i32>(textureDimensions(history_in));
  if (any(t < vec2<i32>(0)) || any(t >= size)) {
    return vec4<f32>(0.0);
  }
  let q = textureLoad(history_position, t, 0);
  if (q.w <= 0.0 || distance(q.xyz, p) > 2.0 * footprint) {
    return vec4<f32>(0.0);
  }
  return textureLoad(history_in, t, 0);
}

// Catmull-Rom weights of the four taps around a sample at fraction t past the second.
fn catmull_rom(t: f32) -> vec4<f32> {
  let t2 = t * t;
  let t3 = t2 * t;
  return 0.5 * vec4<f32>(-t3 + 2.0 * t2 - t, 3.0 * t3 - 5.0 * t2 + 2.0, -3.0 * t3 + 4.0 * t2 + t,
                         t3 - t2);
}

// Last frame's average for the surface at p (normal n) under a moving camera, resampled at p's
// position in the previous frame. Catmull-Rom over the 4 × 4 taps around it
// where all of them saw p's plane (within a footprint of it, 8 of p): bilinear resampling,
// repeated every frame of a moving camera, blurs the average (measured, VSGL after 12 frames of
// a pan by 0.4 px per frame, Cornell box 96²: relMSE 0.0220 with bilinear taps, 0.0207 with
// these, 0.0205 its single frame). Elsewhere (edges, disocclusions) bilinear over the taps that
// saw the same surface.
fn reprojected(p: vec3<f32>, n: vec3<f32>) -> vec4<f32> {
  let footprint = pixel_footprint(p);
  let clip = params.prev_view_proj * vec4<f32>(p, 1.0);
  if (clip.w <= 0.0) {
    return vec4<f32>(0.0);
  }
  let ndc = clip.xy / clip.w;
  let xy = vec2<f32>(0.5 * ndc.x + 0.5, 0.5 - 0.5 * ndc.y) * frame.screen.xy - 0.5;
  let base = vec2<i32>(floor(xy));
  let f = xy - floor(xy);
  let wx = catmull_rom(f.x);
  let wy = catmull_rom(f.y);
  let size = vec2<i32>(textureDimensions(history_in));
  var cubic = vec4<f32>(0.0);
  var on_plane = true;
  for (var i = 0; i < 16; i++) {
    let t = clamp(base + vec2<i32>(i % 4 - 1, i / 4 - 1), vec2<i32>(0), size - 1);
    let q = textureLoad(history_position, t, 0);
    let h = textureLoad(history_in, t, 0);
    on_plane = on_plane && q.w > 0.0 && h.w > 0.0 && abs(dot(n, q.xyz - p)) < footprint
               && distance(q.xyz, p) < 8.0 * footprint;
    cubic += wx[i % 4] * wy[i / 4] * h;
  }
  if (on_plane) {
    return vec4<f32>(max(cubic.rgb, vec3<f32>(0.0)), cubic.w);  // its lobes can undershoot
  }
  var sum = vec4<f32>(0.0);
  var weight = 0.0;
  for (var i = 0; i < 4; i++) {
    let o = vec2<i32>(i & 1, i >> 1u);
    let w = select(1.0 - f.x, f.x, o.x == 1) * select(1.0 - f.y, f.y, o.y == 1);
    let h = history_at(base + o, p, footprint);
    if (h.w > 0.0) {
      sum += w * h;
      weight += w;
    }
  }
  return select(vec4<f32>(0.0), sum / weight, weight > 0.01);
}

// The range of this frame's estimate around px over its 3 × 3 neighbours on the same surface
// (normals within 25°, on the pixel's tangent plane within two pixel footprints: a crease's or
// an edge's other side would let that surface's history in): their mean ± one standard
// deviation, within their extremes (variance clipping, Salvi 2016, after the neighbourhood
// clamp of temporal antialiasing, Karis 2014). A reprojected history outside it is clamped into
// it, so that what the camera's motion resampled from another surface, or smeared over frames of
// reprojection, cannot stay, while the estimate's own spread between neighbours (interleaved
// classes, rotated sampling patterns) is what the average keeps out of the moving image.
// Measured while choosing (Cornell box 64², 16 frames of a 2°-per-frame orbit): the extremes
// alone left VSGL with visibility at 1.5× the single frame's relMSE, one σ at 1.35×, one σ with
// the Catmull-Rom resampling at 1.1× (tools/camera_motion.py at 96²: 1.05×).
fn clamped(px: vec2<i32>, p: vec3<f32>, n: vec3<f32>, history: vec3<f32>,
           current: vec3<f32>) -> vec3<f32> {
  let size = vec2<i32>(textureDimensions(indirect_in));
  let footprint = pixel_footprint(p);
  var sum = vec3<f32>(0.0);
  var squares = vec3<f32>(0.0);
  var count = 0.0;
  var lo = current;
  var hi = current;
  for (var i = 0; i < 9; i++) {
    let q = clamp(px + vec2<i32>(i % 3 - 1, i / 3 - 1), vec2<i32>(0), size - 1);
    let pq = textureLoad(gbuffer_position, q, 0);
    let nq = normalize(textureLoad(gbuffer_normal, q, 0).xyz);
    if (pq.w > 0.0 && dot(n, nq) > 0.9 && abs(dot(n, pq.xyz - p)) < 2.0 * footprint) {
      let c = textureLoad(indirect_in, q, 0).rgb;
      sum += c;
      squares += c * c;
      count += 1.0;
      lo = min(lo, c);
      hi = max(hi, c);
    }
  }
  let mean = sum / max(count, 1.0);
  let sigma = sqrt(max(squares / max(count, 1.0) - mean * mean, vec3<f32>(0.0)));
  return clamp(history, max(lo, mean - sigma), min(hi, mean + sigma));
}

// h + a (J − h) of this frame's estimate J into the history h (w: the frames it holds), with
// a ≥ 1/frames; exactly h where nothing changed, exactly J at a = 1. `steady`: nothing moved
// since the last frame, so every method renders what it rendered then and the history, however
// short, is what N such frames would have averaged to (a light that stood still for one frame
// starts to move with a full history, as one that stood for N).
fn store_average(px: vec2<i32>, current: vec3<f32>, covered: bool, history: vec4<f32>,
                 alpha: f32, steady: bool) {
  let frames = select(min(history.w + 1.0, params.max_frames), params.max_frames, steady);
  let a = max(alpha, 1.0 / frames);
  let rgb = select(history.rgb + a * (current - history.rgb), current, a >= 1.0);
  textureStore(filtered_out, px, vec4<f32>(rgb, select(0.0, frames, covered)));
}

// The host dispatches one of the two accumulate entries each frame (the other gets zero
// workgroups, frame/temporal.py): lavapipe runs a branch's code under a mask even where no
// invocation takes it, and with the moving camera's code in the same entry a still camera's pass
// took 9-12 / 29-35 ms at 256² / 512² instead of 2.1 / 10.5 (RSM, Cornell box).
// A still camera reads the history at px itself: no resampling, so a still view converges to
// exactly the current frame.
@compute @workgroup_size(8, 8)
fn accumulate_still(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(filtered_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  let current = textureLoad(indirect_in, px, 0).rgb;
  let p = textureLoad(gbuffer_position, px, 0);
  let alpha = max(params.alpha, light_weight[0]);
  var history = vec4<f32>(0.0);
  if (p.w > 0.0 && alpha < 1.0) {
    history = history_at(px, p.xyz, pixel_footprint(p.xyz));
  }
  store_average(px, current, p.w > 0.0, history, alpha,
                light_weight[0] == 0.0 && history.w > 0.0);
}

// Following the camera, its motion shortens the average by the receiver's glossy share only:
// diffuse indirect light does not change with the view, so a diffuse pixel's average follows
// its surface by reprojection, clamped to this frame's range, and takes out the jumps of an
// estimate that the moving pixel grid makes (interleaved classes, rotated patterns).
@compute @workgroup_size(8, 8)
fn accumulate_moving(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(filtered_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  let current = textureLoad(indirect_in, px, 0).rgb;
  let p = textureLoad(gbuffer_position, px, 0);
  let follow = params.follow_camera != 0u;
  let normal = textureLoad(gbuffer_normal, px, 0);
  let n = normalize(normal.xyz);
  let alpha = max(params.alpha * select(1.0, 1.0 - normal.w, follow), light_weight[0]);
  var history = vec4<f32>(0.0);
  if (p.w > 0.0 && alpha < 1.0) {
    history = reprojected(p.xyz, n);
    if (follow && history.w > 0.0) {
      history = vec4<f32>(clamped(px, p.xyz, n, history.rgb, current), history.w);
    }
  }
  store_average(px, current, p.w > 0.0, history, alpha, false);
}

@compute @workgroup_size(8, 8)
fn keep(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(history_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  textureStore(history_out, px, textureLoad(filtered_in, px, 0));
  textureStore(history_position_out, px, textureLoad(gbuffer_position, px, 0));
}
