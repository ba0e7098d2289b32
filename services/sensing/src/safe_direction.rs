//! Safe direction `i_T` (thesis ch. 5 §"Obstacle Avoidance Law"; ch. 4 remark `rem:Ti`)
//! from the geometry of the seen obstacle.
//!
//! The thesis leaves the choice of `i_T` open (ch. 4 suggests the obstacle edge closest to
//! the heading); its ch. 5 experiments fixed it per run. Here:
//!
//! 1. the *obstacle* is the set of points (current cloud + memory) within
//!    `cluster_radius` of the nearest point;
//! 2. with `g` the unit direction from the vehicle to the goal, every point `q` is
//!    projected onto the plane ⟂ `g` through the vehicle: `q⊥ = (q − p) − ((q − p)·g) g`
//!    — the obstacle's silhouette seen along the way to the goal;
//! 3. for `candidates` unit directions `u` evenly spaced in that plane, the clearance
//!    `e(u) = max_q q⊥·u` [m] is how far the vehicle must move along `u` to pass the
//!    obstacle's edge on that side;
//! 4. `i_T` is the `u` of smallest clearance — the direction of the nearer free edge. It
//!    is unit and ⟂ `g` (so `P_av` contains the goal direction, ch. 4 Assumption 1).
//!    Clearances within `tie_tolerance` of the smallest count as equal (pixel sampling
//!    noise). Candidates are ordered from the horizontal left of `g`, counter-clockwise
//!    as seen from behind (left, up, right, down); the answer is the middle of the arc
//!    of tied candidates that contains the first tied one, or horizontal-left when all
//!    tie. A clearly offset obstacle has one tied arc centred on its free side; a
//!    symmetric one (a sphere dead ahead) is passed on the left, where the camera's field
//!    of view is wider.
//!
//! An override (the thesis experiments' fixed `i_T`) replaces the computation.

use aviary_interfaces::math::Vec3;

/// Safe-direction parameters. `Copy`; checked by `SensingParams::validate`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafeDirectionParams {
    /// Points within this distance [m] of the nearest point belong to the obstacle.
    /// Default 1.5 m.
    pub cluster_radius: f64,
    /// Number of candidate directions around `g` (≥ 4). Default 36 (10° steps).
    pub candidates: usize,
    /// Clearances within this of the smallest are ties [m]. Default 0.03 m (the
    /// silhouette of a sphere sampled by an 87°/160 px camera varies by ≈ 3 cm with the
    /// direction at 3 m range, by ≈ 1.5 cm at the R1 distance).
    pub tie_tolerance: f64,
    /// Fixed `i_T` [-], world ENU, any non-zero length (returned normalised); `None`
    /// computes it. Thesis ch. 5 cases: [0,2,−1], [0,0,−1], [−1,0,0], [0,3,1].
    pub override_direction: Option<Vec3>,
}

impl Default for SafeDirectionParams {
    fn default() -> Self {
        Self {
            cluster_radius: 1.5,
            candidates: 36,
            tie_tolerance: 0.03,
            override_direction: None,
        }
    }
}

/// Unit direction to the goal, falling back to `fallback` (e.g. the velocity, then the
/// sensor axis) when the goal is not finite or coincides with the vehicle.
pub fn goal_direction(position: &Vec3, goal: &Vec3, fallbacks: &[Vec3]) -> Vec3 {
    std::iter::once(goal - position)
        .chain(fallbacks.iter().copied())
        .find_map(|v| {
            v.try_normalize(1e-9)
                .filter(|u| u.iter().all(|x| x.is_finite()))
        })
        .unwrap_or_else(Vec3::x)
}

/// Horizontal "left" of the unit `g` (`e₃ × g`), or `+y` projected ⟂ `g` when `g` is
/// vertical: the first candidate.
fn left_of(g: &Vec3) -> Vec3 {
    let left = Vec3::z().cross(g);
    if left.norm() > 1e-6 {
        left.normalize()
    } else {
        (Vec3::y() - g * g.y).normalize()
    }
}

/// `i_T` (unit, ⟂ `g`) for the obstacle points `points` [m] (world) seen from `position`
/// [m], with `g` the unit goal direction. `points` must be non-empty for a meaningful
/// answer; an empty set returns the first candidate.
pub fn safe_direction<'a>(
    points: impl IntoIterator<Item = &'a Vec3> + Clone,
    position: &Vec3,
    g: &Vec3,
    params: &SafeDirectionParams,
) -> Vec3 {
    let e1 = left_of(g);
    let e2 = g.cross(&e1);
    let n = params.candidates.max(4);
    let candidates: Vec<(f64, Vec3)> = (0..n)
        .map(|j| {
            let theta = std::f64::consts::TAU * j as f64 / n as f64;
            let u = e1 * theta.cos() + e2 * theta.sin();
            // q⊥·u = (q − p)·u since u ⟂ g.
            let clearance = points
                .clone()
                .into_iter()
                .map(|q| (q - position).dot(&u))
                .fold(f64::NEG_INFINITY, f64::max);
            (clearance, u)
        })
        .collect();
    let least = candidates.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
    let tied = |j: usize| candidates[j % n].0 <= least + params.tie_tolerance;
    let Some(first) = (0..n).find(|&j| tied(j)) else {
        return e1; // no finite clearance (no points)
    };
    // The arc of tied candidates through `first`: `before` steps back, `after` forward.
    let before = (1..n).take_while(|k| tied(first + n - k)).count();
    if before == n - 1 {
        return e1; // every direction ties
    }
    let after = (1..n).take_while(|k| tied(first + k)).count();
    let len = before + after + 1;
    let at = |k: usize| candidates[(first + n - before + k) % n].1;
    if len % 2 == 1 {
        at(len / 2)
    } else {
        (at(len / 2 - 1) + at(len / 2)).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_ring_ties_to_the_left() {
        let pts: Vec<Vec3> = (0..72)
            .map(|k| {
                let a = std::f64::consts::TAU * f64::from(k) / 72.0;
                Vec3::new(2.0, 0.5 * a.cos(), 0.5 * a.sin())
            })
            .collect();
        let i_t = safe_direction(
            &pts,
            &Vec3::zeros(),
            &Vec3::x(),
            &SafeDirectionParams::default(),
        );
        assert!((i_t - Vec3::y()).norm() < 1e-12, "{i_t:?}");
    }

    #[test]
    fn offset_obstacle_gives_the_nearer_free_side() {
        // A vertical bar 3 m ahead, from y = −1 to y = +0.3 and z = −1 to +1: its free
        // edge is nearest to the left (+y).
        let mut pts = Vec::new();
        for i in 0..=26 {
            for k in 0..=20 {
                pts.push(Vec3::new(
                    3.0,
                    -1.0 + 0.05 * f64::from(i),
                    -1.0 + 0.1 * f64::from(k),
                ));
            }
        }
        let i_t = safe_direction(
            &pts,
            &Vec3::zeros(),
            &Vec3::x(),
            &SafeDirectionParams::default(),
        );
        assert!((i_t - Vec3::y()).norm() < 1e-9, "{i_t:?}");
    }
}
