//! The registry of tracking controllers behind `[control] kind`, and the one table
//! each owns.
//!
//! `aviary check` runs [`check`]; the control process builds its node from the same
//! parse ([`smc_gains`]), so nothing that `check` accepts fails after spawn.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::scenario::{
    check_section, lookup, FieldError, Key, KindEntry, Scenario, ScenarioError,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::smc_params::{SmcParams, SmcParamsError};

/// `kind` of the sliding-mode + differential-flatness controller.
pub const SMC_FLATNESS: &str = "smc_flatness";

/// Path of the controller table in a scenario.
pub const PATH: [Key; 1] = [Key::Name("control")];

/// The `[control]` table of `kind = "smc_flatness"`: the thesis gains (ch5 names).
/// Defaults: the thesis ch5 experiment values (see [`SmcParams::thesis`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SmcGains {
    /// diag(C1) [1/s] (K₁ in ch7), per world axis x, y, z. Default (1.3, 1.3, 3.5).
    #[serde(rename = "C1")]
    pub c1: [f64; 3],
    /// diag(C2) [m/s²] (K₂ in ch7), per world axis. Default (2, 2, 4).
    #[serde(rename = "C2")]
    pub c2: [f64; 3],
    /// μ of the tanh/sech² terms. Default 1.0.
    pub mu: f64,
}

impl Default for SmcGains {
    fn default() -> Self {
        let p = SmcParams::thesis(1.0);
        Self {
            c1: p.k1.into(),
            c2: p.k2.into(),
            mu: p.mu,
        }
    }
}

impl SmcGains {
    /// These gains in `params` (K₁ = C1, K₂ = C2, μ).
    pub fn apply(&self, params: SmcParams) -> SmcParams {
        SmcParams {
            k1: Vec3::from(self.c1),
            k2: Vec3::from(self.c2),
            mu: self.mu,
            ..params
        }
    }

    /// The gains' validation (that of [`SmcParams::validate`]), fields under their
    /// scenario names (`C1[2]`, `mu`).
    pub fn check(&self) -> Result<(), FieldError> {
        match self.apply(SmcParams::thesis(1.0)).validate() {
            Ok(()) => Ok(()),
            Err(SmcParamsError::NotPositive { field, value }) => {
                let key = match field {
                    "k1.x" => "C1[0]",
                    "k1.y" => "C1[1]",
                    "k1.z" => "C1[2]",
                    "k2.x" => "C2[0]",
                    "k2.y" => "C2[1]",
                    "k2.z" => "C2[2]",
                    f => f,
                };
                Err(FieldError::new(
                    key,
                    format!("must be finite and > 0, got {value}"),
                ))
            }
            Err(e) => Err(FieldError::new("", e.to_string())),
        }
    }
}

/// Every controller `kind` and its check.
pub const CONTROLLERS: &[KindEntry] = &[KindEntry {
    kind: SMC_FLATNESS,
    summary: "thesis ch5/ch7: sliding-mode + differential-flatness trajectory tracking \
              (attitude-thrust setpoints for the quadrotor's flight controller)",
    check: |s, path| check_section::<SmcGains>(s, path, SmcGains::check).map(|_| ()),
    schema: Scenario::section_schema::<SmcGains>,
}];

/// Validates the scenario's `[control]` table, if any; errors name the field and its
/// line.
pub fn check(scenario: &Scenario) -> Result<(), ScenarioError> {
    match &scenario.control {
        None => Ok(()),
        Some(table) => {
            let entry = lookup(scenario, &PATH, table, "controller", CONTROLLERS)?;
            (entry.check)(scenario, &PATH)
        }
    }
}

/// The gains of an `smc_flatness` scenario, validated.
pub fn smc_gains(scenario: &Scenario) -> Result<SmcGains, ScenarioError> {
    let table = scenario.control.as_ref().ok_or_else(|| {
        scenario.section_error(
            &[],
            FieldError::new(
                "control",
                "a [control] table is required by the control role",
            ),
        )
    })?;
    lookup(scenario, &PATH, table, "controller", CONTROLLERS)?;
    check_section::<SmcGains>(scenario, &PATH, SmcGains::check)
}
