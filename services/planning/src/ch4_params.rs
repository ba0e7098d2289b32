//! Parameters of the chapter-4 3D reactive navigation strategy, under the thesis's
//! names: the `[strategy]` table of a `kind = "reactive_ch4"` scenario (scenario keys in
//! brackets below; those shared with `reactive_ch5` are spelled the same: `V_bar`, `C`,
//! `c_tolerance`), with one set of defaults and one validator ([`Ch4Params::validate`],
//! which `aviary check` runs through [`crate::strategies`] as [`Ch4Params::check`]).
//!
//! Defaults: the ch. 4 simulation values (§"Simulation Results": `V̄ = V_max = 1 m/s`,
//! `ū = 1.5 rad/s`, `d₀ = 1 m`, `ε = 0.5`, `C = 2.5`, `δ = 0.5`, `γ = 1`) plus choices for
//! what the thesis leaves open (the R2 heading tolerance `ε̄`, the R1 tolerance, the goal
//! tolerance, the pure-pursuit law of mode M2), each justified on its field.

use aviary_interfaces::scenario::FieldError;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::switching_rules::SwitchingRules;

/// The pure-pursuit law of mode M2 ("pure pursuit to destination G with maximum speed";
/// the thesis gives no formula). Both turn along the steering map of ch. 5 eq.
/// `equ:ch5:u_pp`, `F(a, G − s)` (the unit vector ⟂ `a` towards the goal), at a rate
/// bounded by `ū`; `θ` [rad] is the angle from `a` to `G − s`.
///
/// Scenario key `pursuit`: `"max_rate"` or `{ proportional = { gain = 2.0 } }`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum PursuitLaw {
    /// `u = min(ū, θ/dt) F(a, G − s)`: the fastest turn (`ū`) that does not overshoot the
    /// goal direction within a step (the discrete form of the sliding motion on the
    /// heading; `pure_pursuit::pure_pursuit_rate`). The default: the vehicle points at
    /// `G` as soon as the turn allows, which is what Assumption 1 (`a(τ)` directed at
    /// `G` when M1 starts) needs.
    #[default]
    MaxRate,
    /// `u = min(ū, k θ) F(a, G − s)` with `gain` `k` [1/s] > 0: a smooth exponential
    /// approach of the goal direction (time constant 1/k) once within `ū/k` rad of it.
    Proportional {
        /// `k` [1/s].
        gain: f64,
    },
}

/// Parameters of the chapter-4 strategy (thesis ch. 4 names). Validate with
/// [`Ch4Params::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Ch4Params {
    /// `V̄` [m/s]: the speed of both modes (eq. `equ:ch4:navigationLaw3D`, and M2's
    /// "maximum speed") (`V_bar`). Default 1.0 (= `V_max` in the thesis simulations);
    /// must not exceed the vehicle model's `V_max`.
    #[serde(rename = "V_bar")]
    pub v_bar: f64,
    /// `ū` [rad/s]: bound on `‖u‖` (eq. `equ:ch4:model3D`) and the magnitude of the
    /// avoidance law. Default 1.5 (thesis); must not exceed the vehicle model's `ū`.
    /// `R_min = V̄/ū` = 0.67 m at the defaults.
    pub u_bar: f64,
    /// `d₀` [m]: desired distance to the obstacle in M1 (`d₀ > d_safe > 0`). Default 1.0.
    pub d0: f64,
    /// `ε` [m]: R2 fires within `d ≤ d₀ + ε`; also the guard band below `d₀` (see
    /// `reactive_ch4`). Default 0.5. Must satisfy `ε < d₀` and `d₀ + ε < C`.
    pub epsilon: f64,
    /// `C` [m] (`C`): R1 threshold distance. Default 2.5. Must exceed `d₀ + ε`.
    #[serde(rename = "C")]
    pub c: f64,
    /// `δ` [m]: saturation width of `χ`. Default 0.5.
    pub delta: f64,
    /// `γ` [1/s]: slope of `χ`. Default 1.0.
    pub gamma: f64,
    /// `ε̄` [rad]: R2 heading tolerance, `acos(a·(G − s)/‖G − s‖) < ε̄` (the thesis says
    /// "directed towards the destination"; the ch. 5 remark gives the tolerance form).
    /// Default 0.05 rad (2.9°): the sliding mode switches the heading by `ū dt` = 0.015
    /// rad per 10 ms step and the goal direction moves by ≤ `V̄ dt/‖G − s‖`, so the angle
    /// cannot step over a cone of half-width 0.05 rad while it sweeps through the goal
    /// direction (`G ∈ P_av` by Assumption 1); the pursuit that follows has at most
    /// 0.05 rad left to turn (33 ms at `ū`).
    pub epsilon_bar: f64,
    /// R1 tolerance [m] (`c_tolerance`): R1 fires for `d ≤ C + r1_tolerance` and `ḋ < 0` (the ch. 5
    /// remark; the ch. 4 "`d(τ) = C`" cannot be met exactly by sampled distances).
    /// Default 0.05 m: five 10 ms steps at 1 m/s, 1.5 frames of a 30 Hz sensor.
    #[serde(rename = "c_tolerance")]
    pub r1_tolerance: f64,
    /// Goal tolerance [m]: within it the goal counts as reached and the vehicle stops
    /// (`V = 0`, `u = 0`) until the goal moves. The thesis asks `s(t_f) = G`, which a
    /// vehicle at `V̄ > 0` with `R_min > 0` can only pass through; the pursuit heads
    /// straight at `G` (`F` = 0 on the goal direction), so any tolerance above the
    /// distance of one step, `V̄ dt` (0.01 m), is met. Default 0.05 m. `aviary check`
    /// requires `goal_tolerance ≥ V̄ dt / 2` for the scenario's planning step `dt` (a
    /// sample of the straight pursuit falls that close to `G`).
    pub goal_tolerance: f64,
    /// The pursuit law of mode M2. Default [`PursuitLaw::MaxRate`].
    pub pursuit: PursuitLaw,
}

impl Default for Ch4Params {
    fn default() -> Self {
        Self {
            v_bar: 1.0,
            u_bar: 1.5,
            d0: 1.0,
            epsilon: 0.5,
            c: 2.5,
            delta: 0.5,
            gamma: 1.0,
            epsilon_bar: 0.05,
            r1_tolerance: 0.05,
            goal_tolerance: 0.05,
            pursuit: PursuitLaw::MaxRate,
        }
    }
}

/// A [`Ch4Params`] field out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Ch4ParamsError {
    /// `field` holds `value`, which violates `requirement`.
    #[error("Ch4Params.{field} = {value}: must be {requirement}")]
    Invalid {
        /// Name of the offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The violated requirement.
        requirement: &'static str,
    },
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), Ch4ParamsError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(Ch4ParamsError::Invalid {
            field,
            value,
            requirement,
        })
    }
}

impl Ch4Params {
    /// Checks every field, then the cross rules `ε < d₀` and `d₀ + ε < C`; the error
    /// names the first offending field.
    pub fn validate(&self) -> Result<(), Ch4ParamsError> {
        let positive = "finite and > 0";
        check("v_bar", self.v_bar, self.v_bar > 0.0, positive)?;
        check("u_bar", self.u_bar, self.u_bar > 0.0, positive)?;
        check("d0", self.d0, self.d0 > 0.0, positive)?;
        check("epsilon", self.epsilon, self.epsilon > 0.0, positive)?;
        check("c", self.c, self.c > 0.0, positive)?;
        check("delta", self.delta, self.delta > 0.0, positive)?;
        check("gamma", self.gamma, self.gamma > 0.0, positive)?;
        check(
            "epsilon_bar",
            self.epsilon_bar,
            self.epsilon_bar > 0.0 && self.epsilon_bar < std::f64::consts::PI,
            "in (0, pi) rad",
        )?;
        check(
            "r1_tolerance",
            self.r1_tolerance,
            self.r1_tolerance >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "goal_tolerance",
            self.goal_tolerance,
            self.goal_tolerance > 0.0,
            positive,
        )?;
        if let PursuitLaw::Proportional { gain } = self.pursuit {
            check("pursuit.gain", gain, gain > 0.0, positive)?;
        }
        check("epsilon", self.epsilon, self.epsilon < self.d0, "< d0")?;
        check("c", self.c, self.c > self.d0, "> d0")?;
        check(
            "c",
            self.c,
            self.d0 + self.epsilon < self.c,
            "> d0 + epsilon",
        )?;
        Ok(())
    }

    /// [`Ch4Params::validate`] as a scenario [`FieldError`], the field under its
    /// scenario key (`V_bar`, `C`, `pursuit.proportional.gain`, …).
    pub fn check(&self) -> Result<(), FieldError> {
        self.validate().map_err(
            |Ch4ParamsError::Invalid {
                 field,
                 value,
                 requirement,
             }| {
                FieldError::new(
                    scenario_key(field),
                    format!("{value}: must be {requirement}"),
                )
            },
        )
    }

    /// `R_min = V̄/ū` [m]: the turning radius of both laws at full turn.
    pub fn min_turn_radius(&self) -> f64 {
        self.v_bar / self.u_bar
    }
}

/// The scenario key of a [`Ch4Params`] field (its serde name).
fn scenario_key(field: &str) -> &str {
    match field {
        "v_bar" => "V_bar",
        "c" => "C",
        "r1_tolerance" => "c_tolerance",
        "pursuit.gain" => "pursuit.proportional.gain",
        f => f,
    }
}

impl From<&Ch4Params> for SwitchingRules {
    fn from(p: &Ch4Params) -> Self {
        Self {
            c: p.c,
            r1_tolerance: p.r1_tolerance,
            d0: p.d0,
            epsilon: p.epsilon,
            epsilon_bar: p.epsilon_bar,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_thesis_values_and_valid() {
        let p = Ch4Params::default();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(
            (p.v_bar, p.u_bar, p.d0, p.epsilon, p.c, p.delta, p.gamma),
            (1.0, 1.5, 1.0, 0.5, 2.5, 0.5, 1.0)
        );
        assert!((p.min_turn_radius() - 2.0 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn errors_name_the_field() {
        let d = Ch4Params::default();
        let cases: [(&str, Ch4Params); 9] = [
            ("u_bar", Ch4Params { u_bar: 0.0, ..d }),
            (
                "u_bar",
                Ch4Params {
                    u_bar: f64::NAN,
                    ..d
                },
            ),
            ("v_bar", Ch4Params { v_bar: -1.0, ..d }),
            // ε < d₀.
            (
                "epsilon",
                Ch4Params {
                    epsilon: 1.0,
                    c: 5.0,
                    ..d
                },
            ),
            // d₀ + ε < C.
            ("c", Ch4Params { c: 1.5, ..d }),
            ("c", Ch4Params { c: 1.2, ..d }),
            (
                "epsilon_bar",
                Ch4Params {
                    epsilon_bar: 0.0,
                    ..d
                },
            ),
            (
                "goal_tolerance",
                Ch4Params {
                    goal_tolerance: f64::INFINITY,
                    ..d
                },
            ),
            (
                "pursuit.gain",
                Ch4Params {
                    pursuit: PursuitLaw::Proportional { gain: 0.0 },
                    ..d
                },
            ),
        ];
        for (field, params) in cases {
            match params.validate() {
                Err(Ch4ParamsError::Invalid { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}
