//! Swarm runs (thesis ch8): every agent's path in an orthographic 3D view and in the
//! top and side views, to scale, with the goal region `G` (a ball: its outline), the
//! obstacles, and each agent's first and last recorded position. Thin lines and
//! sampled frames keep a thousand agents readable and the files small.

use super::data::RunData;
use super::geometry::{ellipse, oblique_outlines, outlines, Oblique, View};
use super::plot::{palette, Line, Marker, MarkerKind, Panel, Plot, Rgb, Shape, D0, OBSTACLE};
use super::swarm_data::{SwarmData, FEW_AGENTS};
use super::Figure;

/// The 3D view: 25° above the x–y plane, from the azimuth [`azimuth`] picks (this one
/// for a vertical flight).
pub const DEFAULT_AZIMUTH_DEG: f64 = -60.0;
pub const ELEVATION_DEG: f64 = 25.0;

/// Start and end markers (a large swarm's starts lighter, so that the paths leaving
/// the start cloud show); the 3D view's extent box and its x, y, z edges.
const START: Rgb = (20, 20, 20);
const START_MANY: Rgb = (140, 140, 140);
const END: Rgb = (20, 20, 20);
const EXTENT: Rgb = (175, 175, 175);
const AXES: [Rgb; 3] = [(190, 0, 0), (0, 130, 0), (0, 0, 190)];

/// The swarm paths figure.
pub struct SwarmPaths;

impl Figure for SwarmPaths {
    fn name(&self) -> &'static str {
        "swarm_paths"
    }

    fn caption(&self) -> &'static str {
        "Swarm runs: every agent's path (its position at the recorded swarm/state frames, \
         every k-th frame for large swarms — k in the title — plus the last; thin lines, \
         colours cycling over the agents) in an orthographic 3D view from beside the flight \
         (elevation 25°, the azimuth in the panel title, chosen so that the swarm flies to the \
         left, away from the legend; grey box: the extent of the paths and of G, its x, y, z \
         edges coloured) and in the top and side views, all to scale (equal axes). Green \
         circle: the goal region G (the ball of radius R_G about q_G, exact in every view); \
         grey: obstacles; dot: first frame; cross: last frame (above 7 agents small ones, \
         the dots light grey)."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        let w = run.swarm.as_ref()?;
        let az = azimuth(w);
        let oblique = Oblique::from_angles(az, ELEVATION_DEG);
        let mut panels = vec![oblique_panel(run, w, &oblique, az)];
        for view in View::ALL {
            let (a, b) = view.names();
            let title = match view {
                View::Xy => "Top view (x–y)",
                View::Xz => "Side view (x–z)",
                View::Yz => "Side view (y–z)",
            };
            let mut p = Panel::new(title, format!("{a} [m]"), format!("{b} [m]"));
            let tag = view.tag();
            for (k, o) in run.scenario.world.obstacles.iter().enumerate() {
                for outline in outlines(o, view) {
                    p.shapes.push(Shape {
                        id: format!("{tag}/obstacle/{k}"),
                        color: OBSTACLE,
                        outline,
                    });
                }
            }
            agents(&mut p, run, w, tag, &|q| view.project(q), false);
            panels.push(p);
        }
        let frames = w.frames.len();
        let sampled = match w.path_stride {
            1 => format!("all {frames} frames"),
            k => format!("one frame in {k} of {frames}"),
        };
        Some(Plot {
            title: format!(
                "Swarm paths — {} ({} agents, {sampled})",
                run.scenario.name, w.agents
            ),
            rows: 2,
            cols: 2,
            panels,
        })
    }
}

/// The 3D view: obstacles, the extent box with its axis edges, then the agents.
fn oblique_panel(run: &RunData, w: &SwarmData, view: &Oblique, az: f64) -> Panel {
    let mut p = Panel::new(
        format!("3D view (azimuth {az}°, elevation {ELEVATION_DEG}°)"),
        "screen u [m]",
        "screen v [m]",
    );
    for (k, o) in run.scenario.world.obstacles.iter().enumerate() {
        for outline in oblique_outlines(o, view) {
            p.shapes.push(Shape {
                id: format!("3d/obstacle/{k}"),
                color: OBSTACLE,
                outline,
            });
        }
    }
    if let Some((lo, hi)) = extent(w) {
        let corner =
            |m: [bool; 3]| -> [f64; 3] { [0, 1, 2].map(|k| if m[k] { hi[k] } else { lo[k] }) };
        // The nine box edges not along an axis edge from the low corner, as one line
        // broken by NaN points.
        let mut edges = Vec::new();
        for axis in 0..3 {
            for a in [false, true] {
                for b in [false, true] {
                    if !a && !b {
                        continue;
                    }
                    let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
                    let mut m0 = [false; 3];
                    m0[i] = a;
                    m0[j] = b;
                    let mut m1 = m0;
                    m1[axis] = true;
                    edges.push(view.project(corner(m0)));
                    edges.push(view.project(corner(m1)));
                    edges.push((f64::NAN, f64::NAN));
                }
            }
        }
        p.lines.push(Line {
            id: "3d/extent".into(),
            label: String::new(),
            color: EXTENT,
            width: 1,
            points: edges,
        });
        for (k, name) in ["x", "y", "z"].iter().enumerate() {
            let mut m = [false; 3];
            m[k] = true;
            p.lines.push(Line {
                id: format!("3d/axis/{name}"),
                label: format!("{name} {} … {} m", metres(lo[k]), metres(hi[k])),
                color: AXES[k],
                width: 3,
                points: vec![view.project(lo), view.project(corner(m))],
            });
        }
    }
    agents(&mut p, run, w, "3d", &|q| view.project(q), true);
    p
}

/// The 3D view's azimuth [deg], a multiple of 5 in (−180, 180]: with `φ` the
/// horizontal direction from the swarm's first centroid to `q_G`, seen from `φ + 105°`,
/// so the flight runs to the left on the screen (`u · (cos φ, sin φ) = −cos 15°`) and
/// a little away from the viewer; [`DEFAULT_AZIMUTH_DEG`] without a horizontal leg.
pub fn azimuth(w: &SwarmData) -> f64 {
    let Some(first) = w.path.first() else {
        return DEFAULT_AZIMUTH_DEG;
    };
    let finite: Vec<&[f64; 3]> = first
        .positions
        .iter()
        .filter(|q| q.iter().all(|x| x.is_finite()))
        .collect();
    if finite.is_empty() {
        return DEFAULT_AZIMUTH_DEG;
    }
    let n = finite.len() as f64;
    let cx = finite.iter().map(|q| q[0]).sum::<f64>() / n;
    let cy = finite.iter().map(|q| q[1]).sum::<f64>() / n;
    let (dx, dy) = (w.goal[0] - cx, w.goal[1] - cy);
    let leg = dx.hypot(dy);
    if leg.is_nan() || leg <= 1e-6 * w.goal_radius.max(1.0) {
        return DEFAULT_AZIMUTH_DEG;
    }
    let az = (dy.atan2(dx).to_degrees() + 105.0) / 5.0;
    let az = az.round() * 5.0;
    // Into (−180, 180].
    let az = az - 360.0 * ((az - 180.0) / 360.0).ceil();
    if az == -180.0 {
        180.0
    } else {
        az
    }
}

/// Whole metres, without a `-0`.
fn metres(x: f64) -> String {
    format!("{}", x.round() + 0.0)
}

/// The box of every sampled position and of `G` (`None`: nothing finite).
fn extent(w: &SwarmData) -> Option<([f64; 3], [f64; 3])> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut add = |q: [f64; 3]| {
        if q.iter()
            .all(|x| x.is_finite() && x.abs() <= super::plot::MAX_ABS)
        {
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
    };
    for f in &w.path {
        f.positions.iter().for_each(|q| add(*q));
    }
    for s in [-1.0, 1.0] {
        add(w.goal.map(|g| g + s * w.goal_radius));
    }
    (lo[0] <= hi[0]).then_some((lo, hi))
}

/// `G`'s outline, every agent's path and the start and end markers, projected with
/// `project`; legend entries where `legend`.
fn agents(
    p: &mut Panel,
    run: &RunData,
    w: &SwarmData,
    tag: &str,
    project: &dyn Fn([f64; 3]) -> (f64, f64),
    legend: bool,
) {
    p.equal_aspect = true;
    let few = w.agents <= FEW_AGENTS;
    let label = |s: String| if legend { s } else { String::new() };
    let r2 = w.goal_radius * w.goal_radius;
    let mut circle = ellipse(project(w.goal), [[r2, 0.0], [0.0, r2]]);
    if let Some(first) = circle.first().copied() {
        circle.push(first);
    }
    p.lines.push(Line {
        id: format!("{tag}/goal"),
        label: label(format!("goal region G (R_G = {} m)", w.goal_radius)),
        color: D0,
        width: 2,
        points: circle,
    });
    for i in 0..w.agents {
        let points = w
            .path
            .iter()
            .map(|f| {
                f.positions
                    .get(i)
                    .map_or((f64::NAN, f64::NAN), |q| project(*q))
            })
            .collect();
        let name = run
            .vehicles
            .get(i)
            .map_or_else(|| format!("a{i}"), |v| v.name.clone());
        p.lines.push(Line {
            id: format!("{tag}/a{i}/path"),
            label: if few { label(name) } else { String::new() },
            color: palette(i),
            width: 1,
            points,
        });
    }
    let at = |f: Option<&super::swarm_data::PathFrame>| -> Vec<(f64, f64)> {
        f.map_or_else(Vec::new, |f| {
            f.positions.iter().map(|q| project(*q)).collect()
        })
    };
    p.markers.push(Marker {
        id: format!("{tag}/start"),
        label: label("start (first frame)".into()),
        color: if few { START } else { START_MANY },
        kind: if few {
            MarkerKind::Dot
        } else {
            MarkerKind::SmallDot
        },
        points: at(w.path.first()),
    });
    p.markers.push(Marker {
        id: format!("{tag}/end"),
        label: label("end (last frame)".into()),
        color: END,
        kind: if few {
            MarkerKind::Cross
        } else {
            MarkerKind::SmallCross
        },
        points: at(w.path.last()),
    });
    if w.path.is_empty() {
        p.note = Some("no swarm/state frame recorded".into());
    }
}
