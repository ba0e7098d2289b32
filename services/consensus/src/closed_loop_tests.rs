//! Closed-loop tests of the whole library: the ch8 model (integrated by
//! [`crate::test_model`]) driven by an [`AgentHost`] at dt = 0.1 s.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{AgentState, FlockingState, NO_PROXIMITY};

use crate::agent_host::AgentHost;
use crate::flocking_params::FlockingParams;
use crate::lyapunov::lyapunov;
use crate::radio::RadioConfig;
use crate::test_model::{initial_states, integrate};

const DT: f64 = 0.1;

/// A sphere obstacle and the agents' proximity sensor.
#[derive(Clone, Copy)]
struct Sphere {
    centre: Vec3,
    radius: f64,
    /// Sensing range [m] of the proximity sensor (from the surface).
    range: f64,
}

impl Sphere {
    fn surface_distance(&self, q: Vec3) -> f64 {
        (q - self.centre).norm() - self.radius
    }

    /// Fills `proximity_point` with the closest point of the sphere `q*` when within
    /// range.
    fn sense(&self, s: &mut AgentState) {
        let q = s.position();
        let d = self.surface_distance(q);
        if d <= self.range {
            let q_star = self.centre + (q - self.centre).normalize() * self.radius;
            s.proximity_point = q_star.into();
            s.proximity_distance = d;
        } else {
            s.proximity_point = [0.0; 3];
            s.proximity_distance = NO_PROXIMITY;
        }
        s.clearance = d;
    }
}

struct Run {
    /// `V` at every step.
    v: Vec<f64>,
    /// Whether some agent's `Θ̇_f` or `Θ̈_f` was at its clamp at that step.
    clamped: Vec<bool>,
    /// Smallest pairwise distance over the run.
    min_pair: f64,
    /// Smallest distance to the obstacle surface over the run.
    min_obstacle: f64,
    final_states: Vec<AgentState>,
    final_records: Vec<FlockingState>,
}

fn in_goal(params: &FlockingParams, s: &AgentState) -> bool {
    (s.position() - Vec3::from(params.goal_center)).norm() <= params.goal_radius
}

fn run(params: FlockingParams, seed: u64, steps: u64, obstacle: Option<Sphere>) -> Run {
    let n = 4;
    let radio = RadioConfig {
        range: 1000.0,
        ..RadioConfig::default()
    };
    let mut host = AgentHost::new(0, n, n, params, radio).expect("host");
    let mut states = initial_states(n as usize, seed, [0.0; 3], [20.0; 3], 3.0);
    let mut out = Run {
        v: Vec::new(),
        clamped: Vec::new(),
        min_pair: f64::INFINITY,
        min_obstacle: f64::INFINITY,
        final_states: Vec::new(),
        final_records: Vec::new(),
    };
    for k in 0..steps {
        if let Some(o) = obstacle {
            for s in &mut states {
                o.sense(s);
                out.min_obstacle = out.min_obstacle.min(o.surface_distance(s.position()));
            }
        }
        for a in 0..states.len() {
            for b in 0..a {
                let d = (states[a].position() - states[b].position()).norm();
                out.min_pair = out.min_pair.min(d);
            }
        }
        let beacons = host.beacons(&states).expect("beacons");
        let (commands, records) = host.step(k, &states, &beacons, DT).expect("step");
        out.v
            .push(lyapunov(&params, &states, &records).expect("V").total());
        out.clamped.push(records.iter().any(|r| {
            (0..2).any(|c| {
                r.theta_f_rate[c].abs() >= params.theta_f_rate_max
                    || r.theta_f_accel[c].abs() >= params.theta_f_accel_max
            })
        }));
        out.final_records = records;
        for (s, c) in states.iter_mut().zip(&commands) {
            integrate(s, c, DT, params.dims());
        }
    }
    out.final_states = states;
    out
}

/// Whether a step's `V` increase is explained by the law's documented approximations of
/// `Θ̇_f`, `Θ̈_f`: the zero placeholders of the first steps, or a clamp active at that
/// step or the one before (the command of step k − 1 and the record of step k enter
/// `V_k − V_{k−1}`).
fn approximated(r: &Run, k: usize) -> bool {
    k <= 2 || r.clamped[k] || r.clamped[k - 1]
}

/// n = 4, no obstacles, every agent in range (`r_c` = 1000 m), the thesis's n = 4 gains
/// (the defaults), three random starts in `[0, 20]³`, 800 s.
///
/// The Lyapunov function of eq. `equ:ch8:lyap` is non-increasing at every step where the
/// law uses true finite differences of `Θ_f` (tolerance 1e-9: rounding). At the few
/// steps where it cannot — the first two, whose `Θ̇_f`/`Θ̈_f` are zero placeholders,
/// and steps where `Θ_f` turns faster than `theta_f_rate_max` (or its rate changes
/// faster than `theta_f_accel_max`), so the clamped feed-forward lags the true
/// derivative and the orientation terms of `V` grow — `V` may rise, by at most 1 % of
/// `V(0)` in total. `V` falls below 0.1 % of `V(0)`, every agent ends in the goal region,
/// and no two agents ever come closer than `d_s`.
#[test]
fn flock_reaches_the_goal_with_a_non_increasing_lyapunov_function() {
    let params = FlockingParams::default();
    for seed in 0..3 {
        let r = run(params, seed, 8000, None);
        let v0 = r.v[0];
        let mut approximated_rise = 0.0;
        for k in 1..r.v.len() {
            let rise = r.v[k] - r.v[k - 1];
            if approximated(&r, k) {
                approximated_rise += rise.max(0.0);
            } else {
                assert!(rise <= 1e-9 * v0, "seed {seed} step {k}: V rose by {rise}");
            }
        }
        assert!(
            approximated_rise <= 0.01 * v0,
            "seed {seed}: {approximated_rise} of {v0}"
        );
        let v_end = r.v[r.v.len() - 1];
        assert!(v_end <= 1e-3 * v0, "seed {seed}: V {v0} → {v_end}");
        assert!(
            r.final_states.iter().all(|s| in_goal(&params, s)),
            "seed {seed}"
        );
        assert!(r.min_pair >= params.d_s, "seed {seed}: {}", r.min_pair);
        // At rest at the end (v → 0, Theorem thm:ch8:main_result (ii)).
        assert!(r.final_states.iter().all(|s| s.speed.abs() < 0.05));
        assert!(r.final_records.iter().all(|f| f.neighbours == 3));
    }
}

/// n = 4 with a sphere (radius 5 m) on the straight way from the start box to the goal;
/// each agent senses the sphere's closest point `q*` within 10 m of its surface. No
/// agent comes within `d_s` of the surface, every agent enters the critical region
/// (`C` = 5.5 m: the avoidance was exercised), no two agents come closer than `d_s`,
/// and all reach the goal.
#[test]
fn obstacle_on_the_way_is_avoided_with_the_safety_margin() {
    let params = FlockingParams::default();
    let start_centre = Vec3::new(10.0, 10.0, 10.0);
    let goal = Vec3::from(params.goal_center);
    let sphere = Sphere {
        centre: start_centre + (goal - start_centre) * 0.4,
        radius: 5.0,
        range: 10.0,
    };
    for seed in 0..3 {
        let r = run(params, seed, 8000, Some(sphere));
        assert!(
            r.min_obstacle > params.d_s,
            "seed {seed}: {}",
            r.min_obstacle
        );
        assert!(
            r.min_obstacle < params.c,
            "seed {seed}: never in the critical region"
        );
        assert!(r.min_pair >= params.d_s, "seed {seed}: {}", r.min_pair);
        assert!(
            r.final_states.iter().all(|s| in_goal(&params, s)),
            "seed {seed}"
        );
    }
}

/// Why the law damps its null-space projectors (`nsb_damping`, [`crate::null_space`]
/// deviation 2): with the exact projectors (`λ = 0`) the field jumps with the direction
/// of a vanishing formation force, `V` rises by a large fraction of `V(0)` and after the
/// same 800 s that bring the damped flock to rest in the goal, the flock has not arrived.
#[test]
fn exact_projectors_stall_the_flock() {
    let exact = FlockingParams {
        nsb_damping: 0.0,
        ..FlockingParams::default()
    };
    let r = run(exact, 0, 8000, None);
    let rises: f64 = r.v.windows(2).map(|w| (w[1] - w[0]).max(0.0)).sum();
    assert!(rises > 0.1 * r.v[0], "{rises} of {}", r.v[0]);
    assert!(!r.final_states.iter().all(|s| in_goal(&exact, s)));
}

/// The planar variant (`dims = 2`): the same flock in the plane reaches the goal disc
/// with `α_θ ≡ 0`, keeping `d_s`, with `V` non-increasing as in the 3D test. Four agents
/// cannot all be `d_ij` apart in the plane: they settle in a square (a quasi α-lattice,
/// remark `rem:ch8:local_min`) whose pair potential is what remains of `V`.
#[test]
fn planar_flock_reaches_the_goal() {
    let params = FlockingParams {
        dims: 2,
        goal_center: [50.0, 50.0, 10.0],
        ..FlockingParams::default()
    };
    let r = run(params, 5, 6000, None);
    let goal = Vec3::from(params.goal_center);
    assert!(r.final_states.iter().all(|s| {
        let d = s.position() - goal;
        d.x.hypot(d.y) <= params.goal_radius && s.angles[0] == 0.0
    }));
    assert!(r.min_pair >= params.d_s);
    for k in 1..r.v.len() {
        assert!(
            approximated(&r, k) || r.v[k] <= r.v[k - 1] * (1.0 + 1e-9),
            "step {k}"
        );
    }
    let v_end = r.v[r.v.len() - 1];
    assert!(v_end <= 0.02 * r.v[0], "{v_end}");
    // The remainder is the square's pair potential, not motion or goal distance.
    let pair: f64 = r.final_records.iter().map(|f| f.potential).sum();
    assert!(pair > 0.5 * v_end && r.final_states.iter().all(|s| s.speed.abs() < 0.05));
}
