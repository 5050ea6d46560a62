// Visibility of a receiver x (normal n_x) from VPL i at y (normal n) in its imperfect shadow map.
// Reads the module-scope `depth: array<u32>` of the including shader (WebGPU has no storage
// pointers as function arguments); the settings come in an IsmLookup that the caller reads from
// `ism: IsmParams` once per invocation: on lavapipe every storage load is lane by lane (~14 ns
// per float, tools/roofline.py), and the lookup ran per pixel–light pair on 8 of them.
//
// Normal offset (Holbert 2011) instead of a slope-scaled depth bias: the receiver's own surface,
// splatted into the map, lies within a lateral footprint F of the ray y → x (a texel, d·4/T at
// the map's centre, plus a splat, ~r) and so up to F·tan φ nearer than x (φ the incidence of
// the ray on x). A depth tolerance of F·tan φ grows without bound at grazing incidence and lets
// any occluder within it through (measured: 55 % of RSM's light leaks through a 10 cm wall into
// the next room). Lifting x by F·sin φ along n_x instead puts the lookup point beyond all of its
// own surface's splats, while it stays behind any occluder that the segment to x crosses: only
// occluders within F·sin φ of the receiver (contacts) can be missed.
//     x' = x + n_x · sin φ · (normal_offset · d · 4/T + normal_offset_points · r)
// then p' = R(x' − y), d' = |p'|, the texel of v = p'/d' in the VPL's tile (ism_tile_coords);
// lit if d' ≤ D + bias·d' (D the ISM depth; an empty texel is lit), as a 2×2 bilinear
// percentage-closer filter inside the tile.

struct IsmLookup {
  tile: i32,                 // T
  tile_f: f32,
  tile_words: u32,
  texel_angle: f32,          // 4/T: a texel's angle at the map's centre
  normal_offset: f32,
  points_lift: f32,          // normal_offset_points · r
  bias: f32,
}

fn ism_lookup_settings() -> IsmLookup {
  var k: IsmLookup;
  k.tile = i32(ism.tile);
  k.tile_f = f32(ism.tile);
  k.tile_words = ism.tile_words;
  k.texel_angle = 4.0 / k.tile_f;
  k.normal_offset = ism.normal_offset;
  k.points_lift = ism.normal_offset_points * ism.point_radius;
  k.bias = ism.bias;
  return k;
}

fn ism_lit(k: IsmLookup, base: u32, q: vec2<i32>, d: f32, tolerance: f32) -> f32 {
  let t = k.tile;
  let c = clamp(q, vec2<i32>(0), vec2<i32>(t - 1));
  let stored = depth[base + u32(c.y * t + c.x)];
  return select(0.0, 1.0, stored == ISM_EMPTY || d <= bitcast<f32>(stored) + tolerance);
}

fn ism_visibility(k: IsmLookup, i: u32, y: vec3<f32>, n: vec3<f32>, x: vec3<f32>,
                  nx: vec3<f32>) -> f32 {
  let to_x = x - y;
  let dist = length(to_x);
  let cos_phi = min(abs(dot(nx, to_x)) / max(dist, 1e-20), 1.0);
  let sin_phi = sqrt(1.0 - cos_phi * cos_phi);
  let side = select(1.0, -1.0, dot(nx, to_x) > 0.0);  // n_x turned towards the VPL
  let lift = sin_phi * (k.normal_offset * dist * k.texel_angle + k.points_lift);
  let local = ism_basis(n) * (to_x + side * lift * nx);
  let d = length(local);
  let v = local / max(d, 1e-20);
  if (v.z <= 0.0) {
    return 0.0;
  }
  let f = ism_tile_coords(v, k.tile_f) - 0.5;
  let q = vec2<i32>(floor(f));
  let a = f - floor(f);
  let base = i * k.tile_words;
  let tol = k.bias * d;
  return mix(mix(ism_lit(k, base, q, d, tol), ism_lit(k, base, q + vec2<i32>(1, 0), d, tol), a.x),
             mix(ism_lit(k, base, q + vec2<i32>(0, 1), d, tol),
                 ism_lit(k, base, q + vec2<i32>(1, 1), d, tol), a.x),
             a.y);
}
