//! Scenario types. Units are SI unless the field name says otherwise (`_deg`, `_hz`).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::section::{KindTable, Source};

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name (used in recording file names): `[a-z0-9_-]`.
    pub name: String,
    /// What the scenario shows (free text).
    #[serde(default)]
    pub description: String,
    /// Seed of every random number generator of the run (sensor noise, …).
    #[serde(default)]
    pub seed: u64,
    /// Simulator settings (`[sim]`).
    pub sim: SimConfig,
    /// Lockstep settings (`[lockstep]`).
    #[serde(default)]
    pub lockstep: LockstepConfig,
    /// Rates of the periodic roles (`[rates]`).
    #[serde(default)]
    pub rates: Rates,
    /// The static world (`[world]`, `[[world.obstacles]]`).
    #[serde(default)]
    pub world: WorldConfig,
    /// The vehicles (`[[vehicles]]`), at least one; absent in a swarm scenario, whose
    /// `[swarm]` generates them.
    #[serde(default)]
    pub vehicles: Vec<VehicleConfig>,
    /// The agents of a swarm run, generated from the seed (`[swarm]`); then
    /// `[[vehicles]]` must be absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swarm: Option<super::swarm::SwarmConfig>,
    /// The consensus role (`[consensus]`): its presence makes the run a swarm run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub consensus: Option<super::swarm::ConsensusConfig>,
    /// Navigation strategy: `kind` selects it in planning's registry, which owns and
    /// validates its parameters (`aviary check` runs that validation).
    pub strategy: KindTable,
    /// Perception pipeline (`kind` in sensing's registry: `nearest_obstacle`, the
    /// default, or `ellipsoids`), which owns and validates its parameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensing: Option<KindTable>,
    /// Tracking controller (`kind` in control's registry); absent for kinematic
    /// vehicles, which planning commands directly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<KindTable>,
    /// What must hold for the run to succeed (`[success]`).
    pub success: SuccessCriteria,
    /// Custom processes the supervisor launches, watches and stops with the group
    /// (`[[process]]` tables).
    #[serde(default, rename = "process", skip_serializing_if = "Vec::is_empty")]
    pub processes: Vec<ProcessSpec>,
    /// The text this scenario was parsed from (for error lines of crate-owned sections).
    #[serde(skip)]
    pub source: Source,
}

/// A custom process attached to the run (`[[process]]`). It receives the run through
/// its environment (`AVIARY_RUN`, `AVIARY_SCENARIO`, `AVIARY_PROCESS`,
/// `AVIARY_PROCESS_ID`, `AVIARY_LOCKSTEP`); see `docs/attach.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProcessSpec {
    /// Unique name, `[a-z0-9_-]`, 1–32 characters (its node and ack topic are named
    /// after it).
    pub name: String,
    /// Program: a path (relative to the working directory) if it contains `/`, else
    /// looked up next to the `aviary` binary, then on `PATH`.
    pub command: String,
    /// Arguments; `{run}`, `{scenario}` and `{name}` are substituted.
    #[serde(default)]
    pub args: Vec<String>,
    /// Topics it reads, relative to the run (`v0/state`, `clock`, …).
    #[serde(default)]
    pub subscribe: Vec<String>,
    /// Topics it is granted to publish. Granting a vehicle's `command`, `reference` or
    /// `perception` hands that output over from the built-in service; event topics are
    /// shared. Everything else is read-only.
    #[serde(default)]
    pub publish: Vec<String>,
    /// A lockstep participant acknowledges every clock frame on `proc/<name>/ack`; the
    /// sim never runs more than `lockstep.max_lag_frames` ahead of it.
    #[serde(default)]
    pub lockstep: bool,
    /// Extra environment variables.
    #[serde(default)]
    pub env: std::collections::BTreeMap<String, String>,
}

/// Ready-event id of the `index`-th custom process (built-in roles use 0–15).
pub const PROCESS_ID_BASE: u64 = 16;

/// The bounds of a scenario's times and coordinates, checked by `aviary check` (so no
/// process ever meets a time it cannot turn into a `Duration` or an `Instant`, or a
/// coordinate a geometry library overflows on):
///
/// Longest `sim.duration_s`, `sim.settle_s` and `success.max_mission_time_s` [s]:
/// 10⁶ s, 11.6 days of simulated time (10¹¹ frames at the largest physics rate).
pub const MAX_SIM_TIME_S: f64 = 1e6;
/// Longest `lockstep.timeout_s` [s]: one day of wall time.
pub const MAX_TIMEOUT_S: f64 = 86_400.0;
/// Shortest `lockstep.timeout_s` [s]: four of the sim's heartbeats
/// (`topics::HEARTBEAT_PERIOD`), by which the supervisor tells a hung sim.
pub const MIN_TIMEOUT_S: f64 = 1.0;
/// Largest |coordinate| of any point of the world (vehicles' start and goal, obstacle
/// centres, mesh vertices) and largest size (radii, half extents, semi-axes, camera
/// ranges, tolerances) [m]: 10⁶ m, where f64 still resolves 10⁻¹⁰ m and squared
/// distances (10¹²) stay far from overflow.
pub const MAX_COORDINATE_M: f64 = 1e6;

/// Simulator settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Physics rate = lockstep frame rate [Hz] (RK4 step dt = 1 / physics_hz).
    pub physics_hz: f64,
    /// Maximum simulated duration [s]; the run ends earlier once every vehicle has
    /// reached its goal and `settle_s` has passed.
    pub duration_s: f64,
    /// Simulated time to keep flying after the last vehicle reached its goal [s].
    #[serde(default = "default_settle")]
    pub settle_s: f64,
    /// Pace frames to the wall clock (1 s simulated per 1 s wall) so a person can
    /// watch and attach; `aviary run --realtime` sets it.
    #[serde(default)]
    pub realtime: bool,
}

fn default_settle() -> f64 {
    1.0
}

/// Lockstep settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LockstepConfig {
    /// A process whose due output is later than this (wall clock) is a fault [s].
    #[serde(default = "default_timeout")]
    pub timeout_s: f64,
    /// The sim never runs more than this many frames ahead of the recorder and of the
    /// lagging participants (sensing). Subscriber buffers are sized for it.
    #[serde(default = "default_lag")]
    pub max_lag_frames: u64,
}

fn default_timeout() -> f64 {
    10.0
}
fn default_lag() -> u64 {
    100
}

impl Default for LockstepConfig {
    fn default() -> Self {
        Self {
            timeout_s: default_timeout(),
            max_lag_frames: default_lag(),
        }
    }
}

/// Rates of the periodic roles [Hz]; each becomes a whole number of frames
/// (period = round(physics_hz / rate)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Rates {
    /// Vehicle state publication [Hz]. Default 100.
    #[serde(default = "default_100")]
    pub state_hz: f64,
    /// Planner (reference generation) [Hz]. Default 100.
    #[serde(default = "default_100")]
    pub planning_hz: f64,
    /// Tracking controller (attitude-thrust commands) [Hz]. Default 100.
    #[serde(default = "default_100")]
    pub control_hz: f64,
}

fn default_100() -> f64 {
    100.0
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            state_hz: 100.0,
            planning_hz: 100.0,
            control_hz: 100.0,
        }
    }
}

/// The static world.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// Obstacles (`[[world.obstacles]]`, each selected by its `type`).
    #[serde(default)]
    pub obstacles: Vec<ObstacleConfig>,
}

/// One obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleConfig {
    /// Solid sphere.
    Sphere {
        /// Centre, world ENU [m].
        center: [f64; 3],
        /// Radius [m].
        radius: f64,
    },
    /// Solid box, rotated about world z.
    Box {
        /// Centre, world ENU [m].
        center: [f64; 3],
        /// Half extents along the box axes [m].
        half_extents: [f64; 3],
        /// Rotation about world z [deg].
        #[serde(default)]
        yaw_deg: f64,
    },
    /// Solid upright cylinder.
    Cylinder {
        /// Centre (mid-height), world ENU [m]; axis along world z.
        center: [f64; 3],
        /// Radius [m].
        radius: f64,
        /// Half of the height [m].
        half_height: f64,
    },
    /// Solid ellipsoid (thesis eq. `equ:ch4:ellipsoid`), exact.
    Ellipsoid {
        /// Centre, world ENU [m].
        center: [f64; 3],
        /// Semi-axis lengths a, b, c along the ellipsoid's own x, y, z axes [m], each > 0
        /// (the thesis's principal axes are 2a, 2b, 2c).
        semi_axes: [f64; 3],
        /// Orientation as roll, pitch, yaw [deg]: R = Rz(yaw)·Ry(pitch)·Rx(roll),
        /// ellipsoid → world (default 0: axes = world axes).
        #[serde(default)]
        rotation_deg: [f64; 3],
    },
    /// Closed triangle mesh.
    Mesh {
        /// Vertices, world ENU [m].
        vertices: Vec<[f64; 3]>,
        /// Triangles as vertex indices (counter-clockwise seen from outside).
        triangles: Vec<[u32; 3]>,
    },
}

/// Quadrotor parameter preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// ~1 kg research quadrotor.
    #[serde(rename = "research_1kg")]
    Research1kg,
    /// Crazyflie 2.x micro quadrotor.
    Crazyflie,
}

/// One vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// Name (for messages and summaries).
    pub name: String,
    /// Vehicle model: `kind` in the sim's registry (`quadrotor`, `nonholonomic3d`,
    /// `unicycle`, `integrator`) with the model's parameters; a bare string names the
    /// kind with default parameters. Default `quadrotor`.
    #[serde(default = "default_model", deserialize_with = "kind_or_table")]
    pub model: KindTable,
    /// Quadrotor parameter preset (quadrotor only). Default `research_1kg`.
    #[serde(default = "default_preset")]
    pub preset: Preset,
    /// Start position (hovering), world ENU [m].
    pub start: [f64; 3],
    /// Initial yaw [deg].
    #[serde(default)]
    pub start_yaw_deg: f64,
    /// Goal position, world ENU [m].
    pub goal: [f64; 3],
    /// Fixed safe direction ī_T (normalised by the sensing service), as the thesis
    /// experiments fixed it; absent: computed from the cloud's geometry.
    #[serde(default, rename = "i_T")]
    pub i_t: Option<[f64; 3]>,
    /// Depth camera; absent: defaults (87°×58°, 10 m, 160×120, 30 Hz). The vehicle's
    /// only sensor unless `sensors` is given.
    #[serde(default)]
    pub camera: CameraConfig,
    /// Range sensors (`[[vehicles.sensors]]`, each `kind` in the sim's sensor registry:
    /// `depth_camera`, `lidar`, `planar_scanner`, `abstract`), mounted at the body
    /// origin and sampled at one rate; their points form the vehicle's one cloud.
    /// Absent: the depth camera `camera`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensors: Vec<KindTable>,
}

fn default_model() -> KindTable {
    KindTable::of("quadrotor")
}

/// A `kind` table, or a bare string naming the kind (all parameters at their defaults).
fn kind_or_table<'de, D: serde::Deserializer<'de>>(d: D) -> Result<KindTable, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Form {
        Kind(String),
        Table(KindTable),
    }
    match Form::deserialize(d) {
        Ok(Form::Kind(kind)) => Ok(KindTable::of(&kind)),
        Ok(Form::Table(t)) => Ok(t),
        Err(_) => Err(serde::de::Error::custom(
            "expected a model kind (\"quadrotor\") or a table with `kind`",
        )),
    }
}
fn default_preset() -> Preset {
    Preset::Research1kg
}

/// Depth camera, looking along the body x axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Image width [px]. Default 160.
    #[serde(default = "default_width")]
    pub width: u32,
    /// Image height [px]. Default 120.
    #[serde(default = "default_height")]
    pub height: u32,
    /// Frame rate [Hz]. Default 30.
    #[serde(default = "default_cam_rate")]
    pub rate_hz: f64,
    /// Horizontal field of view [deg]. Default 87.
    #[serde(default = "default_hfov")]
    pub h_fov_deg: f64,
    /// Vertical field of view [deg]. Default 58.
    #[serde(default = "default_vfov")]
    pub v_fov_deg: f64,
    /// Largest measured range [m]. Default 10.
    #[serde(default = "default_range")]
    pub range_max: f64,
    /// Smallest measured range [m]. Default 0.1.
    #[serde(default = "default_range_min")]
    pub range_min: f64,
    /// Standard deviation of Gaussian range noise [m].
    #[serde(default)]
    pub noise_std: f64,
}

fn default_width() -> u32 {
    160
}
fn default_height() -> u32 {
    120
}
fn default_cam_rate() -> f64 {
    30.0
}
fn default_hfov() -> f64 {
    87.0
}
fn default_vfov() -> f64 {
    58.0
}
fn default_range() -> f64 {
    10.0
}
fn default_range_min() -> f64 {
    0.1
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            width: default_width(),
            height: default_height(),
            rate_hz: default_cam_rate(),
            h_fov_deg: default_hfov(),
            v_fov_deg: default_vfov(),
            range_max: default_range(),
            range_min: default_range_min(),
            noise_std: 0.0,
        }
    }
}

fn default_true() -> bool {
    true
}

/// `[sensing] kind` when the section is absent.
pub const DEFAULT_SENSING: &str = "nearest_obstacle";

/// What must hold for `aviary run` to exit 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SuccessCriteria {
    /// Every vehicle must reach its goal.
    #[serde(default = "default_true")]
    pub goal_reached: bool,
    /// A vehicle has reached its goal within this distance [m].
    pub goal_tolerance: f64,
    /// Minimum clearance to any obstacle surface, d_safe [m].
    pub min_clearance: f64,
    /// No collision may occur.
    #[serde(default = "default_true")]
    pub no_collision: bool,
    /// Latest sim time at which every goal must be reached [s].
    pub max_mission_time_s: f64,
    /// What a swarm must achieve (`[success.swarm]`), judged from `swarm/state`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swarm: Option<SwarmCriteria>,
}

/// Success criteria of a swarm run (`[success.swarm]`), read back from the recorded
/// `swarm/state` (thesis ch8 problem objectives G1–G3 and Theorem (i)–(ii)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SwarmCriteria {
    /// Every two agents at least this far apart at every recorded frame [m] (G3:
    /// `‖q_i − q_j‖ ≥ d_s`).
    pub min_separation: f64,
    /// At the end, `|‖q_i − q_j‖ − d_ij|` between every agent and its neighbours (the
    /// law's neighbour rule within `r_c`) at most this [m] (G2, a quasi α-lattice).
    pub formation_tolerance: f64,
    /// At the end, every agent's `‖v_i − v̄‖` at most this [m/s] (velocity consensus).
    pub velocity_tolerance: f64,
    /// The `r_c` communication graph connected at every recorded frame (λ2 > 0).
    #[serde(default = "default_true")]
    pub connected: bool,
    /// Every agent inside the goal region at the end (G1).
    #[serde(default = "default_true")]
    pub in_goal_at_end: bool,
}

impl Scenario {
    /// The perception pipeline's kind (`nearest_obstacle` when `[sensing]` is absent).
    pub fn sensing_kind(&self) -> &str {
        self.sensing
            .as_ref()
            .map_or(DEFAULT_SENSING, |t| t.kind.as_str())
    }

    /// What decides vehicle `v`'s topics (its model, the pipeline, the strategy).
    pub fn vehicle_setup(&self, v: usize) -> crate::topics::VehicleSetup {
        crate::topics::VehicleSetup {
            model: self
                .vehicles
                .get(v)
                .map_or_else(|| "quadrotor".to_string(), |c| c.model.kind.clone()),
            sensing: self.sensing_kind().to_string(),
            strategy: self.strategy.kind.clone(),
            swarm: self.is_swarm(),
        }
    }

    /// Frame length [s].
    pub fn dt(&self) -> f64 {
        1.0 / self.sim.physics_hz
    }

    /// Frame length [ns].
    pub fn dt_ns(&self) -> u64 {
        (1e9 / self.sim.physics_hz).round() as u64
    }

    /// Period of a role running at `rate_hz`, in whole frames (≥ 1).
    pub fn period_frames(&self, rate_hz: f64) -> u64 {
        ((self.sim.physics_hz / rate_hz).round() as u64).max(1)
    }

    /// Final frame index (duration / dt).
    pub fn final_frame(&self) -> u64 {
        (self.sim.duration_s * self.sim.physics_hz).round() as u64
    }

    /// The custom process granted `topic` (relative name), if any.
    pub fn granted(&self, topic: &str) -> Option<&ProcessSpec> {
        self.processes
            .iter()
            .find(|p| p.publish.iter().any(|t| t == topic))
    }

    /// Number of custom processes granted `topic` (extra publisher slots it needs).
    pub fn grants(&self, topic: &str) -> usize {
        self.processes
            .iter()
            .filter(|p| p.publish.iter().any(|t| t == topic))
            .count()
    }

    /// Largest number of points any vehicle's sensors can produce per cloud.
    pub fn max_cloud_points(&self) -> usize {
        (0..self.vehicles.len())
            .map(|v| self.cloud_points(v))
            .max()
            .unwrap_or(1)
            .max(1)
    }
}
