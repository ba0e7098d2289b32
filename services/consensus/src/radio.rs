//! The radio model: which beacons reach which agent at each consensus step (range
//! `r_c` of eq. `equ:ch8:comm_neighborhood`, loss, delay), and [`Delivered`], the only
//! way an agent's code can receive anything about another agent.
//!
//! # Delivery rule
//!
//! Every step `k` the host pushes the full, vehicle-indexed beacon set of that step
//! (`beacons[j].vehicle == j`, one per agent). Beacon `j` sent at step `k − d`
//! (`d = delay_frames`) reaches agent `i` at step `k` iff
//!
//! * `j ≠ i`;
//! * `‖q_i − q_j‖ ≤ r_c` with both positions from the beacons of step `k − d` (range at
//!   transmission);
//! * both positions are finite (a beacon with a non-finite position is never delivered
//!   and a receiver whose own beacon of that step is non-finite receives nothing);
//! * it is not lost: `u(seed, k − d, j, i) ≥ loss`, where `u` is a counter-based hash
//!   mapped to `[0, 1)` — a pure function of the four numbers, not a sequential
//!   random stream, so the outcome is the same whichever process serves agent `i` and
//!   in whatever order the agents are served (bit-identical for any grouping of agents
//!   into processes).
//!
//! Delivered beacons are sorted by vehicle index. Before `d` steps have passed (no set
//! of step `k − d` was pushed) nothing is delivered. Steps need not be consecutive; the
//! set of step `k − d` is looked up by its index.
//!
//! One `kiddo` KD-tree over the positions of the set being delivered is built per step
//! (in [`Radio::push`]) and queried per receiver; positions are de-duplicated before
//! insertion (kiddo's fixed buckets cannot hold more than 32 identical points) and the
//! tree's candidates are filtered by the exact distance test above, so the tree only
//! decides speed, never the result.

use std::collections::VecDeque;

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::Beacon;
use aviary_interfaces::scenario::FieldError;
use kiddo::{KdTree, SquaredEuclidean};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Longest delay `delay_frames` accepted [steps].
pub const MAX_DELAY_FRAMES: u32 = 1000;
/// Largest range `r_c` accepted [m].
pub const MAX_RANGE: f64 = 1e6;
/// Most beacons one pushed set may hold (far above `MAX_AGENTS`; bounds the tree).
pub const MAX_BEACONS: usize = 1 << 20;
/// Beacon positions beyond this magnitude [m] are treated as invalid (never delivered).
pub const MAX_COORDINATE: f64 = 1e9;

/// The radio model: the `[consensus.radio]` table of a swarm scenario.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RadioConfig {
    /// `r_c` [m] (`r_c`): communication range, eq. `equ:ch8:comm_neighborhood`.
    /// Default 20 (the thesis's `n = 4` case); in (0, 1e6].
    #[serde(rename = "r_c")]
    pub range: f64,
    /// Probability in `[0, 1)` that one beacon is lost on one link (`loss`),
    /// independently per (send step, sender, receiver). Default 0 (the thesis assumes
    /// lossless links).
    pub loss: f64,
    /// Delivery delay `d` [consensus steps] (`delay_frames`): a beacon sent at step `k`
    /// is delivered at step `k + d`. Default 0; at most 1000.
    pub delay_frames: u32,
    /// Seed of the loss hash. Not a scenario key: the scenario's `seed`, filled in by
    /// `laws::flocking_setup`, so one seed reproduces the whole run. Default 0.
    #[serde(skip)]
    pub seed: u64,
}

impl Default for RadioConfig {
    fn default() -> Self {
        Self {
            range: 20.0,
            loss: 0.0,
            delay_frames: 0,
            seed: 0,
        }
    }
}

impl RadioConfig {
    /// Checks the ranges; the error names the field by its scenario key.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.range.is_finite() && self.range > 0.0 && self.range <= MAX_RANGE) {
            return Err(FieldError::new(
                "r_c",
                format!("{}: must be finite, in (0, {MAX_RANGE}] m", self.range),
            ));
        }
        if !(self.loss.is_finite() && (0.0..1.0).contains(&self.loss)) {
            return Err(FieldError::new(
                "loss",
                format!("{}: must be a probability in [0, 1)", self.loss),
            ));
        }
        if self.delay_frames > MAX_DELAY_FRAMES {
            return Err(FieldError::new(
                "delay_frames",
                format!("{}: must be at most {MAX_DELAY_FRAMES}", self.delay_frames),
            ));
        }
        Ok(())
    }
}

/// SplitMix64 finaliser: a bijective avalanche of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The loss draw `u(seed, step, sender, receiver)` in `[0, 1)`: a counter-based hash,
/// a pure function of its arguments (no state, no order dependence).
pub fn link_draw(seed: u64, send_step: u64, sender: u32, receiver: u32) -> f64 {
    const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;
    let link = (u64::from(sender) << 32) | u64::from(receiver);
    let h = mix(mix(mix(seed ^ GOLDEN).wrapping_add(send_step) ^ GOLDEN).wrapping_add(link));
    // Top 53 bits → [0, 1).
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Beacons delivered to one agent at one step, sorted by vehicle index: the only
/// carrier of another agent's data into an agent's step.
///
/// It has no public constructor: only [`Radio::deliver`] (and [`Delivered::nearest`],
/// which narrows one) make one, so agent code cannot build one from beacons it was not
/// delivered.
///
/// ```compile_fail
/// use aviary_consensus::radio::Delivered;
/// let forged = Delivered { receiver: 0, beacons: Vec::new() };
/// ```
#[derive(Debug, Clone)]
pub struct Delivered<'a> {
    receiver: u32,
    beacons: Vec<&'a Beacon>,
}

impl<'a> Delivered<'a> {
    /// The agent these beacons were delivered to.
    pub fn receiver(&self) -> u32 {
        self.receiver
    }

    /// Number of delivered beacons.
    pub fn len(&self) -> usize {
        self.beacons.len()
    }

    /// Whether nothing was delivered.
    pub fn is_empty(&self) -> bool {
        self.beacons.is_empty()
    }

    /// The delivered beacons, sorted by vehicle index.
    pub fn beacons(&self) -> &[&'a Beacon] {
        &self.beacons
    }

    /// The `k` delivered beacons nearest to `own_position` [m] (ties by vehicle index),
    /// re-sorted by vehicle index: the `nearest = k` neighbourhood of remark
    /// `rem:ch8:local_min`. A non-finite `own_position` keeps the `k` lowest indices
    /// (distances are then all NaN and compare as equal).
    pub fn nearest(mut self, own_position: Vec3, k: usize) -> Self {
        if self.beacons.len() > k {
            // Each distance once; (distance, vehicle) is a total order (vehicles are
            // distinct), so the selected set does not depend on the input order.
            let mut keyed: Vec<(f64, &'a Beacon)> = self
                .beacons
                .iter()
                .map(|&b| {
                    let d = (b.position() - own_position).norm_squared();
                    (if d.is_nan() { f64::INFINITY } else { d }, b)
                })
                .collect();
            let order = |a: &(f64, &Beacon), b: &(f64, &Beacon)| {
                a.0.total_cmp(&b.0).then(a.1.vehicle.cmp(&b.1.vehicle))
            };
            if k > 0 {
                keyed.select_nth_unstable_by(k - 1, order);
            }
            keyed.truncate(k);
            self.beacons.clear();
            self.beacons.extend(keyed.iter().map(|&(_, b)| b));
            self.beacons.sort_unstable_by_key(|b| b.vehicle);
        }
        self
    }
}

/// Why [`Radio::push`] refused a beacon set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RadioPushError {
    /// Steps must increase.
    #[error("step {step} is not after the last pushed step {last}")]
    StepNotIncreasing {
        /// The pushed step.
        step: u64,
        /// The last step pushed before.
        last: u64,
    },
    /// The set is not vehicle-indexed.
    #[error("beacons[{index}] is of vehicle {vehicle}: the set must be vehicle-indexed")]
    NotVehicleIndexed {
        /// Index in the set.
        index: usize,
        /// The beacon's vehicle.
        vehicle: u32,
    },
    /// More beacons than [`MAX_BEACONS`].
    #[error("{count} beacons: at most {MAX_BEACONS} per set")]
    TooMany {
        /// Beacons in the set.
        count: usize,
    },
}

/// The positions of one pushed set, de-duplicated, in a KD-tree.
#[derive(Debug)]
struct SpatialIndex {
    /// Step the set was sent at.
    step: u64,
    tree: KdTree<f64, 3>,
    /// Senders sharing each distinct position (tree item = index here).
    groups: Vec<Vec<u32>>,
}

impl SpatialIndex {
    fn build(step: u64, beacons: &[Beacon]) -> Self {
        let mut tree: KdTree<f64, 3> = KdTree::with_capacity(beacons.len().max(1));
        // +0.0 for −0.0: the tree compares with ==, so they are one point.
        let key = |b: &Beacon| {
            b.position
                .map(|x| if x == 0.0 { 0.0_f64 } else { x }.to_bits())
        };
        let mut order: Vec<&Beacon> = beacons.iter().filter(|b| valid_position(b)).collect();
        order.sort_unstable_by_key(|b| (key(b), b.vehicle));
        let mut groups: Vec<Vec<u32>> = Vec::new();
        let mut last = None;
        for b in order {
            let k = key(b);
            if last != Some(k) {
                tree.add(&k.map(f64::from_bits), groups.len() as u64);
                groups.push(Vec::new());
                last = Some(k);
            }
            if let Some(g) = groups.last_mut() {
                g.push(b.vehicle);
            }
        }
        Self { step, tree, groups }
    }
}

fn valid_position(b: &Beacon) -> bool {
    b.position
        .iter()
        .all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)
}

/// The radio: a ring of the last `delay + 1` pushed beacon sets and the spatial index
/// of the set being delivered. Keeps no state about receivers.
#[derive(Debug)]
pub struct Radio {
    config: RadioConfig,
    /// `(step, set)`, oldest first; at most `delay + 1` entries.
    ring: VecDeque<(u64, Vec<Beacon>)>,
    /// The last pushed step.
    last: Option<u64>,
    /// Index of the set sent at `last − delay`, when it was pushed.
    index: Option<SpatialIndex>,
}

impl Radio {
    /// A radio with a validated `config` ([`RadioConfig::validate`]'s error otherwise).
    pub fn new(config: RadioConfig) -> Result<Self, FieldError> {
        config.validate()?;
        Ok(Self {
            config,
            ring: VecDeque::with_capacity(config.delay_frames as usize + 1),
            last: None,
            index: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &RadioConfig {
        &self.config
    }

    /// Records the beacon set sent at `step` (full and vehicle-indexed) and indexes the
    /// set to deliver at `step` (the one sent at `step − delay`, if it was pushed).
    pub fn push(&mut self, step: u64, beacons: &[Beacon]) -> Result<(), RadioPushError> {
        if let Some(last) = self.last {
            if step <= last {
                return Err(RadioPushError::StepNotIncreasing { step, last });
            }
        }
        if beacons.len() > MAX_BEACONS {
            return Err(RadioPushError::TooMany {
                count: beacons.len(),
            });
        }
        if let Some((index, b)) = beacons
            .iter()
            .enumerate()
            .find(|(k, b)| b.vehicle as usize != *k)
        {
            return Err(RadioPushError::NotVehicleIndexed {
                index,
                vehicle: b.vehicle,
            });
        }
        let delay = u64::from(self.config.delay_frames);
        self.last = Some(step);
        self.ring.push_back((step, beacons.to_vec()));
        // Keep only sets that can still be delivered (sent at ≥ step − delay).
        while self.ring.front().is_some_and(|(s, _)| step - s > delay) {
            self.ring.pop_front();
        }
        self.index = step.checked_sub(delay).and_then(|sent| {
            self.ring
                .iter()
                .find(|(s, _)| *s == sent)
                .map(|(s, set)| SpatialIndex::build(*s, set))
        });
        Ok(())
    }

    /// The beacons delivered to agent `receiver` at the last pushed step (see the
    /// module doc); empty before `delay` steps have passed or before any push.
    pub fn deliver(&self, receiver: u32) -> Delivered<'_> {
        let empty = Delivered {
            receiver,
            beacons: Vec::new(),
        };
        let Some(index) = &self.index else {
            return empty;
        };
        let Some((_, set)) = self.ring.iter().find(|(s, _)| *s == index.step) else {
            return empty;
        };
        let Some(own) = set.get(receiver as usize).filter(|b| valid_position(b)) else {
            return empty;
        };
        let q_i = own.position();
        let r_c = self.config.range;
        // The tree's own test is a candidate filter (slightly inflated radius); the
        // exact test is the norm below, symmetric in i and j.
        let candidates = index
            .tree
            .within_unsorted::<SquaredEuclidean>(&own.position, r_c * r_c * (1.0 + 1e-9));
        let mut beacons: Vec<&Beacon> = candidates
            .iter()
            .flat_map(|c| index.groups[c.item as usize].iter())
            .filter(|&&j| j != receiver)
            .map(|&j| &set[j as usize])
            .filter(|b| (b.position() - q_i).norm() <= r_c)
            // u ∈ [0, 1) always passes a zero loss: no draw needed.
            .filter(|b| {
                self.config.loss == 0.0
                    || link_draw(self.config.seed, index.step, b.vehicle, receiver)
                        >= self.config.loss
            })
            .collect();
        beacons.sort_unstable_by_key(|b| b.vehicle);
        Delivered { receiver, beacons }
    }
}

impl Radio {
    /// `deliver(receiver).nearest(own_position, k)` — the same beacons — without
    /// collecting every beacon in range when that is provably unnecessary: with no
    /// loss and the receiver at its own delivered position (no delay), the tree's `m`
    /// nearest entries within `r_c` (sorted) hold the `k` nearest others once the
    /// `k`-th of them is strictly closer than the farthest entry returned (nothing
    /// unreturned can tie or beat it); otherwise `m` doubles, and every other case
    /// takes the full path.
    pub fn deliver_nearest(&self, receiver: u32, own_position: Vec3, k: usize) -> Delivered<'_> {
        let full = || self.deliver(receiver).nearest(own_position, k);
        let (Some(index), Some(m0)) = (&self.index, std::num::NonZeroUsize::new(k + 2)) else {
            return full();
        };
        if self.config.loss != 0.0 {
            return full();
        }
        let Some((_, set)) = self.ring.iter().find(|(s, _)| *s == index.step) else {
            return full();
        };
        let Some(own) = set.get(receiver as usize).filter(|b| valid_position(b)) else {
            return full();
        };
        if own.position() != own_position {
            return full();
        }
        let r_c = self.config.range;
        let key = |b: &Beacon| (b.position() - own_position).norm_squared();
        let mut m = m0;
        loop {
            let entries = index.tree.nearest_n_within::<SquaredEuclidean>(
                &own.position,
                r_c * r_c * (1.0 + 1e-9),
                m,
                true,
            );
            let complete = entries.len() < m.get();
            let mut found: Vec<(f64, &Beacon)> = entries
                .iter()
                .flat_map(|e| index.groups[e.item as usize].iter())
                .filter(|&&j| j != receiver)
                .map(|&j| &set[j as usize])
                .filter(|b| (b.position() - own_position).norm() <= r_c)
                .map(|b| (key(b), b))
                .collect();
            found.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.vehicle.cmp(&b.1.vehicle)));
            let farthest = entries.last().map_or(0.0, |e| e.distance);
            let settled = found.len() >= k && found[k - 1].0 < farthest * (1.0 - 1e-9);
            if complete || settled {
                found.truncate(k);
                let mut beacons: Vec<&Beacon> = found.into_iter().map(|(_, b)| b).collect();
                beacons.sort_unstable_by_key(|b| b.vehicle);
                return Delivered { receiver, beacons };
            }
            match m.checked_mul(std::num::NonZeroUsize::MIN.saturating_add(1)) {
                Some(next) if next.get() <= index.groups.len() + 1 => m = next,
                _ => return full(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn beacons(positions: &[Vec3]) -> Vec<Beacon> {
        positions
            .iter()
            .enumerate()
            .map(|(j, p)| Beacon {
                vehicle: j as u32,
                position: [p.x, p.y, p.z],
                ..Beacon::default()
            })
            .collect()
    }

    fn random_positions(rng: &mut Pcg64, n: usize, half: f64) -> Vec<Vec3> {
        (0..n)
            .map(|_| {
                Vec3::new(
                    rng.random_range(-half..half),
                    rng.random_range(-half..half),
                    rng.random_range(-half..half),
                )
            })
            .collect()
    }

    fn ids(d: &Delivered<'_>) -> Vec<u32> {
        d.beacons().iter().map(|b| b.vehicle).collect()
    }

    fn radio(range: f64, loss: f64, delay: u32, seed: u64) -> Radio {
        Radio::new(RadioConfig {
            range,
            loss,
            delay_frames: delay,
            seed,
        })
        .expect("valid")
    }

    #[test]
    fn nearest_delivery_is_the_full_delivery_narrowed() {
        // Random and lattice swarms (ties at equal distances, coincident agents),
        // several ranges and k: the fast path gives exactly the narrowed full
        // delivery, also where it must fall back (loss, delay).
        let mut rng = Pcg64::seed_from_u64(77);
        for case in 0..60 {
            let n = rng.random_range(2..150);
            let mut q: Vec<Vec3> = if case % 3 == 0 {
                (0..n)
                    .map(|i| Vec3::new((i % 5) as f64, ((i / 5) % 5) as f64, (i / 25) as f64) * 2.0)
                    .collect()
            } else {
                let half = rng.random_range(3.0..40.0);
                random_positions(&mut rng, n, half)
            };
            if case % 4 == 0 {
                q[n - 1] = q[0];
            }
            let set = beacons(&q);
            let (loss, delay) = match case % 5 {
                0 => (0.3, 0),
                1 => (0.0, 1),
                _ => (0.0, 0),
            };
            let mut r = radio(rng.random_range(1.0..15.0), loss, delay, 9);
            r.push(0, &set).expect("push");
            r.push(1, &set).expect("push");
            for k in [1usize, 2, 3, 7] {
                for (i, &qi) in q.iter().enumerate() {
                    let fast = ids(&r.deliver_nearest(i as u32, qi, k));
                    let full = ids(&r.deliver(i as u32).nearest(qi, k));
                    assert_eq!(fast, full, "case {case}, k {k}, receiver {i}");
                }
            }
        }
    }

    #[test]
    fn delivers_exactly_the_others_in_range_sorted_and_symmetric() {
        let mut rng = Pcg64::seed_from_u64(50);
        for case in 0..200u64 {
            let n = rng.random_range(1..80);
            let range = rng.random_range(1.0..30.0);
            let mut q = random_positions(&mut rng, n, 30.0);
            if case % 5 == 0 {
                // Many agents at one point, and on one plane (kiddo's worst case).
                for p in q.iter_mut().take(n.min(40)) {
                    *p = Vec3::new(1.0, 2.0, 0.0);
                }
                for p in q.iter_mut().skip(40) {
                    p.z = 0.0;
                }
            }
            let mut r = radio(range, 0.0, 0, case);
            r.push(case, &beacons(&q)).expect("push");
            let mut adjacency = vec![vec![false; n]; n];
            for i in 0..n {
                let d = r.deliver(i as u32);
                assert_eq!(d.receiver(), i as u32);
                let expected: Vec<u32> = (0..n)
                    .filter(|&j| j != i && (q[j] - q[i]).norm() <= range)
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(ids(&d), expected, "case {case} receiver {i}");
                for j in expected {
                    adjacency[i][j as usize] = true;
                }
            }
            for (i, row) in adjacency.iter().enumerate() {
                for (j, &linked) in row.iter().enumerate() {
                    assert_eq!(linked, adjacency[j][i]);
                }
            }
        }
    }

    #[test]
    fn range_boundary_is_inclusive() {
        let q = [
            Vec3::zeros(),
            Vec3::new(3.0, 4.0, 0.0),
            Vec3::new(3.0, 4.0, 1e-6),
        ];
        let mut r = radio(5.0, 0.0, 0, 0);
        r.push(0, &beacons(&q)).expect("push");
        assert_eq!(ids(&r.deliver(0)), vec![1]);
    }

    #[test]
    fn loss_rate_matches_and_does_not_depend_on_query_order() {
        let n = 60;
        let p = 0.3;
        let q = vec![Vec3::zeros(); n]; // everyone in range of everyone
        let mut forward = radio(1.0, p, 0, 7);
        let mut backward = radio(1.0, p, 0, 7);
        let (mut delivered, mut offered) = (0usize, 0usize);
        for step in 0..50u64 {
            let set = beacons(&q);
            forward.push(step, &set).expect("push");
            backward.push(step, &set).expect("push");
            let f: Vec<Vec<u32>> = (0..n as u32).map(|i| ids(&forward.deliver(i))).collect();
            let mut b: Vec<Vec<u32>> = (0..n as u32)
                .rev()
                .map(|i| ids(&backward.deliver(i)))
                .collect();
            b.reverse();
            assert_eq!(f, b);
            // Asking twice gives the same answer.
            assert_eq!(ids(&forward.deliver(3)), f[3]);
            delivered += f.iter().map(Vec::len).sum::<usize>();
            offered += n * (n - 1);
        }
        // 177 000 Bernoulli draws: the standard deviation of the rate is ≈ 0.0011.
        let rate = 1.0 - delivered as f64 / offered as f64;
        assert!((rate - p).abs() < 0.006, "loss rate {rate}");
        // Each link's draws over steps are uniform too (no per-link bias).
        let mut rng = Pcg64::seed_from_u64(51);
        let mut lost = 0;
        let draws = 100_000;
        for _ in 0..draws {
            let u = link_draw(rng.random(), rng.random(), rng.random(), rng.random());
            assert!((0.0..1.0).contains(&u));
            lost += usize::from(u < 0.1);
        }
        assert!((lost as f64 / draws as f64 - 0.1).abs() < 0.005);
        // A different seed gives a different pattern.
        let mut other = radio(1.0, p, 0, 8);
        other.push(49, &beacons(&q)).expect("push");
        let mut same = radio(1.0, p, 0, 7);
        same.push(49, &beacons(&q)).expect("push");
        assert_ne!(
            (0..n as u32)
                .map(|i| ids(&other.deliver(i)))
                .collect::<Vec<_>>(),
            (0..n as u32)
                .map(|i| ids(&same.deliver(i)))
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn delay_shifts_delivery_by_exactly_d_steps() {
        let mut rng = Pcg64::seed_from_u64(52);
        for d in [0u32, 1, 2, 5] {
            let mut delayed = radio(15.0, 0.2, d, 3);
            let mut prompt = radio(15.0, 0.2, 0, 3);
            let sets: Vec<Vec<Beacon>> = (0..20)
                .map(|_| beacons(&random_positions(&mut rng, 12, 15.0)))
                .collect();
            for (k, set) in sets.iter().enumerate() {
                let k = k as u64;
                delayed.push(k, set).expect("push");
                if k < u64::from(d) {
                    assert!((0..12).all(|i| delayed.deliver(i).is_empty()));
                    continue;
                }
                // What the prompt radio delivered for the set of step k − d.
                let mut reference = radio(15.0, 0.2, 0, 3);
                let sent = k - u64::from(d);
                reference.push(sent, &sets[sent as usize]).expect("push");
                for i in 0..12 {
                    let got = delayed.deliver(i);
                    assert_eq!(ids(&got), ids(&reference.deliver(i)));
                    // The delivered contents are the old beacons, not the new ones.
                    for b in got.beacons() {
                        assert_eq!(b.position, sets[sent as usize][b.vehicle as usize].position);
                    }
                }
            }
            // The prompt radio never lags.
            prompt.push(0, &sets[0]).expect("push");
            assert!(!(0..12).all(|i| prompt.deliver(i).is_empty()));
        }
    }

    #[test]
    fn gaps_and_bad_input_are_handled() {
        let q = [
            Vec3::zeros(),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(f64::NAN, 0.0, 0.0),
        ];
        let mut r = radio(5.0, 0.0, 1, 0);
        r.push(10, &beacons(&q)).expect("push");
        // A skipped step: the set of step 12 − 1 = 11 was never pushed.
        r.push(12, &beacons(&q)).expect("push");
        assert!(r.deliver(0).is_empty());
        r.push(13, &beacons(&q)).expect("push");
        // NaN positions are never delivered, and a NaN receiver gets nothing.
        assert_eq!(ids(&r.deliver(0)), vec![1]);
        assert!(r.deliver(2).is_empty());
        // Unknown receivers get nothing.
        assert!(r.deliver(99).is_empty());
        assert_eq!(
            r.push(13, &beacons(&q)),
            Err(RadioPushError::StepNotIncreasing { step: 13, last: 13 })
        );
        let mut shuffled = beacons(&q);
        shuffled.swap(0, 1);
        assert!(matches!(
            r.push(14, &shuffled),
            Err(RadioPushError::NotVehicleIndexed {
                index: 0,
                vehicle: 1
            })
        ));
        // Huge, infinite and signed-zero coordinates.
        let odd = [
            Vec3::new(-0.0, 0.0, 0.0),
            Vec3::new(0.0, -0.0, 0.0),
            Vec3::new(f64::INFINITY, 0.0, 0.0),
            Vec3::new(1e300, 0.0, 0.0),
        ];
        let mut r = radio(1.0, 0.0, 0, 0);
        r.push(0, &beacons(&odd)).expect("push");
        assert_eq!(ids(&r.deliver(0)), vec![1]);
        assert!(r.deliver(3).is_empty());
    }

    #[test]
    fn config_is_validated() {
        assert_eq!(RadioConfig::default().validate(), Ok(()));
        for (c, field) in [
            (
                RadioConfig {
                    range: 0.0,
                    ..Default::default()
                },
                "r_c",
            ),
            (
                RadioConfig {
                    range: f64::NAN,
                    ..Default::default()
                },
                "r_c",
            ),
            (
                RadioConfig {
                    range: 1e7,
                    ..Default::default()
                },
                "r_c",
            ),
            (
                RadioConfig {
                    loss: 1.0,
                    ..Default::default()
                },
                "loss",
            ),
            (
                RadioConfig {
                    loss: -0.1,
                    ..Default::default()
                },
                "loss",
            ),
            (
                RadioConfig {
                    delay_frames: 1001,
                    ..Default::default()
                },
                "delay_frames",
            ),
        ] {
            assert_eq!(c.validate().expect_err(field).field, field);
            assert!(Radio::new(c).is_err());
        }
        let c: RadioConfig =
            toml::from_str("r_c = 12.0\nloss = 0.1\ndelay_frames = 2").expect("parses");
        assert_eq!((c.range, c.loss, c.delay_frames, c.seed), (12.0, 0.1, 2, 0));
        assert!(toml::from_str::<RadioConfig>("range = 1.0").is_err());
        // The seed is the scenario's, not a radio key.
        assert!(toml::from_str::<RadioConfig>("seed = 9").is_err());
    }

    #[test]
    fn nearest_keeps_the_k_closest_ties_by_index() {
        let q = [
            Vec3::zeros(),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(-2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 3.0),
        ];
        let mut r = radio(10.0, 0.0, 0, 0);
        r.push(0, &beacons(&q)).expect("push");
        assert_eq!(ids(&r.deliver(0).nearest(q[0], 2)), vec![1, 2]);
        assert_eq!(ids(&r.deliver(0).nearest(q[0], 3)), vec![1, 2, 3]);
        assert_eq!(ids(&r.deliver(0).nearest(q[0], 10)), vec![1, 2, 3, 4]);
        assert_eq!(
            ids(&r.deliver(0).nearest(Vec3::new(f64::NAN, 0.0, 0.0), 2)),
            vec![1, 2]
        );
        let mut rng = Pcg64::seed_from_u64(53);
        for _ in 0..200 {
            let q = random_positions(&mut rng, 30, 10.0);
            let mut r = radio(12.0, 0.0, 0, 0);
            r.push(0, &beacons(&q)).expect("push");
            let k = rng.random_range(1..6);
            let all = r.deliver(0);
            let near = r.deliver(0).nearest(q[0], k);
            assert_eq!(near.len(), k.min(all.len()));
            let cutoff = near
                .beacons()
                .iter()
                .map(|b| (b.position() - q[0]).norm())
                .fold(0.0, f64::max);
            let closer = all
                .beacons()
                .iter()
                .filter(|b| (b.position() - q[0]).norm() < cutoff)
                .count();
            assert!(closer < k);
        }
    }
}
