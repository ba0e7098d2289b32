//! Abstract sensing: "obstacles within d_sensing of the vehicle are known" (thesis
//! ch3 §"abstract sensing model", and the sensing assumptions of ch4, ch8, ch9, where
//! the tunnel wall within d_sensing is a point cloud W_s).
//!
//! An analytic range query, no rays: at construction every obstacle's surface is
//! sampled at about `spacing` ([`super::surface_samples`]) and the samples are put in a
//! uniform grid of cell = `range` / 2 (sorted by cell, binary-searched per column of
//! cells: no hashing, memory only for non-empty cells); a query at p returns
//!
//! - the exact nearest surface point of every obstacle whose (signed) distance from p
//!   is ≤ `range` (as [`World::obstacles_within`]), so the nearest distance is exact and
//!   does not depend on the spacing, followed by
//! - every sample within `range` of p (the cells within range of p, each sample tested
//!   against the range).
//!
//! **Visibility is not modelled**: samples hidden behind another obstacle, or on the
//! far side of the obstacle itself, are returned as long as they are within range (the
//! thesis's abstract model; the depth camera is the sensor with occlusion).

use aviary_interfaces::math::Vec3;

use super::surface_samples;
use super::world::{Nearest, World};

/// Parameters of an [`AbstractSensor`] (`Copy`; validated by [`AbstractSensor::new`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AbstractSensorParams {
    /// Sensing range d_sensing [m], > 0 and finite (thesis ch3: d_sensing > 0).
    pub range: f64,
    /// Spacing of the surface samples [m], > 0 and finite.
    pub spacing: f64,
}

impl Default for AbstractSensorParams {
    /// 5 m range, 0.25 m spacing.
    fn default() -> Self {
        Self {
            range: 5.0,
            spacing: 0.25,
        }
    }
}

/// Why [`AbstractSensor::new`] refused its parameters. `field` names the offending
/// field of [`AbstractSensorParams`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AbstractSensorError {
    /// A parameter is NaN, infinite, zero or negative.
    #[error("{field} must be finite and > 0 [m], got {value}")]
    NotPositive {
        /// `range` or `spacing`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// The spacing is so small for the world's surfaces that the samples would not fit.
    #[error("spacing = {spacing} m gives about {estimated:.3e} surface samples, more than {max}")]
    TooManySamples {
        /// The spacing asked for [m].
        spacing: f64,
        /// Upper bound of the number of samples it needs.
        estimated: f64,
        /// Most samples accepted.
        max: usize,
    },
}

/// Grid cells per range. A query is bound by the points it returns: on the benchmark
/// (`benches/abstract_sensor.rs`, ~800 points per query) cells of range/1, /2, /3
/// measured 7.6, 7.1 and 6.2 µs per query; /2 keeps the cell count moderate.
const CELLS_PER_RANGE: f64 = 2.0;

/// Most surface samples an [`AbstractSensor`] holds (24 B each: 240 MB).
pub const MAX_SAMPLES: usize = 10_000_000;

/// One grid cell: its key and where its samples start in the sorted sample list.
#[derive(Clone, Copy, Debug)]
struct Cell {
    key: [i64; 3],
    start: u32,
}

/// Abstract range sensor over a fixed world: built once, then [`AbstractSensor::query`]
/// from any position (`&self`, no allocation once `out` has grown).
///
/// It keeps its own copy of the world (for the exact nearest points), so it borrows
/// nothing.
#[derive(Clone)]
pub struct AbstractSensor {
    params: AbstractSensorParams,
    /// Grid cell edge [m]: `range / CELLS_PER_RANGE`.
    cell: f64,
    world: World,
    /// Surface samples [m], world, sorted by grid cell.
    samples: Vec<Vec3>,
    /// Non-empty cells, sorted by key (lexicographic x, y, z).
    cells: Vec<Cell>,
}

impl AbstractSensor {
    /// Validates `params` and samples every obstacle of `world`.
    pub fn new(world: &World, params: AbstractSensorParams) -> Result<Self, AbstractSensorError> {
        for (field, value) in [("range", params.range), ("spacing", params.spacing)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(AbstractSensorError::NotPositive { field, value });
            }
        }
        let estimated: f64 = world
            .obstacles()
            .iter()
            .map(|o| surface_samples::count(o, params.spacing))
            .sum();
        if estimated.is_nan() || estimated > MAX_SAMPLES as f64 {
            return Err(AbstractSensorError::TooManySamples {
                spacing: params.spacing,
                estimated,
                max: MAX_SAMPLES,
            });
        }
        let mut samples = Vec::with_capacity(estimated as usize);
        for o in world.obstacles() {
            surface_samples::sample(o, params.spacing, &mut samples);
        }
        samples.shrink_to_fit();
        let cell = params.range / CELLS_PER_RANGE;
        let key = |p: &Vec3| [0, 1, 2].map(|k| (p[k] / cell).floor() as i64);
        samples.sort_by_key(key);
        let mut cells: Vec<Cell> = Vec::new();
        for (i, p) in samples.iter().enumerate() {
            let k = key(p);
            if cells.last().is_none_or(|c| c.key != k) {
                cells.push(Cell {
                    key: k,
                    start: i as u32,
                });
            }
        }
        Ok(Self {
            params,
            cell,
            world: world.clone(),
            samples,
            cells,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &AbstractSensorParams {
        &self.params
    }

    /// All surface samples [m], world (in grid order).
    pub fn samples(&self) -> &[Vec3] {
        &self.samples
    }

    /// Replaces `out` with what is sensed from `position` [m], world: first the exact
    /// nearest surface point of every obstacle within `range` (signed distance ≤
    /// `range`, so also of a solid `position` is inside), in an order fixed by the world, then
    /// every surface sample within `range` of `position`. Returns how many of the points
    /// at the front of `out` are exact nearest points. Nothing for a non-finite
    /// position.
    pub fn query(&self, position: Vec3, out: &mut Vec<Vec3>) -> usize {
        out.clear();
        if !position.iter().all(|c| c.is_finite()) {
            return 0;
        }
        let range = self.params.range;
        let mut exact = 0;
        self.world.for_each_within(position, range, |n: Nearest| {
            out.push(n.point);
            exact += 1;
        });
        let r2 = range * range;
        let cell = self.cell;
        let index = |x: f64| (x / cell).floor() as i64;
        // Columns (i, j) of cells whose xy rectangle comes within range, and in each
        // the z cells the range's ball spans above that rectangle.
        let gap = |x: f64, i: i64| {
            let (lo, hi) = (i as f64 * cell, (i + 1) as f64 * cell);
            (lo - x).max(x - hi).max(0.0)
        };
        for i in index(position.x - range)..=index(position.x + range) {
            let gx = gap(position.x, i);
            for j in index(position.y - range)..=index(position.y + range) {
                let gy = gap(position.y, j);
                let rest = r2 - gx * gx - gy * gy;
                if rest < 0.0 {
                    continue;
                }
                let half = rest.sqrt();
                let (k0, k1) = (index(position.z - half), index(position.z + half));
                let first = self.cells.partition_point(|c| c.key < [i, j, k0]);
                for (n, c) in self.cells[first..].iter().enumerate() {
                    if c.key > [i, j, k1] {
                        break;
                    }
                    let end = self
                        .cells
                        .get(first + n + 1)
                        .map_or(self.samples.len(), |next| next.start as usize);
                    out.extend(
                        self.samples[c.start as usize..end]
                            .iter()
                            .filter(|s| (*s - position).norm_squared() <= r2),
                    );
                }
            }
        }
        exact
    }
}
