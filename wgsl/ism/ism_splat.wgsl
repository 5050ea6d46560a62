// ISM splatting (Ritschel et al. 2008) without geometry shaders: one workgroup per band of rows
// of VPL i's tile walks VPL i's point subset, the window of M consecutive points from
// hash(vpl.window) in the stratified cloud (ism/settings.py), fixed for ever. A point p
// seen from the VPL at y with frame R (z along the VPL's normal): p' = R(p − y), d = |p'|,
// v = p'/d; culled behind the VPL and on its own plane (p'.z < r/2, r the point radius: such
// points can only hide grazing directions, and the f16 normals of the RSM and non-planar quads
// would otherwise put the VPL's own surface on the map's rim); paraboloid uv = v.xy / (1 + v.z)
// into the VPL's T×T tile. Depth d (world units; positive f32 bits order like the values) by
// atomicMin into the band, which the workgroup then stores whole as the tile's level 0 (so no
// clear pass: every texel is written, EMPTY where nothing splatted). Splat radius from
// distance: the point's disc (radius r, normal n_p) subtends
// ω = π r² |cos β| / d² (β between n_p and the ray), and the paraboloid maps solid angle to uv
// area at dω/duv = (1 + cos θ)², so a round splat of the same area has uv radius
// r √|cos β| / (d (1 + v.z)), i.e. T r √|cos β| / (2 d (1 + v.z)) texels (× splat_scale, at
// most splat_max). Equal-area splats cover a surface splat_scale² times on average at any angle
// (holes: 9 % of it at 1.25 from the stratified cloud, e^(−splat_scale²) = 21 % from uniform
// random points; pull-push fills those it can see), and do not dilate silhouettes seen edge-on
// as full discs would (measured: false occlusion near walls next to VPLs).
// Each texel q of a splat gets the depth of the disc's plane (n_p·p = h) along q's own direction
// w_q, h / (n_p·w_q), not the point's depth d: a surface is stored at its own depth in every
// texel, so the lookup can tell a receiver's own plane from an occluder without lifting the
// receiver (ism_lookup.wgsl). Bounded to d ± (|∇t| × the splat's radius in texels + its world
// radius), ∇t the plane depth's gradient at the centre (ism_depth_gradient): a disc seen nearly
// edge-on would otherwise store depths far beyond what it covers (d + that bound where w_q never
// meets the plane).
#include "common/random.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<storage, read> params: IsmParams;
@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> vpls: array<IsmVpl>;
@group(0) @binding(3) var<storage, read_write> depth: array<u32>;

// The band: WebGPU's default 16 KiB of workgroup storage, a whole tile up to T = 64, else
// 4096 / T rows of it (ism_splat.py dispatches T² / BAND_WORDS bands). atomicMin here instead
// of on the atlas in global memory: one workgroup owns the band, so no cache line is shared
// between workgroups and no separate clear pass runs.
const BAND_WORDS: u32 = 4096u;
const GROUP: u32 = 256u;
var<workgroup> band: array<atomic<u32>, BAND_WORDS>;

// What every point of a workgroup shares, read from `params` once, not per point (measured on
// lavapipe: the splat's CPU time per frame fell by ~30 %).
struct Band {
  basis: mat3x3<f32>,  // the VPL's frame
  origin: vec3<f32>,   // the VPL's position
  cull: f32,           // p'.z below this: behind the VPL or on its own plane
  tile: f32,
  scale: f32,          // splat_scale × T × the point radius
  radius: f32,         // splat_scale × the point radius
  max_radius: f32,
  t: i32,
  y0: i32,             // the band's rows [y0, y0 + rows)
  rows: i32,
}

// Point j splatted into the band: the texels q of its disc, |q + 0.5 − c| ≤ r, and always its
// centre.
fn splat_point(b: Band, j: u32) {
  let local = b.basis * (points[2u * j].xyz - b.origin);
  let d = length(local);
  if (d <= 0.0) {
    return;
  }
  let v = local / d;
  if (local.z < b.cull) {
    return;  // behind the VPL, or on its own plane
  }
  let n = b.basis * points[2u * j + 1u].xyz;
  let cos_b = abs(dot(n, v));
  let c = ism_tile_coords(v, b.tile);
  let r = min(b.scale * sqrt(cos_b) / (2.0 * d * (1.0 + v.z)), b.max_radius);
  let h = dot(n, local);  // the disc's plane: n·p = h
  // the centre texel is always written: its centre lies up to √½ texel from c
  let slope = length(ism_depth_gradient(v, n, d, b.tile));
  let reach = min(slope * max(r, 0.7072) + b.radius, 0.5 * d);
  let centre = vec2<i32>(floor(c));
  let texels = i32(ceil(r));
  let lo = max(centre - texels, vec2<i32>(0, b.y0));
  let hi = min(centre + texels, vec2<i32>(b.t - 1, b.y0 + b.rows - 1));
  for (var y = lo.y; y <= hi.y; y++) {
    for (var x = lo.x; x <= hi.x; x++) {
      let q = vec2<i32>(x, y);
      let off = vec2<f32>(q) + 0.5 - c;
      if (any(q != centre) && dot(off, off) > r * r) {
        continue;
      }
      let pd = ism_plane_depth(n, h, vec2<f32>(q) + 0.5, b.tile);
      let depth_q = select(d + reach, clamp(pd.x / pd.y, d - reach, d + reach), pd.x * pd.y > 0.0);
      atomicMin(&band[u32((y - b.y0) * b.t + x)], bitcast<u32>(depth_q));
    }
  }
}

@compute @workgroup_size(256)
fn splat(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) li: u32) {
  let t = params.tile;
  let rows = min(t, BAND_WORDS / t);
  let words = rows * t;
  let i = wg.y;
  // lavapipe keeps workgroup memory from the previous workgroup (WGPU_NOTES.md)
  for (var w = li; w < words; w += GROUP) {
    atomicStore(&band[w], ISM_EMPTY);
  }
  workgroupBarrier();
  let vpl = vpls[i];
  if (vpl.area > 0.0) {  // not a VPL: its tile stays EMPTY
    let tile = f32(t);
    let b = Band(ism_basis(vpl.normal), vpl.position, 0.5 * params.point_radius, tile,
                 params.splat_scale * tile * params.point_radius,
                 params.splat_scale * params.point_radius, params.splat_max, i32(t),
                 i32(wg.x * rows), i32(rows));
    let count = params.points;  // ≥ 1024 > GROUP (IsmSettings.points)
    let m = params.points_per_vpl;
    // point (hash(window) mod P + k) mod P, stepped without an integer division per point
    var j = (pcg_hash(vpl.window ^ pcg_hash(params.seed)) % count + li) % count;
    for (var k = li; k < m; k += GROUP) {
      splat_point(b, j);
      j += GROUP;
      j = select(j, j - count, j >= count);
    }
  }
  workgroupBarrier();
  let base = i * params.tile_words + wg.x * words;
  for (var w = li; w < words; w += GROUP) {
    depth[base + w] = atomicLoad(&band[w]);
  }
}
