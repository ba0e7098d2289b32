//! The `[sensing]` table of a `kind = "ellipsoids"` scenario: the thesis chapter-4
//! perception (obstacles as fitted ellipsoids, `d_i`, `ḋ_i`, `T_i`, `Γ`), one set of
//! defaults and one validator ([`EllipsoidsConfig::check`], which `aviary check` runs
//! through [`crate::pipelines`]).
//!
//! ```toml
//! [sensing]
//! kind = "ellipsoids"
//! tangent = "random"   # T_i: "optimal" (eq. equ:ch4:optProblem) or "random"
//! seed = 7
//! memory_s = 8.0
//! ```
//!
//! Defaults are those of [`EllipsoidPerceptionParams::default`] (each justified on its
//! field there) and, for the point range, of [`SensingParams::default`]; every number is
//! bounded (finite, and within a range stated on its field), so nothing a scenario says
//! can make the pipeline allocate without bound or divide by zero.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use aviary_interfaces::scenario::FieldError;

use crate::distance_rate::DistanceRateParams;
use crate::ellipsoid_fit::{EllipsoidFitParams, MIN_FIT_POINTS};
use crate::ellipsoid_perception::{EllipsoidPerceptionParams, TangentMode};
use crate::obstacle_clusters::ClusterParams;
use crate::sensing_params::SensingParams;

/// Largest `min_cluster_points` [-]: more than a 640 × 480 depth frame holds three times.
pub const MAX_CLUSTER_POINTS: usize = 1_000_000;

/// How `T_i` is chosen (scenario key `tangent`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum TangentChoice {
    /// The tangent from the vehicle to the fitted ellipsoid of smallest angle to the
    /// heading `a(τ)`: the solution of eq. `equ:ch4:optProblem` with
    /// `f(σ) = −T_i·a(τ)/(‖T_i‖‖a(τ)‖)` (remark `rem:Ti`, used in the thesis's
    /// multi-obstacle simulations).
    #[default]
    Optimal,
    /// A uniformly random tangent, drawn once per obstacle when it first becomes the
    /// nearest, then kept (re-projected on the tangent cone each frame); the thesis's
    /// single-obstacle figure `fig:ch4:simSingle` uses "random choices of `T_i`".
    Random,
}

impl From<TangentChoice> for TangentMode {
    fn from(t: TangentChoice) -> Self {
        match t {
            TangentChoice::Optimal => TangentMode::Optimal,
            TangentChoice::Random => TangentMode::Random,
        }
    }
}

/// The `ellipsoids` pipeline's parameters (scenario keys = field names). Validate with
/// [`EllipsoidsConfig::check`]; [`EllipsoidsConfig::to_params`] gives the library's
/// [`EllipsoidPerceptionParams`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct EllipsoidsConfig {
    /// `T_i` of eq. `equ:ch4:Pav`: `"optimal"` (eq. `equ:ch4:optProblem`, the smallest
    /// angle to `a(τ)`) or `"random"` (drawn once per obstacle, then kept). Default
    /// `"optimal"`, the choice of remark `rem:Ti`.
    pub tangent: TangentChoice,
    /// Seed of the random-`T_i` generator [-] (only used by `tangent = "random"`).
    /// Vehicle 0 uses it as is; vehicle `v` uses `seed + v·0x9E3779B97F4A7C15` (wrapping),
    /// so vehicles draw independently and a run is reproducible. Default 0.
    pub seed: u64,
    /// A tracked obstacle not re-observed for longer than this is forgotten [s], in
    /// [0, 3600]. Default 8 s: the chapter-5 point memory's horizon (the camera loses an
    /// obstacle while the vehicle flies round it).
    pub memory_s: f64,
    /// A cluster point is near a track when inside its ellipsoid grown by this, or
    /// within ≈ 1–3.5 × this of one of the track's remembered points [m], in (0, 100].
    /// Default 0.5 m: a partial-view fit errs by ≈ 0.2–0.3 m, while Assumption
    /// `assmp:2` keeps obstacles metres apart.
    pub match_distance: f64,
    /// A cluster with at least this fraction of its points near a track is the same
    /// obstacle (same id) [-], in (0, 1]. Default 0.5.
    pub match_overlap: f64,
    /// Points at most this far apart belong to one obstacle [m], in (0, 10]; obstacles
    /// closer than this merge into one bounding ellipsoid (the thesis's "bounding
    /// object" that keeps Assumption `assmp:2`). Default 0.2 m (a 160-px, 87° frame
    /// samples a surface every ≈ 7.6 cm at the 8 m `max_range`).
    pub link_distance: f64,
    /// Clusters with fewer points are noise and not fitted [-], in [9, 1000000]. Default
    /// 9: the nine degrees of freedom of an ellipsoid (eq. `equ:ch4:ellipsoid` in a free
    /// frame).
    pub min_cluster_points: usize,
    /// Points closer to the sensor are dropped [m], in [0, `max_range`). Default 0.1 m
    /// (the chapter-5 pipeline's value: closer returns are noise or the vehicle itself).
    pub min_range: f64,
    /// Points farther from the sensor are dropped [m], in (`min_range`, 1000]. Default
    /// 8 m (the chapter-5 pipeline's value; depth noise grows with the range squared).
    /// Unlike the chapter-5 pipeline it is not clipped to the camera's `range_max`: the
    /// sensors already clip their own points.
    pub max_range: f64,
    /// A least-squares fit whose longest semi-axis exceeds this many times the points'
    /// extent is replaced by the minimum-volume bound [-], in [1, 1000]. Default 4 (the
    /// thesis's 5 × 7 × 2 m obstacle seen from `C = 2.5 m` needs ≈ 2; a wall far more).
    pub max_axis_to_extent: f64,
    /// A least-squares fit that must be scaled by more than this to enclose the points
    /// is replaced by the minimum-volume bound [-], in [1, 100]. Default 1.25.
    pub max_inflation: f64,
    /// Scale an accepted fit until it encloses every seen point (a bounding shape, as
    /// remark `rem:Ti` asks). Default true.
    pub enclose_points: bool,
    /// Time constant of the first-order filter on `ḋ_i` [s], in [0, 10]; 0 = raw finite
    /// differences. Default 0.05 s (≈ 1.5 frames at 30 Hz).
    pub rate_time_constant_s: f64,
    /// Longest gap between clouds that `ḋ_i` differences across [s], in (0, 60]; longer
    /// restarts from the kinematic rate. Default 0.5 s.
    pub rate_max_gap_s: f64,
    /// Largest plausible `|ḋ_i|` [m/s], in (0, 1000]; a larger raw difference (the
    /// nearest surface jumped) restarts from the kinematic rate. Default 5 m/s.
    pub rate_max: f64,
    /// Voxel edge of each track's world-frame point memory [m], in [0.005, 10]; a track
    /// is fitted to all of its obstacle's points seen so far, one per voxel. Default
    /// 0.05 m (the chapter-5 memory's voxel).
    pub voxel_size: f64,
    /// Most remembered points per track [-], in [9, 1000000]; the oldest go first.
    /// Default 100 000 (≈ 250 m² of surface at 5 cm).
    pub max_track_points: usize,
    /// Most remembered points one fit uses (evenly strided) [-], in [9, 1000000].
    /// Default 4096.
    pub max_fit_points: usize,
}

impl Default for EllipsoidsConfig {
    fn default() -> Self {
        let p = EllipsoidPerceptionParams::default();
        let s = SensingParams::default();
        Self {
            tangent: match p.tangent {
                TangentMode::Random => TangentChoice::Random,
                _ => TangentChoice::Optimal,
            },
            seed: p.seed,
            memory_s: p.memory_s,
            match_distance: p.match_distance,
            match_overlap: p.match_overlap,
            link_distance: p.cluster.link_distance,
            min_cluster_points: p.cluster.min_points.max(MIN_FIT_POINTS),
            min_range: s.min_range,
            max_range: s.max_range,
            max_axis_to_extent: p.fit.max_axis_to_extent,
            max_inflation: p.fit.max_inflation,
            enclose_points: p.fit.enclose_points,
            rate_time_constant_s: p.rate.time_constant,
            rate_max_gap_s: p.rate.max_gap,
            rate_max: p.rate.max_rate,
            voxel_size: p.voxel_size,
            max_track_points: p.max_track_points,
            max_fit_points: p.max_fit_points,
        }
    }
}

/// `Ok` when `value` is finite and `ok`, else the error naming `field`.
fn bound(field: &str, value: f64, ok: bool, requirement: &str) -> Result<(), FieldError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("{value}: must be {requirement}"),
        ))
    }
}

impl EllipsoidsConfig {
    /// Checks every field against the range on its doc; the error names the first
    /// offending one under its scenario key (`memory_s`, `max_range`, …).
    pub fn check(&self) -> Result<(), FieldError> {
        bound(
            "memory_s",
            self.memory_s,
            (0.0..=3600.0).contains(&self.memory_s),
            "in [0, 3600] s",
        )?;
        bound(
            "match_distance",
            self.match_distance,
            self.match_distance > 0.0 && self.match_distance <= 100.0,
            "in (0, 100] m",
        )?;
        bound(
            "match_overlap",
            self.match_overlap,
            self.match_overlap > 0.0 && self.match_overlap <= 1.0,
            "in (0, 1]",
        )?;
        bound(
            "link_distance",
            self.link_distance,
            self.link_distance > 0.0 && self.link_distance <= 10.0,
            "in (0, 10] m",
        )?;
        if !(MIN_FIT_POINTS..=MAX_CLUSTER_POINTS).contains(&self.min_cluster_points) {
            return Err(FieldError::new(
                "min_cluster_points",
                format!(
                    "{}: must be in [{MIN_FIT_POINTS}, {MAX_CLUSTER_POINTS}] (an ellipsoid \
                     needs {MIN_FIT_POINTS} points)",
                    self.min_cluster_points
                ),
            ));
        }
        bound(
            "min_range",
            self.min_range,
            self.min_range >= 0.0,
            "finite and >= 0 m",
        )?;
        bound(
            "max_range",
            self.max_range,
            self.max_range > self.min_range && self.max_range <= 1000.0,
            "in (min_range, 1000] m",
        )?;
        bound(
            "max_axis_to_extent",
            self.max_axis_to_extent,
            (1.0..=1000.0).contains(&self.max_axis_to_extent),
            "in [1, 1000]",
        )?;
        bound(
            "max_inflation",
            self.max_inflation,
            (1.0..=100.0).contains(&self.max_inflation),
            "in [1, 100]",
        )?;
        bound(
            "rate_time_constant_s",
            self.rate_time_constant_s,
            (0.0..=10.0).contains(&self.rate_time_constant_s),
            "in [0, 10] s",
        )?;
        bound(
            "rate_max_gap_s",
            self.rate_max_gap_s,
            self.rate_max_gap_s > 0.0 && self.rate_max_gap_s <= 60.0,
            "in (0, 60] s",
        )?;
        bound(
            "rate_max",
            self.rate_max,
            self.rate_max > 0.0 && self.rate_max <= 1000.0,
            "in (0, 1000] m/s",
        )?;
        bound(
            "voxel_size",
            self.voxel_size,
            (0.005..=10.0).contains(&self.voxel_size),
            "in [0.005, 10] m",
        )?;
        for (field, n) in [
            ("max_track_points", self.max_track_points),
            ("max_fit_points", self.max_fit_points),
        ] {
            if !(MIN_FIT_POINTS..=MAX_CLUSTER_POINTS).contains(&n) {
                return Err(FieldError::new(
                    field,
                    format!("{n}: must be in [{MIN_FIT_POINTS}, {MAX_CLUSTER_POINTS}]"),
                ));
            }
        }
        // The library's own validation, as a backstop (the ranges above imply it).
        self.to_params(0)
            .validate()
            .map_err(|e| FieldError::new("", e.to_string()))
    }

    /// The library parameters of vehicle `vehicle` (its seed: see
    /// [`EllipsoidsConfig::seed`]). Meaningful after [`EllipsoidsConfig::check`].
    pub fn to_params(&self, vehicle: u32) -> EllipsoidPerceptionParams {
        EllipsoidPerceptionParams {
            cluster: ClusterParams {
                link_distance: self.link_distance,
                min_points: self.min_cluster_points,
            },
            fit: EllipsoidFitParams {
                max_axis_to_extent: self.max_axis_to_extent,
                max_inflation: self.max_inflation,
                enclose_points: self.enclose_points,
            },
            tangent: self.tangent.into(),
            seed: vehicle_seed(self.seed, vehicle),
            memory_s: self.memory_s,
            match_distance: self.match_distance,
            match_overlap: self.match_overlap,
            rate: DistanceRateParams {
                time_constant: self.rate_time_constant_s,
                max_gap: self.rate_max_gap_s,
                max_rate: self.rate_max,
            },
            voxel_size: self.voxel_size,
            max_track_points: self.max_track_points,
            max_fit_points: self.max_fit_points,
        }
    }
}

/// The seed of vehicle `v`: `seed` for vehicle 0, then steps of the 64-bit golden ratio
/// (the SplitMix64 increment), so no two vehicles of a run share a generator.
pub fn vehicle_seed(seed: u64, vehicle: u32) -> u64 {
    seed.wrapping_add(u64::from(vehicle).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_library_defaults_and_valid() {
        let c = EllipsoidsConfig::default();
        assert_eq!(c.check(), Ok(()));
        assert_eq!(c.to_params(0), EllipsoidPerceptionParams::default());
    }

    #[test]
    fn errors_name_the_field() {
        let cases = [
            (
                "memory_s",
                EllipsoidsConfig {
                    memory_s: -1.0,
                    ..Default::default()
                },
            ),
            (
                "max_range",
                EllipsoidsConfig {
                    max_range: 0.05,
                    ..Default::default()
                },
            ),
            (
                "min_cluster_points",
                EllipsoidsConfig {
                    min_cluster_points: 3,
                    ..Default::default()
                },
            ),
            (
                "rate_max",
                EllipsoidsConfig {
                    rate_max: f64::NAN,
                    ..Default::default()
                },
            ),
        ];
        for (field, c) in cases {
            assert_eq!(c.check().map_err(|e| e.field), Err(field.to_string()));
        }
    }

    #[test]
    fn vehicle_zero_keeps_the_seed() {
        assert_eq!(vehicle_seed(42, 0), 42);
        assert_ne!(vehicle_seed(42, 1), vehicle_seed(43, 0));
    }
}
