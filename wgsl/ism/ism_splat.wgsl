// ISM splatting (Ritschel et al. 2008) without geometry shaders: one workgroup per band of rows
// of VPL i's tile walks VPL i's point subset, the window of M consecutive points from
// hash(vpl.window) in the stratified cloud (ism/settings.py), fixed for ever. A point p
// seen from the VPL at y with frame R (z along the VPL's normal): p' = R(p − y), d = |p'|,
// v = p'/d; culled behind the VPL and on its own plane (p'.z < r/2, r the point radius: such
// points can only hide grazing directions, and the f16 normals of the RSM and non-planar quads
// would otherwise put the VPL's own surface on the map's rim); paraboloid uv = v.xy / (1 + v.z)
// into the VPL's T×T tile. Depth d (world units; positive f32 bits order like the values) by
// atomicMin into the band, which the workgroup then stores whole as the tile's level 0 (so no
// clear pass: every texel is written, EMPTY where nothing splatted). The splat is the point's
// disc (radius r, normal n_p) as the VPL sees it: an ellipse of semi-axes r / d across and
// r |cos β| / d along the projected normal (β between n_p and the ray), which the paraboloid
// map, a stereographic projection and so conformal, keeps an ellipse, scaled by 1 / (1 + v.z):
// T r / (2 d (1 + v.z)) texels across (× splat_scale, at most splat_max) and cos β × that
// along the plane's depth gradient in the tile (its depth changes fastest along the projected
// normal). Splats of the disc's own solid angle cover a surface splat_scale² times on average
// at any angle (holes: 9 % of it at 1.25 from the stratified cloud, e^(−splat_scale²) = 21 %
// from uniform random points; pull-push fills those it can see), and a surface seen obliquely
// is not widened across its silhouette: round splats of the same area, r √|cos β| wide every
// way, dilated the blocks' silhouettes (replayed on the Cornell box's maps, tests/test_ism.py,
// 64²: visible pairs low on the side walls darkened 3.07 % → 2.26 % with the ellipse, blocked
// pairs let through 1.51 % → 1.34 %; full discs were worse still: false occlusion near walls
// next to VPLs).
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

// One texel q of a splat: the depth of the disc's plane n·p = h along q's own direction,
// within d ± reach.
fn splat_texel(b: Band, n: vec3<f32>, h: f32, d: f32, reach: f32, q: vec2<i32>) {
  let pd = ism_plane_depth(n, h, vec2<f32>(q) + 0.5, b.tile);
  let depth_q = select(d + reach, clamp(pd.x / pd.y, d - reach, d + reach), pd.x * pd.y > 0.0);
  atomicMin(&band[u32((q.y - b.y0) * b.t + q.x)], bitcast<u32>(depth_q));
}

// Point j splatted into the band: the texels q whose centres q + 0.5 lie in its ellipse around
// c, and always its centre.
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
  // the disc's ellipse: `major` texels across, foreshortened by cos β along the plane's depth
  // gradient e (the projected normal)
  let major = min(b.scale / (2.0 * d * (1.0 + v.z)), b.max_radius);
  let minor = major * cos_b;
  let h = dot(n, local);  // the disc's plane: n·p = h
  let grad = ism_depth_gradient(v, n, d, b.tile);
  let slope = length(grad);
  let e = select(vec2<f32>(1.0, 0.0), grad / slope, slope > 0.0);
  // the centre texel is always written: its centre lies up to √½ texel from c
  let reach = min(slope * max(minor, 0.7072) + b.radius, 0.5 * d);
  let centre = vec2<i32>(floor(c));
  if (centre.y >= b.y0 && centre.y < b.y0 + b.rows && all(centre >= vec2<i32>(0))
      && centre.x < b.t) {
    splat_texel(b, n, h, d, reach, centre);
  }
  // Row by row, the span of offsets o from c inside the ellipse: (o·e)² M² + |o − (o·e) e|² N²
  // ≤ M² N² (M, N its semi-axes), i.e. a o.x² + 2 β o.x + γ ≤ 0 for the row's o.y, so no texel
  // of the bounding box is tested one by one (a disc seen obliquely is long and thin).
  let m2 = major * major;
  let n2 = minor * minor;
  let k = m2 - n2;
  let a = e.x * e.x * k + n2;
  if (a <= 0.0) {
    return;  // seen edge-on: its centre alone
  }
  let half_height = sqrt(n2 * e.y * e.y + m2 * e.x * e.x);
  let y_lo = max(i32(ceil(c.y - 0.5 - half_height)), b.y0);
  let y_hi = min(i32(floor(c.y - 0.5 + half_height)), b.y0 + b.rows - 1);
  for (var y = y_lo; y <= y_hi; y++) {
    let oy = f32(y) + 0.5 - c.y;
    let beta = oy * e.x * e.y * k;
    let gamma = oy * oy * (e.y * e.y * k + n2) - m2 * n2;
    let disc = beta * beta - a * gamma;
    if (disc < 0.0) {
      continue;
    }
    let root = sqrt(disc);
    let x_lo = max(i32(ceil((-beta - root) / a + c.x - 0.5)), 0);
    let x_hi = min(i32(floor((-beta + root) / a + c.x - 0.5)), b.t - 1);
    for (var x = x_lo; x <= x_hi; x++) {
      splat_texel(b, n, h, d, reach, vec2<i32>(x, y));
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
