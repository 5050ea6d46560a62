// VSGL construction (Tokuyoshi 2015): one VSGL per cluster of the RSM mip pyramid.
//
// Placement `level` takes every cluster of one mip level (N = (R/2^level)² lights of equal
// texel footprint). Placement `cut` is importance-driven: the coarsest clusters that carry at
// most 2/N of the total flux (T = 2 S_w(root)/N: splitting a parent gives ~2 children above
// T/2 on average, so the cut holds ≈ N lights) and whose normals agree, so bright regions get
// small clusters and dim ones large; the cut partitions the VPLs, so no flux is lost or counted
// twice. It is compacted in a deterministic order: `cut_mark` flags
// the clusters, `cut_scan` turns the flags into slots (one workgroup), `cut_build` fills them.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/cluster.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var<storage, read> clusters: array<Cluster>;
@group(0) @binding(3) var<storage, read_write> vsgls: array<Vsgl>;
// [VSGL count, 0, 0, 0, then per cluster of the pyramid: its slot in the cut, or NOT_IN_CUT]
@group(0) @binding(4) var<storage, read_write> cut: array<u32>;

const NOT_IN_CUT: u32 = 0xffffffffu;
const SCAN: u32 = 256u;
var<workgroup> partial: array<u32, 256>;

fn make_vsgl(c: Cluster) -> Vsgl {
  var v: Vsgl;
  v.variance = 1.0;  // an empty cluster: zero flux, finite everything else
  v.inv_variance = 1.0;
  if (c.sum_w > 0.0) {
    let mu = c.sum_wy / c.sum_w;
    let d2_light = dot(mu, mu);
    v.mean = mu + frame.light_pos.xyz;
    // σ² ≥ |μ|²·2⁻⁴¹ (the author's clamp): numerically never a delta
    v.variance = max(0.5 * (c.sum_wyy / c.sum_w - d2_light), d2_light * 4.5e-13);
    v.inv_variance = 1.0 / v.variance;
    let spatial = 1.0 / (2.0 * PI * v.variance);
    let len_a = length(c.sum_wra);
    v.axis = select(vec3<f32>(0.0, 1.0, 0.0), c.sum_wra / len_a, len_a > 0.0);
    v.sharpness = sharpness_from_mean_cosine(len_a / max(c.sum_wg, 1e-30));
    // I_g(ω) = S_Φg G(ω; ξ, λ) / ∫G integrates to S_Φg
    v.glossy = c.flux_glossy * spatial / sg_unit_integral(v.sharpness);
    v.normal = c.sum_wn / max(c.sum_wd, 1e-30);
    v.diffuse = c.flux_diffuse * spatial / PI;
  }
  return v;
}

@compute @workgroup_size(64)
fn level(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x == 0u) {
    cut[0] = params.count;
  }
  if (gid.x >= params.count) {
    return;
  }
  vsgls[gid.x] = make_vsgl(clusters[level_offset(u32(frame.rsm.x), params.level) + gid.x]);
}

// The parent of pyramid cluster `index` (NOT_IN_CUT for the root).
fn parent_of(index: u32) -> u32 {
  let r = u32(frame.rsm.x);
  var offset = 0u;
  var n = r;
  for (var l = 0u; l + 1u < params.levels; l++) {
    if (index < offset + n * n) {
      let local = index - offset;
      let x = local % n;
      let y = local / n;
      let m = max(n / 2u, 1u);
      return offset + n * n + (y / 2u) * m + x / 2u;
    }
    offset += n * n;
    n = max(n / 2u, 1u);
  }
  return NOT_IN_CUT;
}

// A cluster may stand for its VPLs if it carries little enough flux and its VPLs face about one
// way (a large cluster across a box's edge has its mean in the air and lights both faces'
// neighbours as if from there); a leaf (level 0) always may.
const COHERENT: f32 = 0.95;  // |Σ w_d n| / Σ w_d: normals within ~18° of their mean

fn acceptable(index: u32, threshold: f32) -> bool {
  let c = clusters[index];
  let aligned = c.sum_wd <= 0.0 || length(c.sum_wn) >= COHERENT * c.sum_wd;
  let leaf = index < u32(frame.rsm.x) * u32(frame.rsm.x);
  // small clusters may mix faces: their Gaussian is small, and splitting every cluster along an
  // edge of the RSM down to its texels would multiply the lights
  return leaf || (c.sum_w <= threshold && (aligned || c.sum_w <= 0.125 * threshold));
}

// In the cut: acceptable, with no acceptable ancestor — so exactly one cluster on every path
// from the root to a lit leaf (coherence is not monotone along a path, hence the walk up).
@compute @workgroup_size(64)
fn cut_mark(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x >= params.clusters) {
    return;
  }
  let root = clusters[params.clusters - 1u].sum_w;
  let threshold = 2.0 * root / f32(params.count);
  var in_cut = clusters[gid.x].sum_w > 0.0 && acceptable(gid.x, threshold);
  var up = parent_of(gid.x);
  while (in_cut && up != NOT_IN_CUT) {
    in_cut = !acceptable(up, threshold);
    up = parent_of(up);
  }
  cut[VSGL_CUT_HEADER + gid.x] = select(0u, 1u, in_cut);
}

@compute @workgroup_size(256)
fn cut_scan(@builtin(local_invocation_index) lid: u32) {
  let n = params.clusters;
  let chunk = (n + SCAN - 1u) / SCAN;
  let begin = min(lid * chunk, n);
  let end = min(begin + chunk, n);
  var sum = 0u;
  for (var i = begin; i < end; i++) {
    sum += cut[VSGL_CUT_HEADER + i];
  }
  partial[lid] = sum;  // written before any read: lavapipe keeps workgroup memory between groups
  workgroupBarrier();
  // inclusive Hillis–Steele scan of the 256 chunk sums
  for (var step = 1u; step < SCAN; step *= 2u) {
    var add = 0u;
    if (lid >= step) {
      add = partial[lid - step];
    }
    workgroupBarrier();
    partial[lid] += add;
    workgroupBarrier();
  }
  var slot = partial[lid] - sum;
  for (var i = begin; i < end; i++) {
    let flag = cut[VSGL_CUT_HEADER + i];
    cut[VSGL_CUT_HEADER + i] = select(NOT_IN_CUT, slot, flag == 1u);
    slot += flag;
  }
  if (lid == SCAN - 1u) {
    cut[0] = partial[lid];
  }
}

@compute @workgroup_size(64)
fn cut_build(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x >= params.clusters) {
    return;
  }
  let slot = cut[VSGL_CUT_HEADER + gid.x];
  if (slot != NOT_IN_CUT) {
    vsgls[slot] = make_vsgl(clusters[gid.x]);
  }
}
