//! What a swarm's success criteria measure at one frame, from the agents' states
//! alone (no law internals): the minimum inter-agent distance (objective G3), the
//! formation error between neighbours (G2), the velocity spread (the velocity
//! consensus of Theorem (ii)) and the connectivity of the communication graph with
//! its algebraic connectivity λ2 (the second-smallest eigenvalue of the graph
//! Laplacian; > 0 iff the graph is connected). Neighbour queries use one KD-tree per
//! frame (kiddo) and one range query per agent, so a frame of n agents costs
//! O(n log n) (λ2 aside, see [`algebraic_connectivity`]).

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

/// The distinct finite positions of a frame in a KD-tree (kiddo's mutable tree refuses
/// more than 32 identical points), with the agents sharing each entry: agents at one
/// position are neighbours at distance 0. Shared by the metrics here and the report's
/// swarm figures, so both see the same neighbours.
pub struct PositionIndex {
    /// One entry per distinct finite position; an entry's item indexes
    /// [`PositionIndex::at`].
    pub tree: KdTree<f64, 3>,
    /// Agents at tree entry `e`: `agents[starts[e]..starts[e + 1]]`, ascending.
    starts: Vec<usize>,
    agents: Vec<u32>,
}

impl PositionIndex {
    /// The index of positions `q` (agent `i` at `q[i]`; non-finite ones left out).
    pub fn of(q: &[Vec3]) -> Self {
        let mut tree: KdTree<f64, 3> = KdTree::with_capacity(q.len().max(1));
        // +0.0 for −0.0: the tree compares with ==, so they are one point.
        let key = |p: &Vec3| [p.x, p.y, p.z].map(|x| if x == 0.0 { 0.0_f64 } else { x }.to_bits());
        let mut order: Vec<u32> = (0..q.len() as u32)
            .filter(|&i| q[i as usize].iter().all(|x| x.is_finite()))
            .collect();
        order.sort_unstable_by_key(|&i| (key(&q[i as usize]), i));
        let mut starts = Vec::new();
        let mut last = None;
        for (k, &i) in order.iter().enumerate() {
            let at = key(&q[i as usize]);
            if last != Some(at) {
                tree.add(&at.map(f64::from_bits), starts.len() as u64);
                starts.push(k);
                last = Some(at);
            }
        }
        starts.push(order.len());
        PositionIndex {
            tree,
            starts,
            agents: order,
        }
    }

    /// The agents at tree entry `e` (none for an unknown entry).
    pub fn at(&self, e: u64) -> &[u32] {
        let e = e as usize;
        match (self.starts.get(e), self.starts.get(e + 1)) {
            (Some(&a), Some(&b)) => self.agents.get(a..b).unwrap_or_default(),
            _ => &[],
        }
    }

    /// Whether two agents share a position.
    pub fn has_coincident(&self) -> bool {
        self.starts.len().saturating_sub(1) < self.agents.len()
    }
}

/// Union–find over agent indices (path halving, union by index).
struct Components(Vec<u32>);

impl Components {
    fn root(&mut self, mut i: u32) -> u32 {
        while self.0[i as usize] != i {
            let up = self.0[self.0[i as usize] as usize];
            self.0[i as usize] = up;
            i = up;
        }
        i
    }

    fn join(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.root(a), self.root(b));
        if ra != rb {
            self.0[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

/// The metrics of one frame of `states` (vehicle order), for the communication range
/// `r_c`, the desired distance `d_ij` and the law's neighbour rule.
///
/// One range query per agent serves the formation error, the connectivity (union–find
/// over the `r_c` links) and the minimum distance; only when no two agents are within
/// `r_c` does the minimum distance take a nearest-neighbour query per agent.
pub fn frame_metrics(
    states: &[AgentState],
    r_c: f64,
    d_ij: f64,
    neighbours: Neighbours,
) -> FrameMetrics {
    let n = states.len();
    let q: Vec<Vec3> = states.iter().map(AgentState::position).collect();
    let index = PositionIndex::of(&q);
    let all_finite = index.agents.len() == n;
    let mut min_distance = if index.has_coincident() {
        0.0
    } else {
        f64::INFINITY
    };
    let mut formation_error: f64 = 0.0;
    let mut components = Components((0..n as u32).collect());
    let mut within: Vec<(f64, u32)> = Vec::new();
    for (i, p) in q.iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            continue;
        }
        within.clear();
        for nb in index
            .tree
            .within_unsorted::<SquaredEuclidean>(&[p.x, p.y, p.z], r_c * r_c)
        {
            let d = nb.distance.sqrt();
            within.extend(
                index
                    .at(nb.item)
                    .iter()
                    .filter(|&&j| j as usize != i)
                    .map(|&j| (d, j)),
            );
        }
        for &(d, j) in &within {
            min_distance = min_distance.min(d);
            if (j as usize) > i {
                components.join(i as u32, j);
            }
        }
        let k = match neighbours {
            Neighbours::All => within.len(),
            Neighbours::Nearest(k) => (k as usize).min(within.len()),
        };
        if k > 0 && k < within.len() {
            within.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        for (d, _) in &within[..k] {
            formation_error = formation_error.max((d - d_ij).abs());
        }
    }
    if min_distance == f64::INFINITY && n > 1 {
        // No two agents within r_c: the nearest pair is farther, ask the tree.
        for (i, p) in q
            .iter()
            .enumerate()
            .filter(|(_, p)| p.iter().all(|x| x.is_finite()))
        {
            for nb in index
                .tree
                .nearest_n::<SquaredEuclidean>(&[p.x, p.y, p.z], 2)
            {
                if index.at(nb.item).iter().any(|&j| j as usize != i) {
                    min_distance = min_distance.min(nb.distance.sqrt());
                }
            }
        }
    }
    let mean = states.iter().fold(Vec3::zeros(), |a, s| a + s.velocity()) / n.max(1) as f64;
    let velocity_spread = states
        .iter()
        .map(|s| (s.velocity() - mean).norm())
        .fold(0.0, f64::max);
    let connected = n <= 1 || (all_finite && (0..n as u32).all(|i| components.root(i) == 0));
    FrameMetrics {
        min_distance,
        formation_error,
        velocity_spread,
        connected,
    }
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

    /// Every metric by brute force over all pairs.
    fn brute(s: &[AgentState], r_c: f64, d_ij: f64, k: Option<usize>) -> (f64, f64, bool) {
        let n = s.len();
        let d = |i: usize, j: usize| (s[i].position() - s[j].position()).norm();
        let mut min_distance = f64::INFINITY;
        let mut error: f64 = 0.0;
        for i in 0..n {
            let mut near: Vec<(f64, usize)> = (0..n)
                .filter(|&j| j != i)
                .map(|j| (d(i, j), j))
                .inspect(|&(dij, _)| min_distance = min_distance.min(dij))
                .filter(|&(dij, _)| dij <= r_c)
                .collect();
            near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let take = k.unwrap_or(near.len()).min(near.len());
            for (dij, _) in &near[..take] {
                error = error.max((dij - d_ij).abs());
            }
        }
        let mut seen = vec![false; n];
        let mut stack = vec![0];
        seen[0] = true;
        while let Some(i) = stack.pop() {
            for (j, seen_j) in seen.iter_mut().enumerate() {
                if !*seen_j && d(i, j) <= r_c {
                    *seen_j = true;
                    stack.push(j);
                }
            }
        }
        (min_distance, error, seen.iter().all(|&x| x))
    }

    #[test]
    fn one_range_query_per_agent_gives_the_brute_force_metrics() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        for case in 0..40 {
            let n = rng.random_range(2..120);
            let side = rng.random_range(5.0..80.0);
            let mut ps: Vec<[f64; 3]> = (0..n)
                .map(|_| [0; 3].map(|_| rng.random_range(0.0..side)))
                .collect();
            if case % 5 == 0 {
                ps[1] = ps[0]; // coincident agents
            }
            let s = at(&ps);
            let r_c = rng.random_range(3.0..25.0);
            for (rule, k) in [(Neighbours::All, None), (Neighbours::Nearest(2), Some(2))] {
                let m = frame_metrics(&s, r_c, 5.0, rule);
                let (min_distance, error, connected) = brute(&s, r_c, 5.0, k);
                assert_eq!(m.min_distance, min_distance, "case {case}");
                assert!((m.formation_error - error).abs() < 1e-12, "case {case}");
                assert_eq!(m.connected, connected, "case {case}");
            }
        }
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
