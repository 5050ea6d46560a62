// ISM VPL selection from the RSM: N VPLs importance-sampled by flux, stratified and stable.
//
// `cdf_rows` (one invocation per RSM row) writes each row's inclusive prefix sum of the texel
// weights w = Φ.r + Φ.g + Φ.b (flux per texel area as stored: the texel area is a constant);
// `cdf_total` (one invocation) the prefix over the row totals. `select` (one invocation per VPL)
// inverts a fixed 2D low-discrepancy point (u1, u2) (ism_settings.py, R2 sequence) through the
// marginal row CDF (u1) and the chosen row's conditional CDF (u2): texel probability p = w / W.
// The VPL carries the texel's flux / (N p) — every VPL the same luminance W/N — and stands for
// the area texel_area / (N p), the scale of the singularity clamp. The numbers are fixed, so as
// the light moves the CDF and with it every VPL moves continuously: no flicker from resampling.
// With `selection` = 1 every RSM texel is a VPL (N = R², p = 1): the convergence limit.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: IsmParams;
@group(0) @binding(2) var<storage, read> pattern: array<vec4<f32>>;  // u1, u2, 0, 0
@group(0) @binding(3) var rsm_position: texture_2d<f32>;
@group(0) @binding(4) var rsm_normal: texture_2d<f32>;
@group(0) @binding(5) var rsm_flux: texture_2d<f32>;
// [R² row prefix sums (row-major) | R prefix sums of the row totals]
@group(0) @binding(6) var<storage, read_write> cdf: array<f32>;
@group(0) @binding(7) var<storage, read_write> vpls: array<IsmVpl>;


fn weight(texel: vec2<i32>) -> f32 {
  if (textureLoad(rsm_position, texel, 0).w <= 0.0) {
    return 0.0;
  }
  let f = textureLoad(rsm_flux, texel, 0).rgb;
  return max(f.r + f.g + f.b, 0.0);
}

@compute @workgroup_size(64)
fn cdf_rows(@builtin(global_invocation_id) gid: vec3<u32>) {
  let r = params.rsm_size;
  let y = gid.x;
  if (y >= r) {
    return;
  }
  var acc = 0.0;
  for (var x = 0u; x < r; x++) {
    acc += weight(vec2<i32>(i32(x), i32(y)));
    cdf[y * r + x] = acc;
  }
}

@compute @workgroup_size(64)
fn cdf_total(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x != 0u) {
    return;
  }
  let r = params.rsm_size;
  var acc = 0.0;
  for (var y = 0u; y < r; y++) {
    acc += cdf[y * r + r - 1u];
    cdf[r * r + y] = acc;
  }
}

// The first index in [lo, lo + n) whose cdf value exceeds t (n − 1 + lo if none).
fn search(lo: u32, n: u32, t: f32) -> u32 {
  var a = 0u;
  var b = n - 1u;
  while (a < b) {
    let m = (a + b) / 2u;
    if (cdf[lo + m] > t) {
      b = m;
    } else {
      a = m + 1u;
    }
  }
  return a;
}

fn pack(vpl: Vpl, scale: f32, i: u32, texel: vec2<i32>) -> IsmVpl {
  var o: IsmVpl;
  o.window = i;  // VPL i is always pattern point i
  o.texel = u32(texel.x) | (u32(texel.y) << 16u);
  o.position = vpl.position;
  o.area = select(0.0, vpl.area * scale, vpl.covered && scale > 0.0);
  o.normal = vpl.normal;
  o.diffuse_weight = vpl.shape.diffuse_weight;
  o.flux = vpl.flux * scale;
  o.alpha = vpl.shape.alpha;
  return o;
}

@compute @workgroup_size(64)
fn select_vpls(@builtin(global_invocation_id) gid: vec3<u32>) {
  let i = gid.x;
  let n = params.vpl_count;
  if (i >= n) {
    return;
  }
  let r = params.rsm_size;
  if (params.selection == 1u) {
    let texel = vec2<i32>(i32(i % r), i32(i / r));
    vpls[i] = pack(read_vpl(rsm_position, rsm_normal, rsm_flux, texel, frame), 1.0, i, texel);
    return;
  }
  let total = cdf[r * r + r - 1u];
  let u = pattern[i].xy;
  let y = search(r * r, r, u.x * total);
  let row_lo = select(0.0, cdf[r * r + y - 1u], y > 0u);
  let row_total = cdf[r * r + y] - row_lo;
  let x = search(y * r, r, u.y * row_total);
  let texel = vec2<i32>(i32(x), i32(y));
  let w = weight(texel);
  let scale = select(0.0, total / (f32(n) * w), w > 0.0 && total > 0.0);
  vpls[i] = pack(read_vpl(rsm_position, rsm_normal, rsm_flux, texel, frame), scale, i, texel);
}
