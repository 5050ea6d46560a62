// ISM shading: the VPL sum of vpl.wgsl with each VPL's visibility from its imperfect shadow map.
// The lookup (receiver-plane test, 2×2 filter) is ism_visibility of ism_lookup.wgsl.
// Interleaved sampling: pixel class c = (y mod I)·I + (x mod I) sums the VPLs i ≡ c (mod I²),
// weighted by N / (their count); the geometry-aware 4×4 blur (rsm_blur.wgsl) then averages the
// I² classes; the invocations run class by class (interleave.wgsl). Each VPL gives up the share w of its light that the near field (ism_near.wgsl)
// gathers from the RSM texels around x (ism_near_weight).
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/ism_params.wgsl"
#include "common/ism_lookup.wgsl"
#include "common/ism_near.wgsl"
#include "common/interleave.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> ism: IsmParams;
@group(0) @binding(2) var<storage, read> vpls: array<IsmVpl>;
@group(0) @binding(3) var<storage, read> depth: array<u32>;
@group(0) @binding(4) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(5) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(6) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(7) var indirect_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(indirect_out);
  let il = ism.interleave;
  let at = class_pixel(gid.xy, size, il);
  if (any(at >= size)) {
    return;
  }
  let px = vec2<i32>(at);
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  var radiance = vec3<f32>(0.0);
  if (s.covered) {
    let v = normalize(frame.eye.xyz - s.position);
    let g = VplGuard(ism.vpl_offset, ism.vpl_clamp);
    let stride = il * il;
    let c = pixel_class(at, il);
    let n = ism.vpl_count;
    let k = ism_lookup_settings();
    let near = ism_near_settings(s.position);
    for (var i = c; i < n; i += stride) {
      let p = vpls[i];
      if (p.area <= 0.0) {
        continue;
      }
      var vpl: Vpl;
      vpl.covered = true;
      vpl.position = p.position;
      vpl.normal = p.normal;
      vpl.flux = p.flux;
      vpl.shape.albedo = vec3<f32>(1.0);
      vpl.shape.alpha = p.alpha;
      vpl.shape.diffuse_weight = p.diffuse_weight;
      vpl.area = p.area;
      let texel = vec2<f32>(f32(p.texel & 0xffffu), f32(p.texel >> 16u));
      let far = 1.0 - ism_near_weight(near, texel, s.position, p.position, p.area);
      let l = vpl_radiance(vpl, light_dir_at(frame, vpl.position), s, v, g) * far;
      if (any(l > vec3<f32>(0.0))) {
        radiance += l * ism_visibility(k, i, p.position, p.normal, s.position, s.normal);
      }
    }
    if (c < n) {
      radiance *= f32(n) / f32((n - c + stride - 1u) / stride);  // VPLs this class summed
    }
  }
  textureStore(indirect_out, px, vec4<f32>(radiance, 1.0));
}
