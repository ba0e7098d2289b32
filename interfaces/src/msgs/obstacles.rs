//! Obstacles sensing fitted to the cloud (thesis ch4 ellipsoids).

use super::Header;
use crate::zero_copy::*;

/// Most ellipsoids one [`Obstacles`] message carries (the nearest first).
pub const MAX_OBSTACLES: usize = 16;

/// `Obstacles::flags` bit: the heading ray `s + t a(τ)`, t > 0, meets the nearest fitted
/// ellipsoid (the case split of Γ in eq. `equ:ch4:navigationLaw3D`).
pub const OBSTACLES_HEADING_INTERSECTS: u32 = 1;

crate::message! {
    /// One ellipsoid fitted to one obstacle's points (eq. `equ:ch4:ellipsoid`).
    #[type_name = "aviary::FittedEllipsoid"]
    pub struct FittedEllipsoid {
        /// Centre, world ENU.
        ["m"] pub center: [f64; 3],
        /// Semi-axis lengths along the ellipsoid's own x, y, z axes.
        ["m"] pub semi_axes: [f64; 3],
        /// Orientation quaternion ellipsoid → world, (w, x, y, z).
        [""] pub orientation: [f64; 4],
        /// Tracking id (stable while the obstacle is observed or remembered).
        [""] pub id: u32,
        /// Points the fit used.
        [""] pub points: u32,
    }
}

crate::message! {
    /// What the `ellipsoids` perception pipeline extracted from one cloud: every
    /// tracked obstacle as a fitted ellipsoid, and for the nearest one `d_i`, `ḋ_i`, the
    /// nearest point, `T_i` (subsection `ch4:Ti`) and whether the heading meets it.
    /// Published just before the vehicle's perception of the same frame.
    /// Publisher: sensing. Consumers: planning (ch4), recorder, tools.
    #[type_name = "aviary::Obstacles"]
    pub struct Obstacles {
        [""] pub header: Header,
        /// `d_i`: distance from the vehicle to the nearest fitted surface (+inf: none).
        ["m"] pub distance: f64,
        /// `ḋ_i`.
        ["m/s"] pub distance_rate: f64,
        /// Nearest point of the nearest fitted ellipsoid, world ENU.
        ["m"] pub nearest_point: [f64; 3],
        /// `T_i` (unit), world ENU; zero when no obstacle is known.
        [""] pub tangent: [f64; 3],
        /// The heading `a(τ)` the tangent and the intersection test used (unit), world ENU.
        [""] pub heading: [f64; 3],
        /// Id of the nearest ellipsoid (`u32::MAX`: none).
        [""] pub nearest: u32,
        /// `OBSTACLES_HEADING_INTERSECTS`.
        [""] pub flags: u32,
        /// Valid entries of `ellipsoids`.
        [""] pub count: u32,
        /// Points in the cloud this was computed from.
        [""] pub cloud_points: u32,
        /// The tracked ellipsoids, nearest first; entries past `count` are zero.
        [""] pub ellipsoids: [FittedEllipsoid; 16],
    }
}
crate::impl_stamped!(Obstacles);

impl Obstacles {
    /// The valid ellipsoids.
    pub fn ellipsoids(&self) -> &[FittedEllipsoid] {
        &self.ellipsoids[..(self.count as usize).min(MAX_OBSTACLES)]
    }

    /// An obstacle is known.
    pub fn has_obstacle(&self) -> bool {
        self.nearest != u32::MAX
    }
}
