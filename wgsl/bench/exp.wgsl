// exp throughput: one exp per call (exp(-x) maps [0, 1] into [0.37, 1]).
#include "bench/chains.wgsl"

fn advance(x: vec4<f32>) -> vec4<f32> {
  return exp(-x);
}
