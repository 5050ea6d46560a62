// Visibility of a receiver x (normal n_x) from VPL i at y (normal n) in its imperfect shadow map.
// Reads the module-scope `depth: array<u32>` of the including shader (WebGPU has no storage
// pointers as function arguments); the settings come in an IsmLookup that the caller reads from
// `ism: IsmParams` once per invocation: on lavapipe every storage load is lane by lane (~14 ns
// per float, tools/roofline.py), and the lookup ran per pixel–light pair on 8 of them.
//
// Receiver-plane test (after Isidoro 2006's receiver plane depth bias) instead of a normal offset
// or a slope-scaled bias: the splats store the depth of their own disc's plane along each texel's
// direction (ism_splat.wgsl), so the receiver's own surface appears in texel c at the depth of
// x's plane along c's direction, t_c = (n_x·(x − y)) / (n_x·w_c). Each of the 2×2 texels of the
// bilinear percentage-closer filter is lit where its depth D_c ≥ clamp(t_c, d − F, d) − bias·d
// (d = |x − y|; t_c = d where w_c never meets the plane; an empty texel is lit): a surface in
// front of x's plane along c, or nearer than x, occludes. F = d(1 + cos θ)/T + splat_scale·r is
// the lateral footprint of half a texel at x (the paraboloid's texel angle at x's direction θ is
// 2(1 + cos θ)/T) and a splat: x's own plane counts as itself at most F in front of x. Without
// that bound, on a receiver seen at grazing incidence one texel spans metres of its plane, and a
// texel that sees the same wall on the near side of a partition vouched for x behind it
// (measured: family instance 12's leak 0.29 → 0.23 unbounded, 0.10 bounded by a whole texel).
// Half a texel, not a whole one: an occluder within F + bias·d in front of a grazing receiver is
// not seen, and a partition crossed along a wall is that (instance 12: 0.11 → 0.08 at 96×72, the
// Cornell box unchanged). A texel that shows x's own plane beyond the bound is no occluder
// either: it is left out of the filter (ism_texel).
// Neither earlier form holds at room scale: a depth tolerance of F·tan φ (φ the incidence on x)
// let 55 % of RSM's light through a 10 cm wall; lifting x by F·sin φ along n_x (Holbert 2011)
// moved the lookup of a grazing receiver up to F ≈ d·4/T sideways, 0.3–0.7 m at 6–9 m from the
// VPL with T = 64, past a door's jamb (family instances 12 and 13: 29 % and 52 % of RSM's light
// where the 64-spp reference has none; tests/test_ism.py test_grazing_receivers_behind_a_door_jamb).

struct IsmLookup {
  tile: i32,                 // T
  tile_f: f32,
  tile_words: u32,
  bias: f32,
  splat_radius: f32,         // splat_scale · r: a splat's world radius
}

fn ism_lookup_settings() -> IsmLookup {
  var k: IsmLookup;
  k.tile = i32(ism.tile);
  k.tile_f = f32(ism.tile);
  k.tile_words = ism.tile_words;
  k.bias = ism.bias;
  k.splat_radius = ism.splat_scale * ism.point_radius;
  return k;
}

// The receiver x in the VPL's frame: at distance d, on the plane n·p = h, which counts as x at
// most `near` (F) in front of d.
struct IsmReceiver {
  d: f32,
  n: vec3<f32>,
  h: f32,
  near: f32,
  tolerance: f32,
}

// Texel q of the 2×2 filter as (lit, weight). A texel that shows x's own plane (its depth within
// the tolerance of the plane's along q) more than F in front of x says nothing about x: it is
// left out of the filter (weight 0), where the bound alone called it an occluder. Measured on
// scenes/glossy_receiver.json, a floor seen at 17° from VSGLs on the wall behind it: the bound
// alone dimmed 27 % of the pairs, which had nothing between them, to a mean visibility of 0.93
// (the floor's own splats one texel off x's direction lie several F nearer at that angle).
fn ism_texel(k: IsmLookup, base: u32, q: vec2<i32>, x: IsmReceiver) -> vec2<f32> {
  let t = k.tile;
  let c = clamp(q, vec2<i32>(0), vec2<i32>(t - 1));
  let stored = depth[base + u32(c.y * t + c.x)];
  if (stored == ISM_EMPTY) {
    return vec2<f32>(1.0);
  }
  let s = bitcast<f32>(stored);
  // x's plane along the texel's direction; a direction that never meets it: x's own depth
  let pd = ism_plane_depth(x.n, x.h, vec2<f32>(c) + 0.5, k.tile_f);
  let meets = pd.x * pd.y > 0.0;
  let plane = select(x.d, min(pd.x / pd.y, x.d), meets);
  if (max(plane, x.d - x.near) <= s + x.tolerance) {
    return vec2<f32>(1.0);
  }
  return vec2<f32>(0.0, select(1.0, 0.0, meets && abs(s - plane) <= x.tolerance));
}

fn ism_visibility(k: IsmLookup, i: u32, y: vec3<f32>, n: vec3<f32>, x: vec3<f32>,
                  nx: vec3<f32>) -> f32 {
  let frame = ism_basis(n);
  let local = frame * (x - y);
  let d = length(local);
  let v = local / max(d, 1e-20);
  if (v.z <= 0.0) {
    return 0.0;
  }
  let np = frame * nx;
  let footprint = d * (1.0 + v.z) / k.tile_f + k.splat_radius;
  let r = IsmReceiver(d, np, dot(np, local), footprint, k.bias * d);
  let f = ism_tile_coords(v, k.tile_f) - 0.5;
  let q = vec2<i32>(floor(f));
  let a = f - floor(f);
  let base = i * k.tile_words;
  let w = vec4<f32>((1.0 - a.x) * (1.0 - a.y), a.x * (1.0 - a.y), (1.0 - a.x) * a.y, a.x * a.y);
  let t00 = ism_texel(k, base, q, r);
  let t10 = ism_texel(k, base, q + vec2<i32>(1, 0), r);
  let t01 = ism_texel(k, base, q + vec2<i32>(0, 1), r);
  let t11 = ism_texel(k, base, q + vec2<i32>(1, 1), r);
  let lit = dot(w, vec4<f32>(t00.x, t10.x, t01.x, t11.x));
  let counted = dot(w, vec4<f32>(t00.y, t10.y, t01.y, t11.y));
  // every texel x's own plane: nothing stands in front of it
  return select(1.0, lit / counted, counted > 1e-6);
}
