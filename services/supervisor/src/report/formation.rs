//! Swarm runs (thesis ch8, objective G2): the formation error `|‖q_i − q_j‖ − d_ij|`
//! between every agent and its neighbours (the law's rule within `r_c`) over time, its
//! largest and mean value per frame, against `[success.swarm] formation_tolerance`;
//! below, the same over the settling phase the criterion is judged after.

use super::data::RunData;
use super::plot::{palette, Panel, Plot, BOUND};
use super::swarm_data::SwarmFrame;
use super::{thin, Figure};

/// The formation error figure.
pub struct Formation;

impl Figure for Formation {
    fn name(&self) -> &'static str {
        "formation"
    }

    fn caption(&self) -> &'static str {
        "Swarm runs: the formation error |‖q_i − q_j‖ − d_ij| over every agent i and its \
         neighbours j (the law's neighbour rule within r_c, named in the title: every agent \
         in range, or the k nearest), at every recorded swarm/state frame: the largest (as \
         the run summary judges it) and the mean over those pairs; gaps: no agent had a \
         neighbour. Dashed: [success.swarm] formation_tolerance, which holds at the last \
         frame for a pass. Bottom: the last settle_s of the run (the last 20 % without \
         one), on its own scale."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        let w = run.swarm.as_ref()?;
        let law = w.law?;
        let tolerance = run
            .scenario
            .success
            .swarm
            .as_ref()
            .map(|c| c.formation_tolerance);
        let end = w.frames.last().map_or(0.0, |f| f.t);
        let start = w.frames.first().map_or(0.0, |f| f.t);
        let settle = run.scenario.sim.settle_s;
        let tail = if settle > 0.0 {
            settle
        } else {
            0.2 * (end - start)
        };
        let from = end - tail;
        let whole = panel(
            &format!("Formation error (neighbours: {})", law.describe()),
            "",
            w.frames.iter(),
            tolerance,
        );
        let last = panel(
            &format!("Last {tail:.0} s"),
            "tail/",
            w.frames.iter().filter(|f| f.t >= from),
            tolerance,
        );
        Some(Plot {
            title: format!("Formation error — {}", run.scenario.name),
            rows: 2,
            cols: 1,
            panels: vec![whole, last],
        })
    }
}

/// Largest and mean error of `frames`, the tolerance line; ids prefixed by `tag`.
fn panel<'a>(
    title: &str,
    tag: &str,
    frames: impl Iterator<Item = &'a SwarmFrame>,
    tolerance: Option<f64>,
) -> Panel {
    let mut p = Panel::new(title, "t [s]", "|‖q_i − q_j‖ − d_ij| [m]");
    let (mut max, mut mean) = (Vec::new(), Vec::new());
    for f in frames {
        max.push((f.t, f.formation_max));
        mean.push((f.t, f.formation_mean));
    }
    let any = max.iter().any(|(_, e)| e.is_finite());
    let empty = max.is_empty();
    p.line(
        format!("{tag}swarm/formation_max"),
        "largest over neighbour pairs",
        palette(1),
        thin(max),
    );
    p.line(
        format!("{tag}swarm/formation_mean"),
        "mean over neighbour pairs",
        palette(0),
        thin(mean),
    );
    let label = tolerance.map_or_else(String::new, |t| format!("formation_tolerance = {t} m"));
    p.hline(
        &format!("{tag}swarm/formation_tolerance"),
        label,
        BOUND,
        tolerance,
    );
    if empty {
        p.note = Some("no swarm/state frame recorded".into());
    } else if !any {
        p.note = Some("no agent had a neighbour".into());
    }
    p
}
