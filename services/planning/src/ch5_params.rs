//! Parameters of the chapter-5 reactive planner, under the thesis's names.
//!
//! This one struct is the `[strategy]` table of a `kind = "reactive_ch5"` scenario
//! (serde names in brackets below are the scenario keys, the thesis's names), with one
//! set of defaults and one validator ([`Ch5Params::validate`], which `aviary check`
//! runs through [`crate::strategies`]).
//!
//! Defaults: the ch. 5 experiment values (`V̄ = 0.5 m/s`, `Ω_max = 5`, `c_v = 4`,
//! `d₀ = 0.5 m`, `C = 0.75 m`, `δ = 0.35`, `γ = 0.5`) plus choices for the quantities
//! the thesis leaves open (`μ`, `ε`, `ε̄`, the R1 tolerance, goal tolerance, hover
//! speed, the reference yaw), each justified on its field.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::scenario::FieldError;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::reference_model::ReferenceModel;

/// How the planner obtains `d` and `ḋ` between (and at) obstacle observations
/// (scenario key `distance_source`: `"reference_gradient"` or `"observed"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum DistanceSource {
    /// `d = ‖p_r − p_nearest‖` from the reference position (the thesis defines `d` from
    /// `p_r`) and the latest observed nearest point, recomputed at every planner step;
    /// `ḋ = V s_r·(p_r − p_nearest)/d`, the exact rate of the distance to a static obstacle
    /// (∇d = (p − p_nearest)/d at a unique nearest point). Noise-free, no lag, and defined
    /// at the first observation. Assumes static obstacles.
    #[default]
    ReferenceGradient,
    /// `d` and `ḋ` as observed (from the vehicle's measured position, ḋ by finite
    /// differences in sensing): follows moving obstacles, but lags and carries the tracking
    /// error `p − p_r`.
    Observed,
}

/// Reference yaw `ψ_r` (scenario key `yaw_deg`: a number of degrees for
/// [`YawMode::Fixed`], absent for [`YawMode::AlignWithHeading`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum YawMode {
    /// Constant `ψ_r` [rad]; the thesis experiments used `ψ_r = 0`.
    Fixed(f64),
    /// `ψ_r = atan2(s_r,y, s_r,x)`: body x along the heading (camera looking where the
    /// vehicle goes); the last value is held while `s_r` is vertical. The default: the
    /// depth camera looks along body x, so a camera-sensed planner must face its course
    /// (the thesis experiments fixed ψ_r = 0 with the course along x).
    #[default]
    AlignWithHeading,
}

/// `yaw_deg` ↔ [`YawMode`]: degrees in the scenario, radians in the planner.
mod yaw_deg {
    use super::YawMode;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(yaw: &YawMode, s: S) -> Result<S::Ok, S::Error> {
        match yaw {
            YawMode::Fixed(rad) => Some(rad.to_degrees()),
            YawMode::AlignWithHeading => None,
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<YawMode, D::Error> {
        Ok(match Option::<f64>::deserialize(d)? {
            Some(deg) => YawMode::Fixed(deg.to_radians()),
            None => YawMode::AlignWithHeading,
        })
    }
}

/// Planner parameters (thesis ch. 5 names). Validate with [`Ch5Params::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Ch5Params {
    /// `V̄` [m/s] (`V_bar`): cruise speed of eq. `equ:ch5:V0`. Default 0.5 (ch. 5
    /// experiments).
    #[serde(rename = "V_bar")]
    pub v_bar: f64,
    /// `Ω_max` [1/s] (`Omega_max`): bound on ‖Ω‖ (eq. `equ:ch5:constraints2`). Default 5.0.
    #[serde(rename = "Omega_max")]
    pub omega_max: f64,
    /// `c_v` [m/s²]: speed-rate bound of eq. `equ:ch5:model3D`. Default 4.0.
    pub c_v: f64,
    /// `μ` [thesis: steepness of tanh; units of 1/argument]: used in `V̇`, `V₀` and `Ω_OA`.
    /// Default 5.0 (not given for the planner in the thesis): V reaches V̄ with time
    /// constant 1/(μ c_v) = 0.05 s, V₀ stays ≥ 0.99 V̄ until 0.53 m from the goal, and
    /// `tanh(μσ_d)` saturates for |σ_d| ≳ 0.4 m/s (a smooth version of ch. 4's sgn).
    pub mu: f64,
    /// `d₀` [m]: desired distance to the obstacle in M2. Default 0.5.
    pub d0: f64,
    /// `C` [m]: R1 threshold distance. Default 0.75. Must exceed `d₀ + ε`.
    #[serde(rename = "C")]
    pub c: f64,
    /// `δ` [m]: saturation width of χ. Default 0.35.
    pub delta: f64,
    /// `γ` [1/s]: slope of χ. Default 0.5.
    pub gamma: f64,
    /// `ε` [m]: R2 distance band, `d ≤ d₀ + ε`; also the guard band below `d₀` (see
    /// `reactive_ch5`). Default 0.1 m: `d₀ + ε = 0.6 < C`, so R2 cannot fire at the switch.
    pub epsilon: f64,
    /// `ε̄` [rad]: R2 angle tolerance, `acos(s_r·p_e/‖p_e‖) < ε̄` (ch. 5 remark). Default
    /// 0.1 rad (5.7°): the inward dip after R2 is ≲ (d₀+r)(1 − cos ε̄) ≈ 5 mm for a 0.5 m
    /// sphere, while ε̄ stays well above the heading change per 10 ms step (≈ 5 mrad).
    pub epsilon_bar: f64,
    /// R1 tolerance [m] (`c_tolerance`): R1 fires for `d ≤ C + r1_tolerance` (ch. 5
    /// remark). Default 0.02 m: four 10 ms steps at 0.5 m/s, robust to 30 Hz
    /// observations.
    #[serde(rename = "c_tolerance")]
    pub r1_tolerance: f64,
    /// Goal tolerance [m]: within it the goal counts as reached; `V₀ = 0`, `Ω = 0` until
    /// the goal moves. Default 0.01 m (the approach `V₀ = V̄ tanh(μ‖p_e‖)` is overdamped at
    /// the defaults, so the reference creeps in without overshoot; latching only stops it).
    pub goal_tolerance: f64,
    /// Hover speed [m/s]: below it `s_r(0)` points at the goal instead of along `v(0)`
    /// (ch. 5 remark on initial conditions). Default 0.05 m/s.
    pub hover_speed: f64,
    /// Enables mode M2 (`avoidance`); `false` gives pure pursuit only (for comparison
    /// runs). Default true.
    #[serde(rename = "avoidance")]
    pub avoidance_enabled: bool,
    /// Source of `d`, `ḋ`. Default [`DistanceSource::ReferenceGradient`].
    pub distance_source: DistanceSource,
    /// Reference yaw (`yaw_deg` [deg]). Default [`YawMode::AlignWithHeading`].
    #[serde(rename = "yaw_deg", with = "yaw_deg", skip_serializing_if = "is_align")]
    #[schemars(
        with = "Option<f64>",
        description = "Reference yaw ψ_r [deg], held constant (the thesis experiments \
                       used 0). Absent (the default): ψ_r = atan2(s_r,y, s_r,x), body x \
                       (the depth camera) along the heading."
    )]
    pub yaw: YawMode,
}

impl Default for Ch5Params {
    fn default() -> Self {
        Self {
            v_bar: 0.5,
            omega_max: 5.0,
            c_v: 4.0,
            mu: 5.0,
            d0: 0.5,
            c: 0.75,
            delta: 0.35,
            gamma: 0.5,
            epsilon: 0.1,
            epsilon_bar: 0.1,
            r1_tolerance: 0.02,
            goal_tolerance: 0.01,
            hover_speed: 0.05,
            avoidance_enabled: true,
            distance_source: DistanceSource::ReferenceGradient,
            yaw: YawMode::AlignWithHeading,
        }
    }
}

fn is_align(y: &YawMode) -> bool {
    matches!(y, YawMode::AlignWithHeading)
}

/// A [`Ch5Params`] field out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Ch5ParamsError {
    /// `field` holds `value`, which violates `requirement`.
    #[error("Ch5Params.{field} = {value}: must be {requirement}")]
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
) -> Result<(), Ch5ParamsError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(Ch5ParamsError::Invalid {
            field,
            value,
            requirement,
        })
    }
}

impl Ch5Params {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), Ch5ParamsError> {
        let positive = "finite and > 0";
        check("v_bar", self.v_bar, self.v_bar > 0.0, positive)?;
        check("omega_max", self.omega_max, self.omega_max > 0.0, positive)?;
        check("c_v", self.c_v, self.c_v > 0.0, positive)?;
        check("mu", self.mu, self.mu > 0.0, positive)?;
        check("d0", self.d0, self.d0 > 0.0, positive)?;
        check("c", self.c, self.c > self.d0, "finite and > d0")?;
        check("delta", self.delta, self.delta > 0.0, positive)?;
        check("gamma", self.gamma, self.gamma > 0.0, positive)?;
        check("epsilon", self.epsilon, self.epsilon > 0.0, positive)?;
        check(
            "epsilon",
            self.epsilon,
            self.d0 + self.epsilon < self.c && self.epsilon < self.d0,
            "< C - d0 and < d0",
        )?;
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
        check(
            "hover_speed",
            self.hover_speed,
            self.hover_speed >= 0.0,
            "finite and >= 0",
        )?;
        if let YawMode::Fixed(yaw) = self.yaw {
            check("yaw", yaw, true, "finite")?;
        }
        Ok(())
    }

    /// [`Ch5Params::validate`] as a scenario [`FieldError`], the field under its
    /// scenario name (`V_bar`, `C`, …).
    pub fn check(&self) -> Result<(), FieldError> {
        self.validate().map_err(
            |Ch5ParamsError::Invalid {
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

    /// The speed-equation constants `(c_v, μ)` of the reference model.
    pub fn reference_model(&self) -> ReferenceModel {
        ReferenceModel {
            c_v: self.c_v,
            mu: self.mu,
        }
    }
}

/// The scenario key of a [`Ch5Params`] field (its serde name).
fn scenario_key(field: &str) -> &str {
    match field {
        "v_bar" => "V_bar",
        "omega_max" => "Omega_max",
        "c" => "C",
        "r1_tolerance" => "c_tolerance",
        "yaw" => "yaw_deg",
        "avoidance_enabled" => "avoidance",
        f => f,
    }
}

/// `true` when every component is finite.
pub(crate) fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(Ch5Params::default().validate(), Ok(()));
    }

    #[test]
    fn errors_name_the_field() {
        let cases: [(&str, Ch5Params); 5] = [
            (
                "mu",
                Ch5Params {
                    mu: 0.0,
                    ..Default::default()
                },
            ),
            (
                "c",
                Ch5Params {
                    c: 0.4,
                    ..Default::default()
                },
            ),
            (
                "epsilon",
                Ch5Params {
                    epsilon: 0.3,
                    ..Default::default()
                },
            ),
            (
                "omega_max",
                Ch5Params {
                    omega_max: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "yaw",
                Ch5Params {
                    yaw: YawMode::Fixed(f64::INFINITY),
                    ..Default::default()
                },
            ),
        ];
        for (field, params) in cases {
            match params.validate() {
                Err(Ch5ParamsError::Invalid { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}
