//! The sensing role of a scenario, with no IPC: one [`Pipeline`] per vehicle (of the
//! kind `[sensing]` names), the latest state of each vehicle, and the step that turns
//! one cloud into the vehicle's messages, stamped with the cloud's frame. The process
//! (`main.rs`) and the in-process runner run the same code.
//!
//! Join: a cloud of frame k is processed with the vehicle's latest state of a frame
//! ≤ k (every state up to k is published before the cloud of k); without one, with the
//! sensor's position, zero velocity and no attitude.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{frame_id, CloudHeader, Header, Obstacles, Perception, State};
use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_interfaces::schedule::{InputQueue, UnknownVehicle};

use crate::perceive::CloudInput;
use crate::pipeline::{perception_message, FrameInput, Pipeline};

/// What sensing publishes for one cloud, in publishing order: `obstacles` first (the
/// lockstep moves on once `perception` has arrived).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingOutput {
    /// The `ellipsoids` pipeline's `Obstacles`; `None` for the others.
    pub obstacles: Option<Obstacles>,
    /// The vehicle's `Perception`.
    pub perception: Perception,
}

/// A scenario's sensing role (module doc).
pub struct SensingNode {
    pipelines: Vec<Box<dyn Pipeline>>,
    goals: Vec<Vec3>,
    latest: Vec<InputQueue<State>>,
}

impl SensingNode {
    /// The node of `scenario`: its `[sensing]` must pass the registry's checks
    /// ([`crate::pipelines::build`]).
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        let pipelines = crate::pipelines::build(scenario)?;
        Ok(SensingNode {
            latest: (0..pipelines.len())
                .map(|_| InputQueue::default())
                .collect(),
            pipelines,
            goals: scenario
                .vehicles
                .iter()
                .map(|v| Vec3::from(v.goal))
                .collect(),
        })
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> usize {
        self.pipelines.len()
    }

    /// Vehicle `v`'s pipeline kind, if `v` exists.
    pub fn kind(&self, v: usize) -> Option<&'static str> {
        self.pipelines.get(v).map(|p| p.kind())
    }

    /// A state of vehicle `v` (in frame order).
    pub fn push_state(&mut self, v: usize, state: State) -> Result<(), UnknownVehicle> {
        let vehicles = self.latest.len();
        let queue = self.latest.get_mut(v).ok_or(UnknownVehicle {
            vehicle: v,
            vehicles,
        })?;
        queue.push(state.header.frame, state);
        Ok(())
    }

    /// Steps vehicle `v`'s pipeline on one cloud (`points` in the sensor frame).
    pub fn process(
        &mut self,
        v: usize,
        cloud: &CloudHeader,
        points: &[[f32; 3]],
    ) -> Result<SensingOutput, UnknownVehicle> {
        let vehicles = self.pipelines.len();
        let (Some(pipeline), Some(latest)) = (self.pipelines.get_mut(v), self.latest.get_mut(v))
        else {
            return Err(UnknownVehicle {
                vehicle: v,
                vehicles,
            });
        };
        let frame = cloud.header.frame;
        let (position, velocity, attitude) = match latest.latest_until(frame) {
            Some(s) => (s.position(), s.velocity(), Some(s.attitude())),
            None => (Vec3::from(cloud.sensor_position), Vec3::zeros(), None),
        };
        let out = pipeline.process(&FrameInput {
            cloud: CloudInput {
                points,
                sensor_pose: cloud.sensor_pose(),
                vehicle_position: position,
                vehicle_velocity: velocity,
                goal: self.goals[v],
                stamp: cloud.header.stamp_ns as f64 * 1e-9,
            },
            attitude,
        });
        let header = Header::new(v as u32, frame, cloud.header.stamp_ns, frame_id::WORLD);
        Ok(SensingOutput {
            obstacles: out.obstacles.map(|mut o| {
                o.header = header;
                o
            }),
            perception: perception_message(&out.perception, header),
        })
    }
}
