//! The thesis chapter-4 perception, from a world-frame point set to what the 3-D
//! avoidance law (eq. `equ:ch4:navigationLaw3D`) needs: the nearest obstacle's
//! distance `d_i`, its rate `ḋ_i`, the tangent `T_i` that spans the plane of avoidance
//! with `a(τ)` (eq. `equ:ch4:Pav`) and the sign test of `Γ`.
//!
//! # Pipeline (one [`EllipsoidPerception::perceive`] call)
//!
//! 1. **Cluster** the finite points into obstacles ([`cluster_points`]; obstacles
//!    closer than `link_distance` merge, the thesis's "bounding object" that keeps
//!    Assumption `assmp:2`).
//! 2. **Associate** each cluster with the tracked obstacles, so ids are stable across
//!    frames: a cluster is linked to a track when at least
//!    [`EllipsoidPerceptionParams::match_overlap`] of its points (≤ 256 evenly strided
//!    ones) lie near the track, i.e. inside its ellipsoid with every semi-axis grown by
//!    [`EllipsoidPerceptionParams::match_distance`], *or* next to its remembered points
//!    (a remembered point in the same or a neighbouring cell of edge `match_distance`,
//!    so within ≈ 1–3.5 × `match_distance`). The links make groups (connected
//!    components of clusters and tracks): each group with a cluster becomes one track,
//!    which keeps the group's lowest id (the longest-known obstacle; the others merge
//!    into it, memories united), or gets the next id when the group has no track.
//! 3. **Accumulate and fit.** Each track keeps a world-frame point memory of its
//!    obstacle: one point (the latest) per voxel of edge
//!    [`EllipsoidPerceptionParams::voxel_size`], at most
//!    [`EllipsoidPerceptionParams::max_track_points`] (the oldest go first). A group's
//!    cluster points enter the memory and the track is re-fitted ([`fit_ellipsoid`];
//!    remark `rem:Ti`: "a bounding shape for the obstacles based on distance
//!    measurements … such as an ellipsoid") to *all* of it (at most
//!    [`EllipsoidPerceptionParams::max_fit_points`], evenly strided): a camera sees only
//!    a patch of a large obstacle, and the patch moves as the vehicle flies round it; a
//!    fit of one frame's patch is a sliver (an MVEE a few cm thick) whose centre jumps,
//!    the fit of every patch seen so far converges to the obstacle. A track whose re-fit
//!    fails (degenerate points) keeps its previous ellipsoid; a new group whose fit
//!    fails is not an observation this frame. Observed tracks take `points` = their
//!    memory size and `last_seen = stamp`. An unobserved track whose centre lies inside
//!    a track fitted this frame has been absorbed (two obstacles now seen as one) and
//!    is dropped.
//! 4. **Forget** tracks with `stamp − last_seen > memory_s`. Only time forgets: the
//!    field of view is unknown here (only points are given), so an obstacle in view but
//!    no longer hit is kept for `memory_s` too (a static world is assumed). A track's
//!    point memory lives and goes with it; within a living track points are only
//!    replaced by newer ones in their voxel, or dropped beyond `max_track_points`.
//! 5. **Nearest**: the track with the smallest `d_i`, the Euclidean distance from the
//!    vehicle position to the fitted surface ([`Ellipsoid::project`], clamped to ≥ 0:
//!    a position inside a fit is at `d_i = 0`); ties go to the lower id.
//! 6. **`ḋ_i`** by [`DistanceRate`] (finite differences over stamps, filter, restarts),
//!    reset whenever the nearest id changes (no differencing across obstacles). Its
//!    restart value is the exact rate for a static obstacle, `v·(p − P_near)/d_i`, with
//!    the velocity `v` estimated from the last two valid positions (zero when there is
//!    no previous valid frame within `rate.max_gap`).
//! 7. **`T_i`**: in [`TangentMode::Optimal`], [`tangent_direction`], the solution of
//!    eq. `equ:ch4:optProblem` (the tangent from the vehicle to `E` of smallest angle to
//!    the heading). In [`TangentMode::Random`], a uniformly random tangent
//!    ([`random_tangent_direction`], as the single-obstacle figure `fig:ch4:simSingle`
//!    "random choices of `T_i`") is drawn once per obstacle, when it first becomes the
//!    nearest (and the vehicle is outside its fit), from one rng seeded by
//!    [`EllipsoidPerceptionParams::seed`]; afterwards it is *kept* by re-projection:
//!    each frame the reported `T_i` is the tangent from the current position nearest in
//!    angle to the previous frame's `T_i` (`tangent_direction` with that direction as
//!    the "heading"), which is then stored. Being the projection of a nearby tangent on
//!    the tangent cone, it moves continuously with the vehicle and the re-fits and is
//!    always a true tangent (`h₁ = h₂ = 0` at its touching point).
//! 8. **`Γ`**: [`heading_intersects`] (`Γ = 1` iff the heading ray meets `E`).
//!
//! The heading passed each frame plays `a(τ)`: the thesis fixes `a(τ)` and `T_i` at the
//! start `τ` of the manoeuvre (rule `R1`: `d_i(τ) = C`, `ḋ_i(τ) < 0`); latching them,
//! and hence `n_Pav = T_i × a(τ)`, is the planner's business.
//!
//! # Vehicle inside a fit
//!
//! A partial view can extrapolate a fit around the vehicle, where no tangent from it
//! exists. Then `d_i = 0`, `T_i` is the heading projected on the tangent plane at the
//! nearest surface point (any unit vector in that plane if the heading is normal to
//! it), the touching point is that nearest point and `Γ` is `true`. In Random mode no
//! tangent is drawn in that case.
//!
//! # Non-finite input
//!
//! Non-finite points are skipped. A non-finite position or stamp, or a non-finite or
//! zero heading, gives an output with `nearest = None` (the tracked obstacles as they
//! were) and leaves the state untouched, so the next valid call continues as if the bad
//! one had not happened. No output field is ever NaN.
//!
//! This module never reads ground truth: obstacles exist only through the points.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;
use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::distance_rate::{DistanceRate, DistanceRateParams};
use crate::ellipsoid_fit::{
    fit_ellipsoid, EllipsoidFitParams, EllipsoidFitParamsError, MIN_FIT_POINTS,
};
use crate::obstacle_clusters::{cluster_points, ClusterParams, ClusterParamsError};
use crate::tangent_direction::{
    heading_intersects, random_tangent_direction, tangent_direction, TangentDirection, TangentError,
};
use crate::track_memory::PointMemory;

/// Most points of a fit tested against each track for the overlap rule.
const OVERLAP_SAMPLES: usize = 256;

/// How `T_i` is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum TangentMode {
    /// The tangent of smallest angle to the heading (eq. `equ:ch4:optProblem`).
    #[default]
    Optimal,
    /// A uniformly random tangent, drawn once per obstacle and then kept (module doc,
    /// step 7; the thesis's `fig:ch4:simSingle`).
    Random,
}

/// Parameters of [`EllipsoidPerception`]. `Copy`; checked by
/// [`EllipsoidPerceptionParams::validate`] (and by [`EllipsoidPerception::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipsoidPerceptionParams {
    /// Clustering of the points into obstacles. Default [`ClusterParams::default`]
    /// (0.2 m link, 9 points). Clusters below [`MIN_FIT_POINTS`] are never fitted.
    pub cluster: ClusterParams,
    /// Ellipsoid fit per cluster. Default [`EllipsoidFitParams::default`] (the fit
    /// encloses the seen points).
    pub fit: EllipsoidFitParams,
    /// How `T_i` is chosen. Default [`TangentMode::Optimal`].
    pub tangent: TangentMode,
    /// Seed of the rng of [`TangentMode::Random`] [-]. Default 0.
    pub seed: u64,
    /// A tracked obstacle not re-observed for longer than this is forgotten [s],
    /// finite ≥ 0. Default 8 s, the chapter-5 point memory's horizon (half-way round a
    /// 0.5 m obstacle at d₀ = 0.5 m and 0.5 m/s takes ≈ 6 s).
    pub memory_s: f64,
    /// A cluster point is near a track when it lies inside the track's ellipsoid with
    /// every semi-axis grown by this, or in a cell of this edge at or next to one
    /// holding a remembered point of the track [m], finite > 0 (module doc, step 2).
    /// Default 0.5 m: a partial-view fit errs by ≈ 0.2–0.3 m (`ellipsoid_fit` tests),
    /// obstacles are meant to be several metres apart (Assumption `assmp:2`).
    pub match_distance: f64,
    /// A cluster with at least this fraction of its points near a track is the same
    /// obstacle [-], in (0, 1]. Default 0.5.
    pub match_overlap: f64,
    /// The `ḋ` estimator. Default [`DistanceRateParams::default`].
    pub rate: DistanceRateParams,
    /// Edge of the voxels of a track's world-frame point memory [m], finite in
    /// [0.005, 10]; one point (the latest) is kept per voxel. Default 0.05 m, the
    /// chapter-5 memory's voxel (a 160-px, 87° frame samples a surface every 0.9 cm
    /// at 1 m and 7.6 cm at 8 m).
    pub voxel_size: f64,
    /// Most remembered points (voxels) per track [-], ≥ [`MIN_FIT_POINTS`]; beyond it
    /// the oldest are forgotten. Default 100 000 (≈ 250 m² of surface at 5 cm, all of
    /// the thesis's 10 × 14 × 4 m obstacle; ≈ 10 MB).
    pub max_track_points: usize,
    /// Most remembered points a track's fit uses [-], ≥ [`MIN_FIT_POINTS`]: more are
    /// strided evenly (in voxel order). Default 4096 (the fit is linear in the points;
    /// 4096 well-spread points fix nine parameters far beyond the noise).
    pub max_fit_points: usize,
}

impl Default for EllipsoidPerceptionParams {
    fn default() -> Self {
        Self {
            cluster: ClusterParams::default(),
            fit: EllipsoidFitParams::default(),
            tangent: TangentMode::Optimal,
            seed: 0,
            memory_s: 8.0,
            match_distance: 0.5,
            match_overlap: 0.5,
            rate: DistanceRateParams::default(),
            voxel_size: 0.05,
            max_track_points: 100_000,
            max_fit_points: 4096,
        }
    }
}

/// An [`EllipsoidPerceptionParams`] field out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EllipsoidPerceptionParamsError {
    /// `field` holds `value`, which violates `requirement`.
    #[error("EllipsoidPerceptionParams.{field} = {value}: must be {requirement}")]
    Invalid {
        /// Path of the offending field, e.g. `memory_s` or `rate.max_gap`.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The violated requirement.
        requirement: &'static str,
    },
    /// A field of `cluster` is invalid (the inner error names it).
    #[error("EllipsoidPerceptionParams.cluster: {0}")]
    Cluster(#[from] ClusterParamsError),
    /// A field of `fit` is invalid (the inner error names it).
    #[error("EllipsoidPerceptionParams.fit: {0}")]
    Fit(#[from] EllipsoidFitParamsError),
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), EllipsoidPerceptionParamsError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(EllipsoidPerceptionParamsError::Invalid {
            field,
            value,
            requirement,
        })
    }
}

impl EllipsoidPerceptionParams {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), EllipsoidPerceptionParamsError> {
        self.cluster.validate()?;
        self.fit.validate()?;
        check(
            "memory_s",
            self.memory_s,
            self.memory_s >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "match_distance",
            self.match_distance,
            self.match_distance > 0.0,
            "finite and > 0",
        )?;
        check(
            "match_overlap",
            self.match_overlap,
            self.match_overlap > 0.0 && self.match_overlap <= 1.0,
            "in (0, 1]",
        )?;
        check(
            "voxel_size",
            self.voxel_size,
            (0.005..=10.0).contains(&self.voxel_size),
            "in [0.005, 10]",
        )?;
        check(
            "max_track_points",
            self.max_track_points as f64,
            self.max_track_points >= MIN_FIT_POINTS,
            "at least MIN_FIT_POINTS (9)",
        )?;
        check(
            "max_fit_points",
            self.max_fit_points as f64,
            self.max_fit_points >= MIN_FIT_POINTS,
            "at least MIN_FIT_POINTS (9)",
        )?;
        let r = &self.rate;
        check(
            "rate.time_constant",
            r.time_constant,
            r.time_constant >= 0.0,
            "finite and >= 0",
        )?;
        check("rate.max_gap", r.max_gap, r.max_gap > 0.0, "finite and > 0")?;
        check(
            "rate.max_rate",
            r.max_rate,
            r.max_rate > 0.0,
            "finite and > 0",
        )?;
        Ok(())
    }
}

/// One obstacle as currently known: the ellipsoid fitted to its remembered points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedEllipsoid {
    /// Stable id [-], assigned in order of first observation (from 0).
    pub id: u32,
    /// The ellipsoid `E` (eq. `equ:ch4:ellipsoid`) fitted to every point of the
    /// obstacle seen so far, world ENU [m].
    pub ellipsoid: Ellipsoid,
    /// Remembered points (occupied voxels) of the obstacle [-].
    pub points: usize,
    /// Stamp of the last frame that observed it [s].
    pub last_seen: f64,
}

/// The nearest tracked obstacle and the ch. 4 quantities about it. Never NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestEllipsoid {
    /// Its [`TrackedEllipsoid::id`].
    pub id: u32,
    /// `d_i` [m]: vehicle position to the fitted surface, ≥ 0 (0 inside the fit).
    pub distance: f64,
    /// `ḋ_i` [m/s] (module doc, step 6).
    pub distance_rate: f64,
    /// Nearest point of the fitted surface [m], world ENU.
    pub nearest_point: Vec3,
    /// `T_i / ‖T_i‖` [-], unit, world ENU (module doc, step 7).
    pub tangent: Vec3,
    /// Where the line along `T_i` from the vehicle touches the fitted surface [m],
    /// world ENU (`h₁ = h₂ = 0` of eq. `equ:ch4:optProblem`; the nearest point when the
    /// vehicle is inside the fit).
    pub tangent_point: Vec3,
    /// Does the heading ray meet the fitted ellipsoid (`Γ = 1` of eq.
    /// `equ:ch4:navigationLaw3D`)?
    pub heading_intersects: bool,
}

/// What one [`EllipsoidPerception::perceive`] call extracted.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipsoidPerceptionOutput {
    /// Every tracked obstacle after this frame, ascending id.
    pub obstacles: Vec<TrackedEllipsoid>,
    /// The nearest one; `None` when none is tracked or the input was invalid.
    pub nearest: Option<NearestEllipsoid>,
    /// Finite points of this frame [-].
    pub cloud_points: usize,
}

#[derive(Debug, Clone, PartialEq)]
struct Track {
    obstacle: TrackedEllipsoid,
    /// The kept random `T_i` (Random mode), world unit vector.
    random_tangent: Option<Vec3>,
    /// Every point of the obstacle seen so far (module doc, step 3).
    memory: PointMemory,
}

/// One cluster of the current frame.
struct Observation {
    points: Vec<Vec3>,
    /// ≤ [`OVERLAP_SAMPLES`] of its points.
    sample: Vec<Vec3>,
}

/// Union–find root of `i` (path halving).
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// The ch. 4 perception state (tracks, ids, rng, `ḋ` estimator) and its step; see the
/// module doc. `Clone` it to re-run a frame bit for bit.
#[derive(Debug, Clone)]
pub struct EllipsoidPerception {
    params: EllipsoidPerceptionParams,
    tracks: Vec<Track>,
    next_id: u32,
    rng: StdRng,
    rate: DistanceRate,
    /// The obstacle `rate` is differencing.
    rate_id: Option<u32>,
    /// Last valid `(position [m], stamp [s])`, for the velocity estimate.
    last_fix: Option<(Vec3, f64)>,
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Is `p` inside `e` with every semi-axis grown by `grow` [m]?
fn inside_grown(e: &Ellipsoid, p: &Vec3, grow: f64) -> bool {
    let q = e.to_local(p);
    q.component_div(&e.semi_axes.add_scalar(grow))
        .norm_squared()
        <= 1.0
}

/// A unit vector in the plane ⟂ the unit `n`, as near `a` as possible.
fn in_plane(a: &Vec3, n: &Vec3) -> Vec3 {
    (a - n * n.dot(a))
        .try_normalize(1e-9)
        .or_else(|| {
            let k = n.iamin();
            let mut b = Vec3::zeros();
            b[k] = 1.0;
            (b - n * n[k]).try_normalize(1e-9)
        })
        .filter(finite)
        .unwrap_or(*a)
}

impl EllipsoidPerception {
    /// A perception with no obstacle known; `params` are validated.
    pub fn new(params: EllipsoidPerceptionParams) -> Result<Self, EllipsoidPerceptionParamsError> {
        params.validate()?;
        Ok(Self {
            params,
            tracks: Vec::new(),
            next_id: 0,
            rng: StdRng::seed_from_u64(params.seed),
            rate: DistanceRate::default(),
            rate_id: None,
            last_fix: None,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &EllipsoidPerceptionParams {
        &self.params
    }

    /// The tracked obstacles, ascending id.
    pub fn obstacles(&self) -> Vec<TrackedEllipsoid> {
        self.tracks.iter().map(|t| t.obstacle).collect()
    }

    /// One frame (module doc). `points` [m]: world frame, already range-filtered
    /// (non-finite ones are skipped). `position` [m]: the vehicle, world. `heading`:
    /// `a(τ)`, the vehicle's direction of motion (any non-zero length). `stamp` [s].
    pub fn perceive(
        &mut self,
        points: &[Vec3],
        position: Vec3,
        heading: Vec3,
        stamp: f64,
    ) -> EllipsoidPerceptionOutput {
        let heading = if finite(&heading) {
            heading.try_normalize(0.0).filter(finite)
        } else {
            None
        };
        let Some(heading) = heading.filter(|_| finite(&position) && stamp.is_finite()) else {
            return EllipsoidPerceptionOutput {
                obstacles: self.obstacles(),
                nearest: None,
                cloud_points: 0,
            };
        };
        let points: Vec<Vec3> = points.iter().copied().filter(finite).collect();

        let observations = self.observe(&points);
        self.associate(observations, stamp);
        let memory = self.params.memory_s;
        self.tracks
            // Stamps are finite here: `<=` is the negation of `>`.
            .retain(|t| stamp - t.obstacle.last_seen <= memory);

        let nearest = self.nearest(position, heading, stamp);
        self.last_fix = Some((position, stamp));
        EllipsoidPerceptionOutput {
            obstacles: self.obstacles(),
            nearest,
            cloud_points: points.len(),
        }
    }

    /// Step 1: the clusters with enough points to fit.
    fn observe(&self, points: &[Vec3]) -> Vec<Observation> {
        // Errors only for invalid params, which `new` excluded.
        let clusters = cluster_points(points, &self.params.cluster).unwrap_or_default();
        clusters
            .iter()
            .filter(|c| c.len() >= MIN_FIT_POINTS)
            .map(|c| {
                let pts = c.gather(points);
                let stride = pts.len().div_ceil(OVERLAP_SAMPLES).max(1);
                let sample = pts.iter().step_by(stride).copied().collect();
                Observation {
                    points: pts,
                    sample,
                }
            })
            .collect()
    }

    /// The fit of a track's memory (step 2); `None` when it fails.
    fn fit_memory(&self, memory: &PointMemory) -> Option<Ellipsoid> {
        let pts = memory.fit_points(self.params.max_fit_points);
        let e = fit_ellipsoid(&pts, &self.params.fit).ok()?.ellipsoid;
        // Re-check: nothing non-finite may enter the tracks.
        Ellipsoid::new(e.center, e.semi_axes, e.rotation).ok()
    }

    /// Steps 2–3: link clusters to tracks, merge each connected group into one track
    /// (its lowest id), accumulate, re-fit, create, drop absorbed tracks.
    fn associate(&mut self, observations: Vec<Observation>, stamp: f64) {
        let grow = self.params.match_distance;
        let voxel = self.params.voxel_size;
        let (nc, nt) = (observations.len(), self.tracks.len());
        // Nodes: clusters 0..nc, tracks nc..nc + nt.
        let mut parent: Vec<usize> = (0..nc + nt).collect();
        for (i, obs) in observations.iter().enumerate() {
            for (j, track) in self.tracks.iter().enumerate() {
                let e = &track.obstacle.ellipsoid;
                let near = obs
                    .sample
                    .iter()
                    .filter(|p| inside_grown(e, p, grow) || track.memory.near(p, grow))
                    .count();
                let overlap = near as f64 / obs.sample.len().max(1) as f64;
                if overlap >= self.params.match_overlap {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, nc + j));
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
        let roots: Vec<usize> = (0..nc + nt).map(|n| root(&mut parent, n)).collect();

        let mut old: Vec<Option<Track>> = std::mem::take(&mut self.tracks)
            .into_iter()
            .map(Some)
            .collect();
        let mut observations: Vec<Option<Observation>> =
            observations.into_iter().map(Some).collect();
        // Groups by root, in order of their first member.
        let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
        for (n, r) in roots.iter().enumerate() {
            match groups.iter_mut().find(|g| g.0 == *r) {
                Some(g) => g.1.push(n),
                None => groups.push((*r, vec![n])),
            }
        }
        let mut updated: Vec<Track> = Vec::new();
        let mut unobserved: Vec<Track> = Vec::new();
        let mut created: Vec<Track> = Vec::new();
        for (_, members) in groups {
            let clusters: Vec<Observation> = members
                .iter()
                .filter(|&&n| n < nc)
                .filter_map(|&n| observations[n].take())
                .collect();
            let mut tracks: Vec<Track> = members
                .iter()
                .filter(|&&n| n >= nc)
                .filter_map(|&n| old[n - nc].take())
                .collect();
            if clusters.is_empty() {
                unobserved.extend(tracks);
                continue;
            }
            // Tracks ascend by id: the first keeps its id, the others merge into it.
            let mut track = if tracks.is_empty() {
                None
            } else {
                Some(tracks.remove(0))
            };
            let mut memory = track
                .as_mut()
                .map(|t| std::mem::take(&mut t.memory))
                .unwrap_or_default();
            for t in tracks {
                memory.merge(t.memory, voxel, grow);
            }
            for obs in &clusters {
                for p in &obs.points {
                    memory.insert(*p, stamp, voxel, grow);
                }
            }
            memory.cap(self.params.max_track_points, voxel, grow);
            let fit = self.fit_memory(&memory);
            match (track, fit) {
                (Some(mut t), fit) => {
                    if let Some(e) = fit {
                        t.obstacle.ellipsoid = e;
                    }
                    t.obstacle.points = memory.len();
                    t.obstacle.last_seen = stamp;
                    t.memory = memory;
                    updated.push(t);
                }
                (None, Some(e)) => created.push(Track {
                    obstacle: TrackedEllipsoid {
                        id: 0, // assigned below, in cluster order
                        ellipsoid: e,
                        points: memory.len(),
                        last_seen: stamp,
                    },
                    random_tangent: None,
                    memory,
                }),
                // A new obstacle whose points fit no ellipsoid: not an observation.
                (None, None) => {}
            }
        }
        // Absorbed: unobserved, centre inside a track re-fitted this frame.
        unobserved.retain(|t| {
            !updated
                .iter()
                .chain(&created)
                .any(|u| u.obstacle.ellipsoid.contains(&t.obstacle.ellipsoid.center))
        });
        let mut tracks: Vec<Track> = updated.into_iter().chain(unobserved).collect();
        tracks.sort_by_key(|t| t.obstacle.id);
        for mut t in created {
            t.obstacle.id = self.next_id;
            self.next_id = self.next_id.wrapping_add(1);
            tracks.push(t);
        }
        self.tracks = tracks;
    }

    /// Steps 5–8 for the nearest track.
    fn nearest(&mut self, p: Vec3, a: Vec3, stamp: f64) -> Option<NearestEllipsoid> {
        let best = self
            .tracks
            .iter()
            .enumerate()
            .filter_map(|(k, t)| {
                let (d, near) = t.obstacle.ellipsoid.project(&p);
                (d.is_finite() && finite(&near)).then_some((k, d.max(0.0), near))
            })
            // Tracks ascend by id and `min_by` keeps the first minimum: ties → lower id.
            .min_by(|x, y| x.1.total_cmp(&y.1));
        let Some((k, d, near)) = best else {
            self.rate.reset();
            self.rate_id = None;
            return None;
        };
        let id = self.tracks[k].obstacle.id;
        let e = self.tracks[k].obstacle.ellipsoid;

        if self.rate_id != Some(id) {
            self.rate.reset();
            self.rate_id = Some(id);
        }
        let velocity = match self.last_fix {
            Some((p0, t0)) if stamp > t0 && stamp - t0 <= self.params.rate.max_gap => {
                Some((p - p0) / (stamp - t0)).filter(finite)
            }
            _ => None,
        }
        .unwrap_or_else(Vec3::zeros);
        let kinematic = if d > 0.0 {
            velocity.dot(&(p - near)) / d
        } else {
            -velocity.norm()
        };
        let kinematic = if kinematic.is_finite() {
            kinematic
        } else {
            0.0
        };
        let mut rate = self.rate.update(stamp, d, kinematic, &self.params.rate);
        if !rate.is_finite() {
            self.rate.reset();
            rate = 0.0;
        }

        let solved: Result<TangentDirection, TangentError> = match self.params.tangent {
            TangentMode::Optimal => tangent_direction(&e, &p, &a),
            TangentMode::Random => {
                let track = &mut self.tracks[k];
                let t = match track.random_tangent {
                    // Re-projection: the tangent nearest the kept one.
                    Some(kept) => tangent_direction(&e, &p, &kept),
                    None => random_tangent_direction(&e, &p, &a, &mut self.rng),
                };
                if let Ok(t) = &t {
                    track.random_tangent = Some(t.direction);
                }
                t
            }
        };
        let (tangent, tangent_point) = match solved {
            Ok(t) if finite(&t.direction) && finite(&t.point) => (t.direction, t.point),
            _ => {
                let normal = e.gradient(&near).try_normalize(0.0).filter(finite);
                let t = normal.map_or(a, |n| in_plane(&a, &n));
                (t, near)
            }
        };
        Some(NearestEllipsoid {
            id,
            distance: d,
            distance_rate: rate,
            nearest_point: near,
            tangent,
            tangent_point,
            heading_intersects: heading_intersects(&e, &p, &a),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_plane_is_unit_and_perpendicular() {
        let n = Vec3::new(1.0, 2.0, -0.5).normalize();
        for a in [Vec3::x(), n, -n, Vec3::new(0.3, -0.1, 0.9).normalize()] {
            let t = in_plane(&a, &n);
            assert!((t.norm() - 1.0).abs() < 1e-12, "{t}");
            assert!(t.dot(&n).abs() < 1e-12, "{t}");
        }
    }

    #[test]
    fn grown_test_accepts_the_margin_only() {
        let e = Ellipsoid::axis_aligned(Vec3::zeros(), Vec3::new(2.0, 1.0, 0.5)).expect("ok");
        assert!(inside_grown(&e, &Vec3::new(2.4, 0.0, 0.0), 0.5));
        assert!(!inside_grown(&e, &Vec3::new(2.6, 0.0, 0.0), 0.5));
        assert!(inside_grown(&e, &Vec3::new(0.0, 0.0, 0.99), 0.5));
    }
}
