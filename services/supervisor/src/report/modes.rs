//! The navigation mode over time: the reference's mode (ch. 5), the ch. 4 law's mode
//! (`AvoidanceState`), and the mode-switch events.

use std::collections::BTreeSet;

use super::data::RunData;
use super::plot::{palette, steps, Marker, MarkerKind, Panel, Plot};
use super::{mode_name, Figure};

/// The mode timeline figure.
pub struct Modes;

impl Figure for Modes {
    fn name(&self) -> &'static str {
        "modes"
    }

    fn caption(&self) -> &'static str {
        "Navigation mode over time: the mode of every TrajectoryReference (ch. 5) and of \
         every AvoidanceState (ch. 4) as a step line; triangles: MODE_SWITCH events, at the \
         mode switched to."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        if run.is_swarm() {
            return None;
        }
        let panels = run
            .vehicles
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let mut p = Panel::new(v.name.clone(), "t [s]", "mode");
                let mut modes = BTreeSet::new();
                if !v.references.is_empty() {
                    modes.extend(v.references.iter().map(|r| r.mode));
                    let pts = steps(v.references.iter().map(|r| (r.t, r.mode as f64)));
                    p.line(
                        format!("v{i}/reference_mode"),
                        "reference mode",
                        palette(0),
                        pts,
                    );
                }
                if !v.avoidance.is_empty() {
                    modes.extend(v.avoidance.iter().map(|a| a.1));
                    let pts = steps(v.avoidance.iter().map(|a| (a.0, a.1 as f64)));
                    p.line(
                        format!("v{i}/avoidance_mode"),
                        "law mode (AvoidanceState)",
                        palette(1),
                        pts,
                    );
                }
                modes.extend(v.mode_switches.iter().map(|m| m.to));
                p.markers.push(Marker {
                    id: format!("v{i}/switch"),
                    label: "mode switch event".into(),
                    color: (20, 20, 20),
                    kind: MarkerKind::Triangle,
                    points: v.mode_switches.iter().map(|m| (m.t, m.to as f64)).collect(),
                });
                // Bounded: a corrupt recording could carry any u32 mode.
                p.y_names = modes
                    .into_iter()
                    .take(16)
                    .map(|m| (m as f64, mode_name(run, m)))
                    .collect();
                if p.y_names.is_empty() {
                    p.note = Some("no mode recorded".into());
                }
                p
            })
            .collect::<Vec<_>>();
        Some(Plot {
            title: format!("Navigation mode — {}", run.scenario.name),
            rows: panels.len(),
            cols: 1,
            panels,
        })
    }
}
