//! What a swarm's success criteria measure at one frame, from the agents' states
//! alone (no law internals): the minimum inter-agent distance (objective G3), the
//! formation error between neighbours (G2), the velocity spread (the velocity
//! consensus of Theorem (ii)) and the connectivity of the communication graph with
//! its algebraic connectivity λ2 (the second-smallest eigenvalue of the graph
//! Laplacian; > 0 iff the graph is connected). Neighbour queries use one KD-tree per
//! frame (kiddo), so a frame of n agents costs O(n log n) (λ2 aside, see
//! [`algebraic_connectivity`]).

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::AgentState;
use kiddo::{KdTree, SquaredEuclidean};
use nalgebra::DMatrix;

use crate::flocking_params::Neighbours;

/// The metrics of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMetrics {
    /// Smallest distance between two agents [m] (+inf for one agent).
    pub min_distance: f64,
    /// Largest `|‖q_i − q_j‖ − d_ij|` over every agent `i` and its neighbours `j` (the
    /// law's neighbour rule within `r_c`) [m]; 0 when no agent has a neighbour.
    pub formation_error: f64,
    /// Largest `‖v_i − v̄‖` [m/s], `v̄` the mean velocity.
    pub velocity_spread: f64,
    /// The `r_c` disk graph is connected.
    pub connected: bool,
}

/// The positions of `states`, and a KD-tree over the finite ones.
fn tree_of(states: &[AgentState]) -> (Vec<Vec3>, KdTree<f64, 3>) {
    let q: Vec<Vec3> = states.iter().map(AgentState::position).collect();
    let mut tree: KdTree<f64, 3> = KdTree::with_capacity(q.len().max(1));
    let mut seen = std::collections::HashSet::new();
    for (i, p) in q.iter().enumerate() {
        // kiddo's mutable tree refuses > 32 identical points: keep one per position
        // (coincident agents are at distance 0 whatever the tree says).
        let key = (p.x.to_bits(), p.y.to_bits(), p.z.to_bits());
        if p.iter().all(|x| x.is_finite()) && seen.insert(key) {
            tree.add(&[p.x, p.y, p.z], i as u64);
        }
    }
    (q, tree)
}

/// The metrics of one frame of `states` (vehicle order), for the communication range
/// `r_c`, the desired distance `d_ij` and the law's neighbour rule.
pub fn frame_metrics(
    states: &[AgentState],
    r_c: f64,
    d_ij: f64,
    neighbours: Neighbours,
) -> FrameMetrics {
    let n = states.len();
    let (q, tree) = tree_of(states);
    let mut min_distance = f64::INFINITY;
    let mut formation_error: f64 = 0.0;
    // Coincident positions (dropped from the tree) are distance 0.
    let mut positions = std::collections::HashSet::new();
    for p in &q {
        if !positions.insert((p.x.to_bits(), p.y.to_bits(), p.z.to_bits())) {
            min_distance = 0.0;
        }
    }
    for (i, p) in q.iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            continue;
        }
        let at = [p.x, p.y, p.z];
        if n > 1 {
            for nb in tree.nearest_n::<SquaredEuclidean>(&at, 2) {
                if nb.item as usize != i {
                    min_distance = min_distance.min(nb.distance.sqrt());
                }
            }
        }
        let mut within: Vec<(f64, usize)> = tree
            .within_unsorted::<SquaredEuclidean>(&at, r_c * r_c)
            .into_iter()
            .filter(|nb| nb.item as usize != i)
            .map(|nb| (nb.distance.sqrt(), nb.item as usize))
            .collect();
        within.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let k = match neighbours {
            Neighbours::All => within.len(),
            Neighbours::Nearest(k) => (k as usize).min(within.len()),
        };
        for (d, _) in &within[..k] {
            formation_error = formation_error.max((d - d_ij).abs());
        }
    }
    let mean = states.iter().fold(Vec3::zeros(), |a, s| a + s.velocity()) / n.max(1) as f64;
    let velocity_spread = states
        .iter()
        .map(|s| (s.velocity() - mean).norm())
        .fold(0.0, f64::max);
    FrameMetrics {
        min_distance,
        formation_error,
        velocity_spread,
        connected: connected(&q, &tree, r_c),
    }
}

/// Whether the `r_c` disk graph over `q` is connected (breadth-first search over
/// the KD-tree's range queries).
fn connected(q: &[Vec3], tree: &KdTree<f64, 3>, r_c: f64) -> bool {
    let n = q.len();
    if n <= 1 {
        return true;
    }
    if q.iter().any(|p| !p.iter().all(|x| x.is_finite())) {
        return false;
    }
    // Agents at one position share one tree entry: group them.
    let key = |p: &Vec3| (p.x.to_bits(), p.y.to_bits(), p.z.to_bits());
    let mut same: std::collections::HashMap<(u64, u64, u64), Vec<usize>> =
        std::collections::HashMap::new();
    for (j, p) in q.iter().enumerate() {
        same.entry(key(p)).or_default().push(j);
    }
    let mut seen = vec![false; n];
    let mut stack = vec![0usize];
    seen[0] = true;
    let mut reached = 1;
    while let Some(i) = stack.pop() {
        let p = q[i];
        for nb in tree.within_unsorted::<SquaredEuclidean>(&[p.x, p.y, p.z], r_c * r_c) {
            let entry = q[nb.item as usize];
            for &j in same.get(&key(&entry)).map_or(&[][..], Vec::as_slice) {
                if !seen[j] {
                    seen[j] = true;
                    reached += 1;
                    stack.push(j);
                }
            }
        }
        if reached == n {
            return true;
        }
    }
    reached == n
}

/// λ2 of the Laplacian `L = D − A` of the `r_c` disk graph (`a_ij = 1` within
/// `r_c`): dense symmetric eigen-decomposition (nalgebra), O(n³) — callers sample
/// frames for large swarms.
pub fn algebraic_connectivity(states: &[AgentState], r_c: f64) -> f64 {
    let n = states.len();
    if n < 2 {
        return 0.0;
    }
    let q: Vec<Vec3> = states.iter().map(AgentState::position).collect();
    let mut l = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in (i + 1)..n {
            if (q[i] - q[j]).norm() <= r_c {
                l[(i, j)] = -1.0;
                l[(j, i)] = -1.0;
                l[(i, i)] += 1.0;
                l[(j, j)] += 1.0;
            }
        }
    }
    if l.iter().any(|x| !x.is_finite()) {
        return 0.0;
    }
    let mut ev: Vec<f64> = l.symmetric_eigen().eigenvalues.iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    ev[1].max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(ps: &[[f64; 3]]) -> Vec<AgentState> {
        ps.iter()
            .enumerate()
            .map(|(i, p)| AgentState {
                vehicle: i as u32,
                position: *p,
                ..Default::default()
            })
            .collect()
    }

    #[test]
    fn a_line_of_agents() {
        // 0 — 5 — 10 — 16: min distance 5, errors vs d_ij = 5 are 0, 0, 1.
        let s = at(&[
            [0.0; 3],
            [5.0, 0.0, 0.0],
            [10.0, 0.0, 0.0],
            [16.0, 0.0, 0.0],
        ]);
        let m = frame_metrics(&s, 6.5, 5.0, Neighbours::All);
        assert_eq!(m.min_distance, 5.0);
        assert!((m.formation_error - 1.0).abs() < 1e-12);
        assert!(m.connected);
        assert_eq!(m.velocity_spread, 0.0);
        // A range of 5.5 cuts the last link.
        assert!(!frame_metrics(&s, 5.5, 5.0, Neighbours::All).connected);
        // The path graph P4 has λ2 = 2 − 2 cos(π/4).
        let l2 = algebraic_connectivity(&s, 6.5);
        assert!((l2 - (2.0 - 2.0 * (std::f64::consts::PI / 4.0).cos())).abs() < 1e-9);
        assert_eq!(algebraic_connectivity(&s, 5.5), 0.0);
    }

    #[test]
    fn nearest_neighbours_bound_the_formation_error() {
        // Agent 0's nearest is 1 (at 5), its second nearest 2 (at 7): with the two
        // nearest rule the error is 2, with one nearest 0 (for agent 0; agent 2's
        // nearest is 1 at 2 m: error 3).
        let s = at(&[[0.0; 3], [5.0, 0.0, 0.0], [7.0, 0.0, 0.0]]);
        let m1 = frame_metrics(&s, 20.0, 5.0, Neighbours::Nearest(1));
        assert!((m1.formation_error - 3.0).abs() < 1e-12);
        assert_eq!(m1.min_distance, 2.0);
    }

    #[test]
    fn many_coincident_agents_do_not_break_the_tree() {
        let s = at(&vec![[1.0, 2.0, 3.0]; 100]);
        let m = frame_metrics(&s, 1.0, 5.0, Neighbours::All);
        assert_eq!(m.min_distance, 0.0);
        assert!(m.connected);
    }

    #[test]
    fn velocity_spread_is_the_largest_deviation_from_the_mean() {
        let mut s = at(&[[0.0; 3], [10.0, 0.0, 0.0]]);
        s[0].velocity = [1.0, 0.0, 0.0];
        s[1].velocity = [-1.0, 0.0, 0.0];
        assert_eq!(
            frame_metrics(&s, 20.0, 5.0, Neighbours::All).velocity_spread,
            1.0
        );
    }
}
