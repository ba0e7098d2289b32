//! Attitude + thrust setpoint to the simulated flight controller.

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// Collective thrust and attitude setpoint (what PX4 accepts from an offboard
    /// computer). A command topic: exactly one publisher. Publisher: control.
    /// Consumers: sim (its flight controller), recorder.
    #[type_name = "aviary::AttitudeThrust"]
    pub struct AttitudeThrust {
        [""] pub header: Header,
        /// Collective thrust along body z.
        ["N"] pub thrust: f64,
        /// Desired attitude body → world, (w, x, y, z).
        [""] pub attitude: [f64; 4],
        /// Body-rate feed-forward.
        ["rad/s"] pub body_rate: [f64; 3],
    }
}
crate::impl_stamped!(AttitudeThrust);
