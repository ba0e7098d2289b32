//! The `reactive_ch4` [`Strategy`] in closed loop, in process, through the same node the
//! planning process runs ([`StrategyNode<Ch4Strategy>`]): states at every frame,
//! `Obstacles` of one sphere at the camera cadence (computed analytically, as sensing's
//! ellipsoid pipeline would publish them), the vehicle of eq. `equ:ch4:model3D`
//! integrated by the sim's exact step, whose input check also proves `a·u = 0` and
//! `‖u‖ ≤ ū` at every step.

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::msgs::{
    event_kind, quat_to_array, AvoidanceState, Header, Obstacles, State, SteeringCommand,
    MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT, OBSTACLES_HEADING_INTERSECTS,
};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_planning::ch4_strategy::{heading, observation};
use aviary_planning::{Ch4Strategy, Diagnostic, StrategyNode, StrategyOutput};
use aviary_sim::dynamics::nonholonomic3d::{
    self, Nonholonomic3dInput, Nonholonomic3dLimits, Nonholonomic3dState,
};

use super::ch4_registry::{with, CH4};
use super::ch4_world::{sphere_hit, sphere_tangent_towards, D0_TOLERANCE, D_SAFE, RANGE};

const CENTRE: Vec3 = Vec3::new(0.0, 6.0, 2.0);
const RADIUS: f64 = 1.0;

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "ch4.toml").expect("valid scenario")
}

/// Body → world attitude whose x axis is the unit heading `a`.
fn attitude_of(a: &Vec3) -> Quat {
    Quat::rotation_between(&Vec3::x(), a)
        .unwrap_or_else(|| Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI))
}

fn state_msg(sc: &Scenario, frame: u64, vehicle: &Nonholonomic3dState, speed: f64) -> State {
    State {
        header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
        position: vehicle.position.into(),
        velocity: (vehicle.heading * speed).into(),
        attitude: quat_to_array(&attitude_of(&vehicle.heading)),
        clearance: signed_distance(&vehicle.position),
        ..Default::default()
    }
}

fn signed_distance(s: &Vec3) -> f64 {
    (s - CENTRE).norm() - RADIUS
}

/// What sensing's ellipsoid pipeline publishes for the sphere (ideal: exact `d`,
/// `ḋ = V a·∇d`, the tangent of minimal angle with the heading, the heading test).
fn obstacles_msg(header: Header, s: &Vec3, a: &Vec3, speed: f64) -> Obstacles {
    let d = signed_distance(s);
    let mut o = Obstacles {
        header,
        distance: f64::INFINITY,
        nearest: u32::MAX,
        heading: (*a).into(),
        ..Default::default()
    };
    if d <= RANGE {
        let grad = (s - CENTRE).normalize();
        o.distance = d;
        o.distance_rate = speed * a.dot(&grad);
        o.nearest_point = (CENTRE + grad * RADIUS).into();
        o.tangent = sphere_tangent_towards(&CENTRE, RADIUS, s, a).into();
        o.nearest = 0;
        o.flags = if sphere_hit(&CENTRE, RADIUS, s, a) {
            OBSTACLES_HEADING_INTERSECTS
        } else {
            0
        };
        o.count = 1;
    }
    o
}

/// One planning step as seen from outside, with the true vehicle state it was for.
struct Step {
    position: Vec3,
    heading: Vec3,
    out: StrategyOutput<SteeringCommand>,
}

impl Step {
    fn avoidance(&self) -> AvoidanceState {
        match self.out.diagnostic {
            Some(Diagnostic::Avoidance(a)) => a,
            other => panic!("no AvoidanceState: {other:?}"),
        }
    }
}

/// Flies the scenario's vehicle for at most `duration` [s] (or until it stopped at the
/// goal), feeding the node as the processes would; `corrupt(frame, &mut obstacles)` may
/// damage the observation.
fn fly(sc: &Scenario, duration: f64, corrupt: impl Fn(u64, &mut Obstacles)) -> Vec<Step> {
    let sch = Schedule::new(sc);
    let mut node = StrategyNode::<Ch4Strategy>::new(sc).expect("valid strategy");
    let params = *node.config();
    let limits = Nonholonomic3dLimits {
        v_max: params.v_bar,
        u_bar: params.u_bar,
    };
    let v0 = &sc.vehicles[0];
    let yaw = v0.start_yaw_deg.to_radians();
    let mut vehicle = Nonholonomic3dState {
        position: Vec3::from(v0.start),
        heading: Vec3::new(yaw.cos(), yaw.sin(), 0.0),
    };
    let mut speed = 0.0;
    let mut steps: Vec<Step> = Vec::new();
    let last = (duration / sc.dt()).round() as u64;
    for f in 0..=last {
        if Schedule::due(sch.state_period, f) {
            node.push_state(0, state_msg(sc, f, &vehicle, speed))
                .expect("vehicle 0");
        }
        if Schedule::due(sch.camera_period(0), f) {
            let header = Header::new(0, f, sch.stamp_ns(f), 0);
            let mut o = obstacles_msg(header, &vehicle.position, &vehicle.heading, speed);
            corrupt(f, &mut o);
            node.push_observation(0, o).expect("vehicle 0");
        }
        while let Some(out) = node.next_output(0).expect("step") {
            assert_eq!(out.command.header.frame, f, "the step of this frame");
            steps.push(Step {
                position: vehicle.position,
                heading: vehicle.heading,
                out,
            });
        }
        let cmd = steps.last().expect("a command at every frame").out.command;
        if cmd.speed == 0.0 && (vehicle.position - Vec3::from(v0.goal)).norm() < 1.0 {
            break;
        }
        speed = cmd.speed;
        let input = Nonholonomic3dInput {
            speed: cmd.speed,
            turn_rate: Vec3::from(cmd.turn_rate),
        };
        nonholonomic3d::step(&limits, &mut vehicle, &input, sc.dt())
            .expect("the command is feasible for eq. equ:ch4:model3D");
    }
    steps
}

fn assert_avoids_and_reaches_the_goal(sc: &Scenario, steps: &[Step], label: &str) {
    let params = aviary_planning::strategies::ch4_params(sc).expect("valid");
    let goal = Vec3::from(sc.vehicles[0].goal);
    let sch = Schedule::new(sc);

    // Goal reached and held: stopped within the goal tolerance.
    let last = steps.last().expect("steps");
    assert_eq!(last.out.command.speed, 0.0, "{label}: not stopped");
    assert!(
        (last.position - goal).norm() <= params.goal_tolerance + 1e-9,
        "{label}: stopped {} m from G",
        (last.position - goal).norm()
    );

    let mut min_d_m1 = f64::INFINITY;
    for st in steps {
        let cmd = st.out.command;
        let av = st.avoidance();
        let u = Vec3::from(cmd.turn_rate);
        // Stamps: the planning frame and its sim time, on every output.
        assert_eq!(cmd.header.stamp_ns, sch.stamp_ns(cmd.header.frame));
        assert_eq!(av.header, cmd.header);
        // a·u = 0 (the true heading, and the recorded constraint) and ‖u‖ ≤ ū.
        assert!(
            st.heading.dot(&u).abs() < 1e-12,
            "{label}: a·u = {}",
            st.heading.dot(&u)
        );
        assert!(
            av.constraint.abs() < 1e-12,
            "{label}: constraint {}",
            av.constraint
        );
        assert!(u.norm() <= params.u_bar * (1.0 + 1e-12));
        // The diagnostic is what was sent.
        assert_eq!((av.speed, av.turn_rate), (cmd.speed, cmd.turn_rate));
        let d = signed_distance(&st.position);
        assert!(d > D_SAFE, "{label}: clearance {d} ≤ d_safe");
        if av.mode == MODE_OBSTACLE_AVOIDANCE {
            min_d_m1 = min_d_m1.min(d);
            // n_Pav, i_n unit, ⟂; Γ ±1; the law's u along ±i_n.
            let n = Vec3::from(av.plane_normal);
            let i_n = Vec3::from(av.turn_direction);
            assert!((n.norm() - 1.0).abs() < 1e-12 && (i_n.norm() - 1.0).abs() < 1e-12);
            assert!(n.dot(&i_n).abs() < 1e-12 && n.dot(&u).abs() < 1e-12);
            assert!(av.avoidance_sign.abs() == 1.0);
            assert_eq!(av.obstacle_id, 0);
            assert!((Vec3::from(av.tangent).norm() - 1.0).abs() < 1e-12);
        } else {
            assert_eq!(av.mode, MODE_PURE_PURSUIT);
            assert_eq!(av.plane_normal, [0.0; 3]);
            assert_eq!(av.avoidance_sign, 0.0);
        }
    }
    assert!(min_d_m1.is_finite(), "{label}: never avoided");
    assert!(
        min_d_m1 >= params.d0 - D0_TOLERANCE,
        "{label}: d = {min_d_m1} in M1"
    );

    // One manoeuvre: R1 (pursuit → avoidance) then R2, as events with the step header.
    let switches: Vec<_> = steps
        .iter()
        .filter_map(|s| s.out.mode_switch.map(|e| (s, e)))
        .collect();
    let codes: Vec<(u32, f64)> = switches.iter().map(|(_, e)| (e.code, e.value)).collect();
    assert_eq!(
        codes,
        [
            (MODE_OBSTACLE_AVOIDANCE, f64::from(MODE_PURE_PURSUIT)),
            (MODE_PURE_PURSUIT, f64::from(MODE_OBSTACLE_AVOIDANCE)),
        ],
        "{label}"
    );
    for (s, e) in &switches {
        assert_eq!(e.kind, event_kind::MODE_SWITCH);
        assert_eq!(e.header, s.out.command.header);
        assert_eq!(e.source_str(), "planning");
    }
    let (tau, _) = switches[0];
    let av = tau.avoidance();
    assert!(
        av.distance <= params.c + params.r1_tolerance,
        "R1 at d = {}",
        av.distance
    );
    assert!(
        steps.iter().all(|s| s.out.fault.is_none()),
        "{label}: faults"
    );
}

#[test]
fn the_strategy_flies_around_a_sphere_to_the_goal_with_a_30_hz_camera() {
    let sc = scenario(CH4);
    assert_eq!(Schedule::new(&sc).camera_period(0), 3);
    let steps = fly(&sc, 40.0, |_, _| {});
    assert_avoids_and_reaches_the_goal(&sc, &steps, "30 Hz");
}

#[test]
fn the_strategy_flies_around_a_sphere_to_the_goal_with_a_camera_at_every_frame() {
    let text = with(
        CH4,
        "[sensing]",
        "[vehicles.camera]\nrate_hz = 100.0\n\n[sensing]",
    );
    let sc = scenario(&text);
    assert_eq!(Schedule::new(&sc).camera_period(0), 1);
    let steps = fly(&sc, 40.0, |_, _| {});
    assert_avoids_and_reaches_the_goal(&sc, &steps, "100 Hz");
}

#[test]
fn a_step_waits_for_the_obstacles_of_its_last_camera_frame() {
    let sc = scenario(CH4);
    let mut node = StrategyNode::<Ch4Strategy>::new(&sc).expect("valid");
    let v = Nonholonomic3dState {
        position: Vec3::new(0.0, 0.0, 2.0),
        heading: Vec3::y(),
    };
    for f in 0..4 {
        node.push_state(0, state_msg(&sc, f, &v, 0.0))
            .expect("vehicle 0");
    }
    assert!(
        node.next_output(0).expect("step").is_none(),
        "no obstacles yet"
    );
    let h = |f| Header::new(0, f, Schedule::new(&sc).stamp_ns(f), 0);
    node.push_observation(0, obstacles_msg(h(0), &v.position, &v.heading, 0.0))
        .expect("vehicle 0");
    let mut frames = Vec::new();
    while let Some(o) = node.next_output(0).expect("step") {
        frames.push(o.command.header.frame);
    }
    assert_eq!(frames, [0, 1, 2], "frame 3 needs the obstacles of frame 3");
    node.push_observation(0, obstacles_msg(h(3), &v.position, &v.heading, 0.0))
        .expect("vehicle 0");
    assert_eq!(
        node.next_output(0)
            .expect("step")
            .map(|o| o.command.header.frame),
        Some(3)
    );
}

#[test]
fn nan_observations_are_ignored_and_never_published() {
    let sc = scenario(CH4);
    // Every observation of 0.6 s of the manoeuvre has a NaN rate or tangent.
    let clean = fly(&sc, 40.0, |_, _| {});
    let tau = clean
        .iter()
        .find(|s| s.out.mode_switch.is_some())
        .map(|s| s.out.command.header.frame)
        .expect("R1");
    let bad = tau + 51..tau + 111;
    let steps = fly(&sc, 40.0, |f, o| {
        if bad.contains(&f) && o.has_obstacle() {
            if f % 2 == 0 {
                o.distance_rate = f64::NAN;
            } else {
                o.tangent = [f64::NAN, 0.0, 1.0];
            }
        }
    });
    let faults: Vec<_> = steps.iter().filter_map(|s| s.out.fault).collect();
    assert_eq!(faults.len(), 1, "reported once per episode");
    for f in &faults {
        assert_eq!(f.kind, event_kind::FAULT);
        assert!(f.text_str().contains("ignored"), "{}", f.text_str());
    }
    for s in &steps {
        let cmd = s.out.command;
        assert!(cmd.speed.is_finite() && cmd.turn_rate.iter().all(|x| x.is_finite()));
        let av = s.avoidance();
        let finite = [
            av.avoidance_sign,
            av.sliding_variable,
            av.speed,
            av.constraint,
        ]
        .into_iter()
        .chain(av.plane_normal)
        .chain(av.turn_direction)
        .chain(av.tangent)
        .chain(av.turn_rate)
        .all(f64::is_finite);
        assert!(finite, "{av:?}");
        assert!(!av.distance.is_nan());
    }
    // The law left M1 (obstacle lost) and started a new manoeuvre once the
    // observation came back; the vehicle still gets there.
    assert!(steps.iter().filter(|s| s.out.mode_switch.is_some()).count() >= 3);
    let goal = Vec3::from(sc.vehicles[0].goal);
    let last = steps.last().expect("steps");
    assert!((last.position - goal).norm() <= 0.05 + 1e-9);
}

#[test]
fn a_non_finite_state_stops_the_vehicle() {
    let sc = scenario(CH4);
    let mut node = StrategyNode::<Ch4Strategy>::new(&sc).expect("valid");
    let v = Nonholonomic3dState {
        position: Vec3::new(0.0, 0.0, 2.0),
        heading: Vec3::y(),
    };
    let mut s = state_msg(&sc, 0, &v, 1.0);
    s.attitude = [f64::NAN, 0.0, 0.0, 0.0];
    node.push_state(0, s).expect("vehicle 0");
    let mut s1 = state_msg(&sc, 1, &v, 1.0);
    s1.position[0] = f64::INFINITY;
    node.push_state(0, s1).expect("vehicle 0");
    let h = Header::new(0, 0, 0, 0);
    node.push_observation(0, obstacles_msg(h, &v.position, &v.heading, 1.0))
        .expect("vehicle 0");
    let out0 = node.next_output(0).expect("step").expect("frame 0");
    let out1 = node.next_output(0).expect("step").expect("frame 1");
    for out in [out0, out1] {
        assert_eq!((out.command.speed, out.command.turn_rate), (0.0, [0.0; 3]));
    }
    assert!(out0
        .fault
        .is_some_and(|e| e.text_str().contains("non-finite state")));
    assert!(out1.fault.is_none(), "one fault per episode");
}

#[test]
fn observation_and_heading_of_the_messages() {
    let none = Obstacles {
        nearest: u32::MAX,
        distance: 3.0,
        ..Default::default()
    };
    assert_eq!(observation(&none), None);
    let nan = Obstacles {
        nearest: 2,
        distance: f64::NAN,
        ..Default::default()
    };
    assert_eq!(observation(&nan), None);
    let seen = Obstacles {
        nearest: 2,
        distance: 3.0,
        distance_rate: -0.5,
        tangent: [0.0, 1.0, 0.0],
        flags: OBSTACLES_HEADING_INTERSECTS,
        ..Default::default()
    };
    let o = observation(&seen).expect("an obstacle");
    assert_eq!(
        (o.obstacle_id, o.heading_intersects, o.distance),
        (2, true, 3.0)
    );

    let mut s = State {
        attitude: quat_to_array(&attitude_of(&Vec3::new(0.0, -0.6, 0.8))),
        ..Default::default()
    };
    let a = heading(&s).expect("finite");
    assert!((a - Vec3::new(0.0, -0.6, 0.8)).norm() < 1e-12);
    s.attitude = [0.0; 4];
    assert_eq!(heading(&s), None);
    s.attitude = [1.0, f64::NAN, 0.0, 0.0];
    assert_eq!(heading(&s), None);
}
