// VSGL placement by filtered importance sampling of the RSM mip pyramid (FIS, Křivánek & Colbert
// 2008), with the kernel size of Tokuyoshi, "Modified filtered importance sampling for virtual
// spherical Gaussian lights", CVM 2(4) 2016. One invocation per VSGL.
//
// The kernel centres c_i are N stratified samples of the PDF p ∝ w (the VPLs' flux luminance),
// drawn by hierarchical sample warping down the pyramid's S_w (Clarberg et al. 2005) from a
// Hammersley set. The set is fixed, so a light that moves smoothly moves the centres smoothly.
// Each VSGL is built from the VPL sums over a kernel K_i around c_i: bilinear (or the one
// cluster holding c_i) within one pyramid level, linear between two. Every level holds sums, so
// this is a weighted sum of VPLs over a kernel of area A(l) = 4^⌊l⌋·(1 + 3 fract(l)) texels.
// Both kernel sizes solve a linear equation in the blend:
//  - FIS (fis_kernel = 1): A = 1/(N p(c_i)), from the PDF at the centre only. On a
//    high-frequency PDF, neighbouring kernels overlap or leave gaps (the 2016 paper's fig. 1a).
//  - Tokuyoshi 2016 (fis_kernel = 0): ∫_K p = 1/N, the probability that each stratum of a
//    stratified set holds. The kernels then tile the map about as the strata do (fig. 1b).
// The estimator is FIS's f̃(c)/p̃(c) / N: the kernel's sums divided by N·∫_K p (by N·p(c)·A for
// FIS). The divisor is 1 wherever the size equation has a solution. Where it has none, dividing
// keeps the flux: a texel brighter than 1/N gets several kernels of its own, and for N < 4 a
// kernel would be larger than the map.
#include "common/frame.wgsl"
#include "common/cluster.wgsl"
#include "common/vsgl_from_cluster.wgsl"

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> params: VsglParams;
@group(0) @binding(2) var<storage, read> clusters: array<Cluster>;
@group(0) @binding(3) var<storage, read_write> vsgls: array<Vsgl>;
@group(0) @binding(4) var<storage, read_write> cut: array<u32>;  // cut[0]: how many VSGLs

const BELOW_ONE: f32 = 0.99999994;

fn cluster_at(level: u32, xy: vec2<u32>) -> Cluster {
  let r = u32(frame.rsm.x);
  return clusters[level_offset(r, level) + xy.y * (r >> level) + xy.x];
}

// The i-th of N points of the Hammersley set: x stratified in N intervals, y the base-2
// radical inverse, so every dyadic box of area ≥ 1/N holds its share (for N a power of 2).
fn hammersley(i: u32, n: u32) -> vec2<f32> {
  return vec2<f32>((f32(i) + 0.5) / f32(n), f32(reverseBits(i)) * 2.3283064e-10);
}

// Choose the first of two children with probability p, and stretch u back onto [0, 1).
fn warp(u: ptr<function, f32>, p: f32) -> u32 {
  if (*u < p) {
    *u = min(*u / p, BELOW_ONE);
    return 0u;
  }
  *u = min((*u - p) / max(1.0 - p, 1e-30), BELOW_ONE);
  return 1u;
}

// Hierarchical sample warping: from the root down, the column by its marginal S_w, then the row
// within that column; what is left of u places the centre inside the level-0 texel.
fn sample_centre(u: vec2<f32>) -> vec2<f32> {
  var ux = u.x;
  var uy = u.y;
  var cell = vec2<u32>(0u);
  for (var l = params.levels - 1u; l > 0u; l--) {
    let c = cell * 2u;
    let w00 = cluster_w(cluster_at(l - 1u, c));
    let w10 = cluster_w(cluster_at(l - 1u, c + vec2<u32>(1u, 0u)));
    let w01 = cluster_w(cluster_at(l - 1u, c + vec2<u32>(0u, 1u)));
    let w11 = cluster_w(cluster_at(l - 1u, c + vec2<u32>(1u, 1u)));
    let dx = warp(&ux, (w00 + w01) / max(w00 + w01 + w10 + w11, 1e-30));
    let top = select(w00, w10, dx == 1u);
    let dy = warp(&uy, top / max(top + select(w01, w11, dx == 1u), 1e-30));
    cell = c + vec2<u32>(dx, dy);
  }
  return vec2<f32>(cell) + vec2<f32>(ux, uy);
}

// The sums over a kernel of one level's clusters centred at c (level-0 texel units): a
// bilinear tent of 2^l texels' half-width (taps outside the map hold no VPLs), or with fis_box
// the one cluster holding c, whose VPLs never mix with a neighbour's across an edge.
fn level_sums(c: vec2<f32>, level: u32) -> Cluster {
  if (params.fis_box == 1u) {
    return cluster_at(level, vec2<u32>(c) >> vec2<u32>(level));
  }
  let n = i32(u32(frame.rsm.x) >> level);
  let q = c / f32(1u << level) - 0.5;
  let base = vec2<i32>(floor(q));
  let f = q - floor(q);
  var sums: Cluster;
  for (var k = 0; k < 4; k++) {
    let o = vec2<i32>(k & 1, k >> 1);
    let xy = base + o;
    if (all(xy >= vec2<i32>(0)) && all(xy < vec2<i32>(n))) {
      let w = mix(1.0 - f, f, vec2<f32>(o));
      sums = cluster_add_scaled(sums, cluster_at(level, vec2<u32>(xy)), w.x * w.y);
    }
  }
  return sums;
}

// The kernel at continuous level l: linear between the kernels of levels ⌊l⌋ and ⌊l⌋ + 1.
fn kernel_sums(c: vec2<f32>, l: f32) -> Cluster {
  let lo = u32(l);
  let t = l - f32(lo);
  var sums = level_sums(c, lo);
  if (t > 0.0) {
    sums = cluster_add_scaled(cluster_scaled(sums, 1.0 - t), level_sums(c, lo + 1u), t);
  }
  return sums;
}

// FIS: the level whose kernel area is 1/(N p(c)) texels, p(c) = w(texel at c) / S_w(root).
fn level_from_centre_pdf(pdf_at_centre: f32) -> f32 {
  let area = 1.0 / (f32(params.count) * pdf_at_centre);
  let top = f32(params.levels - 1u);
  if (area <= 1.0) {
    return 0.0;
  }
  let lo = min(floor(0.5 * log2(area)), top);
  if (lo >= top) {
    return top;
  }
  let a_lo = exp2(2.0 * lo);  // A(l) = 4^lo (1 + 3t): linear in t
  return lo + clamp((area - a_lo) / (3.0 * a_lo), 0.0, 1.0);
}

// Tokuyoshi 2016: the level whose kernel holds 1/N of the PDF, between the first pair of levels
// that brackets it.
fn level_from_pdf_integral(c: vec2<f32>, total: f32) -> f32 {
  let mass = total / f32(params.count);
  var below = cluster_w(level_sums(c, 0u));
  if (below >= mass) {
    return 0.0;
  }
  for (var l = 1u; l < params.levels; l++) {
    let above = cluster_w(level_sums(c, l));
    if (above >= mass) {
      return f32(l - 1u) + clamp((mass - below) / (above - below), 0.0, 1.0);
    }
    below = above;
  }
  return f32(params.levels - 1u);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
  if (gid.x == 0u) {
    cut[0] = params.count;
  }
  if (gid.x >= params.count) {
    return;
  }
  let total = cluster_w(clusters[params.clusters - 1u]);
  var sums: Cluster;  // no flux: an empty VSGL
  if (total > 0.0) {
    let c = sample_centre(hammersley(gid.x, params.count));
    var level: f32;
    var pdf_mass: f32;  // p̃(c)·N: what the kernel's sums are divided by
    if (params.fis_kernel == 1u) {
      let pdf = cluster_w(cluster_at(0u, vec2<u32>(c))) / total;
      level = level_from_centre_pdf(pdf);
      let lo = floor(level);
      let area = exp2(2.0 * lo) * (1.0 + 3.0 * (level - lo));
      sums = kernel_sums(c, level);
      pdf_mass = f32(params.count) * pdf * area;
    } else {
      level = level_from_pdf_integral(c, total);
      sums = kernel_sums(c, level);
      pdf_mass = f32(params.count) * cluster_w(sums) / total;
    }
    sums = cluster_scaled(sums, 1.0 / max(pdf_mass, 1e-30));
  }
  vsgls[gid.x] = vsgl_from_cluster(sums, frame.light_pos.xyz, gid.x, false);
}
