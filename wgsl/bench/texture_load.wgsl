// A gather's loads: every invocation reads `iterations` rgba32float texels at scattered positions
// of one RSM-sized texture (512², 4 MiB: an RSM gather's access, each lane its own texel).
#include "bench/loop.wgsl"

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var src: texture_2d<f32>;
@group(0) @binding(2) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(src);
  var sum = vec4<f32>(0.0);
  var h = gid.x * 2654435761u;
  let iterations = params.iterations;
  for (var i = 0u; i < iterations; i++) {
    h = h * 1664525u + 1013904223u;  // an LCG: scattered, cheap beside the load
    sum += textureLoad(src, vec2<u32>(h % size.x, (h >> 16u) % size.y), 0);
  }
  out[gid.x] = dot(sum, vec4<f32>(1.0));
}
