//! Perception: nearest obstacle and safe direction.

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// What sensing extracted from one cloud for the ch5 planner.
    /// Publisher: sensing. Consumers: planning, recorder.
    #[type_name = "aviary::Perception"]
    pub struct Perception {
        [""] pub header: Header,
        /// Distance d from the vehicle to the nearest obstacle point (+inf: none known).
        ["m"] pub distance: f64,
        /// ḋ, numerical derivative of `distance`.
        ["m/s"] pub distance_rate: f64,
        /// Nearest obstacle point, world ENU.
        ["m"] pub nearest_point: [f64; 3],
        /// Safe direction i_T (unit), world ENU; zero when no obstacle is known.
        [""] pub safe_direction: [f64; 3],
        /// Points in the cloud this was computed from.
        [""] pub cloud_points: u32,
        /// 1 when an obstacle is known (seen now or remembered), else 0.
        [""] pub obstacle_seen: u32,
        /// 1 when the heading ray (from the vehicle along its velocity) meets the known
        /// obstacle, else 0: the case split of the thesis's Γ (ch. 4, after eq.
        /// `equ:ch4:navigationLaw3D`).
        [""] pub heading_intersects: u32,
        /// Size of the pipeline's memory after this cloud: remembered points
        /// (`nearest_obstacle`), tracked obstacles (`ellipsoids`).
        [""] pub remembered_points: u32,
    }
}
crate::impl_stamped!(Perception);
