// ISM's near field (the split: common/ism_near.wgsl): the light of the RSM texels around
// x, each × w(x, t), without visibility (within the VPLs' spacing, centimetres at the Cornell
// box's scale), added to the VPLs' share (ism_shade.wgsl, then the interleave's blur). Every
// near_stride-th texel of the window in each axis, the same grid for every receiver (so the
// sum moves smoothly with x), each standing for the stride² texels of its cell, and shaded as
// the patch that cell is on its surface, not as a point (cell_radiance): the floor beside a
// wall's foot lies within a cell's width of the receivers there, where a point's cos·cos/d²
// peaked at the gathered texels (a line of bright dots along every base) and its d² clamp cut
// what lay between them. Measured (tools/contacts.py, Cornell box 256², 64 spp): relMSE within
// 4 px of the creases 0.0075 → 0.0048, light on upright faces 0-5 mm above the floor 0.78 →
// 0.85 of the reference's, 1-2 cm 1.05 → 1.00; the pass 22 → 33-40 ms of a 190-210 ms frame
// (lavapipe, 128²). A cell across a crease within two of its sides of x is shaded as its four
// quarters instead, each on its own surface (flat_cell, the second loop in main).
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/ism_params.wgsl"
#include "common/ism_near.wgsl"
#include "common/patch.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> ism: IsmParams;
@group(0) @binding(2) var<storage, read> cdf: array<f32>;  // ism_vpls.wgsl: W at R² + R − 1
@group(0) @binding(3) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(4) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(5) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(6) var rsm_position: texture_2d<f32>;
@group(0) @binding(7) var rsm_normal: texture_2d<f32>;
@group(0) @binding(8) var rsm_flux: texture_2d<f32>;
@group(0) @binding(9) var far: texture_2d<f32>;  // the VPLs' share
@group(0) @binding(10) var indirect_out: texture_storage_2d<rgba32float, write>;

// The light that the cell of `cells` texels around texel vpl sends to s: the texel's footprint
// on its surface × √cells a side as a patch of constant radiance Φ·f_p / A (common/patch.wgsl).
// Next to a wall's foot a cell subtends up to half the hemisphere.
fn cell_radiance(vpl: Vpl, cells: f32, s: Surface, v: vec3<f32>) -> vec3<f32> {
  let to_cell = vpl.position - s.position;
  let l_p = light_dir_at(frame, vpl.position);
  let w = normalize(to_cell);
  // s in front of the cell's surface, by more than 1 % of its side: a receiver on that very
  // surface (seen from behind: a camera inside a block, a panel's unlit face; or from the front)
  // lies on the plane up to rounding, where the polygon would fill its hemisphere
  // (tests/test_properties.py: a camera inside a block got 65× the reference's light)
  if (-dot(vpl.normal, to_cell) <= 0.01 * sqrt(vpl.area * cells)) {
    return vec3<f32>(0.0);
  }
  // the image plane's square carried along the light's rays onto y's plane
  let p = texel_footprint(frame, vpl.position, vpl.normal, 0.5 * sqrt(cells));
  let radiance = vpl.flux * brdf_eval(vpl.shape, vpl.normal, l_p, -w) / vpl.area;
  return brdf_eval(s.material, s.normal, w, v) * radiance * patch_cosine(to_cell, p, s.normal);
}

// Whether the cell around `texel` (its centre's VPL `vpl`) lies on one surface: its two
// diagonal corners (h texels off) on its centre's plane. A cell whose centre lies on one side of
// a crease carries the texels beyond it on its own plane (clipped where they fall behind the
// receiver): at a face's foot the cells across the corner lit the lowest 5 mm 0.84× the
// reference's; their quarters 0.91× (Cornell box 256², 64 spp; the contact band's relMSE 0.0043
// → 0.0033), for 1.0-1.4× the pass's time on lavapipe (A/B at 128² and 256²). Far from x,
// beyond two of its sides, which surface its texels lie on hardly matters, and a cell is not
// split there.
fn flat_cell(vpl: Vpl, texel: vec2<i32>, h: i32, size: i32) -> bool {
  let a = textureLoad(rsm_position, clamp(texel - h, vec2<i32>(0), vec2<i32>(size - 1)), 0);
  let b = textureLoad(rsm_position, clamp(texel + h, vec2<i32>(0), vec2<i32>(size - 1)), 0);
  let da = a.xyz - vpl.position;
  let db = b.xyz - vpl.position;
  return a.w > 0.0 && b.w > 0.0 && abs(dot(vpl.normal, da)) <= 0.1 * length(da)
      && abs(dot(vpl.normal, db)) <= 0.1 * length(db);
}

// w(x, t) × the light of the cell of `cells` texels around texel t (its VPL `vpl`).
fn gathered(k: IsmNear, per_weight: f32, vpl: Vpl, texel: vec2<i32>, cells: f32, s: Surface,
            v: vec3<f32>) -> vec3<f32> {
  let w_t = vpl.flux.r + vpl.flux.g + vpl.flux.b;
  if (!vpl.covered || w_t <= 0.0) {
    return vec3<f32>(0.0);
  }
  let w = ism_near_weight(k, vec2<f32>(texel), s.position, vpl.position,
                          vpl.area * per_weight / w_t);
  if (w <= 0.0) {
    return vec3<f32>(0.0);
  }
  return w * cell_radiance(vpl, cells, s, v);
}

// The cells a receiver splits at most (the rest are shaded whole): within two sides of x a
// crease crosses a few; a corner of three faces, more.
const SPLIT_LIST: u32 = 8u;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let px = vec2<i32>(gid.xy);
  if (any(gid.xy >= textureDimensions(indirect_out))) {
    return;
  }
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  var radiance = textureLoad(far, px, 0).rgb;
  if (s.covered) {
    let v = normalize(frame.eye.xyz - s.position);
    let k = ism_near_settings(s.position);
    let r = i32(ism.rsm_size);
    // a VPL at t stands for area_t × W / (N w_t), w_t = Φ.r + Φ.g + Φ.b as stored (read_vpl
    // scales the stored Φ by light_cone.w · rsm.z)
    let per_weight = cdf[ism.rsm_size * ism.rsm_size + ism.rsm_size - 1u] *
                     (frame.light_cone.w * frame.rsm.z) / f32(ism.vpl_count);
    let stride = i32(ism.near_stride);
    let cell = f32(stride * stride);
    let first = vec2<i32>(ceil((k.centre - k.half - 0.5) / f32(stride))) * stride;
    let cells = 2 * i32(ceil(k.half / f32(stride))) + 1;
    var sum = vec3<f32>(0.0);
    // first the cells, those across a crease near x only listed (a loop that splits, inside
    // this one, took lavapipe 2.5-3× the pass's time even where it split nothing: the untaken
    // branch runs under a mask), then the listed cells' quarters
    var split: array<vec2<i32>, SPLIT_LIST>;
    var n = 0u;
    for (var j = 0; j < cells * cells; j++) {
      let texel = first + vec2<i32>(j % cells, j / cells) * stride;
      if (any(texel < vec2<i32>(0)) || any(texel >= vec2<i32>(r))) {
        continue;
      }
      let vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, texel, frame);
      let to_x = s.position - vpl.position;
      if (stride >= 2 && n < SPLIT_LIST && vpl.covered
          && dot(to_x, to_x) <= 4.0 * vpl.area * cell && !flat_cell(vpl, texel, stride / 2, r)) {
        split[n] = texel;
        n++;
        continue;
      }
      sum += gathered(k, per_weight, vpl, texel, cell, s, v);
    }
    // the cells across a crease near x: their four quarters, each on its own surface
    let q = max(stride / 4, 1);
    for (var i = 0u; i < 4u * n; i++) {
      let c = split[i / 4u];
      let t = clamp(c + vec2<i32>(select(-q, q, (i & 1u) != 0u), select(-q, q, (i & 2u) != 0u)),
                    vec2<i32>(0), vec2<i32>(r - 1));
      let vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, t, frame);
      sum += gathered(k, per_weight, vpl, t, 0.25 * cell, s, v);
    }
    radiance += sum;
  }
  textureStore(indirect_out, px, vec4<f32>(radiance, 1.0));
}
