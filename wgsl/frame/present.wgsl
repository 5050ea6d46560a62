// Present: one fullscreen triangle that blits a linear radiance image into the window's texture
// (or an offscreen copy of it for screenshots). exposure, a tone map (clamp to [0, 1], ACES or
// AgX: common/tonemap.wgsl); the sRGB transfer
// function is left to the target format when it is an -srgb one (the usual canvas format,
// bgra8unorm-srgb), and applied here otherwise (encode_srgb = 1): never both.
//
// mode 0: the radiance image itself.
// mode 1: error against a progressive reference, as false colour on the reference's grey
//         luminance: red where the image is brighter than the reference, blue where darker,
//         |Δ luminance| × exposure × error_gain.
// The source is read with textureLoad at the target pixel scaled to the source size (nearest):
// rgba32float needs no filtering feature that way, and a window resized a moment ago (before
// the renderer is rebuilt at the new size) still shows the whole image.

#include "common/tonemap.wgsl"

struct Present {
  src_size: vec2<f32>,    // source image W, H (pixels)
  dst_size: vec2<f32>,    // target W, H (pixels)
  exposure: f32,
  error_gain: f32,
  mode: u32,
  encode_srgb: u32,
  ref_offset: u32,        // first vec4 of the reference image in `reference`
  ref_width: u32,         // its row length (the reference's image width)
  ref_height: u32,
  tonemap: u32,           // TONEMAP_CLAMP / _ACES / _AGX (common/tonemap.wgsl)
}

@group(0) @binding(0) var<uniform> p: Present;
@group(0) @binding(1) var src: texture_2d<f32>;
@group(0) @binding(2) var<storage, read> reference: array<vec4<f32>>;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
  // (-1,-1), (3,-1), (-1,3): one triangle covering the viewport
  let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
  return vec4<f32>(xy, 0.0, 1.0);
}

const LUMA = vec3<f32>(0.2126, 0.7152, 0.0722);

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
  let px = min(floor(pos.xy * p.src_size / p.dst_size), p.src_size - 1.0);
  let ipx = vec2<i32>(px);
  var c = textureLoad(src, ipx, 0).rgb * p.exposure;
  if (p.mode == 1u) {
    // the reference may have another size than the image while it is being rebuilt
    let rpx = min(vec2<u32>(px * vec2<f32>(f32(p.ref_width), f32(p.ref_height)) / p.src_size),
                  vec2<u32>(p.ref_width - 1u, p.ref_height - 1u));
    let r = reference[p.ref_offset + rpx.y * p.ref_width + rpx.x].rgb * p.exposure;
    let d = dot(c - r, LUMA) * p.error_gain;
    let grey = 0.25 * clamp(dot(r, LUMA), 0.0, 1.0);
    c = vec3<f32>(grey) + vec3<f32>(max(d, 0.0), 0.0, max(-d, 0.0));
  }
  c = tone_map(c, p.tonemap);
  if (p.encode_srgb == 1u) {
    c = srgb_encode(c);
  }
  return vec4<f32>(c, 1.0);
}
