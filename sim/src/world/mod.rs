//! World geometry, collisions and ray-cast sensors (pure).
//!
//! - [`ObstacleShape`]: raw obstacle descriptions and their validation.
//! - [`World`]: obstacles under one top-level parry BVH (point queries) and a 4-wide
//!   f32-box BVH (rays); signed distance
//!   ([`World::nearest`]), [`World::contains`], [`World::clearance`],
//!   [`World::collides_sphere`] and [`World::cast_ray`].
//! - [`DepthCamera`]: a pinhole depth camera producing sensor-frame point clouds,
//!   rendered object-order (`depth_render`) with the exact per-ray hits.
//!
//! Frames: world ENU, z up; sensor x forward, y left, z up. Lengths in [m].

mod depth_camera;
mod depth_render;
mod mesh;
mod mesh_bvh;
mod obstacle;
mod primitive;
mod ray;
// `world::world` reads fine here: the module holds the `World` type.
#[allow(clippy::module_inception)]
mod world;

#[cfg(test)]
mod tests;

pub use depth_camera::{DepthCamera, DepthCameraError, DepthCameraParams, MAX_RESOLUTION};
pub use obstacle::{ObstacleError, ObstacleShape};
pub use world::{Nearest, World, WorldError};
