//! Re-simulation (`aviary resim`): re-runs one service — its pure node, the same code
//! the process runs — against the inputs recorded in an MCAP file, and diffs the node's
//! outputs against the recorded ones, frame by frame and field by field.
//!
//! ```text
//! recording ──scenario_toml (+ --set overrides)──▶ PlanningNode / ControlNode
//!     │  /v<i>/state, /v<i>/perception | /v<i>/reference   (log-time order)  ──▶ node
//!     └─ /v<i>/reference + planning mode switches | /v<i>/command  ◀──diff──  outputs
//! ```
//!
//! Outputs are matched by (vehicle, topic, frame); `header.seq` (filled by the bus) is
//! ignored, every other leaf field is compared — bit for bit at `--tolerance 0`. The
//! planner keeps state from its first step on, so a resim always starts at the
//! recording's first frame.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

use aviary_control::node::{ControlNode, ControlNodeError};
use aviary_interfaces::msgs::{
    event_kind, AttitudeThrust, Event, Perception, State, TrajectoryReference,
};
use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_interfaces::schema::{MessageSchema, Schema};
use aviary_interfaces::zero_copy::{as_bytes, PlainOldDataWithoutPadding};
use aviary_planning::node::{PlanningNode, PlanningNodeError, PlanningStepError, EVENT_SOURCE};
use aviary_recorder::decode_cdr;

mod field_diff;
mod overrides;

pub use field_diff::{diff_fields, FieldDiff, FieldValue};
pub use overrides::{apply_overrides, OverrideError, SetOverride};

use crate::recording::RUN_METADATA;

/// Key of the recorded scenario text in [`RUN_METADATA`].
const SCENARIO_KEY: &str = "scenario_toml";
/// Leaf fields never compared: the bus fills them.
const IGNORED_FIELDS: [&str; 1] = ["header.seq"];

/// The service a resim re-runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
#[non_exhaustive]
pub enum ResimService {
    /// The ch5 planner: state + perception → reference (+ mode-switch events).
    Planning,
    /// The tracking controller: state + reference → attitude-thrust command.
    Control,
}

impl fmt::Display for ResimService {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ResimService::Planning => "planning",
            ResimService::Control => "control",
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
    #[error("control node: {0}")]
    ControlNode(#[from] ControlNodeError),
    #[error("control step: {0}")]
    ControlStep(#[from] aviary_control::node::UnknownVehicle),
}

/// An output topic a resim compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum OutputTopic {
    /// `/v<i>/reference` (planning).
    Reference,
    /// `MODE_SWITCH` events from planning on `/v<i>/events`.
    ModeSwitch,
    /// `/v<i>/command` (control).
    Command,
}

impl OutputTopic {
    /// Recording channel of vehicle `v`.
    pub fn channel(self, v: u32) -> String {
        match self {
            OutputTopic::Reference => format!("/v{v}/reference"),
            OutputTopic::ModeSwitch => format!("/v{v}/events"),
            OutputTopic::Command => format!("/v{v}/command"),
        }
    }

    /// Channel plus what of it is compared (for the report).
    pub fn label(self, v: u32) -> String {
        match self {
            OutputTopic::ModeSwitch => format!("/v{v}/events (planning mode switches)"),
            t => t.channel(v),
        }
    }

    fn schema(self) -> &'static MessageSchema {
        match self {
            OutputTopic::Reference => TrajectoryReference::schema(),
            OutputTopic::ModeSwitch => Event::schema(),
            OutputTopic::Command => AttitudeThrust::schema(),
        }
    }
}

/// What went wrong with one output.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DivergenceKind {
    /// Both exist; these leaf fields differ.
    Fields(Vec<FieldDiff>),
    /// Recorded, but the node produced nothing for this frame.
    MissingInResim,
    /// Produced by the node, but not in the recording.
    ExtraInResim,
}

/// One divergent output.
#[derive(Debug, Clone, PartialEq)]
pub struct Divergence {
    pub vehicle: u32,
    pub frame: u64,
    /// Sim time of the frame [ns].
    pub stamp_ns: u64,
    pub topic: OutputTopic,
    pub kind: DivergenceKind,
}

impl Divergence {
    /// Sim time [s].
    pub fn time_s(&self) -> f64 {
        self.stamp_ns as f64 * 1e-9
    }

    fn summary(&self) -> String {
        match &self.kind {
            DivergenceKind::Fields(f) => match f.split_first() {
                Some((first, [])) => first.to_string(),
                Some((first, rest)) => format!("{first} (+{} more field(s))", rest.len()),
                None => "differs".to_string(),
            },
            DivergenceKind::MissingInResim => "recorded, but the resim produced no output".into(),
            DivergenceKind::ExtraInResim => "produced by the resim, not in the recording".into(),
        }
    }
}

/// Counts of one output topic of one vehicle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TopicStats {
    /// Outputs present in both.
    pub compared: u64,
    /// ... of which identical.
    pub identical: u64,
    /// ... of which divergent.
    pub divergent: u64,
    /// Recorded, not produced.
    pub missing: u64,
    /// Produced, not recorded (within the recording's span).
    pub extra: u64,
    /// Produced after the last recorded output of the vehicle (the recording ended
    /// first): not compared.
    pub after_end: u64,
    /// Recorded twice for the same frame (the first one is compared).
    pub duplicates: u64,
}

/// The result of a resim.
#[derive(Debug, Clone, PartialEq)]
pub struct ResimReport {
    pub file: PathBuf,
    pub service: ResimService,
    /// Run name of the recording (its metadata), if present.
    pub run: Option<String>,
    /// Seed of the recorded run (its metadata), if present.
    pub seed: Option<String>,
    /// Where the scenario came from (the recording or `--scenario`).
    pub scenario_origin: String,
    /// Overrides applied (`key=value`).
    pub overrides: Vec<String>,
    pub tolerance: f64,
    /// Input messages fed to the node.
    pub inputs: u64,
    /// Distinct (vehicle, frame) pairs with at least one output compared or unmatched.
    pub frames_compared: u64,
    /// Per (vehicle, topic).
    pub topics: BTreeMap<(u32, OutputTopic), TopicStats>,
    /// Divergent outputs in all (field differences, missing and extra).
    pub divergent_outputs: u64,
    /// The first divergence of each vehicle.
    pub first_per_vehicle: BTreeMap<u32, Divergence>,
    /// The first `max_report` divergences, in (frame, vehicle, topic) order.
    pub divergences: Vec<Divergence>,
}

impl ResimReport {
    /// No output differs, is missing or extra.
    pub fn identical(&self) -> bool {
        self.divergent_outputs == 0
    }

    /// Outputs present in both the recording and the resim.
    pub fn outputs_compared(&self) -> u64 {
        self.topics.values().map(|t| t.compared).sum()
    }

    /// Outputs compared and identical.
    pub fn outputs_identical(&self) -> u64 {
        self.topics.values().map(|t| t.identical).sum()
    }

    /// The earliest divergence (by frame, then vehicle, then topic).
    pub fn first_divergence(&self) -> Option<&Divergence> {
        self.first_per_vehicle
            .values()
            .min_by_key(|d| (d.frame, d.vehicle, d.topic))
    }
}

impl fmt::Display for ResimReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.first_divergence() {
            None => writeln!(
                f,
                "no divergence: {} frames, {} outputs identical",
                self.frames_compared,
                self.outputs_identical()
            )?,
            Some(d) => writeln!(
                f,
                "first divergence at frame {} (t = {:.3} s), vehicle {}, topic {}: {}",
                d.frame,
                d.time_s(),
                d.vehicle,
                d.topic.channel(d.vehicle),
                d.summary()
            )?,
        }
        writeln!(
            f,
            "  {} resim of {}{}: scenario {}, {} input messages, tolerance {}",
            self.service,
            self.file.display(),
            match (&self.run, &self.seed) {
                (Some(r), Some(s)) => format!(" (run `{r}`, seed {s})"),
                (Some(r), None) => format!(" (run `{r}`)"),
                (None, Some(s)) => format!(" (seed {s})"),
                (None, None) => String::new(),
            },
            self.scenario_origin,
            self.inputs,
            if self.tolerance == 0.0 {
                "0 (bit equality)".to_string()
            } else {
                format!("{:e} (max abs difference of float fields)", self.tolerance)
            }
        )?;
        for o in &self.overrides {
            writeln!(f, "  --set {o}")?;
        }
        for ((v, t), s) in &self.topics {
            write!(
                f,
                "  {}: {} compared, {} identical, {} divergent, {} missing, {} extra",
                t.label(*v),
                s.compared,
                s.identical,
                s.divergent,
                s.missing,
                s.extra
            )?;
            if s.after_end > 0 {
                write!(f, ", {} after the recording's end", s.after_end)?;
            }
            if s.duplicates > 0 {
                write!(f, ", {} recorded twice", s.duplicates)?;
            }
            writeln!(f)?;
        }
        if self.identical() {
            return Ok(());
        }
        writeln!(
            f,
            "{} divergent output(s); first of each vehicle and the first {} listed:",
            self.divergent_outputs,
            self.divergences.len()
        )?;
        let listed: BTreeSet<_> = self
            .divergences
            .iter()
            .map(|d| (d.frame, d.vehicle, d.topic))
            .collect();
        let extra_firsts = self
            .first_per_vehicle
            .values()
            .filter(|d| !listed.contains(&(d.frame, d.vehicle, d.topic)));
        for d in extra_firsts.chain(&self.divergences) {
            writeln!(
                f,
                "  frame {} (t = {:.3} s), vehicle {}, {}:",
                d.frame,
                d.time_s(),
                d.vehicle,
                d.topic.label(d.vehicle)
            )?;
            match &d.kind {
                DivergenceKind::Fields(fields) => {
                    for x in fields {
                        writeln!(f, "    {x}")?;
                    }
                }
                _ => writeln!(f, "    {}", d.summary())?,
            }
        }
        Ok(())
    }
}

/// A recorded input, in the order it is fed.
#[derive(Debug, Clone, Copy)]
enum Input {
    State(State),
    Perception(Perception),
    Reference(TrajectoryReference),
}

impl Input {
    /// Causal order within one frame (as the lockstep produces them).
    fn rank(&self) -> u8 {
        match self {
            Input::State(_) => 0,
            Input::Perception(_) => 1,
            Input::Reference(_) => 2,
        }
    }
}

/// A recorded input topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum InputTopic {
    State,
    Perception,
    Reference,
}

/// What a channel is to this resim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Input(InputTopic),
    Output(OutputTopic),
    Ignored,
}

/// One output (recorded or produced): its stamp and raw struct bytes.
#[derive(Debug, Clone)]
struct Output {
    stamp_ns: u64,
    bytes: Vec<u8>,
}

type OutputKey = (u32, OutputTopic, u64);

/// `/v<i>/<leaf>` → `(i, leaf)`.
fn vehicle_channel(topic: &str) -> Option<(usize, &str)> {
    let rest = topic.strip_prefix("/v")?;
    let (digits, leaf) = rest.split_once('/')?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((digits.parse().ok()?, leaf))
}

/// What `leaf` is for `service`, and the message type it must carry.
fn role_of(service: ResimService, leaf: &str) -> (Role, Option<&'static MessageSchema>) {
    use ResimService::*;
    match (service, leaf) {
        (_, "state") => (Role::Input(InputTopic::State), Some(State::schema())),
        (Planning, "perception") => (
            Role::Input(InputTopic::Perception),
            Some(Perception::schema()),
        ),
        (Planning, "reference") => (
            Role::Output(OutputTopic::Reference),
            Some(TrajectoryReference::schema()),
        ),
        (Planning, "events") => (Role::Output(OutputTopic::ModeSwitch), Some(Event::schema())),
        (Control, "reference") => (
            Role::Input(InputTopic::Reference),
            Some(TrajectoryReference::schema()),
        ),
        (Control, "command") => (
            Role::Output(OutputTopic::Command),
            Some(AttitudeThrust::schema()),
        ),
        _ => (Role::Ignored, None),
    }
}

/// The channel's `aviary.type_name` and `aviary.layout_hash` against this build.
fn check_channel(
    path: &Path,
    ch: &mcap::Channel<'_>,
    schema: &'static MessageSchema,
) -> Result<(), ResimError> {
    let meta = |key: &'static str| {
        ch.metadata
            .get(key)
            .ok_or_else(|| ResimError::NoChannelMetadata {
                path: path.to_path_buf(),
                channel: ch.topic.clone(),
                key,
            })
    };
    let type_name = meta("aviary.type_name")?;
    if type_name != schema.type_name {
        return Err(ResimError::TypeMismatch {
            path: path.to_path_buf(),
            channel: ch.topic.clone(),
            recorded: type_name.clone(),
            expected: schema.type_name,
        });
    }
    let recorded = meta("aviary.layout_hash")?;
    let current = format!("{:016x}", schema.layout_hash());
    if *recorded != current {
        return Err(ResimError::LayoutMismatch {
            path: path.to_path_buf(),
            channel: ch.topic.clone(),
            type_name: schema.type_name,
            recorded: recorded.clone(),
            current,
        });
    }
    Ok(())
}

fn decode<T: PlainOldDataWithoutPadding + Schema>(
    path: &Path,
    channel: &str,
    data: &[u8],
) -> Result<T, ResimError> {
    decode_cdr::<T>(data).ok_or_else(|| ResimError::Decode {
        path: path.to_path_buf(),
        channel: channel.to_string(),
        type_name: T::schema().type_name,
        len: data.len(),
    })
}

/// The `aviary.run` metadata of the recording.
fn run_metadata(path: &Path, bytes: &[u8]) -> Result<BTreeMap<String, String>, ResimError> {
    crate::recording::run_metadata(bytes)
        .map_err(|source| ResimError::Mcap {
            path: path.to_path_buf(),
            source,
        })?
        .ok_or_else(|| ResimError::NoScenario {
            path: path.to_path_buf(),
        })
}

/// What the recording holds for this resim.
struct Recorded {
    inputs: Vec<(u64, usize, Input)>,
    outputs: BTreeMap<OutputKey, Output>,
    duplicates: BTreeMap<(u32, OutputTopic), u64>,
    input_counts: BTreeMap<String, u64>,
}

fn read_recording(
    path: &Path,
    bytes: &[u8],
    service: ResimService,
    vehicles: usize,
) -> Result<Recorded, ResimError> {
    let mut rec = Recorded {
        inputs: Vec::new(),
        outputs: BTreeMap::new(),
        duplicates: BTreeMap::new(),
        input_counts: BTreeMap::new(),
    };
    let mut roles: BTreeMap<u16, (Role, usize)> = BTreeMap::new();
    let stream = mcap::MessageStream::new(bytes).map_err(|source| ResimError::Mcap {
        path: path.to_path_buf(),
        source,
    })?;
    for m in stream {
        let m = m.map_err(|source| ResimError::Mcap {
            path: path.to_path_buf(),
            source,
        })?;
        let ch = &m.channel;
        let (role, v) = match roles.get(&ch.id) {
            Some(r) => *r,
            None => {
                let r = match vehicle_channel(&ch.topic) {
                    Some((v, leaf)) => match role_of(service, leaf) {
                        (role, Some(schema)) => {
                            check_channel(path, ch, schema)?;
                            if v >= vehicles {
                                return Err(ResimError::NoSuchVehicle {
                                    path: path.to_path_buf(),
                                    channel: ch.topic.clone(),
                                    vehicle: v,
                                    vehicles,
                                });
                            }
                            (role, v)
                        }
                        (role, None) => (role, v),
                    },
                    None => (Role::Ignored, 0),
                };
                roles.insert(ch.id, r);
                r
            }
        };
        let topic = ch.topic.as_str();
        let data = &m.data[..];
        let output = |header: aviary_interfaces::msgs::Header, bytes: &[u8]| {
            (
                header.frame,
                Output {
                    stamp_ns: header.stamp_ns,
                    bytes: bytes.to_vec(),
                },
            )
        };
        let (t, (frame, out)) = match role {
            Role::Ignored => continue,
            Role::Input(kind) => {
                let input = match kind {
                    InputTopic::State => Input::State(decode(path, topic, data)?),
                    InputTopic::Perception => Input::Perception(decode(path, topic, data)?),
                    InputTopic::Reference => Input::Reference(decode(path, topic, data)?),
                };
                rec.inputs.push((m.log_time, v, input));
                *rec.input_counts.entry(topic.to_string()).or_default() += 1;
                continue;
            }
            Role::Output(t @ OutputTopic::ModeSwitch) => {
                let e: Event = decode(path, topic, data)?;
                if e.kind != event_kind::MODE_SWITCH || e.source_str() != EVENT_SOURCE {
                    continue;
                }
                (t, output(e.header, as_bytes(&e)))
            }
            Role::Output(t @ OutputTopic::Reference) => {
                let r: TrajectoryReference = decode(path, topic, data)?;
                (t, output(r.header, as_bytes(&r)))
            }
            Role::Output(t) => {
                let c: AttitudeThrust = decode(path, topic, data)?;
                (t, output(c.header, as_bytes(&c)))
            }
        };
        match rec.outputs.entry((v as u32, t, frame)) {
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(out);
            }
            std::collections::btree_map::Entry::Occupied(_) => {
                *rec.duplicates.entry((v as u32, t)).or_default() += 1;
            }
        }
    }
    // Log-time order; within a frame the causal order; the sort is stable.
    rec.inputs
        .sort_by_key(|(t, v, input)| (*t, input.rank(), *v));
    Ok(rec)
}

/// Feeds the recorded inputs to the service's node; every output it produces.
fn run_node(
    scenario: &Scenario,
    service: ResimService,
    inputs: &[(u64, usize, Input)],
) -> Result<BTreeMap<OutputKey, Output>, ResimError> {
    let mut out = BTreeMap::new();
    let mut put = |v: usize, t: OutputTopic, h: aviary_interfaces::msgs::Header, b: &[u8]| {
        out.insert(
            (v as u32, t, h.frame),
            Output {
                stamp_ns: h.stamp_ns,
                bytes: b.to_vec(),
            },
        );
    };
    match service {
        ResimService::Planning => {
            let mut node = PlanningNode::new(scenario)?;
            for (_, v, input) in inputs {
                match input {
                    Input::State(s) => node.push_state(*v, *s).map_err(PlanningStepError::from)?,
                    Input::Perception(p) => node
                        .push_perception(*v, *p)
                        .map_err(PlanningStepError::from)?,
                    Input::Reference(_) => continue,
                }
                while let Some(o) = node.next_output(*v)? {
                    put(
                        *v,
                        OutputTopic::Reference,
                        o.reference.header,
                        as_bytes(&o.reference),
                    );
                    if let Some(e) = o.mode_switch {
                        put(*v, OutputTopic::ModeSwitch, e.header, as_bytes(&e));
                    }
                }
            }
        }
        ResimService::Control => {
            let mut node = ControlNode::new(scenario)?;
            for (_, v, input) in inputs {
                match input {
                    Input::State(s) => node.push_state(*v, *s)?,
                    Input::Reference(r) => node.push_reference(*v, *r)?,
                    Input::Perception(_) => continue,
                }
                while let Some(c) = node.next_output(*v)? {
                    put(*v, OutputTopic::Command, c.header, as_bytes(&c));
                }
            }
        }
    }
    Ok(out)
}

/// The output topics of `service`; the first is the one that every step publishes.
fn output_topics(service: ResimService) -> &'static [OutputTopic] {
    match service {
        ResimService::Planning => &[OutputTopic::Reference, OutputTopic::ModeSwitch],
        ResimService::Control => &[OutputTopic::Command],
    }
}

/// Re-runs `args.service` against the recording `args.file` and compares its outputs
/// with the recorded ones (see the module doc).
pub fn resim(args: &ResimArgs) -> Result<ResimReport, ResimError> {
    if !(args.tolerance.is_finite() && args.tolerance >= 0.0) {
        return Err(ResimError::Tolerance(args.tolerance));
    }
    let path = args.file.as_path();
    let bytes = std::fs::read(path).map_err(|source| ResimError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let meta = run_metadata(path, &bytes)?;
    let (text, origin) = match &args.scenario {
        Some(p) => (
            std::fs::read_to_string(p).map_err(|source| ResimError::ReadScenario {
                path: p.clone(),
                source,
            })?,
            p.display().to_string(),
        ),
        None => (
            meta.get(SCENARIO_KEY)
                .filter(|t| !t.trim().is_empty())
                .cloned()
                .ok_or_else(|| ResimError::NoScenario {
                    path: path.to_path_buf(),
                })?,
            format!("{} (recorded scenario)", path.display()),
        ),
    };
    let scenario = apply_overrides(&text, &origin, &args.set)?;
    let vehicles = scenario.vehicles.len();

    let recorded = read_recording(path, &bytes, args.service, vehicles)?;
    for v in 0..vehicles {
        let channel = format!("/v{v}/state");
        if !recorded.input_counts.contains_key(&channel) {
            return Err(ResimError::NoInputs {
                path: path.to_path_buf(),
                channel,
                service: args.service,
            });
        }
    }
    let produced = run_node(&scenario, args.service, &recorded.inputs)?;

    // The recording's span per vehicle: up to its last output of the topic every step
    // publishes (a recording cut short has no outputs after that).
    let primary = output_topics(args.service)[0];
    let end: BTreeMap<u32, u64> = recorded
        .outputs
        .keys()
        .filter(|(_, t, _)| *t == primary)
        .fold(BTreeMap::new(), |mut m, (v, _, f)| {
            let e = m.entry(*v).or_insert(*f);
            *e = (*e).max(*f);
            m
        });

    let mut topics: BTreeMap<(u32, OutputTopic), TopicStats> = BTreeMap::new();
    for v in 0..vehicles as u32 {
        for t in output_topics(args.service) {
            topics.insert(
                (v, *t),
                TopicStats {
                    duplicates: recorded.duplicates.get(&(v, *t)).copied().unwrap_or(0),
                    ..TopicStats::default()
                },
            );
        }
    }
    let keys: BTreeSet<OutputKey> = recorded
        .outputs
        .keys()
        .chain(produced.keys())
        .copied()
        .collect();
    let mut frames = BTreeSet::new();
    let mut all = Vec::new();
    for key in keys {
        let (v, t, frame) = key;
        let stats = topics.entry((v, t)).or_default();
        let kind = match (recorded.outputs.get(&key), produced.get(&key)) {
            (Some(r), Some(p)) => {
                stats.compared += 1;
                let fields = diff_fields(
                    t.schema(),
                    &r.bytes,
                    &p.bytes,
                    args.tolerance,
                    &IGNORED_FIELDS,
                );
                if fields.is_empty() {
                    stats.identical += 1;
                    frames.insert((v, frame));
                    continue;
                }
                stats.divergent += 1;
                (r.stamp_ns, DivergenceKind::Fields(fields))
            }
            (Some(r), None) => {
                stats.missing += 1;
                (r.stamp_ns, DivergenceKind::MissingInResim)
            }
            (None, Some(p)) => {
                if end.get(&v).is_some_and(|e| frame > *e) {
                    stats.after_end += 1;
                    continue;
                }
                stats.extra += 1;
                (p.stamp_ns, DivergenceKind::ExtraInResim)
            }
            (None, None) => continue,
        };
        frames.insert((v, frame));
        all.push(Divergence {
            vehicle: v,
            frame,
            stamp_ns: kind.0,
            topic: t,
            kind: kind.1,
        });
    }
    all.sort_by_key(|d| (d.frame, d.vehicle, d.topic));
    let mut first_per_vehicle = BTreeMap::new();
    for d in &all {
        first_per_vehicle
            .entry(d.vehicle)
            .or_insert_with(|| d.clone());
    }
    let divergent_outputs = all.len() as u64;
    all.truncate(args.max_report);
    Ok(ResimReport {
        file: path.to_path_buf(),
        service: args.service,
        run: meta.get("run").cloned(),
        seed: meta.get("seed").cloned(),
        scenario_origin: origin,
        overrides: args.set.iter().map(|o| o.to_string()).collect(),
        tolerance: args.tolerance,
        inputs: recorded.inputs.len() as u64,
        frames_compared: frames.len() as u64,
        topics,
        divergent_outputs,
        first_per_vehicle,
        divergences: all,
    })
}

#[cfg(test)]
mod tests {
    use super::field_diff::tests::{diff, reference};
    use super::*;
    use aviary_interfaces::msgs::Header;
    use aviary_interfaces::schedule::Schedule;
    use aviary_interfaces::schema::ros2msg_text;
    use aviary_recorder::{encode_cdr, ChannelSpec, McapRecorder};

    const DEFAULT: &str = include_str!("../../../sim/scenarios/default.toml");

    /// One channel of a test recording: its messages as `(log time, CDR bytes)`.
    struct TestChannel {
        topic: &'static str,
        schema: &'static MessageSchema,
        layout_hash: u64,
        messages: Vec<(u64, Vec<u8>)>,
    }

    impl TestChannel {
        fn of<T: Schema + PlainOldDataWithoutPadding>(
            topic: &'static str,
            msgs: &[T],
            stamp: impl Fn(&T) -> u64,
        ) -> Self {
            let messages = msgs
                .iter()
                .map(|m| {
                    let mut buf = Vec::new();
                    encode_cdr(m, &mut buf);
                    (stamp(m), buf)
                })
                .collect();
            TestChannel {
                topic,
                schema: T::schema(),
                layout_hash: T::schema().layout_hash(),
                messages,
            }
        }
    }

    /// Writes a recording the way the recorder does (its writer, metadata, channel
    /// metadata), with `meta` as the `aviary.run` record.
    fn write_mcap(name: &str, meta: Option<&str>, channels: &[TestChannel]) -> PathBuf {
        let path = std::env::temp_dir().join(format!(
            "aviary-resim-unit-{}-{name}.mcap",
            std::process::id()
        ));
        let mut w = McapRecorder::create(&path).expect("create test MCAP");
        if let Some(text) = meta {
            let pairs = BTreeMap::from([
                ("run".to_string(), "unit".to_string()),
                (SCENARIO_KEY.to_string(), text.to_string()),
            ]);
            w.metadata(RUN_METADATA, pairs).expect("metadata");
        }
        let mut all = Vec::new();
        for c in channels {
            let id = w
                .add_channel(&ChannelSpec {
                    topic: c.topic.to_string(),
                    schema_name: c.schema.ros2_schema_name(),
                    schema_text: ros2msg_text(c.schema),
                    type_name: c.schema.type_name.to_string(),
                    layout_hash: c.layout_hash,
                })
                .expect("channel");
            all.extend(c.messages.iter().map(|(t, b)| (*t, id, b.clone())));
        }
        all.sort_by_key(|(t, id, _)| (*t, *id));
        for (i, (t, id, b)) in all.iter().enumerate() {
            w.write(*id, i as u64, *t, b).expect("write");
        }
        w.finish().expect("finish");
        path
    }

    /// A hovering vehicle's states (frames 0..=60) and perceptions without obstacle,
    /// and what the planning node makes of them.
    fn hover() -> (Vec<State>, Vec<Perception>, Vec<TrajectoryReference>) {
        let sc = Scenario::from_toml_str(DEFAULT, "default.toml").expect("valid default");
        let sch = Schedule::new(&sc);
        let start = sc.vehicles[0].start;
        let states: Vec<State> = (0..=60)
            .step_by(sch.state_period as usize)
            .map(|f| State {
                header: Header::new(0, f, sch.stamp_ns(f), 0),
                position: start,
                attitude: [1.0, 0.0, 0.0, 0.0],
                clearance: f64::INFINITY,
                ..Default::default()
            })
            .collect();
        let perceptions: Vec<Perception> = (0..=60)
            .step_by(sch.camera_period(0) as usize)
            .map(|f| Perception {
                header: Header::new(0, f, sch.stamp_ns(f), 0),
                distance: f64::INFINITY,
                ..Default::default()
            })
            .collect();
        let mut node = PlanningNode::new(&sc).expect("valid strategy");
        let mut refs = Vec::new();
        for f in 0..=60 {
            if let Some(st) = states.iter().find(|x| x.header.frame == f) {
                node.push_state(0, *st).expect("vehicle 0");
            }
            if let Some(p) = perceptions.iter().find(|x| x.header.frame == f) {
                node.push_perception(0, *p).expect("vehicle 0");
            }
            while let Some(o) = node.next_output(0).expect("step") {
                refs.push(o.reference);
            }
        }
        (states, perceptions, refs)
    }

    fn inputs(states: &[State], perceptions: &[Perception]) -> Vec<TestChannel> {
        vec![
            TestChannel::of("/v0/state", states, |m| m.header.stamp_ns),
            TestChannel::of("/v0/perception", perceptions, |m| m.header.stamp_ns),
        ]
    }

    #[test]
    fn a_recording_is_compared_up_to_its_last_output_and_changes_are_found() {
        let (states, perceptions, refs) = hover();
        assert_eq!(refs.len(), 7, "frames 0, 10, …, 60");
        // The recorder stopped after frame 40's reference; frame 20's was lost and
        // frame 30's recorded with another a_r.
        let mut recorded: Vec<TrajectoryReference> = refs
            .iter()
            .filter(|r| r.header.frame <= 40)
            .copied()
            .collect();
        recorded.retain(|r| r.header.frame != 20);
        recorded[2].acceleration[1] += 0.25;
        for (i, r) in recorded.iter_mut().enumerate() {
            r.header.seq = i as u64;
        }
        let mut channels = inputs(&states, &perceptions);
        channels.push(TestChannel::of("/v0/reference", &recorded, |m| {
            m.header.stamp_ns
        }));
        let path = write_mcap("truncated", Some(DEFAULT), &channels);
        let mut args = ResimArgs::new(&path, ResimService::Planning);
        args.max_report = 1;
        let report = resim(&args).expect("resim");
        args.max_report = 10;
        let full = resim(&args).expect("resim").to_string();
        let _ = std::fs::remove_file(&path);

        let text = report.to_string();
        let s = report.topics[&(0, OutputTopic::Reference)];
        assert_eq!(
            (
                s.compared,
                s.identical,
                s.divergent,
                s.missing,
                s.extra,
                s.after_end
            ),
            (4, 3, 1, 0, 1, 2),
            "{text}"
        );
        assert_eq!(report.divergent_outputs, 2, "{text}");
        assert_eq!(report.divergences.len(), 1, "--max-report 1");
        assert!(
            text.starts_with("first divergence at frame 20 (t = 0.020 s), vehicle 0, topic /v0/reference: produced by the resim, not in the recording"),
            "{text}"
        );
        assert!(!text.contains("frame 30"), "only one listed:\n{text}");
        assert!(
            full.contains("  frame 30 (t = 0.030 s), vehicle 0, /v0/reference:\n    acceleration[1]: recorded"),
            "{full}"
        );
    }

    #[test]
    fn a_changed_layout_is_an_error_naming_the_type() {
        let (states, perceptions, _) = hover();
        let mut channels = inputs(&states, &perceptions);
        channels[0].layout_hash ^= 1;
        let path = write_mcap("layout", Some(DEFAULT), &channels);
        let err = resim(&ResimArgs::new(&path, ResimService::Planning));
        let _ = std::fs::remove_file(&path);
        match err {
            Err(e @ ResimError::LayoutMismatch { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("`aviary::State`") && msg.contains("/v0/state"),
                    "{msg}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_input_is_refused() {
        let (states, perceptions, _) = hover();
        let path = write_mcap("nometa", None, &inputs(&states, &perceptions));
        let no_meta = resim(&ResimArgs::new(&path, ResimService::Control));
        let _ = std::fs::remove_file(&path);
        assert!(
            matches!(no_meta, Err(ResimError::NoScenario { .. })),
            "{no_meta:?}"
        );

        let mut args = ResimArgs::new("/nonexistent/x.mcap", ResimService::Control);
        assert!(matches!(resim(&args), Err(ResimError::Read { .. })));
        args.tolerance = -1.0;
        assert!(matches!(resim(&args), Err(ResimError::Tolerance(_))));
    }

    #[test]
    fn the_first_report_line_says_whether_anything_diverged() {
        let mut r = ResimReport {
            file: PathBuf::from("x.mcap"),
            service: ResimService::Planning,
            run: None,
            seed: None,
            scenario_origin: "x".into(),
            overrides: Vec::new(),
            tolerance: 0.0,
            inputs: 3,
            frames_compared: 2,
            topics: BTreeMap::from([(
                (0, OutputTopic::Reference),
                TopicStats {
                    compared: 2,
                    identical: 2,
                    ..Default::default()
                },
            )]),
            divergent_outputs: 0,
            first_per_vehicle: BTreeMap::new(),
            divergences: Vec::new(),
        };
        let text = r.to_string();
        assert!(
            text.starts_with("no divergence: 2 frames, 2 outputs identical\n"),
            "{text}"
        );
        let d = Divergence {
            vehicle: 0,
            frame: 10,
            stamp_ns: 10_000_000,
            topic: OutputTopic::Reference,
            kind: DivergenceKind::Fields(diff(
                &reference(),
                &{
                    let mut b = reference();
                    b.velocity[1] = 0.5301;
                    b
                },
                0.0,
            )),
        };
        r.divergent_outputs = 1;
        r.first_per_vehicle.insert(0, d.clone());
        r.divergences.push(d);
        let text = r.to_string();
        assert!(
            text.starts_with(
                "first divergence at frame 10 (t = 0.010 s), vehicle 0, topic /v0/reference: \
                 velocity[1]: recorded 0.5123 resim 0.5301"
            ),
            "{text}"
        );
    }
}
