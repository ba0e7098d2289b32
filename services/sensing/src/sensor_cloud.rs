//! Sensor-frame point cloud → world frame.
//!
//! Points arrive in the sensor frame (x forward along the optical axis, y left, z up) as
//! `f32`; the sensor pose maps sensor → world: `p_world = R p_sensor + t`.

use aviary_interfaces::math::{Point3, Pose, Vec3};

/// World-frame points [m] of `points` (sensor frame [m]) under `sensor_pose`
/// (sensor → world), keeping only finite points with range (distance to the sensor) in
/// `[min_range, max_range]` [m] — depth cameras emit NaN/∞ for invalid pixels and noise
/// (or the vehicle's own propellers) at very short range.
pub fn to_world(
    points: &[[f32; 3]],
    sensor_pose: &Pose,
    min_range: f64,
    max_range: f64,
) -> Vec<Vec3> {
    points
        .iter()
        .filter_map(|p| {
            let p = Vec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            let range = p.norm();
            (range.is_finite() && range >= min_range && range <= max_range)
                .then(|| (sensor_pose * Point3::from(p)).coords)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::math::{Quat, Vec3};

    #[test]
    fn applies_rotation_then_translation_and_filters() {
        // Yawed +90°: sensor forward = world +y.
        let pose = Pose::from_parts(
            Vec3::new(1.0, 2.0, 3.0).into(),
            Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let cloud = [
            [2.0, 0.0, 0.0],
            [f32::NAN, 0.0, 0.0],
            [0.01, 0.0, 0.0],
            [50.0, 0.0, 0.0],
        ];
        let world = to_world(&cloud, &pose, 0.1, 10.0);
        assert_eq!(world.len(), 1);
        assert!((world[0] - Vec3::new(1.0, 4.0, 3.0)).norm() < 1e-12);
    }
}
