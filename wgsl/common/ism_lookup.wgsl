// Visibility of a receiver x (normal n_x) from VPL i at y (normal n) in its imperfect shadow map.
// Reads the module-scope `ism: IsmParams` and `depth: array<u32>` of the including shader
// (WebGPU has no storage pointers as function arguments).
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

fn ism_lit(base: u32, q: vec2<i32>, d: f32, tolerance: f32) -> f32 {
  let t = i32(ism.tile);
  let c = clamp(q, vec2<i32>(0), vec2<i32>(t - 1));
  let stored = depth[base + u32(c.y * t + c.x)];
  return select(0.0, 1.0, stored == ISM_EMPTY || d <= bitcast<f32>(stored) + tolerance);
}

fn ism_visibility(i: u32, y: vec3<f32>, n: vec3<f32>, x: vec3<f32>, nx: vec3<f32>) -> f32 {
  let to_x = x - y;
  let dist = length(to_x);
  let cos_phi = min(abs(dot(nx, to_x)) / max(dist, 1e-20), 1.0);
  let sin_phi = sqrt(1.0 - cos_phi * cos_phi);
  let side = select(1.0, -1.0, dot(nx, to_x) > 0.0);  // n_x turned towards the VPL
  let lift = sin_phi * (ism.normal_offset * dist * (4.0 / f32(ism.tile))
                        + ism.normal_offset_points * ism.point_radius);
  let local = ism_basis(n) * (to_x + side * lift * nx);
  let d = length(local);
  let v = local / max(d, 1e-20);
  if (v.z <= 0.0) {
    return 0.0;
  }
  let f = ism_tile_coords(v, f32(ism.tile)) - 0.5;
  let q = vec2<i32>(floor(f));
  let a = f - floor(f);
  let base = i * ism.tile_words;
  let tol = ism.bias * d;
  return mix(mix(ism_lit(base, q, d, tol), ism_lit(base, q + vec2<i32>(1, 0), d, tol), a.x),
             mix(ism_lit(base, q + vec2<i32>(0, 1), d, tol), ism_lit(base, q + vec2<i32>(1, 1), d, tol), a.x),
             a.y);
}
