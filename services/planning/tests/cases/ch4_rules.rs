//! Chapter-4 rules R1/R2 (and the guard), the obstacle bookkeeping and the goal, one step
//! at a time: each fires when it should, and not otherwise.

use aviary_interfaces::math::Vec3;
use aviary_planning::reactive_ch4::step;
use aviary_planning::{
    Ch4Input, Ch4Observation, Ch4Params, Ch4State, Mode, PursuitLaw, SwitchReason,
};

const GOAL: Vec3 = Vec3::new(20.0, 0.0, 0.0);

/// An obstacle whose nearest point is `nearest`, approached at `d_dot`, seen from the
/// origin (`d = ‖nearest‖`).
fn observation(id: u32, nearest: Vec3, d_dot: f64) -> Ch4Observation {
    Ch4Observation {
        distance: nearest.norm(),
        distance_rate: d_dot,
        nearest_point: nearest,
        tangent: Vec3::new(1.0, 0.0, 0.5),
        obstacle_id: id,
        heading_intersects: true,
    }
}

fn input(position: Vec3, heading: Vec3, obstacle: Option<Ch4Observation>) -> Ch4Input {
    Ch4Input {
        position,
        heading,
        goal: GOAL,
        dt: 0.01,
        obstacle,
    }
}

fn at_origin(obstacle: Option<Ch4Observation>) -> Ch4Input {
    input(Vec3::zeros(), Vec3::x(), obstacle)
}

#[test]
fn r1_fires_when_d_reaches_c_while_approaching() {
    let p = Ch4Params::default();
    let mut state = Ch4State::new();
    // Beyond C + tol: pursuit.
    let far = step(
        &mut state,
        &p,
        &at_origin(Some(observation(3, Vec3::new(2.6, 0.0, 0.0), -1.0))),
    );
    assert_eq!((far.mode, far.switch), (Mode::PurePursuit, None));
    // Receding inside C: no R1.
    let receding = step(
        &mut state,
        &p,
        &at_origin(Some(observation(3, Vec3::new(2.5, 0.0, 0.0), 0.2))),
    );
    assert_eq!(receding.switch, None);
    let out = step(
        &mut state,
        &p,
        &at_origin(Some(observation(3, Vec3::new(2.54, 0.0, 0.0), -1.0))),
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
    assert_eq!(out.mode, Mode::ObstacleAvoidance);
    assert_eq!(state.r1_disarmed_for, Some(3));
    let m = state.maneuver.expect("M1");
    assert_eq!((m.obstacle_id, m.switch_position), (3, Vec3::zeros()));
    // The plane of eq. equ:ch4:Pav through s(τ): n_Pav = T_i × a(τ).
    let expected = Vec3::new(1.0, 0.0, 0.5).cross(&Vec3::x()).normalize();
    assert!((out.plane_normal - expected).norm() < 1e-15);
    assert_eq!(out.avoidance_sign, 1.0);
}

#[test]
fn r1_is_disarmed_for_its_obstacle_until_it_leaves_c_but_armed_for_others() {
    let p = Ch4Params::default();
    let mut state = Ch4State {
        r1_disarmed_for: Some(3),
        ..Ch4State::new()
    };
    let inside = |id| Some(observation(id, Vec3::new(2.0, 0.0, 0.0), -0.5));
    let out = step(&mut state, &p, &at_origin(inside(3)));
    assert_eq!(out.switch, None, "disarmed for obstacle 3");
    // Another obstacle is armed at once.
    let mut other = state;
    let out = step(&mut other, &p, &at_origin(inside(4)));
    assert_eq!(out.switch.map(|s| s.reason), Some(SwitchReason::R1ReachedC));
    // Leaving C + tol re-arms; so does losing the obstacle.
    let _ = step(
        &mut state,
        &p,
        &at_origin(Some(observation(3, Vec3::new(2.6, 0.0, 0.0), 0.5))),
    );
    assert_eq!(state.r1_disarmed_for, None);
    let mut lost = Ch4State {
        r1_disarmed_for: Some(3),
        ..Ch4State::new()
    };
    let _ = step(&mut lost, &p, &at_origin(None));
    assert_eq!(lost.r1_disarmed_for, None);
    let out = step(&mut state, &p, &at_origin(inside(3)));
    assert_eq!(out.switch.map(|s| s.reason), Some(SwitchReason::R1ReachedC));
}

#[test]
fn guard_enters_m1_below_the_band_even_when_disarmed() {
    let p = Ch4Params::default();
    let mut state = Ch4State {
        r1_disarmed_for: Some(3),
        ..Ch4State::new()
    };
    // d = 0.45 < d₀ − ε = 0.5, approaching.
    let out = step(
        &mut state,
        &p,
        &at_origin(Some(observation(3, Vec3::new(0.45, 0.0, 0.0), -0.2))),
    );
    assert_eq!(
        out.switch.map(|s| s.reason),
        Some(SwitchReason::GuardInsideBand)
    );
    // Not when receding.
    let mut receding = Ch4State {
        r1_disarmed_for: Some(3),
        ..Ch4State::new()
    };
    let out = step(
        &mut receding,
        &p,
        &at_origin(Some(observation(3, Vec3::new(0.45, 0.0, 0.0), 0.2))),
    );
    assert_eq!(out.switch, None);
}

/// M1 around obstacle 3 entered at the origin; the vehicle then at `s` heading `a`.
fn avoiding(p: &Ch4Params) -> Ch4State {
    let mut state = Ch4State::new();
    let out = step(
        &mut state,
        p,
        &at_origin(Some(observation(3, Vec3::new(2.5, 0.0, 0.0), -1.0))),
    );
    assert_eq!(out.mode, Mode::ObstacleAvoidance);
    state
}

#[test]
fn r2_needs_the_band_and_a_heading_that_left_and_came_back_to_the_goal_cone() {
    let p = Ch4Params::default();
    let mut state = avoiding(&p);
    let s = Vec3::new(3.0, 0.0, 2.0);
    let nearest = |d: f64| {
        Some(Ch4Observation {
            distance: d,
            ..observation(3, s - Vec3::z() * d, 0.0)
        })
    };
    let at_goal = (GOAL - s).normalize();
    // Heading at G inside the band, but the cone was never left: no R2.
    let out = step(&mut state, &p, &input(s, at_goal, nearest(1.2)));
    assert_eq!(out.switch, None);
    // Leave the cone (heading up), come back: R2 only inside d ≤ d₀ + ε.
    let up = (at_goal + Vec3::z() * 0.5).normalize();
    let out = step(&mut state, &p, &input(s, up, nearest(1.2)));
    assert_eq!(out.switch, None);
    assert!(state.maneuver.expect("M1").left_goal_cone);
    let out = step(&mut state, &p, &input(s, at_goal, nearest(1.6)));
    assert_eq!(out.switch, None, "outside d₀ + ε");
    let almost = (at_goal + Vec3::z() * 0.04).normalize();
    let out = step(&mut state, &p, &input(s, almost, nearest(1.4)));
    let switch = out.switch.expect("R2 within ε̄ = 0.05 rad");
    assert_eq!(
        (switch.from, switch.to, switch.reason),
        (
            Mode::ObstacleAvoidance,
            Mode::PurePursuit,
            SwitchReason::R2HeadingToGoal
        )
    );
    assert_eq!(out.plane_normal, Vec3::zeros());
    assert_eq!(out.speed, p.v_bar);
    assert_eq!(state.r1_disarmed_for, Some(3), "R1 stays disarmed after R2");
}

#[test]
fn losing_or_changing_the_obstacle_ends_m1() {
    let p = Ch4Params::default();
    let mut state = avoiding(&p);
    let out = step(&mut state, &p, &at_origin(None));
    assert_eq!(
        out.switch.map(|s| s.reason),
        Some(SwitchReason::ObstacleLost)
    );
    let mut state = avoiding(&p);
    let out = step(
        &mut state,
        &p,
        &at_origin(Some(observation(4, Vec3::new(2.0, 0.0, 0.0), -1.0))),
    );
    assert_eq!(
        out.switch.map(|s| s.reason),
        Some(SwitchReason::ObstacleChanged)
    );
    assert_eq!(out.mode, Mode::PurePursuit);
    // The new obstacle is armed: R1 at the next step.
    let out = step(
        &mut state,
        &p,
        &at_origin(Some(observation(4, Vec3::new(2.0, 0.0, 0.0), -1.0))),
    );
    assert_eq!(out.switch.map(|s| s.reason), Some(SwitchReason::R1ReachedC));
}

#[test]
fn the_vehicle_stops_within_the_goal_tolerance_until_the_goal_moves() {
    let p = Ch4Params::default();
    let mut state = Ch4State::new();
    let near = input(GOAL - Vec3::x() * 0.04, Vec3::x(), None);
    let out = step(&mut state, &p, &near);
    assert!(out.goal_reached);
    assert_eq!((out.speed, out.turn_rate), (0.0, Vec3::zeros()));
    // Latched, even a little outside (the vehicle does not move; noise would not restart it).
    let out = step(
        &mut state,
        &p,
        &input(GOAL - Vec3::x() * 0.06, Vec3::y(), None),
    );
    assert!(out.goal_reached && out.speed == 0.0);
    let moved = Ch4Input {
        goal: GOAL + Vec3::y() * 5.0,
        ..near
    };
    let out = step(&mut state, &p, &moved);
    assert!(!out.goal_reached && out.speed == p.v_bar && out.turn_rate.norm() > 0.0);
}

#[test]
fn invalid_inputs_are_refused_without_panicking() {
    let p = Ch4Params::default();
    let mut state = Ch4State::new();
    let bad = Ch4Observation {
        tangent: Vec3::zeros(),
        ..observation(1, Vec3::new(1.0, 0.0, 0.0), -1.0)
    };
    let out = step(&mut state, &p, &at_origin(Some(bad)));
    assert!(out.observation_rejected && out.distance == f64::INFINITY && out.switch.is_none());
    let nan = Ch4Observation {
        distance: f64::NAN,
        ..observation(1, Vec3::new(1.0, 0.0, 0.0), -1.0)
    };
    assert!(step(&mut state, &p, &at_origin(Some(nan))).observation_rejected);
    for (position, heading) in [
        (Vec3::new(f64::NAN, 0.0, 0.0), Vec3::x()),
        (Vec3::zeros(), Vec3::zeros()),
        (Vec3::zeros(), Vec3::new(f64::INFINITY, 0.0, 0.0)),
    ] {
        let before = state;
        let out = step(&mut state, &p, &input(position, heading, None));
        assert!(out.vehicle_rejected);
        assert_eq!((out.speed, out.turn_rate), (0.0, Vec3::zeros()));
        assert_eq!(state, before);
    }
    let lost_goal = Ch4Input {
        goal: Vec3::new(0.0, f64::NAN, 0.0),
        ..at_origin(None)
    };
    let out = step(&mut state, &p, &lost_goal);
    assert_eq!((out.speed, out.turn_rate), (0.0, Vec3::zeros()));
}

#[test]
fn pursuit_turns_at_most_u_bar_towards_the_goal_and_lands_on_its_direction() {
    for pursuit in [PursuitLaw::MaxRate, PursuitLaw::Proportional { gain: 2.0 }] {
        let p = Ch4Params {
            pursuit,
            ..Default::default()
        };
        let mut state = Ch4State::new();
        let out = step(&mut state, &p, &input(Vec3::zeros(), Vec3::y(), None));
        assert!(
            (out.turn_rate.norm() - p.u_bar).abs() < 1e-12,
            "{pursuit:?}"
        );
        assert!(out.turn_rate.dot(&Vec3::x()) > 0.0 && out.turn_rate.dot(&Vec3::y()).abs() < 1e-15);
        // Close to the goal direction: MaxRate lands on it within the step, Proportional
        // turns at k θ.
        let theta: f64 = 0.004;
        let a = Vec3::new(theta.cos(), theta.sin(), 0.0);
        let out = step(&mut state, &p, &input(Vec3::zeros(), a, None));
        let expected = match pursuit {
            PursuitLaw::MaxRate => theta / 0.01,
            _ => 2.0 * theta,
        };
        assert!(
            (out.turn_rate.norm() - expected).abs() < 1e-9,
            "{pursuit:?}"
        );
        // On the goal direction: straight on.
        let out = step(&mut state, &p, &input(Vec3::zeros(), Vec3::x(), None));
        assert_eq!(out.turn_rate, Vec3::zeros());
    }
}

#[test]
fn rerunning_a_step_from_a_cloned_state_is_bit_for_bit_identical() {
    let p = Ch4Params::default();
    let state = avoiding(&p);
    let i = input(
        Vec3::new(0.5, 0.1, 0.2),
        Vec3::new(0.9, 0.1, 0.3),
        Some(observation(3, Vec3::new(2.0, 0.2, -0.5), -0.7)),
    );
    let (mut s1, mut s2) = (state, state);
    assert_eq!(step(&mut s1, &p, &i), step(&mut s2, &p, &i));
    assert_eq!(s1, s2);
}
