//! Vehicle models as plug-ins: each model owns its state, the command message it is
//! flown through and its integration, and shows the rest of the stack one common
//! kinematic part ([`Kinematics`], what the `State` message carries).
//!
//! ```text
//! kind                state                    command (topic)                           integration
//! quadrotor           rigid body + rotors      AttitudeThrust (v<i>/command)             RK4, onboard attitude loop
//! nonholonomic3d      s, a (‖a‖ = 1)           SteeringCommand (v<i>/steering)           exact great-circle turn
//! unicycle            x, y, θ at altitude L    PlanarSteering (v<i>/planar_steering)     exact arc
//! integrator          p                        VelocityCommand (v<i>/velocity)           exact line
//! nonholonomic_accel  q, v, Θ, Ω               AccelerationCommand (swarm/acceleration)  exact v, Θ, Ω; RK4 q
//! ```
//!
//! The registry [`MODELS`] is behind `[vehicles.model] kind` (`[swarm.model]` for a
//! swarm's generated agents, [`Scenario::model_path`]): each entry parses and
//! validates its own parameter table ([`check`], run by `aviary check`) and builds the
//! model from the same parse ([`build`]), so what `check` accepts the sim builds.
//! Adding a model is its file, its command message with one topic-table row
//! (`applies: Model(kind)`), and one [`MODELS`] entry.

use std::any::Any;

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::scenario::{
    check_section, lookup, FieldError, Key, KindEntry, Scenario, ScenarioError,
};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::vehicles::{
    INTEGRATOR, NONHOLONOMIC3D, NONHOLONOMIC_ACCEL, QUADROTOR, UNICYCLE,
};

mod heading_frame;
mod integrator;
mod nonholonomic3d;
mod nonholonomic_accel;
mod quadrotor;
mod unicycle;

pub use heading_frame::heading_attitude;
pub use integrator::{IntegratorConfig, IntegratorModel};
pub use nonholonomic3d::{Nonholonomic3dConfig, Nonholonomic3dModel};
pub use nonholonomic_accel::{NonholonomicAccelConfig, NonholonomicAccelModel};
pub use quadrotor::{QuadrotorConfig, QuadrotorModel};
pub use unicycle::{UnicycleConfig, UnicycleModel};

/// The kinematic part of a vehicle's state every model provides (the `State`
/// message): the rest of the stack reads only this.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// [m], world ENU.
    pub position: Vec3,
    /// [m/s], world ENU.
    pub velocity: Vec3,
    /// [m/s²], world ENU.
    pub acceleration: Vec3,
    /// Body → world. Body x is the direction the vehicle points its sensors along
    /// (the heading of the kinematic models).
    pub attitude: Quat,
    /// [rad/s], body frame.
    pub angular_velocity: Vec3,
    /// [rad/s]; zero for models without rotors.
    pub rotor_speeds: [f64; 4],
}

impl Kinematics {
    /// Every field finite.
    pub fn is_finite(&self) -> bool {
        let f = |v: &Vec3| v.iter().all(|x| x.is_finite());
        f(&self.position)
            && f(&self.velocity)
            && f(&self.acceleration)
            && self.attitude.coords.iter().all(|x| x.is_finite())
            && f(&self.angular_velocity)
            && self.rotor_speeds.iter().all(|x| x.is_finite())
    }
}

/// The generalised coordinates of the second-order nonholonomic model (thesis eq.
/// `equ:ch8:model`) that the `AgentState` message carries (`speed`, `angles`,
/// `angle_rates`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AgentCoordinates {
    /// `v` [m/s]: signed speed along `r(Θ)`.
    pub speed: f64,
    /// `Θ = [θ, ψ]` [rad]: flight-path angle (elevation, positive climbing) and
    /// heading (from +x, counter-clockwise), unwrapped for `nonholonomic_accel`.
    pub angles: [f64; 2],
    /// `Ω = Θ̇` [rad/s].
    pub angle_rates: [f64; 2],
}

impl AgentCoordinates {
    /// The coordinates a model without them shows: `v = ‖ṗ‖`, `Θ` the angles of body
    /// x (`θ = asin(x_z)`, clamped into [−π/2, π/2]; `ψ = atan2(x_y, x_x)`), `Ω = 0`.
    pub fn from_kinematics(k: &Kinematics) -> Self {
        let x = k.attitude * Vec3::x();
        Self {
            speed: k.velocity.norm(),
            angles: [x.z.clamp(-1.0, 1.0).asin(), x.y.atan2(x.x)],
            angle_rates: [0.0; 2],
        }
    }
}

/// A command that was refused (the previous one stays in force).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CommandError {
    #[error("thrust {0} N is not finite")]
    ThrustNotFinite(f64),
    #[error("thrust {thrust} N is outside [0, {max}] N")]
    ThrustOutOfRange { thrust: f64, max: f64 },
    #[error("attitude quaternion {0:?} is not a finite unit quaternion")]
    Attitude([f64; 4]),
    #[error("body-rate feed-forward {0:?} rad/s is not finite or above 50 rad/s")]
    BodyRate([f64; 3]),
    /// A kinematic model's input check refused it (the text names the field).
    #[error("{0}")]
    Input(String),
    /// The message is not this model's command type (a wiring error).
    #[error("a {model} vehicle is not commanded by this message type")]
    WrongType { model: &'static str },
}

/// A model's integration failed (non-finite state or an invalid step).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ModelStepError(pub String);

/// One vehicle model (module doc).
pub trait VehicleModel: Send {
    /// Its registry kind.
    fn kind(&self) -> &'static str;
    /// The topic it is commanded on (its row has `applies: Model(kind)`).
    fn command_topic(&self) -> TopicKind;
    /// Checks `command` (the message type of [`VehicleModel::command_topic`]'s row) and
    /// makes it the input held from now on; a refused one leaves the old input.
    fn apply(&mut self, command: &dyn Any) -> Result<(), CommandError>;
    /// Integrates over `dt` [s] under the held input.
    fn step(&mut self, dt: f64) -> Result<(), ModelStepError>;
    /// The common kinematic state.
    fn kinematics(&self) -> Kinematics;
    /// `v`, `Θ`, `Ω` for the `AgentState` message. Default:
    /// [`AgentCoordinates::from_kinematics`]; `nonholonomic_accel` gives its exact,
    /// unwrapped state.
    fn agent_coordinates(&self) -> AgentCoordinates {
        AgentCoordinates::from_kinematics(&self.kinematics())
    }
    /// Position [m], world ENU (cheaper than [`VehicleModel::kinematics`]).
    fn position(&self) -> Vec3;
    /// Whether the state is finite (checked after every physics step). Default:
    /// [`Kinematics::is_finite`]; a model whose kinematics cost trigonometry checks
    /// its own state instead.
    fn is_finite(&self) -> bool {
        self.kinematics().is_finite()
    }
    /// Radius of the collision sphere [m].
    fn radius(&self) -> f64;
    /// The concrete model, for tests and tools.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

/// Downcasts a command to `C` or names the model it does not fit.
pub(crate) fn command_as<'a, C: 'static>(
    command: &'a dyn Any,
    model: &'static str,
) -> Result<&'a C, CommandError> {
    command
        .downcast_ref::<C>()
        .ok_or(CommandError::WrongType { model })
}

/// Builds vehicle `v`'s model of a scenario.
pub type BuildModel = fn(&Scenario, usize) -> Result<Box<dyn VehicleModel>, ScenarioError>;

/// A registry entry: the kind's parameter check and how to build it.
#[derive(Clone, Copy)]
pub struct ModelEntry {
    /// `kind`, its summary, its check and its table's schema.
    pub entry: KindEntry,
    /// Builds vehicle `v`'s model from its (checked) table.
    pub build: BuildModel,
}

/// Path of vehicle `v`'s model table in a scenario with `[[vehicles]]`. The registry
/// itself uses [`Scenario::model_path`], which also knows `[swarm.model]`; this stays
/// for callers outside the sim (the supervisor's scenario check).
pub fn model_path(v: usize) -> [Key; 3] {
    [Key::Name("vehicles"), Key::Index(v), Key::Name("model")]
}

macro_rules! entry {
    ($kind:expr, $summary:expr, $config:ty) => {
        ModelEntry {
            entry: KindEntry {
                kind: $kind,
                summary: $summary,
                check: |s, path| check_section::<$config>(s, path, <$config>::check).map(|_| ()),
                schema: Scenario::section_schema::<$config>,
            },
            build: |s, v| {
                let cfg = check_section::<$config>(s, &s.model_path(v), <$config>::check)?;
                Ok(Box::new(cfg.build(&s.vehicles[v])))
            },
        }
    };
}

/// Every vehicle model.
pub const MODELS: &[ModelEntry] = &[
    entry!(
        QUADROTOR,
        "rigid-body quadrotor with rotor lag and an onboard attitude controller (thesis ch5)",
        QuadrotorConfig
    ),
    entry!(
        NONHOLONOMIC3D,
        "3D nonholonomic kinematic model ṡ = V a, ȧ = u, a·u = 0, ‖u‖ ≤ ū (thesis ch4 eq. model3D)",
        Nonholonomic3dConfig
    ),
    entry!(
        UNICYCLE,
        "planar unicycle at a fixed altitude, V ∈ [0, V_max], |u| ≤ u_max (thesis ch3)",
        UnicycleConfig
    ),
    entry!(
        INTEGRATOR,
        "single integrator ṗ = u, ‖u‖ ≤ u_max (thesis ch9)",
        IntegratorConfig
    ),
    entry!(
        NONHOLONOMIC_ACCEL,
        "second-order nonholonomic q̇ = v r(Θ), Θ̇ = Ω, v̇ = a, Ω̇ = α, m = 2 or 3 (thesis ch8 eq. model)",
        NonholonomicAccelConfig
    ),
];

/// The `KindEntry` of every model (for the schema and `check --list`).
pub fn entries() -> Vec<KindEntry> {
    MODELS.iter().map(|m| m.entry).collect()
}

fn find(sc: &Scenario, v: usize) -> Result<&'static ModelEntry, ScenarioError> {
    let path = sc.model_path(v);
    let entries = entries();
    let e = lookup(sc, &path, &sc.vehicles[v].model, "vehicle model", &entries)?;
    MODELS
        .iter()
        .find(|m| m.entry.kind == e.kind)
        .ok_or_else(|| sc.section_error(&path, FieldError::new("kind", "unknown model")))
}

/// Validates every vehicle's model table and its sensors; errors name the field and
/// its line.
pub fn check(sc: &Scenario) -> Result<(), ScenarioError> {
    for v in 0..sc.vehicles.len() {
        let m = find(sc, v)?;
        (m.entry.check)(sc, &sc.model_path(v))?;
        sc.sensors(v)?;
    }
    Ok(())
}

/// Vehicle `v`'s model, from its checked table.
pub fn build(sc: &Scenario, v: usize) -> Result<Box<dyn VehicleModel>, ScenarioError> {
    (find(sc, v)?.build)(sc, v)
}

/// `value` finite and in `(0, max]`, or an error naming `field`.
pub(crate) fn positive(field: &str, value: f64, max: f64) -> Result<(), FieldError> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("{value} must be finite and in (0, {max}]"),
        ))
    }
}

/// The unit heading of `start` towards `goal`, or along `yaw_deg` when they coincide.
pub(crate) fn toward(start: [f64; 3], goal: [f64; 3], yaw_deg: f64) -> Vec3 {
    (Vec3::from(goal) - Vec3::from(start))
        .try_normalize(1e-9)
        .unwrap_or_else(|| {
            let y = yaw_deg.to_radians();
            Vec3::new(y.cos(), y.sin(), 0.0)
        })
}
