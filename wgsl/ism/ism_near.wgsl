// ISM's near field (the split: common/ism_near.wgsl): the light of the RSM texels around
// x, each × w(x, t), without visibility (within the VPLs' spacing, centimetres at the Cornell
// box's scale), added to the VPLs' share (ism_shade.wgsl, then the interleave's blur). Every
// near_stride-th texel of the window in each axis, the same grid for every receiver (so the
// sum moves smoothly with x), each standing for the stride² texels of its cell: its flux and
// its clamp's area × stride².
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/gbuffer_read.wgsl"
#include "common/vpl.wgsl"
#include "common/ism_params.wgsl"
#include "common/ism_near.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> ism: IsmParams;
@group(0) @binding(2) var<storage, read> cdf: array<f32>;  // ism_vpls.wgsl: W at R² + R − 1
@group(0) @binding(3) var gbuffer_position: texture_2d<f32>;
@group(0) @binding(4) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(5) var gbuffer_material: texture_2d<f32>;
@group(0) @binding(6) var rsm_position: texture_2d<f32>;
@group(0) @binding(7) var rsm_normal: texture_2d<f32>;
@group(0) @binding(8) var rsm_flux: texture_2d<f32>;
@group(0) @binding(9) var far: texture_2d<f32>;  // the VPLs' share
@group(0) @binding(10) var indirect_out: texture_storage_2d<rgba32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  let px = vec2<i32>(gid.xy);
  if (any(gid.xy >= textureDimensions(indirect_out))) {
    return;
  }
  let s = read_surface(gbuffer_position, gbuffer_normal, gbuffer_material, px);
  var radiance = textureLoad(far, px, 0).rgb;
  if (s.covered) {
    let v = normalize(frame.eye.xyz - s.position);
    let g = VplGuard(ism.vpl_offset, ism.vpl_clamp);
    let k = ism_near_settings(s.position);
    let r = i32(ism.rsm_size);
    // a VPL at t stands for area_t × W / (N w_t), w_t = Φ.r + Φ.g + Φ.b as stored (read_vpl
    // scales the stored Φ by light_cone.w · rsm.z)
    let per_weight = cdf[ism.rsm_size * ism.rsm_size + ism.rsm_size - 1u] *
                     (frame.light_cone.w * frame.rsm.z) / f32(ism.vpl_count);
    let stride = i32(ism.near_stride);
    let cell = f32(stride * stride);
    let first = vec2<i32>(ceil((k.centre - k.half - 0.5) / f32(stride))) * stride;
    let cells = 2 * i32(ceil(k.half / f32(stride))) + 1;
    var sum = vec3<f32>(0.0);
    for (var j = 0; j < cells * cells; j++) {
      let texel = first + vec2<i32>(j % cells, j / cells) * stride;
      if (any(texel < vec2<i32>(0)) || any(texel >= vec2<i32>(r))) {
        continue;
      }
      var vpl = read_vpl(rsm_position, rsm_normal, rsm_flux, texel, frame);
      let w_t = vpl.flux.r + vpl.flux.g + vpl.flux.b;
      if (!vpl.covered || w_t <= 0.0) {
        continue;
      }
      let w = ism_near_weight(k, vec2<f32>(texel), s.position, vpl.position,
                              vpl.area * per_weight / w_t);
      if (w > 0.0) {
        vpl.flux *= cell;
        vpl.area *= cell;
        sum += w * vpl_radiance(vpl, light_dir_at(frame, vpl.position), s, v, g);
      }
    }
    radiance += sum;
  }
  textureStore(indirect_out, px, vec4<f32>(radiance, 1.0));
}
