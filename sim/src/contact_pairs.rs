//! The vehicle pairs close enough to touch, kept across physics steps as a Verlet
//! neighbour list, so a swarm's contact test costs O(n) per step instead of a KD-tree
//! build and n queries per step.
//!
//! # Exactness
//!
//! At a rebuild the list keeps every pair `(i, j)`, `i < j`, whose centres are within
//! `reach + skin` (`reach` = twice the largest collision radius), found with a kiddo
//! KD-tree over the centres, and remembers each centre as its anchor. Until a centre has
//! moved more than `skin / 2` from its anchor, a pair not in the list is more than
//! `reach + skin − skin/2 − skin/2 = reach` apart, so it cannot touch: testing the listed
//! pairs finds exactly the touching pairs that testing every pair would. When some
//! centre has moved further (or is not finite, or the vehicle count changed), the list
//! is rebuilt before it is used. Below [`ALL_PAIRS_BELOW`] vehicles every pair is
//! listed without a tree or an allocation (the single-vehicle chapters run this at every
//! step).
//!
//! The skin trades rebuilds against candidates: at 5 m/s and 100 Hz a centre moves
//! 5 cm per step, so a 1 m skin rebuilds about every 10 steps, and a swarm spaced at
//! metres has few candidates within `reach + 1 m`.

use aviary_interfaces::math::Vec3;

use crate::vehicle::SimVehicle;

/// Below this many vehicles every pair is tested.
pub const ALL_PAIRS_BELOW: usize = 32;

/// Least skin [m] (module doc); the skin is `max(reach, MIN_SKIN)`.
pub const MIN_SKIN: f64 = 1.0;

/// The neighbour list (module doc).
#[derive(Debug, Clone, Default)]
pub struct ContactPairs {
    /// Vehicles listed (0: never built).
    n: usize,
    /// Skin [m] of the last build.
    skin: f64,
    /// Centres at the last build (non-finite ones are never listed).
    anchors: Vec<Vec3>,
    /// Partners `j > i` of vehicle `i`: `partners[offsets[i]..offsets[i + 1]]`, ascending.
    offsets: Vec<usize>,
    partners: Vec<u32>,
    /// Rebuilds so far (for tests and timing).
    rebuilds: u64,
}

impl ContactPairs {
    /// An empty list (built on the first [`ContactPairs::update`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Makes the list valid for the vehicles' current centres, rebuilding it when a
    /// centre left its skin (module doc).
    pub fn update(&mut self, vehicles: &[SimVehicle]) {
        let n = vehicles.len();
        if n < ALL_PAIRS_BELOW {
            self.n = n;
            return;
        }
        let half = 0.5 * self.skin;
        let stale = self.n != n
            || self.anchors.len() != n
            || vehicles.iter().zip(&self.anchors).any(|(v, a)| {
                // A non-finite centre (anchor or now) is never within the skin.
                let moved = (v.position() - a).norm_squared();
                moved.is_nan() || moved > half * half
            });
        if stale {
            self.rebuild(vehicles);
        }
    }

    fn rebuild(&mut self, vehicles: &[SimVehicle]) {
        let n = vehicles.len();
        let reach = 2.0
            * vehicles
                .iter()
                .map(|v| v.model.radius())
                .fold(0.0, f64::max);
        self.skin = reach.max(MIN_SKIN);
        let cutoff = reach + self.skin;
        self.n = n;
        self.rebuilds += 1;
        self.anchors.clear();
        self.anchors
            .extend(vehicles.iter().map(SimVehicle::position));
        self.offsets.clear();
        self.partners.clear();
        let mut tree: kiddo::KdTree<f64, 3> = kiddo::KdTree::with_capacity(n);
        let finite = |p: &Vec3| p.iter().all(|x| x.is_finite());
        // kiddo's buckets cannot hold more than 32 identical points: one tree entry per
        // distinct centre, the vehicles sharing it in `shared`.
        let mut order: Vec<usize> = (0..n).filter(|&i| finite(&self.anchors[i])).collect();
        // +0.0 for −0.0: the tree compares with ==, so they are one point.
        let key = |p: &Vec3| [p.x, p.y, p.z].map(|x| if x == 0.0 { 0.0_f64 } else { x }.to_bits());
        order.sort_unstable_by_key(|&i| (key(&self.anchors[i]), i));
        let mut shared: Vec<Vec<u32>> = Vec::new();
        let mut last = None;
        for &i in &order {
            let k = key(&self.anchors[i]);
            if last != Some(k) {
                let p = self.anchors[i];
                tree.add(&[p.x, p.y, p.z], shared.len() as u64);
                shared.push(Vec::new());
                last = Some(k);
            }
            if let Some(s) = shared.last_mut() {
                s.push(i as u32);
            }
        }
        let mut found: Vec<u32> = Vec::new();
        for i in 0..n {
            self.offsets.push(self.partners.len());
            let p = self.anchors[i];
            if !finite(&p) {
                continue;
            }
            found.clear();
            for nb in tree.within_unsorted::<kiddo::SquaredEuclidean>(
                &[p.x, p.y, p.z],
                cutoff * cutoff * (1.0 + 1e-9),
            ) {
                if let Some(s) = shared.get(nb.item as usize) {
                    found.extend(s.iter().copied().filter(|&j| j as usize > i));
                }
            }
            found.sort_unstable();
            self.partners.extend_from_slice(&found);
        }
        self.offsets.push(self.partners.len());
    }

    /// The partners `j > i` of vehicle `i` that may touch it, ascending (every `j > i`
    /// below [`ALL_PAIRS_BELOW`] vehicles).
    pub fn partners(&self, i: usize) -> Partners<'_> {
        if self.n < ALL_PAIRS_BELOW {
            return Partners::All((i + 1)..self.n);
        }
        let range = match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&a), Some(&b)) => a..b,
            _ => 0..0,
        };
        Partners::Listed(self.partners[range].iter())
    }

    /// Rebuilds of the list so far.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }
}

/// The partners of one vehicle (either kind of list, without boxing).
pub enum Partners<'a> {
    All(std::ops::Range<usize>),
    Listed(std::slice::Iter<'a, u32>),
}

impl Iterator for Partners<'_> {
    type Item = usize;

    fn next(&mut self) -> Option<usize> {
        match self {
            Partners::All(r) => r.next(),
            Partners::Listed(it) => it.next().map(|&j| j as usize),
        }
    }
}
