// Ray queries against the BVH of vsgl_wgpu/truth/bvh.py (bind group 1: nodes, triangles in leaf order).
// Three queries: closest hit, any hit (shadow rays) and an iterator over every hit along a ray
// (for one-bounce transport without the y -> x visibility, where every surface on the ray counts).

const BVH_STACK: u32 = 32u;  // > bvh.py MAX_DEPTH + 1: ordered traversal keeps at most depth + 1
const NO_HIT: u32 = 0xffffffffu;
const T_INF: f32 = 3.0e38;

struct BvhNode {
  lo: vec3<f32>,
  a: u32,       // interior: first of two adjacent children; leaf: first triangle
  hi: vec3<f32>,
  count: u32,   // 0 for interior nodes, else the leaf's triangle count
}

struct BvhTri {
  v0: vec3<f32>,
  material: u32,
  e1: vec3<f32>,  // v1 - v0
  index: u32,     // position in the scene's triangle list
  e2: vec3<f32>,  // v2 - v0
  _pad: u32,
}

@group(1) @binding(0) var<storage, read> bvh_nodes: array<BvhNode>;
@group(1) @binding(1) var<storage, read> bvh_tris: array<BvhTri>;

struct Ray {
  o: vec3<f32>,
  d: vec3<f32>,
  inv_d: vec3<f32>,
}

struct Hit {
  t: f32,
  tri: u32,  // NO_HIT for a miss
}

// Zero direction components become ±1e-30 so the slab test never computes 0 · inf = NaN.
fn make_ray(o: vec3<f32>, d: vec3<f32>) -> Ray {
  let safe = select(d, select(vec3<f32>(-1e-30), vec3<f32>(1e-30), d >= vec3<f32>(0.0)),
                    abs(d) < vec3<f32>(1e-30));
  return Ray(o, d, 1.0 / safe);
}

// Entry distance of the ray into the box within [0, tmax], or T_INF when it misses. The exit
// distance is scaled by 1 + 2γ₃ (Ize 2013, "Robust BVH ray traversal") so rounding never culls
// a box the ray grazes, flat boxes of axis-aligned quads included.
fn box_entry(lo: vec3<f32>, hi: vec3<f32>, r: Ray, tmax: f32) -> f32 {
  let t0 = (lo - r.o) * r.inv_d;
  let t1 = (hi - r.o) * r.inv_d;
  let tn = min(t0, t1);
  let tf = max(t0, t1);
  let t_enter = max(max(tn.x, tn.y), max(tn.z, 0.0));
  let t_exit = min(min(tf.x, tf.y), min(tf.z, tmax)) * 1.0000004;
  return select(T_INF, t_enter, t_enter <= t_exit);
}

// Möller–Trumbore, two-sided: the hit distance, or T_INF.
fn tri_distance(r: Ray, tri: BvhTri) -> f32 {
  let p = cross(r.d, tri.e2);
  let det = dot(tri.e1, p);
  if (det == 0.0) {
    return T_INF;
  }
  let inv_det = 1.0 / det;
  let s = r.o - tri.v0;
  let u = dot(s, p) * inv_det;
  let q = cross(s, tri.e1);
  let v = dot(r.d, q) * inv_det;
  let t = dot(tri.e2, q) * inv_det;
  let inside = u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0;
  return select(T_INF, t, inside);
}

fn tri_normal(tri: BvhTri) -> vec3<f32> {
  return normalize(cross(tri.e1, tri.e2));
}

// Closest hit in (0, tmax), or with `any_hit` the first one found (shadow rays). Children are
// visited near first.
fn bvh_trace(r: Ray, tmax: f32, any_hit: bool) -> Hit {
  var best = Hit(tmax, NO_HIT);
  var stack: array<u32, BVH_STACK>;
  let root = bvh_nodes[0];
  let t_root = box_entry(root.lo, root.hi, r, tmax);
  if (t_root == T_INF) {
    return best;
  }
  stack[0] = 0u;
  var sp = 1u;
  while (sp > 0u) {
    sp -= 1u;
    let node = bvh_nodes[stack[sp]];
    if (node.count > 0u) {
      for (var i = node.a; i < node.a + node.count; i++) {
        let t = tri_distance(r, bvh_tris[i]);
        if (t < best.t) {
          best = Hit(t, i);
          if (any_hit) {
            return best;
          }
        }
      }
      continue;
    }
    let c0 = bvh_nodes[node.a];
    let c1 = bvh_nodes[node.a + 1u];
    let t0 = box_entry(c0.lo, c0.hi, r, best.t);
    let t1 = box_entry(c1.lo, c1.hi, r, best.t);
    let near_first = t0 <= t1;
    let t_near = min(t0, t1);
    let t_far = max(t0, t1);
    if (t_far != T_INF) {  // far child pushed first so the near one is popped next
      stack[sp] = select(node.a, node.a + 1u, near_first);
      sp += 1u;
    }
    if (t_near != T_INF) {
      stack[sp] = select(node.a + 1u, node.a, near_first);
      sp += 1u;
    }
  }
  return best;
}

fn bvh_occluded(r: Ray, tmax: f32) -> bool {
  return bvh_trace(r, tmax, true).tri != NO_HIT;
}

// Every hit along a ray, in no particular order: `hits_begin`, then `hits_next` until NO_HIT.
// A triangle is in exactly one leaf, so each surface crossing is reported exactly once.
struct HitIter {
  r: Ray,
  tmax: f32,
  cur: u32,  // next triangle of the current leaf
  end: u32,
  sp: u32,
  stack: array<u32, BVH_STACK>,
}

fn hits_begin(r: Ray, tmax: f32) -> HitIter {
  var it: HitIter;
  it.r = r;
  it.tmax = tmax;
  it.cur = 0u;
  it.end = 0u;
  let root = bvh_nodes[0];
  it.sp = select(0u, 1u, box_entry(root.lo, root.hi, r, tmax) != T_INF);
  it.stack[0] = 0u;
  return it;
}

fn hits_next(it: ptr<function, HitIter>) -> Hit {
  loop {
    while ((*it).cur < (*it).end) {
      let i = (*it).cur;
      (*it).cur = i + 1u;
      let t = tri_distance((*it).r, bvh_tris[i]);
      if (t < (*it).tmax) {
        return Hit(t, i);
      }
    }
    if ((*it).sp == 0u) {
      break;
    }
    (*it).sp -= 1u;
    let node = bvh_nodes[(*it).stack[(*it).sp]];
    if (node.count > 0u) {
      (*it).cur = node.a;
      (*it).end = node.a + node.count;
      continue;
    }
    for (var c = node.a; c < node.a + 2u; c++) {
      let child = bvh_nodes[c];
      if (box_entry(child.lo, child.hi, (*it).r, (*it).tmax) != T_INF) {
        (*it).stack[(*it).sp] = c;
        (*it).sp += 1u;
      }
    }
  }
  return Hit((*it).tmax, NO_HIT);
}
