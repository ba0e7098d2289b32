//! The sensing step: cloud → nearest obstacle, `d`, `ḋ`, `i_T`.

use aviary_interfaces::math::{Pose, Vec3};

use crate::distance_rate::DistanceRate;
use crate::heading_ray::{heading_intersects, motion_heading};
use crate::nearest_obstacle::nearest_point;
use crate::obstacle_memory::ObstacleMemory;
use crate::safe_direction::{goal_direction, safe_direction};
use crate::sensing_params::SensingParams;
use crate::sensor_cloud::to_world;

/// One depth cloud and the vehicle context it was taken in.
#[derive(Debug, Clone, Copy)]
pub struct CloudInput<'a> {
    /// Points [m] in the sensor frame (x forward along the optical axis, y left, z up).
    pub points: &'a [[f32; 3]],
    /// Sensor pose, sensor → world.
    pub sensor_pose: Pose,
    /// Vehicle position [m], world ENU (`d` is measured from it).
    pub vehicle_position: Vec3,
    /// Vehicle velocity [m/s], world ENU.
    pub vehicle_velocity: Vec3,
    /// Goal [m], world ENU (for `i_T`).
    pub goal: Vec3,
    /// Capture time [s].
    pub stamp: f64,
}

/// What sensing extracted, world frame. Never NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perception {
    /// `d` [m]: distance from the vehicle to the nearest known obstacle point;
    /// `+∞` when none is known.
    pub d: f64,
    /// `ḋ` [m/s]; 0 when no obstacle is known.
    pub d_dot: f64,
    /// Nearest obstacle point [m], world ENU; `[+∞, +∞, +∞]` when none is known (so a
    /// consumer recomputing `‖p − nearest‖` gets `+∞`, not a phantom obstacle).
    pub nearest_point: Vec3,
    /// Safe direction `i_T` [-], unit, world ENU; zero when no obstacle is known.
    pub safe_direction: Vec3,
    /// An obstacle is known (seen in this cloud or remembered).
    pub obstacle_seen: bool,
    /// The heading ray meets the known obstacle ([`heading_intersects`]): the case split
    /// of `Γ` (thesis ch. 4, after eq. `equ:ch4:navigationLaw3D`).
    pub heading_intersects: bool,
    /// Valid points of this cloud (finite, within range).
    pub cloud_points: usize,
    /// Points in the memory after this cloud.
    pub remembered_points: usize,
}

impl Perception {
    /// The "no obstacle known" value.
    pub fn none(cloud_points: usize, remembered_points: usize) -> Self {
        Self {
            d: f64::INFINITY,
            d_dot: 0.0,
            nearest_point: Vec3::repeat(f64::INFINITY),
            safe_direction: Vec3::zeros(),
            obstacle_seen: false,
            heading_intersects: false,
            cloud_points,
            remembered_points,
        }
    }
}

/// Sensing state between clouds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensingState {
    /// World-frame obstacle memory.
    pub memory: ObstacleMemory,
    /// `ḋ` estimator.
    pub rate: DistanceRate,
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Processes one cloud: transform to world, update the memory (forget, then store), find
/// the nearest point over the cloud and the memory, estimate `ḋ`, compute `i_T` (or apply
/// the override). `params` should have passed [`SensingParams::validate`].
///
/// A non-finite vehicle position, sensor pose or stamp yields [`Perception::none`] and
/// leaves the state untouched; a non-finite velocity or goal only degrades the `ḋ`
/// restart value and the goal direction.
pub fn perceive(
    state: &mut SensingState,
    params: &SensingParams,
    input: &CloudInput,
) -> Perception {
    let p = input.vehicle_position;
    let pose_ok = finite(&input.sensor_pose.translation.vector)
        && input
            .sensor_pose
            .rotation
            .coords
            .iter()
            .all(|x| x.is_finite());
    if !(finite(&p) && pose_ok && input.stamp.is_finite()) {
        return Perception::none(0, state.memory.len());
    }
    let world = to_world(
        input.points,
        &input.sensor_pose,
        params.min_range,
        params.max_range,
    );
    state.memory.forget(input.stamp, &p, &params.memory);
    state.memory.insert(&world, input.stamp, &params.memory);

    let Some((nearest, d)) = nearest_point(world.iter().chain(state.memory.points()), &p) else {
        state.rate.reset();
        return Perception::none(world.len(), state.memory.len());
    };
    let velocity = if finite(&input.vehicle_velocity) {
        input.vehicle_velocity
    } else {
        Vec3::zeros()
    };
    let kinematic_rate = if d > 0.0 {
        velocity.dot(&(p - nearest)) / d
    } else {
        -velocity.norm()
    };
    let d_dot = state
        .rate
        .update(input.stamp, d, kinematic_rate, &params.rate);

    let sp = &params.safe_direction;
    let sensor_axis = input.sensor_pose.rotation * Vec3::x();
    let r2 = sp.cluster_radius * sp.cluster_radius;
    let obstacle: Vec<&Vec3> = world
        .iter()
        .chain(state.memory.points())
        .filter(|q| (*q - nearest).norm_squared() <= r2)
        .collect();
    let i_t = match sp.override_direction.and_then(|v| v.try_normalize(0.0)) {
        Some(fixed) => fixed,
        None => {
            let g = goal_direction(&p, &input.goal, &[velocity, sensor_axis]);
            safe_direction(obstacle.iter().copied(), &p, &g, sp)
        }
    };
    let heading = motion_heading(&velocity, &sensor_axis);
    let hits = heading_intersects(
        obstacle.iter().copied(),
        &p,
        &heading,
        params.memory.voxel_size,
    );
    Perception {
        d,
        d_dot,
        nearest_point: nearest,
        safe_direction: i_t,
        obstacle_seen: true,
        heading_intersects: hits,
        cloud_points: world.len(),
        remembered_points: state.memory.len(),
    }
}
