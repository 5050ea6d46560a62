// A cluster of RSM texels (VPLs): the flux-weighted sums of the RSM mip pyramid. Every level
// holds the same sums, so a parent is the plain sum of its four children, and both methods read
// what they need: RSM its flux-weighted position and normal, VSGL (Tokuyoshi 2015) the moments.
//
// A VPL's flux splits by its material's diffuse weight d into a diffuse part (emitting
// Φ_d/π·max(0, n·ω)) and a glossy part (an SG lobe); see `lobes` in rsm_mips.wgsl for the option
// that puts the diffuse part into the SG lobe too, as the paper does.
struct Cluster {
  sum_wy: vec3<f32>,     // S_y = Σ w y            (w = Φ.r + Φ.g + Φ.b; y relative to the light)
  sum_wyy_xy: f32,       // S_yy's off-diagonal (sum_wyy below)
  sum_wra: vec3<f32>,    // S_a = Σ w_g r a        (the SG lobes: axis a, mean cosine r)
  sum_wyy_yz: f32,
  flux_diffuse: vec3<f32>,  // Σ Φ_d  [W, RGB]; its r + g + b is Σ w_d (cluster_wd)
  sum_wyy_zx: f32,
  sum_wn: vec3<f32>,     // Σ w_d n                (w_d = the diffuse part's luminance weight)
  sum_wgn_x: f32,        // Σ w_g n (cluster_wgn): which side the SG lobes' VPLs face
  flux_glossy: vec3<f32>,   // Σ Φ_g  [W, RGB]; its r + g + b is Σ w_g (cluster_wg)
  sum_wgn_y: f32,
  // S_yy = Σ w (y yᵀ + the texel's own spread): its diagonal here, xy/yz/zx in the slots above.
  // The trace gives the paper's isotropic σ²; the whole matrix the VPLs' spread along a
  // direction (cluster_spread_along). 96 bytes: the pyramid of a 1024² RSM, 1.4 M clusters,
  // stays within WebGPU's 128 MiB storage binding.
  sum_wyy: vec3<f32>,
  sum_wgn_z: f32,
}

// The luminance weights: w_d and w_g are the r + g + b of the parts' fluxes, so their sums are
// the sums' r + g + b (kept once, in the fluxes); S_w = Σ w_d + Σ w_g.
fn cluster_wd(c: Cluster) -> f32 {
  return c.flux_diffuse.r + c.flux_diffuse.g + c.flux_diffuse.b;
}

fn cluster_wg(c: Cluster) -> f32 {
  return c.flux_glossy.r + c.flux_glossy.g + c.flux_glossy.b;
}

fn cluster_w(c: Cluster) -> f32 {
  return cluster_wd(c) + cluster_wg(c);
}

fn cluster_wgn(c: Cluster) -> vec3<f32> {
  return vec3<f32>(c.sum_wgn_x, c.sum_wgn_y, c.sum_wgn_z);
}

// a + t·b, field by field: sums of clusters are clusters (a parent, a filtered kernel).
fn cluster_add_scaled(a: Cluster, b: Cluster, t: f32) -> Cluster {
  var c = a;
  c.sum_wy += t * b.sum_wy;
  c.sum_wyy_xy += t * b.sum_wyy_xy;
  c.sum_wra += t * b.sum_wra;
  c.sum_wyy_yz += t * b.sum_wyy_yz;
  c.flux_diffuse += t * b.flux_diffuse;
  c.sum_wyy_zx += t * b.sum_wyy_zx;
  c.sum_wn += t * b.sum_wn;
  c.sum_wgn_x += t * b.sum_wgn_x;
  c.flux_glossy += t * b.flux_glossy;
  c.sum_wgn_y += t * b.sum_wgn_y;
  c.sum_wyy += t * b.sum_wyy;
  c.sum_wgn_z += t * b.sum_wgn_z;
  return c;
}

fn cluster_scaled(c: Cluster, t: f32) -> Cluster {
  var zero: Cluster;
  return cluster_add_scaled(zero, c, t);
}

// nᵀCn, C = S_yy/S_w − μμᵀ the covariance of the cluster's VPL positions (S_w > 0): their
// spread along the unit direction n.
fn cluster_spread_along(c: Cluster, n: vec3<f32>) -> f32 {
  let rw = 1.0 / cluster_w(c);
  let s = c.sum_wyy * n * n;
  let nsn = s.x + s.y + s.z + 2.0 * (c.sum_wyy_xy * n.x * n.y + c.sum_wyy_yz * n.y * n.z
                                     + c.sum_wyy_zx * n.z * n.x);
  let along_mu = dot(n, c.sum_wy) * rw;
  return nsn * rw - along_mu * along_mu;
}

// tr C: the VPLs' spread summed over the three axes (the paper's σ² is half of it).
fn cluster_spread(c: Cluster) -> f32 {
  let rw = 1.0 / cluster_w(c);
  let mu = c.sum_wy * rw;
  return (c.sum_wyy.x + c.sum_wyy.y + c.sum_wyy.z) * rw - dot(mu, mu);
}

// Level `mip` of the pyramid over an R×R map starts at this cluster index. (Not `level`: the
// binding check follows identifiers, and vsgl_build.wgsl has an entry point of that name.)
fn level_offset(rsm_size: u32, mip: u32) -> u32 {
  var offset = 0u;
  var n = rsm_size;
  for (var l = 0u; l < mip; l++) {
    offset += n * n;
    n = max(n / 2u, 1u);
  }
  return offset;
}
