// ISM pull-push (Marroquim et al. 2007, as used by Ritschel et al. 2008) on each tile's own
// pyramid (level 0 the splatted T×T depths, level l (T/2^l)²; ism_level_offset). One workgroup
// per tile, one dispatch: pull levels 1..L then push L..1 in sequence with storage barriers
// between them, never across tiles. Tiles that are not VPLs (area 0) are EMPTY and stay so:
// they are skipped.
// - pull: a coarse texel is the mean of its valid children whose depth lies within δ_l of the
//   front-most child's (the front surface only);
// - push: a finer texel is replaced by the coarser level's bilinear interpolation (weights
//   9/3/3/1 of its parent and the parent's neighbours towards it, ÷16, renormalised over the valid
//   ones within δ_l of their front-most, inside the tile) where it is empty or lies behind that
//   interpolation by more than δ'_l (a back surface seen through a hole in the front one). An
//   empty texel on a depth edge (the four span more than δ_l) takes the back surface's: the
//   front one's fill widened every silhouette by the holes beside it, and receivers seen past an
//   occluder's edge fell into its shadow. Measured on the Cornell box (160², defaults, no
//   interleave; pairs of VPLs and receivers low on the side walls, against exact segments): the
//   light of visible pairs darkened 4.9 % → 3.3 % (no pull-push: 3.1 %), blocked pairs' light let
//   through 1.60 % → 1.62 %; family instances 12 and 13 let 0.087 and 0.026 through, unchanged.
// δ_l = pull_threshold × d × 2^l × 4/T: the depth range of a surface of slope pull_threshold
// (tan of the incidence angle) across one level-l texel (4/T radians at the map's centre) at
// depth d; δ'_l the same with push_threshold. A threshold independent of the level rejects
// slanted surfaces at coarse levels and then pushes their front-most depth over everything; and
// a push threshold as small as the pull's replaces the far side of every depth edge by the near
// side, 2^l texels wide at level l: measured on the Cornell box (256 VPLs, T = 32, 3 levels) the
// indirect light fell to 0.74 of the reference at push slope 2, 0.91 at 8, 0.94 at 16, against
// 0.95 with empty texels filled only; with every RSM texel a VPL, T = 64, 8192 points per VPL,
// pairs (receiver, VPL) wrongly occluded were 5.3 % at slope 16 against 2.0 % with empty texels
// filled only, and wrongly lit 2.4 % against 2.6 %. Hence the default push_threshold = 0: only
// empty texels are filled (the "farther" rule is kept as an option).
// A fine texel is filled only where its parent is valid (neighbours merely weight the value), so
// a fill stays inside the 2^levels-texel quadtree blocks that hold a splat: holes of that size
// and more stay empty (visible), and open directions are not closed. (With the neighbours also
// filling, the fill crept one coarse texel further per level: the Cornell box's open front was
// closed on 89 % of its texels.)
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<storage, read> params: IsmParams;
@group(0) @binding(1) var<storage, read> vpls: array<IsmVpl>;
@group(0) @binding(2) var<storage, read_write> depth: array<u32>;

const GROUP: u32 = 64u;

// d is near the front-most depth at level l where d ≤ front × reach(l, slope): δ_l. Evaluated
// once per level, not per texel (per texel, with its loads of `params`, it was most of the
// pass on lavapipe: the CPU time per frame fell from ~170 ms to ~45 ms, 256 tiles of 64², 2
// levels).
fn reach(level: u32, slope: f32) -> f32 {
  let footprint = f32(1u << level) * 4.0 / f32(params.tile);
  return 1.0 + slope * footprint;
}

// A weighted mean of the depths of one surface: those within δ_l of the front-most one, or of
// the back-most (push, on a depth edge).
struct Mean {
  sum: f32,
  weight: f32,
}

// m plus depth c with weight w where it lies in [lo, hi] (an EMPTY one never does).
fn add_in(m: Mean, c: u32, w: f32, lo: f32, hi: f32) -> Mean {
  let d = bitcast<f32>(c);
  let ok = (c != ISM_EMPTY) & (d >= lo) & (d <= hi);
  return Mean(select(m.sum, m.sum + w * d, ok), select(m.weight, m.weight + w, ok));
}

fn pull(base: u32, l: u32, li: u32) {
  let size = params.tile >> l;
  let shift = countTrailingZeros(size);  // sizes are powers of 2: no integer division per texel
  let fine = base + ism_level_offset(l - 1u, params.tile);
  let coarse = base + ism_level_offset(l, params.tile);
  let k = reach(l, params.pull_threshold);
  for (var idx = li; idx < size * size; idx += GROUP) {
    let row = fine + 2u * (idx >> shift) * (2u * size) + 2u * (idx & (size - 1u));
    let c0 = depth[row];
    let c1 = depth[row + 1u];
    let c2 = depth[row + 2u * size];
    let c3 = depth[row + 2u * size + 1u];
    let front = min(min(c0, c1), min(c2, c3));
    var out = ISM_EMPTY;
    if (front != ISM_EMPTY) {
      let hi = bitcast<f32>(front) * k;
      let m = add_in(add_in(add_in(add_in(Mean(0.0, 0.0), c0, 1.0, 0.0, hi), c1, 1.0, 0.0, hi),
                            c2, 1.0, 0.0, hi), c3, 1.0, 0.0, hi);
      out = bitcast<u32>(m.sum / m.weight);
    }
    depth[coarse + idx] = out;
  }
}

// Texel q of a coarse level of `size`², EMPTY outside the tile.
fn coarse_at(coarse: u32, size: u32, q: vec2<i32>) -> u32 {
  if (any(q < vec2<i32>(0)) || any(q >= vec2<i32>(i32(size)))) {
    return ISM_EMPTY;
  }
  return depth[coarse + u32(q.y) * size + u32(q.x)];
}

// The thresholds of a push level: reach() of the pull and push slopes, and whether texels
// behind the interpolation are replaced at all.
struct PushRule {
  k: f32,
  k_behind: f32,
  behind: bool,
}

// The farther of two depths, an EMPTY one ignored (EMPTY orders above every depth).
fn far_valid(a: u32, b: u32) -> u32 {
  return select(select(max(a, b), a, b == ISM_EMPTY), b, a == ISM_EMPTY);
}

// The fine texel `cur` (level l − 1) below `parent` (level l) with the parent's neighbours
// towards it, sx, sy and sxy: the interpolation where it is empty or behind it, else itself;
// an empty texel on a depth edge (the four span more than δ_l) interpolates the back surface.
fn push_texel(cur: u32, parent: u32, sx: u32, sy: u32, sxy: u32, rule: PushRule) -> u32 {
  let f = bitcast<f32>(min(min(parent, sx), min(sy, sxy)));
  let k = rule.k;
  let b = bitcast<f32>(far_valid(far_valid(parent, sx), far_valid(sy, sxy)));
  let edge = cur == ISM_EMPTY && b > f * k;
  let lo = select(0.0, b / k, edge);
  let hi = select(f * k, b, edge);
  let m = add_in(add_in(add_in(add_in(Mean(0.0, 0.0), parent, 9.0, lo, hi), sx, 3.0, lo, hi),
                        sy, 3.0, lo, hi), sxy, 1.0, lo, hi);
  let interp = m.sum / m.weight;
  let behind = rule.behind && !(bitcast<f32>(cur) <= interp * rule.k_behind);
  return select(cur, bitcast<u32>(interp), cur == ISM_EMPTY || behind);
}

// One invocation per coarse texel and its 2×2 children; a child's neighbours are read only where
// it may change (most are full: one load). A loop, not four unrolled children: Chromium's
// software WebGPU (tests/test_webgpu_port.py) hung on the unrolled form.
fn push(base: u32, l: u32, li: u32) {
  let size = params.tile >> l;  // coarse level l
  let shift = countTrailingZeros(size);
  let fine = base + ism_level_offset(l - 1u, params.tile);
  let coarse = base + ism_level_offset(l, params.tile);
  let rule = PushRule(reach(l, params.pull_threshold), reach(l, params.push_threshold),
                      params.push_threshold > 0.0);
  for (var idx = li; idx < size * size; idx += GROUP) {
    let parent = depth[coarse + idx];
    if (parent == ISM_EMPTY) {
      continue;  // only where the parent saw a surface: holes do not grow across the quadtree
    }
    let p = vec2<i32>(i32(idx & (size - 1u)), i32(idx >> shift));
    for (var k = 0u; k < 4u; k++) {
      let o = vec2<u32>(k & 1u, k >> 1u);
      let at = fine + (2u * u32(p.y) + o.y) * (2u * size) + 2u * u32(p.x) + o.x;
      let cur = depth[at];
      if (cur != ISM_EMPTY && !rule.behind) {
        continue;  // only empty texels are filled
      }
      let s = vec2<i32>(2 * vec2<i32>(o) - 1);  // towards the child
      let pushed = push_texel(cur, parent, coarse_at(coarse, size, p + vec2<i32>(s.x, 0)),
                              coarse_at(coarse, size, p + vec2<i32>(0, s.y)),
                              coarse_at(coarse, size, p + s), rule);
      if (pushed != cur) {
        depth[at] = pushed;
      }
    }
  }
}

@compute @workgroup_size(64)
fn pull_push(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) li: u32) {
  if (vpls[wg.x].area <= 0.0) {
    return;
  }
  let base = wg.x * params.tile_words;
  for (var l = 1u; l <= params.levels; l++) {
    pull(base, l, li);
    storageBarrier();
    workgroupBarrier();
  }
  for (var l = params.levels; l >= 1u; l--) {
    push(base, l, li);
    storageBarrier();
    workgroupBarrier();
  }
}
