//! Paths in the top view (x–y) and the two side views (x–z, y–z), obstacles drawn to
//! scale as their true cross-sections in each view, with start, goal and mode switches.

use super::data::RunData;
use super::geometry::{outlines, View};
use super::plot::{palette, Marker, MarkerKind, Panel, Plot, Shape, OBSTACLE};
use super::{thin, Figure};

/// The paths figure.
pub struct Paths;

impl Figure for Paths {
    fn name(&self) -> &'static str {
        "paths"
    }

    fn caption(&self) -> &'static str {
        "Vehicle paths (centre of mass, every recorded state) in the top view and both side \
         views, to scale (equal axes). Grey: obstacles' true cross-sections in that view. \
         Dot: start; cross: goal; triangle: mode switch (vehicle position at the switch event)."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        // A swarm records no per-vehicle series: its figures are the swarm ones.
        if run.is_swarm() {
            return None;
        }
        let mut panels: Vec<Panel> = View::ALL.iter().map(|v| view_panel(run, *v)).collect();
        let mut notes = vec!["Obstacles:".to_string()];
        for (k, o) in run.scenario.world.obstacles.iter().enumerate() {
            notes.push(format!("  {k}: {}", describe(o)));
        }
        if run.scenario.world.obstacles.is_empty() {
            notes.push("  none".into());
        }
        notes.push(String::new());
        for (i, v) in run.vehicles.iter().enumerate() {
            let s = &run.summary.vehicles[i];
            notes.push(format!(
                "{}: path {:.2} m, {} state(s), {} mode switch(es)",
                v.name,
                s.path_length,
                v.states.len(),
                v.mode_switches.len()
            ));
        }
        panels.push(Panel {
            title: "Legend".into(),
            note: Some(notes.join("\n")),
            ..Panel::default()
        });
        Some(Plot {
            title: format!("Paths — {}", run.scenario.name),
            rows: 2,
            cols: 2,
            panels,
        })
    }
}

fn view_panel(run: &RunData, view: View) -> Panel {
    let (a, b) = view.names();
    let tag = view.tag();
    let title = match view {
        View::Xy => "Top view (x–y)",
        View::Xz => "Side view (x–z)",
        View::Yz => "Side view (y–z)",
    };
    let mut p = Panel::new(title, format!("{a} [m]"), format!("{b} [m]"));
    p.equal_aspect = true;
    let legend = view == View::Xy;
    let label = |s: String| if legend { s } else { String::new() };
    for (k, o) in run.scenario.world.obstacles.iter().enumerate() {
        for outline in outlines(o, view) {
            p.shapes.push(Shape {
                id: format!("{tag}/obstacle/{k}"),
                color: OBSTACLE,
                outline,
            });
        }
    }
    for (i, v) in run.vehicles.iter().enumerate() {
        let c = palette(i);
        let path = v.states.iter().map(|s| view.project(s.position)).collect();
        p.line(
            format!("{tag}/v{i}/path"),
            label(v.name.clone()),
            c,
            thin(path),
        );
        p.markers.push(Marker {
            id: format!("{tag}/v{i}/start"),
            label: label(format!("{} start", v.name)),
            color: c,
            kind: MarkerKind::Dot,
            points: vec![view.project(v.start)],
        });
        p.markers.push(Marker {
            id: format!("{tag}/v{i}/goal"),
            label: label(format!("{} goal", v.name)),
            color: c,
            kind: MarkerKind::Cross,
            points: vec![view.project(v.goal)],
        });
        let switches: Vec<(f64, f64)> = v
            .mode_switches
            .iter()
            .filter_map(|m| v.state_at(m.t).map(|s| view.project(s.position)))
            .collect();
        p.markers.push(Marker {
            id: format!("{tag}/v{i}/switch"),
            label: label(format!("{} mode switch", v.name)),
            color: (20, 20, 20),
            kind: MarkerKind::Triangle,
            points: switches,
        });
    }
    p
}

fn describe(o: &aviary_interfaces::scenario::ObstacleConfig) -> String {
    use aviary_interfaces::scenario::ObstacleConfig as O;
    let v = |p: &[f64; 3]| format!("({:.2}, {:.2}, {:.2})", p[0], p[1], p[2]);
    match o {
        O::Sphere { center, radius } => format!("sphere r {radius:.2} at {}", v(center)),
        O::Box {
            center,
            half_extents,
            yaw_deg,
        } => format!(
            "box ½ {} yaw {yaw_deg:.0}° at {}",
            v(half_extents),
            v(center)
        ),
        O::Cylinder {
            center,
            radius,
            half_height,
        } => format!(
            "cylinder r {radius:.2} ½h {half_height:.2} at {}",
            v(center)
        ),
        O::Ellipsoid {
            center,
            semi_axes,
            rotation_deg,
        } => format!(
            "ellipsoid {} rpy {} at {}",
            v(semi_axes),
            v(rotation_deg),
            v(center)
        ),
        O::Mesh {
            vertices,
            triangles,
        } => format!(
            "mesh, {} vertices, {} triangles",
            vertices.len(),
            triangles.len()
        ),
    }
}
