//! Re-simulation (`aviary resim`): re-runs one service — its pure node, the same code
//! the process runs — against the inputs recorded in an MCAP file, and diffs the node's
//! outputs against the recorded ones, frame by frame and field by field.
//!
//! ```text
//! recording ──scenario_toml (+ --set overrides)──▶ StrategyNode<S> / ControlNode
//!     │  planning: /v<i>/state + S's observation     (log-time order)  ──▶ node
//!     │  control:  /v<i>/state + /v<i>/reference                         / ConsensusGroup
//!     │  consensus: swarm/state                      (file order, streamed)
//!     └─ planning: S's command, diagnostic, mode switches, faults
//!        control:  /v<i>/command                               ◀──diff── outputs
//!        consensus: each agent's swarm/beacon, swarm/flocking, swarm/acceleration
//! ```
//!
//! The planning strategy `S` is the scenario's `[strategy] kind`, looked up in the
//! planning registry: `reactive_ch5` (perception → reference) and `reactive_ch4`
//! (obstacles → steering + avoidance state) today, any strategy registered later
//! without a change here as long as its messages are ones resim feeds and compares
//! ([`OutputTopic`]; otherwise a [`ResimError::Unsupported`] names what is missing).
//!
//! A swarm run's agents are driven by the consensus role alone: `--service consensus`
//! re-runs every consensus process of the scenario ([`ConsensusGroup`]) and compares
//! each agent's element of the swarm topics as one output (`swarm_compare`).
//!
//! Outputs are matched by (vehicle, topic, frame); `header.seq` (filled by the bus) is
//! ignored, every other leaf field is compared — bit for bit at `--tolerance 0`. The
//! planner keeps state from its first step on, so a resim always starts at the
//! recording's first frame.
//!
//! ```text
//! resim/
//!   mod.rs              ResimArgs, ResimService, ResimError, resim(): the steps below
//!   overrides.rs        --set KEY=VALUE on the scenario text
//!   inputs.rs           the messages fed (Input) and the outputs compared (OutputTopic)
//!   wiring.rs           which recorded channels feed a resim, which carry its outputs
//!   recorded.rs         the recording's inputs and outputs (through crate::recording)
//!   replayed_node.rs    ReplayNode: a pure node run over the inputs in playing order;
//!                       the control node
//!   strategy_replay.rs  StrategyReplay<S>: the planning node of any Strategy
//!   compare.rs          outputs matched by (vehicle, topic, frame) and diffed (Tally)
//!   swarm_compare.rs    the consensus resim, streamed: frames compared once whole
//!   field_diff.rs       leaf-by-leaf diff of two messages from their schema
//!   report.rs           ResimReport, Divergence, TopicStats and the printed report
//! ```

use std::fmt;
use std::path::PathBuf;

use aviary_control::node::ControlNodeError;
use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_planning::node::{PlanningNodeError, PlanningStepError};
use aviary_planning::strategies::{self, StrategyVisitor};
use aviary_planning::Strategy;

mod compare;
mod field_diff;
mod inputs;
mod overrides;
mod recorded;
mod replayed_node;
mod report;
mod strategy_replay;
mod swarm_compare;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_ch4;
#[cfg(test)]
mod tests_swarm;
mod wiring;

pub use field_diff::{diff_fields, FieldDiff, FieldValue};
pub use inputs::OutputTopic;
pub use overrides::{apply_overrides, OverrideError, SetOverride};
pub use report::{Divergence, DivergenceKind, ResimReport, TopicStats};

use crate::consensus_group::{ConsensusGroup, ConsensusGroupError};
use crate::recording::{RecordingFile, RUN_METADATA};
use compare::Comparison;
use replayed_node::{ControlReplay, ReplayNode};
use strategy_replay::StrategyReplay;

/// Key of the recorded scenario text in [`RUN_METADATA`].
const SCENARIO_KEY: &str = "scenario_toml";

/// The service a resim re-runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
#[non_exhaustive]
pub enum ResimService {
    /// The planning role of the scenario's strategy: state + its observation → its
    /// command, diagnostics and events (`reactive_ch5`: perception → reference;
    /// `reactive_ch4`: obstacles → steering + avoidance state).
    Planning,
    /// The tracking controller: state + reference → attitude-thrust command.
    Control,
    /// Every consensus process of a swarm run: `swarm/state` → each agent's beacon,
    /// law record (`swarm/flocking`) and `(a, α)` (`swarm/acceleration`).
    Consensus,
}

impl fmt::Display for ResimService {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ResimService::Planning => "planning",
            ResimService::Control => "control",
            ResimService::Consensus => "consensus",
        })
    }
}

/// `aviary resim`: re-run one service against a recording's inputs and diff its
/// outputs with the recorded ones.
#[derive(Debug, Clone, clap::Args)]
pub struct ResimArgs {
    /// MCAP recording of an `aviary run`.
    pub file: PathBuf,
    /// Service to re-run.
    #[arg(long, value_enum)]
    pub service: ResimService,
    /// Override a scenario parameter: a TOML dotted path and a TOML value (repeatable),
    /// e.g. `strategy.V_bar=1.2`, `control.C1=[1,1,2]`, `vehicles.0.goal=[0,8,2]`; key
    /// case is matched loosely (`strategy.v_bar`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<SetOverride>,
    /// Use this scenario file instead of the recorded one (overrides apply on top).
    #[arg(long, value_name = "PATH")]
    pub scenario: Option<PathBuf>,
    /// Largest absolute difference of a float field still counted as equal; 0 (default)
    /// asks for bit equality.
    #[arg(long, default_value_t = 0.0, value_name = "X")]
    pub tolerance: f64,
    /// Number of divergent outputs listed in the report.
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub max_report: usize,
}

impl ResimArgs {
    /// Exact comparison of `service` against `file`, no overrides.
    pub fn new(file: impl Into<PathBuf>, service: ResimService) -> Self {
        ResimArgs {
            file: file.into(),
            service,
            set: Vec::new(),
            scenario: None,
            tolerance: 0.0,
            max_report: 10,
        }
    }
}

/// Why a resim could not run (all of them bad input: exit code 2).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ResimError {
    #[error("cannot read recording {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("recording {path} is not a readable MCAP file: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error(
        "recording {path} has no `{RUN_METADATA}` metadata with a `{SCENARIO_KEY}` \
         (not an Aviary recording?)"
    )]
    NoScenario { path: PathBuf },
    #[error("cannot read scenario {path}: {source}")]
    ReadScenario {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Scenario(#[source] ScenarioError),
    #[error(transparent)]
    Override(#[from] OverrideError),
    #[error("--tolerance {0}: must be a finite number >= 0")]
    Tolerance(f64),
    #[error(
        "recording {path}: channel `{channel}` has no `{key}` metadata (not an Aviary recording?)"
    )]
    NoChannelMetadata {
        path: PathBuf,
        channel: String,
        key: &'static str,
    },
    #[error("recording {path}: channel `{channel}` carries `{recorded}`, expected `{expected}`")]
    TypeMismatch {
        path: PathBuf,
        channel: String,
        recorded: String,
        expected: &'static str,
    },
    #[error(
        "recording {path}: channel `{channel}`: `{type_name}` was recorded with layout hash \
         {recorded}, this build's `{type_name}` has {current}: the message changed since the \
         recording (resim it with the build that recorded it)"
    )]
    LayoutMismatch {
        path: PathBuf,
        channel: String,
        type_name: &'static str,
        recorded: String,
        current: String,
    },
    #[error(
        "recording {path}: a message on `{channel}` does not decode as `{type_name}` ({len} bytes)"
    )]
    Decode {
        path: PathBuf,
        channel: String,
        type_name: &'static str,
        len: usize,
    },
    #[error("recording {path}: channel `{channel}` is for vehicle {vehicle}, the scenario has {vehicles} vehicle(s)")]
    NoSuchVehicle {
        path: PathBuf,
        channel: String,
        vehicle: usize,
        vehicles: usize,
    },
    #[error("recording {path} has no messages on `{channel}`: nothing to feed the {service} node")]
    NoInputs {
        path: PathBuf,
        channel: String,
        service: ResimService,
    },
    #[error("planning node: {0}")]
    PlanningNode(#[from] PlanningNodeError),
    #[error("planning step: {0}")]
    PlanningStep(#[from] PlanningStepError),
    #[error("planning step ({strategy}): {source}")]
    StrategyStep {
        strategy: &'static str,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error("planning strategy `{strategy}`: resim cannot {what}")]
    Unsupported { strategy: String, what: String },
    #[error("control node: {0}")]
    ControlNode(#[from] ControlNodeError),
    #[error("control step: {0}")]
    ControlStep(#[from] aviary_control::node::UnknownVehicle),
    #[error(
        "the scenario is a swarm run ({agents} agents): its agents are driven by the consensus \
         role, resim it with `--service consensus`"
    )]
    SwarmRun { agents: usize },
    #[error("recording {path}: `{channel}` at frame {frame}: {detail}")]
    SwarmSlice {
        path: PathBuf,
        channel: String,
        frame: u64,
        detail: String,
    },
    #[error(
        "recording {path}: `{channel}` has an element of frame {frame} written after that \
         frame was compared (later than the recorder's lag bound allows)"
    )]
    LateOutput {
        path: PathBuf,
        channel: String,
        frame: u64,
    },
    #[error(transparent)]
    Consensus(#[from] ConsensusGroupError),
}

/// Re-runs `args.service` against the recording `args.file` and compares its outputs
/// with the recorded ones (see the module doc).
pub fn resim(args: &ResimArgs) -> Result<ResimReport, ResimError> {
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        return Err(ResimError::Tolerance(args.tolerance));
    }
    let file = recorded::open(&args.file)?;
    let path = file.path.as_path();
    if file.is_partial() {
        eprintln!("aviary resim: {}", crate::recording::partial_warning(path));
    }
    let (text, origin) = match &args.scenario {
        Some(p) => (
            std::fs::read_to_string(p).map_err(|source| ResimError::ReadScenario {
                path: p.clone(),
                source,
            })?,
            p.display().to_string(),
        ),
        None => (
            file.meta
                .get(SCENARIO_KEY)
                .filter(|t| !t.trim().is_empty())
                .cloned()
                .ok_or_else(|| ResimError::NoScenario {
                    path: path.to_path_buf(),
                })?,
            format!("{} (recorded scenario)", path.display()),
        ),
    };
    let scenario = apply_overrides(&text, &origin, &args.set)?;
    if scenario.is_swarm() && args.service != ResimService::Consensus {
        return Err(ResimError::SwarmRun {
            agents: scenario.vehicles.len(),
        });
    }
    let session = Session {
        args,
        file: &file,
        scenario: &scenario,
        origin,
    };
    match args.service {
        ResimService::Planning => {
            strategies::visit(&scenario, session).map_err(PlanningNodeError::from)?
        }
        ResimService::Control => session.run(ControlReplay::new(&scenario)?),
        ResimService::Consensus => session.run_consensus(ConsensusGroup::new(&scenario)?),
    }
}

/// One resim once its scenario is known; [`Session::run`] does the rest with the node.
struct Session<'a> {
    args: &'a ResimArgs,
    file: &'a RecordingFile,
    scenario: &'a Scenario,
    origin: String,
}

/// Planning: the node of the scenario's strategy type.
impl StrategyVisitor for Session<'_> {
    type Output = Result<ResimReport, ResimError>;

    fn visit<S: Strategy>(self) -> Self::Output {
        let node = StrategyReplay::<S>::new(self.scenario)?;
        self.run(node)
    }
}

impl Session<'_> {
    /// Streams the recording through the consensus processes and compares
    /// (`swarm_compare`).
    fn run_consensus(self, mut group: ConsensusGroup) -> Result<ResimReport, ResimError> {
        let sc = self.scenario;
        // The recorder's lag bound and a few consensus steps, in frames.
        let window = sc.lockstep.max_lag_frames + 4 * sc.period_frames(sc.rates.planning_hz) + 64;
        let args = self.args;
        let s = swarm_compare::compare_swarm(
            self.file,
            &mut group,
            window,
            args.tolerance,
            args.max_report,
        )?;
        let processes = group.processes();
        Ok(self.report(
            Some(format!(
                "{}, {processes} consensus process(es)",
                sc.strategy.kind
            )),
            s.inputs,
            s.comparison,
        ))
    }

    /// Reads what `node` is fed and compares, runs it, compares.
    fn run<N: ReplayNode>(self, mut node: N) -> Result<ResimReport, ResimError> {
        let (args, file) = (self.args, self.file);
        let vehicles = self.scenario.vehicles.len();
        let recorded = recorded::read_recorded(file, args.service, node.wiring(), vehicles)?;
        let produced = replayed_node::run_node(&mut node, &recorded.inputs)?;
        let c = compare::compare(
            node.wiring(),
            vehicles,
            &recorded,
            &produced,
            args.tolerance,
            args.max_report,
        );
        let strategy =
            (args.service == ResimService::Planning).then(|| self.scenario.strategy.kind.clone());
        Ok(self.report(strategy, recorded.inputs.len() as u64, c))
    }

    /// The report of a comparison `c` of `inputs` messages fed.
    fn report(self, strategy: Option<String>, inputs: u64, c: Comparison) -> ResimReport {
        let (args, file) = (self.args, self.file);
        ResimReport {
            file: file.path.clone(),
            service: args.service,
            strategy,
            run: file.meta.get("run").cloned(),
            seed: file.meta.get("seed").cloned(),
            scenario_origin: self.origin,
            overrides: args.set.iter().map(|o| o.to_string()).collect(),
            tolerance: args.tolerance,
            inputs,
            frames_compared: c.frames_compared,
            topics: c.topics,
            divergent_outputs: c.divergent_outputs,
            first_per_vehicle: c.first_per_vehicle,
            divergences: c.divergences,
        }
    }
}
