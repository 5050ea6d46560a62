// A patch of the light view's surfaces, for receivers too near it to see it as a point: a block
// of RSM texels as the parallelogram it covers on its plane, of constant radiance, and the
// projected solid angle it subtends at a receiver by Lambert's formula (Baum et al. 1989), after
// clipping it to the receiver's hemisphere (Sutherland–Hodgman, ≤ 5 corners). Far away this is
// a point's cos_p·cos_x·A / d²; it stays finite at d → 0 without a clamp, and patches side by side
// sum to their union, where points (and Gaussians, which are as wide as a patch's own spread)
// peak at their centres: a line of bright dots along every base. Shared by ISM's near field
// (ism_near.wgsl cell_radiance, its cells) and VSGL's (vsgl_shade.wgsl, the sub-lights).
// Needs frame.wgsl.

// A side of the light view's texel at y, in the light's image plane, as a world vector: the
// view's right (row 0 of light_view_proj) or up (row 1) axis × the texel's size there.
fn texel_edge(f: Frame, row: vec3<f32>, y: vec3<f32>) -> vec3<f32> {
  var side = 2.0 * f.light_cone.z * f.rsm.y;  // orthographic: 2 · half side / R
  if (!view_is_ortho(f)) {
    side *= dot(y - f.light_pos.xyz, f.light_axis.xyz);  // 2 · tan(half fov) · depth / R
  }
  return normalize(row) * side;
}

// The half-edges of the patch around y on the plane of normal n (facing the light): the image
// plane's texel square × `half_side` texels each way, carried along the light's rays onto it.
struct Footprint {
  eu: vec3<f32>,
  ev: vec3<f32>,
}

fn texel_footprint(f: Frame, y: vec3<f32>, n: vec3<f32>, half_side: f32) -> Footprint {
  let m = f.light_view_proj;
  let ray = -light_dir_at(f, y);
  let a = texel_edge(f, vec3<f32>(m[0][0], m[1][0], m[2][0]), y) * half_side;
  let b = texel_edge(f, vec3<f32>(m[0][1], m[1][1], m[2][1]), y) * half_side;
  let down = min(dot(n, ray), -1e-3);  // the patch faces the light (read_vpl's bound)
  return Footprint(a - ray * (dot(n, a) / down), b - ray * (dot(n, b) / down));
}

// Lambert's formula, an edge's term: the angle it subtends from the receiver times its plane's
// normal · n_x (a, b relative to the receiver).
fn edge_term(a: vec3<f32>, b: vec3<f32>, n: vec3<f32>) -> f32 {
  let c = cross(a, b);
  let len = length(c);
  if (len <= 0.0) {
    return 0.0;
  }
  let theta = acos(clamp(dot(a, b) / (length(a) * length(b)), -1.0, 1.0));
  return theta * dot(c, n) / len;
}

// The clipped polygon's corners as they come, and Lambert's sum over the edges between them.
struct Outline {
  first: vec3<f32>,
  last: vec3<f32>,
  started: bool,
  omega: f32,
}

fn outline_add(o: Outline, q: vec3<f32>, n: vec3<f32>) -> Outline {
  if (!o.started) {
    return Outline(q, q, true, 0.0);
  }
  return Outline(o.first, q, true, o.omega + edge_term(o.last, q, n));
}

// The part of edge a → b above the receiver's plane (normal n): its ends, in order.
fn outline_edge(o: Outline, a: vec3<f32>, b: vec3<f32>, n: vec3<f32>) -> Outline {
  let ha = dot(n, a);
  let hb = dot(n, b);
  var r = o;
  if (ha >= 0.0) {
    r = outline_add(r, a, n);
  }
  if ((ha >= 0.0) != (hb >= 0.0)) {
    r = outline_add(r, a + (b - a) * (ha / (ha - hb)), n);
  }
  return r;
}

// ∫ max(0, n·ω) dω over the parallelogram c ± eu ± ev (c relative to the receiver, whose normal
// is n): its part above the receiver's plane, edge by edge. Radiance L over it gives L times this.
// The four edges written out, not a loop: lavapipe counts the iterations of every loop NIR does
// not unroll against one cap per invocation (Gpu.loop_cap), and VSGL's near field calls this
// inside its sub-light loop.
fn patch_cosine(c: vec3<f32>, p: Footprint, n: vec3<f32>) -> f32 {
  let c0 = c - p.eu - p.ev;
  let c1 = c + p.eu - p.ev;
  let c2 = c + p.eu + p.ev;
  let c3 = c - p.eu + p.ev;
  var o = outline_edge(Outline(vec3<f32>(0.0), vec3<f32>(0.0), false, 0.0), c0, c1, n);
  o = outline_edge(o, c1, c2, n);
  o = outline_edge(o, c2, c3, n);
  o = outline_edge(o, c3, c0, n);
  if (!o.started) {
    return 0.0;
  }
  return 0.5 * abs(o.omega + edge_term(o.last, o.first, n));
}
