// VSGL visibility, last step: every VSGL's unshadowed light at the pixel (vsgl_shade.wgsl, exact)
// times the ratio of the blurred shadowed to unshadowed light of the pixel's interleaved class
// (vsgl_shade_visible.wgsl, then rsm_blur.wgsl on both), the ratio estimator of Heitz et al. 2018
// ("Combining analytic direct illumination and stochastic shadows"): the blur then averages
// visibility, which varies slowly, instead of light. Blurring the class sums themselves, as
// before, left each pixel of a glossy receiver with its class's few VSGLs: the highlight of a
// near-mirror floor came out in 4×4 blotches (scenes/glossy_receiver.json, relMSE 0.17 against
// 0.007 without interleaving). Per channel, where the class's unshadowed light has any; a
// channel without falls back to the ratio of the sums over channels, and a window without any
// to 0, what the blurred class light itself gives there (an isolated pixel, such as a thin
// object whose neighbours the blur rejects, whose own class has no VSGL that lights it).
@group(0) @binding(0) var unshadowed_all: texture_2d<f32>;
@group(0) @binding(1) var shadowed_class: texture_2d<f32>;
@group(0) @binding(2) var unshadowed_class: texture_2d<f32>;
@group(0) @binding(3) var indirect_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(indirect_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  let every = textureLoad(unshadowed_all, px, 0).rgb;
  let s = textureLoad(shadowed_class, px, 0).rgb;
  let u = textureLoad(unshadowed_class, px, 0).rgb;
  let su = s.r + s.g + s.b;
  let uu = u.r + u.g + u.b;
  let grey = select(0.0, su / uu, uu > 0.0);
  let least = 1e-6 * max(u.r, max(u.g, u.b));
  let v = select(vec3<f32>(grey), s / max(u, vec3<f32>(1e-30)), u > vec3<f32>(least));
  textureStore(indirect_out, px, vec4<f32>(every * clamp(v, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0));
}
