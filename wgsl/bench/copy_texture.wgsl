// Texture bandwidth: one rgba32float texel loaded and one stored per invocation, the access of
// every per-pixel pass (bytes = 32 × texels).

@group(0) @binding(0) var src: texture_2d<f32>;
@group(0) @binding(1) var dst: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (all(gid.xy < textureDimensions(dst))) {
    textureStore(dst, vec2<i32>(gid.xy), textureLoad(src, vec2<i32>(gid.xy), 0));
  }
}
