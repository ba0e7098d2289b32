//! The scenarios that size Aviary's topics in the benchmarks: the shipped default
//! scenario, with its camera enlarged until a vehicle's cloud topic holds the
//! benchmark's cloud (`Topics::new` sizes the cloud topic from
//! `Scenario::max_cloud_points`).

use aviary_interfaces::scenario::{Scenario, ScenarioError};

/// `sim/scenarios/default.toml`, compiled in.
pub const DEFAULT_SCENARIO: &str = include_str!("../../sim/scenarios/default.toml");

/// Camera width used for enlarged cameras [px].
const WIDE: u32 = 128;

/// The default scenario, with vehicle 0's camera enlarged to hold `points` points
/// when it does not already (a `128 × ceil(points / 128)` image). Validated like
/// any scenario file.
pub fn scenario_for(points: usize) -> Result<Scenario, ScenarioError> {
    let mut s = Scenario::from_toml_str(DEFAULT_SCENARIO, "sim/scenarios/default.toml")?;
    if s.max_cloud_points() < points {
        for v in &mut s.vehicles {
            v.camera.width = WIDE;
            v.camera.height = points.div_ceil(WIDE as usize) as u32;
        }
    }
    let text = s.to_toml_string()?;
    Scenario::from_toml_str(&text, "aviary-bench scenario")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_camera_kept_when_large_enough() {
        let s = scenario_for(1).expect("scenario");
        assert_eq!(s.max_cloud_points(), 160 * 120);
    }

    #[test]
    fn camera_grows_to_hold_the_cloud() {
        // 64 KiB fits the default 160 × 120 camera; 1 MiB needs 128 × 683.
        assert_eq!(
            scenario_for(5461).expect("scenario").max_cloud_points(),
            19200
        );
        let s = scenario_for(87381).expect("scenario");
        assert_eq!(s.max_cloud_points(), 128 * 683);
    }
}
