// ISM splatting (Ritschel et al. 2008) without geometry shaders: a compute dispatch over
// (point k of VPL i's subset, VPL i). VPL i's subset is the window of M consecutive points from
// hash(vpl.window) in the randomly ordered cloud (ism_settings.py), fixed for ever. A point p seen from the
// VPL at y with frame R (z along the VPL's normal): p' = R(p − y), d = |p'|, v = p'/d; culled
// behind the VPL and on its own plane (p'.z < r/2, r the point radius: such points can only hide
// grazing directions, and the f16 normals of the RSM and non-planar quads would otherwise put the
// VPL's own surface on the map's rim); paraboloid uv = v.xy / (1 + v.z) into the VPL's T×T tile.
// Depth d (world units; positive f32 bits order like the values) by atomicMin into the tile's
// level 0. Splat radius from distance: the point's disc (radius r, normal n_p) subtends
// ω = π r² |cos β| / d² (β between n_p and the ray), and the paraboloid maps solid angle to uv
// area at dω/duv = (1 + cos θ)², so a round splat of the same area has uv radius
// r √|cos β| / (d (1 + v.z)), i.e. T r √|cos β| / (2 d (1 + v.z)) texels (× splat_scale, at
// most splat_max). Equal-area splats cover a surface splat_scale² times on average at any angle
// (holes ≈ e^(−splat_scale²) of it, for pull-push), and do not dilate silhouettes seen edge-on
// as full discs would (measured: false occlusion near walls next to VPLs).
#include "common/frame.wgsl"
#include "common/random.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: IsmParams;
@group(0) @binding(2) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> vpls: array<IsmVpl>;
@group(0) @binding(4) var<storage, read_write> depth: array<atomic<u32>>;


@compute @workgroup_size(64)
fn clear(@builtin(global_invocation_id) gid: vec3<u32>) {
  let t = params.tile;
  if (gid.x >= t * t || gid.y >= params.vpl_count) {
    return;
  }
  atomicStore(&depth[gid.y * params.tile_words + gid.x], ISM_EMPTY);
}

@compute @workgroup_size(64)
fn splat(@builtin(global_invocation_id) gid: vec3<u32>) {
  let k = gid.x;
  let i = gid.y;
  if (k >= params.points_per_vpl || i >= params.vpl_count) {
    return;
  }
  let vpl = vpls[i];
  if (vpl.area <= 0.0) {
    return;
  }
  let j = (k + pcg_hash(vpl.window ^ pcg_hash(params.seed))) % params.points;
  let local = ism_basis(vpl.normal) * (points[2u * j].xyz - vpl.position);
  let d = length(local);
  if (d <= 0.0) {
    return;
  }
  let v = local / d;
  if (local.z < 0.5 * params.point_radius) {
    return;  // behind the VPL, or on its own plane
  }
  let cos_b = abs(dot(ism_basis(vpl.normal) * points[2u * j + 1u].xyz, v));
  let tile = f32(params.tile);
  let c = ism_tile_coords(v, tile);
  let r = min(params.splat_scale * tile * params.point_radius * sqrt(cos_b)
              / (2.0 * d * (1.0 + v.z)), params.splat_max);
  let t = i32(params.tile);
  let centre = vec2<i32>(floor(c));
  let reach = i32(ceil(r));
  let base = i * params.tile_words;
  let bits = bitcast<u32>(d);
  for (var dy = -reach; dy <= reach; dy++) {
    for (var dx = -reach; dx <= reach; dx++) {
      let q = centre + vec2<i32>(dx, dy);
      let off = vec2<f32>(q) + 0.5 - c;
      if (any(q < vec2<i32>(0)) || any(q >= vec2<i32>(t))) {
        continue;
      }
      if ((dx != 0 || dy != 0) && dot(off, off) > r * r) {
        continue;
      }
      atomicMin(&depth[base + u32(q.y * t + q.x)], bits);
    }
  }
}
