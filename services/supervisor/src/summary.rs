//! The run summary, read back from the MCAP recording (so it reports what was
//! recorded), and the scenario's success criteria evaluated on it.

use std::collections::BTreeMap;
use std::path::Path;

use aviary_interfaces::msgs::{event_kind, Event, RunStats, State, STATUS_COLLIDING};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{parse_relative, TopicKind};
use aviary_recorder::decode_cdr;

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

/// Whole-run outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    pub vehicles: Vec<VehicleSummary>,
    /// Messages per channel, every channel of the file (those that recorded nothing
    /// too): Aviary's topics and others (the `/foxglove/...` ones); see
    /// [`aviary_channels`](Self::aviary_channels) and
    /// [`other_channels`](Self::other_channels).
    pub channel_counts: BTreeMap<String, u64>,
    pub stats: Option<RunStats>,
    /// Fault events (non-fatal ones, e.g. rejected commands, included).
    pub faults: Vec<String>,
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
        out
    }
}

/// Reads the summary of a recording of scenario `s`.
pub fn summarize(path: &Path, s: &Scenario) -> Result<RunSummary, SummaryError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| SummaryError::Read {
        path: p.clone(),
        message: e.to_string(),
    })?;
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
        channel_counts: BTreeMap::new(),
        stats: None,
        faults: Vec::new(),
    };
    // Every channel the file declares, so one that recorded nothing (the run-level
    // `/events` of a run without faults) is still counted; a file without a summary
    // section (a killed recorder) counts the channels its messages name.
    if let Ok(Some(s)) = mcap::Summary::read(&bytes) {
        for ch in s.channels.values() {
            summary.channel_counts.entry(ch.topic.clone()).or_default();
        }
    }
    let stream = mcap::MessageStream::new(&bytes).map_err(|e| SummaryError::Read {
        path: p.clone(),
        message: e.to_string(),
    })?;
    let bad = |channel: &str, expected| SummaryError::Decode {
        path: p.clone(),
        channel: channel.to_string(),
        expected,
    };
    for m in stream {
        let m = m.map_err(|e| SummaryError::Read {
            path: p.clone(),
            message: e.to_string(),
        })?;
        let topic = m.channel.topic.as_str();
        *summary.channel_counts.entry(topic.to_string()).or_default() += 1;
        // Only Aviary's own topics are decoded; others (Foxglove's) are counted.
        let Some(kind) = parse_relative(topic).map(|t| t.kind) else {
            continue;
        };
        if kind == TopicKind::Stats {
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
    Ok(summary)
}
