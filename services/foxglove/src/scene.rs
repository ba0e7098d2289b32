//! Scene entities: the world's obstacles at their true size, the goals, a vehicle's
//! reference path, the ch4 law's plane of avoidance and a swarm's agents.

use aviary_interfaces::geometry::rotation_from_rpy_deg;
use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::msgs::{AgentState, BEACON_AT_GOAL, BEACON_NEAR_OBSTACLE, STATUS_COLLIDING};
use aviary_interfaces::scenario::{ObstacleConfig, Scenario};
use foxglove::messages::{
    line_primitive, Color, CubePrimitive, CylinderPrimitive, LinePrimitive, Point3, Pose,
    SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, TriangleListPrimitive,
    Vector3,
};

use crate::channels::FRAME_WORLD;
use crate::convert::vector3;

/// Side of the square drawn for the plane of avoidance [m].
pub const AVOIDANCE_PLANE_SIDE_M: f64 = 4.0;
/// Thickness of that square [m] (a thin cube).
pub const AVOIDANCE_PLANE_THICKNESS_M: f64 = 0.01;

const OBSTACLE_COLOR: Color = Color {
    r: 0.55,
    g: 0.57,
    b: 0.62,
    a: 0.85,
};
const GOAL_COLOR: Color = Color {
    r: 0.1,
    g: 0.8,
    b: 0.25,
    a: 0.45,
};
const PATH_COLOR: Color = Color {
    r: 0.2,
    g: 0.5,
    b: 1.0,
    a: 1.0,
};
const PLANE_COLOR: Color = Color {
    r: 1.0,
    g: 0.55,
    b: 0.0,
    a: 0.35,
};
const WHITE: Color = Color {
    r: 1.0,
    g: 1.0,
    b: 1.0,
    a: 1.0,
};

/// Diameter of an agent's sphere on `/foxglove/swarm` [m]: a marker visible at the
/// scale of a flock (agents some metres apart), not the model's collision radius.
pub const AGENT_MARKER_DIAMETER_M: f64 = 1.0;
/// An agent's velocity line spans this much flight: from `q` to `q + v · T` [s].
pub const VELOCITY_LINE_S: f64 = 1.0;

/// An agent with none of the flags below.
pub const AGENT_COLOR: Color = Color {
    r: 0.2,
    g: 0.5,
    b: 1.0,
    a: 1.0,
};
/// Its beacon says `BEACON_AT_GOAL`.
pub const AGENT_AT_GOAL_COLOR: Color = Color {
    r: 0.1,
    g: 0.8,
    b: 0.25,
    a: 1.0,
};
/// Its beacon says `BEACON_NEAR_OBSTACLE`.
pub const AGENT_NEAR_OBSTACLE_COLOR: Color = Color {
    r: 1.0,
    g: 0.55,
    b: 0.0,
    a: 1.0,
};
/// Its state says `STATUS_COLLIDING`.
pub const AGENT_COLLIDING_COLOR: Color = Color {
    r: 0.95,
    g: 0.1,
    b: 0.1,
    a: 1.0,
};
const VELOCITY_COLOR: Color = Color {
    r: 0.85,
    g: 0.85,
    b: 0.85,
    a: 1.0,
};

fn quat_pose(center: [f64; 3], q: Quat) -> Pose {
    Pose {
        position: Some(vector3(center)),
        orientation: Some(foxglove::messages::Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }),
    }
}

fn entity(id: String) -> SceneEntity {
    SceneEntity {
        frame_id: FRAME_WORLD.to_string(),
        id,
        ..Default::default()
    }
}

/// The scene entity of obstacle `index` of the scenario, at its true size and pose:
/// a sphere, a box rotated about z (cube), an upright cylinder, an ellipsoid (a sphere
/// primitive of size 2a × 2b × 2c rotated by R = Rz(yaw)·Ry(pitch)·Rx(roll)), a mesh
/// (an indexed triangle list).
pub fn obstacle_entity(index: usize, o: &ObstacleConfig) -> SceneEntity {
    let mut e = entity(format!("obstacle/{index}"));
    let size = |s: [f64; 3]| {
        Some(Vector3 {
            x: s[0],
            y: s[1],
            z: s[2],
        })
    };
    match o {
        ObstacleConfig::Sphere { center, radius } => e.spheres.push(SpherePrimitive {
            pose: Some(quat_pose(*center, Quat::identity())),
            size: size([2.0 * radius; 3]),
            color: Some(OBSTACLE_COLOR),
        }),
        ObstacleConfig::Box {
            center,
            half_extents,
            yaw_deg,
        } => e.cubes.push(CubePrimitive {
            pose: Some(quat_pose(
                *center,
                Quat::from_axis_angle(&Vec3::z_axis(), yaw_deg.to_radians()),
            )),
            size: size(half_extents.map(|h| 2.0 * h)),
            color: Some(OBSTACLE_COLOR),
        }),
        ObstacleConfig::Cylinder {
            center,
            radius,
            half_height,
        } => e.cylinders.push(CylinderPrimitive {
            pose: Some(quat_pose(*center, Quat::identity())),
            size: size([2.0 * radius, 2.0 * radius, 2.0 * half_height]),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(OBSTACLE_COLOR),
        }),
        ObstacleConfig::Ellipsoid {
            center,
            semi_axes,
            rotation_deg,
        } => e.spheres.push(SpherePrimitive {
            pose: Some(quat_pose(
                *center,
                Quat::from_rotation_matrix(&rotation_from_rpy_deg(*rotation_deg)),
            )),
            size: size(semi_axes.map(|a| 2.0 * a)),
            color: Some(OBSTACLE_COLOR),
        }),
        ObstacleConfig::Mesh {
            vertices,
            triangles,
        } => e.triangles.push(TriangleListPrimitive {
            pose: Some(quat_pose([0.0; 3], Quat::identity())),
            points: vertices
                .iter()
                .map(|v| Point3 {
                    x: v[0],
                    y: v[1],
                    z: v[2],
                })
                .collect(),
            color: Some(OBSTACLE_COLOR),
            colors: Vec::new(),
            indices: triangles.iter().flatten().copied().collect(),
        }),
    }
    e
}

/// The world scene: every obstacle, and each vehicle's goal as a sphere of diameter
/// 2 × `success.goal_tolerance` (the region that counts as reached) labelled with the
/// vehicle's name.
pub fn world_scene(s: &Scenario) -> SceneUpdate {
    let mut entities: Vec<SceneEntity> = s
        .world
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle_entity(i, o))
        .collect();
    if let (Some(swarm), true) = (&s.swarm, s.is_swarm()) {
        // One goal region for the whole swarm, not one per agent.
        entities.push(swarm_goal_entity(swarm.goal, swarm.goal_radius));
        return SceneUpdate {
            deletions: Vec::new(),
            entities,
        };
    }
    let d = 2.0 * s.success.goal_tolerance;
    for (v, veh) in s.vehicles.iter().enumerate() {
        let mut e = entity(format!("goal/v{v}"));
        e.spheres.push(SpherePrimitive {
            pose: Some(quat_pose(veh.goal, Quat::identity())),
            size: Some(Vector3 { x: d, y: d, z: d }),
            color: Some(GOAL_COLOR),
        });
        e.texts.push(TextPrimitive {
            pose: Some(quat_pose(veh.goal, Quat::identity())),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Some(WHITE),
            text: format!("goal of v{v} ({})", veh.name),
        });
        entities.push(e);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The goal region `G` of a swarm run: a translucent sphere of radius `R_G`
/// (`[swarm] goal_radius`) at `q_G` (`[swarm] goal`), labelled.
fn swarm_goal_entity(center: [f64; 3], radius: f64) -> SceneEntity {
    let mut e = entity(SWARM_GOAL_ID.to_string());
    let d = 2.0 * radius;
    e.spheres.push(SpherePrimitive {
        pose: Some(quat_pose(center, Quat::identity())),
        size: Some(Vector3 { x: d, y: d, z: d }),
        color: Some(GOAL_COLOR),
    });
    e.texts.push(TextPrimitive {
        pose: Some(quat_pose(center, Quat::identity())),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: Some(WHITE),
        text: format!("goal region G (R_G = {radius} m)"),
    });
    e
}

/// Entity id of a swarm run's goal region on `/foxglove/scene`.
pub const SWARM_GOAL_ID: &str = "goal/swarm";
/// Entity id of the agents on `/foxglove/swarm`.
pub const SWARM_AGENTS_ID: &str = "swarm/agents";

/// The colour of an agent's sphere: colliding (its state's `status`) over near an
/// obstacle over at the goal (its beacon's `flags`) over none.
pub fn agent_color(status: u32, beacon_flags: u32) -> Color {
    if status & STATUS_COLLIDING != 0 {
        AGENT_COLLIDING_COLOR
    } else if beacon_flags & BEACON_NEAR_OBSTACLE != 0 {
        AGENT_NEAR_OBSTACLE_COLOR
    } else if beacon_flags & BEACON_AT_GOAL != 0 {
        AGENT_AT_GOAL_COLOR
    } else {
        AGENT_COLOR
    }
}

/// The swarm update: one entity [`SWARM_AGENTS_ID`] whose spheres are the agents and
/// whose one line list holds their velocity lines; filled by [`set_swarm`].
pub(crate) fn swarm_update() -> SceneUpdate {
    let mut e = entity(SWARM_AGENTS_ID.to_string());
    e.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineList as i32,
        pose: Some(quat_pose([0.0; 3], Quat::identity())),
        thickness: 2.0,
        scale_invariant: true,
        points: Vec::new(),
        color: Some(VELOCITY_COLOR),
        colors: Vec::new(),
        indices: Vec::new(),
    });
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

/// Fills a [`swarm_update`] with `agents`: sphere `i` at agent `i`'s position, of
/// diameter [`AGENT_MARKER_DIAMETER_M`], coloured by [`agent_color`] of its status and
/// `flags(i)`; line segment `i` from its position to position + velocity ·
/// [`VELOCITY_LINE_S`]. Reuses the message's vectors (no allocation once warm).
pub(crate) fn set_swarm(
    m: &mut SceneUpdate,
    ts: Timestamp,
    agents: &[AgentState],
    flags: impl Fn(usize) -> u32,
) {
    let d = AGENT_MARKER_DIAMETER_M;
    let marker = SpherePrimitive {
        pose: Some(quat_pose([0.0; 3], Quat::identity())),
        size: Some(Vector3 { x: d, y: d, z: d }),
        color: Some(AGENT_COLOR),
    };
    for e in &mut m.entities {
        e.timestamp = Some(ts);
        e.spheres.resize(agents.len(), marker);
        for (i, (s, a)) in e.spheres.iter_mut().zip(agents).enumerate() {
            if let Some(p) = &mut s.pose {
                p.position = Some(vector3(a.position));
            }
            s.color = Some(agent_color(a.status, flags(i)));
        }
        for l in &mut e.lines {
            l.points.clear();
            l.points.reserve(2 * agents.len());
            for a in agents {
                let [x, y, z] = a.position;
                let [vx, vy, vz] = a.velocity;
                let t = VELOCITY_LINE_S;
                l.points.push(Point3 { x, y, z });
                l.points.push(Point3 {
                    x: x + vx * t,
                    y: y + vy * t,
                    z: z + vz * t,
                });
            }
        }
    }
}

pub(crate) fn path_id(v: u32) -> String {
    format!("v{v}/reference_path")
}

pub(crate) fn plane_id(v: u32) -> String {
    format!("v{v}/avoidance_plane")
}

/// The reference-path update of vehicle `v`, filled by [`set_path`].
pub(crate) fn path_update(v: u32) -> SceneUpdate {
    let mut e = entity(path_id(v));
    e.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(quat_pose([0.0; 3], Quat::identity())),
        thickness: 2.0,
        scale_invariant: true,
        points: Vec::new(),
        color: Some(PATH_COLOR),
        colors: Vec::new(),
        indices: Vec::new(),
    });
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

pub(crate) fn set_path(m: &mut SceneUpdate, ts: Timestamp, points: &[Point3]) {
    for e in &mut m.entities {
        e.timestamp = Some(ts);
        for l in &mut e.lines {
            l.points.clear();
            l.points.extend_from_slice(points);
        }
    }
}

/// The pose of the avoidance square: centred at `position`, its thin (z) axis along
/// `normal`. A zero or non-finite normal leaves the square's axes at the world's
/// (rotation identity), or NaN where nalgebra yields NaN: passed through, not fixed.
pub fn avoidance_plane(position: [f64; 3], normal: [f64; 3]) -> CubePrimitive {
    let n = Vec3::from(normal);
    let q = Quat::rotation_between(&Vec3::z(), &n).unwrap_or_else(|| {
        // Antiparallel to z (or zero): a half turn about x maps z to −z.
        if n.z < 0.0 {
            Quat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
        } else {
            Quat::identity()
        }
    });
    CubePrimitive {
        pose: Some(quat_pose(position, q)),
        size: Some(Vector3 {
            x: AVOIDANCE_PLANE_SIDE_M,
            y: AVOIDANCE_PLANE_SIDE_M,
            z: AVOIDANCE_PLANE_THICKNESS_M,
        }),
        color: Some(PLANE_COLOR),
    }
}

/// The avoidance-plane update of vehicle `v`, filled by [`set_plane`].
pub(crate) fn plane_update(v: u32) -> SceneUpdate {
    let mut e = entity(plane_id(v));
    e.cubes.push(avoidance_plane([0.0; 3], [0.0, 0.0, 1.0]));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    }
}

pub(crate) fn set_plane(m: &mut SceneUpdate, ts: Timestamp, position: [f64; 3], normal: [f64; 3]) {
    for e in &mut m.entities {
        e.timestamp = Some(ts);
        for c in &mut e.cubes {
            *c = avoidance_plane(position, normal);
        }
    }
}
