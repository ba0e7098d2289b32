//! Obstacle descriptions (raw, as a scenario states them) and their validation.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::{Rot3, Vec3};

/// One static obstacle, world frame ENU (z up), lengths in [m].
///
/// This is the raw description; [`ObstacleShape::validate`] checks it and
/// [`crate::world::World::new`] turns a list of them into queryable geometry.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ObstacleShape {
    /// Solid ball.
    Sphere {
        /// Centre [m], world.
        center: Vec3,
        /// Radius [m], > 0.
        radius: f64,
    },
    /// Solid box, rotated by `yaw` about the world z axis through its centre.
    Box {
        /// Centre [m], world.
        center: Vec3,
        /// Half extents along the box's own x, y, z axes [m], each > 0.
        half_extents: Vec3,
        /// Rotation about world z [rad] (0: box axes = world axes).
        yaw: f64,
    },
    /// Solid circular cylinder with its axis along world z.
    Cylinder {
        /// Centre of the axis segment [m], world.
        center: Vec3,
        /// Radius [m], > 0.
        radius: f64,
        /// Half the height along z [m], > 0.
        half_height: f64,
    },
    /// Solid ellipsoid { x : ‖diag(1/a, 1/b, 1/c) Rᵀ(x − center)‖ ≤ 1 } (thesis eq.
    /// `equ:ch4:ellipsoid`), exact (closed-form rays, exact nearest point; see
    /// [`aviary_interfaces::geometry::Ellipsoid`]).
    Ellipsoid {
        /// Centre [m], world.
        center: Vec3,
        /// Semi-axis lengths (a, b, c) along the ellipsoid's own x, y, z axes [m],
        /// each > 0 (the thesis's principal axes are 2a, 2b, 2c).
        semi_axes: Vec3,
        /// Orientation, ellipsoid → world (identity: axes = world axes).
        rotation: Rot3,
    },
    /// Triangle mesh, vertices in the world frame [m].
    ///
    /// A mesh whose triangles close up (every edge shared by exactly two triangles,
    /// with opposite winding) is a *solid*: points inside it are inside the obstacle
    /// (negative distance, `contains` true), whichever way it is wound. Any other mesh
    /// (a tunnel tube, a wall patch) is a zero-thickness *shell*: distances are
    /// unsigned and nothing is ever inside it.
    Mesh {
        /// Vertex positions [m], world.
        vertices: Vec<Vec3>,
        /// Triangles as indices into `vertices`.
        triangles: Vec<[u32; 3]>,
    },
}

/// Why an [`ObstacleShape`] is not valid. `field` names the offending field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ObstacleError {
    /// A scalar or vector component is NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NotFinite {
        /// The offending field, e.g. `sphere.center.x`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A length that must be strictly positive is not.
    #[error("{field} must be > 0 [m], got {value}")]
    NotPositive {
        /// The offending field, e.g. `cylinder.radius`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A rotation matrix has a non-finite entry or is not a proper rotation.
    #[error("{field} must be a finite rotation matrix (orthonormal, det 1)")]
    NotRotation {
        /// The offending field, e.g. `ellipsoid.rotation`.
        field: &'static str,
    },
    /// `mesh.vertices` is empty.
    #[error("mesh.vertices is empty")]
    EmptyVertices,
    /// `mesh.triangles` is empty.
    #[error("mesh.triangles is empty")]
    EmptyTriangles,
    /// A vertex has a NaN or infinite coordinate.
    #[error("mesh.vertices[{vertex}] has a non-finite coordinate")]
    NonFiniteVertex {
        /// Index of the vertex.
        vertex: usize,
    },
    /// A triangle references a vertex that does not exist.
    #[error("mesh.triangles[{triangle}] references vertex {index}, but there are {vertex_count} vertices")]
    IndexOutOfRange {
        /// Index of the triangle.
        triangle: usize,
        /// The out-of-range vertex index.
        index: u32,
        /// `vertices.len()`.
        vertex_count: usize,
    },
    /// A triangle uses the same vertex twice.
    #[error("mesh.triangles[{triangle}] repeats vertex {index}")]
    DegenerateTriangle {
        /// Index of the triangle.
        triangle: usize,
        /// The repeated vertex index.
        index: u32,
    },
}

impl ObstacleShape {
    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ObstacleError> {
        match self {
            Self::Sphere { center, radius } => {
                finite3(
                    center,
                    ["sphere.center.x", "sphere.center.y", "sphere.center.z"],
                )?;
                positive(*radius, "sphere.radius")
            }
            Self::Box {
                center,
                half_extents,
                yaw,
            } => {
                finite3(center, ["box.center.x", "box.center.y", "box.center.z"])?;
                positive(half_extents.x, "box.half_extents.x")?;
                positive(half_extents.y, "box.half_extents.y")?;
                positive(half_extents.z, "box.half_extents.z")?;
                finite(*yaw, "box.yaw")
            }
            Self::Cylinder {
                center,
                radius,
                half_height,
            } => {
                finite3(
                    center,
                    [
                        "cylinder.center.x",
                        "cylinder.center.y",
                        "cylinder.center.z",
                    ],
                )?;
                positive(*radius, "cylinder.radius")?;
                positive(*half_height, "cylinder.half_height")
            }
            Self::Ellipsoid {
                center,
                semi_axes,
                rotation,
            } => {
                finite3(
                    center,
                    [
                        "ellipsoid.center.x",
                        "ellipsoid.center.y",
                        "ellipsoid.center.z",
                    ],
                )?;
                positive(semi_axes.x, "ellipsoid.semi_axes.x")?;
                positive(semi_axes.y, "ellipsoid.semi_axes.y")?;
                positive(semi_axes.z, "ellipsoid.semi_axes.z")?;
                // Centre and semi-axes are checked above (with `ellipsoid.` names), so
                // what `Ellipsoid::new` can still refuse is the rotation.
                Ellipsoid::new(*center, *semi_axes, *rotation)
                    .map(|_| ())
                    .map_err(|_| ObstacleError::NotRotation {
                        field: "ellipsoid.rotation",
                    })
            }
            Self::Mesh {
                vertices,
                triangles,
            } => validate_mesh(vertices, triangles),
        }
    }
}

impl From<Ellipsoid> for ObstacleShape {
    /// The obstacle of a (checked) interfaces ellipsoid.
    fn from(e: Ellipsoid) -> Self {
        Self::Ellipsoid {
            center: e.center,
            semi_axes: e.semi_axes,
            rotation: e.rotation,
        }
    }
}

fn validate_mesh(vertices: &[Vec3], triangles: &[[u32; 3]]) -> Result<(), ObstacleError> {
    if vertices.is_empty() {
        return Err(ObstacleError::EmptyVertices);
    }
    if triangles.is_empty() {
        return Err(ObstacleError::EmptyTriangles);
    }
    if let Some(vertex) = vertices
        .iter()
        .position(|v| !v.iter().all(|c| c.is_finite()))
    {
        return Err(ObstacleError::NonFiniteVertex { vertex });
    }
    for (triangle, tri) in triangles.iter().enumerate() {
        for (k, &index) in tri.iter().enumerate() {
            if index as usize >= vertices.len() {
                return Err(ObstacleError::IndexOutOfRange {
                    triangle,
                    index,
                    vertex_count: vertices.len(),
                });
            }
            if tri[..k].contains(&index) {
                return Err(ObstacleError::DegenerateTriangle { triangle, index });
            }
        }
    }
    Ok(())
}

fn finite(value: f64, field: &'static str) -> Result<(), ObstacleError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ObstacleError::NotFinite { field, value })
    }
}

fn finite3(v: &Vec3, fields: [&'static str; 3]) -> Result<(), ObstacleError> {
    for (value, field) in v.iter().zip(fields) {
        finite(*value, field)?;
    }
    Ok(())
}

/// Strictly positive and finite (NaN and +inf are reported as not finite).
fn positive(value: f64, field: &'static str) -> Result<(), ObstacleError> {
    finite(value, field)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ObstacleError::NotPositive { field, value })
    }
}
