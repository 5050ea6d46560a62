// The same loop with its bound read from a storage buffer in the condition (`i < params.n`, as a
// pass's shader may write it): the load is repeated every iteration, and lavapipe loads storage
// buffers lane by lane. The difference to loop_overhead.wgsl is that load's cost.
#include "bench/loop.wgsl"

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  var sum = gid.x;
  for (var i = 0u; i < params.iterations; i++) {
    sum = sum * 1664525u + i;
  }
  out[gid.x] = sum;
}
