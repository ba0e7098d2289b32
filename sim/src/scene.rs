//! Building the simulator's world and vehicles from a scenario.

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::scenario::{CameraConfig, ObstacleConfig, Scenario, WorldConfig};
use aviary_interfaces::schedule::Schedule;

use crate::contact_pairs::ContactPairs;
use crate::sensors::SensorFactory;
use crate::vehicle::{SimVehicle, VehicleError};
use crate::world::{DepthCameraParams, ObstacleShape, World, WorldError};

/// Why [`Sim::new`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimBuildError {
    /// The world's obstacles.
    #[error("building the world: {0}")]
    World(#[from] WorldError),
    /// A vehicle's model or sensors.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
}

/// What is simulated: the schedule, the world and the vehicles. The sim process and
/// the in-process runner build it the same way.
pub struct Sim {
    /// Frame rates and stamps.
    pub schedule: Schedule,
    /// The obstacles.
    pub world: World,
    /// The vehicles, in scenario order.
    pub vehicles: Vec<SimVehicle>,
    /// The vehicle pairs that may touch, kept across steps.
    pub contacts: ContactPairs,
}

impl Sim {
    /// The world and the vehicles of `sc`, at their starts.
    pub fn new(sc: &Scenario) -> Result<Sim, SimBuildError> {
        let schedule = Schedule::new(sc);
        let world = world_from_config(&sc.world)?;
        let mut factory = SensorFactory::default();
        let vehicles = (0..sc.vehicles.len())
            .map(|i| SimVehicle::new(i as u32, sc, &world, &mut factory))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Sim {
            schedule,
            world,
            vehicles,
            contacts: ContactPairs::new(),
        })
    }
}

/// The world of a scenario.
pub fn world_from_config(cfg: &WorldConfig) -> Result<World, WorldError> {
    let shapes = cfg
        .obstacles
        .iter()
        .map(|o| match o {
            ObstacleConfig::Sphere { center, radius } => ObstacleShape::Sphere {
                center: Vec3::from(*center),
                radius: *radius,
            },
            ObstacleConfig::Box {
                center,
                half_extents,
                yaw_deg,
            } => ObstacleShape::Box {
                center: Vec3::from(*center),
                half_extents: Vec3::from(*half_extents),
                yaw: yaw_deg.to_radians(),
            },
            ObstacleConfig::Cylinder {
                center,
                radius,
                half_height,
            } => ObstacleShape::Cylinder {
                center: Vec3::from(*center),
                radius: *radius,
                half_height: *half_height,
            },
            ObstacleConfig::Ellipsoid {
                center,
                semi_axes,
                rotation_deg,
            } => ObstacleShape::Ellipsoid {
                center: Vec3::from(*center),
                semi_axes: Vec3::from(*semi_axes),
                rotation: aviary_interfaces::geometry::rotation_from_rpy_deg(*rotation_deg),
            },
            ObstacleConfig::Mesh {
                vertices,
                triangles,
            } => ObstacleShape::Mesh {
                vertices: vertices.iter().map(|v| Vec3::from(*v)).collect(),
                triangles: triangles.clone(),
            },
        })
        .collect();
    World::new(shapes)
}

pub use aviary_interfaces::vehicles::preset_params;

/// Depth camera parameters of a vehicle's camera config.
pub fn camera_params(c: &CameraConfig) -> DepthCameraParams {
    DepthCameraParams {
        width: c.width,
        height: c.height,
        h_fov: c.h_fov_deg.to_radians(),
        v_fov: c.v_fov_deg.to_radians(),
        range_max: c.range_max,
        range_min: c.range_min,
        noise_std: c.noise_std,
    }
}

/// Attitude of yaw `deg` about world z.
pub fn yaw_attitude(deg: f64) -> Quat {
    Quat::from_axis_angle(&Vec3::z_axis(), deg.to_radians())
}
