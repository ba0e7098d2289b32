//! For more than one vehicle: the minimum and maximum inter-vehicle distance over time,
//! and each vehicle's distance to its goal.

use super::data::RunData;
use super::plot::{palette, Panel, Plot, Points};
use super::{thin, Figure};

/// The fleet figure.
pub struct Fleet;

impl Figure for Fleet {
    fn name(&self) -> &'static str {
        "fleet"
    }

    fn caption(&self) -> &'static str {
        "Top: minimum and maximum distance between any two vehicles' centres of mass, at every \
         instant all vehicles have a state (two vehicles: one pair, the lines coincide). Bottom: each vehicle's distance to its goal."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        if run.is_swarm() || run.vehicles.len() < 2 {
            return None;
        }
        let mut sep = Panel::new("Inter-vehicle distance", "t [s]", "distance [m]");
        let (lo, hi) = separations(run);
        sep.line("fleet/min_separation", "minimum", palette(0), thin(lo));
        sep.line("fleet/max_separation", "maximum", palette(1), thin(hi));
        let mut goal = Panel::new("Distance to goal", "t [s]", "‖p − goal‖ [m]");
        for (i, v) in run.vehicles.iter().enumerate() {
            let d = v
                .states
                .iter()
                .map(|s| {
                    let e: f64 = (0..3).map(|j| (s.position[j] - v.goal[j]).powi(2)).sum();
                    (s.t, e.sqrt())
                })
                .collect();
            goal.line(
                format!("v{i}/goal_distance"),
                v.name.clone(),
                palette(i),
                thin(d),
            );
        }
        Some(Plot {
            title: format!("Fleet — {}", run.scenario.name),
            rows: 2,
            cols: 1,
            panels: vec![sep, goal],
        })
    }
}

/// Min and max pairwise distance at each time of vehicle 0's states at which every
/// vehicle has a state (same log time).
pub fn separations(run: &RunData) -> (Points, Points) {
    let (mut lo, mut hi) = (Vec::new(), Vec::new());
    let Some(first) = run.vehicles.first() else {
        return (lo, hi);
    };
    for s in &first.states {
        let at: Option<Vec<[f64; 3]>> = run
            .vehicles
            .iter()
            .map(|v| {
                let k = v.states.partition_point(|x| x.t < s.t);
                v.states.get(k).filter(|x| x.t == s.t).map(|x| x.position)
            })
            .collect();
        let Some(at) = at else { continue };
        let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..at.len() {
            for j in i + 1..at.len() {
                let d: f64 = (0..3)
                    .map(|k| (at[i][k] - at[j][k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                a = a.min(d);
                b = b.max(d);
            }
        }
        lo.push((s.t, a));
        hi.push((s.t, b));
    }
    (lo, hi)
}
