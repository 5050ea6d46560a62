// Composite and tone map: total = direct + indirect (linear radiance), then exposure, clamp and
// the sRGB transfer function for the 8-bit picture people look at.
#include "common/frame.wgsl"
#include "common/tonemap.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var direct_in: texture_2d<f32>;
@group(0) @binding(2) var indirect_in: texture_2d<f32>;
@group(0) @binding(3) var total_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(4) var display_out: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(total_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  let total = textureLoad(direct_in, px, 0).rgb + textureLoad(indirect_in, px, 0).rgb;
  textureStore(total_out, px, vec4<f32>(total, 1.0));
  let mapped = clamp(total * frame.exposure, vec3<f32>(0.0), vec3<f32>(1.0));
  textureStore(display_out, px, vec4<f32>(srgb_encode(mapped), 1.0));
}
