//! Rules R1/R2 (and the guard) fire when they should, and not otherwise.

use aviary_interfaces::math::Vec3;
use aviary_planning::{
    step, AvoidanceManeuver, AvoidancePlane, Ch5InitError, Ch5Params, Ch5ParamsError, Ch5State,
    DistanceSource, Mode, ObstacleObservation, PlannerInput, SwitchReason,
};

const GOAL: Vec3 = Vec3::new(6.0, 0.0, 0.0);

/// M1, at the origin, heading +x at 0.5 m/s.
fn cruising(params: &Ch5Params) -> Ch5State {
    Ch5State::new(Vec3::zeros(), Vec3::new(0.5, 0.0, 0.0), GOAL, params).expect("valid")
}

fn obstacle_at(nearest: Vec3, distance_rate: f64) -> Option<ObstacleObservation> {
    Some(ObstacleObservation {
        distance: nearest.norm(),
        distance_rate,
        nearest_point: nearest,
        safe_direction: Vec3::y(),
        heading_intersects: true,
    })
}

fn input(obstacle: Option<ObstacleObservation>) -> PlannerInput {
    PlannerInput {
        goal: GOAL,
        dt: 0.01,
        obstacle,
    }
}

#[test]
fn r1_fires_when_d_reaches_c_while_approaching() {
    let params = Ch5Params::default();
    let mut state = cruising(&params);
    let out = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.76, 0.0, 0.0), -0.5)),
    );
    let switch = out.switch.expect("R1");
    assert_eq!(
        (switch.from, switch.to, switch.reason),
        (
            Mode::PurePursuit,
            Mode::ObstacleAvoidance,
            SwitchReason::R1ReachedC
        )
    );
    assert!(out.distance_rate < 0.0 && (out.distance - 0.76).abs() < 1e-12);
    assert_eq!(state.mode(), Mode::ObstacleAvoidance);
    assert!(!state.r1_armed);
}

#[test]
fn r1_does_not_fire_outside_c_plus_tolerance() {
    let params = Ch5Params::default();
    let mut state = cruising(&params);
    let out = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.8, 0.0, 0.0), -0.5)),
    );
    assert_eq!(out.switch, None);
    assert_eq!(out.mode, Mode::PurePursuit);
}

#[test]
fn r1_does_not_fire_when_receding() {
    let params = Ch5Params::default();
    let mut state = cruising(&params);
    // Obstacle 0.6 m behind: ḋ = +V.
    let out = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(-0.6, 0.0, 0.0), 0.5)),
    );
    assert!(out.distance_rate > 0.0);
    assert_eq!(out.switch, None);
    // Observed source: an observed ḋ > 0 blocks R1 even inside C.
    let observed = Ch5Params {
        distance_source: DistanceSource::Observed,
        ..Default::default()
    };
    let mut state = cruising(&observed);
    let out = step(
        &mut state,
        &observed,
        &input(obstacle_at(Vec3::new(0.7, 0.0, 0.0), 0.1)),
    );
    assert_eq!(out.switch, None);
    let out = step(
        &mut state,
        &observed,
        &input(obstacle_at(Vec3::new(0.7, 0.0, 0.0), -0.1)),
    );
    assert_eq!(out.switch.map(|s| s.reason), Some(SwitchReason::R1ReachedC));
}

#[test]
fn r1_rearms_only_after_leaving_c_and_guard_covers_the_band() {
    let params = Ch5Params::default();
    let mut state = cruising(&params);
    state.r1_armed = false;
    let out = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.7, 0.0, 0.0), -0.5)),
    );
    assert_eq!(out.switch, None, "disarmed R1 must not fire");
    // Below d₀ − ε while approaching: the guard fires anyway.
    let mut guarded = cruising(&params);
    guarded.r1_armed = false;
    let out = step(
        &mut guarded,
        &params,
        &input(obstacle_at(Vec3::new(0.35, 0.0, 0.0), -0.5)),
    );
    assert_eq!(
        out.switch.map(|s| s.reason),
        Some(SwitchReason::GuardInsideBand)
    );
    // Leaving C re-arms.
    let _ = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.0, 0.9, 0.0), 0.0)),
    );
    assert!(state.r1_armed);
    state.reference.position = Vec3::zeros();
    state.reference.heading = Vec3::x();
    let out = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.74, 0.0, 0.0), -0.5)),
    );
    assert_eq!(out.switch.map(|s| s.reason), Some(SwitchReason::R1ReachedC));
}

/// M2 with the obstacle 0.55 m to the right, heading `heading`.
fn avoiding(params: &Ch5Params, heading: Vec3, left_goal_cone: bool) -> Ch5State {
    let mut state = cruising(params);
    state.reference.heading = heading.normalize();
    state.maneuver = Some(AvoidanceManeuver {
        plane: AvoidancePlane::at_switch(
            &Vec3::x(),
            &Vec3::y(),
            &Vec3::zeros(),
            &Vec3::new(0.7, 0.0, 0.0),
            true,
        ),
        safe_direction: Vec3::y(),
        switch_position: Vec3::zeros(),
        left_goal_cone,
    });
    state
}

#[test]
fn r2_fires_when_heading_at_goal_within_d0_plus_epsilon() {
    let params = Ch5Params::default();
    let mut state = avoiding(&params, Vec3::x(), true);
    let out = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.0, -0.55, 0.0), 0.0)),
    );
    let switch = out.switch.expect("R2");
    assert_eq!(
        (switch.from, switch.to, switch.reason),
        (
            Mode::ObstacleAvoidance,
            Mode::PurePursuit,
            SwitchReason::R2HeadingToGoal
        )
    );
    assert_eq!(out.mode, Mode::PurePursuit);
    // Outside the band, or heading off by more than ε̄: stays in M2.
    let mut far = avoiding(&params, Vec3::x(), true);
    let out = step(
        &mut far,
        &params,
        &input(obstacle_at(Vec3::new(0.0, -0.65, 0.0), 0.0)),
    );
    assert_eq!((out.switch, out.mode), (None, Mode::ObstacleAvoidance));
    let off = Vec3::new(1.0, (params.epsilon_bar * 1.5).tan(), 0.0);
    let mut off_heading = avoiding(&params, off, true);
    let out = step(
        &mut off_heading,
        &params,
        &input(obstacle_at(Vec3::new(0.0, -0.55, 0.0), 0.0)),
    );
    assert_eq!((out.switch, out.mode), (None, Mode::ObstacleAvoidance));
}

#[test]
fn r2_waits_until_the_heading_has_left_the_goal_cone() {
    let params = Ch5Params::default();
    let mut state = avoiding(&params, Vec3::x(), false);
    let out = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.0, -0.55, 0.0), 0.0)),
    );
    assert_eq!(out.switch, None);
    assert!(!state.maneuver.expect("M2").left_goal_cone);
    state.reference.heading = Vec3::y();
    let _ = step(
        &mut state,
        &params,
        &input(obstacle_at(Vec3::new(0.3, -0.55, 0.0), 0.0)),
    );
    assert!(state.maneuver.expect("M2").left_goal_cone);
}

#[test]
fn lost_observation_returns_to_pure_pursuit() {
    let params = Ch5Params::default();
    let mut state = avoiding(&params, Vec3::y(), true);
    let out = step(&mut state, &params, &input(None));
    assert_eq!(
        out.switch.map(|s| s.reason),
        Some(SwitchReason::ObstacleLost)
    );
    assert_eq!(out.distance, f64::INFINITY);
}

#[test]
fn invalid_observation_is_ignored_and_reported() {
    let params = Ch5Params::default();
    let mut state = cruising(&params);
    let mut bad = obstacle_at(Vec3::new(0.7, 0.0, 0.0), -0.5);
    if let Some(o) = bad.as_mut() {
        o.nearest_point.x = f64::NAN;
    }
    let out = step(&mut state, &params, &input(bad));
    assert!(out.observation_rejected);
    assert_eq!(out.switch, None);
    assert!(out.acceleration.iter().all(|a| a.is_finite()));
}

#[test]
fn goal_is_reached_without_overshoot_and_held() {
    let params = Ch5Params::default();
    let goal = Vec3::new(0.5, 0.2, 1.0);
    let mut state =
        Ch5State::new(Vec3::new(0.0, 0.0, 1.0), Vec3::zeros(), goal, &params).expect("valid");
    let mut closest = f64::INFINITY;
    let mut out = None;
    for _ in 0..1000 {
        let o = step(
            &mut state,
            &params,
            &PlannerInput {
                goal,
                dt: 0.01,
                obstacle: None,
            },
        );
        let along = (goal - o.position).dot(&(goal - Vec3::new(0.0, 0.0, 1.0)));
        assert!(along > -1e-9, "overshoot");
        closest = closest.min((goal - o.position).norm());
        out = Some(o);
    }
    let out = out.expect("ran");
    assert!(out.goal_reached && closest <= params.goal_tolerance);
    assert!(out.speed < 1e-3 && out.omega == Vec3::zeros());
}

#[test]
fn invalid_dt_does_not_advance() {
    let params = Ch5Params::default();
    let mut state = cruising(&params);
    let before = state.reference;
    for dt in [0.0, -0.01, f64::NAN] {
        let _ = step(
            &mut state,
            &params,
            &PlannerInput {
                goal: GOAL,
                dt,
                obstacle: None,
            },
        );
        assert_eq!(state.reference, before);
    }
}

#[test]
fn init_rejects_bad_params_and_inputs() {
    let bad = Ch5Params {
        gamma: -1.0,
        ..Default::default()
    };
    match Ch5State::new(Vec3::zeros(), Vec3::zeros(), GOAL, &bad) {
        Err(Ch5InitError::Params(Ch5ParamsError::Invalid { field, .. })) => {
            assert_eq!(field, "gamma")
        }
        other => panic!("{other:?}"),
    }
    let err = Ch5State::new(
        Vec3::new(f64::NAN, 0.0, 0.0),
        Vec3::zeros(),
        GOAL,
        &Ch5Params::default(),
    );
    assert_eq!(err, Err(Ch5InitError::NonFinite { field: "position" }));
}

#[test]
fn yaw_follows_the_heading_by_default_or_is_fixed() {
    let params = Ch5Params {
        yaw: aviary_planning::YawMode::Fixed(0.0),
        ..Default::default()
    };
    let mut state = cruising(&params);
    state.reference.heading = Vec3::new(0.0, 1.0, 0.0);
    assert_eq!(step(&mut state, &params, &input(None)).yaw, 0.0);
    let aligned = Ch5Params::default();
    assert_eq!(aligned.yaw, aviary_planning::YawMode::AlignWithHeading);
    let mut state = cruising(&aligned);
    state.reference.heading = Vec3::new(0.0, 1.0, 0.0);
    let yaw = step(&mut state, &aligned, &input(None)).yaw;
    assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12, "{yaw}");
    // Vertical heading: the last yaw is held.
    state.reference.heading = Vec3::z();
    assert_eq!(step(&mut state, &aligned, &input(None)).yaw, yaw);
}
