//! Depth-camera point cloud: a slice payload `[Point]` with a `CloudHeader` user header.

use super::Header;
use crate::math::{Pose, Vec3};
use crate::zero_copy::*;

crate::message! {
    /// One point in the sensor frame (x forward along the optical axis, y left, z up).
    #[type_name = "aviary::Point"]
    pub struct Point {
        ["m"] pub x: f32,
        ["m"] pub y: f32,
        ["m"] pub z: f32,
    }
}

crate::message! {
    /// Header of a point cloud (iceoryx2 user header of the `[Point]` slice), with the
    /// sensor pose at capture time. Publisher: sim. Consumers: sensing, recorder, tools.
    #[type_name = "aviary::CloudHeader"]
    pub struct CloudHeader {
        [""] pub header: Header,
        /// Sensor position, world ENU.
        ["m"] pub sensor_position: [f64; 3],
        /// Sensor attitude sensor → world, (w, x, y, z).
        [""] pub sensor_attitude: [f64; 4],
        /// Image width (rays per row).
        ["px"] pub width: u32,
        /// Image height (rows).
        ["px"] pub height: u32,
        /// Maximum range; rays without a hit within it produce no point.
        ["m"] pub range_max: f64,
    }
}
crate::impl_stamped!(CloudHeader);

impl CloudHeader {
    /// Sensor pose, sensor → world.
    pub fn sensor_pose(&self) -> Pose {
        let [w, x, y, z] = self.sensor_attitude;
        let q = crate::math::Quat::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        Pose::from_parts(Vec3::from(self.sensor_position).into(), q)
    }
}
