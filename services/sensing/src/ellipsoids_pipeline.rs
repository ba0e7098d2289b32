//! The `ellipsoids` pipeline: the thesis chapter-4 perception in the sensing process.
//!
//! Per cloud: sensor → world ([`to_world`], `min_range`/`max_range` of
//! [`EllipsoidsConfig`]), then [`EllipsoidPerception::perceive`] (cluster, fit the
//! ellipsoids of eq. `equ:ch4:ellipsoid`, track them, the nearest one's `d_i`, `ḋ_i`,
//! `T_i` of eq. `equ:ch4:optProblem` and `Γ` of eq. `equ:ch4:navigationLaw3D`) from
//! the vehicle position with the heading `a(τ)` of [`vehicle_heading`]. Output:
//!
//! - `Obstacles`: every tracked ellipsoid (at most [`MAX_OBSTACLES`]) **nearest first,
//!   then ascending id** (with more than 16 tracked, the nearest and the 15 lowest
//!   other ids: the longest-known obstacles); `count`; `nearest` = its id
//!   (`u32::MAX`: none); `distance` = `d_i`, `distance_rate` = `ḋ_i`,
//!   `nearest_point`, `tangent` = `T_i` (unit), `heading` = the `a(τ)` used (unit),
//!   `flags` ∋ [`OBSTACLES_HEADING_INTERSECTS`] when the heading ray meets the nearest
//!   fit (`Γ = 1`).
//! - `Perception`: `distance` = `d_i`, `distance_rate` = `ḋ_i`, `nearest_point`,
//!   `safe_direction` = `T_i`, `cloud_points`, `obstacle_seen`, `heading_intersects`
//!   (the flag above), `remembered_points` = the number of tracked obstacles; so a
//!   planner written for `Perception` sees the chapter-4 quantities.
//!
//! With no obstacle tracked: `d = +∞`, `ḋ = 0`, nearest point `[+∞; 3]`, `T_i = 0`
//! (as [`Perception::none`]), `nearest = u32::MAX`, no flag. A non-finite sensor pose
//! (or position, or stamp) is such a frame too and leaves the state untouched. No
//! field is ever NaN.

use aviary_interfaces::math::{Pose, Quat, Vec3};
use aviary_interfaces::msgs::{
    quat_to_array, FittedEllipsoid, Obstacles, MAX_OBSTACLES, OBSTACLES_HEADING_INTERSECTS,
};

use crate::ellipsoid_perception::{
    EllipsoidPerception, EllipsoidPerceptionOutput, EllipsoidPerceptionParamsError,
    TrackedEllipsoid,
};
use crate::ellipsoids_config::EllipsoidsConfig;
use crate::perceive::Perception;
use crate::pipeline::{FrameInput, Pipeline, PipelineOutput};
use crate::sensor_cloud::to_world;

/// Below this speed [m/s] the velocity gives no heading (hover drift has no meaningful
/// direction).
pub const MIN_HEADING_SPEED: f64 = 0.01;

/// The heading `a(τ)` (unit, world ENU) of eqs. `equ:ch4:Pav` and `equ:ch4:optProblem`:
/// the body x axis of `attitude` (for the `nonholonomic3d` model of eq.
/// `equ:ch4:model3D` that is exactly `a`; for a quadrotor it is where the camera looks),
/// else the direction of `velocity` when faster than [`MIN_HEADING_SPEED`], else the
/// sensor's optical (x) axis, else world x. Always finite and unit.
pub fn vehicle_heading(attitude: Option<&Quat>, velocity: &Vec3, sensor_pose: &Pose) -> Vec3 {
    let unit = |v: Vec3, min: f64| v.try_normalize(min).filter(finite);
    let from_velocity = || {
        (finite(velocity) && velocity.norm() > MIN_HEADING_SPEED)
            .then(|| unit(*velocity, 0.0))
            .flatten()
    };
    attitude
        .and_then(|q| unit(q * Vec3::x(), 1e-9))
        .or_else(from_velocity)
        .or_else(|| unit(sensor_pose.rotation * Vec3::x(), 1e-9))
        .unwrap_or_else(Vec3::x)
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn pose_finite(p: &Pose) -> bool {
    finite(&p.translation.vector) && p.rotation.coords.iter().all(|x| x.is_finite())
}

/// The `ellipsoids` pipeline of one vehicle (module doc).
#[derive(Debug, Clone)]
pub struct EllipsoidsPipeline {
    perception: EllipsoidPerception,
    min_range: f64,
    max_range: f64,
}

impl EllipsoidsPipeline {
    /// The pipeline of vehicle `vehicle` (its random-`T_i` seed, see
    /// [`EllipsoidsConfig::seed`]); `config` should have passed
    /// [`EllipsoidsConfig::check`] (the library parameters are validated here).
    pub fn new(
        config: &EllipsoidsConfig,
        vehicle: u32,
    ) -> Result<Self, EllipsoidPerceptionParamsError> {
        Ok(Self {
            perception: EllipsoidPerception::new(config.to_params(vehicle))?,
            min_range: config.min_range,
            max_range: config.max_range,
        })
    }

    /// The chapter-4 perception state (tracked obstacles, parameters).
    pub fn perception(&self) -> &EllipsoidPerception {
        &self.perception
    }
}

impl Pipeline for EllipsoidsPipeline {
    fn kind(&self) -> &'static str {
        crate::pipelines::ELLIPSOIDS
    }

    fn process(&mut self, input: &FrameInput) -> PipelineOutput {
        let c = &input.cloud;
        let heading = vehicle_heading(input.attitude.as_ref(), &c.vehicle_velocity, &c.sensor_pose);
        let out = if pose_finite(&c.sensor_pose) {
            let world = to_world(c.points, &c.sensor_pose, self.min_range, self.max_range);
            self.perception
                .perceive(&world, c.vehicle_position, heading, c.stamp)
        } else {
            EllipsoidPerceptionOutput {
                obstacles: self.perception.obstacles(),
                nearest: None,
                cloud_points: 0,
            }
        };
        let tracked = out.obstacles.len();
        let perception = match &out.nearest {
            Some(n) => Perception {
                d: n.distance,
                d_dot: n.distance_rate,
                nearest_point: n.nearest_point,
                safe_direction: n.tangent,
                obstacle_seen: true,
                heading_intersects: n.heading_intersects,
                cloud_points: out.cloud_points,
                remembered_points: tracked,
            },
            None => Perception::none(out.cloud_points, tracked),
        };
        PipelineOutput {
            perception,
            obstacles: Some(obstacles_message(&out, &perception, heading)),
        }
    }
}

/// `FittedEllipsoid` of a track.
fn fitted(t: &TrackedEllipsoid) -> FittedEllipsoid {
    let e = &t.ellipsoid;
    FittedEllipsoid {
        center: e.center.into(),
        semi_axes: e.semi_axes.into(),
        orientation: quat_to_array(&Quat::from_rotation_matrix(&e.rotation)),
        id: t.id,
        points: u32::try_from(t.points).unwrap_or(u32::MAX),
    }
}

/// The `Obstacles` message (header zero) of one frame (module doc for the order).
fn obstacles_message(
    out: &EllipsoidPerceptionOutput,
    perception: &Perception,
    heading: Vec3,
) -> Obstacles {
    let nearest_id = out.nearest.as_ref().map(|n| n.id);
    // `out.obstacles` ascends by id: the nearest first, then the others in order.
    let ordered = out
        .obstacles
        .iter()
        .filter(|t| Some(t.id) == nearest_id)
        .chain(out.obstacles.iter().filter(|t| Some(t.id) != nearest_id));
    let mut msg = Obstacles {
        distance: perception.d,
        distance_rate: perception.d_dot,
        nearest_point: perception.nearest_point.into(),
        tangent: perception.safe_direction.into(),
        heading: heading.into(),
        nearest: nearest_id.unwrap_or(u32::MAX),
        flags: match &out.nearest {
            Some(n) if n.heading_intersects => OBSTACLES_HEADING_INTERSECTS,
            _ => 0,
        },
        cloud_points: u32::try_from(out.cloud_points).unwrap_or(u32::MAX),
        ..Obstacles::default()
    };
    let mut count = 0;
    for (slot, t) in msg.ellipsoids.iter_mut().zip(ordered) {
        *slot = fitted(t);
        count += 1;
    }
    debug_assert!(count <= MAX_OBSTACLES);
    msg.count = count as u32;
    msg
}
