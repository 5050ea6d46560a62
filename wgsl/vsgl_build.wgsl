// VSGL construction (Tokuyoshi 2015): one VSGL per cluster of the chosen RSM mip level.
#include "common/frame.wgsl"
#include "common/brdf.wgsl"
#include "common/cluster.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var<storage, read> clusters: array<Cluster>;
@group(0) @binding(3) var<storage, read_write> vsgls: array<Vsgl>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x >= params.count) {
    return;
  }
  let c = clusters[level_offset(u32(frame.rsm.x), params.level) + gid.x];
  var v: Vsgl;
  v.variance = 1.0;  // an empty cluster: zero flux, finite everything else
  if (c.sum_w > 0.0) {
    let mu = c.sum_wy / c.sum_w;
    let d2_light = dot(mu, mu);
    v.mean = mu + frame.light_pos.xyz;
    // σ² ≥ |μ|²·2⁻⁴¹ (the author's clamp): numerically never a delta
    v.variance = max(0.5 * (c.sum_wyy / c.sum_w - d2_light), d2_light * 4.5e-13);
    v.inv_variance = 1.0 / v.variance;
    let spatial = 1.0 / (2.0 * PI * v.variance);
    let len_a = length(c.sum_wra);
    v.axis = select(vec3<f32>(0.0, 1.0, 0.0), c.sum_wra / len_a, len_a > 0.0);
    v.sharpness = sharpness_from_mean_cosine(len_a / max(c.sum_wg, 1e-30));
    // I_g(ω) = S_Φg G(ω; ξ, λ) / ∫G integrates to S_Φg
    v.glossy = c.flux_glossy * spatial / sg_unit_integral(v.sharpness);
    v.normal = c.sum_wn / max(c.sum_wd, 1e-30);
    v.diffuse = c.flux_diffuse * spatial / PI;
  }
  vsgls[gid.x] = v;
}
