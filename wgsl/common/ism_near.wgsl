// ISM's near field: the VPL sum split by distance. The light from RSM texel t at x is shared
// between the VPLs (ism_shade.wgsl, each × (1 − w)) and a gather over the RSM texels around x
// (ism_near.wgsl, each × w, without visibility), w = w(x, t) a smooth function of the receiver
// and the texel only, so the two parts sum to the whole for any set of VPLs: the VPLs are
// importance samples of the texels, and E[Σ_v (1 − w_v) L_v] = Σ_t (1 − w_t) L_t. Within a
// few centimetres of a receiver the VPLs stand for ~1/N of the lit area each, and their d²
// clamp (0.3 × that area) cuts off what the nearest would give: ISM was 0.58× the reference
// in the lowest 5 mm of the Cornell box's upright faces, with bright blotches where a VPL
// landed close to a face (docs/contacts.md). The gather sees those texels one by one.
// w = f(max|t + ½ − c| / half) · f(|y_t − x| / (radius √a_t)), f(u) = 1 − smoothstep(½, 1, u):
// c is x's point in the RSM (rsm_coords), `half` the window the gather covers, a_t the area a
// VPL at t stands for (ism_vpls.wgsl: texel area × W / (N w_t)), so the near field reaches as
// far as the VPLs are sparse there and never beyond the window.
// Reads the module-scope `frame: Frame` and `ism: IsmParams` of the including shader.

struct IsmNear {
  half: f32,           // the window's half-width in texels (0: no near field)
  radius: f32,
  centre: vec2<f32>,   // x in the RSM, texel units
}

fn ism_near_settings(x: vec3<f32>) -> IsmNear {
  return IsmNear(ism.near_half, ism.near_radius, rsm_coords(frame, x));
}

// 1 within half the scale, 0 beyond it, smooth between.
fn near_falloff(u: f32) -> f32 {
  return 1.0 - smoothstep(0.5, 1.0, u);
}

// w(x, t) for RSM texel `texel` (integer coordinates) at y, standing for `area` as a VPL.
fn ism_near_weight(k: IsmNear, texel: vec2<f32>, x: vec3<f32>, y: vec3<f32>, area: f32) -> f32 {
  if (k.half <= 0.0) {
    return 0.0;
  }
  let o = abs(texel + 0.5 - k.centre);
  let reach = k.radius * sqrt(area);
  return near_falloff(max(o.x, o.y) / k.half) * near_falloff(length(y - x) / max(reach, 1e-30));
}
