//! Sensing parameters and their validation.

use crate::distance_rate::DistanceRateParams;
use crate::obstacle_memory::MemoryParams;
use crate::safe_direction::SafeDirectionParams;

/// All sensing parameters. `Copy`; validate with [`SensingParams::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingParams {
    /// Points closer to the sensor are dropped [m]. Default 0.1 m (D435 minimum depth is
    /// ≈ 0.1–0.3 m; closer returns are noise or the vehicle itself).
    pub min_range: f64,
    /// Points farther from the sensor are dropped [m]. Default 8 m.
    pub max_range: f64,
    /// Obstacle memory.
    pub memory: MemoryParams,
    /// `ḋ` estimator.
    pub rate: DistanceRateParams,
    /// Safe direction `i_T`.
    pub safe_direction: SafeDirectionParams,
}

impl Default for SensingParams {
    fn default() -> Self {
        Self {
            min_range: 0.1,
            max_range: 8.0,
            memory: MemoryParams::default(),
            rate: DistanceRateParams::default(),
            safe_direction: SafeDirectionParams::default(),
        }
    }
}

/// A [`SensingParams`] field out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SensingParamsError {
    /// `field` holds `value`, which violates `requirement`.
    #[error("SensingParams.{field} = {value}: must be {requirement}")]
    Invalid {
        /// Path of the offending field, e.g. `memory.voxel_size`.
        field: &'static str,
        /// Its value (a norm for the override direction).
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
) -> Result<(), SensingParamsError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(SensingParamsError::Invalid {
            field,
            value,
            requirement,
        })
    }
}

impl SensingParams {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), SensingParamsError> {
        check(
            "min_range",
            self.min_range,
            self.min_range >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "max_range",
            self.max_range,
            self.max_range > self.min_range,
            "finite and > min_range",
        )?;
        let m = &self.memory;
        check(
            "memory.voxel_size",
            m.voxel_size,
            m.voxel_size > 0.0,
            "finite and > 0",
        )?;
        check(
            "memory.horizon",
            m.horizon,
            m.horizon >= 0.0,
            "finite and >= 0",
        )?;
        check("memory.radius", m.radius, m.radius > 0.0, "finite and > 0")?;
        let r = &self.rate;
        check(
            "rate.time_constant",
            r.time_constant,
            r.time_constant >= 0.0,
            "finite and >= 0",
        )?;
        check("rate.max_gap", r.max_gap, r.max_gap > 0.0, "finite and > 0")?;
        check(
            "rate.max_rate",
            r.max_rate,
            r.max_rate > 0.0,
            "finite and > 0",
        )?;
        let s = &self.safe_direction;
        check(
            "safe_direction.cluster_radius",
            s.cluster_radius,
            s.cluster_radius > 0.0,
            "finite and > 0",
        )?;
        check(
            "safe_direction.tie_tolerance",
            s.tie_tolerance,
            s.tie_tolerance >= 0.0,
            "finite and >= 0",
        )?;
        let n = s.candidates as f64;
        check("safe_direction.candidates", n, s.candidates >= 4, ">= 4")?;
        if let Some(d) = s.override_direction {
            let norm = d.norm();
            check(
                "safe_direction.override_direction",
                norm,
                norm > 0.0,
                "finite and non-zero",
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::math::Vec3;

    #[test]
    fn defaults_valid_and_errors_name_fields() {
        assert_eq!(SensingParams::default().validate(), Ok(()));
        let mut p = SensingParams::default();
        p.memory.voxel_size = 0.0;
        assert!(matches!(
            p.validate(),
            Err(SensingParamsError::Invalid {
                field: "memory.voxel_size",
                ..
            })
        ));
        let mut p = SensingParams::default();
        p.safe_direction.override_direction = Some(Vec3::zeros());
        assert!(matches!(
            p.validate(),
            Err(SensingParamsError::Invalid {
                field: "safe_direction.override_direction",
                ..
            })
        ));
        let p = SensingParams {
            max_range: 0.05,
            ..Default::default()
        };
        assert!(matches!(
            p.validate(),
            Err(SensingParamsError::Invalid {
                field: "max_range",
                ..
            })
        ));
    }
}
