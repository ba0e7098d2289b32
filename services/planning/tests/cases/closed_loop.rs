//! Closed-loop kinematic simulations of the thesis ch. 5 experiments: a 0.5 m sphere on
//! the straight line from [0,0,1] to [6,0,1], the four safe directions i_T of ch. 5.

use aviary_interfaces::math::Vec3;
use aviary_planning::{Ch5Params, Mode, SwitchReason};

use super::sphere::{simulate, thesis_sphere, Run, DT, GOAL, START};

/// Safety margin d_safe [m] (< d₀ = 0.5 m).
const D_SAFE: f64 = 0.25;
const DURATION: f64 = 30.0;

fn unit(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z).normalize()
}

/// Distance of `p` from the straight line START→GOAL and the offset vector.
fn line_offset(p: &Vec3) -> Vec3 {
    let axis = (GOAL - START).normalize();
    let rel = p - START;
    rel - axis * axis.dot(&rel)
}

/// Common checks; `expected_side` is the unit direction (⟂ line) the path must bulge to.
fn check_avoidance(run: &Run, expected_side: Vec3, min_offset: f64, label: &str) {
    let params = Ch5Params::default();
    let last = run.outputs.last().expect("ran");
    assert!(
        last.goal_reached,
        "{label}: goal not reached, at {:?}",
        last.position
    );
    assert!(
        (last.position - GOAL).norm() < 0.1,
        "{label}: final {:?}",
        last.position
    );
    assert!(
        run.min_surface_distance >= D_SAFE,
        "{label}: min distance {} < d_safe",
        run.min_surface_distance
    );
    // Exactly one manoeuvre: R1 then R2.
    let reasons: Vec<_> = run.switches.iter().map(|(_, s)| s.reason).collect();
    assert_eq!(
        reasons,
        [SwitchReason::R1ReachedC, SwitchReason::R2HeadingToGoal],
        "{label}"
    );
    let (k1, k2) = (run.switches[0].0, run.switches[1].0);
    let m2 = &run.outputs[k1..k2];
    assert!(m2.iter().all(|o| o.mode == Mode::ObstacleAvoidance));
    // d at the switches.
    assert!(
        run.outputs[k1].distance <= params.c + params.r1_tolerance
            && run.outputs[k1].distance_rate < 0.0
    );
    assert!(
        run.outputs[k2].distance <= params.d0 + params.epsilon,
        "{label}"
    );
    // The M2 path lies in the plane of avoidance through p_r(t_s1).
    let plane_normal = run.outputs[k1].heading.cross(&expected_side).normalize();
    let p_s1 = run.outputs[k1].position;
    for o in m2 {
        let off_plane = (o.position - p_s1).dot(&plane_normal).abs();
        assert!(off_plane < 1e-9, "{label}: {off_plane} m off P_av");
    }
    // It leaves the straight line towards the expected side (by about r + d₀ for a
    // centred sphere).
    let widest = m2
        .iter()
        .map(|o| line_offset(&o.position))
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .expect("M2 steps");
    assert!(
        widest.norm() > min_offset,
        "{label}: max offset {}",
        widest.norm()
    );
    assert!(
        widest.normalize().dot(&expected_side) > 0.99,
        "{label}: offset {widest:?}"
    );
    // d stays in the band [d₀ − 0.05, C + tol] and decreases towards d₀ (its slow
    // convergence, set by χ's slope γ = 0.5/s, is shown by
    // `large_sphere_distance_converges_to_d0`).
    let upper = params.c + params.r1_tolerance;
    assert!(
        m2.iter()
            .all(|o| o.distance > params.d0 - 0.05 && o.distance <= upper),
        "{label}"
    );
    let half = &m2[m2.len() / 2..];
    assert!(
        half.windows(2)
            .all(|w| w[1].distance <= w[0].distance + 1e-9),
        "{label}"
    );
}

fn run_case(i_t: Vec3, expected_side: Vec3, label: &str) {
    let run = simulate(
        &Ch5Params::default(),
        &thesis_sphere(),
        i_t,
        1,
        DT,
        DURATION,
    );
    check_avoidance(&run, expected_side, 0.9, label);
}

#[test]
fn case1_safe_direction_0_2_m1() {
    let i_t = unit(0.0, 2.0, -1.0);
    run_case(i_t, i_t, "case 1");
}

#[test]
fn case2_safe_direction_0_0_m1() {
    run_case(unit(0.0, 0.0, -1.0), -Vec3::z(), "case 2");
}

#[test]
fn case3_safe_direction_backwards_uses_fallback_plane() {
    // i_T = −x is anti-parallel to s_r(t_s1) = +x and the obstacle is dead ahead:
    // P_av falls back to the horizontal plane, turning left (+y).
    run_case(unit(-1.0, 0.0, 0.0), Vec3::y(), "case 3");
}

#[test]
fn case4_safe_direction_0_3_1() {
    let i_t = unit(0.0, 3.0, 1.0);
    run_case(i_t, i_t, "case 4");
}

#[test]
fn offset_sphere_is_passed_on_its_free_side() {
    // Centre 0.3 m to the right of the line, i_T to the left: the nearer free edge.
    let sphere = super::sphere::Sphere {
        centre: Vec3::new(3.0, -0.3, 1.0),
        radius: 0.5,
    };
    let run = simulate(&Ch5Params::default(), &sphere, Vec3::y(), 1, DT, DURATION);
    check_avoidance(&run, Vec3::y(), 0.6, "offset");
}

#[test]
fn observations_at_30hz_planner_at_100hz() {
    let i_t = unit(0.0, 2.0, -1.0);
    let run = simulate(
        &Ch5Params::default(),
        &thesis_sphere(),
        i_t,
        3,
        DT,
        DURATION,
    );
    check_avoidance(&run, i_t, 0.9, "30 Hz");
}

#[test]
fn observed_distance_source_also_avoids() {
    let params = Ch5Params {
        distance_source: aviary_planning::DistanceSource::Observed,
        ..Default::default()
    };
    let i_t = unit(0.0, 0.0, -1.0);
    let run = simulate(&params, &thesis_sphere(), i_t, 1, DT, DURATION);
    check_avoidance(&run, -Vec3::z(), 0.9, "observed");
}

#[test]
fn large_sphere_distance_converges_to_d0() {
    // A 2 m sphere: the manoeuvre lasts long enough for σ_d → 0 to bring d to d₀.
    let params = Ch5Params::default();
    let big = super::sphere::Sphere {
        centre: Vec3::new(3.0, 0.0, 1.0),
        radius: 2.0,
    };
    let run = simulate(&params, &big, unit(0.0, 1.0, 0.0), 1, DT, 60.0);
    assert_eq!(run.switches.len(), 2, "{:?}", run.switches);
    let (k1, k2) = (run.switches[0].0, run.switches[1].0);
    assert!(run.outputs.last().expect("ran").goal_reached);
    assert!(run.min_surface_distance > D_SAFE);
    let m2 = &run.outputs[k1..k2];
    assert!(m2.iter().all(|o| o.distance > params.d0 - 0.03));
    let end = &m2[m2.len() * 3 / 4..];
    for o in end {
        assert!((o.distance - params.d0).abs() < 0.03, "d = {}", o.distance);
    }
}

#[test]
fn without_avoidance_the_same_flight_collides() {
    let params = Ch5Params {
        avoidance_enabled: false,
        ..Default::default()
    };
    let run = simulate(
        &params,
        &thesis_sphere(),
        unit(0.0, 2.0, -1.0),
        1,
        DT,
        DURATION,
    );
    assert!(run.switches.is_empty());
    assert!(
        run.min_surface_distance < 0.0,
        "min distance {}",
        run.min_surface_distance
    );
}

#[test]
fn rerunning_a_frame_is_bit_for_bit_reproducible() {
    let params = Ch5Params::default();
    let i_t = unit(0.0, 3.0, 1.0);
    let run = simulate(&params, &thesis_sphere(), i_t, 1, DT, 6.0);
    let a = simulate(&params, &thesis_sphere(), i_t, 1, DT, 6.0);
    assert_eq!(run.state, a.state);
    // Re-run one frame from a cloned state.
    let mut s1 = run.state;
    let mut s2 = run.state;
    let o = thesis_sphere().observe(&s1.reference.position, &s1.reference.velocity(), i_t);
    let input = aviary_planning::PlannerInput {
        goal: GOAL,
        dt: DT,
        obstacle: Some(o),
    };
    let (o1, o2) = (
        aviary_planning::step(&mut s1, &params, &input),
        aviary_planning::step(&mut s2, &params, &input),
    );
    assert_eq!(o1, o2);
    assert_eq!(s1, s2);
}
