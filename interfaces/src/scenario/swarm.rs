//! Swarm scenarios: `[swarm]` generates the agents (`n` vehicles drawn from the seed in
//! a start box) and `[consensus]` says how the consensus role hosts them and what
//! their radio does. Every agent of a swarm run is a swarm agent: it has the
//! `swarm/…` topics instead of the per-vehicle state, cloud and perception topics.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::section::KindTable;
use super::types::{CameraConfig, Preset, Scenario, VehicleConfig};
use super::Key;

/// Most agents a swarm run may have (the slices are sized for it; issue 12 bounds
/// the resources a run may use).
pub const MAX_AGENTS: u32 = 4096;

/// `[swarm]`: the agents of a swarm run, generated from the scenario's seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SwarmConfig {
    /// Number of agents `n`, 1–4096.
    pub count: u32,
    /// Corner of the start box (world ENU [m]) with the smallest coordinates.
    pub start_min: [f64; 3],
    /// Opposite corner of the start box.
    pub start_max: [f64; 3],
    /// Agents are drawn uniformly in the box, each at least this far from those
    /// drawn before it (rejection sampling) [m]. Must exceed the safety margin the
    /// law keeps. Default 2.
    #[serde(default = "default_separation")]
    pub min_separation: f64,
    /// Centre `q_G` of the goal region `G` (a ball), world ENU [m].
    pub goal: [f64; 3],
    /// Radius `R_G` of the goal region [m]: an agent is in `G` within it.
    pub goal_radius: f64,
    /// Range of each agent's proximity sensor [m]: the closest obstacle point within
    /// it is the agent's `q*` (thesis ch8: the closest point on the nearest
    /// obstacle's boundary, sensed onboard). Default 10 m, above the thesis's
    /// critical distance `C = 5.5 m`.
    #[serde(default = "default_proximity")]
    pub proximity_range: f64,
    /// The model of every agent (`kind` in the sim's registry and its parameters).
    #[serde(default = "default_agent_model")]
    pub model: KindTable,
}

fn default_separation() -> f64 {
    2.0
}

fn default_proximity() -> f64 {
    10.0
}

fn default_agent_model() -> KindTable {
    KindTable::of(crate::vehicles::NONHOLONOMIC_ACCEL)
}

/// `[consensus]`: how the consensus role runs the agents. Its presence makes the run a
/// swarm run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ConsensusConfig {
    /// Agents hosted per consensus process (contiguous index ranges; the last
    /// process takes the remainder). Absent: every agent in one process; 1: one
    /// process per agent. The algorithms never see the grouping: the recorded
    /// outcome is the same for any value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agents_per_process: Option<u32>,
    /// The radio model (range `r_c`, loss, delay), owned and validated by the
    /// consensus crate.
    #[serde(default)]
    #[schemars(with = "std::collections::BTreeMap<String, serde_json::Value>")]
    pub radio: toml::Table,
}

/// Most consensus processes a run may start. Each is an OS process with its own
/// iceoryx2 node (about 10 MB resident); on a machine with a few cores more processes
/// than that only add wake-ups. Their ready-event ids are
/// [`crate::roles::GROUP_ID_BASE`] + the process index, below iceoryx2's default
/// largest event id (255).
pub const MAX_CONSENSUS_PROCESSES: usize = 64;

/// Path of the `[consensus.radio]` table.
pub const RADIO_PATH: [Key; 2] = [Key::Name("consensus"), Key::Name("radio")];

impl Scenario {
    /// Whether this is a swarm run (a `[consensus]` section).
    pub fn is_swarm(&self) -> bool {
        self.consensus.is_some()
    }

    /// The agent ranges `(first, count)` of the consensus processes, in order (empty
    /// without `[consensus]`).
    pub fn consensus_groups(&self) -> Vec<(u32, u32)> {
        let Some(c) = &self.consensus else {
            return Vec::new();
        };
        let n = self.vehicles.len() as u32;
        let per = c.agents_per_process.unwrap_or(n).clamp(1, n.max(1));
        (0..n)
            .step_by(per as usize)
            .map(|first| (first, per.min(n - first)))
            .collect()
    }

    /// Where vehicle `v`'s model table is in the scenario file: `vehicles[v].model`,
    /// or `swarm.model` for generated agents.
    pub fn model_path(&self, v: usize) -> Vec<Key> {
        if self.swarm.is_some() {
            vec![Key::Name("swarm"), Key::Name("model")]
        } else {
            vec![Key::Name("vehicles"), Key::Index(v), Key::Name("model")]
        }
    }

    /// Range of the agents' proximity sensor (`swarm.proximity_range`; 0 without
    /// `[swarm]`).
    pub fn proximity_range(&self) -> f64 {
        self.swarm.as_ref().map_or(0.0, |s| s.proximity_range)
    }

    /// The goal region's radius of vehicle `v`: `swarm.goal_radius` for agents, else
    /// `success.goal_tolerance`.
    pub fn goal_tolerance(&self, _v: usize) -> f64 {
        self.swarm
            .as_ref()
            .map_or(self.success.goal_tolerance, |s| s.goal_radius)
    }
}

/// Why the agents could not be generated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SwarmError {
    pub field: &'static str,
    pub message: String,
}

impl SwarmConfig {
    /// Checks the ranges (before generating).
    pub fn check(&self) -> Result<(), SwarmError> {
        let bad = |field, message: String| Err(SwarmError { field, message });
        if self.count == 0 || self.count > MAX_AGENTS {
            return bad("count", format!("{} must be in 1–{MAX_AGENTS}", self.count));
        }
        let finite = |v: &[f64; 3]| {
            v.iter()
                .all(|x| x.is_finite() && x.abs() <= super::MAX_COORDINATE_M)
        };
        if !finite(&self.start_min) {
            return bad(
                "start_min",
                format!("{:?} must be finite, |x| ≤ 1e6 m", self.start_min),
            );
        }
        if !finite(&self.start_max) {
            return bad(
                "start_max",
                format!("{:?} must be finite, |x| ≤ 1e6 m", self.start_max),
            );
        }
        if (0..3).any(|k| self.start_max[k] < self.start_min[k]) {
            return bad(
                "start_max",
                format!(
                    "{:?} must not be below start_min {:?}",
                    self.start_max, self.start_min
                ),
            );
        }
        if !finite(&self.goal) {
            return bad(
                "goal",
                format!("{:?} must be finite, |x| ≤ 1e6 m", self.goal),
            );
        }
        if !(self.goal_radius.is_finite() && self.goal_radius > 0.0 && self.goal_radius <= 1e5) {
            return bad(
                "goal_radius",
                format!("{} must be in (0, 1e5] m", self.goal_radius),
            );
        }
        if !(self.min_separation.is_finite()
            && self.min_separation >= 0.0
            && self.min_separation <= 1e4)
        {
            return bad(
                "min_separation",
                format!("{} must be in [0, 1e4] m", self.min_separation),
            );
        }
        if !(self.proximity_range.is_finite()
            && self.proximity_range > 0.0
            && self.proximity_range <= 1e4)
        {
            return bad(
                "proximity_range",
                format!("{} must be in (0, 1e4] m", self.proximity_range),
            );
        }
        Ok(())
    }

    /// The agents, drawn from `seed`: positions uniform in the start box, each at
    /// least `min_separation` from the earlier ones (up to 1000 draws per agent),
    /// headings uniform in [−180°, 180°), at rest. Names `a0`, `a1`, …
    pub fn generate(&self, seed: u64) -> Result<Vec<VehicleConfig>, SwarmError> {
        self.check()?;
        // splitmix64: a small, well-known counter-based generator, so the draws
        // depend on the seed only (not on a library's stream layout).
        let mut state = seed ^ 0x5157_4152_4d00_0000;
        let mut next = move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut starts: Vec<[f64; 3]> = Vec::with_capacity(self.count as usize);
        let sep2 = self.min_separation * self.min_separation;
        let mut agents = Vec::with_capacity(self.count as usize);
        for i in 0..self.count {
            let mut placed = None;
            for _ in 0..1000 {
                let p: [f64; 3] = std::array::from_fn(|k| {
                    self.start_min[k] + next() * (self.start_max[k] - self.start_min[k])
                });
                let clear = starts
                    .iter()
                    .all(|q| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>() >= sep2);
                if clear {
                    placed = Some(p);
                    break;
                }
            }
            let Some(start) = placed else {
                return Err(SwarmError {
                    field: "count",
                    message: format!(
                        "cannot place agent {i} of {} at least min_separation = {} m apart in the start box: enlarge it or lower count",
                        self.count, self.min_separation
                    ),
                });
            };
            starts.push(start);
            let yaw = -180.0 + 360.0 * next();
            agents.push(VehicleConfig {
                name: format!("a{i}"),
                model: self.model.clone(),
                preset: Preset::Research1kg,
                start,
                start_yaw_deg: yaw,
                goal: self.goal,
                i_t: None,
                camera: CameraConfig::default(),
                sensors: Vec::new(),
            });
        }
        Ok(agents)
    }
}
