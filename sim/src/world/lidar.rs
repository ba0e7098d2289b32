//! A spinning multi-beam lidar: `channels` beams fanned in elevation, swept over 360° of
//! azimuth in `horizontal_samples` steps, producing a point cloud in the sensor frame.
//!
//! Each ray is cast on its own through the world's ray BVH ([`World::cast_ray`]'s path,
//! with the previous ray's obstacle tested first). The depth camera's object-order
//! renderer does not apply: it culls by the pinhole projection of a pixel grid, and a
//! lidar's rays lie on a sphere at equal angular steps.
//!
//! The range model (limits, Gaussian range noise, no point for a miss) is the depth
//! camera's; [`RangeModel`] holds it for both ray-cast range sensors here (this lidar
//! and the [`PlanarScanner`](super::PlanarScanner)).

use aviary_interfaces::math::{Pose, Rot3, Vec3};
use rand_distr::StandardNormal;

use super::ray::PreparedRay;
use super::world::World;

/// Spinning lidar parameters (`Copy`; validated by [`Lidar::new`]).
///
/// Sensor frame: x forward (azimuth 0), y left (azimuth +90°), z up (elevation +90°).
///
/// The defaults are a Velodyne VLP-16 ("Puck"), from its datasheet / user manual
/// (63-9243 Rev. D): 16 channels at +15° … −15° in 2° steps, 360° horizontal field of
/// view at 0.1°–0.4° azimuth resolution (5–20 Hz), range up to 100 m, ±3 cm typical
/// accuracy. Departures: 1° azimuth steps (360 samples, 5 760 rays per sweep, a tenth
/// of the 0.1° mode), and `range_max` 30 m rather than 100 m: the simulated worlds are
/// tens of metres across (the thesis's ch6 d_sensing is 10–30 m), the 100 m figure is
/// for bright targets, and a shorter range keeps far clutter out of the cloud. Noise
/// defaults to 0 (exact) like the depth camera; ~0.03 m matches the datasheet accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LidarParams {
    /// Beams in elevation, 1..=[`LidarParams::MAX_CHANNELS`]. Default 16.
    pub channels: u32,
    /// Azimuth steps over 360°, 1..=[`LidarParams::MAX_HORIZONTAL_SAMPLES`]. Default
    /// 360 (1°).
    pub horizontal_samples: u32,
    /// Elevation of the lowest beam [deg], finite, in [−90, 90]. Default −15.
    pub v_fov_min_deg: f64,
    /// Elevation of the highest beam [deg], finite, in [`v_fov_min_deg`, 90] (strictly
    /// above it when `channels` ≥ 2). Default 15.
    ///
    /// [`v_fov_min_deg`]: LidarParams::v_fov_min_deg
    pub v_fov_max_deg: f64,
    /// Smallest reported range [m], finite, ≥ 0. Default 0.1.
    pub range_min: f64,
    /// Largest reported range [m] (distance along the ray), finite, > `range_min`.
    /// Default 30.
    pub range_max: f64,
    /// Standard deviation of the Gaussian range noise [m], finite, ≥ 0. Default 0.
    pub noise_std: f64,
}

impl LidarParams {
    /// Most beams accepted (the largest spinning lidars have 128).
    pub const MAX_CHANNELS: u32 = 256;
    /// Most azimuth steps accepted (0.01°).
    pub const MAX_HORIZONTAL_SAMPLES: u32 = 36_000;
}

impl Default for LidarParams {
    /// A VLP-16 at 1° azimuth steps, 0.1–30 m, no noise (see [`LidarParams`]).
    fn default() -> Self {
        Self {
            channels: 16,
            horizontal_samples: 360,
            v_fov_min_deg: -15.0,
            v_fov_max_deg: 15.0,
            range_min: 0.1,
            range_max: 30.0,
            noise_std: 0.0,
        }
    }
}

/// Why [`LidarParams::validate`] (and so [`Lidar::new`]) refused the parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LidarError {
    /// `channels` or `horizontal_samples` is out of range.
    #[error("{field} = {value} is invalid: expected 1..={max}")]
    Count {
        /// `channels` or `horizontal_samples`.
        field: &'static str,
        /// The value given.
        value: u32,
        /// The largest accepted.
        max: u32,
    },
    /// A real-valued parameter is NaN, infinite or out of range.
    #[error("{field} = {value} is invalid: expected {expected}")]
    Invalid {
        /// The offending field, e.g. `v_fov_min_deg`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
}

impl LidarParams {
    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), LidarError> {
        for (field, value, max) in [
            ("channels", self.channels, Self::MAX_CHANNELS),
            (
                "horizontal_samples",
                self.horizontal_samples,
                Self::MAX_HORIZONTAL_SAMPLES,
            ),
        ] {
            if !(1..=max).contains(&value) {
                return Err(LidarError::Count { field, value, max });
            }
        }
        let invalid = |field, value, expected| LidarError::Invalid {
            field,
            value,
            expected,
        };
        let (lo, hi) = (self.v_fov_min_deg, self.v_fov_max_deg);
        if !(-90.0..=90.0).contains(&lo) {
            return Err(invalid("v_fov_min_deg", lo, "finite, in [−90, 90] [deg]"));
        }
        if !(hi <= 90.0 && (hi > lo || (hi == lo && self.channels == 1))) {
            return Err(invalid(
                "v_fov_max_deg",
                hi,
                "finite, ≤ 90 [deg], > v_fov_min_deg (= allowed for 1 channel)",
            ));
        }
        check_range_model(self.range_min, self.range_max, self.noise_std)
            .map_err(|(field, value, expected)| invalid(field, value, expected))
    }
}

/// A spinning lidar with its beam angles precomputed; [`Lidar::capture`] takes `&self`.
///
/// Beam c (0 = lowest) has elevation ε_c = min + (max − min)·c/(channels − 1) (the
/// middle of the range for one channel); azimuth step k has φ_k = 2π·k/H, counter-
/// clockwise from x. The ray of (c, k) has sensor-frame direction
/// (cos ε_c cos φ_k, cos ε_c sin φ_k, sin ε_c).
#[derive(Clone, Debug)]
pub struct Lidar {
    params: LidarParams,
    /// Beam elevations ε_c [rad], lowest first.
    elevations: Vec<f64>,
    /// Azimuths φ_k [rad], from 0 counterclockwise.
    azimuths: Vec<f64>,
    /// (cos, sin) of each elevation.
    elevation_cs: Vec<(f64, f64)>,
    /// (cos, sin) of each azimuth.
    azimuth_cs: Vec<(f64, f64)>,
}

impl Lidar {
    /// Validates `params` and precomputes the beam angles.
    pub fn new(params: LidarParams) -> Result<Lidar, LidarError> {
        params.validate()?;
        let (lo, hi) = (
            params.v_fov_min_deg.to_radians(),
            params.v_fov_max_deg.to_radians(),
        );
        let elevations: Vec<f64> = if params.channels == 1 {
            vec![0.5 * (lo + hi)]
        } else {
            let last = (params.channels - 1) as f64;
            (0..params.channels)
                .map(|c| lo + (hi - lo) * (c as f64 / last))
                .collect()
        };
        let h = params.horizontal_samples as f64;
        let azimuths: Vec<f64> = (0..params.horizontal_samples)
            .map(|k| std::f64::consts::TAU * (k as f64 / h))
            .collect();
        let cs = |a: &f64| (a.cos(), a.sin());
        Ok(Lidar {
            params,
            elevation_cs: elevations.iter().map(cs).collect(),
            azimuth_cs: azimuths.iter().map(cs).collect(),
            elevations,
            azimuths,
        })
    }

    /// The parameters the lidar was built with.
    pub fn params(&self) -> &LidarParams {
        &self.params
    }

    /// Beam elevations [rad], lowest first (`channels` of them).
    pub fn elevations(&self) -> &[f64] {
        &self.elevations
    }

    /// Azimuth steps [rad], from 0 (sensor x) counterclockwise (`horizontal_samples`).
    pub fn azimuths(&self) -> &[f64] {
        &self.azimuths
    }

    /// Rays per sweep, `channels × horizontal_samples`: the most points one
    /// [`Lidar::capture`] appends.
    pub fn max_points(&self) -> usize {
        self.elevations.len() * self.azimuths.len()
    }

    /// Casts one sweep from `sensor_pose` (sensor → world) and appends the hit points, in
    /// the SENSOR frame [m], to `out`: ring by ring, lowest beam first, each ring from
    /// azimuth 0 counterclockwise.
    ///
    /// As the depth camera: the range gets N(0, noise_std²) noise, drawn from `rng` once
    /// per hit in that order (a seeded `rng` makes the sweep reproducible); a point is
    /// kept when its noisy range lies in [range_min, range_max]; misses and rays
    /// starting inside a solid (range 0) produce no point.
    pub fn capture(
        &self,
        world: &World,
        sensor_pose: &Pose,
        rng: &mut impl rand::Rng,
        out: &mut Vec<[f32; 3]>,
    ) {
        let model = RangeModel::of(&self.params);
        let rot = sensor_pose.rotation.to_rotation_matrix();
        let origin = sensor_pose.translation.vector;
        out.reserve(self.max_points());
        let mut hint = None;
        for &(ce, se) in &self.elevation_cs {
            for &(ca, sa) in &self.azimuth_cs {
                let d = Vec3::new(ce * ca, ce * sa, se);
                model.cast(world, origin, &rot, &d, &mut hint, rng, out);
            }
        }
    }
}

/// Range limits and noise of a ray-cast range sensor: how a hit becomes a point (the
/// depth camera's model), shared by [`Lidar`] and the planar scanner.
#[derive(Clone, Copy, Debug)]
pub(super) struct RangeModel {
    /// [m], ≥ 0.
    pub range_min: f64,
    /// [m], > `range_min`.
    pub range_max: f64,
    /// [m], ≥ 0.
    pub noise_std: f64,
}

impl RangeModel {
    fn of(p: &LidarParams) -> RangeModel {
        RangeModel {
            range_min: p.range_min,
            range_max: p.range_max,
            noise_std: p.noise_std,
        }
    }

    /// Casts the ray of unit sensor-frame direction `d` from `origin` [m], world, with
    /// sensor → world rotation `rot`, through `world`'s ray BVH (obstacle `hint` first,
    /// updated to the obstacle hit), and appends its point, sensor frame, to `out` when
    /// it hits at a range > 0 whose noisy value lies in [range_min, range_max].
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn cast(
        &self,
        world: &World,
        origin: Vec3,
        rot: &Rot3,
        d: &Vec3,
        hint: &mut Option<u32>,
        rng: &mut impl rand::Rng,
        out: &mut Vec<[f32; 3]>,
    ) {
        let ray = PreparedRay::new(origin, rot * d);
        let Some((obstacle, t)) = world.cast_prepared(&ray, self.range_max, *hint) else {
            return;
        };
        *hint = Some(obstacle);
        if t <= 0.0 {
            return; // the sensor is inside a solid
        }
        let range = if self.noise_std > 0.0 {
            t + self.noise_std * rng.sample::<f64, _>(StandardNormal)
        } else {
            t
        };
        if range >= self.range_min && range <= self.range_max {
            let q = d * range;
            out.push([q.x as f32, q.y as f32, q.z as f32]);
        }
    }
}

/// Checks the range-model fields shared by the range sensors: `Err((field, value,
/// expected))` for the first bad one.
pub(super) fn check_range_model(
    range_min: f64,
    range_max: f64,
    noise_std: f64,
) -> Result<(), (&'static str, f64, &'static str)> {
    if !(range_min.is_finite() && range_min >= 0.0) {
        return Err(("range_min", range_min, "finite, ≥ 0 [m]"));
    }
    if !(range_max.is_finite() && range_max > range_min) {
        return Err(("range_max", range_max, "finite, > range_min [m]"));
    }
    if !(noise_std.is_finite() && noise_std >= 0.0) {
        return Err(("noise_std", noise_std, "finite, ≥ 0 [m]"));
    }
    Ok(())
}
