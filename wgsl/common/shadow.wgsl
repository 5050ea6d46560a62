// Shadow-map visibility of the spot from the RSM's position texture.
//
// The RSM stores world positions, so the test compares distances to the light (linear, unlike
// perspective depth). Bias, in units of the RSM texel's footprint at the receiver's distance
// (t = 2·tan(cutoff)/R · distance along the axis):
//   - the receiver is moved `shadow.x` texels along its light-facing normal (normal offset),
//     which removes acne on surfaces at grazing light;
//   - the occluder must be nearer than the receiver by more than `shadow.y` texels.
// PCF: the four texels around the projected point, each compared, weighted bilinearly, over a
// 2×2 grid of offsets half a texel apart (a 3×3-texel tent).

fn rsm_visibility_at(rsm_position: texture_2d<f32>, f: Frame, texel: vec2<i32>,
                     receiver_dist: f32, bias: f32) -> f32 {
  let size = vec2<i32>(textureDimensions(rsm_position));
  if (any(texel < vec2<i32>(0)) || any(texel >= size)) {
    return 1.0;  // outside the map: outside the cone, where the falloff is zero anyway
  }
  let occ = textureLoad(rsm_position, texel, 0);
  if (occ.w == 0.0) {
    return 1.0;  // nothing rendered there
  }
  return select(0.0, 1.0, light_distance(f, occ.xyz) >= receiver_dist - bias);
}

fn shadow_visibility(rsm_position: texture_2d<f32>, f: Frame, x: vec3<f32>, n_light: vec3<f32>)
    -> f32 {
  let texel_world = view_texel_world(f, x);
  let p = x + n_light * (f.shadow.x * texel_world);
  let clip = f.light_view_proj * vec4<f32>(p, 1.0);
  if (clip.w <= 0.0) {
    return 1.0;
  }
  let ndc = clip.xy / clip.w;
  let uv = vec2<f32>(0.5 * ndc.x + 0.5, 0.5 - 0.5 * ndc.y);  // row 0 at the top
  let receiver = light_distance(f, p);
  let bias = f.shadow.y * texel_world;
  var vis = 0.0;
  for (var k = 0; k < 4; k++) {
    let offset = vec2<f32>(f32(k & 1), f32(k >> 1u)) - 0.5;
    let st = (uv * f.rsm.x) + offset * 0.5 - 0.5;  // texel-centre coordinates
    let base = vec2<i32>(floor(st));
    let w = fract(st);
    let v00 = rsm_visibility_at(rsm_position, f, base, receiver, bias);
    let v10 = rsm_visibility_at(rsm_position, f, base + vec2<i32>(1, 0), receiver, bias);
    let v01 = rsm_visibility_at(rsm_position, f, base + vec2<i32>(0, 1), receiver, bias);
    let v11 = rsm_visibility_at(rsm_position, f, base + vec2<i32>(1, 1), receiver, bias);
    vis += mix(mix(v00, v10, w.x), mix(v01, v11, w.x), w.y);
  }
  return 0.25 * vis;
}
