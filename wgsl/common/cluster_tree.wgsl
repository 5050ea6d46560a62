// The RSM mip pyramid (rsm_mips.wgsl) as a tree: a cluster's level and its descendants, and
// the VSGL that a cluster stands for (vsgl_build.wgsl builds the cut's and their sub-lights;
// vsgl_shade.wgsl's near field builds the sub-lights' own sub-lights as it goes). Reads the
// module-scope `clusters: array<Cluster>` and `frame: Frame` of the including shader (WebGPU
// has no storage pointers as function arguments). The RSM's side R is a power of two.
#include "common/cluster.wgsl"
#include "common/vsgl_from_cluster.wgsl"

// level_offset(R, m) in closed form, (4R² − 4R²/4^m) / 3 (no loop: the near field calls it per
// sub-light, and lavapipe's loop cap counts every iteration).
fn tree_offset(mip: u32) -> u32 {
  let total = 4u * u32(frame.rsm.x) * u32(frame.rsm.x);
  return (total - (total >> (2u * mip))) / 3u;
}

// The level m of cluster `id`: by tree_offset, X = 4R² − 3·id lies in (4R²/4^(m+1), 4R²/4^m],
// so m = log₂R + 1 − ⌈log₂ X⌉ / 2.
fn cluster_level(id: u32) -> u32 {
  let r = u32(frame.rsm.x);
  let x = 4u * r * r - 3u * id;
  return (2u * firstLeadingBit(r) + 2u - (firstLeadingBit(x - 1u) + 1u)) / 2u;
}

// The side × side clusters `down` levels below cluster `index` of level `mip`: descendant i is
// first + (i / side) · width + i % side, in level `level`, `width` clusters a row.
struct Descendants {
  first: u32,
  width: u32,
  side: u32,
  level: u32,
}

fn descendants(index: u32, mip: u32, down: u32) -> Descendants {
  let r = u32(frame.rsm.x);
  let n = max(r >> mip, 1u);
  let j = index - tree_offset(mip);
  let side = 1u << down;
  let below = mip - down;
  let width = r >> below;  // n · side
  return Descendants(tree_offset(below) + side * (j / n) * width + side * (j % n), width,
                     side, below);
}

fn descendant(d: Descendants, i: u32) -> u32 {
  return d.first + (i / d.side) * d.width + i % d.side;
}

// A VSGL's sub-lights: the clusters two levels down (one at level 1; none at the leaves).
fn sub_lights(index: u32, mip: u32) -> Descendants {
  return descendants(index, mip, min(mip, 2u));
}

// every VPL's normal, the glossy ones' too (a glossy panel's VPLs beside the floor's)
fn aligned(c: Cluster) -> bool {
  let w = cluster_w(c);
  return w <= 0.0 || length(c.sum_wn + cluster_wgn(c)) >= COHERENT * w;
}

// Whether a cluster mixing faces (its normals not aligned) lies on a convex crease, from its
// four children: Σ_c (Σ_{i∈c} w_i n_i)·(μ_c − μ) > 0 where the children's VPLs stand in front of
// the cluster's mean along their own normals, i.e. the mean lies inside the solid, behind its
// faces. Such a cluster lights nothing on those faces (each face's receivers see the other
// face's VPLs from behind and their own edge-on), but its Gaussian spreads σ toward them: the
// Cornell tall block's front face got dots of up to 9× the reference's indirect light just
// below its top edge (tests/test_vsgl.py). In a concave crease (a floor meeting a wall) the
// mean is in the air in front of both faces, which do light each other. Leaves mix nothing.
fn convex(c: Cluster, index: u32, mip: u32) -> bool {
  if (mip == 0u || aligned(c)) {
    return false;
  }
  let mu = c.sum_wy / cluster_w(c);
  let d = descendants(index, mip, 1u);
  var k = 0.0;
  for (var i = 0u; i < 4u; i++) {
    let child = clusters[descendant(d, i)];
    let wc = cluster_w(child);
    if (wc > 0.0) {
      k += dot(child.sum_wn + cluster_wgn(child), child.sum_wy / wc - mu);
    }
  }
  return k > 0.0;
}

// The VSGL of cluster `index` (c, of level `mip`), without sub-lights.
fn cluster_vsgl(c: Cluster, index: u32, mip: u32) -> Vsgl {
  return vsgl_from_cluster(c, frame.light_pos.xyz, index, convex(c, index, mip));
}
