//! What a report plots, read from a recording in one streaming pass: per vehicle the
//! series of its state, perception, reference, avoidance state and events (nothing
//! else is kept: clouds and commands are counted, not stored), for a swarm run the
//! per-frame scalars and sampled paths of `swarm/state` ([`super::swarm_data`]), the
//! run's last `RunStats`, and the run summary with the scenario's success criteria.

use std::collections::BTreeMap;
use std::path::Path;

use aviary_interfaces::msgs::{
    event_kind, AgentState, AvoidanceState, Event, Perception, RunStats, State, SwarmHeader,
    TrajectoryReference, STATUS_COLLIDING,
};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::TopicKind;
use indicatif::{ProgressBar, ProgressStyle};

use super::swarm_data::{SwarmData, SwarmPass};
use super::ReportError;
use crate::recording::{RecordingFile, RecordingOpenError};
use crate::summary::{RunSummary, VehicleSummary};

/// One `State` [s, m, m/s, rad/s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSample {
    pub t: f64,
    pub position: [f64; 3],
    pub speed: f64,
    /// ‖Ω‖, body angular velocity.
    pub omega: f64,
    /// True distance to the nearest obstacle surface (+inf: none).
    pub clearance: f64,
}

/// One `TrajectoryReference`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSample {
    pub t: f64,
    pub position: [f64; 3],
    pub mode: u32,
}

/// One mode-switch event [s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeSwitch {
    pub t: f64,
    pub from: u32,
    pub to: u32,
}

/// Everything kept of one vehicle.
#[derive(Debug, Clone, Default)]
pub struct VehicleData {
    pub name: String,
    pub start: [f64; 3],
    pub goal: [f64; 3],
    pub states: Vec<StateSample>,
    /// `(t, d)`: sensed distance (+inf / NaN: nothing seen).
    pub perception: Vec<(f64, f64)>,
    pub references: Vec<ReferenceSample>,
    /// `(t, mode, d)` of the ch4 law's `AvoidanceState` (`d` it used; +inf: none).
    pub avoidance: Vec<(f64, u32, f64)>,
    pub mode_switches: Vec<ModeSwitch>,
    /// The recording has a reference channel for this vehicle.
    pub has_reference: bool,
}

impl VehicleData {
    /// The last state at or before `t` (the first one before the first state).
    pub fn state_at(&self, t: f64) -> Option<&StateSample> {
        let k = self.states.partition_point(|s| s.t <= t);
        self.states.get(k.saturating_sub(1))
    }
}

/// The strategy's thresholds that figures draw as lines (`None`: the strategy has no
/// such parameter).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Thresholds {
    /// `d₀` [m].
    pub d0: Option<f64>,
    /// `C` [m].
    pub c: Option<f64>,
    /// `d_safe` [m] (`[success] min_clearance`).
    pub d_safe: f64,
    /// `V̄` [m/s].
    pub v_bar: Option<f64>,
    /// Bound on the turn rate [1/s] with its symbol (`Ω_max`, `ū`).
    pub rate_bound: Option<(f64, &'static str)>,
}

impl Thresholds {
    /// The thresholds of the scenario's strategy, parsed as the planning process does.
    pub fn of(scenario: &Scenario) -> Thresholds {
        use aviary_planning::strategies::{ch4_params, ch5_params, REACTIVE_CH4, REACTIVE_CH5};
        let mut t = Thresholds {
            d_safe: scenario.success.min_clearance,
            ..Thresholds::default()
        };
        match scenario.strategy.kind.as_str() {
            REACTIVE_CH5 => {
                if let Ok(p) = ch5_params(scenario) {
                    t.d0 = Some(p.d0);
                    t.c = Some(p.c);
                    t.v_bar = Some(p.v_bar);
                    t.rate_bound = Some((p.omega_max, "Ω_max"));
                }
            }
            REACTIVE_CH4 => {
                if let Ok(p) = ch4_params(scenario) {
                    t.d0 = Some(p.d0);
                    t.c = Some(p.c);
                    t.v_bar = Some(p.v_bar);
                    t.rate_bound = Some((p.u_bar, "ū"));
                }
            }
            _ => {}
        }
        t
    }
}

/// A recording, read for a report.
#[derive(Debug)]
pub struct RunData {
    /// The `aviary.run` metadata.
    pub meta: BTreeMap<String, String>,
    pub scenario: Scenario,
    pub thresholds: Thresholds,
    pub vehicles: Vec<VehicleData>,
    /// Swarm runs (a `[swarm]`): what the swarm figures draw; `vehicles` then has no
    /// per-vehicle series (the agents' states are in `swarm/state`).
    pub swarm: Option<SwarmData>,
    pub summary: RunSummary,
    /// Sim time of the last message [s].
    pub end_s: f64,
}

impl RunData {
    /// A swarm run (`[consensus]` or `[swarm]`): the per-vehicle figures do not apply.
    pub fn is_swarm(&self) -> bool {
        self.scenario.is_swarm() || self.swarm.is_some()
    }
}

impl RunData {
    /// Streams the recording at `path`; `progress` shows a bar on a terminal.
    pub fn load(path: &Path, progress: bool) -> Result<RunData, ReportError> {
        let p = path.display().to_string();
        let file = RecordingFile::open(path).map_err(|e| match e {
            RecordingOpenError::NoMetadata { .. } => ReportError::NotAviary { path: p.clone() },
            other => ReportError::Open {
                message: other.to_string(),
            },
        })?;
        if file.is_partial() {
            eprintln!("aviary report: {}", crate::recording::partial_warning(path));
        }
        let text = file.meta.get("scenario_toml").cloned().unwrap_or_default();
        let scenario = Scenario::from_toml_str(&text, &format!("{p} (recorded scenario)"))
            .map_err(|e| ReportError::Scenario {
                path: p.clone(),
                message: e.to_string(),
            })?;
        let total = mcap::Summary::read(file.bytes())
            .ok()
            .flatten()
            .and_then(|s| s.stats.map(|st| st.message_count));
        let bar = if progress {
            ProgressBar::new(total.unwrap_or(0))
        } else {
            ProgressBar::hidden()
        };
        if let Ok(style) =
            ProgressStyle::with_template("reading {bar:40} {pos}/{len} messages ({elapsed})")
        {
            bar.set_style(style);
        }

        let mut acc = Accumulator::new(&scenario);
        let damaged = |e: mcap::McapError| ReportError::Damaged {
            path: p.clone(),
            message: e.to_string(),
        };
        let mut n = 0u64;
        for m in file.messages().map_err(damaged)? {
            let m = m.map_err(damaged)?;
            n += 1;
            if n.is_multiple_of(4096) {
                bar.set_position(n);
            }
            acc.add(&m).map_err(|message| ReportError::Channel {
                path: p.clone(),
                message,
            })?;
        }
        bar.finish_and_clear();
        let thresholds = Thresholds::of(&scenario);
        Ok(acc.finish(file.meta.clone(), scenario, thresholds))
    }
}

/// The one pass over the messages.
struct Accumulator {
    vehicles: Vec<VehicleData>,
    summary: RunSummary,
    /// Per vehicle: collision status seen, last position.
    colliding: Vec<bool>,
    last_pos: Vec<Option<[f64; 3]>>,
    /// Channel ids already checked against this build's layouts.
    checked: BTreeMap<u16, bool>,
    swarm: Option<SwarmPass>,
    end_s: f64,
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]])
}

impl Accumulator {
    fn new(s: &Scenario) -> Accumulator {
        let n = s.vehicles.len();
        Accumulator {
            vehicles: s
                .vehicles
                .iter()
                .map(|v| VehicleData {
                    name: v.name.clone(),
                    start: v.start,
                    goal: v.goal,
                    ..VehicleData::default()
                })
                .collect(),
            summary: RunSummary {
                swarm: None,
                vehicles: s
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
                    .collect(),
                channel_counts: BTreeMap::new(),
                stats: None,
                consensus: BTreeMap::new(),
                recorder: None,
                faults: Vec::new(),
            },
            colliding: vec![false; n],
            last_pos: vec![None; n],
            checked: BTreeMap::new(),
            swarm: SwarmPass::new(s),
            end_s: 0.0,
        }
    }

    /// One message; `Err`: its channel does not carry this build's type.
    fn add(&mut self, m: &crate::recording::ChannelMessage<'_>) -> Result<(), String> {
        let ch = &m.channel;
        if let Some(c) = self.summary.channel_counts.get_mut(&ch.name) {
            *c += 1;
        } else {
            self.summary.channel_counts.insert(ch.name.clone(), 1);
        }
        let t = m.log_time as f64 * 1e-9;
        self.end_s = self.end_s.max(t);
        let Some(spec) = ch.spec else { return Ok(()) };
        let kind = spec.kind;
        if !matches!(
            kind,
            TopicKind::State
                | TopicKind::Perception
                | TopicKind::Reference
                | TopicKind::Avoidance
                | TopicKind::Events
                | TopicKind::Stats
                | TopicKind::SwarmState
        ) {
            return Ok(());
        }
        if !self.checked.contains_key(&ch.id) {
            ch.check().map_err(|e| e.to_string())?;
            if kind == TopicKind::Reference {
                if let Some(v) = ch.vehicle.and_then(|v| self.vehicles.get_mut(v as usize)) {
                    v.has_reference = true;
                }
            }
            self.checked.insert(ch.id, true);
        }
        let i = ch.vehicle.map(|v| v as usize);
        let bad = |e: crate::recording::MessageDecodeError| e.to_string();
        match kind {
            TopicKind::Stats => self.summary.stats = Some(m.decode::<RunStats>().map_err(bad)?),
            TopicKind::State => {
                let st = m.decode::<State>().map_err(bad)?;
                let Some(i) = i.filter(|i| *i < self.vehicles.len()) else {
                    return Ok(());
                };
                let v = &mut self.vehicles[i];
                v.states.push(StateSample {
                    t,
                    position: st.position,
                    speed: norm(st.velocity),
                    omega: norm(st.angular_velocity),
                    clearance: st.clearance,
                });
                let s = &mut self.summary.vehicles[i];
                s.min_clearance = s.min_clearance.min(st.clearance);
                self.colliding[i] |= st.status & STATUS_COLLIDING != 0;
                s.final_goal_distance = dist(st.position, v.goal);
                if let Some(lp) = self.last_pos[i] {
                    s.path_length += dist(st.position, lp);
                }
                self.last_pos[i] = Some(st.position);
            }
            TopicKind::Perception => {
                let pc = m.decode::<Perception>().map_err(bad)?;
                if let Some(v) = i.and_then(|i| self.vehicles.get_mut(i)) {
                    let d = if pc.obstacle_seen != 0 {
                        pc.distance
                    } else {
                        f64::INFINITY
                    };
                    v.perception.push((t, d));
                }
            }
            TopicKind::Reference => {
                let r = m.decode::<TrajectoryReference>().map_err(bad)?;
                if let Some(v) = i.and_then(|i| self.vehicles.get_mut(i)) {
                    v.references.push(ReferenceSample {
                        t,
                        position: r.position,
                        mode: r.mode,
                    });
                }
            }
            TopicKind::Avoidance => {
                let a = m.decode::<AvoidanceState>().map_err(bad)?;
                if let Some(v) = i.and_then(|i| self.vehicles.get_mut(i)) {
                    v.avoidance.push((t, a.mode, a.distance));
                }
            }
            TopicKind::Events => self.event(t, &m.decode::<Event>().map_err(bad)?),
            TopicKind::SwarmState => self.swarm_frame(&ch.name, &m.data)?,
            _ => {}
        }
        Ok(())
    }

    /// One `swarm/state` message: the joined slice of every agent's state. The
    /// per-agent outcome follows `summary::summarize`.
    fn swarm_frame(&mut self, channel: &str, data: &[u8]) -> Result<(), String> {
        let bad =
            || format!("a message on `{channel}` does not decode as [AgentState] + SwarmHeader");
        let (h, raw, n) =
            aviary_recorder::decode_slice_cdr::<AgentState, SwarmHeader>(data).ok_or_else(bad)?;
        let states = raw
            .chunks_exact(std::mem::size_of::<AgentState>())
            .map(aviary_interfaces::zero_copy::from_bytes::<AgentState>)
            .collect::<Option<Vec<AgentState>>>()
            .filter(|s| s.len() == n)
            .ok_or_else(bad)?;
        for st in &states {
            let i = st.vehicle as usize;
            let (Some(s), Some(v)) = (self.summary.vehicles.get_mut(i), self.vehicles.get(i))
            else {
                continue;
            };
            s.min_clearance = s.min_clearance.min(st.clearance);
            self.colliding[i] |= st.status & STATUS_COLLIDING != 0;
            s.final_goal_distance = dist(st.position, v.goal);
            if let Some(lp) = self.last_pos[i] {
                s.path_length += dist(st.position, lp);
            }
            self.last_pos[i] = Some(st.position);
        }
        if let Some(w) = &mut self.swarm {
            w.frame(h.header.stamp_ns as f64 * 1e-9, &states);
        }
        Ok(())
    }

    fn event(&mut self, t: f64, e: &Event) {
        let i = e.header.vehicle as usize;
        match e.kind {
            event_kind::GOAL_REACHED => {
                if let Some(v) = self.summary.vehicles.get_mut(i) {
                    v.goal_reached_s.get_or_insert(e.value);
                }
            }
            event_kind::COLLISION => {
                if let Some(v) = self.summary.vehicles.get_mut(i) {
                    v.collisions += 1;
                }
            }
            event_kind::MODE_SWITCH => {
                if let (Some(s), Some(v)) =
                    (self.summary.vehicles.get_mut(i), self.vehicles.get_mut(i))
                {
                    s.mode_switches += 1;
                    v.mode_switches.push(ModeSwitch {
                        t,
                        from: e.value as u32,
                        to: e.code,
                    });
                }
            }
            event_kind::FAULT => {
                self.summary
                    .faults
                    .push(format!("{}: {}", e.source_str(), e.text_str()))
            }
            _ => {}
        }
    }

    fn finish(
        mut self,
        meta: BTreeMap<String, String>,
        scenario: Scenario,
        thresholds: Thresholds,
    ) -> RunData {
        // A collision event and the colliding status bit describe the same contact (as
        // `summary::summarize` counts them).
        for (v, seen) in self.summary.vehicles.iter_mut().zip(&self.colliding) {
            if *seen && v.collisions == 0 {
                v.collisions = 1;
            }
        }
        // Recorded in playing order per channel already; sort defensively (NaN-safe) so
        // the time lookups' binary searches hold.
        for v in &mut self.vehicles {
            v.states.sort_by(|a, b| a.t.total_cmp(&b.t));
            v.references.sort_by(|a, b| a.t.total_cmp(&b.t));
            v.mode_switches.sort_by(|a, b| a.t.total_cmp(&b.t));
        }
        let swarm = self.swarm.map(|w| {
            let (data, summary) = w.finish();
            self.summary.swarm = summary;
            data
        });
        RunData {
            meta,
            scenario,
            thresholds,
            vehicles: self.vehicles,
            swarm,
            summary: self.summary,
            end_s: self.end_s,
        }
    }
}
