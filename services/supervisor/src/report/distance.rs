//! Distance to the nearest obstacle over time: the true clearance (sim ground truth)
//! beside the sensed `d` the planner was given, with the strategy's `d₀` and `C` and
//! the success criterion `d_safe` as horizontal lines.

use super::data::RunData;
use super::plot::{Panel, Plot, C_LINE, D0, D_SAFE};
use super::{thin, Figure};

/// The distance figure.
pub struct Distance;

impl Figure for Distance {
    fn name(&self) -> &'static str {
        "distance"
    }

    fn caption(&self) -> &'static str {
        "Distance to the nearest obstacle: true clearance (State.clearance, centre of mass to \
         the nearest surface) and sensed d (Perception.distance; gaps: nothing seen; ch. 4: the \
         d the law used). Dashed: d₀ (desired distance in avoidance), C (R1 switching \
         threshold), d_safe (success criterion min_clearance)."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        if run.is_swarm() {
            return None;
        }
        let th = &run.thresholds;
        let panels = run
            .vehicles
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let mut p = Panel::new(v.name.clone(), "t [s]", "distance [m]");
                let clearance = v.states.iter().map(|s| (s.t, s.clearance)).collect();
                p.line(
                    format!("v{i}/clearance"),
                    "true clearance",
                    (0, 114, 178),
                    thin(clearance),
                );
                let sensed: Vec<(f64, f64)> = if v.perception.iter().any(|(_, d)| d.is_finite()) {
                    v.perception.clone()
                } else {
                    v.avoidance.iter().map(|(t, _, d)| (*t, *d)).collect()
                };
                p.line(
                    format!("v{i}/sensed"),
                    "sensed d",
                    (213, 94, 0),
                    thin(sensed),
                );
                p.hline(&format!("v{i}/d0"), "d₀", D0, th.d0);
                p.hline(&format!("v{i}/C"), "C", C_LINE, th.c);
                p.hline(&format!("v{i}/d_safe"), "d_safe", D_SAFE, Some(th.d_safe));
                if v.states.iter().all(|s| !s.clearance.is_finite()) {
                    p.note = Some("no obstacle in the world".into());
                }
                p
            })
            .collect::<Vec<_>>();
        Some(Plot {
            title: format!("Distance to the nearest obstacle — {}", run.scenario.name),
            rows: panels.len(),
            cols: 1,
            panels,
        })
    }
}
