//! The run summary, read back from the MCAP recording (so it reports what was
//! recorded), and the scenario's success criteria evaluated on it.

use std::collections::BTreeMap;
use std::path::Path;

use aviary_consensus::swarm_metrics::{algebraic_connectivity, frame_metrics, FrameMetrics};
use aviary_consensus::Neighbours;
use aviary_interfaces::msgs::{
    event_kind, AgentState, ConsensusStats, Event, RunStats, State, SwarmHeader, STATUS_COLLIDING,
};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{parse_relative, TopicKind};
use aviary_interfaces::zero_copy::from_bytes;
use aviary_recorder::{decode_cdr, decode_slice_cdr};

/// Reading a recording failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SummaryError {
    #[error("cannot read recording {path}: {message}")]
    Read { path: String, message: String },
    #[error("recording {path}: message on `{channel}` does not decode as {expected}")]
    Decode {
        path: String,
        channel: String,
        expected: &'static str,
    },
}

/// Per-vehicle outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSummary {
    pub name: String,
    /// Sim time at which the goal was reached [s].
    pub goal_reached_s: Option<f64>,
    /// Minimum clearance over the recorded states [m].
    pub min_clearance: f64,
    /// Collision events.
    pub collisions: u64,
    /// Final distance to the goal [m].
    pub final_goal_distance: f64,
    /// Path length [m].
    pub path_length: f64,
    /// Mode switches.
    pub mode_switches: u64,
}

/// Swarm outcome, from every recorded `swarm/state` frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SwarmSummary {
    /// Frames read.
    pub frames: u64,
    /// Smallest inter-agent distance over the run [m], and when [s].
    pub min_distance: f64,
    pub min_distance_at_s: f64,
    /// The `r_c` graph was connected at every frame.
    pub always_connected: bool,
    /// First frame time at which it was not [s].
    pub disconnected_at_s: Option<f64>,
    /// Smallest algebraic connectivity λ2 over the frames it was computed at (every
    /// frame up to 50 agents, every 10th up to 200, not above), with how many.
    pub min_lambda2: Option<f64>,
    pub lambda2_frames: u64,
    /// At the last frame: formation error [m], velocity spread [m/s], agents inside
    /// the goal region, and the largest distance to its centre [m].
    pub final_formation_error: f64,
    pub final_velocity_spread: f64,
    pub final_in_goal: usize,
    pub final_max_goal_distance: f64,
}

/// Whole-run outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub vehicles: Vec<VehicleSummary>,
    /// Swarm runs (a `[swarm]` with the `flocking` law).
    pub swarm: Option<SwarmSummary>,
    /// Messages per channel, every channel of the file (those that recorded nothing
    /// too): Aviary's topics and others (the `/foxglove/...` ones); see
    /// [`aviary_channels`](Self::aviary_channels) and
    /// [`other_channels`](Self::other_channels).
    pub channel_counts: BTreeMap<String, u64>,
    pub stats: Option<RunStats>,
    /// Each consensus process's last (cumulative) timing, by process index.
    pub consensus: BTreeMap<u32, ConsensusStats>,
    /// The recorder's own account (its `aviary.recorder` metadata record).
    pub recorder: Option<RecorderStats>,
    /// Fault events (non-fatal ones, e.g. rejected commands, included).
    pub faults: Vec<String>,
}

/// One lockstep step of a swarm run (a control frame: the physics steps since the
/// last one, the states out, the consensus step, the commands back), split by who
/// spends it [µs per step].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwarmSplit {
    /// Steps (the sim's control frames).
    pub steps: u64,
    /// Consensus processes.
    pub processes: usize,
    /// Sim: integrating every agent over the step, and publishing (clock, states).
    pub sim_physics_us: f64,
    pub sim_publish_us: f64,
    /// Consensus (mean over processes): states → own beacons out; own beacons out →
    /// every part joined (the beacon fan-out); the agents' steps (radio + law); law
    /// records and commands out.
    pub beacons_us: f64,
    pub fanout_us: f64,
    pub law_us: f64,
    pub commands_us: f64,
    /// Recorder busy time per step (it runs beside the lockstep, on the other core).
    pub recorder_busy_us: Option<f64>,
    /// Wall time per step of the whole lockstep loop.
    pub wall_us: f64,
}

/// The recorder's `aviary.recorder` metadata record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecorderStats {
    /// Wall time outside its wait (draining, encoding, compressing, writing) [s].
    pub busy_s: f64,
    /// Its CPU time, user + system [s].
    pub cpu_s: f64,
    /// Clock frames it drained.
    pub clock_frames: u64,
}

impl RecorderStats {
    /// The record's values (None if one is missing or not a finite, non-negative
    /// number).
    pub fn from_metadata(pairs: &BTreeMap<String, String>) -> Option<RecorderStats> {
        let num = |k: &str| {
            pairs
                .get(k)?
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
        };
        Some(RecorderStats {
            busy_s: num("busy_s")?,
            cpu_s: num("cpu_s")?,
            clock_frames: pairs.get("clock_frames")?.parse().ok()?,
        })
    }
}

impl RunSummary {
    /// `(channels, messages)` of the raw Aviary channels (rows of the topic table).
    pub fn aviary_channels(&self) -> (usize, u64) {
        self.count(true)
    }

    /// `(channels, messages)` of the channels that are not Aviary topics (the
    /// Foxglove channels the recorder writes beside the raw ones).
    pub fn other_channels(&self) -> (usize, u64) {
        self.count(false)
    }

    fn count(&self, aviary: bool) -> (usize, u64) {
        self.channel_counts
            .iter()
            .filter(|(name, _)| parse_relative(name).is_some() == aviary)
            .fold((0, 0), |(c, m), (_, n)| (c + 1, m + n))
    }

    /// Simulated / wall time.
    pub fn real_time_factor(&self) -> Option<f64> {
        self.stats
            .map(|s| s.sim_ns as f64 / (s.wall_ns.max(1)) as f64)
    }

    /// Where one lockstep step of a swarm run goes (None without the sim's stats or
    /// without consensus processes).
    pub fn swarm_split(&self) -> Option<SwarmSplit> {
        let st = self.stats?;
        if self.consensus.is_empty() {
            return None;
        }
        let steps = st.sync_frames.max(1) as f64;
        let per_step = |ns: u64| ns as f64 / steps * 1e-3;
        let processes = self.consensus.len() as f64;
        // Each process serves every step: the mean over processes of its per-step time.
        let mean = |f: fn(&ConsensusStats) -> u64| {
            self.consensus
                .values()
                .map(|c| f(c) as f64 / c.steps.max(1) as f64 * 1e-3)
                .sum::<f64>()
                / processes
        };
        Some(SwarmSplit {
            steps: st.sync_frames,
            processes: self.consensus.len(),
            sim_physics_us: per_step(st.physics_ns),
            sim_publish_us: per_step(st.publish_ns),
            beacons_us: mean(|c| c.beacons_ns),
            fanout_us: mean(|c| c.fanout_ns),
            law_us: mean(|c| c.law_ns),
            commands_us: mean(|c| c.publish_ns),
            recorder_busy_us: self.recorder.map(|r| r.busy_s * 1e6 / steps),
            wall_us: per_step(st.wall_ns),
        })
    }

    /// Latest goal time over the vehicles (None if any did not reach it).
    pub fn mission_time_s(&self) -> Option<f64> {
        self.vehicles
            .iter()
            .map(|v| v.goal_reached_s)
            .try_fold(0.0f64, |acc, t| t.map(|t| acc.max(t)))
    }

    /// The scenario's success criteria that fail (empty = success).
    pub fn failures(&self, s: &Scenario) -> Vec<String> {
        let c = &s.success;
        let mut out = Vec::new();
        for v in &self.vehicles {
            if c.goal_reached {
                match v.goal_reached_s {
                    None => out.push(format!(
                        "{}: goal not reached (final distance {:.2} m > {:.2} m)",
                        v.name, v.final_goal_distance, c.goal_tolerance
                    )),
                    Some(t) if t > c.max_mission_time_s => out.push(format!(
                        "{}: goal reached at {t:.1} s, later than {:.1} s",
                        v.name, c.max_mission_time_s
                    )),
                    Some(_) => {}
                }
            }
            if v.min_clearance < c.min_clearance {
                out.push(format!(
                    "{}: minimum clearance {:.3} m < d_safe {:.3} m",
                    v.name, v.min_clearance, c.min_clearance
                ));
            }
            if c.no_collision && v.collisions > 0 {
                out.push(format!("{}: {} collision(s)", v.name, v.collisions));
            }
        }
        if let Some(sc) = &c.swarm {
            let Some(w) = &self.swarm else {
                out.push("swarm: no swarm/state in the recording".to_string());
                return out;
            };
            if w.min_distance < sc.min_separation {
                out.push(format!(
                    "swarm: minimum inter-agent distance {:.3} m at t = {:.1} s < d_s {:.3} m",
                    w.min_distance, w.min_distance_at_s, sc.min_separation
                ));
            }
            if w.final_formation_error > sc.formation_tolerance {
                out.push(format!(
                    "swarm: final formation error {:.3} m > {:.3} m",
                    w.final_formation_error, sc.formation_tolerance
                ));
            }
            if w.final_velocity_spread > sc.velocity_tolerance {
                out.push(format!(
                    "swarm: final velocity spread {:.3} m/s > {:.3} m/s (no velocity consensus)",
                    w.final_velocity_spread, sc.velocity_tolerance
                ));
            }
            if sc.connected && !w.always_connected {
                out.push(format!(
                    "swarm: communication graph disconnected at t = {:.1} s",
                    w.disconnected_at_s.unwrap_or(0.0)
                ));
            }
            let n = self.vehicles.len();
            if sc.in_goal_at_end && w.final_in_goal < n {
                out.push(format!(
                    "swarm: {} of {n} agents in the goal region at the end (farthest {:.2} m from q_G)",
                    w.final_in_goal, w.final_max_goal_distance
                ));
            }
        }
        out
    }
}

/// Reads the summary of a recording of scenario `s`.
pub fn summarize(path: &Path, s: &Scenario) -> Result<RunSummary, SummaryError> {
    let p = path.display().to_string();
    let read_err = |e: std::io::Error| SummaryError::Read {
        path: p.clone(),
        message: e.to_string(),
    };
    let bytes = crate::recording::map_recording(path).map_err(read_err)?;
    let bytes: &[u8] = &bytes;
    let mut swarm = SwarmAccumulator::new(s);
    let n = s.vehicles.len();
    let mut vehicles: Vec<VehicleSummary> = s
        .vehicles
        .iter()
        .map(|v| VehicleSummary {
            name: v.name.clone(),
            goal_reached_s: None,
            min_clearance: f64::INFINITY,
            collisions: 0,
            final_goal_distance: f64::INFINITY,
            path_length: 0.0,
            mode_switches: 0,
        })
        .collect();
    let mut last_pos: Vec<Option<[f64; 3]>> = vec![None; n];
    let mut colliding_seen = vec![false; n];
    let mut summary = RunSummary {
        vehicles: Vec::new(),
        swarm: None,
        channel_counts: BTreeMap::new(),
        stats: None,
        consensus: BTreeMap::new(),
        recorder: None,
        faults: Vec::new(),
    };
    // Every channel the file declares, so one that recorded nothing (the run-level
    // `/events` of a run without faults) is still counted; a file without a summary
    // section (a killed recorder) counts the channels its messages name.
    if let Ok(Some(s)) = mcap::Summary::read(bytes) {
        for ch in s.channels.values() {
            summary.channel_counts.entry(ch.topic.clone()).or_default();
        }
        for index in s
            .metadata_indexes
            .iter()
            .filter(|m| m.name == "aviary.recorder")
        {
            if let Ok(m) = mcap::read::metadata(bytes, index) {
                summary.recorder = RecorderStats::from_metadata(&m.metadata);
            }
        }
    }
    let stream = mcap::MessageStream::new(bytes).map_err(|e| SummaryError::Read {
        path: p.clone(),
        message: e.to_string(),
    })?;
    let bad = |channel: &str, expected| SummaryError::Decode {
        path: p.clone(),
        channel: channel.to_string(),
        expected,
    };
    // A file its recorder did not finish (killed) is summarised up to its torn end.
    let partial = crate::recording::is_torn(bytes);
    if partial {
        eprintln!("aviary: {}", crate::recording::partial_warning(path));
    }
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(_) if partial => break,
            Err(e) => {
                return Err(SummaryError::Read {
                    path: p.clone(),
                    message: e.to_string(),
                })
            }
        };
        let topic = m.channel.topic.as_str();
        *summary.channel_counts.entry(topic.to_string()).or_default() += 1;
        // Only Aviary's own topics are decoded; others (Foxglove's) are counted.
        let Some(kind) = parse_relative(topic).map(|t| t.kind) else {
            continue;
        };
        if kind == TopicKind::ConsensusStats {
            let c = decode_cdr::<ConsensusStats>(&m.data)
                .ok_or_else(|| bad(topic, "ConsensusStats"))?;
            summary.consensus.insert(c.group, c);
        } else if kind == TopicKind::Stats {
            summary.stats =
                Some(decode_cdr::<RunStats>(&m.data).ok_or_else(|| bad(topic, "RunStats"))?);
        } else if kind == TopicKind::State {
            let st = decode_cdr::<State>(&m.data).ok_or_else(|| bad(topic, "State"))?;
            let i = st.header.vehicle as usize;
            let Some(v) = vehicles.get_mut(i) else {
                continue;
            };
            v.min_clearance = v.min_clearance.min(st.clearance);
            colliding_seen[i] |= st.status & STATUS_COLLIDING != 0;
            let goal = s.vehicles[i].goal;
            let d: f64 = (0..3)
                .map(|k| (st.position[k] - goal[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            v.final_goal_distance = d;
            if let Some(lp) = last_pos[i] {
                v.path_length += (0..3)
                    .map(|k| (st.position[k] - lp[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
            }
            last_pos[i] = Some(st.position);
        } else if kind == TopicKind::SwarmState {
            let (h, raw, _) = decode_slice_cdr::<AgentState, SwarmHeader>(&m.data)
                .ok_or_else(|| bad(topic, "[AgentState] + SwarmHeader"))?;
            let states: Vec<AgentState> = raw
                .chunks_exact(std::mem::size_of::<AgentState>())
                .filter_map(from_bytes::<AgentState>)
                .collect();
            for st in &states {
                let i = st.vehicle as usize;
                let Some(v) = vehicles.get_mut(i) else {
                    continue;
                };
                v.min_clearance = v.min_clearance.min(st.clearance);
                colliding_seen[i] |= st.status & STATUS_COLLIDING != 0;
                let goal = s.vehicles[i].goal;
                v.final_goal_distance = dist(&st.position, &goal);
                if let Some(lp) = last_pos[i] {
                    v.path_length += dist(&st.position, &lp);
                }
                last_pos[i] = Some(st.position);
            }
            if let Some(acc) = &mut swarm {
                acc.frame(h.header.stamp_ns as f64 * 1e-9, &states);
            }
        } else if kind == TopicKind::Events {
            let e = decode_cdr::<Event>(&m.data).ok_or_else(|| bad(topic, "Event"))?;
            let i = e.header.vehicle as usize;
            match e.kind {
                event_kind::GOAL_REACHED => {
                    if let Some(v) = vehicles.get_mut(i) {
                        v.goal_reached_s.get_or_insert(e.value);
                    }
                }
                event_kind::COLLISION => {
                    if let Some(v) = vehicles.get_mut(i) {
                        v.collisions += 1;
                    }
                }
                event_kind::MODE_SWITCH => {
                    if let Some(v) = vehicles.get_mut(i) {
                        v.mode_switches += 1;
                    }
                }
                event_kind::FAULT => {
                    summary
                        .faults
                        .push(format!("{}: {}", e.source_str(), e.text_str()))
                }
                _ => {}
            }
        }
    }
    // A collision event and the colliding status bit describe the same contact.
    for (v, seen) in vehicles.iter_mut().zip(colliding_seen) {
        if seen && v.collisions == 0 {
            v.collisions = 1;
        }
    }
    summary.vehicles = vehicles;
    summary.swarm = swarm.map(SwarmAccumulator::finish);
    Ok(summary)
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Folds the recorded `swarm/state` frames into a [`SwarmSummary`] (also the report's,
/// `report::swarm_data`).
pub(crate) struct SwarmAccumulator {
    r_c: f64,
    d_ij: f64,
    neighbours: Neighbours,
    goal: [f64; 3],
    goal_radius: f64,
    out: SwarmSummary,
    last: Option<Vec<AgentState>>,
}

impl SwarmAccumulator {
    /// For a flocking scenario (else `None`: nothing to judge a swarm by).
    pub(crate) fn new(s: &Scenario) -> Option<Self> {
        let swarm = s.swarm.as_ref()?;
        let setup = aviary_consensus::laws::flocking_setup(s).ok()?;
        Some(SwarmAccumulator {
            r_c: setup.radio.range,
            d_ij: setup.params.d_ij,
            neighbours: setup.params.neighbours,
            goal: swarm.goal,
            goal_radius: swarm.goal_radius,
            out: SwarmSummary {
                frames: 0,
                min_distance: f64::INFINITY,
                min_distance_at_s: 0.0,
                always_connected: true,
                disconnected_at_s: None,
                min_lambda2: None,
                lambda2_frames: 0,
                final_formation_error: 0.0,
                final_velocity_spread: 0.0,
                final_in_goal: 0,
                final_max_goal_distance: 0.0,
            },
            last: None,
        })
    }

    /// One frame; returns its metrics.
    pub(crate) fn frame(&mut self, t: f64, states: &[AgentState]) -> FrameMetrics {
        let m = frame_metrics(states, self.r_c, self.d_ij, self.neighbours);
        let o = &mut self.out;
        if m.min_distance < o.min_distance {
            o.min_distance = m.min_distance;
            o.min_distance_at_s = t;
        }
        if !m.connected && o.always_connected {
            o.always_connected = false;
            o.disconnected_at_s = Some(t);
        }
        let n = states.len();
        let every = if n <= 50 { 1 } else { 10 };
        if n <= 200 && o.frames.is_multiple_of(every) {
            let l2 = algebraic_connectivity(states, self.r_c);
            o.min_lambda2 = Some(o.min_lambda2.map_or(l2, |m| m.min(l2)));
            o.lambda2_frames += 1;
        }
        o.frames += 1;
        o.final_formation_error = m.formation_error;
        o.final_velocity_spread = m.velocity_spread;
        self.last = Some(states.to_vec());
        m
    }

    pub(crate) fn finish(mut self) -> SwarmSummary {
        if let Some(last) = &self.last {
            let d: Vec<f64> = last.iter().map(|s| dist(&s.position, &self.goal)).collect();
            self.out.final_in_goal = d.iter().filter(|d| **d <= self.goal_radius).count();
            self.out.final_max_goal_distance = d.iter().copied().fold(0.0, f64::max);
        }
        self.out
    }
}
