//! Analytic sphere obstacle and the closed-loop kinematic simulation of the planner.

use aviary_interfaces::math::Vec3;
use aviary_planning::{
    step, Ch5Params, Ch5State, ModeSwitch, ObstacleObservation, PlannerInput, PlannerOutput,
};

pub struct Sphere {
    pub centre: Vec3,
    pub radius: f64,
}

impl Sphere {
    /// Signed distance of `p` to the surface [m].
    pub fn surface_distance(&self, p: &Vec3) -> f64 {
        (p - self.centre).norm() - self.radius
    }

    /// What an ideal sensor at `p` moving with `v` reports.
    pub fn observe(&self, p: &Vec3, v: &Vec3, safe_direction: Vec3) -> ObstacleObservation {
        let rel = p - self.centre;
        let n = rel.norm();
        let dir = if n > 0.0 { rel / n } else { -Vec3::x() };
        ObstacleObservation {
            distance: n - self.radius,
            distance_rate: v.dot(&dir),
            nearest_point: self.centre + dir * self.radius,
            safe_direction,
            heading_intersects: self.heading_intersects(p, v),
        }
    }

    /// Whether the ray from `p` along `v` meets the sphere (false for `v = 0`).
    pub fn heading_intersects(&self, p: &Vec3, v: &Vec3) -> bool {
        let Some(h) = v.try_normalize(0.0) else {
            return false;
        };
        let rel = self.centre - p;
        let t = rel.dot(&h);
        t > 0.0 && rel.norm_squared() - t * t <= self.radius * self.radius
    }
}

pub const START: Vec3 = Vec3::new(0.0, 0.0, 1.0);
pub const GOAL: Vec3 = Vec3::new(6.0, 0.0, 1.0);
pub const DT: f64 = 0.01;
/// Sensor range of the simulated observation [m].
pub const RANGE: f64 = 3.0;

pub fn thesis_sphere() -> Sphere {
    Sphere {
        centre: Vec3::new(3.0, 0.0, 1.0),
        radius: 0.5,
    }
}

pub struct Run {
    pub outputs: Vec<PlannerOutput>,
    pub switches: Vec<(usize, ModeSwitch)>,
    pub min_surface_distance: f64,
    pub state: Ch5State,
}

/// Runs the planner alone (the vehicle is the reference) from hover at START towards
/// GOAL for `duration` [s]; the obstacle is observed every `observe_every` steps.
pub fn simulate(
    params: &Ch5Params,
    sphere: &Sphere,
    safe_direction: Vec3,
    observe_every: usize,
    dt: f64,
    duration: f64,
) -> Run {
    let mut state = Ch5State::new(START, Vec3::zeros(), GOAL, params).expect("valid init");
    let mut observation = None;
    let mut outputs = Vec::new();
    let mut switches = Vec::new();
    let mut min_surface_distance = f64::INFINITY;
    let steps = (duration / dt).round() as usize;
    for k in 0..steps {
        let p = state.reference.position;
        min_surface_distance = min_surface_distance.min(sphere.surface_distance(&p));
        if k % observe_every == 0 {
            let o = sphere.observe(&p, &state.reference.velocity(), safe_direction);
            observation = (o.distance < RANGE).then_some(o);
        }
        let out = step(
            &mut state,
            params,
            &PlannerInput {
                goal: GOAL,
                dt,
                obstacle: observation,
            },
        );
        if let Some(s) = out.switch {
            switches.push((k, s));
        }
        outputs.push(out);
    }
    Run {
        outputs,
        switches,
        min_surface_distance,
        state,
    }
}
