//! Swarm runs (thesis ch8, objective G1): each agent's signed distance to the goal
//! region `G` (the ball of radius `R_G` about `q_G`), `‖q_i − q_G‖ − R_G`, over time —
//! one line per agent for a small swarm, the band from the closest to the farthest
//! agent with the median for a large one — and how many agents are inside `G`.

use super::data::RunData;
use super::plot::{palette, steps, Line, Panel, Plot, Rgb, Shape, D0};
use super::swarm_data::FEW_AGENTS;
use super::{thin, Figure};

/// The band's fill and its edges.
const BAND: Rgb = (150, 195, 225);
const BAND_EDGE: Rgb = (86, 150, 200);

/// The goal-region figure.
pub struct GoalRegion;

impl Figure for GoalRegion {
    fn name(&self) -> &'static str {
        "goal_region"
    }

    fn caption(&self) -> &'static str {
        "Swarm runs: each agent's signed distance to the goal region G, ‖q_i − q_G‖ − R_G \
         (negative: inside G), at every recorded swarm/state frame. Up to 7 agents: one line \
         per agent; more: not one line per agent but, per frame, the band from the closest \
         to the farthest agent (its edges: min and max over the agents) and the median line. \
         Dashed: the boundary of G (0). Bottom: the number of agents inside G, dashed n."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        let w = run.swarm.as_ref()?;
        let mut p = Panel::new(
            format!(
                "Distance to the goal region (q_G = [{}, {}, {}], R_G = {} m)",
                w.goal[0], w.goal[1], w.goal[2], w.goal_radius
            ),
            "t [s]",
            "‖q_i − q_G‖ − R_G [m]",
        );
        if w.agents <= FEW_AGENTS {
            for i in 0..w.agents {
                let d = w
                    .frames
                    .iter()
                    .map(|f| (f.t, f.goal_each.get(i).copied().unwrap_or(f64::NAN)))
                    .collect();
                let name = run
                    .vehicles
                    .get(i)
                    .map_or_else(|| format!("a{i}"), |v| v.name.clone());
                p.line(format!("a{i}/goal_distance"), name, palette(i), thin(d));
            }
        } else {
            let finite = |f: &&super::swarm_data::SwarmFrame| {
                f.goal_min.is_finite() && f.goal_max.is_finite()
            };
            let lo = thin(
                w.frames
                    .iter()
                    .filter(finite)
                    .map(|f| (f.t, f.goal_min))
                    .collect(),
            );
            let hi = thin(
                w.frames
                    .iter()
                    .filter(finite)
                    .map(|f| (f.t, f.goal_max))
                    .collect(),
            );
            let mut outline = hi.clone();
            outline.extend(lo.iter().rev());
            p.shapes.push(Shape {
                id: "swarm/goal_band".into(),
                color: BAND,
                outline,
            });
            for (id, label, points) in [
                ("swarm/goal_min", "closest agent (min)", lo),
                ("swarm/goal_max", "farthest agent (max)", hi),
            ] {
                p.lines.push(Line {
                    id: id.into(),
                    label: label.into(),
                    color: BAND_EDGE,
                    width: 1,
                    points,
                });
            }
            let median = w.frames.iter().map(|f| (f.t, f.goal_median)).collect();
            p.line(
                "swarm/goal_median",
                "median over the agents",
                palette(0),
                thin(median),
            );
        }
        p.hline("swarm/goal_boundary", "boundary of G", D0, Some(0.0));
        let mut inside = Panel::new("Agents inside G", "t [s]", "agents");
        let count = steps(w.frames.iter().map(|f| (f.t, f.in_goal as f64)));
        inside.line("swarm/in_goal", "inside G", palette(0), thin(count));
        inside.hline(
            "swarm/agents",
            format!("n = {}", w.agents),
            D0,
            Some(w.agents as f64),
        );
        if w.frames.is_empty() {
            p.note = Some("no swarm/state frame recorded".into());
        }
        Some(Plot {
            title: format!("Distance to the goal region — {}", run.scenario.name),
            rows: 2,
            cols: 1,
            panels: vec![p, inside],
        })
    }
}
