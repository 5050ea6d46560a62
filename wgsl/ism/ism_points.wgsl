// ISM point cloud (Ritschel et al. 2008): each point is stored as (triangle id, barycentrics),
// sampled once per scene by area (vsgl_wgpu/methods/ism/settings.py); this pass evaluates its world
// position and face normal from the scene's de-indexed vertices (VERTEX_DTYPE: position,
// normal, material = 7 words per vertex), so the cloud follows the geometry if it moves.
#include "common/frame.wgsl"
#include "common/ism_params.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: IsmParams;
@group(0) @binding(2) var<storage, read> samples: array<vec4<u32>>;  // tri, bits(b1), bits(b2), 0
@group(0) @binding(3) var<storage, read> vertices: array<f32>;
@group(0) @binding(4) var<storage, read_write> points: array<vec4<f32>>;  // position, normal

fn vertex(tri: u32, k: u32) -> vec3<f32> {
  let o = (3u * tri + k) * 7u;
  return vec3<f32>(vertices[o], vertices[o + 1u], vertices[o + 2u]);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let i = gid.x;
  if (i >= params.points) {
    return;
  }
  let s = samples[i];
  let b1 = bitcast<f32>(s.y);
  let b2 = bitcast<f32>(s.z);
  let p = (1.0 - b1 - b2) * vertex(s.x, 0u) + b1 * vertex(s.x, 1u) + b2 * vertex(s.x, 2u);
  let o = 3u * s.x * 7u;
  points[2u * i] = vec4<f32>(p, 0.0);
  points[2u * i + 1u] = vec4<f32>(vertices[o + 3u], vertices[o + 4u], vertices[o + 5u], 0.0);
}
