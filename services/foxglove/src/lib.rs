//! aviary-foxglove: Aviary's messages as Foxglove's well-known schemas, with no IPC.
//!
//! [`FoxgloveConverter`] turns the raw messages of a run (the bytes the recorder writes
//! after the CDR header) into `foxglove.FrameTransforms`, `foxglove.PoseInFrame`,
//! `foxglove.PointCloud`, `foxglove.SceneUpdate` and `foxglove.Log` messages, protobuf
//! encoded with the Foxglove SDK's own types, so Foxglove's 3D, Log and plot panels
//! show a recording (or a live run) without any user script. Everything it emits is
//! derived from the messages and the scenario; nothing is invented.
//!
//! ```text
//! let mut fox = FoxgloveConverter::new(&scenario);
//! for ch in fox.channels() { /* add an MCAP channel (or a live channel) */ }
//! fox.message(TopicKind::State, Some(0), t_ns, state_bytes, &mut |ch, t, data| write(ch, t, data))?;
//! fox.cloud(0, t_ns, &header, &points, &mut |ch, t, data| write(ch, t, data))?;
//! // Swarm runs: the joined `swarm/state` and `swarm/beacon` slices (CDR body).
//! fox.message(TopicKind::SwarmState, None, t_ns, slice_bytes, &mut |ch, t, data| write(ch, t, data))?;
//! ```

mod channels;
mod convert;
mod path;
mod scene;
mod swarm;

pub use channels::{FoxgloveChannel, FRAME_WORLD};
pub use path::{PathDecimator, PATH_MAX_POINTS, PATH_MIN_SPACING_M};
pub use scene::{
    agent_color, avoidance_plane, obstacle_entity, AGENT_AT_GOAL_COLOR, AGENT_COLLIDING_COLOR,
    AGENT_COLOR, AGENT_MARKER_DIAMETER_M, AGENT_NEAR_OBSTACLE_COLOR, AVOIDANCE_PLANE_SIDE_M,
    AVOIDANCE_PLANE_THICKNESS_M, SWARM_AGENTS_ID, SWARM_GOAL_ID, VELOCITY_LINE_S,
};

/// Why a raw message was not converted: the raw channel it came on (as recorded, e.g.
/// `/swarm/state`) and what was wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rejection {
    pub channel: String,
    pub reason: String,
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.channel, self.reason)
    }
}

impl std::error::Error for Rejection {}

use aviary_interfaces::msgs::{
    AvoidanceState, Clock, CloudHeader, Event, Point, State, TrajectoryReference,
    MODE_OBSTACLE_AVOIDANCE,
};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::zero_copy::{from_bytes, slice_as_bytes};
use foxglove::messages::{
    FrameTransforms, Log, PointCloud, PoseInFrame, SceneEntityDeletion, SceneUpdate,
};
use foxglove::Encode;

/// The world scene (obstacles, goals) is republished every this much sim time, driven
/// by the clock, so a viewer that seeks or connects late sees it within one period.
pub const SCENE_PERIOD_NS: u64 = 1_000_000_000;
/// A vehicle's reference path is republished at most this often (sim time) while it
/// grows, and once per [`SCENE_PERIOD_NS`] in any case (both counted on the reference
/// topic's own stamps).
pub const PATH_MIN_INTERVAL_NS: u64 = 250_000_000;

/// What the converter keeps per vehicle: its channels, prebuilt messages (reused, so a
/// conversion allocates nothing once warm) and the state it needs across messages.
///
/// Every output channel is fed by exactly one input topic, so its messages come in that
/// topic's order whatever order the recorder (or the view) drains the topics in: the
/// channels of a run are deterministic, like the raw ones.
struct VehicleOut {
    /// World → body, from the State topic.
    tf_channel: usize,
    /// World → camera, from the cloud topic.
    camera_tf_channel: usize,
    pose_channel: usize,
    cloud_channel: usize,
    /// The vehicle's events.
    log_channel: usize,
    /// The reference path (`None`: the vehicle has no reference topic).
    path_channel: Option<usize>,
    /// The plane of avoidance (`None`: no avoidance topic).
    avoidance_channel: Option<usize>,
    body_tf: FrameTransforms,
    camera_tf: FrameTransforms,
    pose: PoseInFrame,
    cloud: PointCloud,
    path: PathDecimator,
    path_msg: SceneUpdate,
    /// Sim time of the last path publication.
    path_published_ns: Option<u64>,
    plane_msg: SceneUpdate,
    plane_delete: SceneUpdate,
    plane_shown: bool,
    /// Recent State positions by stamp (the avoidance plane goes through the position
    /// at its own stamp, whatever order the topics were drained in).
    positions: std::collections::VecDeque<(u64, [f64; 3])>,
    /// Avoidance states (with their log time) waiting for the State of their stamp.
    pending_avoidance: std::collections::VecDeque<(u64, AvoidanceState)>,
}

/// States kept per vehicle for [`VehicleOut::position_at`]: more than the lockstep lets
/// one topic run ahead of another (`max_lag_frames`, default 100).
const POSITION_HISTORY: usize = 1024;

impl VehicleOut {
    /// Position of the latest State stamped at or before `stamp_ns`.
    fn position_at(&self, stamp_ns: u64) -> Option<[f64; 3]> {
        let n = self.positions.partition_point(|(t, _)| *t <= stamp_ns);
        n.checked_sub(1).map(|i| self.positions[i].1)
    }
}

/// Converts one run's raw messages into Foxglove channels. Channels are fixed at
/// construction from the scenario; output channel index = position in
/// [`channels`](Self::channels).
pub struct FoxgloveConverter {
    channels: Vec<FoxgloveChannel>,
    scene_channel: usize,
    log_channel: usize,
    vehicles: Vec<VehicleOut>,
    /// `/foxglove/swarm` (`None`: not a swarm run).
    swarm: Option<swarm::SwarmOut>,
    world_scene: SceneUpdate,
    /// Sim time at which the world scene is due next (`None`: at the first clock).
    scene_due_ns: Option<u64>,
    log: Log,
    buf: Vec<u8>,
    rejected: u64,
    last_rejection: Option<Rejection>,
}

impl FoxgloveConverter {
    /// The converter of a run of `scenario`: its vehicle count and which topics apply to
    /// each vehicle decide the channels.
    pub fn new(scenario: &Scenario) -> Self {
        let mut channels = vec![
            channels::channel::<SceneUpdate>("/foxglove/scene"),
            channels::channel::<Log>("/foxglove/log"),
        ];
        // Swarm agents have no per-vehicle topics (their states are one `swarm/state`
        // slice): no per-vehicle channels either, one swarm scene instead.
        let per_vehicle = if scenario.is_swarm() {
            0
        } else {
            scenario.vehicles.len()
        };
        let swarm = scenario.is_swarm().then(|| {
            channels.push(channels::channel::<SceneUpdate>("/foxglove/swarm"));
            let r = &scenario.rates;
            let per = if r.planning_hz > 0.0 && r.state_hz.is_finite() {
                (r.state_hz / r.planning_hz).ceil().clamp(1.0, 1024.0) as usize
            } else {
                1
            };
            swarm::SwarmOut::new(channels.len() - 1, per)
        });
        let vehicles = (0..per_vehicle)
            .map(|v| {
                let setup = scenario.vehicle_setup(v);
                let has = |k: TopicKind| k.spec().applies.holds(&setup);
                let mut add = |topic: String, ch: FoxgloveChannel| {
                    channels.push(FoxgloveChannel { topic, ..ch });
                    channels.len() - 1
                };
                let tf_channel = add(
                    format!("/foxglove/v{v}/tf"),
                    channels::channel::<FrameTransforms>(""),
                );
                let camera_tf_channel = add(
                    format!("/foxglove/v{v}/camera_tf"),
                    channels::channel::<FrameTransforms>(""),
                );
                let pose_channel = add(
                    format!("/foxglove/v{v}/pose"),
                    channels::channel::<PoseInFrame>(""),
                );
                let cloud_channel = add(
                    format!("/foxglove/v{v}/cloud"),
                    channels::channel::<PointCloud>(""),
                );
                let log_channel = add(format!("/foxglove/v{v}/log"), channels::channel::<Log>(""));
                let path_channel = has(TopicKind::Reference).then(|| {
                    add(
                        format!("/foxglove/v{v}/path"),
                        channels::channel::<SceneUpdate>(""),
                    )
                });
                let avoidance_channel = has(TopicKind::Avoidance).then(|| {
                    add(
                        format!("/foxglove/v{v}/avoidance"),
                        channels::channel::<SceneUpdate>(""),
                    )
                });
                let v = v as u32;
                VehicleOut {
                    tf_channel,
                    camera_tf_channel,
                    pose_channel,
                    cloud_channel,
                    log_channel,
                    path_channel,
                    avoidance_channel,
                    body_tf: convert::frame_transforms(&channels::body_frame(v)),
                    camera_tf: convert::frame_transforms(&channels::camera_frame(v)),
                    pose: convert::pose_in_world(),
                    cloud: convert::point_cloud(&channels::camera_frame(v)),
                    path: PathDecimator::default(),
                    path_msg: scene::path_update(v),
                    path_published_ns: None,
                    plane_msg: scene::plane_update(v),
                    plane_delete: SceneUpdate {
                        deletions: vec![SceneEntityDeletion {
                            timestamp: None,
                            r#type: foxglove::messages::scene_entity_deletion::Type::MatchingId
                                as i32,
                            id: scene::plane_id(v),
                        }],
                        entities: Vec::new(),
                    },
                    plane_shown: false,
                    positions: std::collections::VecDeque::with_capacity(POSITION_HISTORY),
                    pending_avoidance: std::collections::VecDeque::new(),
                }
            })
            .collect();
        FoxgloveConverter {
            channels,
            scene_channel: 0,
            log_channel: 1,
            vehicles,
            swarm,
            world_scene: scene::world_scene(scenario),
            scene_due_ns: None,
            log: Log::default(),
            buf: Vec::with_capacity(1 << 12),
            rejected: 0,
            last_rejection: None,
        }
    }

    /// The output channels; an output's channel index is its position here.
    pub fn channels(&self) -> &[FoxgloveChannel] {
        &self.channels
    }

    /// Raw messages that could not be converted (wrong length, unknown vehicle, a
    /// malformed swarm slice).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Why the latest rejected message was rejected, naming its raw channel.
    pub fn last_rejection(&self) -> Option<&Rejection> {
        self.last_rejection.as_ref()
    }

    /// One raw message as it came on `kind` (for vehicle `vehicle`), bytes without the
    /// CDR header: a fixed-size message's struct bytes, or a whole (joined) swarm
    /// slice — `SwarmHeader`, `u32` count, padding, elements — for `SwarmState` and
    /// `Beacon`. Kinds with no Foxglove view are ignored; a payload of the wrong length,
    /// for an unknown vehicle, or a malformed or partial swarm slice is counted in
    /// [`rejected`](Self::rejected), described by
    /// [`last_rejection`](Self::last_rejection) and skipped: no panic, no error (the
    /// only errors returned are `out`'s). Calls `out(channel, log_time_ns, bytes)` for
    /// every Foxglove message it produces.
    pub fn message<E>(
        &mut self,
        kind: TopicKind,
        vehicle: Option<u32>,
        log_time_ns: u64,
        payload: &[u8],
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        match kind {
            TopicKind::Clock => match from_bytes::<Clock>(payload) {
                Some(c) => self.on_clock(&c, log_time_ns, out),
                None => self.reject_fixed::<Clock, E>(kind, None, payload),
            },
            TopicKind::State => match (from_bytes::<State>(payload), self.vehicle(vehicle)) {
                (Some(s), Some(v)) => self.on_state(v, &s, log_time_ns, out),
                _ => self.reject_fixed::<State, E>(kind, vehicle, payload),
            },
            TopicKind::Reference => {
                match (
                    from_bytes::<TrajectoryReference>(payload),
                    self.vehicle(vehicle),
                ) {
                    (Some(r), Some(v)) => self.on_reference(v, &r, log_time_ns, out),
                    _ => self.reject_fixed::<TrajectoryReference, E>(kind, vehicle, payload),
                }
            }
            TopicKind::Avoidance => {
                match (from_bytes::<AvoidanceState>(payload), self.vehicle(vehicle)) {
                    (Some(a), Some(v)) => self.on_avoidance(v, &a, log_time_ns, out),
                    _ => self.reject_fixed::<AvoidanceState, E>(kind, vehicle, payload),
                }
            }
            TopicKind::Events => match (from_bytes::<Event>(payload), vehicle) {
                (Some(e), None) => self.on_event(None, &e, log_time_ns, out),
                (Some(e), Some(_)) => match self.vehicle(vehicle) {
                    Some(v) => self.on_event(Some(v), &e, log_time_ns, out),
                    None => self.reject_fixed::<Event, E>(kind, vehicle, payload),
                },
                (None, _) => self.reject_fixed::<Event, E>(kind, vehicle, payload),
            },
            TopicKind::SwarmState | TopicKind::Beacon => {
                let Some(sw) = &mut self.swarm else {
                    return Ok(());
                };
                let pushed = if kind == TopicKind::SwarmState {
                    sw.push_state(log_time_ns, payload)
                } else {
                    sw.push_beacons(payload)
                };
                match pushed {
                    Ok(()) => sw.flush(false, &mut self.buf, out),
                    Err(r) => self.reject(r),
                }
            }
            _ => Ok(()),
        }
    }

    /// Publishes what still waits for a later message: the swarm frames whose beacons
    /// have not come (at the end of a run whose planning is slower than its states, or
    /// whose consensus stopped). Optional; call it once the last message is converted.
    pub fn finish<E>(
        &mut self,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        match &mut self.swarm {
            Some(sw) => sw.flush(true, &mut self.buf, out),
            None => Ok(()),
        }
    }

    /// One cloud of vehicle `vehicle`: the camera transform on `/foxglove/v{vehicle}/camera_tf`, then the
    /// points (sensor frame) on `/foxglove/v{vehicle}/cloud`.
    pub fn cloud<E>(
        &mut self,
        vehicle: u32,
        log_time_ns: u64,
        header: &CloudHeader,
        points: &[Point],
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let Some(v) = self.vehicle(Some(vehicle)) else {
            return self.reject(Rejection {
                channel: channels::raw_topic(TopicKind::Cloud, Some(vehicle)),
                reason: format!("no vehicle {vehicle} in this run"),
            });
        };
        let ts = convert::timestamp(header.header.stamp_ns);
        let veh = &mut self.vehicles[v];
        convert::set_transform(
            &mut veh.camera_tf,
            ts,
            header.sensor_position,
            header.sensor_attitude,
        );
        emit(
            &mut self.buf,
            veh.camera_tf_channel,
            log_time_ns,
            &veh.camera_tf,
            out,
        )?;
        veh.cloud.timestamp = Some(ts);
        convert::encode_cloud(&veh.cloud, slice_as_bytes(points), &mut self.buf);
        out(veh.cloud_channel, log_time_ns, &self.buf)
    }

    fn vehicle(&self, vehicle: Option<u32>) -> Option<usize> {
        vehicle
            .map(|v| v as usize)
            .filter(|v| *v < self.vehicles.len())
    }

    fn reject<E>(&mut self, r: Rejection) -> Result<(), E> {
        self.rejected += 1;
        self.last_rejection = Some(r);
        Ok(())
    }

    /// Rejects a fixed-size message of type `T` that had the wrong length or no known
    /// vehicle.
    fn reject_fixed<T, E>(
        &mut self,
        kind: TopicKind,
        vehicle: Option<u32>,
        payload: &[u8],
    ) -> Result<(), E> {
        let reason = if payload.len() != size_of::<T>() {
            format!("{} bytes, want {}", payload.len(), size_of::<T>())
        } else {
            match vehicle {
                Some(v) => format!("no vehicle {v} in this run"),
                None => "no vehicle index".to_string(),
            }
        };
        self.reject(Rejection {
            channel: channels::raw_topic(kind, vehicle),
            reason,
        })
    }

    fn on_clock<E>(
        &mut self,
        c: &Clock,
        log_time_ns: u64,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let now = c.header.stamp_ns;
        if self.scene_due_ns.is_some_and(|due| now < due) {
            return Ok(());
        }
        self.scene_due_ns = Some(now.saturating_add(SCENE_PERIOD_NS));
        let ts = convert::timestamp(now);
        for e in &mut self.world_scene.entities {
            e.timestamp = Some(ts);
        }
        emit(
            &mut self.buf,
            self.scene_channel,
            log_time_ns,
            &self.world_scene,
            out,
        )
        // The paths are republished from their own topic (`on_reference`): driven by
        // the clock, their content would depend on how far the reference topic had
        // been drained.
    }

    fn on_state<E>(
        &mut self,
        v: usize,
        s: &State,
        log_time_ns: u64,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let ts = convert::timestamp(s.header.stamp_ns);
        let veh = &mut self.vehicles[v];
        if veh.positions.len() == POSITION_HISTORY {
            veh.positions.pop_front();
        }
        // Stamps arrive in order; one out of order is kept sorted all the same.
        let at = veh
            .positions
            .partition_point(|(t, _)| *t <= s.header.stamp_ns);
        veh.positions.insert(at, (s.header.stamp_ns, s.position));
        convert::set_transform(&mut veh.body_tf, ts, s.position, s.attitude);
        emit(
            &mut self.buf,
            veh.tf_channel,
            log_time_ns,
            &veh.body_tf,
            out,
        )?;
        convert::set_pose(&mut veh.pose, ts, s.position, s.attitude);
        emit(&mut self.buf, veh.pose_channel, log_time_ns, &veh.pose, out)?;
        self.flush_avoidance(v, out)
    }

    fn on_reference<E>(
        &mut self,
        v: usize,
        r: &TrajectoryReference,
        log_time_ns: u64,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let now = r.header.stamp_ns;
        let veh = &mut self.vehicles[v];
        let grew = veh.path.push(r.position);
        let since = |period: u64| {
            veh.path_published_ns
                .is_none_or(|t| now >= t.saturating_add(period))
        };
        if (grew && since(PATH_MIN_INTERVAL_NS)) || since(SCENE_PERIOD_NS) {
            self.publish_path(v, now, log_time_ns, out)?;
        }
        Ok(())
    }

    fn publish_path<E>(
        &mut self,
        v: usize,
        now: u64,
        log_time_ns: u64,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let veh = &mut self.vehicles[v];
        let Some(ch) = veh.path_channel else {
            return Ok(());
        };
        veh.path_published_ns = Some(now);
        scene::set_path(
            &mut veh.path_msg,
            convert::timestamp(now),
            veh.path.points(),
        );
        emit(&mut self.buf, ch, log_time_ns, &veh.path_msg, out)
    }

    /// An avoidance state waits until its vehicle's State of the same (or a later)
    /// stamp has come: the plane goes through the position at that stamp, which the
    /// drain order of the topics does not guarantee to be known yet.
    fn on_avoidance<E>(
        &mut self,
        v: usize,
        a: &AvoidanceState,
        log_time_ns: u64,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let veh = &mut self.vehicles[v];
        if veh.avoidance_channel.is_none() {
            return Ok(());
        }
        if veh.pending_avoidance.len() == POSITION_HISTORY {
            veh.pending_avoidance.pop_front();
            self.rejected += 1;
        }
        veh.pending_avoidance.push_back((log_time_ns, *a));
        self.flush_avoidance(v, out)
    }

    /// Draws the pending avoidance states whose State is known.
    fn flush_avoidance<E>(
        &mut self,
        v: usize,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        loop {
            let veh = &mut self.vehicles[v];
            let latest = veh.positions.back().map(|(t, _)| *t);
            let ready = match (veh.pending_avoidance.front(), latest) {
                (Some((_, a)), Some(t)) => a.header.stamp_ns <= t,
                _ => false,
            };
            if !ready {
                return Ok(());
            }
            let Some((log_time_ns, a)) = veh.pending_avoidance.pop_front() else {
                return Ok(());
            };
            self.draw_avoidance(v, &a, log_time_ns, out)?;
        }
    }

    fn draw_avoidance<E>(
        &mut self,
        v: usize,
        a: &AvoidanceState,
        log_time_ns: u64,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        let veh = &mut self.vehicles[v];
        let Some(ch) = veh.avoidance_channel else {
            return Ok(());
        };
        let ts = convert::timestamp(a.header.stamp_ns);
        if a.mode == MODE_OBSTACLE_AVOIDANCE {
            // The plane goes through the vehicle (an avoidance state older than every
            // State kept has no position: nothing to draw).
            let Some(p) = veh.position_at(a.header.stamp_ns) else {
                return Ok(());
            };
            scene::set_plane(&mut veh.plane_msg, ts, p, a.plane_normal);
            veh.plane_shown = true;
            emit(&mut self.buf, ch, log_time_ns, &veh.plane_msg, out)
        } else if veh.plane_shown {
            veh.plane_shown = false;
            for d in &mut veh.plane_delete.deletions {
                d.timestamp = Some(ts);
            }
            emit(&mut self.buf, ch, log_time_ns, &veh.plane_delete, out)
        } else {
            Ok(())
        }
    }

    /// An event of the run (`v = None`) or of vehicle `v`, on that one's log channel.
    fn on_event<E>(
        &mut self,
        v: Option<usize>,
        e: &Event,
        log_time_ns: u64,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        convert::set_log(&mut self.log, e);
        let ch = v.map_or(self.log_channel, |v| self.vehicles[v].log_channel);
        emit(&mut self.buf, ch, log_time_ns, &self.log, out)
    }
}

/// Encodes `msg` into `buf` and hands it to `out` on channel `ch`.
pub(crate) fn emit<M: Encode, E>(
    buf: &mut Vec<u8>,
    ch: usize,
    log_time_ns: u64,
    msg: &M,
    out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
) -> Result<(), E> {
    buf.clear();
    // Encoding into a growable Vec cannot run out of space: the only prost error.
    if msg.encode(buf).is_err() {
        return Ok(());
    }
    out(ch, log_time_ns, buf)
}

#[cfg(test)]
mod tests;
