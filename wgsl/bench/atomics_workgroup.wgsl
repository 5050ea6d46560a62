// Workgroup-memory atomics throughput: `iterations` atomicAdd per invocation on counter
// (local index mod slots); slots = 1: the whole workgroup on one address.
#include "bench/loop.wgsl"

@group(0) @binding(0) var<storage, read> params: BenchLoop;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

var<workgroup> counters: array<atomic<u32>, 64>;

@compute @workgroup_size(64)
fn main(@builtin(local_invocation_index) li: u32, @builtin(workgroup_id) wg: vec3<u32>) {
  // lavapipe does not reset workgroup memory between workgroups (WGPU_NOTES.md)
  atomicStore(&counters[li], 0u);
  workgroupBarrier();
  let s = li % params.slots;
  let iterations = params.iterations;
  for (var i = 0u; i < iterations; i++) {
    atomicAdd(&counters[s], 1u);
  }
  workgroupBarrier();
  out[wg.x * 64u + li] = atomicLoad(&counters[li]);
}
