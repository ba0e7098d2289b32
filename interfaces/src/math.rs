//! The one set of math aliases used across Aviary (f64, nalgebra 0.34 — the version
//! parry3d-f64 0.25 is built on). World frame ENU, z up; body frame x forward, z up.

pub use nalgebra;

/// 3-vector (position [m], velocity [m/s], …).
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3×3 matrix (inertia [kg·m²], gains, rotation matrices).
pub type Mat3 = nalgebra::Matrix3<f64>;
/// Unit quaternion, body → world.
pub type Quat = nalgebra::UnitQuaternion<f64>;
/// Rotation matrix, body → world.
pub type Rot3 = nalgebra::Rotation3<f64>;
/// Rigid pose (rotation + translation), body → world.
pub type Pose = nalgebra::Isometry3<f64>;
/// Point in the world frame.
pub type Point3 = nalgebra::Point3<f64>;

/// Standard gravity [m/s²] (the thesis uses g = 9.81).
pub const GRAVITY: f64 = 9.81;

/// World up axis e3 = [0, 0, 1].
pub fn e3() -> Vec3 {
    Vec3::z()
}
