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
#include "common/cluster.wgsl"
#include "common/vsgl_from_cluster.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var<storage, read> clusters: array<Cluster>;
@group(0) @binding(3) var<storage, read_write> vsgls: array<Vsgl>;
// [VSGL count, 0, 0, 0, then per cluster of the pyramid: its slot in the cut, or NOT_IN_CUT]
@group(0) @binding(4) var<storage, read_write> cut: array<u32>;

const NOT_IN_CUT: u32 = 0xffffffffu;
const SCAN: u32 = 256u;
var<workgroup> partial: array<u32, 256>;

@compute @workgroup_size(64)
fn level(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x == 0u) {
    cut[0] = params.count;
  }
  if (gid.x >= params.count) {
    return;
  }
  let index = level_offset(u32(frame.rsm.x), params.level) + gid.x;
  vsgls[gid.x] = vsgl_from_cluster(clusters[index], frame.light_pos.xyz, index);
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
    vsgls[slot] = vsgl_from_cluster(clusters[gid.x], frame.light_pos.xyz, gid.x);
  }
}
