//! The body frame of a kinematic vehicle from its heading: body x along the heading
//! `a`, body y horizontal (to the left of `a`), body z = x × y (up when level). The
//! sensors, mounted along body x, look where the vehicle goes.

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::nalgebra::{Matrix3, Rotation3, UnitQuaternion};

/// Body → world attitude whose x axis is the unit `heading`, y horizontal. A vertical
/// heading (no horizontal left) takes world +y, made ⟂ `heading`, as body y.
pub fn heading_attitude(heading: &Vec3) -> Quat {
    let x = heading.try_normalize(1e-12).unwrap_or_else(Vec3::x);
    let y = Vec3::z()
        .cross(&x)
        .try_normalize(1e-9)
        .unwrap_or_else(|| (Vec3::y() - x * x.y).normalize());
    let z = x.cross(&y);
    let m = Matrix3::from_columns(&[x, y, z]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_x_is_the_heading_and_body_y_is_level() {
        for a in [
            Vec3::x(),
            Vec3::new(0.0, -1.0, -0.2).normalize(),
            Vec3::new(-0.3, 0.4, 0.8).normalize(),
            Vec3::z(),
            -Vec3::z(),
        ] {
            let q = heading_attitude(&a);
            assert!((q * Vec3::x() - a).norm() < 1e-12, "{a}");
            let y = q * Vec3::y();
            if a.z.abs() < 0.99 {
                assert!(y.z.abs() < 1e-12, "{a}: {y}");
                assert!((q * Vec3::z()).z > 0.0, "{a}");
            }
        }
    }
}
