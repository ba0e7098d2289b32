//! Closed loop with perception: a synthetic 87° × 58° depth camera facing body x (yaw 0)
//! ray-casts the sphere at 30 Hz, aviary-sensing turns the cloud into d, ḋ, nearest point
//! and a geometric i_T (with its memory bridging the part of the manoeuvre where the
//! sphere is out of view), and the planner runs at 100 Hz on the latest perception.

use aviary_interfaces::math::{Point3, Pose, Quat, Vec3};
use aviary_planning::{step, Ch5Params, Ch5State, ObstacleObservation, PlannerInput, SwitchReason};
use aviary_sensing::{perceive, CloudInput, SensingParams, SensingState};

use super::sphere::{thesis_sphere, Sphere, DT, GOAL, START};

fn cloud(pose: &Pose, s: &Sphere) -> Vec<[f32; 3]> {
    let (w, h) = (160usize, 100usize);
    let (th, tv) = (43.5f64.to_radians().tan(), 29f64.to_radians().tan());
    let c = (pose.inverse() * Point3::from(s.centre)).coords;
    let mut out = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let u = -th + 2.0 * th * (i as f64 + 0.5) / w as f64;
            let v = -tv + 2.0 * tv * (j as f64 + 0.5) / h as f64;
            let dir = Vec3::new(1.0, u, v).normalize();
            let b = dir.dot(&c);
            let disc = b * b - (c.norm_squared() - s.radius * s.radius);
            if disc >= 0.0 && b - disc.sqrt() > 0.0 {
                let p = dir * (b - disc.sqrt());
                out.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
    }
    out
}

#[test]
fn camera_sensing_and_planner_avoid_the_sphere() {
    let params = Ch5Params::default();
    let sensing = SensingParams::default();
    let sphere = thesis_sphere();
    let mut state = Ch5State::new(START, Vec3::zeros(), GOAL, &params).expect("valid");
    let mut perception_state = SensingState::default();
    let mut observation = None;
    let mut min_distance = f64::INFINITY;
    let mut switches = Vec::new();
    let mut unseen_in_m2 = 0usize;
    let mut max_offset = 0.0f64;
    let mut last = None;
    for k in 0..3000usize {
        let p = state.reference.position;
        min_distance = min_distance.min(sphere.surface_distance(&p));
        max_offset = max_offset.max(Vec3::new(0.0, p.y, p.z - 1.0).norm());
        if k % 3 == 0 {
            let pose = Pose::from_parts(p.into(), Quat::identity());
            let points = cloud(&pose, &sphere);
            let out = perceive(
                &mut perception_state,
                &sensing,
                &CloudInput {
                    points: &points,
                    sensor_pose: pose,
                    vehicle_position: p,
                    vehicle_velocity: state.reference.velocity(),
                    goal: GOAL,
                    stamp: k as f64 * DT,
                },
            );
            if state.maneuver.is_some() && out.obstacle_seen && out.cloud_points == 0 {
                unseen_in_m2 += 1;
            }
            observation = out.obstacle_seen.then_some(ObstacleObservation {
                distance: out.d,
                distance_rate: out.d_dot,
                nearest_point: out.nearest_point,
                safe_direction: out.safe_direction,
                heading_intersects: out.heading_intersects,
            });
        }
        let out = step(
            &mut state,
            &params,
            &PlannerInput {
                goal: GOAL,
                dt: DT,
                obstacle: observation,
            },
        );
        if let Some(s) = out.switch {
            switches.push(s.reason);
        }
        last = Some(out);
    }
    let last = last.expect("ran");
    assert!(last.goal_reached, "at {:?}", last.position);
    assert_eq!(
        switches,
        [SwitchReason::R1ReachedC, SwitchReason::R2HeadingToGoal]
    );
    assert!(min_distance >= 0.25, "min distance {min_distance}");
    assert!(max_offset > 0.8, "left the line by {max_offset}");
    assert!(
        unseen_in_m2 > 10,
        "the memory bridged {unseen_in_m2} frames out of view"
    );
}
