//! Thesis ch. 4, first scenario (`fig:ch4:simSingle`): one ellipsoid, centre [5, 3, −3],
//! semi-axes 5, 7, 2, from s₀ = [5, 12, 2] to G = [5, −6, 1], `a(0)` towards G; with the
//! tangent of minimal angle (eq. `equ:ch4:optProblem`, sensing's solver) and with random
//! tangents, as the thesis's figure does.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;
use aviary_planning::{Ch4Params, Mode, SwitchReason};

use super::ch4_world::{assert_target_reaching, fly, Run, Shape, TangentChoice};
use super::rng::Rng;

const START: Vec3 = Vec3::new(5.0, 12.0, 2.0);
const GOAL: Vec3 = Vec3::new(5.0, -6.0, 1.0);

fn world() -> [Shape; 1] {
    let e = Ellipsoid::axis_aligned(Vec3::new(5.0, 3.0, -3.0), Vec3::new(5.0, 7.0, 2.0))
        .expect("valid ellipsoid");
    [Shape::Ellipsoid(e)]
}

fn run(choice: TangentChoice) -> Run {
    fly(
        &Ch4Params::default(),
        &world(),
        START,
        GOAL - START,
        GOAL,
        choice,
        120.0,
        false,
    )
}

/// One manoeuvre, R1 then R2, in a plane through s(τ) that contains G (Assumption 1).
fn check_one_maneuver(run: &Run, label: &str) {
    let p = Ch4Params::default();
    let reasons: Vec<_> = run
        .samples
        .iter()
        .filter_map(|s| s.out.switch.map(|w| w.reason))
        .collect();
    assert_eq!(
        reasons,
        [SwitchReason::R1ReachedC, SwitchReason::R2HeadingToGoal],
        "{label}"
    );
    let k1 = run
        .samples
        .iter()
        .position(|s| s.out.mode == Mode::ObstacleAvoidance)
        .expect("R1");
    let tau = run.samples[k1];
    assert!(tau.out.distance <= p.c + p.r1_tolerance && tau.out.distance_rate < 0.0);
    // G ∈ P_av: a(τ) points at G.
    let g_off = (GOAL - tau.position).dot(&tau.out.plane_normal);
    assert!(g_off.abs() < 1e-9, "{label}: G is {g_off} m off P_av");
    for s in run.samples[k1..]
        .iter()
        .take_while(|s| s.out.mode == Mode::ObstacleAvoidance)
    {
        let off = (s.position - tau.position).dot(&tau.out.plane_normal);
        assert!(off.abs() < 1e-9, "{label}: {off} m off P_av");
    }
}

#[test]
fn optimal_tangent_reaches_the_goal_safely() {
    let run = run(TangentChoice::Optimal);
    let (d_m1, clearance) = assert_target_reaching(&run, &Ch4Params::default(), GOAL, "optimal");
    check_one_maneuver(&run, "optimal");
    assert!(
        d_m1 > 0.99 && clearance > 0.9,
        "d_m1 {d_m1}, clearance {clearance}"
    );
}

#[test]
fn random_tangents_reach_the_goal_safely_on_different_paths() {
    let mut planes = Vec::new();
    for seed in 1..=6 {
        let run = run(TangentChoice::Random(Rng::new(seed)));
        let label = format!("seed {seed}");
        assert_target_reaching(&run, &Ch4Params::default(), GOAL, &label);
        check_one_maneuver(&run, &label);
        let k1 = run
            .samples
            .iter()
            .position(|s| s.out.mode == Mode::ObstacleAvoidance)
            .expect("R1");
        planes.push(run.samples[k1].out.plane_normal);
    }
    // Different tangents span different planes of avoidance (different 3D paths).
    let distinct = planes
        .iter()
        .enumerate()
        .filter(|(i, n)| planes[..*i].iter().all(|m| m.dot(n).abs() < 0.999))
        .count();
    assert!(distinct >= 4, "planes {planes:?}");
}
