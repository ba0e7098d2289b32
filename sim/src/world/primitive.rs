//! A compiled obstacle: the parry shape and pose used for point queries, and the data
//! its closed-form ray test needs.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::{Point3, Pose, Quat, Vec3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::query::{PointProjection, PointQuery};
use parry3d_f64::shape::{Cuboid, Cylinder, TriMeshBuilderError};

use super::mesh::MeshObstacle;
use super::obstacle::ObstacleShape;
use super::ray::{self, PreparedRay};

/// One obstacle ready for queries. Built only from a validated [`ObstacleShape`].
#[derive(Clone)]
pub(crate) enum Primitive {
    /// Closed form throughout (parry's `Ball` projects its own centre to NaN).
    Sphere {
        center: Vec3,
        radius: f64,
    },
    Box {
        center: Vec3,
        half_extents: Vec3,
        cos_yaw: f64,
        sin_yaw: f64,
        pose: Pose,
        cuboid: Cuboid,
    },
    Cylinder {
        center: Vec3,
        radius: f64,
        half_height: f64,
        /// parry's cylinder axis is its local y: the pose turns y onto world z.
        pose: Pose,
        cylinder: Cylinder,
    },
    /// Closed form (rays) and Eberly's exact nearest point, from the interfaces type.
    Ellipsoid(Ellipsoid),
    Mesh(MeshObstacle),
}

impl Primitive {
    /// Compiles a shape that has passed [`ObstacleShape::validate`].
    pub fn new(shape: &ObstacleShape) -> Result<Self, TriMeshBuilderError> {
        Ok(match shape {
            ObstacleShape::Sphere { center, radius } => Self::Sphere {
                center: *center,
                radius: *radius,
            },
            ObstacleShape::Box {
                center,
                half_extents,
                yaw,
            } => Self::Box {
                center: *center,
                half_extents: *half_extents,
                cos_yaw: yaw.cos(),
                sin_yaw: yaw.sin(),
                pose: Pose::from_parts(
                    (*center).into(),
                    Quat::from_axis_angle(&Vec3::z_axis(), *yaw),
                ),
                cuboid: Cuboid::new(*half_extents),
            },
            ObstacleShape::Cylinder {
                center,
                radius,
                half_height,
            } => Self::Cylinder {
                center: *center,
                radius: *radius,
                half_height: *half_height,
                pose: cylinder_pose(center),
                cylinder: Cylinder::new(*half_height, *radius),
            },
            // Validated: the fields are an ellipsoid as `Ellipsoid::new` would build it.
            ObstacleShape::Ellipsoid {
                center,
                semi_axes,
                rotation,
            } => Self::Ellipsoid(Ellipsoid {
                center: *center,
                semi_axes: *semi_axes,
                rotation: *rotation,
            }),
            ObstacleShape::Mesh {
                vertices,
                triangles,
            } => Self::Mesh(MeshObstacle::new(vertices, triangles)?),
        })
    }

    /// World-frame bounding box.
    pub fn aabb(&self) -> Aabb {
        let around = |c: &Vec3, e: Vec3| Aabb::new((c - e).into(), (c + e).into());
        match self {
            Self::Sphere { center, radius, .. } => around(center, Vec3::repeat(*radius)),
            Self::Box {
                center,
                half_extents: h,
                cos_yaw: c,
                sin_yaw: s,
                ..
            } => around(
                center,
                Vec3::new(
                    c.abs() * h.x + s.abs() * h.y,
                    s.abs() * h.x + c.abs() * h.y,
                    h.z,
                ),
            ),
            Self::Cylinder {
                center,
                radius,
                half_height,
                ..
            } => around(center, Vec3::new(*radius, *radius, *half_height)),
            // Widened by a relative 1e-12 against rounding: the box must hold every
            // hit the closed-form ray test can report (the camera culls by it).
            Self::Ellipsoid(e) => around(&e.center, e.aabb_half_extents() * (1.0 + 1e-12)),
            Self::Mesh(mesh) => mesh.aabb(),
        }
    }

    /// Nearest hit distance [m] below `max_t` (solid semantics: 0 from inside).
    #[inline]
    pub fn cast_ray(&self, ray: &PreparedRay, max_t: f64) -> Option<f64> {
        match self {
            Self::Sphere { center, radius, .. } => ray::sphere(ray, center, *radius, max_t),
            Self::Box {
                center,
                half_extents,
                cos_yaw,
                sin_yaw,
                ..
            } => ray::yawed_box(ray, center, half_extents, *cos_yaw, *sin_yaw, max_t),
            Self::Cylinder {
                center,
                radius,
                half_height,
                ..
            } => ray::z_cylinder(ray, center, *radius, *half_height, max_t),
            Self::Ellipsoid(e) => ray::ellipsoid(ray, e, max_t),
            Self::Mesh(mesh) => mesh.cast_ray(ray, max_t),
        }
    }

    /// Signed distance [m] to the surface (negative inside) and the nearest surface point.
    pub fn project(&self, p: &Point3) -> (f64, Point3) {
        let signed = |proj: PointProjection| {
            let d = (p - proj.point).norm();
            (if proj.is_inside { -d } else { d }, proj.point)
        };
        match self {
            Self::Sphere { center, radius } => {
                let r = p.coords - center;
                let n = r.norm();
                // At the centre every direction is nearest: pick +z.
                let dir = if n > 0.0 { r / n } else { Vec3::z() };
                (n - radius, Point3::from(center + dir * *radius))
            }
            Self::Box { pose, cuboid, .. } => signed(cuboid.project_point(pose, p, false)),
            Self::Cylinder { pose, cylinder, .. } => signed(cylinder.project_point(pose, p, false)),
            Self::Ellipsoid(e) => {
                let (distance, point) = e.project(&p.coords);
                (distance, Point3::from(point))
            }
            Self::Mesh(mesh) => mesh.project(p),
        }
    }

    /// True when `p` is inside (or on) the solid; always false for a mesh shell.
    pub fn contains(&self, p: &Point3) -> bool {
        match self {
            Self::Sphere { center, radius } => {
                (p.coords - center).norm_squared() <= radius * radius
            }
            Self::Box { pose, cuboid, .. } => cuboid.contains_point(pose, p),
            Self::Cylinder { pose, cylinder, .. } => cylinder.contains_point(pose, p),
            Self::Ellipsoid(e) => e.implicit(&p.coords) <= 0.0,
            Self::Mesh(mesh) => mesh.contains(p),
        }
    }
}

/// Pose of a parry cylinder (axis = local y) whose axis is world z, centred at `center`.
pub(crate) fn cylinder_pose(center: &Vec3) -> Pose {
    Pose::from_parts(
        (*center).into(),
        Quat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::FRAC_PI_2),
    )
}
