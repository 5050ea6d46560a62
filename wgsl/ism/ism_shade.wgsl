// ISM shading: the VPL sum of vpl.wgsl with each VPL's visibility from its imperfect shadow map.
// Receiver x, VPL at y with frame R: p' = R(x − y), d = |p'|, the texel of v = p'/d in the VPL's
// tile (ism_tile_coords); x is lit if d ≤ D + tolerance (D the ISM depth; an empty texel is
// lit), as a 2×2 bilinear percentage-closer filter inside the tile, with
//     tolerance = bias·d + bias_slope·d·(4/T)·tan φ + bias_points·r·(1 + tan φ),
// φ the incidence of the VPL's ray on the receiver (tan φ ≤ 10), r the point radius: the
// receiver's own surface spans d·(4/T)·tan φ in depth across one texel (4/T radians at the map's
// centre), and a splat of radius ~r in front of it reaches r·tan φ nearer than its centre
// (atomicMin keeps the nearest). A large bias leaks light through thin occluders, a small one
// self-shadows (tests/test_ism.py and tools/bench_ism.py measure it).
// Interleaved sampling: pixel class c = (y mod I)·I + (x mod I) sums the VPLs i ≡ c (mod I²),
// weighted by N / (their count); the geometry-aware 4×4 blur (rsm_blur.wgsl) then averages the
// I² classes.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: IsmParams;
@group(0) @binding(2) var<storage, read> vpls: array<IsmVpl>;
@group(0) @binding(3) var<storage, read> depth: array<u32>;
@group(0) @binding(4) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(5) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(6) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(7) var indirect_out: texture_storage_2d<rgba32float, write>;

fn lit(base: u32, q: vec2<i32>, d: f32, tolerance: f32) -> f32 {
  let t = i32(params.tile);
  let c = clamp(q, vec2<i32>(0), vec2<i32>(t - 1));
  let stored = depth[base + u32(c.y * t + c.x)];
  return select(0.0, 1.0, stored == ISM_EMPTY || d <= bitcast<f32>(stored) + tolerance);
}

fn visibility(i: u32, y: vec3<f32>, n: vec3<f32>, x: vec3<f32>, nx: vec3<f32>) -> f32 {
  let local = ism_basis(n) * (x - y);
  let d = length(local);
  let v = local / max(d, 1e-20);
  if (v.z <= 0.0) {
    return 0.0;
  }
  let f = ism_tile_coords(v, f32(params.tile)) - 0.5;
  let q = vec2<i32>(floor(f));
  let a = f - floor(f);
  let base = i * params.tile_words;
  let cos_phi = abs(dot(nx, (x - y) / max(d, 1e-20)));
  let tan_phi = min(sqrt(max(1.0 - cos_phi * cos_phi, 0.0)) / max(cos_phi, 1e-3), 10.0);
  let tol = params.bias * d + params.bias_slope * d * (4.0 / f32(params.tile)) * tan_phi
            + params.bias_points * params.point_radius * (1.0 + tan_phi);
  return mix(mix(lit(base, q, d, tol), lit(base, q + vec2<i32>(1, 0), d, tol), a.x),
             mix(lit(base, q + vec2<i32>(0, 1), d, tol), lit(base, q + vec2<i32>(1, 1), d, tol), a.x),
             a.y);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let px = vec2<i32>(gid.xy);
  if (any(gid.xy >= textureDimensions(indirect_out))) {
    return;
  }
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  var radiance = vec3<f32>(0.0);
  if (s.covered) {
    let v = normalize(frame.eye.xyz - s.position);
    let g = VplGuard(params.vpl_offset, params.vpl_clamp);
    let il = params.interleave;
    let stride = il * il;
    let c = (gid.y % il) * il + gid.x % il;
    let n = params.vpl_count;
    for (var i = c; i < n; i += stride) {
      let p = vpls[i];
      if (p.area <= 0.0) {
        continue;
      }
      var vpl: Vpl;
      vpl.covered = true;
      vpl.position = p.position;
      vpl.normal = p.normal;
      vpl.flux = p.flux;
      vpl.shape.albedo = vec3<f32>(1.0);
      vpl.shape.alpha = p.alpha;
      vpl.shape.diffuse_weight = p.diffuse_weight;
      vpl.area = p.area;
      let l = vpl_radiance(vpl, light_dir_at(frame, vpl.position), s, v, g);
      if (any(l > vec3<f32>(0.0))) {
        radiance += l * visibility(i, p.position, p.normal, s.position, s.normal);
      }
    }
    if (c < n) {
      radiance *= f32(n) / f32((n - c + stride - 1u) / stride);  // VPLs this class summed
    }
  }
  textureStore(indirect_out, px, vec4<f32>(radiance, 1.0));
}
