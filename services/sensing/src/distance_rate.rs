//! `ḋ` by finite differences over stamps, with an optional first-order filter.
//!
//! `ḋ_raw = (d_k − d_{k−1}) / (t_k − t_{k−1})`, filtered by
//! `ḋ_k = ḋ_{k−1} + α (ḋ_raw − ḋ_{k−1})`, `α = Δt/(τ + Δt)` (exact-discretised first-order
//! lag of time constant τ; τ = 0 gives the raw difference).
//!
//! Robustness: the first sample, a gap longer than `max_gap`, a stamp that goes backwards
//! and a jump `|ḋ_raw| > max_rate` (the nearest point switched to another surface) all
//! restart the estimate from the kinematic value `ḋ = v·(p − p_nearest)/d` — the exact
//! rate for a static obstacle — instead of differencing across the discontinuity.
//! A repeated stamp keeps the previous estimate.

/// Rate-estimator parameters. `Copy`; checked by `SensingParams::validate`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceRateParams {
    /// Filter time constant τ [s]; 0 = no filter. Default 0.05 s (≈ 1.5 frames at 30 Hz).
    pub time_constant: f64,
    /// Longest stamp gap [s] differenced; longer restarts. Default 0.5 s.
    pub max_gap: f64,
    /// Largest plausible |ḋ| [m/s]; larger raw differences restart. Default 5 m/s
    /// (10 × the ch. 5 cruise speed).
    pub max_rate: f64,
}

impl Default for DistanceRateParams {
    fn default() -> Self {
        Self {
            time_constant: 0.05,
            max_gap: 0.5,
            max_rate: 5.0,
        }
    }
}

/// Estimator state: last `(stamp [s], d [m])` and the current `ḋ` [m/s].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DistanceRate {
    last: Option<(f64, f64)>,
    rate: f64,
}

impl DistanceRate {
    /// Feeds `d` [m] at `stamp` [s]; `kinematic_rate` [m/s] is the restart value
    /// (`v·(p − p_nearest)/d`). Returns `ḋ` [m/s].
    pub fn update(
        &mut self,
        stamp: f64,
        d: f64,
        kinematic_rate: f64,
        params: &DistanceRateParams,
    ) -> f64 {
        match self.last {
            Some((t0, _)) if stamp == t0 => return self.rate,
            Some((t0, d0)) if stamp > t0 && stamp - t0 <= params.max_gap => {
                let dt = stamp - t0;
                let raw = (d - d0) / dt;
                if raw.abs() <= params.max_rate {
                    let alpha = if params.time_constant > 0.0 {
                        dt / (params.time_constant + dt)
                    } else {
                        1.0
                    };
                    self.rate += alpha * (raw - self.rate);
                } else {
                    self.rate = kinematic_rate;
                }
            }
            _ => self.rate = kinematic_rate,
        }
        self.last = Some((stamp, d));
        self.rate
    }

    /// Forgets the history (no obstacle known); the next sample restarts.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Current `ḋ` [m/s].
    pub fn rate(&self) -> f64 {
        self.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_sample_gap_and_jump_restart_from_kinematics() {
        let p = DistanceRateParams::default();
        let mut r = DistanceRate::default();
        assert_eq!(r.update(0.0, 2.0, -0.4, &p), -0.4);
        let x = r.update(0.1, 1.95, 0.0, &p);
        assert!(x < -0.4 && x > -0.5, "{x}");
        assert_eq!(r.update(0.1, 1.0, 0.0, &p), x, "repeated stamp");
        assert_eq!(
            r.update(0.2, 0.5, 0.3, &p),
            0.3,
            "jump of -14.5 m/s restarts"
        );
        assert_eq!(r.update(2.0, 0.5, -0.2, &p), -0.2, "gap restarts");
        assert_eq!(r.update(1.0, 0.5, 0.1, &p), 0.1, "stamp backwards restarts");
    }
}
