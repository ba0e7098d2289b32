//! The static world: obstacles under one top-level BVH, with distance, collision and
//! ray queries.

use aviary_interfaces::math::{Point3, Vec3};
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhNode};
use parry3d_f64::shape::TriMeshBuilderError;

use super::depth_render::{self, View};
use super::mesh_bvh::Bvh4;
use super::obstacle::{ObstacleError, ObstacleShape};
use super::primitive::Primitive;
use super::ray::PreparedRay;

/// Why [`World::new`] refused its obstacles.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WorldError {
    /// `obstacles[index]` failed validation.
    #[error("obstacles[{index}]: {source}")]
    Obstacle {
        /// Index into the list given to [`World::new`].
        index: usize,
        /// What is wrong with it.
        #[source]
        source: ObstacleError,
    },
    /// parry refused to build `obstacles[index]` as a triangle mesh.
    #[error("obstacles[{index}]: mesh: {source}")]
    Mesh {
        /// Index into the list given to [`World::new`].
        index: usize,
        /// parry's reason.
        #[source]
        source: TriMeshBuilderError,
    },
    /// More obstacles than the BVH can index (u32).
    #[error("{count} obstacles is more than the {max} a world can hold")]
    TooManyObstacles {
        /// Number given.
        count: usize,
        /// Maximum accepted.
        max: usize,
    },
}

/// The obstacle surface closest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// Signed distance to the surface [m]: positive outside, negative inside a solid.
    pub distance: f64,
    /// Closest surface point [m], world.
    pub point: Vec3,
    /// Index of the obstacle in the list given to [`World::new`].
    pub obstacle_index: usize,
}

/// Static obstacles, world frame ENU. Immutable once built; all queries take `&self`.
///
/// Analytic primitives (spheres, yawed boxes, z-cylinders, ellipsoids) and meshes sit
/// under one top-level parry [`Bvh`] over their AABBs for the point queries, and under
/// a 4-wide f32-box BVH ([`Bvh4`]) over the same AABBs for rays; each mesh keeps its
/// own parry BVH and its own ray BVH.
#[derive(Clone)]
pub struct World {
    obstacles: Vec<ObstacleShape>,
    primitives: Vec<Primitive>,
    bvh: Bvh,
    /// Ray-cast BVH over the obstacles' AABBs (exact f64 hits, f32 culling only).
    rays: Bvh4,
}

impl World {
    /// Validates and compiles `obstacles` (an empty list is an empty sky).
    pub fn new(obstacles: Vec<ObstacleShape>) -> Result<World, WorldError> {
        let max = u32::MAX as usize;
        if obstacles.len() > max {
            return Err(WorldError::TooManyObstacles {
                count: obstacles.len(),
                max,
            });
        }
        let primitives = obstacles
            .iter()
            .enumerate()
            .map(|(index, shape)| {
                shape
                    .validate()
                    .map_err(|source| WorldError::Obstacle { index, source })?;
                Primitive::new(shape).map_err(|source| WorldError::Mesh { index, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let aabbs: Vec<Aabb> = primitives.iter().map(Primitive::aabb).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &aabbs);
        let boxes: Vec<(Vec3, Vec3)> = aabbs
            .iter()
            .map(|b| (b.mins.coords, b.maxs.coords))
            .collect();
        let rays = Bvh4::new(&boxes);
        Ok(World {
            obstacles,
            primitives,
            bvh,
            rays,
        })
    }

    /// The obstacles as given to [`World::new`].
    pub fn obstacles(&self) -> &[ObstacleShape] {
        &self.obstacles
    }

    /// Nearest obstacle surface to `p` [m], world; `None` in an empty world.
    ///
    /// The distance is signed (negative inside a solid). Where solids overlap, the
    /// obstacle with the smallest signed distance (the deepest penetration) is reported.
    pub fn nearest(&self, p: Vec3) -> Option<Nearest> {
        let pt = Point3::from(p);
        let (leaf, (distance, point)) = self.bvh.find_best(
            f64::MAX,
            |node: &BvhNode, _| signed_aabb_distance(node, &p),
            |leaf, _| Some(self.primitives[leaf as usize].project(&pt)),
        )?;
        Some(Nearest {
            distance,
            point: point.coords,
            obstacle_index: leaf as usize,
        })
    }

    /// For every obstacle whose surface is within `range` [m] of `p`, its nearest point
    /// ("abstract sensing"). Appends to `out` in obstacle-index order.
    pub fn obstacles_within(&self, p: Vec3, range: f64, out: &mut Vec<Nearest>) {
        let start = out.len();
        self.for_each_within(p, range, |n| out.push(n));
        out[start..].sort_by_key(|n| n.obstacle_index);
    }

    /// [`World::obstacles_within`] without the buffer: calls `f` for each obstacle
    /// within `range` [m] of `p`, in the BVH's order (fixed for a world).
    pub(crate) fn for_each_within(&self, p: Vec3, range: f64, mut f: impl FnMut(Nearest)) {
        let pt = Point3::from(p);
        let query = Aabb::new(pt, pt).loosened(range.max(0.0));
        for leaf in self.bvh.intersect_aabb(&query) {
            let (distance, point) = self.primitives[leaf as usize].project(&pt);
            if distance <= range {
                f(Nearest {
                    distance,
                    point: point.coords,
                    obstacle_index: leaf as usize,
                });
            }
        }
    }

    /// True when `p` is inside (or on) any solid obstacle.
    pub fn contains(&self, p: Vec3) -> bool {
        let pt = Point3::from(p);
        self.bvh
            .leaves(|node: &BvhNode| node.aabb().contains_local_point(&pt))
            .any(|leaf| self.primitives[leaf as usize].contains(&pt))
    }

    /// Surface distance of a ball at `center` minus its `radius` [m]: negative on
    /// penetration, `f64::INFINITY` in an empty world.
    pub fn clearance(&self, center: Vec3, radius: f64) -> f64 {
        self.nearest(center)
            .map_or(f64::INFINITY, |n| n.distance - radius)
    }

    /// True when a ball at `center` of `radius` [m] touches or penetrates any obstacle
    /// (clearance ≤ 0).
    pub fn collides_sphere(&self, center: Vec3, radius: f64) -> bool {
        let pt = Point3::from(center);
        let query = Aabb::new(pt, pt).loosened(radius.max(0.0));
        let hit = self
            .bvh
            .intersect_aabb(&query)
            .any(|leaf| self.primitives[leaf as usize].project(&pt).0 <= radius);
        hit
    }

    /// Distance [m] to the nearest hit along the ray from `origin` [m] in direction
    /// `dir_unit` (unit length), if one lies within `max_range` [m].
    ///
    /// Solid semantics: a ray starting inside (or on) a solid obstacle returns 0.
    /// Mesh shells report their first crossing.
    pub fn cast_ray(&self, origin: Vec3, dir_unit: Vec3, max_range: f64) -> Option<f64> {
        debug_assert!(
            (dir_unit.norm_squared() - 1.0).abs() < 1e-6,
            "cast_ray needs a unit direction"
        );
        self.cast_prepared(&PreparedRay::new(origin, dir_unit), max_range, None)
            .map(|(_, t)| t)
    }

    /// Ray query with a hint: `hint` (an obstacle likely to be hit, e.g. by the previous
    /// pixel) is tested first, so its hit bounds the BVH traversal. Returns
    /// (obstacle, distance).
    #[inline]
    pub(crate) fn cast_prepared(
        &self,
        ray: &PreparedRay,
        max_t: f64,
        hint: Option<u32>,
    ) -> Option<(u32, f64)> {
        if max_t.is_nan() || max_t <= 0.0 {
            return None;
        }
        let hinted = hint.and_then(|h| {
            let prim = self.primitives.get(h as usize)?;
            prim.cast_ray(ray, max_t).map(|t| (h, t))
        });
        let bound = hinted.map_or(max_t, |(_, t)| t);
        let order = self.rays.order();
        let found = self.rays.closest(ray, bound, |slot, best| {
            let leaf = order[slot];
            let t = self.primitives[leaf as usize].cast_ray(ray, best)?;
            Some((t, leaf))
        });
        found.map(|(t, leaf)| (leaf, t)).or(hinted)
    }
}

impl World {
    /// Lowers `best[k]` (row-major per pixel of `view`, initially its range) to the
    /// nearest hit of pixel k's ray: object-order, the same value as
    /// [`World::cast_ray`] of that pixel's ray (see `depth_render`).
    pub(crate) fn render_depth(&self, view: &View, best: &mut [f64]) {
        depth_render::render(view, &self.rays, &self.primitives, best);
    }
}

/// Signed distance from `p` to a BVH node's box: a lower bound of the signed distance to
/// anything inside it.
#[inline]
fn signed_aabb_distance(node: &BvhNode, p: &Vec3) -> f64 {
    let lo = node.mins().coords - p;
    let hi = p - node.maxs().coords;
    let outside = lo.sup(&hi).sup(&Vec3::zeros());
    let d = outside.norm();
    if d > 0.0 {
        d
    } else {
        // Inside: minus the distance to the nearest face.
        lo.sup(&hi).max()
    }
}
