// ISM pull-push (Marroquim et al. 2007, as used by Ritschel et al. 2008) on each tile's own
// pyramid (level 0 the splatted T×T depths, level l (T/2^l)²; ism_level_offset). One workgroup
// per tile, levels in sequence with storage barriers between them: never across tiles.
// - pull: a coarse texel is the mean of its valid children whose depth lies within δ_l of the
//   front-most child's (the front surface only);
// - push: a finer texel is replaced by the coarser level's bilinear interpolation (weights
//   9/3/3/1 of its parent and the parent's neighbours towards it, ÷16, renormalised over the valid
//   ones within δ_l of their front-most, inside the tile) where it is empty or lies behind that
//   interpolation by more than δ'_l (a back surface seen through a hole in the front one).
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
#include "common/frame.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: IsmParams;
@group(0) @binding(2) var<storage, read_write> depth: array<u32>;

fn near_by(d: f32, front: f32, level: u32, slope: f32) -> bool {
  let footprint = f32(1u << level) * 4.0 / f32(params.tile);
  return d <= front * (1.0 + slope * footprint);
}

fn near(d: f32, front: f32, level: u32) -> bool {
  return near_by(d, front, level, params.pull_threshold);
}

@compute @workgroup_size(64)
fn pull(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) li: u32) {
  let base = wg.x * params.tile_words;
  for (var l = 1u; l <= params.levels; l++) {
    let size = params.tile >> l;
    let fine = base + ism_level_offset(l - 1u, params.tile);
    let coarse = base + ism_level_offset(l, params.tile);
    for (var idx = li; idx < size * size; idx += 64u) {
      let x = idx % size;
      let y = idx / size;
      var c: array<u32, 4>;
      var front = ISM_EMPTY;
      for (var k = 0u; k < 4u; k++) {
        c[k] = depth[fine + (2u * y + k / 2u) * (2u * size) + 2u * x + k % 2u];
        front = min(front, c[k]);
      }
      var out = ISM_EMPTY;
      if (front != ISM_EMPTY) {
        let f = bitcast<f32>(front);
        var sum = 0.0;
        var n = 0.0;
        for (var k = 0u; k < 4u; k++) {
          if (c[k] != ISM_EMPTY && near(bitcast<f32>(c[k]), f, l)) {
            sum += bitcast<f32>(c[k]);
            n += 1.0;
          }
        }
        out = bitcast<u32>(sum / n);
      }
      depth[coarse + idx] = out;
    }
    storageBarrier();
    workgroupBarrier();
  }
}

@compute @workgroup_size(64)
fn push(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) li: u32) {
  let base = wg.x * params.tile_words;
  for (var l = params.levels; l >= 1u; l--) {
    let size = params.tile >> l;  // coarse level l
    let fsize = 2u * size;        // fine level l − 1
    let fine = base + ism_level_offset(l - 1u, params.tile);
    let coarse = base + ism_level_offset(l, params.tile);
    for (var idx = li; idx < fsize * fsize; idx += 64u) {
      let fx = i32(idx % fsize);
      let fy = i32(idx / fsize);
      let p = vec2<i32>(fx / 2, fy / 2);
      let s = vec2<i32>(select(-1, 1, (fx & 1) == 1), select(-1, 1, (fy & 1) == 1));
      let q = array<vec2<i32>, 4>(p, p + vec2<i32>(s.x, 0), p + vec2<i32>(0, s.y), p + s);
      let w = array<f32, 4>(9.0, 3.0, 3.0, 1.0);
      var c: array<u32, 4>;
      var front = ISM_EMPTY;
      for (var k = 0u; k < 4u; k++) {
        c[k] = ISM_EMPTY;
        if (all(q[k] >= vec2<i32>(0)) && all(q[k] < vec2<i32>(i32(size)))) {
          c[k] = depth[coarse + u32(q[k].y) * size + u32(q[k].x)];
        }
        front = min(front, c[k]);
      }
      if (c[0] == ISM_EMPTY) {
        continue;  // only where the parent saw a surface: holes do not grow across the quadtree
      }
      let f = bitcast<f32>(front);
      var sum = 0.0;
      var wsum = 0.0;
      for (var k = 0u; k < 4u; k++) {
        if (c[k] != ISM_EMPTY && near(bitcast<f32>(c[k]), f, l)) {
          sum += w[k] * bitcast<f32>(c[k]);
          wsum += w[k];
        }
      }
      let interp = sum / wsum;
      let cur = depth[fine + idx];
      let behind = params.push_threshold > 0.0
                   && !near_by(bitcast<f32>(cur), interp, l, params.push_threshold);
      if (cur == ISM_EMPTY || behind) {
        depth[fine + idx] = bitcast<u32>(interp);
      }
    }
    storageBarrier();
    workgroupBarrier();
  }
}
