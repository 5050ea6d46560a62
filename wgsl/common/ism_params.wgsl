// Settings of the imperfect shadow maps (vsgl_wgpu/methods/ism/settings.py packs them by name), read from
// a storage buffer: lavapipe bakes uniform values that drive loops into the shader (WGPU_NOTES.md).
struct IsmParams {
  vpl_count: u32,       // N VPLs = N tiles of the atlas
  tile: u32,            // T: a VPL's paraboloid map is T×T texels
  tile_words: u32,      // u32 words per tile in the depth buffer: its pull-push pyramid
  levels: u32,          // pull-push levels (0: none)
  points: u32,          // P points in the scene
  points_per_vpl: u32,  // M points splatted into each tile
  interleave: u32,      // I: VPL i shades the pixels of class i mod I² of an I×I pattern
  selection: u32,       // 0: N VPLs importance-sampled by flux; 1: every RSM texel a VPL
  seed: u32,
  rsm_size: u32,
  _pad0: u32,
  _pad1: u32,
  point_radius: f32,    // world radius of a point's disc: sqrt(scene area / (π M))
  splat_scale: f32,     // splat semi-axes = this × the disc's projected ones ...
  splat_max: f32,       // ... at most this many texels
  pull_threshold: f32,  // pull / push: a surface slope (ism_pull_push.wgsl: δ_l)
  bias: f32,            // visibility (ism_lookup.wgsl): depth tolerance × d
  vpl_offset: f32,      // VplGuard.offset
  vpl_clamp: f32,       // VplGuard.clamp
  push_threshold: f32,  // push: replace a texel behind the interpolation by this slope (δ_l)
  near_half: f32,       // the near field (ism_near.wgsl): its RSM window's half-width in
                        // texels (0: none), ...
  near_radius: f32,     // ... its world radius over sqrt(the area a VPL there stands for), ...
  near_stride: u32,     // ... the texels it gathers: every near_stride-th in each axis
  _pad2: u32,
}

// Empty depth-buffer texel (positive f32 depths order as their u32 bits; this is above all).
const ISM_EMPTY: u32 = 0xffffffffu;

// One selected VPL (struct Vpl of vpl.wgsl, packed): area 0 where it is not a VPL.
struct IsmVpl {
  position: vec3<f32>,
  area: f32,             // the surface area the VPL stands for (the clamp's scale)
  normal: vec3<f32>,     // faces the light
  diffuse_weight: f32,
  flux: vec3<f32>,       // reflected flux the VPL stands for [W]
  alpha: f32,
  window: u32,           // which window of the point cloud its map is splatted from: the
                         // same from frame to frame for the same light (no flicker)
  texel: u32,            // its RSM texel, x | y << 16 (the near field's window)
  _pad_b: u32, _pad_c: u32,
}

// Orthonormal basis with n as z (Duff et al., JCGT 6(1) 2017); ism_settings.py mirrors it.
fn ism_basis(n: vec3<f32>) -> mat3x3<f32> {
  let s = select(-1.0, 1.0, n.z >= 0.0);
  let a = -1.0 / (s + n.z);
  let b = n.x * n.y * a;
  let t = vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
  let bt = vec3<f32>(b, s + n.y * n.y * a, -n.y);
  return transpose(mat3x3<f32>(t, bt, n));  // rows t, b, n: world → VPL frame
}

// Paraboloid projection (Ritschel et al. 2008): the point's direction v in the VPL's frame to
// the unit disc, uv = v.xy / (1 + v.z) ∈ [−1, 1]², then to tile texels [0, T).
fn ism_tile_coords(v: vec3<f32>, tile: f32) -> vec2<f32> {
  let uv = v.xy / (1.0 + v.z);
  return (uv * 0.5 + 0.5) * tile;
}

// Word offset of level l in a tile's pyramid (level 0: T×T, then (T/2)², ...).
fn ism_level_offset(level: u32, tile: u32) -> u32 {
  var off = 0u;
  for (var k = 0u; k < level; k++) {
    let s = tile >> k;
    off += s * s;
  }
  return off;
}

// Distance t = h / (n·w) along the direction w through texel coordinates f of a T×T paraboloid
// tile (the inverse of ism_tile_coords: uv = 2 f / T − 1, w = (2 uv, 1 − |uv|²) / (1 + |uv|²))
// to the plane n·p = h (all in the VPL's frame), as (h (1 + |uv|²), (1 + |uv|²) n·w): one
// division for the caller, which takes it where both have the same sign (w meets the plane).
fn ism_plane_depth(n: vec3<f32>, h: f32, f: vec2<f32>, tile: f32) -> vec2<f32> {
  let uv = f / tile * 2.0 - 1.0;
  let rho2 = dot(uv, uv);
  return vec2<f32>(h * (1.0 + rho2), 2.0 * dot(n.xy, uv) + n.z * (1.0 - rho2));
}

// Gradient, in tile texels, of the distance t(w) = h / (n·w) along direction w to the plane
// n·p = h through the point at distance d in direction v (all in the VPL's frame): with
// uv = v.xy / (1 + v.z), s = 1 + |uv|², ∂(n·w)/∂uv = (2 s n.xy − 4 uv (n·(uv, 1))) / s² and
// ∂uv/∂f = 2/T, so ∂t/∂f = −d (2/T) ∂(n·w)/∂uv / (n·v). n·v is kept off 0 (a plane seen
// edge-on): the caller bounds the offsets it takes from it.
fn ism_depth_gradient(v: vec3<f32>, n: vec3<f32>, d: f32, tile: f32) -> vec2<f32> {
  let uv = v.xy / (1.0 + v.z);
  let s = 1.0 + dot(uv, uv);
  let dn = (2.0 * s * n.xy - 4.0 * uv * dot(n, vec3<f32>(uv, 1.0))) / (s * s);
  let nv = dot(n, v);
  let den = select(min(nv, -1e-3), max(nv, 1e-3), nv >= 0.0);
  return -d * (2.0 / tile) * dn / den;
}
