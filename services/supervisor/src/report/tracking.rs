//! Tracking error ‖p − p_r‖ of the vehicles that follow a trajectory reference.

use super::data::RunData;
use super::plot::{palette, Panel, Plot};
use super::{thin, Figure};

/// The tracking-error figure.
pub struct Tracking;

impl Figure for Tracking {
    fn name(&self) -> &'static str {
        "tracking"
    }

    fn caption(&self) -> &'static str {
        "Tracking error ‖p − p_r‖: each recorded state's position against the latest \
         TrajectoryReference at or before it (vehicles with a reference topic only)."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        if run.is_swarm() || !run.vehicles.iter().any(|v| v.has_reference) {
            return None;
        }
        let mut p = Panel::new("Tracking error", "t [s]", "‖p − p_r‖ [m]");
        for (i, v) in run
            .vehicles
            .iter()
            .enumerate()
            .filter(|(_, v)| v.has_reference)
        {
            p.line(
                format!("v{i}/tracking_error"),
                v.name.clone(),
                palette(i),
                thin(errors(v)),
            );
        }
        Some(Plot {
            title: format!("Tracking error — {}", run.scenario.name),
            rows: 1,
            cols: 1,
            panels: vec![p],
        })
    }
}

/// `(t, ‖p − p_r‖)` per state that has a reference at or before it.
pub fn errors(v: &super::data::VehicleData) -> Vec<(f64, f64)> {
    v.states
        .iter()
        .filter_map(|s| {
            let k = v.references.partition_point(|r| r.t <= s.t);
            let r = v.references.get(k.checked_sub(1)?)?;
            let e: f64 = (0..3)
                .map(|j| (s.position[j] - r.position[j]).powi(2))
                .sum();
            Some((s.t, e.sqrt()))
        })
        .collect()
}
