//! World geometry, collisions and ray-cast sensors (pure).
//!
//! - [`ObstacleShape`]: raw obstacle descriptions (spheres, yawed boxes, z-cylinders,
//!   exact ellipsoids, triangle meshes) and their validation.
//! - [`World`]: obstacles under one top-level parry BVH (point queries) and a 4-wide
//!   f32-box BVH (rays); signed distance
//!   ([`World::nearest`]), [`World::contains`], [`World::clearance`],
//!   [`World::collides_sphere`] and [`World::cast_ray`].
//! - [`AbstractSensor`]: the thesis's abstract sensing (every obstacle surface within
//!   d_sensing, as surface samples plus each obstacle's exact nearest point), no rays.
//! - [`DepthCamera`]: a pinhole depth camera producing sensor-frame point clouds,
//!   rendered object-order (`depth_render`) with the exact per-ray hits.
//!
//! Frames: world ENU, z up; sensor x forward, y left, z up. Lengths in [m].

mod abstract_sensor;
mod depth_camera;
mod depth_render;
mod lidar;
mod mesh;
mod mesh_bvh;
mod obstacle;
mod planar_scanner;
mod primitive;
mod ray;
mod surface_samples;
// `world::world` reads fine here: the module holds the `World` type.
#[allow(clippy::module_inception)]
mod world;

#[cfg(test)]
mod tests;

pub use abstract_sensor::{AbstractSensor, AbstractSensorError, AbstractSensorParams, MAX_SAMPLES};
pub use depth_camera::{DepthCamera, DepthCameraError, DepthCameraParams, MAX_RESOLUTION};
pub use lidar::{Lidar, LidarError, LidarParams};
pub use obstacle::{ObstacleError, ObstacleShape};
pub use planar_scanner::{PlanarScanner, PlanarScannerError, PlanarScannerParams};
pub use world::{Nearest, World, WorldError};
