//! Closed-form ray tests for the analytic primitives (spheres, yawed boxes,
//! z-cylinders, ellipsoids), AABB slabs and triangles.
//!
//! All tests use *solid* semantics: a ray whose origin is inside (or on) a solid hits
//! it at t = 0. Every function takes a unit direction, so t is a distance [m], and
//! returns a hit only when t < `max_t`.
//!
//! parry routes cylinders through GJK; the closed form here is ~two orders of magnitude
//! faster and is cross-checked against parry in the tests.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;

/// A ray with its componentwise inverse direction, prepared once for many slab tests.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PreparedRay {
    /// Origin [m], world.
    pub origin: Vec3,
    /// Unit direction, world.
    pub dir: Vec3,
    /// 1 / dir, componentwise (±inf for zero components).
    pub inv_dir: Vec3,
}

impl PreparedRay {
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Self {
            origin,
            dir,
            inv_dir: Vec3::new(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z),
        }
    }
}

/// Slab interval of a ray against an axis-aligned box given in the ray's own frame.
///
/// `origin` is relative to the box's frame. Returns (t_enter, t_exit); the ray misses
/// when t_exit < max(t_enter, 0). NaN from a zero direction component on a slab plane
/// is ignored by `f64::min`/`max`, i.e. that slab does not constrain the ray.
#[inline(always)]
fn slab(origin: &Vec3, inv_dir: &Vec3, mins: &Vec3, maxs: &Vec3) -> (f64, f64) {
    let mut t_enter = f64::NEG_INFINITY;
    let mut t_exit = f64::INFINITY;
    for k in 0..3 {
        let t1 = (mins[k] - origin[k]) * inv_dir[k];
        let t2 = (maxs[k] - origin[k]) * inv_dir[k];
        t_enter = t_enter.max(t1.min(t2));
        t_exit = t_exit.min(t1.max(t2));
    }
    (t_enter, t_exit)
}

/// Entry distance into an AABB (0 when the origin is inside), `f64::MAX` on a miss.
///
/// The cost function for BVH traversal (parry's `Bvh::find_best` treats `f64::MAX`
/// as "no hit").
#[inline(always)]
pub(crate) fn aabb_entry(ray: &PreparedRay, mins: &Vec3, maxs: &Vec3) -> f64 {
    let (t_enter, t_exit) = slab(&ray.origin, &ray.inv_dir, mins, maxs);
    let t = t_enter.max(0.0);
    if t_exit >= t {
        t
    } else {
        f64::MAX
    }
}

/// Ray vs solid ball.
#[inline]
pub(crate) fn sphere(ray: &PreparedRay, center: &Vec3, radius: f64, max_t: f64) -> Option<f64> {
    let oc = ray.origin - center;
    let c = oc.norm_squared() - radius * radius;
    if c <= 0.0 {
        return (max_t > 0.0).then_some(0.0);
    }
    let b = oc.dot(&ray.dir);
    if b >= 0.0 {
        return None; // outside and moving away
    }
    // Discriminant from the perpendicular offset (no b² − c cancellation on grazing rays).
    let perp = oc - ray.dir * b;
    let disc = radius * radius - perp.norm_squared();
    if disc < 0.0 {
        return None;
    }
    // Near root c / (−b + √disc): no cancellation when the origin is near the surface.
    let t = c / (disc.sqrt() - b);
    (t < max_t).then_some(t)
}

/// Ray vs solid ellipsoid: the closed-form interval of
/// [`Ellipsoid::ray_interval`] (the quadratic in the frame scaled to the unit sphere),
/// clipped to t ≥ 0. An origin inside or on the surface (h₁ ≤ 0) hits at 0.
#[inline]
pub(crate) fn ellipsoid(ray: &PreparedRay, e: &Ellipsoid, max_t: f64) -> Option<f64> {
    if e.implicit(&ray.origin) <= 0.0 {
        return (max_t > 0.0).then_some(0.0);
    }
    let (t_enter, t_exit) = e.ray_interval(&ray.origin, &ray.dir)?;
    let t = t_enter.max(0.0);
    (t_exit >= t && t < max_t).then_some(t)
}

/// Ray vs solid box with half extents `he`, rotated by yaw (cos, sin) about z at `center`.
#[inline]
pub(crate) fn yawed_box(
    ray: &PreparedRay,
    center: &Vec3,
    he: &Vec3,
    cos_yaw: f64,
    sin_yaw: f64,
    max_t: f64,
) -> Option<f64> {
    // World → box frame: rotate by −yaw about z.
    let p = ray.origin - center;
    let d = &ray.dir;
    let o = Vec3::new(
        cos_yaw * p.x + sin_yaw * p.y,
        -sin_yaw * p.x + cos_yaw * p.y,
        p.z,
    );
    let dl = Vec3::new(
        cos_yaw * d.x + sin_yaw * d.y,
        -sin_yaw * d.x + cos_yaw * d.y,
        d.z,
    );
    let inv = Vec3::new(1.0 / dl.x, 1.0 / dl.y, 1.0 / dl.z);
    let (t_enter, t_exit) = slab(&o, &inv, &(-he), he);
    let t = t_enter.max(0.0);
    (t_exit >= t && t < max_t).then_some(t)
}

/// Ray vs solid capped cylinder with its axis along world z.
#[inline]
pub(crate) fn z_cylinder(
    ray: &PreparedRay,
    center: &Vec3,
    radius: f64,
    half_height: f64,
    max_t: f64,
) -> Option<f64> {
    let p = ray.origin - center;
    let d = &ray.dir;

    // Caps: |z| ≤ h.
    let (tz0, tz1) = if d.z != 0.0 {
        let inv = 1.0 / d.z;
        let a = (-half_height - p.z) * inv;
        let b = (half_height - p.z) * inv;
        (a.min(b), a.max(b))
    } else if p.z.abs() <= half_height {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        return None;
    };

    // Side: x² + y² ≤ r², i.e. a t² + 2 b t + c ≤ 0.
    let a = d.x * d.x + d.y * d.y;
    let c = p.x * p.x + p.y * p.y - radius * radius;
    let (tr0, tr1) = if a > 1e-24 {
        let b = p.x * d.x + p.y * d.y;
        // Discriminant / a from the perpendicular offset (stable for grazing rays).
        let px = p.x - d.x * (b / a);
        let py = p.y - d.y * (b / a);
        let disc = a * (radius * radius - (px * px + py * py));
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        // Stable roots: q = −(b + sign(b)·s), roots q / a and c / q.
        let q = if b > 0.0 { -(b + s) } else { s - b };
        if q == 0.0 {
            (0.0, 0.0)
        } else {
            let r0 = q / a;
            let r1 = c / q;
            (r0.min(r1), r0.max(r1))
        }
    } else if c <= 0.0 {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        return None;
    };

    let t_enter = tz0.max(tr0);
    let t_exit = tz1.min(tr1);
    let t = t_enter.max(0.0);
    (t_exit >= t && t < max_t).then_some(t)
}

/// Ray vs triangle (Möller–Trumbore, two-sided).
///
/// Returns (t, front) where `front` is true when the ray hits the side the
/// counter-clockwise normal (b − a) × (c − a) points to. (The casts use
/// [`triangle_edges`]; this form is the tests' brute-force reference.)
#[cfg(test)]
pub(crate) fn triangle(
    ray: &PreparedRay,
    a: &Vec3,
    b: &Vec3,
    c: &Vec3,
    max_t: f64,
) -> Option<(f64, bool)> {
    triangle_edges(&ray.origin, &ray.dir, a, &(b - a), &(c - a), max_t)
}

/// Ray (`origin`, unit `dir`) vs triangle (a, a + e1, a + e2): [`triangle`] with the
/// edges e1 = b − a and e2 = c − a precomputed (the same result, bit for bit).
#[inline(always)]
pub(crate) fn triangle_edges(
    origin: &Vec3,
    dir: &Vec3,
    a: &Vec3,
    e1: &Vec3,
    e2: &Vec3,
    max_t: f64,
) -> Option<(f64, bool)> {
    let pvec = dir.cross(e2);
    let det = e1.dot(&pvec);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let tvec = origin - a;
    let u = tvec.dot(&pvec) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let qvec = tvec.cross(e1);
    let v = dir.dot(&qvec) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(&qvec) * inv_det;
    // det > 0 ⇔ dir · ((b − a) × (c − a)) < 0 ⇔ the ray meets the front face.
    (t >= 0.0 && t < max_t).then_some((t, det > 0.0))
}
