//! Parameters of the chapter-8 flocking law under the thesis's names: the `[strategy]`
//! table of a `kind = "flocking"` scenario (scenario keys in brackets below), with one
//! set of defaults and one validator ([`FlockingParams::validate`]) plus the gain
//! condition that depends on the run ([`FlockingParams::check_kv`]).
//!
//! Defaults: the `n = 4` case of §`sec:ch8:simulation` (`k_ij = 0.6`, `k_G = 0.5`,
//! `k_O = 1`, `k_v = 2.5`, `K1 = 0.25 I`, `K2 = 2 I`, `d_s = 1`, `C = 5.5`, `d_ij = 5`,
//! `q_G = [50, 50, 80]`, `R_G = 10`, every neighbour in range) plus choices for what the
//! thesis leaves open (`γ` of both region functions, the clamps on `Θ̇_f`, `Θ̈_f`), each
//! justified on its field.

use aviary_interfaces::scenario::FieldError;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::orientation::Dims;

/// Which delivered beacons make up the neighbourhood `N_i` of eq.
/// `equ:ch8:comm_neighborhood`.
///
/// Scenario key `neighbours`: `"all"` or `{ nearest = 2 }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum Neighbours {
    /// Every beacon the radio delivered (`N_i` = the agents within `r_c`, eq.
    /// `equ:ch8:comm_neighborhood`). The default (the thesis's `n = 4` case).
    #[default]
    All,
    /// The `k` nearest delivered beacons (ties by vehicle index): remark
    /// `rem:ch8:local_min`, used with `k = 2` in the thesis's `n = 20` and `n = 100`
    /// cases. `k` in 1–4095.
    Nearest(u32),
}

/// Most neighbours `nearest` may ask for (`MAX_AGENTS − 1`).
pub const MAX_NEAREST: u32 = 4095;

/// Parameters of the chapter-8 flocking law (thesis ch. 8 names). Validate with
/// [`FlockingParams::validate`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FlockingParams {
    /// `k_ij` [m/s²] (`k_ij`): gain of the inter-agent force (eq.
    /// `equ:ch8:sep_gradient`), the same for every pair. Default 0.6 (thesis n = 4);
    /// in (0, 100].
    pub k_ij: f64,
    /// `k_G` [m/s²] (`k_G`): gain of the goal force (eq. `equ:ch8:goal_gradient`).
    /// Default 0.5; in (0, 100].
    #[serde(rename = "k_G")]
    pub k_g: f64,
    /// `k_O` [m/s²] (`k_O`): gain of the obstacle force (eq. `equ:ch8:obs_gradient`).
    /// Default 1.0; in (0, 100].
    #[serde(rename = "k_O")]
    pub k_o: f64,
    /// `k_v` [m/s²] (`k_v`): speed damping of eq. `equ:ch8:control`. Default 2.5; in
    /// (0, 1000]. Must also satisfy the run-dependent condition of
    /// [`FlockingParams::check_kv`].
    pub k_v: f64,
    /// `K1 = diag(K1[0], K1[1])` [rad/s²] (`K1`): orientation-error gain on `[θ, ψ]`
    /// (eq. `equ:ch8:control`). Default `[0.25, 0.25]`; each in (0, 100].
    #[serde(rename = "K1")]
    pub k1: [f64; 2],
    /// `K2 = diag(K2[0], K2[1])` [rad/s²] (`K2`): orientation-rate-error gain. Default
    /// `[2, 2]`; each in (0, 100].
    #[serde(rename = "K2")]
    pub k2: [f64; 2],
    /// `d_ij` [m] (`d_ij`): desired inter-agent distance (objective G2). Default 5.0;
    /// in (0, 1e4].
    pub d_ij: f64,
    /// `d_s` [m] (`d_s`): safety margin (objective G3, `‖q_i − q_j‖ > d_s`; also the
    /// margin to obstacles of Theorem `thm:ch8:main_result` (iv)). Default 1.0; in
    /// (0, `d_ij`).
    pub d_s: f64,
    /// `C` [m] (`C`): radius of the critical region around an obstacle's closest point
    /// (`‖q_i − q*‖ ≤ C`): `f_OA` is a task only inside it. Default 5.5; in (`d_s`, 1e4]
    /// (a critical region inside the safety margin could not keep the margin).
    #[serde(rename = "C")]
    pub c: f64,
    /// `γ` [1/m] of `Γ_G` (eq. `equ:regionFunction`, `gamma_goal`). The thesis gives no
    /// value. Default 1.0: `Γ_G` goes from 0.98 to 0.02 over the 4 m around the goal
    /// boundary, narrow against `R_G` = 10 m (the force vanishes well inside the goal
    /// region, as `Γ_G = 0` for `q_iG ≤ R_G` asks) and wide against a step's travel
    /// (≤ 0.2 m at dt = 0.1 s), so the force fades smoothly. In (0, 100].
    pub gamma_goal: f64,
    /// `γ` [1/m] of `Γ_O` (`gamma_obstacle`). Default 1.0: `Γ_O = 0.5` at the edge of
    /// the critical region (`‖q_i − q*‖ = C`) and 0.99 at 2.3 m inside it, i.e. full
    /// strength from 3.2 m on at the defaults, well before the margin `d_s` = 1 m.
    /// In (0, 100].
    pub gamma_obstacle: f64,
    /// `λ` [m/s²] (`nsb_damping`): damping of the null-space projectors (see
    /// [`crate::null_space`], deviation 2): a task of size `s` takes priority with weight
    /// `s²/(s² + λ²)`, so the projector fades to `I` as its task vanishes instead of
    /// jumping with the direction of a vanishing force. 0 = the thesis's exact
    /// projectors (with the corrected `N2`), which make `Θ_f` chatter on the α-lattice
    /// and stall the flock short of the goal (test
    /// `closed_loop_tests::exact_projectors_stall_the_flock`). Default 0.1: a sixth of
    /// one pair's largest force `k_ij` and a fifth of `k_G`, so the formation task has
    /// ≥ 80 % priority once `‖f_α‖ ≥ 0.2` (a pair error of ≈ 0.34 m) and yields to the
    /// goal within a quasi α-lattice of ≈ 0.1 m (remark `rem:ch8:local_min`); an active
    /// obstacle task (`‖f_OA‖ ≥ k_O/2` = 0.5) keeps ≥ 96 %. In [0, 100].
    pub nsb_damping: f64,
    /// `q_G` [m], world ENU: centre of the goal ball. Not a `[strategy]` key: the
    /// mission's goal region is `[swarm] goal` (the sim reports arrival against the
    /// same ball), filled in by `laws::flocking_setup`. Default `[50, 50, 80]`; each
    /// |x| ≤ 1e6.
    #[serde(skip)]
    pub goal_center: [f64; 3],
    /// `R_G` [m]: radius of the goal ball, from `[swarm] goal_radius` (as
    /// `goal_center`). Default 10; in (0, 1e5].
    #[serde(skip)]
    pub goal_radius: f64,
    /// Which delivered beacons form `N_i`. Default [`Neighbours::All`].
    pub neighbours: Neighbours,
    /// `m`: 2 (planar, `Θ = [0, ψ]`) or 3. Not a `[strategy]` key: it is the agents'
    /// model's `dims` (`[swarm.model]`), filled in by `laws::flocking_setup`.
    /// Default 3 (the thesis simulations).
    #[serde(skip)]
    pub dims: u8,
    /// Clamp [rad/s] (`theta_f_rate_max`) on each component of `Θ̇_f`, computed by a
    /// backward difference of `Θ_f` over the step (the thesis leaves its computation
    /// open). Default 1.0 rad/s: a smooth field turns at about `v/ρ` (speeds of a
    /// fraction of a m/s, radii of metres: ≤ 0.1 rad/s), faster only where `ψ_f` is
    /// ill-conditioned (`f̃` near vertical, `ψ̇_f ∝ 1/cos θ_f`, or small), so the clamp
    /// acts on ≤ 1 % of the steps of the closed-loop tests' runs, and when `f̃`
    /// jumps (a neighbour enters, the critical region is entered), where the raw
    /// difference would be up to `π/dt` = 31 rad/s. Where it acts the feed-forward lags
    /// and `V` may rise (the closed-loop tests bound that); in a sweep over starts,
    /// 0.5 rad/s doubled that rise. In (0, 100].
    pub theta_f_rate_max: f64,
    /// Clamp [rad/s²] (`theta_f_accel_max`) on each component of `Θ̈_f` (backward
    /// difference of the clamped `Θ̇_f`). Default 1.0 rad/s²: below the feedback's own
    /// bound `K1 + K2` = 2.25 rad/s², so a jump of `f̃` cannot make the feed-forward
    /// dominate `α` (`‖α‖ ≤ √2 (1 + 2.25)` rad/s² at the defaults). In (0, 1000].
    pub theta_f_accel_max: f64,
}

impl Default for FlockingParams {
    fn default() -> Self {
        Self {
            k_ij: 0.6,
            k_g: 0.5,
            k_o: 1.0,
            k_v: 2.5,
            k1: [0.25, 0.25],
            k2: [2.0, 2.0],
            d_ij: 5.0,
            d_s: 1.0,
            c: 5.5,
            gamma_goal: 1.0,
            gamma_obstacle: 1.0,
            nsb_damping: 0.1,
            goal_center: [50.0, 50.0, 80.0],
            goal_radius: 10.0,
            neighbours: Neighbours::All,
            dims: 3,
            theta_f_rate_max: 1.0,
            theta_f_accel_max: 1.0,
        }
    }
}

/// `Err(FieldError)` for `field` unless `value` is finite and `ok`.
fn require(field: &str, value: f64, ok: bool, requirement: &str) -> Result<(), FieldError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("{value}: must be {requirement}"),
        ))
    }
}

fn in_range(field: &str, value: f64, max: f64) -> Result<(), FieldError> {
    require(
        field,
        value,
        value > 0.0 && value <= max,
        &format!("finite, in (0, {max}]"),
    )
}

impl FlockingParams {
    /// Checks every field's range, then `d_s < d_ij` and `d_s < C`; the error names the
    /// first offending field by its scenario key (`k_G`, `K1[1]`, `neighbours.nearest`).
    pub fn validate(&self) -> Result<(), FieldError> {
        in_range("k_ij", self.k_ij, 100.0)?;
        in_range("k_G", self.k_g, 100.0)?;
        in_range("k_O", self.k_o, 100.0)?;
        in_range("k_v", self.k_v, 1000.0)?;
        for (name, gains) in [("K1", self.k1), ("K2", self.k2)] {
            for (k, g) in gains.iter().enumerate() {
                in_range(&format!("{name}[{k}]"), *g, 100.0)?;
            }
        }
        in_range("d_ij", self.d_ij, 1e4)?;
        in_range("d_s", self.d_s, 1e4)?;
        in_range("C", self.c, 1e4)?;
        in_range("gamma_goal", self.gamma_goal, 100.0)?;
        in_range("gamma_obstacle", self.gamma_obstacle, 100.0)?;
        require(
            "nsb_damping",
            self.nsb_damping,
            (0.0..=100.0).contains(&self.nsb_damping),
            "finite, in [0, 100]",
        )?;
        for (k, x) in self.goal_center.iter().enumerate() {
            require(
                &format!("goal_center[{k}]"),
                *x,
                x.abs() <= 1e6,
                "finite, |x| ≤ 1e6 m",
            )?;
        }
        in_range("goal_radius", self.goal_radius, 1e5)?;
        if let Neighbours::Nearest(k) = self.neighbours {
            if k == 0 || k > MAX_NEAREST {
                return Err(FieldError::new(
                    "neighbours.nearest",
                    format!("{k}: must be in 1–{MAX_NEAREST}"),
                ));
            }
        }
        if self.dims != 2 && self.dims != 3 {
            return Err(FieldError::new(
                "dims",
                format!("{}: must be 2 or 3", self.dims),
            ));
        }
        in_range("theta_f_rate_max", self.theta_f_rate_max, 100.0)?;
        in_range("theta_f_accel_max", self.theta_f_accel_max, 1000.0)?;
        require(
            "d_s",
            self.d_s,
            self.d_s < self.d_ij,
            &format!("< d_ij ({})", self.d_ij),
        )?;
        require(
            "C",
            self.c,
            self.c > self.d_s,
            &format!("> d_s ({})", self.d_s),
        )?;
        Ok(())
    }

    /// The workspace dimension (`dims` = 2 → [`Dims::Two`], anything else → `Three`;
    /// [`FlockingParams::validate`] admits only 2 and 3).
    pub fn dims(&self) -> Dims {
        if self.dims == 2 {
            Dims::Two
        } else {
            Dims::Three
        }
    }

    /// The most neighbours an agent can have when up to `max_delivered` beacons reach
    /// it (`n − 1` for `n` agents): `min(k, max_delivered)` for `nearest = k`.
    pub fn max_neighbours(&self, max_delivered: usize) -> usize {
        match self.neighbours {
            Neighbours::All => max_delivered,
            Neighbours::Nearest(k) => (k as usize).min(max_delivered),
        }
    }

    /// The gain condition on `k_v` that makes `V̇ ≤ 0` (eq. `equ:ch8:Wdot_nd2`):
    /// `k_v > ‖ξ‖` for every reachable `ξ` (eq. `equ:ch8:controlCondition_general_form`).
    ///
    /// * When the world may have obstacles (`obstacles_possible`), `f_OA` can be the top
    ///   task and `‖ξ‖ ≤ ‖f_α‖ + ‖f_G‖ ≤ k_G + |N_i| k_ij`: eq.
    ///   `equ:ch8:controlCondition`, with `|N_i| ≤` [`FlockingParams::max_neighbours`]
    ///   of `max_delivered` (pass `n − 1`).
    /// * Without obstacles `f1 ≡ 0`, so `ξ = −ĝĝᵀ f_G` with `ĝ = f̄_α` and
    ///   `‖ξ‖ ≤ ‖f_G‖ < k_G`: the condition is `k_v > k_G`. (This is why the thesis's
    ///   `n = 20`/`100` gains, `k_v = 2 < k_G + 2 k_ij = 2.75`, are still valid there:
    ///   those runs have no obstacles.)
    ///
    /// The error names `k_v`, its value, the bound and the terms that set it.
    pub fn check_kv(
        &self,
        max_delivered: usize,
        obstacles_possible: bool,
    ) -> Result<(), FieldError> {
        let (bound, terms) = if obstacles_possible {
            let n = self.max_neighbours(max_delivered);
            (
                self.k_g + n as f64 * self.k_ij,
                format!(
                    "k_G + |N_i| k_ij = {} + {n} × {} (eq. equ:ch8:controlCondition: \
                     the world may have obstacles, so f_OA can be the top task)",
                    self.k_g, self.k_ij
                ),
            )
        } else {
            (
                self.k_g,
                format!(
                    "k_G = {} (eq. equ:ch8:controlCondition_general_form with no \
                     obstacles: ‖ξ‖ ≤ ‖f_G‖ ≤ k_G)",
                    self.k_g
                ),
            )
        };
        if self.k_v.is_finite() && self.k_v > bound {
            Ok(())
        } else {
            Err(FieldError::new(
                "k_v",
                format!("{}: must exceed {bound} = {terms}", self.k_v),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_thesis_n4_values_and_valid() {
        let p = FlockingParams::default();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(
            (p.k_ij, p.k_g, p.k_o, p.k_v, p.k1, p.k2, p.d_s, p.c, p.d_ij),
            (0.6, 0.5, 1.0, 2.5, [0.25; 2], [2.0; 2], 1.0, 5.5, 5.0)
        );
        assert_eq!((p.goal_center, p.goal_radius), ([50.0, 50.0, 80.0], 10.0));
        assert_eq!(p.dims(), Dims::Three);
        // n = 4 with an obstacle: k_v = 2.5 > 0.5 + 3 × 0.6 = 2.3.
        assert_eq!(p.check_kv(3, true), Ok(()));
    }

    #[test]
    fn parses_the_scenario_table_with_thesis_names() {
        let p: FlockingParams = toml::from_str(
            "k_ij = 1.0\nk_G = 0.75\nk_v = 2.0\nK1 = [1.0, 2.5]\nK2 = [2.0, 2.0]\n\
             neighbours = { nearest = 2 }\nC = 3.0\n",
        )
        .expect("parses");
        assert_eq!((p.k_ij, p.k_g, p.k_v, p.k1), (1.0, 0.75, 2.0, [1.0, 2.5]));
        assert_eq!(
            (p.neighbours, p.dims(), p.c),
            (Neighbours::Nearest(2), Dims::Three, 3.0)
        );
        // The goal region and `m` come from `[swarm]`, not from `[strategy]`.
        for key in [
            "dims = 2",
            "goal_radius = 3.0",
            "goal_center = [0.0, 0.0, 0.0]",
        ] {
            assert!(toml::from_str::<FlockingParams>(key).is_err(), "{key}");
        }
        assert_eq!(p.validate(), Ok(()));
        let all: FlockingParams = toml::from_str("neighbours = \"all\"").expect("parses");
        assert_eq!(all.neighbours, Neighbours::All);
        assert!(toml::from_str::<FlockingParams>("kv = 1.0").is_err());
        assert!(toml::from_str::<FlockingParams>("neighbours = \"some\"").is_err());
    }

    #[test]
    fn thesis_n20_gains_are_valid_without_obstacles_only() {
        let p = FlockingParams {
            k_ij: 1.0,
            k_g: 0.75,
            k_v: 2.0,
            k1: [1.0, 2.5],
            neighbours: Neighbours::Nearest(2),
            ..FlockingParams::default()
        };
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.check_kv(19, false), Ok(()));
        let e = p.check_kv(19, true).expect_err("2 < 0.75 + 2 × 1");
        assert_eq!(e.field, "k_v");
        assert!(
            e.message.contains("2.75") && e.message.contains("2: must exceed"),
            "{e}"
        );
        assert!(e.message.contains("obstacles"));
        // |N_i| is bounded by n − 1 as well as by nearest k.
        assert_eq!(p.max_neighbours(1), 1);
        let low = FlockingParams { k_v: 0.7, ..p };
        let e = low.check_kv(19, false).expect_err("0.7 < k_G");
        assert!(e.message.contains("k_G = 0.75"), "{e}");
        assert!(FlockingParams { k_v: f64::NAN, ..p }
            .check_kv(3, false)
            .is_err());
    }

    #[test]
    fn every_field_is_bounded() {
        let d = FlockingParams::default();
        let bad: Vec<(FlockingParams, &str)> = vec![
            (FlockingParams { k_ij: 0.0, ..d }, "k_ij"),
            (
                FlockingParams {
                    k_ij: f64::NAN,
                    ..d
                },
                "k_ij",
            ),
            (FlockingParams { k_g: -1.0, ..d }, "k_G"),
            (FlockingParams { k_g: 1e3, ..d }, "k_G"),
            (
                FlockingParams {
                    k_o: f64::INFINITY,
                    ..d
                },
                "k_O",
            ),
            (FlockingParams { k_v: 1e9, ..d }, "k_v"),
            (
                FlockingParams {
                    k1: [0.25, 0.0],
                    ..d
                },
                "K1[1]",
            ),
            (
                FlockingParams {
                    k2: [f64::NAN, 2.0],
                    ..d
                },
                "K2[0]",
            ),
            (FlockingParams { d_ij: 0.0, ..d }, "d_ij"),
            (FlockingParams { d_s: 5.0, ..d }, "d_s"),
            (FlockingParams { d_s: -1.0, ..d }, "d_s"),
            (FlockingParams { c: 0.5, ..d }, "C"),
            (FlockingParams { c: 1e5, ..d }, "C"),
            (
                FlockingParams {
                    gamma_goal: 0.0,
                    ..d
                },
                "gamma_goal",
            ),
            (
                FlockingParams {
                    gamma_obstacle: 1e3,
                    ..d
                },
                "gamma_obstacle",
            ),
            (
                FlockingParams {
                    nsb_damping: -0.1,
                    ..d
                },
                "nsb_damping",
            ),
            (
                FlockingParams {
                    nsb_damping: f64::NAN,
                    ..d
                },
                "nsb_damping",
            ),
            (
                FlockingParams {
                    goal_center: [0.0, f64::NAN, 0.0],
                    ..d
                },
                "goal_center[1]",
            ),
            (
                FlockingParams {
                    goal_center: [0.0, 0.0, 2e6],
                    ..d
                },
                "goal_center[2]",
            ),
            (
                FlockingParams {
                    goal_radius: 0.0,
                    ..d
                },
                "goal_radius",
            ),
            (
                FlockingParams {
                    neighbours: Neighbours::Nearest(0),
                    ..d
                },
                "neighbours.nearest",
            ),
            (
                FlockingParams {
                    neighbours: Neighbours::Nearest(5000),
                    ..d
                },
                "neighbours.nearest",
            ),
            (FlockingParams { dims: 4, ..d }, "dims"),
            (
                FlockingParams {
                    theta_f_rate_max: 0.0,
                    ..d
                },
                "theta_f_rate_max",
            ),
            (
                FlockingParams {
                    theta_f_accel_max: f64::NAN,
                    ..d
                },
                "theta_f_accel_max",
            ),
        ];
        for (p, field) in bad {
            let e = p.validate().expect_err(field);
            assert_eq!(e.field, field, "{e}");
        }
    }
}
