//! A triangle-mesh obstacle: a parry `TriMesh` (with its own BVH, for point queries),
//! the ray-cast BVH ([`MeshBvh`]), and whether it is a closed solid or an open shell.

use std::collections::HashMap;

use aviary_interfaces::math::{Point3, Vec3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::{PointQuery, PointQueryWithLocation};
use parry3d_f64::shape::{TriMesh, TriMeshBuilderError, TriMeshFlags};

use super::mesh_bvh::MeshBvh;
use super::ray::PreparedRay;

/// A validated mesh obstacle.
#[derive(Clone)]
pub(crate) struct MeshObstacle {
    mesh: TriMesh,
    /// The ray-cast BVH (parry's serves the point queries); boxed to keep
    /// `Primitive` (an enum over all obstacle kinds) small.
    rays: Box<MeshBvh>,
    /// Closed and consistently wound (stored outward): it has an inside.
    solid: bool,
}

impl MeshObstacle {
    /// Builds the mesh; `vertices` and `triangles` must already be validated.
    ///
    /// A closed mesh is re-wound outward if needed (negative signed volume) and built
    /// with parry's pseudo-normals (`TriMeshFlags::ORIENTED`) for inside tests.
    pub fn new(vertices: &[Vec3], triangles: &[[u32; 3]]) -> Result<Self, TriMeshBuilderError> {
        let points: Vec<Point3> = vertices.iter().map(|v| Point3::from(*v)).collect();
        let mut indices = triangles.to_vec();
        let solid = is_closed(&indices) && {
            let volume = signed_volume(&points, &indices);
            if volume < 0.0 {
                for t in &mut indices {
                    t.swap(1, 2);
                }
            }
            volume != 0.0
        };
        let flags = if solid {
            TriMeshFlags::ORIENTED
        } else {
            TriMeshFlags::empty()
        };
        let rays = Box::new(MeshBvh::new(vertices, &indices));
        let mesh = TriMesh::with_flags(points, indices, flags)?;
        Ok(Self { mesh, rays, solid })
    }

    /// Bounding box [m], world.
    pub fn aabb(&self) -> Aabb {
        self.mesh.local_aabb()
    }

    /// Nearest surface point and signed distance [m] (negative inside a solid mesh).
    pub fn project(&self, p: &Point3) -> (f64, Point3) {
        if self.solid {
            let (proj, _) = self.mesh.project_local_point_and_get_location(p, false);
            let d = (p - proj.point).norm();
            (if proj.is_inside { -d } else { d }, proj.point)
        } else {
            let proj = self.mesh.project_local_point(p, false);
            ((p - proj.point).norm(), proj.point)
        }
    }

    /// True when `p` is inside a solid mesh (never for a shell).
    pub fn contains(&self, p: &Point3) -> bool {
        self.solid && self.mesh.contains_local_point(p)
    }

    /// Nearest hit distance [m] below `max_t`, through the ray-cast BVH.
    ///
    /// Solid meshes use solid semantics: when the first surface met is a back face the
    /// origin is inside, and the hit is at t = 0. Shells report the first crossing.
    pub fn cast_ray(&self, ray: &PreparedRay, max_t: f64) -> Option<f64> {
        match self.first_crossing(ray, max_t) {
            Some((t, front)) => Some(if self.solid && !front { 0.0 } else { t }),
            None if self.solid && self.origin_in_aabb(&ray.origin) => {
                // The exit may lie beyond `max_t` while the origin is inside.
                let (_, front) = self.first_crossing(ray, f64::INFINITY)?;
                (!front).then_some(0.0)
            }
            None => None,
        }
    }

    /// The first triangle crossing below `max_t`: (t, front face?).
    fn first_crossing(&self, ray: &PreparedRay, max_t: f64) -> Option<(f64, bool)> {
        self.rays.first_crossing(ray, max_t)
    }

    /// True when `origin` [m] is in (or on) the bounding box.
    pub fn origin_in_aabb(&self, origin: &Vec3) -> bool {
        self.mesh
            .local_aabb()
            .contains_local_point(&Point3::from(*origin))
    }

    /// Closed and consistently wound: it has an inside.
    pub fn is_solid(&self) -> bool {
        self.solid
    }

    /// The ray-cast BVH.
    pub fn ray_bvh(&self) -> &MeshBvh {
        &self.rays
    }
}

/// Every directed edge appears once and its reverse appears once.
fn is_closed(indices: &[[u32; 3]]) -> bool {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(indices.len() * 3);
    for t in indices {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    edges
        .iter()
        .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
}

/// Signed volume [m³] (positive when wound counter-clockwise seen from outside).
fn signed_volume(points: &[Point3], indices: &[[u32; 3]]) -> f64 {
    // Relative to one vertex, so far-away meshes keep their precision.
    let o = points.first().map_or(Vec3::zeros(), |p| p.coords);
    indices
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| points[i as usize].coords - o);
            a.dot(&b.cross(&c))
        })
        .sum::<f64>()
        / 6.0
}
