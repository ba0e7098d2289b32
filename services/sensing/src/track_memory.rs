//! The world-frame point memory of one tracked obstacle of the ch. 4 perception
//! (`ellipsoid_perception`, step 3): every point of the obstacle seen so far, one per
//! voxel, which the track is fitted to and associated by.

use std::collections::{BTreeMap, HashMap};

use aviary_interfaces::math::Vec3;

/// The voxel of edge `size` holding `p`. `as` saturates: far-out coordinates merge into
/// edge voxels, never panic.
fn voxel_of(p: &Vec3, size: f64) -> [i64; 3] {
    [0, 1, 2].map(|i| (p[i] / size).floor() as i64)
}

/// A track's world-frame point memory: one point (the latest) per voxel of edge
/// `voxel_size`, with its stamp, and how many voxels each coarse cell of edge
/// `match_distance` holds (a voxel counts in the cell of its centre), for the
/// association test. A `BTreeMap` keeps the fit's point order, hence the fit,
/// reproducible.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct PointMemory {
    voxels: BTreeMap<[i64; 3], (Vec3, f64)>,
    coarse: HashMap<[i64; 3], u32>,
}

impl PointMemory {
    fn coarse_of(key: &[i64; 3], voxel: f64, coarse: f64) -> [i64; 3] {
        let centre = Vec3::from_fn(|i, _| (key[i] as f64 + 0.5) * voxel);
        voxel_of(&centre, coarse)
    }

    pub(crate) fn insert(&mut self, p: Vec3, stamp: f64, voxel: f64, coarse: f64) {
        let key = voxel_of(&p, voxel);
        if self.voxels.insert(key, (p, stamp)).is_none() {
            *self
                .coarse
                .entry(Self::coarse_of(&key, voxel, coarse))
                .or_insert(0) += 1;
        }
    }

    /// Is a coarse cell at or next to `p`'s occupied? (Some remembered point within
    /// ≈ 1–3.5 coarse edges of `p`.)
    pub(crate) fn near(&self, p: &Vec3, coarse: f64) -> bool {
        let c = voxel_of(p, coarse);
        (-1..=1).any(|i| {
            (-1..=1).any(|j| {
                (-1..=1).any(|k| {
                    self.coarse.contains_key(&[
                        c[0].saturating_add(i),
                        c[1].saturating_add(j),
                        c[2].saturating_add(k),
                    ])
                })
            })
        })
    }

    fn rebuild_coarse(&mut self, voxel: f64, coarse: f64) {
        self.coarse.clear();
        for key in self.voxels.keys() {
            *self
                .coarse
                .entry(Self::coarse_of(key, voxel, coarse))
                .or_insert(0) += 1;
        }
    }

    /// Takes `other`'s voxels (the newer point where both hold one).
    pub(crate) fn merge(&mut self, other: PointMemory, voxel: f64, coarse: f64) {
        for (key, v) in other.voxels {
            match self.voxels.get(&key) {
                Some(mine) if mine.1 >= v.1 => {}
                _ => {
                    self.voxels.insert(key, v);
                }
            }
        }
        self.rebuild_coarse(voxel, coarse);
    }

    /// Forgets the oldest voxels beyond `max` (ties: the later in voxel order go).
    pub(crate) fn cap(&mut self, max: usize, voxel: f64, coarse: f64) {
        if self.voxels.len() <= max {
            return;
        }
        let mut by_age: Vec<([i64; 3], f64)> = self.voxels.iter().map(|(k, v)| (*k, v.1)).collect();
        by_age.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        for (key, _) in &by_age[max..] {
            self.voxels.remove(key);
        }
        self.rebuild_coarse(voxel, coarse);
    }

    /// At most `max` of the points, evenly strided in voxel order.
    pub(crate) fn fit_points(&self, max: usize) -> Vec<Vec3> {
        let stride = self.voxels.len().div_ceil(max.max(1)).max(1);
        self.voxels.values().step_by(stride).map(|v| v.0).collect()
    }

    pub(crate) fn len(&self) -> usize {
        self.voxels.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_memory_keeps_one_point_per_voxel_caps_oldest_and_tests_nearness() {
        let mut m = PointMemory::default();
        m.insert(Vec3::new(0.01, 0.01, 0.01), 0.0, 0.05, 0.5);
        m.insert(Vec3::new(0.02, 0.02, 0.02), 1.0, 0.05, 0.5);
        assert_eq!(m.len(), 1, "same voxel: the latest point");
        assert_eq!(m.fit_points(10), vec![Vec3::new(0.02, 0.02, 0.02)]);
        m.insert(Vec3::new(3.0, 0.0, 0.0), 2.0, 0.05, 0.5);
        assert!(m.near(&Vec3::new(0.6, 0.0, 0.0), 0.5), "neighbouring cell");
        assert!(!m.near(&Vec3::new(1.6, 0.0, 0.0), 0.5));
        m.cap(1, 0.05, 0.5);
        assert_eq!(
            m.fit_points(10),
            vec![Vec3::new(3.0, 0.0, 0.0)],
            "newest kept"
        );
        assert!(
            !m.near(&Vec3::new(0.0, 0.0, 0.0), 0.5),
            "coarse cells rebuilt"
        );
        let mut other = PointMemory::default();
        other.insert(Vec3::new(-1.0, 0.0, 0.0), 3.0, 0.05, 0.5);
        m.merge(other, 0.05, 0.5);
        assert_eq!(m.len(), 2);
        assert!(m.near(&Vec3::new(-1.2, 0.0, 0.0), 0.5));
    }
}
