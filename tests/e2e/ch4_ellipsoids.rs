//! Thesis ch4 (3D reactive navigation among ellipsoids) through the real process
//! group: sim (`nonholonomic3d`, abstract sensing) → sensing (`ellipsoids`: fitted
//! ellipsoids, d_i, ḋ_i, T_i) → planning (`reactive_ch4`) → sim, no control process.
//! The success criteria are read back from the MCAP.

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::msgs::{
    AvoidanceState, Obstacles, State, SteeringCommand, MODE_OBSTACLE_AVOIDANCE,
};

use crate::support::{
    assert_nothing_left, run, shipped_scenario, spawned_pids, Recording, Scratch,
};

/// The thesis parameters of every ch4 scenario.
const D0: f64 = 1.0;
const V_BAR: f64 = 1.0;
const U_BAR: f64 = 1.5;
/// `[success] min_clearance` of the ch4 scenarios (d_safe < d₀).
const D_SAFE: f64 = 0.5;
const GOAL_TOLERANCE: f64 = 0.2;
/// How far below d₀ the true clearance may be while avoiding: the sliding-mode law of
/// eq. navigationLaw3D keeps the *sensed* d in a band around d₀ (ε, δ, sampling), and
/// the fit of a partial surface may stand off the true surface by a few centimetres.
const D0_TOLERANCE: f64 = 0.1;
/// |a·u| [1/s] allowed: the model refuses above 1e-9; the law builds u ⟂ a exactly.
const PERPENDICULAR: f64 = 1e-9;

struct Flight {
    states: Vec<State>,
    avoidance: Vec<AvoidanceState>,
    steering: Vec<SteeringCommand>,
    obstacles: Vec<Obstacles>,
}

fn heading(s: &State) -> Vec3 {
    let [w, x, y, z] = s.attitude;
    Quat::from_quaternion(aviary_interfaces::nalgebra::Quaternion::new(w, x, y, z)) * Vec3::x()
}

/// Runs `scenario`, asserts success and the ch4 criteria, returns the recording.
fn fly(scenario: &std::path::Path, tag: &str, goal: [f64; 3]) -> Flight {
    let scratch = Scratch::new(tag);
    let out = run(scenario, &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "{tag} must succeed\n{t}");
    let children = spawned_pids(&out.stderr);
    let roles: Vec<&str> = children.iter().map(|(r, _)| r.as_str()).collect();
    assert_eq!(
        roles,
        ["recorder", "sensing", "planning", "sim"],
        "no control\n{t}"
    );
    assert_nothing_left(&scratch, &children, &t);

    let rec = Recording::read(&scratch.record);
    let f = Flight {
        states: rec.decode::<State>("/v0/state"),
        avoidance: rec.decode::<AvoidanceState>("/v0/avoidance"),
        steering: rec.decode::<SteeringCommand>("/v0/steering"),
        obstacles: rec.decode::<Obstacles>("/v0/obstacles"),
    };
    assert_eq!(
        rec.count("/v0/command"),
        0,
        "a kinematic vehicle has no attitude command"
    );
    assert_eq!(rec.count("/v0/reference"), 0, "nor a trajectory reference");
    check_criteria(&f, tag, goal);
    f
}

fn check_criteria(f: &Flight, tag: &str, goal: [f64; 3]) {
    // G reached.
    let last = f.states.last().expect("states");
    let miss = (last.position() - Vec3::from(goal)).norm();
    assert!(miss <= GOAL_TOLERANCE, "{tag}: ends {miss:.3} m from G");
    // Never below d_safe (true clearance, the sim's exact distance to the ellipsoids).
    let min = f
        .states
        .iter()
        .map(|s| s.clearance)
        .fold(f64::INFINITY, f64::min);
    assert!(
        min >= D_SAFE,
        "{tag}: clearance {min:.3} m < d_safe {D_SAFE} m"
    );
    // While avoiding obstacle i (M1): its true clearance ≥ d₀ − tolerance.
    let state_at = |frame: u64| f.states.iter().find(|s| s.header.frame == frame);
    let mut m1 = 0;
    for a in f
        .avoidance
        .iter()
        .filter(|a| a.mode == MODE_OBSTACLE_AVOIDANCE)
    {
        m1 += 1;
        let s = state_at(a.header.frame).expect("a state per planning frame");
        assert!(
            s.clearance >= D0 - D0_TOLERANCE,
            "{tag}: frame {}: clearance {:.3} m while avoiding (d₀ = {D0})",
            a.header.frame,
            s.clearance
        );
        // The plane of avoidance n = T_i × a(τ) is a unit normal ⟂ T_i(τ).
        let n = Vec3::from(a.plane_normal);
        assert!(
            (n.norm() - 1.0).abs() < 1e-9,
            "{tag}: |n_Pav| = {}",
            n.norm()
        );
        assert!(
            n.dot(&Vec3::from(a.tangent)).abs() < 1e-9,
            "{tag}: n_Pav ⟂ T_i"
        );
        assert!(a.avoidance_sign.abs() == 1.0, "{tag}: Γ = ±1");
    }
    assert!(
        m1 > 100,
        "{tag}: the vehicle never avoided an obstacle ({m1} M1 frames)"
    );
    // a·u = 0, ‖u‖ ≤ ū, V ∈ [0, V̄] for every command, at the state it was computed from.
    for c in &f.steering {
        let s = state_at(c.header.frame).expect("a state per command");
        let u = Vec3::from(c.turn_rate);
        assert!(
            heading(s).dot(&u).abs() <= PERPENDICULAR,
            "{tag}: a·u at {}",
            c.header.frame
        );
        assert!(
            u.norm() <= U_BAR * (1.0 + 1e-12),
            "{tag}: ‖u‖ = {}",
            u.norm()
        );
        assert!((0.0..=V_BAR).contains(&c.speed), "{tag}: V = {}", c.speed);
    }
    // The fitted ellipsoids and T_i are recorded: a unit tangent whenever one is seen.
    let seen: Vec<&Obstacles> = f.obstacles.iter().filter(|o| o.has_obstacle()).collect();
    assert!(!seen.is_empty(), "{tag}: sensing never fitted an obstacle");
    for o in seen {
        assert!(
            o.count >= 1
                && o.ellipsoids()
                    .iter()
                    .all(|e| e.semi_axes.iter().all(|a| *a > 0.0))
        );
        assert!(
            (Vec3::from(o.tangent).norm() - 1.0).abs() < 1e-9,
            "{tag}: |T_i|"
        );
    }
}

#[test]
fn ch4_single_ellipsoid_reaches_g_keeping_d0() {
    fly(
        &shipped_scenario("ch4_single_ellipsoid.toml"),
        "ch4-single",
        [5.0, -6.0, 1.0],
    );
}

#[test]
fn ch4_five_ellipsoids_reaches_g_among_all_five() {
    let f = fly(
        &shipped_scenario("ch4_five_ellipsoids.toml"),
        "ch4-five",
        [-10.0, 35.0, 14.0],
    );
    // Several obstacles were avoided in turn (distinct ids in M1).
    let mut ids: Vec<u32> = f
        .avoidance
        .iter()
        .filter(|a| a.mode == MODE_OBSTACLE_AVOIDANCE)
        .map(|a| a.obstacle_id)
        .collect();
    ids.dedup();
    assert!(ids.len() >= 2, "avoided obstacles: {ids:?}");
}

/// Fig. ch4:simSingle: random choices of T_i give different safe paths, all reaching G.
#[test]
fn ch4_random_tangents_reach_g_on_different_paths() {
    let base = shipped_scenario("ch4_single_ellipsoid.toml");
    let mut lowest = Vec::new();
    for seed in 1..=5 {
        let scratch = Scratch::new(&format!("ch4-rnd-cfg{seed}"));
        let variant = scratch.scenario_variant(
            &base,
            &format!("ch4_random_{seed}"),
            &[(
                "tangent = \"optimal\"",
                &format!("tangent = \"random\"\nseed = {seed}"),
            )],
        );
        let f = fly(&variant, &format!("ch4-rnd{seed}"), [5.0, -6.0, 1.0]);
        // Where the path went: its lowest point and its most eastward one.
        let z = f
            .states
            .iter()
            .map(|s| s.position[2])
            .fold(f64::INFINITY, f64::min);
        let x = f
            .states
            .iter()
            .map(|s| s.position[0])
            .fold(f64::NEG_INFINITY, f64::max);
        lowest.push((z, x));
    }
    let distinct = lowest
        .iter()
        .enumerate()
        .filter(|(i, a)| {
            lowest[..*i]
                .iter()
                .all(|b| (a.0 - b.0).abs() + (a.1 - b.1).abs() > 0.05)
        })
        .count();
    assert!(
        distinct >= 3,
        "the random T_i gave too few distinct paths: {lowest:?}"
    );
}

/// The single-ellipsoid case with the depth camera on the `nonholonomic3d` vehicle:
/// sensing-based T_i from real clouds (partial views of the obstacle).
#[test]
fn ch4_single_ellipsoid_with_the_camera_reaches_g_keeping_d0() {
    let f = fly(
        &shipped_scenario("ch4_single_ellipsoid_camera.toml"),
        "ch4-cam",
        [5.0, -6.0, 1.0],
    );
    // One obstacle, one id while avoiding it.
    let mut ids: Vec<u32> = f
        .avoidance
        .iter()
        .filter(|a| a.mode == MODE_OBSTACLE_AVOIDANCE)
        .map(|a| a.obstacle_id)
        .collect();
    ids.dedup();
    assert_eq!(ids, [0], "the camera's partial views kept one obstacle id");
}
