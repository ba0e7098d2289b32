//! The swarm part of the report's one pass (runs with a `[swarm]`): each recorded
//! `swarm/state` frame (the joined slice of every agent's `AgentState`) is folded into
//! a few scalars at once — the minimum inter-agent distance and the largest formation
//! error from `aviary_consensus::swarm_metrics::frame_metrics` (through the summary's
//! `SwarmAccumulator`, which judges the run), the mean formation error over the same
//! neighbour pairs, and the agents' distances to the goal region — and the agents'
//! positions are kept at a stride that doubles whenever more than a bounded number of
//! frames are held. Memory is O(frames + agents × a bounded sample count) and a frame
//! of n agents costs O(n log n) (KD-trees), so a 1000-agent, 9000-frame recording
//! streams through.

use std::num::NonZeroUsize;

use aviary_consensus::swarm_metrics::PositionIndex;
use aviary_consensus::Neighbours;
use aviary_interfaces::msgs::AgentState;
use aviary_interfaces::scenario::Scenario;
use kiddo::SquaredEuclidean;

use crate::summary::{SwarmAccumulator, SwarmSummary};

/// Up to this many agents (the palette's colours) the swarm figures draw each agent on
/// its own: one goal-distance line per agent, paths named in the legend, large start
/// and end markers; above, the min / median / max over the agents and small markers.
pub const FEW_AGENTS: usize = super::plot::PALETTE.len();

/// Positions kept for the paths figure over all agents and kept frames: each agent
/// keeps `PATH_BUDGET / n` samples, clamped to [`PATH_MIN`, `PATH_MAX`].
pub const PATH_BUDGET: usize = 100_000;
pub const PATH_MIN: usize = 64;
pub const PATH_MAX: usize = 10_000;

/// What the flocking law of the run uses that the figures draw (`d_s`, `d_ij`, the
/// neighbour rule and its range `r_c`), parsed as the consensus process does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwarmLaw {
    /// `d_s` [m]: safety margin (objective G3).
    pub d_s: f64,
    /// `d_ij` [m]: desired inter-agent distance (G2).
    pub d_ij: f64,
    /// `r_c` [m]: communication range (`[consensus.radio] r_c`).
    pub r_c: f64,
    pub neighbours: Neighbours,
}

impl SwarmLaw {
    /// The law of `scenario` (`None`: its `[strategy]` is not this build's flocking law).
    pub fn of(scenario: &Scenario) -> Option<SwarmLaw> {
        let setup = aviary_consensus::laws::flocking_setup(scenario).ok()?;
        Some(SwarmLaw {
            d_s: setup.params.d_s,
            d_ij: setup.params.d_ij,
            r_c: setup.radio.range,
            neighbours: setup.params.neighbours,
        })
    }

    /// The neighbour rule in words (`every agent within r_c = 20 m`).
    pub fn describe(&self) -> String {
        match self.neighbours {
            Neighbours::All => format!("every agent within r_c = {} m", self.r_c),
            Neighbours::Nearest(1) => format!("the nearest agent within r_c = {} m", self.r_c),
            Neighbours::Nearest(k) => format!("the {k} nearest agents within r_c = {} m", self.r_c),
            _ => format!("the law's neighbours within r_c = {} m", self.r_c),
        }
    }
}

/// The scalars of one `swarm/state` frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SwarmFrame {
    /// Sim time of the frame (its header stamp) [s].
    pub t: f64,
    /// Smallest distance between two agents [m] (+inf: fewer than two agents).
    pub min_distance: f64,
    /// Largest and mean `|‖q_i − q_j‖ − d_ij|` over the neighbour pairs (`i`, `j ∈
    /// N_i`) [m]; NaN when no agent has a neighbour (or the law is unknown).
    pub formation_max: f64,
    pub formation_mean: f64,
    /// Neighbour pairs `(i, j ∈ N_i)` of the frame.
    pub pairs: usize,
    /// `‖q_i − q_G‖ − R_G` over the agents (negative: inside `G`): smallest, median,
    /// largest [m]; NaN without a finite position.
    pub goal_min: f64,
    pub goal_median: f64,
    pub goal_max: f64,
    /// Agents inside `G` (`‖q_i − q_G‖ ≤ R_G`).
    pub in_goal: usize,
    /// Per agent `‖q_i − q_G‖ − R_G` (vehicle order), for at most [`FEW_AGENTS`]
    /// agents (empty above).
    pub goal_each: Vec<f64>,
}

/// Every agent's position at one kept frame (vehicle order; NaN: not in the frame).
#[derive(Debug, Clone, PartialEq)]
pub struct PathFrame {
    /// Index of the frame among the recorded ones.
    pub index: u64,
    pub t: f64,
    pub positions: Vec<[f64; 3]>,
}

/// Everything the swarm figures draw.
#[derive(Debug, Clone, PartialEq)]
pub struct SwarmData {
    /// Agents of the run (`[swarm] count`).
    pub agents: usize,
    /// `q_G`, `R_G` (`[swarm] goal`, `goal_radius`) [m].
    pub goal: [f64; 3],
    pub goal_radius: f64,
    pub law: Option<SwarmLaw>,
    /// One per recorded frame, in time order.
    pub frames: Vec<SwarmFrame>,
    /// The kept frames: the first, every `path_stride`-th, and the last.
    pub path: Vec<PathFrame>,
    pub path_stride: u64,
}

/// The swarm fold of the report's pass.
pub struct SwarmPass {
    data: SwarmData,
    /// The summary's fold (judges the run as `aviary run` does).
    summary: Option<SwarmAccumulator>,
    /// Most frames `path` holds before the stride doubles.
    path_cap: usize,
    /// The last frame, if it is not in `path`.
    last: Option<PathFrame>,
    seen: u64,
}

impl SwarmPass {
    /// For a run with a `[swarm]` (else `None`).
    pub fn new(scenario: &Scenario) -> Option<SwarmPass> {
        let swarm = scenario.swarm.as_ref()?;
        let agents = scenario.vehicles.len();
        Some(SwarmPass {
            data: SwarmData {
                agents,
                goal: swarm.goal,
                goal_radius: swarm.goal_radius,
                law: SwarmLaw::of(scenario),
                frames: Vec::new(),
                path: Vec::new(),
                path_stride: 1,
            },
            summary: SwarmAccumulator::new(scenario),
            path_cap: (PATH_BUDGET / agents.max(1)).clamp(PATH_MIN, PATH_MAX),
            last: None,
            seen: 0,
        })
    }

    /// One frame at sim time `t` [s].
    pub fn frame(&mut self, t: f64, states: &[AgentState]) {
        let d = &mut self.data;
        let metrics = self.summary.as_mut().map(|s| s.frame(t, states));
        let (formation_max, formation_mean, pairs) = match (d.law, metrics) {
            (Some(law), Some(m)) => {
                let e = neighbour_errors(states, law.r_c, law.d_ij, law.neighbours);
                if e.pairs == 0 {
                    (f64::NAN, f64::NAN, 0)
                } else {
                    (m.formation_error, e.sum / e.pairs as f64, e.pairs)
                }
            }
            _ => (f64::NAN, f64::NAN, 0),
        };
        let min_distance = metrics.map_or_else(|| min_distance(states), |m| m.min_distance);
        let mut goal: Vec<f64> = states
            .iter()
            .map(|s| dist(s.position, d.goal) - d.goal_radius)
            .filter(|g| g.is_finite())
            .collect();
        let in_goal = goal.iter().filter(|g| **g <= 0.0).count();
        let goal_each = if d.agents <= FEW_AGENTS {
            let mut each = vec![f64::NAN; d.agents];
            for s in states {
                if let Some(e) = each.get_mut(s.vehicle as usize) {
                    *e = dist(s.position, d.goal) - d.goal_radius;
                }
            }
            each
        } else {
            Vec::new()
        };
        let (goal_min, goal_median, goal_max) = min_median_max(&mut goal);
        d.frames.push(SwarmFrame {
            t,
            min_distance,
            formation_max,
            formation_mean,
            pairs,
            goal_min,
            goal_median,
            goal_max,
            in_goal,
            goal_each,
        });

        let index = self.seen;
        self.seen += 1;
        let mut positions = vec![[f64::NAN; 3]; d.agents];
        for s in states {
            if let Some(p) = positions.get_mut(s.vehicle as usize) {
                *p = s.position;
            }
        }
        let frame = PathFrame {
            index,
            t,
            positions,
        };
        if index.is_multiple_of(d.path_stride) {
            d.path.push(frame);
            self.last = None;
            if d.path.len() > self.path_cap {
                d.path_stride *= 2;
                let stride = d.path_stride;
                d.path.retain(|f| f.index.is_multiple_of(stride));
            }
        } else {
            self.last = Some(frame);
        }
    }

    /// The figures' data and the summary's verdict data (`None`: not a flocking run
    /// this build judges).
    pub fn finish(mut self) -> (SwarmData, Option<SwarmSummary>) {
        if let Some(last) = self.last.take() {
            self.data.path.push(last);
        }
        // Recorded in frame order already; sort defensively (NaN-safe, stable).
        self.data.frames.sort_by(|a, b| a.t.total_cmp(&b.t));
        self.data.path.sort_by_key(|f| f.index);
        (self.data, self.summary.map(SwarmAccumulator::finish))
    }
}

pub(crate) fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

/// Smallest, median (mean of the two middle values for an even count) and largest of
/// `v` (reordered); NaN for an empty `v`. O(n).
pub fn min_median_max(v: &mut [f64]) -> (f64, f64, f64) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (below, mid, _) = v.select_nth_unstable_by(n / 2, f64::total_cmp);
    let mid = *mid;
    let median = if n % 2 == 1 {
        mid
    } else {
        let lower = below.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lower + mid)
    };
    (lo, median, hi)
}

/// Smallest inter-agent distance without the law (its range is unknown): each agent's
/// nearest other over the KD-tree; 0 when two agents share a position.
fn min_distance(states: &[AgentState]) -> f64 {
    let index = PositionIndex::of(&states.iter().map(AgentState::position).collect::<Vec<_>>());
    if index.has_coincident() {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for (i, s) in states.iter().enumerate() {
        if !s.position.iter().all(|x| x.is_finite()) {
            continue;
        }
        for nb in index.tree.nearest_n::<SquaredEuclidean>(&s.position, 2) {
            if index.at(nb.item).iter().any(|&j| j as usize != i) {
                best = best.min(nb.distance.sqrt());
            }
        }
    }
    best
}

/// The formation errors `|‖q_i − q_j‖ − d_ij|` of one frame over every agent `i` and
/// its neighbours `j ∈ N_i`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourErrors {
    pub sum: f64,
    pub max: f64,
    pub pairs: usize,
}

/// The neighbour pairs of `swarm_metrics::frame_metrics` (the law's rule within
/// `r_c`: every agent, or the `k` nearest, ties by vehicle index; agents sharing a
/// position are neighbours at distance 0), their error sum, largest error and count.
/// `max` equals `frame_metrics`'s `formation_error` (the unit tests hold them
/// together).
pub fn neighbour_errors(
    states: &[AgentState],
    r_c: f64,
    d_ij: f64,
    neighbours: Neighbours,
) -> NeighbourErrors {
    let index = PositionIndex::of(&states.iter().map(AgentState::position).collect::<Vec<_>>());
    let mut out = NeighbourErrors {
        sum: 0.0,
        max: 0.0,
        pairs: 0,
    };
    let mut within: Vec<(f64, usize)> = Vec::new();
    for (i, s) in states.iter().enumerate() {
        let p = &s.position;
        if !p.iter().all(|x| x.is_finite()) {
            continue;
        }
        // The k nearest agents within r_c are among the agents of the k + 1 nearest
        // entries (each entry holds one agent or more, this one's own among them); the
        // chosen set can differ from `frame_metrics`'s only among equal distances.
        let found = match neighbours {
            Neighbours::Nearest(k) => index.tree.nearest_n_within::<SquaredEuclidean>(
                p,
                r_c * r_c,
                NonZeroUsize::new((k as usize).saturating_add(1)).unwrap_or(NonZeroUsize::MIN),
                false,
            ),
            _ => index.tree.within_unsorted::<SquaredEuclidean>(p, r_c * r_c),
        };
        within.clear();
        for nb in found {
            let d = nb.distance.sqrt();
            within.extend(
                index
                    .at(nb.item)
                    .iter()
                    .filter(|&&j| j as usize != i)
                    .map(|&j| (d, j as usize)),
            );
        }
        let k = match neighbours {
            Neighbours::Nearest(k) => (k as usize).min(within.len()),
            _ => within.len(),
        };
        if k > 0 && k < within.len() {
            within.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        for (d, _) in &within[..k] {
            let e = (d - d_ij).abs();
            out.sum += e;
            out.max = out.max.max(e);
            out.pairs += 1;
        }
    }
    out
}
