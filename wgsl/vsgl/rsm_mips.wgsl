// RSM mip pyramid (compute): `leaf` turns every RSM texel into a cluster of one VPL; `reduce`
// sums 2×2 clusters of level l−1 into level l, one dispatch per level. Positions are relative
// to the light (see `leaf`).
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/cluster.wgsl"
#include "common/sg.wgsl"

struct Level {
  level: u32,   // the level this dispatch writes
  size: u32,    // its width (= height) in clusters
  lobes: u32,   // leaf: 0 = diffuse part as a clamped cosine, 1 = as an SG lobe (the paper)
  _pad: u32,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> lvl: Level;
@group(0) @binding(2) var rsm_position: texture_2d<f32>;
@group(0) @binding(3) var rsm_normal: texture_2d<f32>;
@group(0) @binding(4) var rsm_flux: texture_2d<f32>;
@group(0) @binding(5) var<storage, read_write> clusters: array<Cluster>;

// A diffuse VPL's emission, the clamped cosine, as a vMF lobe about n: mean cosine
// 0.5749 (sharpness 2.2925, the fit of REFERENCE.md). A GGX reflector's lobe follows the mirror
// direction of the light with sharpness (2/α² − 2)/(4 |ω_in·n|) (the NDF as an SG warped to the
// reflection, taking the dominant normal m̂ = n), its mean cosine from the vMF's
// A(λ) = coth λ − 1/λ. A mixture's lobes add as mean-cosine vectors, like a cluster's.
// A diffuse VPL's emission, the clamped cosine, as a vMF lobe about n: mean cosine
// 0.5749 (sharpness 2.2925, the fit of REFERENCE.md). A GGX reflector's lobe follows the mirror
// direction of the light with sharpness (2/α² − 2)/(4 |ω_in·n|) (the NDF as an SG warped to the
// reflection, taking the dominant normal m̂ = n), its mean cosine from the vMF's
// A(λ) = coth λ − 1/λ.
const DIFFUSE_MEAN_COS: f32 = 0.5749255543539332;

fn glossy_lobe(n: vec3<f32>, w_in: vec3<f32>, alpha: f32) -> vec3<f32> {
  let cos_in = max(dot(n, w_in), 1e-4);
  let sharpness = (2.0 / max(alpha * alpha, 1e-6) - 2.0) / (4.0 * cos_in);
  return vmf_mean_cosine(max(sharpness, 1e-4)) * reflect(-w_in, n);
}

@compute @workgroup_size(8, 8)
fn leaf(@builtin(global_invocation_id) gid: vec3<u32>) {
  let r = u32(frame.rsm.x);
  if (any(gid.xy >= vec2<u32>(r))) {
    return;
  }
  let vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, vec2<i32>(gid.xy), frame);
  var c: Cluster;
  if (vpl.covered) {
    let w = vpl.flux.r + vpl.flux.g + vpl.flux.b;
    // moments about the light's position: keeps S_yy/S_w − |μ|² free of cancellation in
    // scenes far from the origin
    let y = vpl.position - frame.light_pos.xyz;
    let w_in = light_dir_at(frame, vpl.position);
    c.sum_w = w;
    c.sum_wy = w * y;
    // a VPL is a texel-sized patch, not a point: a uniform square of area A has variance A/6
    // (both axes), which keeps a single-VPL cluster's Gaussian finite (no 1/d² singularity)
    c.sum_wyy = w * (dot(y, y) + vpl.area / 6.0);
    // the diffuse part: a clamped cosine (exact for any cluster of coplanar VPLs), or with
    // `lobes` = 1 an SG lobe like the glossy part (Tokuyoshi 2015)
    let d = vpl.shape.diffuse_weight;
    var flux_d = d * vpl.flux;
    var flux_g = (1.0 - d) * vpl.flux;
    var lobe = vec3<f32>(0.0);
    if (d < 1.0) {
      lobe = (1.0 - d) * glossy_lobe(vpl.normal, w_in, vpl.shape.alpha);
    }
    if (lvl.lobes != 0u) {
      lobe += d * DIFFUSE_MEAN_COS * vpl.normal;
      flux_g += flux_d;
      flux_d = vec3<f32>(0.0);
    }
    let w_d = flux_d.r + flux_d.g + flux_d.b;
    let w_g = flux_g.r + flux_g.g + flux_g.b;
    c.sum_wra = w * lobe;
    c.sum_wg = w_g;
    c.flux_glossy = flux_g;
    c.flux_diffuse = flux_d;
    c.sum_wd = w_d;
    c.sum_wn = w_d * vpl.normal;
  }
  clusters[gid.y * r + gid.x] = c;
}

@compute @workgroup_size(8, 8)
fn reduce(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (any(gid.xy >= vec2<u32>(lvl.size))) {
    return;
  }
  let r = u32(frame.rsm.x);
  let src = level_offset(r, lvl.level - 1u);
  let src_size = lvl.size * 2u;
  var c: Cluster;
  for (var k = 0u; k < 4u; k++) {
    let xy = gid.xy * 2u + vec2<u32>(k & 1u, k >> 1u);
    c = cluster_add_scaled(c, clusters[src + xy.y * src_size + xy.x], 1.0);
  }
  clusters[level_offset(r, lvl.level) + gid.y * lvl.size + gid.x] = c;
}
