//! The thesis's ch3 planar range scanner: rays in the vehicle's horizontal plane over
//! the frontal field of view α ∈ [θ − α0, θ + α0] around the heading θ.
//!
//! Thesis ch3 §"Execution Layer" (sec:ch3:nav, subs:ch3:exe): "Consider a frontal
//! field of view (FOV) α ∈ [θ−α0, θ+α0] where α0 ≤ π/2 achieved by an onboard sensor
//! such as a LIDAR or a depth camera which can be in a form of a point cloud or a
//! discrete array of distances with certain angular resolution"; the map M(α, t) (0
//! clear, 1 blocked) over that FOV detects trapping. The vehicle is the ch3 unicycle
//! (eq. ch3:model) at constant altitude, θ measured from world +x counterclockwise.
//!
//! Here the scan plane is the sensor frame's x–y plane and bearings β = α − θ are
//! measured from sensor x towards y: mounted with the unicycle's yaw θ (no roll or
//! pitch) the rays lie in the world's horizontal plane at world bearings θ + β. Each ray
//! is cast on its own through the world's ray BVH, with the lidar's range model
//! ([`super::lidar::RangeModel`]: the depth camera's limits and noise).

use aviary_interfaces::math::{Pose, Vec3};

use super::lidar::{check_range_model, RangeModel};
use super::world::World;

/// Planar scanner parameters (`Copy`; validated by [`PlanarScanner::new`]).
///
/// The thesis gives α0 ≤ π/2 and uses [θ − π/2, θ + π/2] for its escape directions
/// (ch3 case III), so α0 defaults to 90°; it gives no angular resolution nor range for
/// the ch3 sensor ("a discrete array of distances with certain angular resolution"), so
/// the defaults are 1° steps (181 rays) and 0.1–5 m, the 5 m being the abstract
/// sensor's default d_sensing ([`AbstractSensorParams`](super::AbstractSensorParams)),
/// above the ch3 escape distance of 3 m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarScannerParams {
    /// Half field of view α0 [deg], finite, in (0, 180]. Default 90 (the thesis's
    /// bound α0 ≤ π/2; wider is an extension, 180 a full circle).
    pub half_fov_deg: f64,
    /// Number of rays, 1..=[`PlanarScannerParams::MAX_RAYS`]. Default 181 (1°).
    pub rays: u32,
    /// Smallest reported range [m], finite, ≥ 0. Default 0.1.
    pub range_min: f64,
    /// Largest reported range [m], finite, > `range_min`. Default 5.
    pub range_max: f64,
    /// Standard deviation of the Gaussian range noise [m], finite, ≥ 0. Default 0.
    pub noise_std: f64,
}

impl PlanarScannerParams {
    /// Most rays accepted (0.01° over a full circle).
    pub const MAX_RAYS: u32 = 36_000;
}

impl Default for PlanarScannerParams {
    /// α0 = 90°, 181 rays, 0.1–5 m, no noise (see [`PlanarScannerParams`]).
    fn default() -> Self {
        Self {
            half_fov_deg: 90.0,
            rays: 181,
            range_min: 0.1,
            range_max: 5.0,
            noise_std: 0.0,
        }
    }
}

/// Why [`PlanarScannerParams::validate`] (and so [`PlanarScanner::new`]) refused the
/// parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanarScannerError {
    /// `rays` is out of range.
    #[error("{field} = {value} is invalid: expected 1..={max}")]
    Count {
        /// `rays`.
        field: &'static str,
        /// The value given.
        value: u32,
        /// The largest accepted.
        max: u32,
    },
    /// A real-valued parameter is NaN, infinite or out of range.
    #[error("{field} = {value} is invalid: expected {expected}")]
    Invalid {
        /// The offending field, e.g. `half_fov_deg`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
}

impl PlanarScannerParams {
    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), PlanarScannerError> {
        if !(1..=Self::MAX_RAYS).contains(&self.rays) {
            return Err(PlanarScannerError::Count {
                field: "rays",
                value: self.rays,
                max: Self::MAX_RAYS,
            });
        }
        let invalid = |field, value, expected| PlanarScannerError::Invalid {
            field,
            value,
            expected,
        };
        if !(self.half_fov_deg > 0.0 && self.half_fov_deg <= 180.0) {
            return Err(invalid(
                "half_fov_deg",
                self.half_fov_deg,
                "finite, in (0, 180] [deg]",
            ));
        }
        check_range_model(self.range_min, self.range_max, self.noise_std)
            .map_err(|(field, value, expected)| invalid(field, value, expected))
    }
}

/// A planar scanner with its ray bearings precomputed; [`PlanarScanner::capture`] takes
/// `&self`.
///
/// Ray k has bearing β_k = −α0 + 2α0·k/(rays − 1) (both FOV edges included; β = 0 for
/// one ray; for α0 = 180° the full circle −π + 2π·k/rays, without repeating ±π) and
/// sensor-frame direction (cos β_k, sin β_k, 0).
#[derive(Clone, Debug)]
pub struct PlanarScanner {
    params: PlanarScannerParams,
    /// β_k [rad], increasing (right to left).
    bearings: Vec<f64>,
    /// Unit directions, sensor frame.
    dirs: Vec<Vec3>,
}

impl PlanarScanner {
    /// Validates `params` and precomputes the ray bearings.
    pub fn new(params: PlanarScannerParams) -> Result<PlanarScanner, PlanarScannerError> {
        params.validate()?;
        let a0 = params.half_fov_deg.to_radians();
        let n = params.rays;
        let bearings: Vec<f64> = if n == 1 {
            vec![0.0]
        } else if params.half_fov_deg == 180.0 {
            let pi = std::f64::consts::PI;
            (0..n)
                .map(|k| -pi + 2.0 * pi * (k as f64 / n as f64))
                .collect()
        } else {
            let last = (n - 1) as f64;
            (0..n).map(|k| -a0 + 2.0 * a0 * (k as f64 / last)).collect()
        };
        let dirs = bearings
            .iter()
            .map(|b| Vec3::new(b.cos(), b.sin(), 0.0))
            .collect();
        Ok(PlanarScanner {
            params,
            bearings,
            dirs,
        })
    }

    /// The parameters the scanner was built with.
    pub fn params(&self) -> &PlanarScannerParams {
        &self.params
    }

    /// Ray bearings β_k [rad] from sensor x towards y, increasing (`rays` of them).
    pub fn bearings(&self) -> &[f64] {
        &self.bearings
    }

    /// Unit ray directions, sensor frame, in bearing order.
    pub fn ray_dirs(&self) -> &[Vec3] {
        &self.dirs
    }

    /// `rays`: the most points one [`PlanarScanner::capture`] appends.
    pub fn max_points(&self) -> usize {
        self.dirs.len()
    }

    /// Casts every ray from `sensor_pose` (sensor → world) and appends the hit points, in
    /// the SENSOR frame [m] (z = 0), to `out`, in bearing order.
    ///
    /// As the depth camera and the lidar: N(0, noise_std²) range noise drawn from `rng`
    /// once per hit in that order; a point is kept when its noisy range lies in
    /// [range_min, range_max]; misses and rays starting inside a solid give no point.
    pub fn capture(
        &self,
        world: &World,
        sensor_pose: &Pose,
        rng: &mut impl rand::Rng,
        out: &mut Vec<[f32; 3]>,
    ) {
        let p = &self.params;
        let model = RangeModel {
            range_min: p.range_min,
            range_max: p.range_max,
            noise_std: p.noise_std,
        };
        let rot = sensor_pose.rotation.to_rotation_matrix();
        let origin = sensor_pose.translation.vector;
        out.reserve(self.dirs.len());
        let mut hint = None;
        for d in &self.dirs {
            model.cast(world, origin, &rot, d, &mut hint, rng, out);
        }
    }
}
