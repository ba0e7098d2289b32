//! The registry of perception pipelines behind `[sensing] kind`.
//!
//! Each entry owns its `[sensing]` table (one config struct: its defaults and its
//! validator); `aviary check` runs [`check`], and the sensing process builds its
//! pipelines with [`build`] from the same parse and the same per-vehicle checks, so
//! nothing that `check` accepts fails after spawn. Adding a pipeline is its own files
//! (a config and a [`Pipeline`] impl) plus one [`PIPELINES`] entry.
//!
//! ```text
//! (no [sensing])                → nearest_obstacle (chapter 5: d, ḋ, i_T)
//! [sensing] kind = "ellipsoids" → EllipsoidsConfig (chapter 4: ellipsoids, d_i, ḋ_i, T_i, Γ)
//! ```

use aviary_interfaces::math::Vec3;
use aviary_interfaces::scenario::{
    check_section, lookup, FieldError, Key, KindEntry, KindTable, Scenario, ScenarioError,
    DEFAULT_SENSING,
};

use crate::ellipsoids_config::EllipsoidsConfig;
use crate::ellipsoids_pipeline::EllipsoidsPipeline;
use crate::nearest_obstacle_pipeline::{NearestObstacleConfig, NearestObstaclePipeline};
use crate::pipeline::Pipeline;
use crate::sensing_params::{SensingParams, SensingParamsError};

/// `kind` of the chapter-5 pipeline (the default when `[sensing]` is absent).
pub const NEAREST_OBSTACLE: &str = DEFAULT_SENSING;

/// `kind` of the chapter-4 pipeline.
pub const ELLIPSOIDS: &str = "ellipsoids";

/// Path of the pipeline table in a scenario.
pub const PATH: [Key; 1] = [Key::Name("sensing")];

/// What [`lookup`] calls an entry in its errors.
const WHAT: &str = "perception pipeline";

/// Every pipeline `kind` and its check.
pub const PIPELINES: &[KindEntry] = &[
    KindEntry {
        kind: NEAREST_OBSTACLE,
        summary: "thesis ch5: nearest obstacle point d, its rate ḋ and the safe direction \
                  i_T from each cloud, with a short world-frame point memory (publishes \
                  perception)",
        check: check_nearest_obstacle,
        schema: Scenario::section_schema::<NearestObstacleConfig>,
    },
    KindEntry {
        kind: ELLIPSOIDS,
        summary: "thesis ch4: obstacles as tracked ellipsoids fitted to the cloud, the \
                  nearest one's d_i, ḋ_i, tangent T_i and heading test Γ (publishes \
                  obstacles, then perception)",
        check: |s, path| {
            check_section::<EllipsoidsConfig>(s, path, EllipsoidsConfig::check).map(|_| ())
        },
        schema: Scenario::section_schema::<EllipsoidsConfig>,
    },
];

/// The `nearest_obstacle` check: its (empty) table, then every vehicle's parameters.
fn check_nearest_obstacle(scenario: &Scenario, path: &[Key]) -> Result<(), ScenarioError> {
    check_section::<NearestObstacleConfig>(scenario, path, |_| Ok(()))?;
    (0..scenario.vehicles.len()).try_for_each(|v| nearest_obstacle_params(scenario, v).map(|_| ()))
}

/// The registry entry of the scenario's `[sensing]` (absent: `nearest_obstacle`).
fn entry(scenario: &Scenario) -> Result<&'static KindEntry, ScenarioError> {
    let default = KindTable::of(DEFAULT_SENSING);
    let table = scenario.sensing.as_ref().unwrap_or(&default);
    lookup(scenario, &PATH, table, WHAT, PIPELINES)
}

/// Validates the scenario's `[sensing]` (its kind and every parameter) and what the
/// pipeline derives from each vehicle; an absent table is `nearest_obstacle`. Errors
/// name the field and its line.
pub fn check(scenario: &Scenario) -> Result<(), ScenarioError> {
    (entry(scenario)?.check)(scenario, &PATH)
}

/// The `ellipsoids` parameters of the scenario, validated; `None` when it runs another
/// (known) pipeline.
pub fn ellipsoids_config(scenario: &Scenario) -> Result<Option<EllipsoidsConfig>, ScenarioError> {
    if entry(scenario)?.kind != ELLIPSOIDS {
        return Ok(None);
    }
    check_section::<EllipsoidsConfig>(scenario, &PATH, EllipsoidsConfig::check).map(Some)
}

/// The chapter-5 parameters of vehicle `vehicle` (index into `scenario.vehicles`):
/// [`SensingParams::default`] with `max_range` clipped to the camera's `range_max` and
/// the safe direction fixed to the vehicle's `i_T` if it has one, validated. An error
/// names the vehicle's field (`vehicles[0].camera.range_max`, `vehicles[0].i_T`).
pub fn nearest_obstacle_params(
    scenario: &Scenario,
    vehicle: usize,
) -> Result<SensingParams, ScenarioError> {
    let at = [Key::Name("vehicles"), Key::Index(vehicle)];
    let v = scenario
        .vehicles
        .get(vehicle)
        .ok_or_else(|| scenario.section_error(&at, FieldError::new("", "no such vehicle")))?;
    let mut p = SensingParams::default();
    p.max_range = p.max_range.min(v.camera.range_max);
    p.safe_direction.override_direction = v.i_t.map(Vec3::from);
    p.validate().map_err(|e| {
        let SensingParamsError::Invalid { field, .. } = &e;
        let key = match *field {
            "max_range" => "camera.range_max",
            "safe_direction.override_direction" => "i_T",
            _ => "",
        };
        scenario.section_error(
            &at,
            FieldError::new(key, format!("sensing parameters of `{}`: {e}", v.name)),
        )
    })?;
    Ok(p)
}

/// One pipeline per vehicle of `scenario` (in `scenario.vehicles` order), of the kind
/// its `[sensing]` names, validated as [`check`] validates.
pub fn build(scenario: &Scenario) -> Result<Vec<Box<dyn Pipeline>>, ScenarioError> {
    let n = scenario.vehicles.len();
    let entry = entry(scenario)?;
    (entry.check)(scenario, &PATH)?;
    match entry.kind {
        NEAREST_OBSTACLE => (0..n)
            .map(|v| {
                nearest_obstacle_params(scenario, v)
                    .map(|p| Box::new(NearestObstaclePipeline::new(p)) as Box<dyn Pipeline>)
            })
            .collect(),
        ELLIPSOIDS => {
            let config =
                check_section::<EllipsoidsConfig>(scenario, &PATH, EllipsoidsConfig::check)?;
            (0..n)
                .map(|v| {
                    let vehicle = u32::try_from(v).unwrap_or(u32::MAX);
                    EllipsoidsPipeline::new(&config, vehicle)
                        .map(|p| Box::new(p) as Box<dyn Pipeline>)
                        .map_err(|e| {
                            scenario.section_error(&PATH, FieldError::new("", e.to_string()))
                        })
                })
                .collect()
        }
        other => Err(scenario.section_error(
            &PATH,
            FieldError::new("kind", format!("no {WHAT} builder for `{other}`")),
        )),
    }
}
