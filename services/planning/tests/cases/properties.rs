//! Property tests over many random states: the constraints of eqs. constraints1–2 in both
//! modes, and the steering map's defining properties.

use aviary_interfaces::math::Vec3;
use aviary_planning::{
    steering_map, step, AvoidanceManeuver, AvoidancePlane, Ch5Params, Ch5State, Mode,
    ObstacleObservation, PlannerInput, ReferenceState,
};

use super::rng::Rng;

const CASES: usize = 20_000;

#[test]
fn steering_map_is_perpendicular_and_turns_towards_w2() {
    let mut rng = Rng::new(1);
    for _ in 0..CASES {
        let w1 = rng.unit();
        let w2 = rng.vec(10.0);
        let f = steering_map(&w1, &w2);
        assert!(f.dot(&w1).abs() < 1e-12, "F·w1 = {}", f.dot(&w1));
        let parallel = w2.cross(&w1).norm() <= 1e-9 * w2.norm();
        if parallel {
            assert_eq!(f, Vec3::zeros());
        } else {
            assert!((f.norm() - 1.0).abs() < 1e-12);
            assert!(f.dot(&w2) > 0.0, "F·w2 = {}", f.dot(&w2));
            // F lies in span{w1, w2}.
            assert!(f.dot(&w1.cross(&w2)).abs() < 1e-9 * w2.norm());
        }
        // Parallel and anti-parallel w2 give F = 0.
        let k = rng.uniform(-5.0, 5.0);
        assert_eq!(steering_map(&w1, &(w1 * k)), Vec3::zeros(), "k = {k}");
    }
}

fn random_state(rng: &mut Rng, params: &Ch5Params) -> Ch5State {
    let position = rng.vec(5.0);
    let heading = rng.unit();
    let mut state =
        Ch5State::new(position, heading, position + rng.vec(5.0), params).expect("valid");
    state.reference = ReferenceState {
        position,
        heading,
        speed: rng.uniform(0.0, 1.0),
    };
    if rng.uniform(0.0, 1.0) < 0.5 {
        // M2 with a plane built at some earlier heading (s_r not necessarily in P_av).
        let earlier = if rng.uniform(0.0, 1.0) < 0.5 {
            heading
        } else {
            rng.unit()
        };
        state.maneuver = Some(AvoidanceManeuver {
            plane: AvoidancePlane::at_switch(
                &earlier,
                &rng.unit(),
                &position,
                &(position + rng.vec(1.0)),
                rng.uniform(0.0, 1.0) < 0.5,
            ),
            safe_direction: rng.unit(),
            switch_position: position,
            left_goal_cone: rng.uniform(0.0, 1.0) < 0.5,
        });
    }
    state.r1_armed = rng.uniform(0.0, 1.0) < 0.5;
    state
}

#[test]
fn omega_is_perpendicular_to_heading_and_bounded_in_both_modes() {
    let params = Ch5Params::default();
    let mut rng = Rng::new(2);
    let mut seen = [0usize; 2];
    for _ in 0..CASES {
        let mut state = random_state(&mut rng, &params);
        let p = state.reference.position;
        let obstacle = (rng.uniform(0.0, 1.0) < 0.9).then(|| ObstacleObservation {
            distance: rng.uniform(0.0, 2.0),
            distance_rate: rng.uniform(-1.0, 1.0),
            nearest_point: p + rng.vec(1.2),
            safe_direction: rng.vec(1.0) + Vec3::new(0.0, 0.0, 1e-3),
            heading_intersects: rng.uniform(0.0, 1.0) < 0.5,
        });
        let input = PlannerInput {
            goal: p + rng.vec(8.0),
            dt: rng.uniform(0.001, 0.05),
            obstacle,
        };
        let out = step(&mut state, &params, &input);
        seen[usize::from(out.mode == Mode::ObstacleAvoidance)] += 1;
        assert!(
            out.omega.dot(&out.heading).abs() < 1e-12,
            "s_r·Ω = {}",
            out.omega.dot(&out.heading)
        );
        assert!(
            out.omega.norm() <= params.omega_max * (1.0 + 1e-12),
            "‖Ω‖ = {}",
            out.omega.norm()
        );
        assert!((state.reference.heading.norm() - 1.0).abs() < 1e-14);
        assert!(out.acceleration.iter().all(|a| a.is_finite()));
    }
    assert!(
        seen[0] > CASES / 5 && seen[1] > CASES / 5,
        "modes seen {seen:?}"
    );
}
