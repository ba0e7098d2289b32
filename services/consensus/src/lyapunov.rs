//! The Lyapunov function `V(E)` of thesis eq. `equ:ch8:lyap` over a set of agents,
//! from their states and the [`FlockingState`] records the law produced for them at the
//! same step (so it can be evaluated on a recording):
//!
//! ```text
//! V = Σ_i U_i + Σ_i 1ᵀ K1 ln cosh(e_Θ,i) + ½ Σ_i ė_Θ,iᵀ ė_Θ,i + ½ Σ_i v_i²
//! e_Θ = wrap(Θ − Θ_f),   ė_Θ = Ω − Θ̇_f
//! ```
//!
//! `U_i` is the record's `potential` (`U_{i,α} + U_{i,G}`; `Σ_i U_{i,α}` is the total
//! pair potential, see [`crate::potentials`]); `e_Θ` is wrapped as the law wraps it
//! ([`crate::flocking_law`]). For `m = 2` only the `ψ` components count (`1_{m−1}`).

use aviary_interfaces::msgs::{AgentState, FlockingState};

use crate::flocking_params::FlockingParams;
use crate::orientation::{wrap_angle, Dims};
use crate::potentials::ln_cosh;

/// The four sums of eq. `equ:ch8:lyap`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LyapunovTerms {
    /// `Σ U_i`.
    pub potential: f64,
    /// `Σ 1ᵀ K1 ln cosh(e_Θ)`.
    pub orientation: f64,
    /// `½ Σ ė_Θᵀ ė_Θ`.
    pub orientation_rate: f64,
    /// `½ Σ v²`.
    pub speed: f64,
}

impl LyapunovTerms {
    /// `V(E)`.
    pub fn total(&self) -> f64 {
        self.potential + self.orientation + self.orientation_rate + self.speed
    }
}

/// Why [`lyapunov`] could not evaluate `V`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LyapunovError {
    /// The two slices differ in length.
    #[error("{states} states but {records} flocking records")]
    LengthMismatch {
        /// States given.
        states: usize,
        /// Records given.
        records: usize,
    },
    /// Element `index` pairs different vehicles.
    #[error("element {index}: state of vehicle {state} paired with the record of {record}")]
    VehicleMismatch {
        /// Index in both slices.
        index: usize,
        /// The state's vehicle.
        state: u32,
        /// The record's vehicle.
        record: u32,
    },
    /// A value that enters `V` is not finite.
    #[error("vehicle {vehicle}: non-finite {field}")]
    NonFinite {
        /// The agent.
        vehicle: u32,
        /// Which value.
        field: &'static str,
    },
}

/// `V(E)` (eq. `equ:ch8:lyap`) of the agents `states[i]` with their records
/// `flocking[i]` (same vehicle, same step).
pub fn lyapunov(
    params: &FlockingParams,
    states: &[AgentState],
    flocking: &[FlockingState],
) -> Result<LyapunovTerms, LyapunovError> {
    if states.len() != flocking.len() {
        return Err(LyapunovError::LengthMismatch {
            states: states.len(),
            records: flocking.len(),
        });
    }
    let channels: &[usize] = match params.dims() {
        Dims::Two => &[1],
        Dims::Three => &[0, 1],
    };
    let mut terms = LyapunovTerms::default();
    for (index, (s, f)) in states.iter().zip(flocking).enumerate() {
        if s.vehicle != f.vehicle {
            return Err(LyapunovError::VehicleMismatch {
                index,
                state: s.vehicle,
                record: f.vehicle,
            });
        }
        let non_finite = |field| LyapunovError::NonFinite {
            vehicle: s.vehicle,
            field,
        };
        if !f.potential.is_finite() {
            return Err(non_finite("potential"));
        }
        if !s.speed.is_finite() {
            return Err(non_finite("speed"));
        }
        terms.potential += f.potential;
        terms.speed += 0.5 * s.speed * s.speed;
        for &k in channels {
            let e = wrap_angle(s.angles[k] - f.theta_f[k]);
            let e_rate = s.angle_rates[k] - f.theta_f_rate[k];
            if !(e.is_finite() && e_rate.is_finite()) {
                return Err(non_finite("orientation error"));
            }
            terms.orientation += params.k1[k] * ln_cosh(e);
            terms.orientation_rate += 0.5 * e_rate * e_rate;
        }
    }
    Ok(terms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn pair(
        vehicle: u32,
        speed: f64,
        angles: [f64; 2],
        rates: [f64; 2],
        u: f64,
        theta_f: [f64; 2],
    ) -> (AgentState, FlockingState) {
        (
            AgentState {
                vehicle,
                speed,
                angles,
                angle_rates: rates,
                ..AgentState::default()
            },
            FlockingState {
                vehicle,
                potential: u,
                theta_f,
                ..FlockingState::default()
            },
        )
    }

    #[test]
    fn zero_at_the_origin_positive_elsewhere_and_additive() {
        let p = FlockingParams::default();
        let (s0, f0) = pair(0, 0.0, [0.0, 2.0 * PI], [0.0, 0.0], 0.0, [0.0, 0.0]);
        let v0 = lyapunov(&p, &[s0], &[f0]).expect("V");
        assert!(
            v0.total().abs() < 1e-15,
            "whole turns count as aligned: {v0:?}"
        );
        let (s1, f1) = pair(1, -2.0, [0.4, -1.0], [0.5, 0.0], 3.0, [0.1, 0.2]);
        let v1 = lyapunov(&p, &[s1], &[f1]).expect("V");
        assert_eq!(v1.potential, 3.0);
        assert_eq!(v1.speed, 2.0);
        assert_eq!(v1.orientation_rate, 0.125);
        let expected = 0.25 * (ln_cosh(0.3) + ln_cosh(-1.2));
        assert!((v1.orientation - expected).abs() < 1e-15);
        let both = lyapunov(&p, &[s0, s1], &[f0, f1]).expect("V");
        assert!((both.total() - v0.total() - v1.total()).abs() < 1e-15);
        // In the plane only ψ counts.
        let planar = FlockingParams { dims: 2, ..p };
        let v = lyapunov(&planar, &[s1], &[f1]).expect("V");
        assert!((v.orientation - 0.25 * ln_cosh(-1.2)).abs() < 1e-15);
        assert_eq!(v.orientation_rate, 0.0);
    }

    #[test]
    fn mismatches_and_non_finite_values_are_errors() {
        let p = FlockingParams::default();
        let (s, f) = pair(0, 1.0, [0.0; 2], [0.0; 2], 1.0, [0.0; 2]);
        assert!(matches!(
            lyapunov(&p, &[s], &[]),
            Err(LyapunovError::LengthMismatch { .. })
        ));
        let other = FlockingState { vehicle: 5, ..f };
        assert!(matches!(
            lyapunov(&p, &[s], &[other]),
            Err(LyapunovError::VehicleMismatch { .. })
        ));
        let nan = AgentState {
            speed: f64::NAN,
            ..s
        };
        assert!(matches!(
            lyapunov(&p, &[nan], &[f]),
            Err(LyapunovError::NonFinite { .. })
        ));
        let nan = FlockingState {
            theta_f: [f64::NAN, 0.0],
            ..f
        };
        assert!(lyapunov(&p, &[s], &[nan]).is_err());
    }
}
