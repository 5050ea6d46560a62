// VSGL construction (Tokuyoshi 2015): one VSGL per cluster of the RSM mip pyramid.
//
// Placement `level` takes every cluster of one mip level (N = (R/2^level)² lights of equal
// texel footprint). Placement `cut` is importance-driven: the coarsest clusters that carry at
// most 2/N of the total flux (T = 2 S_w(root)/N: splitting a parent gives ~2 children above
// T/2 on average, so the cut holds ≈ N lights) and whose normals agree, so bright regions get
// small clusters and dim ones large; the cut partitions the VPLs, so no flux is lost or counted
// twice. It is compacted, coarsest cluster first: `cut_mark` marks the clusters
// top-down and counts each block of BLOCK clusters' members, `cut_scan` sums the counts (one
// workgroup), `cut_build` gives every member its slot and builds its VSGL.
#include "common/frame.wgsl"
#include "common/cluster_tree.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var<storage, read> clusters: array<Cluster>;
@group(0) @binding(3) var<storage, read_write> vsgls: array<Vsgl>;
// [VSGL count, 0, 0, 0, then per cluster of the pyramid: its slot in the cut, NOT_IN_CUT below
// the cut (itself or an ancestor acceptable, not in the cut) or ABOVE_CUT (no acceptable cluster
// on its path to the root, itself included); IN_CUT for the cut's clusters until cut_build]
@group(0) @binding(4) var<storage, read_write> cut: array<u32>;
// per block of BLOCK consecutive clusters: its members in the cut; after cut_scan, the members
// up to and including it
@group(0) @binding(5) var<storage, read_write> blocks: array<u32>;
// cut_mark: the levels one dispatch marks, from `top` down to `bottom`
struct MarkLevels {
  top: u32,
  bottom: u32,
  _pad0: u32,
  _pad1: u32,
}
@group(0) @binding(6) var<storage, read> mark_levels: MarkLevels;
// the VSGLs' sub-lights, NEAR_SUBLIGHTS slots per VSGL (vsgl_shade.wgsl near_weight4), for
// the first arrayLength / NEAR_SUBLIGHTS VSGLs
@group(0) @binding(7) var<storage, read_write> near: array<Vsgl>;

// Clusters per block, each block one invocation's serial loop in cut_mark and cut_build. Blocks
// of 256, counted and scanned in workgroup memory (atomics, barriers), took lavapipe 1.7× (mark)
// and 6× (build) the time of the one-cluster-per-invocation passes they replaced.
const BLOCK: u32 = 64u;
// a cluster's mark (slots are below R² ≤ 2²⁴); only the cut's are replaced, by their slots, so
// that cut_build touches blocks with members only
const NOT_IN_CUT: u32 = 0xffffffffu;
const ABOVE_CUT: u32 = 0xfffffffeu;
const IN_CUT: u32 = 0xfffffffdu;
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
  vsgls[gid.x] = build(gid.x, index, params.level);
}

// The VSGL of cluster `index` at pyramid level `mip`, in `slot`, with its sub-lights: the
// non-empty clusters two levels down (one at level 1, none at the leaves), written to the near
// list where it has room for the slot.
fn build(slot: u32, index: u32, mip: u32) -> Vsgl {
  var v = cluster_vsgl(clusters[index], index, mip);
  if (mip == 0u || (slot + 1u) * NEAR_SUBLIGHTS > arrayLength(&near)) {
    return v;
  }
  let d = sub_lights(index, mip);
  for (var i = 0u; i < d.side * d.side; i++) {
    let sub = descendant(d, i);
    let cs = clusters[sub];
    if (cluster_w(cs) > 0.0) {
      near[slot * NEAR_SUBLIGHTS + v.refine] = cluster_vsgl(cs, sub, d.level);
      v.refine++;
    }
  }
  return v;
}

// A cluster may stand for its VPLs if it carries little enough flux, its VPLs face about one
// way (a large cluster across a box's edge has its mean in the air and lights both faces'
// neighbours as if from there) and lie about one plane: a block of RSM texels across a depth
// edge (a wall's face beside the far wall seen through a door, normals alike) has its mean in
// the air between them and lights whatever is near there as if every VPL were (a 4 × 2 m room's
// spot 17 cm from a wall: 3.7× the reference's indirect light, tests/test_properties.py). A leaf
// (level 0) always may.
// (thickness along the mean normal / σ)², σ² = tr C / 2: tan² 18°, the coherence test's angle
// (a spherical cap whose normals pass that test has about α²/12 < 0.02)
const FLAT: f32 = 0.1;

fn flat(c: Cluster) -> bool {
  return cluster_spread_along(c, normalize(c.sum_wn + cluster_wgn(c)))
         <= FLAT * 0.5 * cluster_spread(c);
}

fn acceptable(index: u32, threshold: f32) -> bool {
  let c = clusters[index];
  let w = cluster_w(c);
  let leaf = index < u32(frame.rsm.x) * u32(frame.rsm.x);
  // small clusters may mix faces: their Gaussian is small, and splitting every cluster along an
  // edge of the RSM down to its texels would multiply the lights
  return leaf || (w <= threshold && ((aligned(c) && (w <= 0.0 || flat(c)))
                                     || w <= 0.125 * threshold));
}

// The pyramid level that cluster `index` belongs to.
fn mip_of(index: u32) -> u32 {
  var n = u32(frame.rsm.x);
  var end = n * n;  // one past the level's last cluster
  var mip = 0u;
  while (index >= end && mip + 1u < params.levels) {
    n = max(n / 2u, 1u);
    end += n * n;
    mip++;
  }
  return mip;
}

// In the cut: acceptable, with no acceptable ancestor — so exactly one cluster on every path
// from the root to a lit leaf (coherence is not monotone along a path, hence the marks from the
// top: a cluster whose parent is in or below the cut is below it without being read). One
// dispatch per level of BLOCK clusters or more, an invocation per block; one invocation for the
// levels above (fewer clusters together than a block). Those levels hold whole blocks, so the
// blocks are BLOCK consecutive cluster indices everywhere.
@compute @workgroup_size(64)
fn cut_mark(@builtin(global_invocation_id) gid: vec3<u32>) {
  let r = u32(frame.rsm.x);
  let first = gid.x * BLOCK;  // within each level
  if (first >= max(r >> mark_levels.bottom, 1u) * max(r >> mark_levels.bottom, 1u)) {
    return;
  }
  let root = cluster_w(clusters[params.clusters - 1u]);
  let threshold = 2.0 * root / f32(params.count);
  var members = 0u;
  for (var above = mark_levels.top + 1u; above > mark_levels.bottom; above--) {
    let l = above - 1u;  // the level
    let n = max(r >> l, 1u);
    let offset = level_offset(r, l);
    let parents = level_offset(r, l + 1u);
    let m = max(n / 2u, 1u);
    for (var j = first; j < min(first + BLOCK, n * n); j++) {
      var parent = ABOVE_CUT;
      if (l + 1u < params.levels) {
        parent = cut[VSGL_CUT_HEADER + parents + (j / n / 2u) * m + (j % n) / 2u];
      }
      var mark = NOT_IN_CUT;
      if (parent == ABOVE_CUT) {
        mark = ABOVE_CUT;
        if (acceptable(offset + j, threshold)) {
          mark = select(NOT_IN_CUT, IN_CUT, cluster_w(clusters[offset + j]) > 0.0);
        }
      }
      cut[VSGL_CUT_HEADER + offset + j] = mark;
      members += select(0u, 1u, mark == IN_CUT);
    }
  }
  blocks[(level_offset(r, mark_levels.bottom) + first) / BLOCK] = members;
}

@compute @workgroup_size(256)
fn cut_scan(@builtin(local_invocation_index) lid: u32) {
  let n = arrayLength(&blocks);
  let chunk = (n + SCAN - 1u) / SCAN;
  let begin = min(lid * chunk, n);
  let end = min(begin + chunk, n);
  var sum = 0u;
  for (var i = begin; i < end; i++) {
    sum += blocks[i];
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
  var before = partial[lid] - sum;
  for (var i = begin; i < end; i++) {
    before += blocks[i];
    blocks[i] = before;
  }
  if (lid == SCAN - 1u) {
    cut[0] = partial[lid];
  }
}

// The cut's clusters of one block: their slots and VSGLs; blocks without members (most) do
// nothing. Coarsest first: a member's slot counts the members after it in cluster-index order
// (the pyramid's levels run from the leaves up), so that where a cut outgrows what follows it
// (the near list's and the visibility maps' room) the finest clusters are the ones left out:
// crease fragments of little flux, and leaves, which have no sub-lights. In index order the cut's
// coarse clusters came last: at --vsgl-count 16 the Cornell box's cut holds 89 VSGLs (5.6×), and
// the 41 past the 48 that had sub-lights included the floor's beside the blocks, whose faces
// went black toward the floor (tools/contacts.py --foot: 0.01-0.06 of the reference's light).
@compute @workgroup_size(64)
fn cut_build(@builtin(global_invocation_id) gid: vec3<u32>) {
  let b = gid.x;
  if (b >= arrayLength(&blocks)) {
    return;
  }
  var before = 0u;  // the members of the blocks before this one
  if (b > 0u) {
    before = blocks[b - 1u];
  }
  if (blocks[b] == before) {
    return;
  }
  var slot = cut[0] - 1u - before;
  for (var i = b * BLOCK; i < min(b * BLOCK + BLOCK, params.clusters); i++) {
    if (cut[VSGL_CUT_HEADER + i] == IN_CUT) {
      cut[VSGL_CUT_HEADER + i] = slot;
      vsgls[slot] = build(slot, i, mip_of(i));
      slot--;
    }
  }
}
