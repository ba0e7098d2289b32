//! Orientations as scenario files state them.

use crate::math::Rot3;

/// The rotation of roll, pitch, yaw angles [deg]: R = Rz(yaw)·Ry(pitch)·Rx(roll) (roll
/// about x first, then pitch about y, then yaw about z, all about the fixed world axes),
/// body → world.
pub fn rotation_from_rpy_deg(rpy_deg: [f64; 3]) -> Rot3 {
    let [roll, pitch, yaw] = rpy_deg.map(f64::to_radians);
    Rot3::from_euler_angles(roll, pitch, yaw)
}
