// Shadow-map visibility of one light view (frame/shadow_map.wgsl: distances from the light).
//
// Distances along the light's rays are compared (linear, unlike perspective depth). Bias, in
// units of the shadow map texel's footprint at the receiver (t = 2·tan(half fov)/S · depth along
// the axis, or 2·half side/S for an orthographic view), so it shrinks as the map grows:
//   - the receiver is moved `shadow.x` texels along its light-facing normal (normal offset),
//     which removes acne on surfaces at grazing light;
//   - the occluder must be nearer than the receiver by more than `shadow.y` texels.
// Filtering: the reference averages every pixel over its area (CONVENTIONS.md), so a hard shadow
// edge crossing a pixel leaves it partly lit. `pixel_shadow` does the same: it intersects an
// N×N grid of rays through the pixel with the receiver's plane and averages the shadow test at
// those points, each a bilinear PCF of the 2×2 texels around it. As the map's texels and the grid
// shrink below the pixel, this converges to the pixel's exact lit fraction.

#include "common/footprint.wgsl"

fn shadow_test_at(shadow_map: texture_2d<f32>, texel: vec2<i32>, receiver_dist: f32,
                  bias: f32) -> f32 {
  let size = vec2<i32>(textureDimensions(shadow_map));
  if (any(texel < vec2<i32>(0)) || any(texel >= size)) {
    return 1.0;  // outside the map: outside the view (a spot's falloff or a cube face's frustum)
  }
  let occluder = textureLoad(shadow_map, texel, 0).r;  // LIGHT_FAR where nothing was rendered
  return select(0.0, 1.0, occluder >= receiver_dist - bias);
}

// The lit fraction at surface point x (normal n_light, facing the light): bilinear PCF.
fn shadow_visibility(shadow_map: texture_2d<f32>, f: Frame, x: vec3<f32>, n_light: vec3<f32>)
    -> f32 {
  let size = f32(textureDimensions(shadow_map).x);
  let texel_world = view_texel_world(f, x, size);
  let p = x + n_light * (f.shadow.x * texel_world);
  let clip = f.light_view_proj * vec4<f32>(p, 1.0);
  if (clip.w <= 0.0) {
    return 1.0;
  }
  let ndc = clip.xy / clip.w;
  let uv = vec2<f32>(0.5 * ndc.x + 0.5, 0.5 - 0.5 * ndc.y);  // row 0 at the top
  let receiver = light_distance(f, p);
  let bias = f.shadow.y * texel_world;
  let st = uv * size - 0.5;  // texel-centre coordinates
  let base = vec2<i32>(floor(st));
  let w = fract(st);
  let v00 = shadow_test_at(shadow_map, base, receiver, bias);
  let v10 = shadow_test_at(shadow_map, base + vec2<i32>(1, 0), receiver, bias);
  let v01 = shadow_test_at(shadow_map, base + vec2<i32>(0, 1), receiver, bias);
  let v11 = shadow_test_at(shadow_map, base + vec2<i32>(1, 1), receiver, bias);
  return mix(mix(v00, v10, w.x), mix(v01, v11, w.x), w.y);
}

// The point where the pixel's ray through sub-pixel cell (i, j) of a grid × grid split meets the
// plane through x of normal n (x itself for a ray nearly parallel to the plane).
fn pixel_point(f: Frame, px: vec2<i32>, cell: vec2<i32>, grid: i32, x: vec3<f32>,
               n: vec3<f32>) -> vec3<f32> {
  let sub = vec2<f32>(px) + (vec2<f32>(cell) + 0.5) / f32(grid);
  let p = screen_plane_point(f, sub, x, n);
  return select(x, p.xyz, p.w > 0.0);
}

// The lit fraction of pixel px, whose centre sees x on a surface of normal n (toward the
// light): the mean of shadow_visibility over an N×N grid of the pixel's rays (N = shadow.z)
// meeting the plane through x. The grid's four corner cells go first: when all four are fully
// lit or all fully shadowed the pixel is taken to be (no edge crosses it, except one thinner
// than the grid's spacing), so only pixels on a shadow edge pay for the whole grid.
fn pixel_shadow(shadow_map: texture_2d<f32>, f: Frame, px: vec2<i32>, x: vec3<f32>,
                n: vec3<f32>) -> f32 {
  let grid = max(i32(f.shadow.z), 1);
  if (grid == 1) {
    return shadow_visibility(shadow_map, f, x, n);
  }
  let last = grid - 1;
  var corners = 0.0;
  var uniform_corners = true;
  for (var k = 0; k < 4; k++) {
    let cell = vec2<i32>((k & 1) * last, (k >> 1u) * last);
    let v = shadow_visibility(shadow_map, f, pixel_point(f, px, cell, grid, x, n), n);
    corners += v;
    uniform_corners = uniform_corners && (v == 0.0 || v == 1.0);
  }
  if (uniform_corners && (corners == 0.0 || corners == 4.0)) {
    return 0.25 * corners;
  }
  var vis = 0.0;
  for (var j = 0; j < grid; j++) {
    for (var i = 0; i < grid; i++) {
      vis += shadow_visibility(shadow_map, f, pixel_point(f, px, vec2<i32>(i, j), grid, x, n), n);
    }
  }
  return vis / f32(grid * grid);
}
