// RSM mip pyramid (compute): every RSM texel becomes a cluster of one VPL (`leaf_cluster`).
// `leaf` makes the 4×4 leaves of an RSM block and sums them into levels 1 and 2 in registers;
// `reduce` sums 2×2 clusters of level L into L+1, one dispatch per level above level 2, where
// few clusters are left to read back. Every cluster made is written. A parent is
// ((c00 + c10) + c01) + c11, its children in that order (`sum4`). No workgroup memory: on
// lavapipe a workgroup reduction's barriers cost more than the round trips they save
// (rsm_mips.py). Positions are relative to the light (see `leaf_cluster`).
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/cluster.wgsl"
#include "common/sg.wgsl"

struct Level {
  level: u32,   // the level `reduce` sums (`leaf`: 0)
  size: u32,    // its width (= height) in clusters
  lobes: u32,   // leaves: 0 = diffuse part as a clamped cosine, 1 = as an SG lobe (the paper)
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
const DIFFUSE_MEAN_COS: f32 = 0.5749255543539332;

fn glossy_lobe(n: vec3<f32>, w_in: vec3<f32>, alpha: f32) -> vec3<f32> {
  let cos_in = max(dot(n, w_in), 1e-4);
  let sharpness = (2.0 / max(alpha * alpha, 1e-6) - 2.0) / (4.0 * cos_in);
  return vmf_mean_cosine(max(sharpness, 1e-4)) * reflect(-w_in, n);
}

// The cluster of the one VPL of an RSM texel.
fn leaf_cluster(texel: vec2<u32>) -> Cluster {
  let vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, vec2<i32>(texel), frame);
  var c: Cluster;
  if (vpl.covered) {
    let w = vpl.flux.r + vpl.flux.g + vpl.flux.b;
    // moments about the light's position: keeps S_yy/S_w − |μ|² free of cancellation in
    // scenes far from the origin
    let y = vpl.position - frame.light_pos.xyz;
    let w_in = light_dir_at(frame, vpl.position);
    c.sum_wy = w * y;
    // a VPL is a texel-sized patch, not a point: a uniform square of area A has variance A/12
    // along each axis in its plane, (A/12)(I − n nᵀ), none along n; its trace A/6 keeps a
    // single-VPL cluster's Gaussian finite (no 1/d² singularity)
    let n = vpl.normal;
    let spread = vpl.area / 12.0;
    c.sum_wyy = w * (y * y + spread * (1.0 - n * n));
    c.sum_wyy_xy = w * (y.x * y.y - spread * n.x * n.y);
    c.sum_wyy_yz = w * (y.y * y.z - spread * n.y * n.z);
    c.sum_wyy_zx = w * (y.z * y.x - spread * n.z * n.x);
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
    c.flux_glossy = flux_g;
    c.flux_diffuse = flux_d;
    c.sum_wn = w_d * vpl.normal;
    let wgn = w_g * vpl.normal;
    c.sum_wgn_x = wgn.x;
    c.sum_wgn_y = wgn.y;
    c.sum_wgn_z = wgn.z;
  }
  return c;
}

// The sum of a 2×2 block's clusters in the pyramid's order. It starts from the first child, not
// from 0 + c00: the one-dispatch-per-level pyramid compiled 0 + c00 to c00 (a −0 stays −0), and
// these are its sums bit for bit.
fn sum4(c00: Cluster, c10: Cluster, c01: Cluster, c11: Cluster) -> Cluster {
  return cluster_add_scaled(cluster_add_scaled(cluster_add_scaled(c00, c10, 1.0), c01, 1.0),
                            c11, 1.0);
}

fn store(level: u32, xy: vec2<u32>, c: Cluster) -> Cluster {
  let r = u32(frame.rsm.x);
  clusters[level_offset(r, level) + xy.y * (r >> level) + xy.x] = c;
  return c;
}

fn leaf_at(t: vec2<u32>) -> Cluster {
  return store(0u, t, leaf_cluster(t));
}

// The level-1 cluster of the 2×2 leaves from texel t, straight-line: llvmpipe masks every
// register write inside a loop, which made the same sums in loops cost 1.5-2× as much.
fn leaf_quad(t: vec2<u32>) -> Cluster {
  return store(1u, t / 2u, sum4(leaf_at(t), leaf_at(t + vec2<u32>(1u, 0u)),
                                leaf_at(t + vec2<u32>(0u, 1u)), leaf_at(t + vec2<u32>(1u, 1u))));
}

// The level-2 cluster of the 4×4 leaves from texel 4·gid. Its four quads in a loop, not
// unrolled: sixteen copies of `leaf_cluster` took lavapipe 2.5 s to compile (without Mesa's
// shader cache), four 0.9 s, for 15 % more time per frame.
@compute @workgroup_size(8, 8)
fn leaf(@builtin(global_invocation_id) gid: vec3<u32>) {
  let t = 4u * gid.xy;
  if (any(t >= vec2<u32>(u32(frame.rsm.x)))) {
    return;
  }
  var c2: Cluster;
  for (var q = 0u; q < 4u; q++) {
    let c1 = leaf_quad(t + 2u * vec2<u32>(q & 1u, q >> 1u));
    if (q == 0u) {
      c2 = c1;  // the first child, as in sum4
    } else {
      c2 = cluster_add_scaled(c2, c1, 1.0);
    }
  }
  store(2u, gid.xy, c2);
}

// One cluster of level lvl.level + 1 from its 2×2 children (reading a cluster back costs ~3×
// writing one, see rsm_mips.py; above level 2 there are few).
@compute @workgroup_size(8, 8)
fn reduce(@builtin(global_invocation_id) gid: vec3<u32>) {
  let n = lvl.size / 2u;
  if (any(gid.xy >= vec2<u32>(n))) {
    return;
  }
  let offset = level_offset(u32(frame.rsm.x), lvl.level);
  let src = offset + 2u * gid.y * lvl.size + 2u * gid.x;
  clusters[offset + lvl.size * lvl.size + gid.y * n + gid.x] =
      sum4(clusters[src], clusters[src + 1u], clusters[src + lvl.size],
           clusters[src + lvl.size + 1u]);
}
