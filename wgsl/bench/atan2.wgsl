// atan2 throughput (the direct light's solid angles and the spot's angle, common/footprint.wgsl,
// common/spot.wgsl): one per call, beside one add (atan2(x, x + 1) maps [0, 1] into [0, 0.47]).
#include "bench/chains.wgsl"

fn advance(x: vec4<f32>) -> vec4<f32> {
  return atan2(x, x + 1.0);
}
