//! Differential flatness: desired attitude from a command acceleration and a yaw.
//!
//! Thesis ch7 §Control (after eq. `Sdot_final`), as in Faessler et al., "Differential
//! flatness of quadrotor dynamics subject to rotor drag", RA-L 2018:
//!
//! ```text
//! z_B,des = a_cmd / ‖a_cmd‖
//! x_C     = [cos ψ_r, sin ψ_r, 0]ᵀ                       (eq. `yCref`)
//! y_B,des = z_B,des × x_C / ‖z_B,des × x_C‖
//! x_B,des = y_B,des × z_B,des
//! ```

use aviary_interfaces::math::{e3, Mat3, Quat, Rot3, Vec3};

/// Below this norm a vector counts as zero when it is about to be normalised.
const DEGENERATE: f64 = 1e-6;

/// Desired body z axis for the command acceleration `a_cmd` [m/s²]: its direction,
/// limited to `max_tilt` [rad] from world up if given. World up when ‖a_cmd‖ ≈ 0
/// (free fall commanded: hold level) or not finite.
pub fn thrust_direction(a_cmd: &Vec3, max_tilt: Option<f64>) -> Vec3 {
    let norm = a_cmd.norm();
    if !norm.is_finite() || norm <= DEGENERATE {
        return e3();
    }
    let z = a_cmd / norm;
    let Some(max_tilt) = max_tilt else {
        return z;
    };
    if z.z >= max_tilt.cos() {
        return z;
    }
    let horizontal = Vec3::new(z.x, z.y, 0.0);
    let h = horizontal.norm();
    if h <= DEGENERATE {
        // Straight down: the closest allowed direction is not unique; hold level.
        return e3();
    }
    horizontal / h * max_tilt.sin() + e3() * max_tilt.cos()
}

/// Desired attitude R_des = [x_B, y_B, z_B] with body z along `z_b` (unit) and
/// y_B ⊥ x_C: x_B is the heading x_C = [cos ψ, sin ψ, 0]ᵀ projected onto the plane
/// normal to z_B. (So x_B's horizontal projection is along x_C only when z_B is in
/// the vertical plane through x_C or perpendicular to it; Mellinger's variant
/// x_B ∝ y_C × z_B would make that exact instead.)
///
/// When z_B is parallel to x_C (body z pointing horizontally along the heading), the
/// heading is taken from y_C = [−sin ψ, cos ψ, 0]ᵀ instead: x_B = y_C × z_B / ‖…‖.
pub fn desired_attitude(z_b: &Vec3, yaw: f64) -> Quat {
    let x_c = Vec3::new(yaw.cos(), yaw.sin(), 0.0);
    let y = z_b.cross(&x_c);
    let (x_b, y_b) = if y.norm() > DEGENERATE {
        let y_b = y.normalize();
        (y_b.cross(z_b), y_b)
    } else {
        let y_c = Vec3::new(-yaw.sin(), yaw.cos(), 0.0);
        let x_b = y_c.cross(z_b).normalize();
        (x_b, z_b.cross(&x_b))
    };
    let m = Mat3::from_columns(&[x_b, y_b, *z_b]);
    Quat::from_rotation_matrix(&Rot3::from_matrix_unchecked(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_proper_rotation(q: &Quat) {
        let m = q.to_rotation_matrix().into_inner();
        assert!((m.transpose() * m - Mat3::identity()).norm() < 1e-12, "{m}");
        assert!((m.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn attitude_is_a_proper_rotation_with_heading() {
        let yaws: [f64; 4] = [0.0, 0.7, -2.5, 3.1];
        let dirs = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.3, -0.2, 1.0),
            Vec3::new(-1.0, 2.0, 0.5),
            Vec3::new(0.2, 0.1, -1.0),
        ];
        for yaw in yaws {
            let x_c = Vec3::new(yaw.cos(), yaw.sin(), 0.0);
            for d in dirs {
                let z = d.normalize();
                let q = desired_attitude(&z, yaw);
                assert_proper_rotation(&q);
                let m = q.to_rotation_matrix().into_inner();
                assert!((m.column(2) - z).norm() < 1e-12);
                // The yaw property of this construction: x_C lies in the x_B–z_B
                // plane (y_B ⊥ x_C), so x_B is x_C projected onto the plane ⊥ z_B,
                // same sense.
                let x_b = m.column(0).into_owned();
                assert!(m.column(1).dot(&x_c).abs() < 1e-12);
                let proj = (x_c - z * z.dot(&x_c)).normalize();
                assert!((x_b - proj).norm() < 1e-12, "{x_b} vs {proj}");
            }
        }
    }

    #[test]
    fn degenerate_inputs_stay_finite() {
        // z_B along the heading.
        let q = desired_attitude(&Vec3::x(), 0.0);
        assert_proper_rotation(&q);
        assert!((q * Vec3::z() - Vec3::x()).norm() < 1e-12);
        // Zero command: level.
        assert_eq!(thrust_direction(&Vec3::zeros(), None), e3());
        assert_eq!(
            thrust_direction(&Vec3::new(0.0, 0.0, -3.0), Some(0.5)),
            e3()
        );
        let nan = Vec3::new(f64::NAN, 0.0, 1.0);
        assert_eq!(thrust_direction(&nan, None), e3());
        let inf = Vec3::new(f64::INFINITY, 0.0, 1.0);
        assert_eq!(thrust_direction(&inf, Some(0.5)), e3());
    }

    #[test]
    fn tilt_limit_caps_the_angle_and_keeps_direction() {
        let max = 30f64.to_radians();
        let a = Vec3::new(3.0, 4.0, 1.0);
        let z = thrust_direction(&a, Some(max));
        assert!((z.norm() - 1.0).abs() < 1e-12);
        assert!((z.z.acos() - max).abs() < 1e-12);
        assert!((z.x / z.y - 0.75).abs() < 1e-12);
        // Inside the limit: untouched.
        let a = Vec3::new(0.1, 0.0, 9.81);
        assert!((thrust_direction(&a, Some(max)) - a.normalize()).norm() < 1e-15);
    }
}
