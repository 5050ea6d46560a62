// Settings of the RSM gather and its screen-space interpolation, read from a storage buffer:
// lavapipe bakes uniform values that drive loops into the shader and recompiles when they change
// (WGPU_NOTES.md), so the sample count lives here.
struct GatherParams {
  samples: u32,        // N polar samples per pixel
  low_factor: u32,     // k: the low-resolution image is W/k × H/k (1: no interpolation)
  rotate: u32,         // 1: rotate the pattern per pixel in a 4×4 interleave (then blur)
  _pad: u32,
  vpl_offset: f32,     // VplGuard.offset
  vpl_clamp: f32,      // VplGuard.clamp
  normal_cos: f32,     // interpolation: a low-res sample is suitable if n·n_s ≥ this ...
  distance_rel: f32,   // ... and |n·(x_s − x)| ≤ this × (distance to the eye) × (pixel angle) × k
}

// The full-resolution pixel that low-resolution sample `ij` shades: the cell's centre pixel.
fn low_res_pixel(ij: vec2<i32>, k: i32, screen: vec2<i32>) -> vec2<i32> {
  return min(ij * k + vec2<i32>(k / 2), screen - vec2<i32>(1));
}
