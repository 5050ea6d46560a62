// sin and cos throughput (the RSM gather's polar samples): one of each per call (cos maps [0, 1]
// into [0.54, 1], sin that into [0.51, 0.85]).
#include "bench/chains.wgsl"

fn advance(x: vec4<f32>) -> vec4<f32> {
  return sin(cos(x));
}
