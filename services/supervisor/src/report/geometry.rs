//! Obstacles seen from a view: their true cross-sections under orthographic projection
//! onto a world plane (x–y top view, x–z and y–z side views), as closed outlines, and
//! their outlines in an orthographic view along any direction ([`Oblique`], the swarm
//! paths' 3D view; see [`oblique_outlines`]).
//!
//! * sphere → circle; upright cylinder → circle (top) or rectangle (side);
//! * box (yawed about z) → convex hull of its eight projected corners;
//! * ellipsoid → the projected ellipse: with shape matrix `M = R diag(a², b², c²) Rᵀ`
//!   the solid is `{c + M^½ u : ‖u‖ ≤ 1}`, and its shadow on the plane of axes (i, j)
//!   is the ellipse of shape matrix `M₂ = P M Pᵀ` (the 2×2 block of `M` at i, j);
//! * mesh → its projected triangles (degenerate ones dropped), filled together.

use aviary_interfaces::geometry::rotation_from_rpy_deg;
use aviary_interfaces::math::{Mat3, Vec3};
use aviary_interfaces::scenario::ObstacleConfig;

/// A world plane to draw in: the two world axes it keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// Top view: x right, y up.
    Xy,
    /// Side view: x right, z up.
    Xz,
    /// Side view: y right, z up.
    Yz,
}

impl View {
    pub const ALL: [View; 3] = [View::Xy, View::Xz, View::Yz];

    /// World axis indices (horizontal, vertical).
    pub fn axes(self) -> (usize, usize) {
        match self {
            View::Xy => (0, 1),
            View::Xz => (0, 2),
            View::Yz => (1, 2),
        }
    }

    /// Axis names (`"x"`, `"y"`).
    pub fn names(self) -> (&'static str, &'static str) {
        match self {
            View::Xy => ("x", "y"),
            View::Xz => ("x", "z"),
            View::Yz => ("y", "z"),
        }
    }

    /// `xy`, `xz`, `yz` (figure element ids).
    pub fn tag(self) -> &'static str {
        match self {
            View::Xy => "xy",
            View::Xz => "xz",
            View::Yz => "yz",
        }
    }

    /// A world point in this view.
    pub fn project(self, p: [f64; 3]) -> (f64, f64) {
        let (i, j) = self.axes();
        (p[i], p[j])
    }
}

/// Vertices of a circle or ellipse outline.
const ROUND: usize = 96;
/// Above this many triangles a mesh is drawn as the convex hull of its vertices.
const MAX_MESH_TRIANGLES: usize = 20_000;

/// An orthographic view along any direction (the swarm paths' 3D view): world points
/// onto the plane of two orthonormal screen axes, `u` to the right and `v` up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oblique {
    pub u: Vec3,
    pub v: Vec3,
}

impl Oblique {
    /// Looking at the origin from azimuth `az` (about +z, from +x) and elevation `el`
    /// above the x–y plane [deg]: `u = (−sin az, cos az, 0)`, `v = (−sin el cos az,
    /// −sin el sin az, cos el)`, so world z points up on the screen (el < 90°).
    pub fn from_angles(az_deg: f64, el_deg: f64) -> Oblique {
        let (az, el) = (az_deg.to_radians(), el_deg.to_radians());
        Oblique {
            u: Vec3::new(-az.sin(), az.cos(), 0.0),
            v: Vec3::new(-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos()),
        }
    }

    /// A world point on the screen.
    pub fn project(&self, p: [f64; 3]) -> (f64, f64) {
        let p = Vec3::from(p);
        (self.u.dot(&p), self.v.dot(&p))
    }
}

/// The obstacle's outline in an [`Oblique`] view, as [`outlines`] does for the axis
/// views: sphere → circle; ellipsoid → the ellipse of shape `P M Pᵀ` (`P` the rows
/// `u`, `v`); box → hull of its projected corners; upright cylinder → hull of its two
/// rims; mesh → its projected triangles.
pub fn oblique_outlines(obstacle: &ObstacleConfig, view: &Oblique) -> Vec<Vec<(f64, f64)>> {
    match obstacle {
        ObstacleConfig::Sphere { center, radius } => {
            vec![ellipse(
                view.project(*center),
                [[radius * radius, 0.0], [0.0, radius * radius]],
            )]
        }
        ObstacleConfig::Ellipsoid {
            center,
            semi_axes,
            rotation_deg,
        } => {
            let m = ellipsoid_shape(*semi_axes, *rotation_deg);
            let (u, v) = (view.u, view.v);
            let s = [
                [u.dot(&(m * u)), u.dot(&(m * v))],
                [v.dot(&(m * u)), v.dot(&(m * v))],
            ];
            vec![ellipse(view.project(*center), s)]
        }
        ObstacleConfig::Box {
            center,
            half_extents,
            yaw_deg,
        } => {
            let pts: Vec<_> = box_corners(*center, *half_extents, *yaw_deg)
                .iter()
                .map(|w| view.project([w.x, w.y, w.z]))
                .collect();
            vec![convex_hull(pts)]
        }
        ObstacleConfig::Cylinder {
            center,
            radius,
            half_height,
        } => {
            let mut pts = Vec::with_capacity(2 * ROUND);
            for dz in [-half_height, *half_height] {
                for k in 0..ROUND {
                    let t = std::f64::consts::TAU * k as f64 / ROUND as f64;
                    pts.push(view.project([
                        center[0] + radius * t.cos(),
                        center[1] + radius * t.sin(),
                        center[2] + dz,
                    ]));
                }
            }
            vec![convex_hull(pts)]
        }
        ObstacleConfig::Mesh {
            vertices,
            triangles,
        } => {
            let p = |k: u32| vertices.get(k as usize).map(|v| view.project(*v));
            if triangles.len() > MAX_MESH_TRIANGLES {
                return vec![convex_hull(
                    vertices.iter().map(|v| view.project(*v)).collect(),
                )];
            }
            triangles
                .iter()
                .filter_map(|t| Some(vec![p(t[0])?, p(t[1])?, p(t[2])?]))
                .filter(|t| area2(t[0], t[1], t[2]).abs() > 1e-12)
                .collect()
        }
    }
}

/// The obstacle's cross-section in `view`: closed polygons (last vertex ≠ first), each
/// to be filled; their union is the shadow.
pub fn outlines(obstacle: &ObstacleConfig, view: View) -> Vec<Vec<(f64, f64)>> {
    let (i, j) = view.axes();
    match obstacle {
        ObstacleConfig::Sphere { center, radius } => {
            vec![ellipse(
                (center[i], center[j]),
                [[radius * radius, 0.0], [0.0, radius * radius]],
            )]
        }
        ObstacleConfig::Cylinder {
            center,
            radius,
            half_height,
        } => match view {
            View::Xy => vec![ellipse(
                (center[0], center[1]),
                [[radius * radius, 0.0], [0.0, radius * radius]],
            )],
            View::Xz | View::Yz => {
                let (u, z) = (center[i], center[2]);
                vec![vec![
                    (u - radius, z - half_height),
                    (u + radius, z - half_height),
                    (u + radius, z + half_height),
                    (u - radius, z + half_height),
                ]]
            }
        },
        ObstacleConfig::Box {
            center,
            half_extents,
            yaw_deg,
        } => {
            let pts: Vec<_> = box_corners(*center, *half_extents, *yaw_deg)
                .iter()
                .map(|w| (w[i], w[j]))
                .collect();
            vec![convex_hull(pts)]
        }
        ObstacleConfig::Ellipsoid {
            center,
            semi_axes,
            rotation_deg,
        } => {
            let m = ellipsoid_shape(*semi_axes, *rotation_deg);
            vec![ellipse((center[i], center[j]), shadow_shape(&m, view))]
        }
        ObstacleConfig::Mesh {
            vertices,
            triangles,
        } => {
            let p = |k: u32| vertices.get(k as usize).map(|v| (v[i], v[j]));
            if triangles.len() > MAX_MESH_TRIANGLES {
                return vec![convex_hull(vertices.iter().map(|v| (v[i], v[j])).collect())];
            }
            triangles
                .iter()
                .filter_map(|t| Some(vec![p(t[0])?, p(t[1])?, p(t[2])?]))
                .filter(|t| area2(t[0], t[1], t[2]).abs() > 1e-12)
                .collect()
        }
    }
}

/// Shape matrix `M = R diag(a², b², c²) Rᵀ` of an ellipsoid (`x − c = M^½ u`, `‖u‖ ≤ 1`).
pub fn ellipsoid_shape(semi_axes: [f64; 3], rotation_deg: [f64; 3]) -> Mat3 {
    let r = rotation_from_rpy_deg(rotation_deg).into_inner();
    let d = Mat3::from_diagonal(&Vec3::new(
        semi_axes[0] * semi_axes[0],
        semi_axes[1] * semi_axes[1],
        semi_axes[2] * semi_axes[2],
    ));
    r * d * r.transpose()
}

/// Shape matrix of the ellipsoid's orthographic shadow in `view` (the 2×2 block of `M`).
pub fn shadow_shape(m: &Mat3, view: View) -> [[f64; 2]; 2] {
    let (i, j) = view.axes();
    [[m[(i, i)], m[(i, j)]], [m[(j, i)], m[(j, j)]]]
}

/// Outline of the ellipse `{c + L w : ‖w‖ = 1}` with `L Lᵀ = s` (Cholesky; a degenerate
/// `s` gives a segment).
pub fn ellipse(c: (f64, f64), s: [[f64; 2]; 2]) -> Vec<(f64, f64)> {
    let l11 = s[0][0].max(0.0).sqrt();
    let l21 = if l11 > 0.0 { s[1][0] / l11 } else { 0.0 };
    let l22 = (s[1][1] - l21 * l21).max(0.0).sqrt();
    (0..ROUND)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / ROUND as f64;
            let (w1, w2) = (t.cos(), t.sin());
            (c.0 + l11 * w1, c.1 + l21 * w1 + l22 * w2)
        })
        .collect()
}

/// Twice the signed area of a triangle.
fn area2(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// Convex hull (Andrew's monotone chain), counter-clockwise; non-finite points dropped.
pub fn convex_hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.retain(|p| p.0.is_finite() && p.1.is_finite());
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && area2(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The eight corners of a box obstacle (centre, half extents, yaw) [m], world frame.
fn box_corners(center: [f64; 3], half_extents: [f64; 3], yaw_deg: f64) -> Vec<Vec3> {
    let r = rotation_from_rpy_deg([0.0, 0.0, yaw_deg]);
    let c = Vec3::from(center);
    let mut corners = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let local = Vec3::new(
                    sx * half_extents[0],
                    sy * half_extents[1],
                    sz * half_extents[2],
                );
                corners.push(c + r * local);
            }
        }
    }
    corners
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `yᵀ s⁻¹ y` (1 on the ellipse of shape `s`, < 1 inside).
    fn ellipse_form(s: [[f64; 2]; 2], y: (f64, f64)) -> f64 {
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        (s[1][1] * y.0 * y.0 - (s[0][1] + s[1][0]) * y.0 * y.1 + s[0][0] * y.1 * y.1) / det
    }

    /// Deterministic unit vectors spread over the sphere (Fibonacci lattice).
    fn directions(n: usize) -> Vec<Vec3> {
        let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|k| {
                let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let t = golden * k as f64;
                Vec3::new(r * t.cos(), r * t.sin(), z)
            })
            .collect()
    }

    /// Rotated ellipsoids of the ch4 scenarios' kind: every surface point projects
    /// inside or on the outline, the rim (normal ⊥ view direction) projects on it, and
    /// the outline's own vertices lie on the shadow's boundary.
    #[test]
    fn an_ellipsoid_projects_to_its_true_silhouette() {
        let cases = [
            ([4.0, 0.5, 0.5], [0.0, 0.0, 30.0]),
            ([3.0, 1.0, 0.6], [20.0, -35.0, 70.0]),
            ([1.0, 2.0, 3.0], [90.0, 45.0, 10.0]),
        ];
        for (axes, rpy) in cases {
            let m = ellipsoid_shape(axes, rpy);
            let msqrt = {
                let r = rotation_from_rpy_deg(rpy).into_inner();
                r * Mat3::from_diagonal(&Vec3::from(axes))
            };
            let a = m.try_inverse().expect("positive definite");
            for view in View::ALL {
                let (i, j) = view.axes();
                let k = 3 - i - j;
                let s = shadow_shape(&m, view);
                let mut max_form: f64 = 0.0;
                for u in directions(4000) {
                    let x = msqrt * u;
                    let f = ellipse_form(s, (x[i], x[j]));
                    assert!(
                        f <= 1.0 + 1e-9,
                        "{axes:?} {rpy:?} {view:?}: surface point outside, form {f}"
                    );
                    max_form = max_form.max(f);
                }
                assert!(max_form > 0.999, "{view:?}: outline too loose ({max_form})");

                // Rim: surface points x = M^½ u whose normal A x has no component
                // along the view direction e_k: (A x)_k = (M^½ᵀ A e_k)·u = 0, the great
                // circle of u orthogonal to w = M^½ᵀ A e_k.
                let ek = Vec3::from_fn(|r, _| if r == k { 1.0 } else { 0.0 });
                let w = (msqrt.transpose() * a * ek).normalize();
                let e1 = w.cross(&Vec3::new(0.3, 0.5, 0.7)).normalize();
                let e2 = w.cross(&e1);
                for n in 0..64 {
                    let t = std::f64::consts::TAU * n as f64 / 64.0;
                    let x = msqrt * (e1 * t.cos() + e2 * t.sin());
                    assert!((a * x)[k].abs() < 1e-9, "not a rim point");
                    let f = ellipse_form(s, (x[i], x[j]));
                    assert!(
                        (f - 1.0).abs() < 1e-9,
                        "{view:?}: rim point off the outline ({f})"
                    );
                }

                for (u, v) in outlines(
                    &ObstacleConfig::Ellipsoid {
                        center: [1.0, -2.0, 3.0],
                        semi_axes: axes,
                        rotation_deg: rpy,
                    },
                    view,
                )[0]
                .iter()
                {
                    let c = view.project([1.0, -2.0, 3.0]);
                    let f = ellipse_form(s, (u - c.0, v - c.1));
                    assert!(
                        (f - 1.0).abs() < 1e-9,
                        "outline vertex off the ellipse ({f})"
                    );
                }
            }
        }
    }

    /// The axis-aligned semi-axes are not the shadow of a rotated ellipsoid: a 4 × 0.5
    /// ellipsoid yawed 90° is long along y in the top view.
    #[test]
    fn a_yawed_ellipsoid_is_long_along_its_rotated_axis() {
        let o = ObstacleConfig::Ellipsoid {
            center: [0.0; 3],
            semi_axes: [4.0, 0.5, 0.5],
            rotation_deg: [0.0, 0.0, 90.0],
        };
        let top = &outlines(&o, View::Xy)[0];
        let extent =
            |f: fn(&(f64, f64)) -> f64| top.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        assert!((extent(|p| p.1) - 4.0).abs() < 1e-6);
        assert!((extent(|p| p.0) - 0.5).abs() < 1e-2);
        let side = &outlines(&o, View::Xz)[0];
        let x_max = side.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (x_max - 0.5).abs() < 1e-2,
            "x–z view of a y-long ellipsoid: {x_max}"
        );
    }

    #[test]
    fn a_yawed_box_is_a_rotated_rectangle_from_above_and_a_rectangle_from_the_side() {
        let o = ObstacleConfig::Box {
            center: [1.0, 2.0, 3.0],
            half_extents: [2.0, 1.0, 0.5],
            yaw_deg: 90.0,
        };
        let mut top = outlines(&o, View::Xy).remove(0);
        assert_eq!(top.len(), 4);
        top.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let want = [(0.0, 0.0), (0.0, 4.0), (2.0, 0.0), (2.0, 4.0)];
        for (p, w) in top.iter().zip(want) {
            assert!(
                (p.0 - w.0).abs() < 1e-9 && (p.1 - w.1).abs() < 1e-9,
                "{top:?}"
            );
        }
        let side = outlines(&o, View::Yz).remove(0);
        let (lo, hi) = side
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p.0), h.max(p.0))
            });
        assert!(
            (lo - 0.0).abs() < 1e-9 && (hi - 4.0).abs() < 1e-9,
            "{side:?}"
        );
        assert_eq!(side.len(), 4);
    }

    #[test]
    fn a_cylinder_is_a_circle_from_above_and_a_rectangle_from_the_side() {
        let o = ObstacleConfig::Cylinder {
            center: [0.0, 4.0, 2.0],
            radius: 0.5,
            half_height: 2.0,
        };
        for (u, v) in &outlines(&o, View::Xy)[0] {
            assert!(((u * u + (v - 4.0).powi(2)).sqrt() - 0.5).abs() < 1e-9);
        }
        let side = &outlines(&o, View::Yz)[0];
        assert_eq!(side, &vec![(3.5, 0.0), (4.5, 0.0), (4.5, 4.0), (3.5, 4.0)]);
    }

    #[test]
    fn a_mesh_keeps_its_non_degenerate_projected_triangles() {
        // The unit tetrahedron, plus a triangle with a bad vertex index.
        let o = ObstacleConfig::Mesh {
            vertices: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [9.0; 3],
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 1, 99]],
        };
        // Two faces lie in planes perpendicular to each view and project onto
        // segments; the bad index is skipped.
        for view in View::ALL {
            let tris = outlines(&o, view);
            assert_eq!(tris.len(), 2, "{view:?}: {tris:?}");
        }
    }

    #[test]
    fn the_hull_drops_inner_and_non_finite_points() {
        let h = convex_hull(vec![
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
            (f64::NAN, 3.0),
        ]);
        assert_eq!(h, vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    }
    /// Vertices as a sorted list (for comparing outlines that start elsewhere).
    fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        v
    }

    /// Along an axis the oblique view is that axis view: azimuth −90° looks along +y
    /// (u = x), elevation 90° from above (v = y), elevation 0 from the side (v = z).
    #[test]
    fn an_oblique_view_along_an_axis_is_that_axis_view() {
        let obstacles = [
            ObstacleConfig::Sphere {
                center: [1.0, 2.0, 3.0],
                radius: 1.5,
            },
            ObstacleConfig::Ellipsoid {
                center: [1.0, -2.0, 3.0],
                semi_axes: [3.0, 1.0, 0.6],
                rotation_deg: [20.0, -35.0, 70.0],
            },
            ObstacleConfig::Box {
                center: [1.0, 2.0, 3.0],
                half_extents: [2.0, 1.0, 0.5],
                yaw_deg: 30.0,
            },
        ];
        let x = Vec3::new(1.0, 0.0, 0.0);
        for (view, (az, el), v) in [
            (View::Xy, (-90.0, 90.0), Vec3::new(0.0, 1.0, 0.0)),
            (View::Xz, (-90.0, 0.0), Vec3::new(0.0, 0.0, 1.0)),
        ] {
            let angles = Oblique::from_angles(az, el);
            assert!((angles.u - x).norm() < 1e-12 && (angles.v - v).norm() < 1e-12);
            // The exact axes (cos 90° is not 0 in floating point).
            let o = Oblique { u: x, v };
            for obstacle in &obstacles {
                let a = outlines(obstacle, view).remove(0);
                let b = oblique_outlines(obstacle, &o).remove(0);
                assert_eq!(a.len(), b.len(), "{view:?} {obstacle:?}");
                let (a, b) = match obstacle {
                    // Both hulls, each from its own lowest vertex.
                    ObstacleConfig::Box { .. } => (sorted(a), sorted(b)),
                    _ => (a, b),
                };
                for (p, q) in a.iter().zip(&b) {
                    assert!(
                        (p.0 - q.0).abs() < 1e-9 && (p.1 - q.1).abs() < 1e-9,
                        "{view:?} {obstacle:?}: {p:?} vs {q:?}"
                    );
                }
            }
        }
        // An upright cylinder from the side: the rectangle's extent.
        let cyl = ObstacleConfig::Cylinder {
            center: [0.0, 4.0, 2.0],
            radius: 0.5,
            half_height: 2.0,
        };
        let o = Oblique {
            u: Vec3::new(0.0, 1.0, 0.0),
            v: Vec3::new(0.0, 0.0, 1.0),
        };
        let side = oblique_outlines(&cyl, &o).remove(0);
        let ext = |f: fn(&(f64, f64)) -> f64| {
            side.iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                })
        };
        let (u, v) = (ext(|p| p.0), ext(|p| p.1));
        assert!(
            (u.0 - 3.5).abs() < 1e-9 && (u.1 - 4.5).abs() < 1e-9,
            "{u:?}"
        );
        assert!(v.0.abs() < 1e-9 && (v.1 - 4.0).abs() < 1e-9, "{v:?}");
    }

    /// From any direction: a sphere is a circle of its radius, and a rotated
    /// ellipsoid's outline holds every projected surface point, touching the extreme
    /// ones.
    #[test]
    fn oblique_outlines_are_true_silhouettes() {
        let o = Oblique::from_angles(-60.0, 25.0);
        assert!(o.u.dot(&o.v).abs() < 1e-12 && (o.u.norm() - 1.0).abs() < 1e-12);
        assert!((o.v.norm() - 1.0).abs() < 1e-12 && o.v.z > 0.0, "z is up");
        let sphere = ObstacleConfig::Sphere {
            center: [30.0, 30.0, 45.0],
            radius: 5.0,
        };
        let c = o.project([30.0, 30.0, 45.0]);
        for (x, y) in &oblique_outlines(&sphere, &o)[0] {
            assert!((((x - c.0).powi(2) + (y - c.1).powi(2)).sqrt() - 5.0).abs() < 1e-9);
        }
        let (axes, rpy) = ([3.0, 1.0, 0.6], [20.0, -35.0, 70.0]);
        let ell = ObstacleConfig::Ellipsoid {
            center: [0.0; 3],
            semi_axes: axes,
            rotation_deg: rpy,
        };
        let m = ellipsoid_shape(axes, rpy);
        let s = [
            [o.u.dot(&(m * o.u)), o.u.dot(&(m * o.v))],
            [o.v.dot(&(m * o.u)), o.v.dot(&(m * o.v))],
        ];
        let msqrt =
            rotation_from_rpy_deg(rpy).into_inner() * Mat3::from_diagonal(&Vec3::from(axes));
        let mut max_form: f64 = 0.0;
        for u in directions(4000) {
            let x = msqrt * u;
            let f = ellipse_form(s, o.project([x.x, x.y, x.z]));
            assert!(f <= 1.0 + 1e-9, "surface point outside ({f})");
            max_form = max_form.max(f);
        }
        assert!(max_form > 0.999, "outline too loose ({max_form})");
        for p in &oblique_outlines(&ell, &o)[0] {
            assert!((ellipse_form(s, *p) - 1.0).abs() < 1e-9);
        }
    }
}
