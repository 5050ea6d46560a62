// The sum of two radiance images: the lights' contributions add (one bounce is linear in the
// emission), one light view at a time.
@group(0) @binding(0) var a_in: texture_2d<f32>;
@group(0) @binding(1) var b_in: texture_2d<f32>;
@group(0) @binding(2) var sum_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(sum_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  textureStore(sum_out, px, textureLoad(a_in, px, 0) + textureLoad(b_in, px, 0));
}
