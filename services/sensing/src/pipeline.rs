//! The seam between the sensing process and its perception pipelines: one
//! [`Pipeline`] per vehicle, chosen by `[sensing] kind` ([`crate::pipelines`]), stepped
//! once per cloud. Pure: no IPC; the process only wires topics to [`Pipeline::process`].

use aviary_interfaces::math::Quat;
use aviary_interfaces::msgs;

use crate::perceive::{CloudInput, Perception};

/// One cloud and the vehicle context it was taken in.
#[derive(Debug, Clone, Copy)]
pub struct FrameInput<'a> {
    /// The cloud, the sensor pose, the vehicle's position and velocity (from the latest
    /// `State`, else the sensor position and zero), the goal and the stamp.
    pub cloud: CloudInput<'a>,
    /// Vehicle attitude, body → world, from the latest `State`; `None` without one.
    pub attitude: Option<Quat>,
}

/// What a pipeline extracted from one cloud. Never NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PipelineOutput {
    /// The values of the vehicle's `Perception` message (every pipeline publishes one:
    /// the lockstep waits for it).
    pub perception: Perception,
    /// The `Obstacles` message of the `ellipsoids` pipeline (its header zero: the
    /// process stamps it); `None` for pipelines without one.
    pub obstacles: Option<msgs::Obstacles>,
}

/// A perception pipeline: its state between clouds and its step. `process` must give
/// the same output for the same sequence of inputs (no clocks, seeded randomness).
pub trait Pipeline {
    /// The registry `kind` it implements.
    fn kind(&self) -> &'static str;

    /// One cloud → the vehicle's perception (and the pipeline's extra message).
    fn process(&mut self, input: &FrameInput) -> PipelineOutput;
}

/// The `Perception` message of `p` under `header`.
pub fn perception_message(p: &Perception, header: msgs::Header) -> msgs::Perception {
    msgs::Perception {
        header,
        distance: p.d,
        distance_rate: p.d_dot,
        nearest_point: p.nearest_point.into(),
        safe_direction: p.safe_direction.into(),
        cloud_points: p.cloud_points as u32,
        obstacle_seen: u32::from(p.obstacle_seen),
        heading_intersects: u32::from(p.heading_intersects),
        remembered_points: p.remembered_points.min(u32::MAX as usize) as u32,
    }
}
