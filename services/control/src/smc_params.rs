//! Parameters of the sliding-mode / differential-flatness tracking controller.

use aviary_interfaces::math::{Vec3, GRAVITY};

/// Gains and limits of the thesis' SMC tracking law (ch7 eq. `acc_cmd`).
///
/// A plain `Copy` value; check it with [`SmcParams::validate`] before flying.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmcParams {
    /// Diagonal of K₁ (ch5's C₁), the sliding-surface position gain [1/s]; per world
    /// axis x, y, z. Thesis ch5 experiments: (1.3, 1.3, 3.5).
    pub k1: Vec3,
    /// Diagonal of K₂ (ch5's C₂), the reaching-law gain [m/s²]; per world axis.
    /// Thesis ch5 experiments: (2.0, 2.0, 4.0).
    pub k2: Vec3,
    /// Steepness μ of the tanh saturations [1/m for μ e_c, s/m for μ σ]. Default 1.0.
    pub mu: f64,
    /// Gravitational acceleration g [m/s²]. Default 9.81 (thesis).
    pub gravity: f64,
    /// Vehicle mass m [kg], turning the mass-normalised thrust T into F = m T [N].
    pub mass: f64,
    /// Largest angle between z_B,des and world up [rad], in (0, π/2); `None` (default)
    /// applies the thesis law unmodified.
    pub max_tilt: Option<f64>,
    /// Lowest collective thrust commanded [N], ≥ 0. Default 0.
    pub thrust_min: f64,
    /// Highest collective thrust commanded [N]; may be +∞. Default +∞ (set it to the
    /// vehicle's 4 k_f ω_max²).
    pub thrust_max: f64,
}

/// An [`SmcParams`] field that fails [`SmcParams::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SmcParamsError {
    /// A field that must be finite and strictly positive is not.
    #[error("SMC parameter `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Field name, e.g. `"k1.z"` or `"mu"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// `max_tilt` is outside (0, π/2).
    #[error("SMC parameter `max_tilt` must be in (0, π/2) rad, got {value}")]
    MaxTilt {
        /// The offending value [rad].
        value: f64,
    },
    /// `thrust_min` is negative or not finite, or `thrust_max` is not above it.
    #[error("SMC parameters `thrust_min` = {min} N, `thrust_max` = {max} N: need 0 <= thrust_min < thrust_max")]
    ThrustLimits {
        /// `thrust_min` [N].
        min: f64,
        /// `thrust_max` [N].
        max: f64,
    },
}

impl SmcParams {
    /// The thesis ch5 experiment gains K₁ = diag(1.3, 1.3, 3.5), K₂ = diag(2, 2, 4),
    /// g = 9.81, for a vehicle of `mass` [kg]; no tilt limit, thrust in [0, ∞).
    ///
    /// μ is not given in the thesis for the controller; μ = 1 is chosen so that for
    /// small errors σ ≈ e_V + K₁ e_c, exactly ch5's linear surface with C₁ = K₁. The
    /// linearised loop then has real poles −μK₁ and −μK₂ per axis (−1.3, −2 s⁻¹
    /// horizontally, −3.5, −4 s⁻¹ vertically: no overshoot), the position term
    /// saturates at a velocity correction of K₁ (1.3 m/s, 3.5 m/s) and the feedback
    /// acceleration at K₂ (2 m/s², 4 m/s²).
    pub fn thesis(mass: f64) -> Self {
        Self {
            k1: Vec3::new(1.3, 1.3, 3.5),
            k2: Vec3::new(2.0, 2.0, 4.0),
            mu: 1.0,
            gravity: GRAVITY,
            mass,
            max_tilt: None,
            thrust_min: 0.0,
            thrust_max: f64::INFINITY,
        }
    }

    /// The same parameters with a tilt limit [rad].
    pub fn with_max_tilt(self, max_tilt: f64) -> Self {
        Self {
            max_tilt: Some(max_tilt),
            ..self
        }
    }

    /// The same parameters with collective thrust limits [N].
    pub fn with_thrust_limits(self, thrust_min: f64, thrust_max: f64) -> Self {
        Self {
            thrust_min,
            thrust_max,
            ..self
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SmcParamsError> {
        let positive = [
            ("k1.x", self.k1.x),
            ("k1.y", self.k1.y),
            ("k1.z", self.k1.z),
            ("k2.x", self.k2.x),
            ("k2.y", self.k2.y),
            ("k2.z", self.k2.z),
            ("mu", self.mu),
            ("gravity", self.gravity),
            ("mass", self.mass),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SmcParamsError::NotPositive { field, value });
            }
        }
        if let Some(value) = self.max_tilt {
            if !(value > 0.0 && value < std::f64::consts::FRAC_PI_2) {
                return Err(SmcParamsError::MaxTilt { value });
            }
        }
        let (min, max) = (self.thrust_min, self.thrust_max);
        if !(min.is_finite() && min >= 0.0 && max > min) {
            return Err(SmcParamsError::ThrustLimits { min, max });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_defaults_validate() {
        let p = SmcParams::thesis(1.0);
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.with_max_tilt(0.6).validate(), Ok(()));
        assert_eq!(p.with_thrust_limits(0.5, 20.0).validate(), Ok(()));
    }

    #[test]
    fn validate_names_the_bad_field() {
        let good = SmcParams::thesis(1.0);
        let cases = [
            (
                "k1.z",
                SmcParams {
                    k1: Vec3::new(1.0, 1.0, 0.0),
                    ..good
                },
            ),
            (
                "k2.x",
                SmcParams {
                    k2: Vec3::new(f64::NAN, 1.0, 1.0),
                    ..good
                },
            ),
            ("mu", SmcParams { mu: -1.0, ..good }),
            ("mass", SmcParams { mass: 0.0, ..good }),
            ("max_tilt", good.with_max_tilt(2.0)),
            ("thrust_min", good.with_thrust_limits(5.0, 1.0)),
        ];
        for (field, params) in cases {
            let err = params.validate().expect_err(field);
            assert!(err.to_string().contains(field), "{field}: {err}");
        }
    }
}
