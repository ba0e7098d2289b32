//! Pure geometry shared by the simulator world and the planners (f64, no IPC).
//!
//! - [`Ellipsoid`]: the solid ellipsoid of thesis chapter 4 (eq. `equ:ch4:ellipsoid`),
//!   with its implicit function h₁, closed-form ray interval, exact nearest surface
//!   point (Eberly 2013) and exact bounding box.
//! - [`rotation_from_rpy_deg`]: roll, pitch, yaw [deg] as scenario files give them.

mod ellipsoid;
mod ellipsoid_nearest;
mod rotation;

pub use ellipsoid::{Ellipsoid, EllipsoidError};
pub use rotation::rotation_from_rpy_deg;
