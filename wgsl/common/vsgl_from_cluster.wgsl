// A VSGL from the sums of a cluster of VPLs (Tokuyoshi 2015; REFERENCE.md): mean and variance
// of the positions, the SG lobe from the mean of the lobe axes, and the radiance scales. Shared
// by every placement (vsgl_build.wgsl: pyramid clusters; vsgl_fis.wgsl: filtered kernels).
// `convex`: the cluster lies on a convex crease (vsgl_build.wgsl convex).
#include "common/brdf.wgsl"
#include "common/cluster.wgsl"
#include "common/sg.wgsl"
#include "common/vsgl.wgsl"

fn vsgl_from_cluster(c: Cluster, light_pos: vec3<f32>, id: u32, convex: bool) -> Vsgl {
  var v: Vsgl;
  v.id = id;
  v.face_spread = select(1.0, 0.0, convex);
  v.inv_variance = 1.0;  // an empty cluster: zero flux, finite everything else
  let w = cluster_w(c);
  if (w > 0.0) {
    let mu = c.sum_wy / w;
    let d2_light = dot(mu, mu);
    v.mean = mu + light_pos;
    // σ² ≥ |μ|²·2⁻⁴¹ (the author's clamp): numerically never a delta
    let variance = max(0.5 * cluster_spread(c), d2_light * 4.5e-13);
    v.inv_variance = 1.0 / variance;
    let spatial = 1.0 / (2.0 * PI * variance);
    let len_a = length(c.sum_wra);
    v.axis = select(vec3<f32>(0.0, 1.0, 0.0), c.sum_wra / len_a, len_a > 0.0);
    v.sharpness = sharpness_from_mean_cosine(len_a / max(cluster_wg(c), 1e-30));
    // I_g(ω) = S_Φg G(ω; ξ, λ) / ∫G integrates to S_Φg
    v.glossy = c.flux_glossy * spatial / sg_unit_integral(v.sharpness);
    v.normal = c.sum_wn / max(cluster_wd(c), 1e-30);
    v.diffuse = c.flux_diffuse * spatial / PI;
    let wgn = cluster_wgn(c);
    let sum_n = c.sum_wn + wgn;  // Σ w n (w = w_d + w_g)
    let len_n = length(sum_n);
    if (len_n > 0.0) {
      v.plane = sum_n / len_n;
      v.thickness = clamp(cluster_spread_along(c, v.plane), 0.0, 2.0 * variance);
    }
    let len_gn = length(wgn);
    if (len_gn > 0.0) {
      v.lobe_plane = wgn / len_gn;
      v.lobe_thickness = clamp(cluster_spread_along(c, v.lobe_plane), 0.0, 2.0 * variance);
    }
  }
  return v;
}
