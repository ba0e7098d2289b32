//! Swarm runs (thesis ch8, objective G3): the smallest distance between any two agents
//! at every recorded frame, against the law's safety margin `d_s` (and the desired
//! distance `d_ij`, and the success criterion when it differs from `d_s`).

use super::data::RunData;
use super::plot::{palette, Marker, MarkerKind, Panel, Plot, C_LINE, D0, D_SAFE};
use super::{thin, Figure};

/// The minimum inter-agent distance figure.
pub struct Separation;

impl Figure for Separation {
    fn name(&self) -> &'static str {
        "separation"
    }

    fn caption(&self) -> &'static str {
        "Swarm runs: the smallest distance min ‖q_i − q_j‖ over every pair of agents at every \
         recorded swarm/state frame (each agent's nearest other from a KD-tree, as the run \
         summary judges it); triangle: its minimum over the run. Dashed: d_s (the law's safety \
         margin, objective G3: ‖q_i − q_j‖ > d_s), d_ij (the desired inter-agent distance), \
         and [success.swarm] min_separation where it differs from d_s."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        let w = run.swarm.as_ref()?;
        let mut p = Panel::new(
            "Minimum inter-agent distance",
            "t [s]",
            "min ‖q_i − q_j‖ [m]",
        );
        let points = w.frames.iter().map(|f| (f.t, f.min_distance)).collect();
        p.line(
            "swarm/min_distance",
            "minimum over all pairs",
            palette(0),
            thin(points),
        );
        let d_s = w.law.map(|l| l.d_s);
        if let Some(law) = w.law {
            p.hline(
                "swarm/d_s",
                format!("d_s = {} m (safety margin)", law.d_s),
                D_SAFE,
                Some(law.d_s),
            );
            p.hline(
                "swarm/d_ij",
                format!("d_ij = {} m (desired)", law.d_ij),
                D0,
                Some(law.d_ij),
            );
        }
        if let Some(c) = &run.scenario.success.swarm {
            if d_s != Some(c.min_separation) {
                p.hline(
                    "swarm/min_separation",
                    format!("min_separation = {} m (criterion)", c.min_separation),
                    C_LINE,
                    Some(c.min_separation),
                );
            }
        }
        let lowest = w
            .frames
            .iter()
            .filter(|f| f.min_distance.is_finite())
            .min_by(|a, b| a.min_distance.total_cmp(&b.min_distance));
        if let Some(f) = lowest {
            p.markers.push(Marker {
                id: "swarm/lowest".into(),
                label: format!("minimum {:.3} m at t = {:.1} s", f.min_distance, f.t),
                color: (20, 20, 20),
                kind: MarkerKind::Triangle,
                points: vec![(f.t, f.min_distance)],
            });
        } else {
            p.note = Some(if w.frames.is_empty() {
                "no swarm/state frame recorded".into()
            } else {
                "fewer than two agents: no pair".into()
            });
        }
        Some(Plot {
            title: format!("Minimum inter-agent distance — {}", run.scenario.name),
            rows: 1,
            cols: 1,
            panels: vec![p],
        })
    }
}
