//! Short-term world-frame memory of obstacle points.
//!
//! The depth camera (87° × 58° field of view, along the body x axis, yaw held at 0 in the
//! thesis experiments) loses the obstacle as soon as the vehicle flies *around* it, while
//! the avoidance law (eq. `equ:ch5:navigationLaw3D`) needs `d` during the whole
//! manoeuvre. The memory keeps seen points in the world frame, one per voxel (the most
//! recent), and forgets a voxel when it is older than `horizon` or farther than `radius`
//! from the vehicle. It assumes a static world: it does not clear voxels that are in view
//! but no longer hit (no free-space ray casting), so a moved obstacle leaves a ghost for
//! at most `horizon`.

use std::collections::BTreeMap;

use aviary_interfaces::math::Vec3;

/// Memory parameters. `Copy`; checked by `SensingParams::validate`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryParams {
    /// Voxel edge [m]; one point is kept per voxel. Default 0.05 m (d errs by ≤ ~the voxel
    /// edge for remembered points; the current cloud is used at full resolution).
    pub voxel_size: f64,
    /// Forget points older than this [s]. 0 disables the memory. Default 8 s: going half
    /// around a 0.5 m sphere at d₀ = 0.5 m and 0.5 m/s takes ≈ 6 s.
    pub horizon: f64,
    /// Forget points farther than this from the vehicle [m]. Default 4 m (> C + the
    /// obstacle sizes of the ch. 5 scenarios).
    pub radius: f64,
}

impl Default for MemoryParams {
    fn default() -> Self {
        Self {
            voxel_size: 0.05,
            horizon: 8.0,
            radius: 4.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Voxel {
    point: Vec3,
    stamp: f64,
}

/// Voxel-downsampled obstacle points with their last-seen stamps. A `BTreeMap` keeps the
/// iteration order, hence the nearest-point tie-break, reproducible.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObstacleMemory {
    voxels: BTreeMap<[i64; 3], Voxel>,
}

impl ObstacleMemory {
    /// An empty memory.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores world points [m] seen at `stamp` [s]; no-op when the memory is disabled.
    pub fn insert(&mut self, points: &[Vec3], stamp: f64, params: &MemoryParams) {
        if params.horizon <= 0.0 {
            return;
        }
        for p in points {
            // `as` saturates: far-out coordinates merge into edge voxels, never panic.
            let key = [0, 1, 2].map(|i| (p[i] / params.voxel_size).floor() as i64);
            self.voxels.insert(key, Voxel { point: *p, stamp });
        }
    }

    /// Forgets points older than `horizon` at time `now` [s], stamped after `now` (time went
    /// backwards: a reset or replay), or farther than `radius` from `position` [m].
    pub fn forget(&mut self, now: f64, position: &Vec3, params: &MemoryParams) {
        let r2 = params.radius * params.radius;
        self.voxels.retain(|_, v| {
            let age = now - v.stamp;
            age >= 0.0 && age <= params.horizon && (v.point - position).norm_squared() <= r2
        });
    }

    /// Remembered points [m], world frame.
    pub fn points(&self) -> impl Iterator<Item = &Vec3> {
        self.voxels.values().map(|v| &v.point)
    }

    /// Number of remembered points (occupied voxels).
    pub fn len(&self) -> usize {
        self.voxels.len()
    }

    /// No point remembered.
    pub fn is_empty(&self) -> bool {
        self.voxels.is_empty()
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.voxels.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsamples_ages_and_bounds() {
        let params = MemoryParams::default();
        let mut m = ObstacleMemory::new();
        m.insert(
            &[
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.01, 0.01, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
            ],
            0.0,
            &params,
        );
        assert_eq!(m.len(), 2);
        m.forget(1.0, &Vec3::zeros(), &params);
        assert_eq!(m.len(), 2);
        m.forget(1.0, &Vec3::new(-2.5, 0.0, 0.0), &params);
        assert_eq!(m.len(), 1, "the point 4.5 m away is forgotten");
        m.forget(8.5, &Vec3::zeros(), &params);
        assert!(m.is_empty(), "older than the horizon");
    }
}
