//! Closed loop of the chapter-4 strategy: obstacles (analytic spheres, ellipsoids of
//! `aviary_interfaces::geometry`), an ideal sensor (nearest obstacle, exact `d`, `ḋ`,
//! `T_i` from sensing's tangent solver or analytic for a sphere, the heading test) and
//! the vehicle of eq. `equ:ch4:model3D` (`aviary_sim::dynamics::nonholonomic3d`, exact
//! step, whose input check proves `a·u = 0` and `‖u‖ ≤ ū` at every step).

use std::f64::consts::TAU;

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;
use aviary_planning::reactive_ch4::step;
use aviary_planning::{Ch4Input, Ch4Observation, Ch4Output, Ch4Params, Ch4State, Mode};
use aviary_sensing::{heading_intersects, tangent_direction, ContactCircle};
use aviary_sim::dynamics::nonholonomic3d::{
    self, Nonholonomic3dInput, Nonholonomic3dLimits, Nonholonomic3dState,
};

use super::rng::Rng;

/// Planner and vehicle step [s] (100 Hz).
pub const DT: f64 = 0.01;
/// Range of the ideal sensor [m]: the nearest obstacle within it is observed.
pub const RANGE: f64 = 10.0;
/// `d_safe` [m] of the thesis (`d₀ > d_safe > 0`): half of `d₀` = 1 m, which is also
/// `d₀ − ε`, the bottom of the band the strategy works in (the guard's threshold).
pub const D_SAFE: f64 = 0.5;

/// An obstacle.
#[derive(Debug, Clone, Copy)]
pub enum Shape {
    Sphere { centre: Vec3, radius: f64 },
    Ellipsoid(Ellipsoid),
}

impl Shape {
    /// Signed distance [m] and nearest surface point of `p`.
    pub fn project(&self, p: &Vec3) -> (f64, Vec3) {
        match self {
            Shape::Sphere { centre, radius } => {
                let rel = p - centre;
                let n = rel.norm();
                let dir = if n > 0.0 { rel / n } else { Vec3::x() };
                (n - radius, centre + dir * *radius)
            }
            Shape::Ellipsoid(e) => e.project(p),
        }
    }

    /// Does the ray `p + t a`, `t > 0`, hit it?
    pub fn intersects(&self, p: &Vec3, a: &Vec3) -> bool {
        match self {
            Shape::Sphere { centre, radius } => sphere_hit(centre, *radius, p, a),
            Shape::Ellipsoid(e) => heading_intersects(e, p, a),
        }
    }

    /// A tangent from `p` to the surface, unit.
    pub fn tangent(&self, p: &Vec3, a: &Vec3, choice: &mut TangentChoice) -> Option<Vec3> {
        match (self, choice) {
            (Shape::Sphere { centre, radius }, TangentChoice::Optimal) => {
                Some(sphere_tangent_towards(centre, *radius, p, a))
            }
            (Shape::Sphere { centre, radius }, TangentChoice::Random(rng)) => {
                Some(sphere_tangent_towards(centre, *radius, p, &rng.unit()))
            }
            (Shape::Ellipsoid(e), TangentChoice::Optimal) => {
                tangent_direction(e, p, a).ok().map(|t| t.direction)
            }
            (Shape::Ellipsoid(e), TangentChoice::Random(rng)) => {
                let theta = rng.uniform(0.0, TAU);
                ContactCircle::new(e, p, &Vec3::z())
                    .ok()
                    .map(|c| c.tangent(theta, a).direction)
            }
        }
    }
}

/// Ray–sphere test, `t > 0`.
pub fn sphere_hit(centre: &Vec3, radius: f64, p: &Vec3, a: &Vec3) -> bool {
    let a = a.normalize();
    let rel = centre - p;
    let along = rel.dot(&a);
    let miss2 = rel.norm_squared() - along * along;
    if rel.norm() <= radius {
        return true;
    }
    along > 0.0 && miss2 < radius * radius
}

/// The generator of the tangent cone from `p` to the sphere closest to the direction
/// `w`: `cos β ĉ + sin β ŵ⊥`, `β = asin(r/‖c − p‖)`.
pub fn sphere_tangent_towards(centre: &Vec3, radius: f64, p: &Vec3, w: &Vec3) -> Vec3 {
    let axis = (centre - p).normalize();
    let beta = (radius / (centre - p).norm()).asin();
    let w_perp = w - axis * axis.dot(w);
    let side = w_perp.try_normalize(1e-9).unwrap_or_else(|| {
        let any = if axis.z.abs() < 0.9 {
            Vec3::z()
        } else {
            Vec3::x()
        };
        (any - axis * axis.dot(&any)).normalize()
    });
    axis * beta.cos() + side * beta.sin()
}

/// How the sensor picks `T_i`.
pub enum TangentChoice {
    /// The tangent of minimal angle with the heading (eq. `equ:ch4:optProblem`).
    Optimal,
    /// A random tangent, drawn afresh at every step (the one at `τ` is kept).
    Random(Rng),
}

/// The ideal sensor: the nearest obstacle within `RANGE`, exact `d`, `ḋ = V a·∇d`.
pub fn sense(
    world: &[Shape],
    s: &Vec3,
    a: &Vec3,
    speed: f64,
    choice: &mut TangentChoice,
) -> Option<Ch4Observation> {
    let (id, (d, nearest)) = world
        .iter()
        .enumerate()
        .map(|(i, o)| (i, o.project(s)))
        .min_by(|x, y| x.1 .0.total_cmp(&y.1 .0))?;
    if d > RANGE {
        return None;
    }
    let grad = (s - nearest) / d;
    let tangent = world[id].tangent(s, a, choice)?;
    Some(Ch4Observation {
        distance: d,
        distance_rate: speed * a.dot(&grad),
        nearest_point: nearest,
        tangent,
        obstacle_id: id as u32,
        heading_intersects: world[id].intersects(s, a),
    })
}

/// One recorded step.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub position: Vec3,
    pub heading: Vec3,
    pub out: Ch4Output,
    /// Smallest signed distance to any obstacle [m] (ground truth).
    pub clearance: f64,
}

pub struct Run {
    pub samples: Vec<Sample>,
    pub vehicle: Nonholonomic3dState,
}

impl Run {
    pub fn last(&self) -> &Sample {
        self.samples.last().expect("ran")
    }

    pub fn min_clearance(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.clearance)
            .fold(f64::INFINITY, f64::min)
    }

    /// Indices of the steps at which R1 (or the guard) started an avoidance manoeuvre,
    /// with the obstacle id.
    pub fn maneuvers(&self) -> Vec<(usize, u32)> {
        self.samples
            .iter()
            .enumerate()
            .filter(|(_, s)| {
                s.out
                    .switch
                    .is_some_and(|w| w.to == Mode::ObstacleAvoidance)
            })
            .filter_map(|(k, s)| s.out.obstacle_id.map(|id| (k, id)))
            .collect()
    }

    /// Smallest observed `d` [m] over the steps in M1.
    pub fn min_distance_avoiding(&self) -> f64 {
        self.samples
            .iter()
            .filter(|s| s.out.mode == Mode::ObstacleAvoidance)
            .map(|s| s.out.distance)
            .fold(f64::INFINITY, f64::min)
    }

    /// Largest `|a·u|` [1/s] over the run.
    pub fn max_heading_component(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.heading.dot(&s.out.turn_rate).abs())
            .fold(0.0, f64::max)
    }
}

/// Flies the strategy from `start` (heading `heading`) towards `goal` for at most
/// `duration` [s], stopping once the goal is reached. `flip_law` negates `u` in M1: the
/// printed sign of eq. `equ:ch4:navigationLaw3D` (for the test that shows it repels).
#[allow(clippy::too_many_arguments)]
pub fn fly(
    params: &Ch4Params,
    world: &[Shape],
    start: Vec3,
    heading: Vec3,
    goal: Vec3,
    mut choice: TangentChoice,
    duration: f64,
    flip_law: bool,
) -> Run {
    let limits = Nonholonomic3dLimits {
        v_max: params.v_bar,
        u_bar: params.u_bar,
    };
    let mut vehicle = Nonholonomic3dState {
        position: start,
        heading: heading.normalize(),
    };
    let mut state = Ch4State::new();
    let mut speed = params.v_bar;
    let mut samples = Vec::new();
    let steps = (duration / DT).round() as usize;
    for _ in 0..steps {
        let (s, a) = (vehicle.position, vehicle.heading);
        let obstacle = sense(world, &s, &a, speed, &mut choice);
        let out = step(
            &mut state,
            params,
            &Ch4Input {
                position: s,
                heading: a,
                goal,
                dt: DT,
                obstacle,
            },
        );
        let clearance = world
            .iter()
            .map(|o| o.project(&s).0)
            .fold(f64::INFINITY, f64::min);
        samples.push(Sample {
            position: s,
            heading: a,
            out,
            clearance,
        });
        if out.goal_reached {
            break;
        }
        let turn_rate = if flip_law && out.mode == Mode::ObstacleAvoidance {
            -out.turn_rate
        } else {
            out.turn_rate
        };
        speed = out.speed;
        let input = Nonholonomic3dInput {
            speed: out.speed,
            turn_rate,
        };
        nonholonomic3d::step(&limits, &mut vehicle, &input, DT)
            .expect("the law's input is feasible for eq. equ:ch4:model3D");
    }
    Run { samples, vehicle }
}

/// Tolerance [m] on `d ≥ d₀` during M1. The sampled sliding mode switches the heading
/// by `ū dt` every step, so `d` chatters about the surface by ~`V ū dt²` per step and
/// ends the reaching phase with a small overshoot; measured minima are within 1 mm of
/// `d₀` (`ch4_single_ellipsoid`), so 1 cm leaves a factor of ten.
pub const D0_TOLERANCE: f64 = 0.01;

/// The thesis's "target reaching with obstacle avoidance" for one run: `G` reached
/// (within the goal tolerance), `d ≥ d₀ − D0_TOLERANCE` in M1, the true clearance never
/// below `D_SAFE`, `a·u = 0` to rounding (the sim's input check has passed every step).
/// Returns `(min d in M1, min clearance)` [m].
pub fn assert_target_reaching(
    run: &Run,
    params: &Ch4Params,
    goal: Vec3,
    label: &str,
) -> (f64, f64) {
    let last = run.last();
    assert!(
        last.out.goal_reached,
        "{label}: goal not reached, at {:?}",
        last.position
    );
    assert!(
        (run.vehicle.position - goal).norm() <= params.goal_tolerance,
        "{label}: stopped {} m from G",
        (run.vehicle.position - goal).norm()
    );
    let d_m1 = run.min_distance_avoiding();
    assert!(
        d_m1 >= params.d0 - D0_TOLERANCE,
        "{label}: d = {d_m1} in M1"
    );
    let clearance = run.min_clearance();
    assert!(
        clearance > D_SAFE,
        "{label}: clearance {clearance} ≤ d_safe"
    );
    assert!(
        run.max_heading_component() < 1e-12,
        "{label}: |a·u| = {}",
        run.max_heading_component()
    );
    (d_m1, clearance)
}
