// Direct light of one light view → visible surface → eye: L = f(l, v) · E · cos θ · V, with E the
// light's irradiance facing it (common/light.wgsl, CONVENTIONS.md) and V the shadow map's.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/shadow.wgsl"
#include "common/gbuffer_read.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(2) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(3) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(4) var shadow_map: texture_2d<f32>;  // frame/shadow_map.wgsl
@group(0) @binding(5) var direct_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let size = textureDimensions(direct_out);
  if (any(gid.xy >= size)) {
    return;
  }
  let px = vec2<i32>(gid.xy);
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  var radiance = vec3<f32>(0.0);
  if (s.covered) {
    let la = light_at(frame_light(frame), s.position);
    let v = normalize(frame.eye.xyz - s.position);
    let cos_l = dot(s.normal, la.l);
    if (cos_l > 0.0 && view_owns(frame, -la.l)) {
      let vis = pixel_shadow(shadow_map, frame, px, s.position, s.normal);
      radiance = brdf_eval(s.material, s.normal, la.l, v) * la.e * cos_l * vis;
    }
  }
  textureStore(direct_out, px, vec4<f32>(radiance, 1.0));
}
