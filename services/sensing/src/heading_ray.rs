//! Does the heading ray meet a sampled obstacle? The case split of the sign `Γ` of the
//! avoidance laws (thesis ch. 4, text after eq. `equ:ch4:navigationLaw3D`: "`Γ = 1` if
//! `a(τ)` intersects with `O_i`"; ch. 5 eq. `equ:ch5:navigationLaw3D` uses the same Γ),
//! for the `nearest_obstacle` pipeline, whose obstacle is a set of surface points rather
//! than a fitted ellipsoid.
//!
//! The ray `p + t h`, `t > 0`, meets the obstacle when it passes within `radius` of one of
//! its points: a ray that crosses the obstacle's silhouette crosses its seen surface,
//! which is sampled at least every `radius` (the memory keeps one point per voxel of edge
//! `voxel_size`, the cloud is denser). Within `radius` of the silhouette's edge the
//! answer is a tie that either way gives the same `Γ` when `i_T` points to that nearer
//! edge (the planning crate's `avoidance_sign` explains why).
//!
//! `h` is the direction of motion, the velocity, which the ch. 5 reference heading `s_r`
//! is tracked by; the planner reads the answer at its switch time `t_s1`.

use aviary_interfaces::math::Vec3;

/// Below this speed [m/s] the velocity gives no direction of motion (hover drift).
pub const MIN_MOTION_SPEED: f64 = 0.01;

/// The unit direction of motion: `velocity` when finite and faster than
/// [`MIN_MOTION_SPEED`], else `fallback` (e.g. the sensor's optical axis), else world x.
pub fn motion_heading(velocity: &Vec3, fallback: &Vec3) -> Vec3 {
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
    (finite(velocity) && velocity.norm() > MIN_MOTION_SPEED)
        .then(|| velocity.normalize())
        .or_else(|| fallback.try_normalize(1e-9).filter(finite))
        .unwrap_or_else(Vec3::x)
}

/// Whether the ray from `origin` [m] along the unit `heading` (`t > 0`) passes within
/// `radius` [m] of one of `points` [m] (all world ENU): module doc.
pub fn heading_intersects<'a>(
    points: impl IntoIterator<Item = &'a Vec3>,
    origin: &Vec3,
    heading: &Vec3,
    radius: f64,
) -> bool {
    let r2 = radius * radius;
    points.into_iter().any(|q| {
        let rel = q - origin;
        let t = rel.dot(heading);
        t > 0.0 && rel.norm_squared() - t * t <= r2
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a sphere of `radius` about `centre`, every ≈ `step` [m].
    fn sphere(centre: Vec3, radius: f64, step: f64) -> Vec<Vec3> {
        let n = (std::f64::consts::PI * radius / step).ceil() as usize;
        let mut out = Vec::new();
        for i in 0..=n {
            let theta = std::f64::consts::PI * i as f64 / n as f64;
            let ring = ((2.0 * n as f64 * theta.sin()).ceil() as usize).max(1);
            for j in 0..ring {
                let phi = std::f64::consts::TAU * j as f64 / ring as f64;
                out.push(
                    centre
                        + Vec3::new(
                            theta.sin() * phi.cos(),
                            theta.sin() * phi.sin(),
                            theta.cos(),
                        ) * radius,
                );
            }
        }
        out
    }

    /// The exact ray-sphere test.
    fn ray_hits_sphere(centre: &Vec3, r: f64, origin: &Vec3, h: &Vec3) -> bool {
        let rel = centre - origin;
        let t = rel.dot(h);
        t > 0.0 && rel.norm_squared() - t * t <= r * r
    }

    #[test]
    fn agrees_with_the_exact_test_away_from_the_silhouette_edge() {
        let (centre, r, step) = (Vec3::new(3.0, 0.0, 1.0), 0.5, 0.05);
        let points = sphere(centre, r, step);
        let origin = Vec3::new(0.0, 0.0, 1.0);
        for i in -40..=40 {
            // Headings sweeping across the sphere, in the horizontal and a tilted plane.
            let a = f64::from(i) * 0.006;
            for h in [
                Vec3::new(a.cos(), a.sin(), 0.0),
                Vec3::new(a.cos(), 0.3 * a.sin(), a.sin()).normalize(),
            ] {
                let exact = ray_hits_sphere(&centre, r, &origin, &h);
                // Miss distance of the ray from the surface: skip the edge band.
                let rel = centre - origin;
                let t = rel.dot(&h);
                let gap = (rel.norm_squared() - t * t).sqrt() - r;
                if gap.abs() > step {
                    assert_eq!(
                        heading_intersects(&points, &origin, &h, step),
                        exact,
                        "heading {h:?}, gap {gap}"
                    );
                }
            }
        }
    }

    #[test]
    fn behind_the_vehicle_is_no_hit() {
        let points = sphere(Vec3::new(-3.0, 0.0, 0.0), 0.5, 0.05);
        assert!(!heading_intersects(
            &points,
            &Vec3::zeros(),
            &Vec3::x(),
            0.05
        ));
        assert!(heading_intersects(
            &points,
            &Vec3::zeros(),
            &-Vec3::x(),
            0.05
        ));
        assert!(!heading_intersects(&[], &Vec3::zeros(), &Vec3::x(), 0.05));
    }

    #[test]
    fn motion_heading_falls_back() {
        let axis = Vec3::new(0.0, 2.0, 0.0);
        assert_eq!(
            motion_heading(&Vec3::new(0.0, 0.0, -3.0), &axis),
            -Vec3::z()
        );
        assert_eq!(
            motion_heading(&Vec3::new(0.001, 0.0, 0.0), &axis),
            Vec3::y()
        );
        assert_eq!(motion_heading(&Vec3::repeat(f64::NAN), &axis), Vec3::y());
        assert_eq!(
            motion_heading(&Vec3::zeros(), &Vec3::repeat(f64::NAN)),
            Vec3::x()
        );
    }
}
