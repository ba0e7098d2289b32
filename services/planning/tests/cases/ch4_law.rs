//! Properties of the chapter-4 law (eq. `equ:ch4:navigationLaw3D`): feasibility for eq.
//! `equ:ch4:model3D` in both modes over random states, motion in the plane of
//! avoidance, the attractive sliding surface with `d → d₀`, and the sign: the printed
//! one contradicts "`Γ i_n` is always directing away from `O_i`".

use aviary_interfaces::math::Vec3;
use aviary_planning::reactive_ch4::step;
use aviary_planning::{
    Ch4Input, Ch4Maneuver, Ch4Observation, Ch4Params, Ch4State, Mode, PlaneOfAvoidance,
};
use aviary_sim::dynamics::nonholonomic3d::{
    check_input, Nonholonomic3dInput, Nonholonomic3dLimits, Nonholonomic3dState,
};

use super::ch4_world::{fly, Run, Shape, TangentChoice};
use super::rng::Rng;

const CASES: usize = 20_000;

#[test]
fn u_is_feasible_for_the_model_in_both_modes() {
    let p = Ch4Params::default();
    let limits = Nonholonomic3dLimits {
        v_max: p.v_bar,
        u_bar: p.u_bar,
    };
    let mut rng = Rng::new(11);
    let mut seen = [0usize; 2];
    for _ in 0..CASES {
        let s = rng.vec(10.0);
        let a = rng.unit();
        let mut state = Ch4State::new();
        if rng.uniform(0.0, 1.0) < 0.5 {
            // M1 with a plane built at an earlier heading (a not necessarily in P_av).
            let earlier = if rng.uniform(0.0, 1.0) < 0.5 {
                a
            } else {
                rng.unit()
            };
            state.maneuver = Some(Ch4Maneuver {
                plane: PlaneOfAvoidance::at_switch(
                    &earlier,
                    &rng.unit(),
                    &s,
                    &(s + rng.vec(3.0)),
                    rng.uniform(0.0, 1.0) < 0.5,
                ),
                obstacle_id: 0,
                tangent: rng.unit(),
                switch_position: s,
                left_goal_cone: rng.uniform(0.0, 1.0) < 0.5,
            });
        }
        let obstacle = (rng.uniform(0.0, 1.0) < 0.9).then(|| Ch4Observation {
            distance: rng.uniform(0.0, 3.0),
            distance_rate: rng.uniform(-1.0, 1.0),
            nearest_point: s + rng.vec(3.0),
            tangent: rng.unit(),
            obstacle_id: 0,
            heading_intersects: rng.uniform(0.0, 1.0) < 0.5,
        });
        let input = Ch4Input {
            position: s,
            heading: a,
            goal: s + rng.vec(20.0),
            dt: rng.uniform(0.001, 0.1),
            obstacle,
        };
        let out = step(&mut state, &p, &input);
        seen[usize::from(out.mode == Mode::ObstacleAvoidance)] += 1;
        assert!(
            out.turn_rate.dot(&a).abs() < 1e-12,
            "a·u = {}",
            out.turn_rate.dot(&a)
        );
        assert!(out.turn_rate.norm() <= p.u_bar * (1.0 + 1e-12));
        if out.mode == Mode::ObstacleAvoidance {
            let n = out.turn_rate.norm();
            assert!(n == 0.0 || (n - p.u_bar).abs() < 1e-12, "‖u‖ = {n}");
            assert!(
                out.turn_rate.dot(&out.plane_normal).abs() < 1e-12,
                "u ∉ P_av"
            );
            assert!((out.turn_direction.norm() - 1.0).abs() < 1e-12);
        }
        let vehicle = Nonholonomic3dState {
            position: s,
            heading: a,
        };
        let u = Nonholonomic3dInput {
            speed: out.speed,
            turn_rate: out.turn_rate,
        };
        assert_eq!(check_input(&limits, &vehicle, &u), Ok(()));
    }
    assert!(
        seen[0] > CASES / 5 && seen[1] > CASES / 5,
        "modes seen {seen:?}"
    );
}

/// A 2 m sphere on the course from the origin to `G`, which passes 0.3 m above its
/// centre: the heading hits it and the tangent of minimal angle goes over the top.
fn sphere_on_course() -> ([Shape; 1], Vec3, Vec3) {
    let world = [Shape::Sphere {
        centre: Vec3::new(0.0, 8.0, 0.0),
        radius: 2.0,
    }];
    (world, Vec3::new(0.0, 0.0, 0.3), Vec3::new(0.0, 16.0, 0.3))
}

fn fly_sphere(flip_law: bool) -> Run {
    let (world, start, goal) = sphere_on_course();
    fly(
        &Ch4Params::default(),
        &world,
        start,
        goal - start,
        goal,
        TangentChoice::Optimal,
        60.0,
        flip_law,
    )
}

/// The M1 steps of the (single) manoeuvre, from R1 to R2.
fn m1(run: &Run) -> &[super::ch4_world::Sample] {
    let k1 = run
        .samples
        .iter()
        .position(|s| s.out.mode == Mode::ObstacleAvoidance)
        .expect("R1 fired");
    let len = run.samples[k1..]
        .iter()
        .position(|s| s.out.mode != Mode::ObstacleAvoidance)
        .expect("R2 fired");
    &run.samples[k1..k1 + len]
}

/// Steps from `τ` until `|σ_d| ≤ band` [m/s] first holds (the reaching phase).
fn reaching_steps(m1: &[super::ch4_world::Sample], band: f64) -> usize {
    m1.iter()
        .position(|s| s.out.sliding_variable.abs() <= band)
        .unwrap_or(m1.len())
}

#[test]
fn sliding_surface_is_reached_and_d_converges_to_d0_in_the_plane() {
    let p = Ch4Params::default();
    let run = fly_sphere(false);
    assert!(run.last().out.goal_reached);
    let m1 = m1(&run);
    let tau = m1[0];
    // The motion stays in P_av through s(τ).
    for s in m1 {
        let off = (s.position - tau.position).dot(&tau.out.plane_normal);
        assert!(off.abs() < 1e-9, "{off} m off P_av");
    }
    // Reaching: |σ_d| decreases from τ until the surface is reached, well within 2 s.
    let reach = reaching_steps(m1, 0.02);
    assert!(reach < 200, "reached after {reach} steps");
    for w in m1[..reach].windows(2) {
        assert!(w[1].out.sliding_variable.abs() <= w[0].out.sliding_variable.abs() + 1e-12);
    }
    // Sliding: σ_d stays in the chattering band (one step of ū: V ū dt ≈ 0.015 m/s plus
    // the drift over a step) and d converges to d₀ from above, never below d₀ − 0.01.
    for s in &m1[reach..] {
        assert!(
            s.out.sliding_variable.abs() < 0.05,
            "σ_d = {}",
            s.out.sliding_variable
        );
        assert!(s.out.distance > p.d0 - 0.01, "d = {}", s.out.distance);
    }
    let end = m1.last().expect("M1");
    assert!(
        (end.out.distance - p.d0).abs() < 0.02,
        "d at R2 = {}",
        end.out.distance
    );
}

/// `Γ i_n·∇d` [-]: > 0 when `Γ i_n` points away from the obstacle.
fn away_component(s: &super::ch4_world::Sample) -> f64 {
    let (world, _, _) = sphere_on_course();
    let (_, nearest) = world[0].project(&s.position);
    let grad = (s.position - nearest).normalize();
    (s.out.turn_direction * s.out.avoidance_sign).dot(&grad)
}

#[test]
fn printed_sign_turns_against_gamma_and_passes_on_the_wrong_side() {
    // The corrected law: Γ i_n points away from the obstacle all along the boundary
    // ("always", thesis), and the path passes over the top, the side of T_i.
    let corrected = fly_sphere(false);
    let m1c = m1(&corrected);
    let reach = reaching_steps(m1c, 0.02);
    assert!(m1c[reach..].iter().all(|s| away_component(s) > 0.0));
    let top = |run: &Run| {
        run.samples
            .iter()
            .min_by(|a, b| a.clearance.total_cmp(&b.clearance))
            .map(|s| s.position.z)
            .expect("ran")
    };
    assert!(
        top(&corrected) > 2.0,
        "corrected passes at z = {}",
        top(&corrected)
    );
    // The printed law (u negated in M1) turns the other way at τ, through the
    // silhouette: |σ_d| first grows, the vehicle passes under the sphere, against T_i,
    // and follows the boundary with Γ i_n pointing *at* the obstacle.
    let printed = fly_sphere(true);
    let m1p = m1(&printed);
    assert!(
        m1p[1].out.sliding_variable.abs() > m1p[0].out.sliding_variable.abs(),
        "printed sign: σ_d leaves the surface at τ"
    );
    assert!(
        top(&printed) < -2.0,
        "printed passes at z = {}",
        top(&printed)
    );
    let reach = reaching_steps(m1p, 0.02);
    assert!(m1p[reach..].iter().all(|s| away_component(s) < 0.0));
}
