//! Euclidean clustering of a world-frame point set into obstacles (thesis ch. 4: one
//! ellipsoid per obstacle `O_i`, remark `rem:Ti`).
//!
//! Two points belong to the same obstacle when a chain of points links them in which
//! consecutive points are at most `link_distance` apart (single-linkage clustering, the
//! connected components of the `link_distance` neighbourhood graph). Obstacles closer
//! to each other than `link_distance` merge into one: this is the thesis's "bounding
//! object around close obstacles" that keeps Assumption `assmp:2` true.
//!
//! The points are hashed into a grid of cubic cells of edge `s = link_distance / √3`, so
//! that any two points of one cell are linked (the cell diagonal is `link_distance`).
//! Cells are then joined with a union–find: a cell is compared only with the cells whose
//! offset is at most 2 in each index (a link is shorter than `2 s`), the adjacent ones
//! first, and a pair of cells already in one set is skipped. A pair is tested by a probe
//! (the point of one cell nearest the other's centre) and, only if that fails, point by
//! point among the points within the link distance of the other cell. The cost is
//! ~linear in the number of points for depth clouds.
//!
//! The output is deterministic: clusters are ordered by their smallest point index, the
//! indices of each cluster ascend. Non-finite points, and points so far out that their
//! cell index is not exact (`|x| / s ≥ 2⁵²`), belong to no cluster.

use std::collections::HashMap;

use aviary_interfaces::math::Vec3;

/// Clustering parameters. `Copy`; check with [`ClusterParams::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterParams {
    /// Points at most this far apart are linked into one obstacle [m]. Default 0.2 m: a
    /// 160-pixel, 87° depth frame samples a surface every ≈ 7.6 cm at the 8 m maximum
    /// range, so 0.2 m keeps one obstacle in one piece up to ≈ 68° of surface obliquity
    /// there (and far beyond at the ch. 4 distances, `C = 2.5 m`), while obstacles with a
    /// free gap narrower than 0.2 m are not passable for a ~0.5 m vehicle anyway.
    pub link_distance: f64,
    /// Clusters with fewer points are dropped as noise [-]. Default 9: an ellipsoid has
    /// nine degrees of freedom, fewer points cannot determine one
    /// ([`crate::ellipsoid_fit`]).
    pub min_points: usize,
}

impl Default for ClusterParams {
    fn default() -> Self {
        Self {
            link_distance: 0.2,
            min_points: 9,
        }
    }
}

/// A [`ClusterParams`] field out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ClusterParamsError {
    /// `field` holds `value`, which violates `requirement`.
    #[error("ClusterParams.{field} = {value}: must be {requirement}")]
    Invalid {
        /// Name of the offending field, e.g. `link_distance`.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The violated requirement.
        requirement: &'static str,
    },
}

impl ClusterParams {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), ClusterParamsError> {
        let d = self.link_distance;
        if !(d.is_finite() && d > 0.0) {
            return Err(ClusterParamsError::Invalid {
                field: "link_distance",
                value: d,
                requirement: "finite and > 0",
            });
        }
        if self.min_points == 0 {
            return Err(ClusterParamsError::Invalid {
                field: "min_points",
                value: 0.0,
                requirement: ">= 1",
            });
        }
        Ok(())
    }
}

/// One obstacle: indices into the clustered point set, ascending.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObstacleCluster {
    /// Indices of the cluster's points in the input slice, ascending (never empty).
    pub indices: Vec<usize>,
}

impl ObstacleCluster {
    /// The cluster's points [m], copied out of the slice that was clustered (indices
    /// beyond a shorter slice are skipped).
    pub fn gather(&self, points: &[Vec3]) -> Vec<Vec3> {
        self.indices
            .iter()
            .filter_map(|&i| points.get(i).copied())
            .collect()
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// No point (never the case for a cluster returned by [`cluster_points`]).
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }
}

/// Largest |cell index| kept: beyond 2⁵², `floor(x / s)` no longer separates cells.
const MAX_CELL: f64 = 4_503_599_627_370_496.0;

/// Union–find with path halving and union by size.
struct DisjointSets {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl DisjointSets {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (big, small) = if self.size[ra as usize] >= self.size[rb as usize] {
            (ra, rb)
        } else {
            (rb, ra)
        };
        self.parent[small as usize] = big;
        self.size[big as usize] += self.size[small as usize];
    }
}

/// Cell offsets `(dx, dy, dz)` in `[-2, 2]³` that come after `(0, 0, 0)` in
/// lexicographic order (each unordered cell pair is visited once) and whose cells can
/// hold points at most `√3 s` apart.
fn forward_offsets() -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for dx in -2i64..=2 {
        for dy in -2i64..=2 {
            for dz in -2i64..=2 {
                if [dx, dy, dz] <= [0, 0, 0] {
                    continue;
                }
                // Smallest distance between the two cells, in cell edges, squared.
                let gap2: i64 = [dx, dy, dz]
                    .iter()
                    .map(|d| (d.abs() - 1).max(0).pow(2))
                    .sum();
                if gap2 <= 3 {
                    out.push([dx, dy, dz]);
                }
            }
        }
    }
    out
}

/// Squared distance, in cell edges, from the scaled point `x` to the cell `key`.
fn cell_gap2(x: &Vec3, key: &[i64; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let lo = key[k] as f64;
            let d = (lo - x[k]).max(x[k] - (lo + 1.0)).max(0.0);
            d * d
        })
        .sum()
}

/// Is some point of cell `a` within the link distance of some point of cell `b`?
/// A probe first (the point of `a` nearest `b`'s centre against all of `b`: on a
/// continuous surface it links at once), then the exact test restricted to the points
/// within the link distance of the other cell (the only ones that can link).
fn cells_linked(
    (a, key_a): (&[usize], &[i64; 3]),
    (b, key_b): (&[usize], &[i64; 3]),
    points: &[Vec3],
    edge: f64,
    link2: f64,
) -> bool {
    let linked = |i: usize, j: usize| (points[i] - points[j]).norm_squared() <= link2;
    let centre_b = Vec3::from_fn(|k, _| (key_b[k] as f64 + 0.5) * edge);
    let probe = a.iter().copied().min_by(|&i, &j| {
        let (di, dj) = (
            (points[i] - centre_b).norm_squared(),
            (points[j] - centre_b).norm_squared(),
        );
        di.total_cmp(&dj)
    });
    if let Some(i) = probe {
        if b.iter().any(|&j| linked(i, j)) {
            return true;
        }
    }
    // A link is √3 cell edges long: gap² ≤ 3 (+ rounding slack).
    let near = |cell: &[usize], other: &[i64; 3]| -> Vec<usize> {
        cell.iter()
            .copied()
            .filter(|&i| cell_gap2(&(points[i] / edge), other) <= 3.0 + 1e-9)
            .collect()
    };
    let (na, nb) = (near(a, key_b), near(b, key_a));
    na.iter().any(|&i| nb.iter().any(|&j| linked(i, j)))
}

/// Splits `points` [m] (world frame) into obstacles; see the module doc. Clusters with
/// fewer than `params.min_points` points are dropped.
pub fn cluster_points(
    points: &[Vec3],
    params: &ClusterParams,
) -> Result<Vec<ObstacleCluster>, ClusterParamsError> {
    params.validate()?;
    let link2 = params.link_distance * params.link_distance;
    let edge = params.link_distance / 3f64.sqrt();

    // Cells in order of first appearance; each holds its point indices ascending.
    let mut cell_of_key: HashMap<[i64; 3], u32> = HashMap::new();
    let mut cells: Vec<Vec<usize>> = Vec::new();
    let mut keys: Vec<[i64; 3]> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let scaled = p / edge;
        if !scaled.iter().all(|x| x.is_finite() && x.abs() < MAX_CELL) {
            continue;
        }
        let key = [0, 1, 2].map(|k| scaled[k].floor() as i64);
        let id = *cell_of_key.entry(key).or_insert_with(|| {
            cells.push(Vec::new());
            keys.push(key);
            (cells.len() - 1) as u32
        });
        cells[id as usize].push(i);
    }

    let mut sets = DisjointSets::new(cells.len());
    // Face/edge/corner neighbours first: on a sampled surface they link at once, so
    // most of the farther pairs are already in one set when their turn comes.
    let (near, far): (Vec<[i64; 3]>, Vec<[i64; 3]>) = forward_offsets()
        .into_iter()
        .partition(|o| o.iter().all(|d| d.abs() <= 1));
    for offsets in [&near, &far] {
        for (c, key) in keys.iter().enumerate() {
            for off in offsets.iter() {
                let neighbour = [0, 1, 2].map(|k| key[k] + off[k]);
                let Some(&n) = cell_of_key.get(&neighbour) else {
                    continue;
                };
                if sets.find(c as u32) == sets.find(n) {
                    continue;
                }
                let a = (&cells[c][..], key);
                let b = (&cells[n as usize][..], &neighbour);
                if cells_linked(a, b, points, edge, link2) {
                    sets.union(c as u32, n);
                }
            }
        }
    }

    // Gather the cells of each set, drop the small sets, order indices and clusters.
    let mut cluster_of_root: HashMap<u32, usize> = HashMap::new();
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    for (c, members) in cells.iter().enumerate() {
        let root = sets.find(c as u32);
        let k = *cluster_of_root.entry(root).or_insert_with(|| {
            clusters.push(Vec::new());
            clusters.len() - 1
        });
        clusters[k].extend_from_slice(members);
    }
    let mut out: Vec<ObstacleCluster> = clusters
        .into_iter()
        .filter(|m| m.len() >= params.min_points)
        .map(|mut indices| {
            indices.sort_unstable();
            ObstacleCluster { indices }
        })
        .collect();
    out.sort_unstable_by_key(|c| c.indices[0]);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_cover_every_cell_a_link_can_reach() {
        let offsets = forward_offsets();
        // Every cell of the 5³ block can hold a point within √3 s of the centre cell's
        // (even the corners, whose gap is exactly √3 s); one offset of each ± pair.
        assert_eq!(offsets.len(), (125 - 1) / 2);
        assert!(offsets.iter().all(|o| *o > [0, 0, 0]));
    }

    #[test]
    fn chain_links_and_gap_splits() {
        let params = ClusterParams {
            link_distance: 0.2,
            min_points: 1,
        };
        // A chain of points 0.15 m apart is one cluster; a point 0.25 m past its end is
        // another.
        let mut pts: Vec<Vec3> = (0..10)
            .map(|k| Vec3::new(0.15 * f64::from(k), 0.0, 0.0))
            .collect();
        pts.push(Vec3::new(1.35 + 0.25, 0.0, 0.0));
        let clusters = cluster_points(&pts, &params).expect("valid params");
        assert_eq!(clusters.len(), 2);
        assert_eq!(clusters[0].indices, (0..10).collect::<Vec<_>>());
        assert_eq!(clusters[1].indices, vec![10]);
    }
}
