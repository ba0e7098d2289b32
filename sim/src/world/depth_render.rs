//! Object-order depth rendering for a pinhole camera: every pixel's depth is still the
//! exact f64 ray cast of [`World::cast_ray`](super::World::cast_ray), but each
//! obstacle (and each mesh triangle, through the mesh's BVH) is tested only on the
//! pixels it can cover, instead of every ray searching the whole scene.
//!
//! All of a camera's rays start at one point, so the rays that can hit a convex set
//! are exactly those whose pixel lies in the set's central projection. For a box or a
//! triangle that projection is the convex hull of its projected vertices (after
//! clipping it to the half-space in front of the camera), and its bounding rectangle,
//! widened by [`PIXEL_MARGIN`], is a superset of the pixels to test. An analytic
//! primitive (sphere, yawed box, z-cylinder, ellipsoid) is tested on the footprint of
//! its world AABB, which holds it (for an ellipsoid the exact AABB of
//! `Ellipsoid::aabb_half_extents`), so its footprint is a superset too. Each (pixel,
//! triangle or primitive) pair is then decided by the same closed-form f64 test as the
//! per-ray path, with the pixel's current nearest hit as `max_t`; a pair is skipped
//! only when the thing's distance from the camera is already no closer than that hit.
//! The nearest hit per pixel is a minimum, so the order of the tests does not change
//! it, and the image is bit for bit the per-ray one (`DepthCamera::capture_rays`,
//! compared in the tests on random scenes).
//!
//! The obstacles are found by walking the world's ray BVH, and a mesh's triangles by
//! walking its own, nearest subtree first (so that near hits cull what lies behind),
//! skipping every subtree out of range or out of view. Where a mesh subtree's
//! footprint holds fewer pixels than it has triangles (far away, or seen edge-on),
//! projecting each triangle would cost more than casting the few rays: those pixels'
//! rays are cast into that subtree alone ([`MeshBvh::first_crossing_below`]). Either
//! way the same triangle tests decide.
//!
//! **Clipping and the near guard.** A pixel ray's sensor-frame direction has a forward
//! component of at least c₀ = 1/√(1 + tan²(h_fov/2) + tan²(v_fov/2)), so a point hit at
//! distance t lies at x ≥ c₀ t. For anything at least [`NEAR_GUARD`] from the camera,
//! every point a ray can hit therefore has x ≥ δ = c₀ · `NEAR_GUARD`, and clipping its
//! hull at x = δ loses none. Anything closer (the camera inside or touching it) is
//! tested on every pixel.

use aviary_interfaces::math::{Mat3, Vec3};

use super::mesh::MeshObstacle;
use super::mesh_bvh::{Bvh4, Child, ChildBox, MeshBvh};
use super::primitive::Primitive;
use super::ray::{self, PreparedRay};

/// Obstacles closer than this to the camera [m] are tested on every pixel.
const NEAR_GUARD: f64 = 1e-3;
/// Widening of every projected rectangle [px]: far more than the f64 rounding of the
/// projection and of the ray tests (~1e-12 px), so no pixel whose ray the exact test
/// would hit is left out.
const PIXEL_MARGIN: f64 = 1e-3;
/// A mesh subtree whose footprint has fewer than `items / CAST_BELOW` pixels is ray
/// cast rather than descended (a cost heuristic only: results are the same).
const CAST_BELOW: usize = 4;
/// The 12 edges of a box whose corners are numbered by their (x, y, z) bits.
const BOX_EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];
const TRIANGLE_EDGES: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

/// A pinhole camera placed in the world, with its per-pixel world ray directions.
///
/// Pixel (i, j) (column i from the left, row j from the top, row-major index
/// j·W + i) sees the sensor-frame direction ∝ (1, (c_x − i)/f_x, (c_y − j)/f_y), with
/// c_x = W/2 − ½ and c_y = H/2 − ½ (sensor x forward, y left, z up).
pub(crate) struct View<'a> {
    /// Camera centre [m], world.
    pub origin: Vec3,
    /// World → sensor rotation.
    to_sensor: Mat3,
    /// Unit ray direction of every pixel, world, row-major: exactly the directions the
    /// per-ray caster uses.
    dirs: &'a [Vec3],
    width: usize,
    height: usize,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
    /// Clipping plane x = δ, sensor frame [m].
    near_x: f64,
    /// Rays hit only below this distance [m].
    range: f64,
}

/// An inclusive rectangle of pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rect {
    i0: usize,
    i1: usize,
    j0: usize,
    j1: usize,
}

impl Rect {
    fn pixels(&self) -> usize {
        (self.i1 - self.i0 + 1) * (self.j1 - self.j0 + 1)
    }
}

impl<'a> View<'a> {
    /// A camera at `origin` [m] with sensor → world rotation `to_world`, pixel grid
    /// `width × height` with focal lengths `fx`, `fy` [px], fields of view `h_fov`,
    /// `v_fov` [rad] (< π), per-pixel world ray directions `dirs` (row-major, each
    /// `to_world` times its sensor-frame direction) and largest range `range` [m].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        origin: Vec3,
        to_world: &Mat3,
        (width, height): (usize, usize),
        (fx, fy): (f64, f64),
        (h_fov, v_fov): (f64, f64),
        dirs: &'a [Vec3],
        range: f64,
    ) -> View<'a> {
        debug_assert_eq!(dirs.len(), width * height);
        let (th, tv) = ((0.5 * h_fov).tan(), (0.5 * v_fov).tan());
        let c0 = 1.0 / (1.0 + th * th + tv * tv).sqrt();
        View {
            origin,
            to_sensor: to_world.transpose(),
            dirs,
            width,
            height,
            fx,
            fy,
            cx: 0.5 * width as f64 - 0.5,
            cy: 0.5 * height as f64 - 0.5,
            // Rounded down a little: a lower plane only keeps more of the hull.
            near_x: 0.5 * c0 * NEAR_GUARD,
            range,
        }
    }

    fn full(&self) -> Rect {
        Rect {
            i0: 0,
            i1: self.width - 1,
            j0: 0,
            j1: self.height - 1,
        }
    }

    /// Distance [m] from the camera to the box (0 inside it).
    fn box_distance(&self, mins: &Vec3, maxs: &Vec3) -> f64 {
        let o = &self.origin;
        (mins - o).sup(&(o - maxs)).sup(&Vec3::zeros()).norm()
    }

    /// The pixels that can see anything of the convex hull of `points` (sensor frame)
    /// whose edges are `edges`, `distance` [m] away from the camera; `None` if none.
    fn rect(&self, points: &[Vec3], edges: &[(usize, usize)], distance: f64) -> Option<Rect> {
        if distance < NEAR_GUARD {
            return Some(self.full());
        }
        let x0 = self.near_x;
        // Bounds of (y/x, z/x) over the hull clipped to x ≥ x0.
        let (mut ulo, mut uhi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut vlo, mut vhi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut add = |x: f64, y: f64, z: f64| {
            let (u, v) = (y / x, z / x);
            ulo = ulo.min(u);
            uhi = uhi.max(u);
            vlo = vlo.min(v);
            vhi = vhi.max(v);
        };
        for p in points {
            if p.x >= x0 {
                add(p.x, p.y, p.z);
            }
        }
        for &(a, b) in edges {
            let (a, b) = (&points[a], &points[b]);
            if (a.x < x0) != (b.x < x0) {
                let s = (x0 - a.x) / (b.x - a.x);
                add(x0, a.y + (b.y - a.y) * s, a.z + (b.z - a.z) * s);
            }
        }
        if !(ulo <= uhi && vlo <= vhi) {
            return None; // behind the camera (or not finite)
        }
        // Column i sees u = (c_x − i)/f_x: larger u, smaller i.
        let span = |lo: f64, hi: f64, n: usize| -> Option<(usize, usize)> {
            let first = (lo - PIXEL_MARGIN).ceil().max(0.0);
            let last = (hi + PIXEL_MARGIN).floor().min(n as f64 - 1.0);
            (first <= last).then_some((first as usize, last as usize))
        };
        let (i0, i1) = span(self.cx - self.fx * uhi, self.cx - self.fx * ulo, self.width)?;
        let (j0, j1) = span(
            self.cy - self.fy * vhi,
            self.cy - self.fy * vlo,
            self.height,
        )?;
        Some(Rect { i0, i1, j0, j1 })
    }

    /// The pixels that can see anything in the box, `distance` [m] away.
    fn box_rect(&self, mins: &Vec3, maxs: &Vec3, distance: f64) -> Option<Rect> {
        if distance < NEAR_GUARD {
            return Some(self.full());
        }
        let base = self.to_sensor * (mins - self.origin);
        let e = maxs - mins;
        let (ex, ey, ez) = (
            self.to_sensor.column(0) * e.x,
            self.to_sensor.column(1) * e.y,
            self.to_sensor.column(2) * e.z,
        );
        let corners: [Vec3; 8] = std::array::from_fn(|c| {
            let mut p = base;
            if c & 1 != 0 {
                p += ex;
            }
            if c & 2 != 0 {
                p += ey;
            }
            if c & 4 != 0 {
                p += ez;
            }
            p
        });
        self.rect(&corners, &BOX_EDGES, distance)
    }

    /// Calls `f(pixel index, world ray direction)` for every pixel in `rect`.
    #[inline(always)]
    fn each_pixel(&self, rect: Rect, mut f: impl FnMut(usize, &Vec3)) {
        for j in rect.j0..=rect.j1 {
            let row = j * self.width;
            for k in row + rect.i0..=row + rect.i1 {
                f(k, &self.dirs[k]);
            }
        }
    }
}

impl Rect {
    /// The pixels in both.
    fn intersect(&self, other: &Rect) -> Option<Rect> {
        let r = Rect {
            i0: self.i0.max(other.i0),
            i1: self.i1.min(other.i1),
            j0: self.j0.max(other.j0),
            j1: self.j1.min(other.j1),
        };
        (r.i0 <= r.i1 && r.j0 <= r.j1).then_some(r)
    }
}

/// Visits, nearest first, the subtrees of `bvh` that lie in range and in view: calls
/// `f(child, distance [m], footprint)` and descends into an inner child when `f`
/// returns true (leaves are `f`'s to handle).
fn walk(view: &View, bvh: &Bvh4, f: &mut impl FnMut(&ChildBox, f64, Rect) -> bool) {
    if let Some(root) = bvh.root() {
        let d = view.box_distance(&root.mins, &root.maxs);
        walk_child(view, bvh, &root, d, f);
    }
}

fn walk_child(
    view: &View,
    bvh: &Bvh4,
    child: &ChildBox,
    distance: f64,
    f: &mut impl FnMut(&ChildBox, f64, Rect) -> bool,
) {
    if distance >= view.range {
        return;
    }
    let Some(rect) = view.box_rect(&child.mins, &child.maxs, distance) else {
        return;
    };
    let Child::Node(id) = child.child else {
        f(child, distance, rect);
        return;
    };
    if !f(child, distance, rect) {
        return;
    }
    // Children nearest first (insertion sort of at most four).
    let mut kids: [(f64, Option<ChildBox>); 4] = [(0.0, None); 4];
    let mut n = 0;
    for kid in bvh.children(id) {
        let d = view.box_distance(&kid.mins, &kid.maxs);
        let mut i = n;
        while i > 0 && kids[i - 1].0 > d {
            kids[i] = kids[i - 1];
            i -= 1;
        }
        kids[i] = (d, Some(kid));
        n += 1;
    }
    for (d, kid) in &kids[..n] {
        if let Some(kid) = kid {
            walk_child(view, bvh, kid, *d, f);
        }
    }
}

/// Lowers `best[k]` (initially the range, row-major per pixel) to the nearest hit of
/// pixel k's ray among `primitives`, exactly as the per-ray cast would; `bvh` is the
/// world's ray BVH over the primitives' boxes.
pub(crate) fn render(view: &View, bvh: &Bvh4, primitives: &[Primitive], best: &mut [f64]) {
    debug_assert_eq!(best.len(), view.dirs.len());
    let mut scratch = Scratch::default();
    let order = bvh.order();
    walk(view, bvh, &mut |child, _, _| {
        let Child::Leaf { first, count } = child.child else {
            return true;
        };
        for &index in &order[first..first + count] {
            let prim = &primitives[index as usize];
            let aabb = prim.aabb();
            let (mins, maxs) = (aabb.mins.coords, aabb.maxs.coords);
            let distance = view.box_distance(&mins, &maxs);
            if distance >= view.range {
                continue;
            }
            let Some(rect) = view.box_rect(&mins, &maxs, distance) else {
                continue;
            };
            match prim {
                Primitive::Mesh(mesh) => render_mesh(view, mesh, rect, best, &mut scratch),
                _ => view.each_pixel(rect, |k, dir| {
                    if best[k] > distance {
                        let ray = PreparedRay::new(view.origin, *dir);
                        if let Some(t) = prim.cast_ray(&ray, best[k]) {
                            best[k] = t;
                        }
                    }
                }),
            }
        }
        false
    });
}

/// Per-pixel buffers for solid meshes, allocated on first use and shared by all.
#[derive(Default)]
struct Scratch {
    first: Vec<f64>,
    front: Vec<bool>,
}

/// [`render`] for one mesh, whose box covers the pixels `rect`, with its solid or
/// shell semantics ([`MeshObstacle::cast_ray`]).
fn render_mesh(
    view: &View,
    mesh: &MeshObstacle,
    rect: Rect,
    best: &mut [f64],
    scratch: &mut Scratch,
) {
    if !mesh.is_solid() {
        MeshPass {
            view,
            bvh: mesh.ray_bvh(),
            clip: rect,
            best,
            front: None,
        }
        .run();
        return;
    }
    if mesh.origin_in_aabb(&view.origin) {
        // Whether a ray starts inside is decided per ray, by its first crossing.
        view.each_pixel(rect, |k, dir| {
            let ray = PreparedRay::new(view.origin, *dir);
            if let Some(t) = mesh.cast_ray(&ray, best[k]) {
                best[k] = t;
            }
        });
        return;
    }
    // The first crossing below each pixel's current hit; a back face first means the
    // ray starts inside (t = 0).
    if scratch.first.len() != best.len() {
        scratch.first = vec![0.0; best.len()];
        scratch.front = vec![false; best.len()];
    }
    view.each_pixel(rect, |k, _| {
        scratch.first[k] = best[k];
        scratch.front[k] = false;
    });
    MeshPass {
        view,
        bvh: mesh.ray_bvh(),
        clip: rect,
        best: &mut scratch.first,
        front: Some(&mut scratch.front),
    }
    .run();
    view.each_pixel(rect, |k, _| {
        let t = scratch.first[k];
        if t < best[k] {
            best[k] = if scratch.front[k] { t } else { 0.0 };
        }
    });
}

/// One mesh's object-order traversal, lowering `best` (and recording in `front`
/// whether each pixel's crossing is a front face, for solids) on the pixels `clip`
/// (the mesh's footprint: nothing of it is seen elsewhere).
struct MeshPass<'v, 'b> {
    view: &'v View<'v>,
    bvh: &'v MeshBvh,
    clip: Rect,
    best: &'b mut [f64],
    front: Option<&'b mut [bool]>,
}

impl MeshPass<'_, '_> {
    fn run(&mut self) {
        let (view, bvh) = (self.view, self.bvh);
        walk(view, bvh.bvh(), &mut |child, distance, rect| {
            let Some(rect) = rect.intersect(&self.clip) else {
                return false;
            };
            match child.child {
                Child::Leaf { first, count } => {
                    for slot in first..first + count {
                        self.triangle(slot);
                    }
                    false
                }
                Child::Node(id) if rect.pixels() * CAST_BELOW < child.items => {
                    view.each_pixel(rect, |k, dir| {
                        if self.best[k] > distance {
                            let ray = PreparedRay::new(view.origin, *dir);
                            if let Some(hit) = bvh.first_crossing_below(id, &ray, self.best[k]) {
                                self.record(k, hit);
                            }
                        }
                    });
                    false
                }
                Child::Node(_) => true,
            }
        });
    }

    #[inline(always)]
    fn record(&mut self, k: usize, (t, front): (f64, bool)) {
        self.best[k] = t;
        if let Some(f) = self.front.as_deref_mut() {
            f[k] = front;
        }
    }

    /// Tests the triangle at leaf slot `slot` on the pixels it can cover.
    #[inline]
    fn triangle(&mut self, slot: usize) {
        let view = self.view;
        let (a, e1, e2) = self.bvh.triangle(slot);
        let (b, c) = (a + e1, a + e2);
        let distance = view.box_distance(&a.inf(&b).inf(&c), &a.sup(&b).sup(&c));
        if distance >= view.range {
            return;
        }
        let qa = view.to_sensor * (a - view.origin);
        let points = [qa, qa + view.to_sensor * e1, qa + view.to_sensor * e2];
        let Some(rect) = view
            .rect(&points, &TRIANGLE_EDGES, distance)
            .and_then(|r| r.intersect(&self.clip))
        else {
            return;
        };
        view.each_pixel(rect, |k, dir| {
            if self.best[k] > distance {
                if let Some(hit) = ray::triangle_edges(&view.origin, dir, a, e1, e2, self.best[k]) {
                    self.record(k, hit);
                }
            }
        });
    }
}
