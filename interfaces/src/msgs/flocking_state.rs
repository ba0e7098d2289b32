//! One agent's flocking-law internals per step: the element of `swarm/flocking`.

use crate::zero_copy::*;

crate::message! {
    /// What the ch8 law computed for agent `vehicle` at this step, for inspection and
    /// for checking the recording against the thesis (the Lyapunov function eq.
    /// `equ:ch8:lyap` needs `U_i`, `Θ_f` and `Θ̇_f`). Element of `swarm/flocking`
    /// (publisher: consensus; consumers: recorder, tools).
    #[type_name = "aviary::FlockingState"]
    pub struct FlockingState {
        /// `U_i` (eq. `equ:ch8:potential_function`, without the obstacle term).
        [""] pub potential: f64,
        /// `f̃_i` (eq. `equ:ch8:nsbEqFinal`), world ENU.
        [""] pub field: [f64; 3],
        /// `f_{i,α}`, `f_{i,G}`, `f_{i,O}` (eqs. sep, goal and obs gradients).
        [""] pub f_alpha: [f64; 3],
        [""] pub f_goal: [f64; 3],
        [""] pub f_obstacle: [f64; 3],
        /// `‖ξ‖` (eq. `equ:ch8:xiBound`).
        [""] pub xi_norm: f64,
        /// `Θ_f`, `Θ̇_f`, `Θ̈_f` of `f̃_i`.
        ["rad"] pub theta_f: [f64; 2],
        ["rad/s"] pub theta_f_rate: [f64; 2],
        ["rad/s^2"] pub theta_f_accel: [f64; 2],
        [""] pub vehicle: u32,
        /// Neighbours whose beacons were used (`|N_i|`).
        [""] pub neighbours: u32,
    }
}
