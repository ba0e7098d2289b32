//! The ray-cast BVHs: [`Bvh4`], 4-wide nodes with f32 boxes, so that one node visit
//! tests four children with packed single-precision min/max (plain SSE2 on x86-64, no
//! target features needed), and leaves of up to [`MAX_LEAF`] items stored in traversal
//! order. It serves each mesh ([`MeshBvh`], triangles with their edges precomputed)
//! and the world's top level over its obstacles (`World::cast_prepared`), and its
//! nodes can also be walked object-order ([`Bvh4::root`], [`Bvh4::children`]) by the
//! depth renderer (`depth_render`).
//!
//! parry's `TriMesh` BVH (binary, f64, one triangle per leaf) still serves the point
//! queries; rays spend most of their time in the mesh traversal (a camera inside a
//! tunnel enters every ring's box on its way to the wall), where this one is 1.4–1.8×
//! faster on the benchmark scene's tunnel (`cargo bench -p aviary-sim --bench camera`).
//!
//! **Exactness.** Triangles (and, at the world's top level, the obstacles' own closed
//! forms) are intersected in f64 with the original ray ([`ray::triangle_edges`]), so a
//! hit's distance is bit for bit the brute-force one.
//! Boxes only cull, and are conservative: the traversal starts at the ray's entry into
//! the root box (so the f32 origin is within the root box's radius R of the box centre),
//! boxes are stored relative to that centre, rounded outward and padded by
//! `2⁻¹⁸ R`, ~8× the worst f32 error of the origin, the direction and the slab
//! arithmetic over a path of length ≤ 2√3 R; a NaN slab (ray exactly in a slab
//! plane) never culls wrongly, see [`entries`].

use aviary_interfaces::math::Vec3;

use super::ray::{self, PreparedRay};

/// Largest number of items (triangles, obstacles) in a leaf.
const MAX_LEAF: usize = 4;
/// SAH bins per axis.
const BINS: usize = 12;
/// Deepest binary split; deeper subtrees become (larger) leaves.
const MAX_DEPTH: usize = 48;
/// Traversal stack: at most three deferred children per level.
const STACK: usize = 3 * MAX_DEPTH + 4;
/// Smaller traversal stacks, used when a tree is shallow enough: the stack array is
/// initialised on every ray, which for the full [`STACK`] costs as much as a few node
/// visits.
const SMALL_STACKS: [usize; 2] = [16, 64];
/// `count` of an unused child slot.
const EMPTY: u32 = u32::MAX;
/// Coordinate of an unused child's (point) box: beyond any ray's reach.
const FAR: f32 = 1e30;

/// A triangle as Möller–Trumbore wants it: a vertex and the two edges from it.
#[derive(Clone, Copy, Debug)]
struct Tri {
    a: Vec3,
    e1: Vec3,
    e2: Vec3,
}

/// Four child boxes, structure of arrays `[axis][child]`, relative to the mesh centre,
/// and what each child is: `count == 0` the node `first`, `count == EMPTY` unused,
/// otherwise `count` triangles from `first`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node4 {
    mins: [[f32; 4]; 3],
    maxs: [[f32; 4]; 3],
    first: [u32; 4],
    count: [u32; 4],
}

/// A 4-wide BVH with f32 boxes over items given by their f64 boxes (triangles of a
/// mesh, or the world's obstacles): it only culls, the caller's leaf test decides.
/// Immutable once built.
#[derive(Clone)]
pub(crate) struct Bvh4 {
    nodes: Vec<Node4>,
    /// The item (index into the boxes given to [`Bvh4::new`]) at each leaf slot, in
    /// leaf order: leaf children cover contiguous slot ranges.
    order: Vec<u32>,
    /// Root box [m], world, padded like the f32 boxes (so that no ray lies in its
    /// faces: a NaN slab in the f64 entry test would cull wrongly).
    root_mins: Vec3,
    root_maxs: Vec3,
    /// Centre of the root box [m], world: the origin of the f32 boxes.
    center: Vec3,
    /// Most deferred children the traversal can hold at once: three per level.
    stack_need: usize,
    /// Number of items under each child of each node (parallel to `nodes`).
    items: Vec<[u32; 4]>,
}

/// A child slot of a [`Bvh4`] node, as object-order traversals see it.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Child {
    /// The inner node with this id.
    Node(u32),
    /// Leaf slots `first..first + count`.
    Leaf { first: usize, count: usize },
}

/// A child with its box [m], world (padded, so it contains every item under it), and
/// the number of items under it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChildBox {
    pub child: Child,
    pub mins: Vec3,
    pub maxs: Vec3,
    pub items: usize,
}

impl Bvh4 {
    /// Builds over `boxes` (min, max corners [m], world, finite).
    pub fn new(boxes: &[(Vec3, Vec3)]) -> Self {
        let mut items: Vec<Item> = boxes
            .iter()
            .enumerate()
            .map(|(i, &(mins, maxs))| Item {
                mins,
                maxs,
                centroid: (mins + maxs) * 0.5,
                index: i as u32,
            })
            .collect();
        if items.is_empty() {
            return Bvh4 {
                nodes: Vec::new(),
                order: Vec::new(),
                root_mins: Vec3::zeros(),
                root_maxs: Vec3::zeros(),
                center: Vec3::zeros(),
                stack_need: 0,
                items: Vec::new(),
            };
        }
        let mut binary = vec![bounds(&items)];
        split(&mut binary, 0, &mut items, 0, 0);
        let (root_mins, root_maxs) = (binary[0].mins, binary[0].maxs);
        let center = (root_mins + root_maxs) * 0.5;
        let radius = ((root_maxs - root_mins) * 0.5).norm();
        let pad = radius * 2f64.powi(-18) + 1e-9;
        let mut nodes = Vec::with_capacity(binary.len() / 2 + 1);
        let frame = Frame { center, pad };
        collapse(&binary, &mut nodes, &frame, &[&binary[0]]);
        let stack_need = 3 * levels(&nodes, 0);
        let mut counts = vec![[0; 4]; nodes.len()];
        count_items(&nodes, 0, &mut counts);
        Bvh4 {
            stack_need,
            items: counts,
            nodes,
            order: items.iter().map(|it| it.index).collect(),
            root_mins: root_mins.add_scalar(-pad),
            root_maxs: root_maxs.add_scalar(pad),
            center,
        }
    }

    /// The item at each leaf slot (see [`Bvh4::closest`]).
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// The whole tree as one child (`None` when empty): the root node, its box, and
    /// every item.
    pub fn root(&self) -> Option<ChildBox> {
        (!self.nodes.is_empty()).then_some(ChildBox {
            child: Child::Node(0),
            mins: self.root_mins,
            maxs: self.root_maxs,
            items: self.order.len(),
        })
    }

    /// The used children of node `id` (from [`Bvh4::root`] or an earlier call).
    pub fn children(&self, id: u32) -> impl Iterator<Item = ChildBox> + '_ {
        let node = &self.nodes[id as usize];
        let items = &self.items[id as usize];
        (0..4).filter(|&c| node.count[c] != EMPTY).map(move |c| {
            let corner = |b: &[[f32; 4]; 3]| {
                self.center + Vec3::new(f64::from(b[0][c]), f64::from(b[1][c]), f64::from(b[2][c]))
            };
            // f32 → f64 is exact; adding the centre rounds by far less than the pad.
            ChildBox {
                child: match node.count[c] {
                    0 => Child::Node(node.first[c]),
                    n => Child::Leaf {
                        first: node.first[c] as usize,
                        count: n as usize,
                    },
                },
                mins: corner(&node.mins),
                maxs: corner(&node.maxs),
                items: items[c] as usize,
            }
        })
    }

    /// The closest hit below `max_t`: `leaf(slot, best)` tests the item at leaf slot
    /// `slot` (`self.order()[slot]`) and returns its hit (t, data) only when
    /// t < `best`; leaves are visited nearest box first and `best` shrinks with every
    /// hit. The result is the minimum over every item of `leaf`'s t (ties: the first
    /// one found), as a brute-force loop would find it.
    #[inline(always)]
    pub fn closest<T>(
        &self,
        ray: &PreparedRay,
        max_t: f64,
        leaf: impl FnMut(usize, f64) -> Option<(f64, T)>,
    ) -> Option<(f64, T)> {
        self.closest_below(0, ray, max_t, leaf)
    }

    /// [`Bvh4::closest`] over the subtree of node `start` only (0: the whole tree).
    #[inline(always)]
    pub fn closest_below<T>(
        &self,
        start: u32,
        ray: &PreparedRay,
        max_t: f64,
        leaf: impl FnMut(usize, f64) -> Option<(f64, T)>,
    ) -> Option<(f64, T)> {
        if self.nodes.is_empty() {
            return None;
        }
        // The smallest stack the tree fits in.
        if self.stack_need <= SMALL_STACKS[0] {
            self.walk::<{ SMALL_STACKS[0] }, T>(start, ray, max_t, leaf)
        } else if self.stack_need <= SMALL_STACKS[1] {
            self.walk::<{ SMALL_STACKS[1] }, T>(start, ray, max_t, leaf)
        } else {
            self.walk::<STACK, T>(start, ray, max_t, leaf)
        }
    }

    /// [`Bvh4::closest_below`] of a non-empty tree with a stack of `S ≥ stack_need`
    /// entries.
    #[inline(always)]
    fn walk<const S: usize, T>(
        &self,
        start: u32,
        ray: &PreparedRay,
        max_t: f64,
        mut leaf: impl FnMut(usize, f64) -> Option<(f64, T)>,
    ) -> Option<(f64, T)> {
        debug_assert!(self.stack_need <= S);
        let t_root = ray::aabb_entry(ray, &self.root_mins, &self.root_maxs);
        // `aabb_entry` says f64::MAX on a miss.
        if t_root == f64::MAX || t_root >= max_t {
            return None;
        }
        // Boxes are culled from the root entry point, relative to the centre.
        let o = ray.origin + ray.dir * t_root - self.center;
        let o = [o.x as f32, o.y as f32, o.z as f32];
        let inv = [
            ray.inv_dir.x as f32,
            ray.inv_dir.y as f32,
            ray.inv_dir.z as f32,
        ];
        // `best` in the shifted f32 frame, rounded up.
        let bound = |best: f64| ((best - t_root) * (1.0 + 1e-6)) as f32;
        let mut best = max_t;
        let mut best32 = bound(best);
        let mut hit = None;
        let mut stack = [(0u32, 0f32); S];
        let mut sp = 0;
        let mut node = &self.nodes[start as usize];
        loop {
            let t = entries(&o, &inv, node, best32);
            // The children hit, nearest first (insertion sort of at most four).
            let mut order = [0usize; 4];
            let mut n = 0;
            for c in 0..4 {
                if t[c] < best32 {
                    let mut i = n;
                    while i > 0 && t[order[i - 1]] > t[c] {
                        order[i] = order[i - 1];
                        i -= 1;
                    }
                    order[i] = c;
                    n += 1;
                }
            }
            // Inner children: the nearest is next, the others are deferred (farthest
            // deepest in the stack).
            let mut next = None;
            for &c in order[..n].iter().rev() {
                if node.count[c] == 0 {
                    if let Some(deferred) = next.replace((node.first[c], t[c])) {
                        stack[sp] = deferred;
                        sp += 1;
                    }
                }
            }
            // Leaves at once, nearest first.
            for &c in &order[..n] {
                let count = node.count[c];
                if count == 0 || count == EMPTY || t[c] >= best32 {
                    continue;
                }
                let first = node.first[c] as usize;
                for slot in first..first + count as usize {
                    if let Some(h) = leaf(slot, best) {
                        best = h.0;
                        best32 = bound(best);
                        hit = Some(h);
                    }
                }
            }
            match next {
                Some((id, tn)) if tn < best32 => node = &self.nodes[id as usize],
                _ => loop {
                    // The next deferred subtree that can still hold a closer hit.
                    if sp == 0 {
                        return hit;
                    }
                    sp -= 1;
                    let (id, tn) = stack[sp];
                    if tn < best32 {
                        node = &self.nodes[id as usize];
                        break;
                    }
                },
            }
        }
    }
}

/// The ray-cast BVH of one mesh (immutable once built).
#[derive(Clone)]
pub(crate) struct MeshBvh {
    bvh: Bvh4,
    /// The triangles in the BVH's leaf order.
    tris: Vec<Tri>,
}

impl MeshBvh {
    /// Builds over `triangles` (indices into `vertices`, already validated).
    pub fn new(vertices: &[Vec3], triangles: &[[u32; 3]]) -> Self {
        let boxes: Vec<(Vec3, Vec3)> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| vertices[k as usize]);
                (a.inf(&b).inf(&c), a.sup(&b).sup(&c))
            })
            .collect();
        let bvh = Bvh4::new(&boxes);
        let tris = bvh
            .order()
            .iter()
            .map(|&i| {
                let [a, b, c] = triangles[i as usize].map(|k| vertices[k as usize]);
                Tri {
                    a,
                    e1: b - a,
                    e2: c - a,
                }
            })
            .collect();
        MeshBvh { bvh, tris }
    }

    /// The first triangle crossing below `max_t`: (t, front face?), exactly as the
    /// brute-force minimum of [`ray::triangle`] over all triangles (ties aside).
    pub fn first_crossing(&self, ray: &PreparedRay, max_t: f64) -> Option<(f64, bool)> {
        self.first_crossing_below(0, ray, max_t)
    }

    /// [`MeshBvh::first_crossing`] among the triangles under node `start` only.
    #[inline]
    pub fn first_crossing_below(
        &self,
        start: u32,
        ray: &PreparedRay,
        max_t: f64,
    ) -> Option<(f64, bool)> {
        self.bvh.closest_below(start, ray, max_t, |slot, best| {
            let tri = &self.tris[slot];
            ray::triangle_edges(&ray.origin, &ray.dir, &tri.a, &tri.e1, &tri.e2, best)
        })
    }

    /// The tree, for object-order traversals (leaf slots index [`MeshBvh::triangle`]).
    pub fn bvh(&self) -> &Bvh4 {
        &self.bvh
    }

    /// The triangle at leaf slot `slot`: its vertex a and edges e1 = b − a, e2 = c − a
    /// [m], world.
    #[inline]
    pub fn triangle(&self, slot: usize) -> (&Vec3, &Vec3, &Vec3) {
        let t = &self.tris[slot];
        (&t.a, &t.e1, &t.e2)
    }
}

/// Entry distances (shifted frame) of the ray into a node's four boxes, `f32::INFINITY`
/// where it misses one or would enter it after `best`.
///
/// The selects compile to packed `minps`/`maxps`. A ray lying exactly in a slab plane
/// (0 · ∞ = NaN) is treated as outside that slab or left unconstrained by it; either is
/// right, since the plane is the padded box's and the true ray lies within the padding
/// of it, outside the true box.
#[inline(always)]
fn entries(o: &[f32; 3], inv: &[f32; 3], node: &Node4, best: f32) -> [f32; 4] {
    let mut t_enter = [0f32; 4];
    let mut t_exit = [best; 4];
    for k in 0..3 {
        for c in 0..4 {
            let t1 = (node.mins[k][c] - o[k]) * inv[k];
            let t2 = (node.maxs[k][c] - o[k]) * inv[k];
            let lo = if t1 < t2 { t1 } else { t2 };
            let hi = if t1 < t2 { t2 } else { t1 };
            t_enter[c] = if lo > t_enter[c] { lo } else { t_enter[c] };
            t_exit[c] = if hi < t_exit[c] { hi } else { t_exit[c] };
        }
    }
    std::array::from_fn(|c| {
        if t_enter[c] <= t_exit[c] {
            t_enter[c]
        } else {
            f32::INFINITY
        }
    })
}

/// Fills `counts[id]` (items under each child of `nodes[id]`) for the subtree at `id`;
/// returns the number of items under `nodes[id]`.
fn count_items(nodes: &[Node4], id: u32, counts: &mut [[u32; 4]]) -> u32 {
    let node = &nodes[id as usize];
    let mut total = 0;
    for c in 0..4 {
        let n = match node.count[c] {
            EMPTY => 0,
            0 => count_items(nodes, node.first[c], counts),
            n => n,
        };
        counts[id as usize][c] = n;
        total += n;
    }
    total
}

/// Number of node levels in the subtree at `nodes[id]` (1 for a node of leaves only).
fn levels(nodes: &[Node4], id: u32) -> usize {
    let node = &nodes[id as usize];
    1 + (0..4)
        .filter(|&c| node.count[c] == 0)
        .map(|c| levels(nodes, node.first[c]))
        .max()
        .unwrap_or(0)
}

/// A binary build node: its exact box and either two children at `first`, `first + 1`
/// (`count == 0`) or `count` triangles from `first`.
#[derive(Clone, Copy, Debug)]
struct Node2 {
    mins: Vec3,
    maxs: Vec3,
    first: u32,
    count: u32,
}

/// Per-triangle build record.
#[derive(Clone, Copy)]
struct Item {
    mins: Vec3,
    maxs: Vec3,
    centroid: Vec3,
    index: u32,
}

fn bounds(items: &[Item]) -> Node2 {
    let (mins, maxs) = items.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), it| (lo.inf(&it.mins), hi.sup(&it.maxs)),
    );
    Node2 {
        mins,
        maxs,
        first: 0,
        count: 0,
    }
}

/// Half the surface area of a box.
fn area(mins: &Vec3, maxs: &Vec3) -> f64 {
    let e = (maxs - mins).sup(&Vec3::zeros());
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// Makes `nodes[id]` (whose box is set) a leaf over `items` (triangles from `offset`
/// in the final order) or splits it with the binned SAH and recurses.
fn split(nodes: &mut Vec<Node2>, id: usize, items: &mut [Item], offset: usize, depth: usize) {
    let mid = if items.len() <= MAX_LEAF || depth >= MAX_DEPTH {
        None
    } else {
        sah_partition(items, &nodes[id])
    };
    let Some(mid) = mid else {
        nodes[id].first = offset as u32;
        nodes[id].count = items.len() as u32;
        return;
    };
    let (lo, hi) = items.split_at_mut(mid);
    let left = nodes.len();
    nodes.push(bounds(lo));
    nodes.push(bounds(hi));
    nodes[id].first = left as u32;
    nodes[id].count = 0;
    split(nodes, left, lo, offset, depth + 1);
    split(nodes, left + 1, hi, offset + mid, depth + 1);
}

/// Partitions `items` at the cheapest binned-SAH plane and returns the size of the
/// left part; `None` (make a leaf) when all centroids coincide, or when the node is
/// small and no split beats testing every triangle.
fn sah_partition(items: &mut [Item], node: &Node2) -> Option<usize> {
    let (cmin, cmax) = items.iter().fold(
        (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), it| (lo.inf(&it.centroid), hi.sup(&it.centroid)),
    );
    let bin = |axis: usize, c: f64| {
        let f = (c - cmin[axis]) / (cmax[axis] - cmin[axis]) * BINS as f64;
        (f as usize).min(BINS - 1)
    };
    // (cost, axis, first bin of the right part)
    let mut best: Option<(f64, usize, usize)> = None;
    for axis in 0..3 {
        if cmax[axis] <= cmin[axis] {
            continue;
        }
        let mut count = [0usize; BINS];
        let mut bmin = [Vec3::repeat(f64::INFINITY); BINS];
        let mut bmax = [Vec3::repeat(f64::NEG_INFINITY); BINS];
        for it in items.iter() {
            let b = bin(axis, it.centroid[axis]);
            count[b] += 1;
            bmin[b] = bmin[b].inf(&it.mins);
            bmax[b] = bmax[b].sup(&it.maxs);
        }
        // Right sweep: area and count of bins i.. .
        let mut right = [(0.0, 0usize); BINS];
        let (mut lo, mut hi, mut n) = (bmin[BINS - 1], bmax[BINS - 1], count[BINS - 1]);
        right[BINS - 1] = (area(&lo, &hi), n);
        for i in (1..BINS - 1).rev() {
            lo = lo.inf(&bmin[i]);
            hi = hi.sup(&bmax[i]);
            n += count[i];
            right[i] = (area(&lo, &hi), n);
        }
        let (mut lo, mut hi, mut n) = (bmin[0], bmax[0], 0);
        for i in 0..BINS - 1 {
            lo = lo.inf(&bmin[i]);
            hi = hi.sup(&bmax[i]);
            n += count[i];
            let (right_area, right_count) = right[i + 1];
            if n == 0 || right_count == 0 {
                continue;
            }
            let cost = area(&lo, &hi) * n as f64 + right_area * right_count as f64;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i + 1));
            }
        }
    }
    let (cost, axis, first_right) = best?;
    if items.len() <= 2 * MAX_LEAF && cost >= area(&node.mins, &node.maxs) * items.len() as f64 {
        return None;
    }
    let (mut i, mut j) = (0, items.len());
    while i < j {
        if bin(axis, items[i].centroid[axis]) < first_right {
            i += 1;
        } else {
            j -= 1;
            items.swap(i, j);
        }
    }
    Some(i)
}

/// Where the f32 boxes live: relative to `center`, padded by `pad` [m].
struct Frame {
    center: Vec3,
    pad: f64,
}

impl Frame {
    /// `x` (world) relative to the centre, moved by `pad` towards `-∞` (`sign` −1) or
    /// `+∞` (+1), then rounded to f32 in the same direction.
    fn round(&self, x: f64, k: usize, sign: f64) -> f32 {
        let v = x - self.center[k] + sign * self.pad;
        let r = v as f32;
        if sign < 0.0 && f64::from(r) > v {
            r.next_down()
        } else if sign > 0.0 && f64::from(r) < v {
            r.next_up()
        } else {
            r
        }
    }
}

/// Appends the 4-wide node over `children` (one to four binary nodes), opening
/// internal children (largest first) until there are four; returns its index.
fn collapse(binary: &[Node2], out: &mut Vec<Node4>, frame: &Frame, children: &[&Node2]) -> u32 {
    let mut kids: Vec<&Node2> = children.to_vec();
    while kids.len() < 4 {
        let widest = kids
            .iter()
            .enumerate()
            .filter(|(_, k)| k.count == 0)
            .max_by(|a, b| area(&a.1.mins, &a.1.maxs).total_cmp(&area(&b.1.mins, &b.1.maxs)))
            .map(|(i, _)| i);
        let Some(i) = widest else { break };
        let k = kids.swap_remove(i);
        let f = k.first as usize;
        kids.extend([&binary[f], &binary[f + 1]]);
    }
    let id = out.len();
    out.push(Node4 {
        mins: [[FAR; 4]; 3],
        maxs: [[FAR; 4]; 3],
        first: [0; 4],
        count: [EMPTY; 4],
    });
    for (c, kid) in kids.into_iter().enumerate() {
        for k in 0..3 {
            out[id].mins[k][c] = frame.round(kid.mins[k], k, -1.0);
            out[id].maxs[k][c] = frame.round(kid.maxs[k], k, 1.0);
        }
        let (first, count) = if kid.count > 0 {
            (kid.first, kid.count)
        } else {
            let f = kid.first as usize;
            (
                collapse(binary, out, frame, &[&binary[f], &binary[f + 1]]),
                0,
            )
        };
        out[id].first[c] = first;
        out[id].count[c] = count;
    }
    id as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn brute(
        vertices: &[Vec3],
        triangles: &[[u32; 3]],
        ray: &PreparedRay,
        max_t: f64,
    ) -> Option<f64> {
        triangles
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(|k| vertices[k as usize]);
                ray::triangle(ray, &a, &b, &c, max_t).map(|h| h.0)
            })
            .min_by(f64::total_cmp)
    }

    fn vec_in(rng: &mut Pcg64, h: f64) -> Vec3 {
        Vec3::new(
            rng.random_range(-h..h),
            rng.random_range(-h..h),
            rng.random_range(-h..h),
        )
    }

    /// `n` random triangles of size ~`size` in a cube of half-size `h` around `c`.
    fn soup(rng: &mut Pcg64, n: usize, c: Vec3, h: f64, size: f64) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for i in 0..n as u32 {
            let p = c + vec_in(rng, h);
            vertices.extend([p, p + vec_in(rng, size), p + vec_in(rng, size)]);
            triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        (vertices, triangles)
    }

    fn check(vertices: &[Vec3], triangles: &[[u32; 3]], rays: &[(Vec3, Vec3, f64)]) -> usize {
        let bvh = MeshBvh::new(vertices, triangles);
        let mut hits = 0;
        for &(o, d, max_t) in rays {
            let ray = PreparedRay::new(o, d);
            let want = brute(vertices, triangles, &ray, max_t);
            let got = bvh.first_crossing(&ray, max_t).map(|h| h.0);
            assert_eq!(got, want, "o {o:?} d {d:?} max_t {max_t}");
            hits += usize::from(got.is_some());
        }
        hits
    }

    #[test]
    fn random_soup_matches_brute_force() {
        let mut rng = Pcg64::seed_from_u64(11);
        let c = Vec3::new(3.0, -2.0, 1.0);
        let (vertices, triangles) = soup(&mut rng, 3000, c, 5.0, 0.6);
        let rays: Vec<_> = (0..4000)
            .map(|i| {
                let o = c + vec_in(&mut rng, 8.0);
                let d = vec_in(&mut rng, 1.0).normalize();
                (o, d, if i % 3 == 0 { f64::INFINITY } else { 6.0 })
            })
            .collect();
        let hits = check(&vertices, &triangles, &rays);
        assert!(hits > 500, "only {hits} hits");
    }

    #[test]
    fn axis_aligned_and_far_rays_match_brute_force() {
        let mut rng = Pcg64::seed_from_u64(12);
        let c = Vec3::new(-40.0, 25.0, 3.0);
        let (mut vertices, triangles) = soup(&mut rng, 800, c, 3.0, 0.8);
        // Put vertices on a grid so that rays run exactly in slab planes.
        for v in &mut vertices {
            *v = v.map(|x| (x * 4.0).round() / 4.0);
        }
        let triangles: Vec<_> = triangles
            .into_iter()
            .filter(|t| {
                let [a, b, c] = t.map(|k| vertices[k as usize]);
                (b - a).cross(&(c - a)).norm() > 0.0
            })
            .collect();
        let mut rays = Vec::new();
        for _ in 0..3000 {
            let o = (c + vec_in(&mut rng, 5.0)).map(|x| (x * 4.0).round() / 4.0);
            let axis = rng.random_range(0..3);
            let mut d = Vec3::zeros();
            d[axis] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            rays.push((o, d, 20.0));
        }
        // Far away origins (the f32 frame starts at the root box).
        for _ in 0..1000 {
            let o = c + vec_in(&mut rng, 1.0).normalize() * 3000.0;
            let d = (c + vec_in(&mut rng, 2.0) - o).normalize();
            rays.push((o, d, f64::INFINITY));
        }
        let hits = check(&vertices, &triangles, &rays);
        assert!(hits > 500, "only {hits} hits");
    }

    #[test]
    fn inside_a_tube_matches_brute_force() {
        // A 20 m tube of 64 × 100 quads, seen from inside, as in the camera benchmark.
        let (n, rings, r) = (64u32, 101u32, 2.0);
        let vertices: Vec<Vec3> = (0..rings)
            .flat_map(|i| {
                (0..n).map(move |j| {
                    let th = std::f64::consts::TAU * j as f64 / n as f64;
                    Vec3::new(0.2 * i as f64, r * th.cos(), r * th.sin())
                })
            })
            .collect();
        let triangles = crate::world::tests::tube_triangles(rings, n);
        let mut rng = Pcg64::seed_from_u64(13);
        let rays: Vec<_> = (0..3000)
            .map(|_| {
                let o = Vec3::new(rng.random_range(0.0..20.0), 0.0, 0.0) + vec_in(&mut rng, 1.0);
                (o, vec_in(&mut rng, 1.0).normalize(), 10.0)
            })
            .collect();
        let hits = check(&vertices, &triangles, &rays);
        assert!(hits > 2000, "only {hits} hits");
    }

    #[test]
    fn tiny_meshes_build_and_cast() {
        let v = [Vec3::zeros(), Vec3::x(), Vec3::y()];
        let bvh = MeshBvh::new(&v, &[[0, 1, 2]]);
        let ray = PreparedRay::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::z());
        assert_eq!(bvh.first_crossing(&ray, 10.0).map(|h| h.0), Some(1.0));
        assert_eq!(bvh.first_crossing(&ray, 1.0), None);
    }
}
