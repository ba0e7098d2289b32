//! The registry of multi-agent laws behind `[strategy] kind` in a swarm run (one with
//! `[consensus]`): each entry checks its `[strategy]` table against the rest of the
//! scenario, and the consensus process builds its agents from the same parse
//! ([`flocking_setup`]), so nothing `aviary check` accepts fails after spawn.
//!
//! | kind | law | agents' model | per step |
//! |---|---|---|---|
//! | `flocking` | ch8 bounded flocking with null-space priorities | `nonholonomic_accel` | beacons → `(a, α)` + `FlockingState` |

use aviary_interfaces::scenario::{
    FieldError, Key, KindEntry, Scenario, ScenarioError, RADIO_PATH,
};
use aviary_interfaces::vehicles::NONHOLONOMIC_ACCEL;
use serde::Deserialize;

use crate::flocking_params::FlockingParams;
use crate::radio::RadioConfig;

/// `kind` of the chapter-8 flocking law.
pub const FLOCKING: &str = "flocking";

/// Path of the strategy table.
const STRATEGY: [Key; 1] = [Key::Name("strategy")];

/// Every law the consensus role serves.
pub const LAWS: &[KindEntry] = &[KindEntry {
    kind: FLOCKING,
    summary: "ch8 distributed bounded flocking: potentials, null-space priority {f_OA, f_α, f_G}, bounded law (eq. ch8:control)",
    check: |sc, _| flocking_setup(sc).map(|_| ()),
    schema: Scenario::section_schema::<FlockingParams>,
}];

/// Whether the consensus role serves this scenario's strategy.
pub fn serves(sc: &Scenario) -> bool {
    LAWS.iter().any(|l| l.kind == sc.strategy.kind)
}

/// The whole check of a scenario's consensus law: a swarm run must name one of
/// [`LAWS`], and one of [`LAWS`] needs a swarm run.
pub fn check(sc: &Scenario) -> Result<(), ScenarioError> {
    let Some(law) = LAWS.iter().find(|l| l.kind == sc.strategy.kind) else {
        if sc.is_swarm() {
            let known: Vec<&str> = LAWS.iter().map(|l| l.kind).collect();
            return Err(sc.section_error(
                &STRATEGY,
                FieldError::new(
                    "kind",
                    format!(
                        "`{}` is not a multi-agent law; a `[consensus]` run needs one of: {}",
                        sc.strategy.kind,
                        known.join(", ")
                    ),
                ),
            ));
        }
        return Ok(());
    };
    if !sc.is_swarm() {
        return Err(sc.section_error(
            &STRATEGY,
            FieldError::new(
                "kind",
                format!(
                    "`{}` is served by the consensus role: add `[consensus]` and `[swarm]`",
                    law.kind
                ),
            ),
        ));
    }
    (law.check)(sc, &STRATEGY)
}

/// What the flocking agents of a scenario run with.
#[derive(Debug, Clone, PartialEq)]
pub struct FlockingSetup {
    /// The law's parameters, with the goal region and `m` filled in.
    pub params: FlockingParams,
    /// The radio model, seeded with the scenario's seed.
    pub radio: RadioConfig,
    /// The consensus step [s] (`rates.planning_hz` as a whole number of frames).
    pub dt: f64,
}

/// The `dims` of the agents' model table (the rest of it is the sim's).
#[derive(Deserialize)]
struct ModelDims {
    #[serde(default = "three")]
    dims: u8,
}

fn three() -> u8 {
    3
}

/// Parses and checks the flocking law of `sc`: `[strategy]` (with `q_G`, `R_G` from
/// `[swarm]` and `m` from its model), the k_v condition (eq.
/// `equ:ch8:controlCondition`, given the neighbour bound and whether the world has
/// obstacles) and `[consensus.radio]`; errors name the field and its line.
pub fn flocking_setup(sc: &Scenario) -> Result<FlockingSetup, ScenarioError> {
    let swarm = sc.swarm.as_ref().ok_or_else(|| {
        sc.section_error(
            &STRATEGY,
            FieldError::new("kind", "`flocking` needs a `[swarm]` section"),
        )
    })?;
    let model_path = sc.model_path(0);
    if let Some(v) = sc
        .vehicles
        .iter()
        .position(|v| v.model.kind != NONHOLONOMIC_ACCEL)
    {
        return Err(sc.section_error(
            &model_path,
            FieldError::new(
                "kind",
                format!(
                    "`flocking` commands `{NONHOLONOMIC_ACCEL}` agents (eq. ch8:model); agent {v} is `{}`",
                    sc.vehicles[v].model.kind
                ),
            ),
        ));
    }
    let mut params: FlockingParams = sc.section(&STRATEGY)?;
    params.goal_center = swarm.goal;
    params.goal_radius = swarm.goal_radius;
    params.dims = sc.section::<ModelDims>(&model_path)?.dims;
    params
        .validate()
        .map_err(|e| sc.section_error(&STRATEGY, e))?;
    let n = sc.vehicles.len();
    params
        .check_kv(n.saturating_sub(1), !sc.world.obstacles.is_empty())
        .map_err(|e| sc.section_error(&STRATEGY, e))?;
    let mut radio: RadioConfig = sc.section(&RADIO_PATH)?;
    radio.seed = sc.seed;
    radio
        .validate()
        .map_err(|e| sc.section_error(&RADIO_PATH, e))?;
    let dt = sc.period_frames(sc.rates.planning_hz) as f64 * sc.dt();
    Ok(FlockingSetup { params, radio, dt })
}
