//! Tests of the `nonholonomic_accel` flow by its defining properties.

use super::*;
use crate::dynamics::rk4::rk4_step;
use aviary_interfaces::math::nalgebra::{Vector3, Vector4};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

const SPATIAL: NonholonomicAccelLimits = NonholonomicAccelLimits {
    a_max: 20.0,
    alpha_max: 50.0,
    dims: Dims::Spatial,
};
const PLANAR: NonholonomicAccelLimits = NonholonomicAccelLimits {
    dims: Dims::Planar,
    ..SPATIAL
};

fn start() -> NonholonomicAccelState {
    NonholonomicAccelState {
        position: Vec3::new(5.0, 12.0, 2.0),
        speed: 1.5,
        angles: [0.3, -0.7],
        rates: [0.2, -0.4],
    }
}

fn input(a: f64, alpha: [f64; 2]) -> NonholonomicAccelInput {
    NonholonomicAccelInput {
        acceleration: a,
        angular_acceleration: alpha,
    }
}

/// The full model `ẋ = F(x)`, x = (q, v, θ, ψ, Ω_θ, Ω_ψ), under a held `τ`, by
/// plain RK4 on all eight states: the reference of the exact-in-time step.
fn reference(
    s: &NonholonomicAccelState,
    u: &NonholonomicAccelInput,
    dt: f64,
    n: u32,
) -> NonholonomicAccelState {
    type X = aviary_interfaces::math::nalgebra::SVector<f64, 8>;
    let f = |x: &X| {
        let r = direction([x[4], x[5]]);
        let mut d = X::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&(r * x[3]));
        d[3] = u.acceleration;
        d[4] = x[6];
        d[5] = x[7];
        d[6] = u.angular_acceleration[0];
        d[7] = u.angular_acceleration[1];
        d
    };
    let mut x = X::from_column_slice(&[
        s.position.x,
        s.position.y,
        s.position.z,
        s.speed,
        s.angles[0],
        s.angles[1],
        s.rates[0],
        s.rates[1],
    ]);
    let h = dt / f64::from(n);
    for _ in 0..n {
        x = rk4_step(&x, h, f);
    }
    NonholonomicAccelState {
        position: Vec3::new(x[0], x[1], x[2]),
        speed: x[3],
        angles: [x[4], x[5]],
        rates: [x[6], x[7]],
    }
}

fn distance(a: &NonholonomicAccelState, b: &NonholonomicAccelState) -> f64 {
    let d = |x: [f64; 2], y: [f64; 2]| (x[0] - y[0]).hypot(x[1] - y[1]);
    (a.position - b.position).norm()
        + (a.speed - b.speed).abs()
        + d(a.angles, b.angles)
        + d(a.rates, b.rates)
}

#[test]
fn angle_trig_matches_sin_cos_to_rounding() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        let base = [rng.random_range(-10.0..10.0), rng.random_range(-1e3..1e3)];
        let trig = AngleTrig::at(base);
        let spread = if rng.random_bool(0.8) {
            SERIES_OFFSET
        } else {
            1.0
        };
        let angles = base.map(|b| b + rng.random_range(-spread..spread));
        let got = trig.direction(angles);
        let want = direction(angles);
        worst = worst.max((got - want).amax());
    }
    assert!(worst < 4e-16, "largest difference {worst:e}");
}

#[test]
fn limits_errors_name_the_field() {
    assert_eq!(SPATIAL.validate(), Ok(()));
    for (limits, name) in [
        (
            NonholonomicAccelLimits {
                a_max: 0.0,
                ..SPATIAL
            },
            "a_max",
        ),
        (
            NonholonomicAccelLimits {
                alpha_max: f64::NAN,
                ..SPATIAL
            },
            "alpha_max",
        ),
    ] {
        match limits.validate() {
            Err(NonholonomicAccelLimitsError::NotPositive { field, .. }) => {
                assert_eq!(field, name)
            }
            other => panic!("{name}: {other:?}"),
        }
    }
}

#[test]
fn input_check_refuses_and_names_the_field() {
    let field_of = |l: &NonholonomicAccelLimits, i: &NonholonomicAccelInput| match check_input(l, i)
    {
        Err(NonholonomicAccelInputError::NotFinite { field })
        | Err(NonholonomicAccelInputError::OutOfRange { field, .. }) => field,
        Err(NonholonomicAccelInputError::FlightPathInPlanar { .. }) => "angular_acceleration[0]",
        other => panic!("{other:?}"),
    };
    assert_eq!(check_input(&SPATIAL, &input(-20.0, [30.0, -40.0])), Ok(()));
    assert_eq!(check_input(&PLANAR, &input(3.0, [0.0, -50.0])), Ok(()));
    for (l, i, name) in [
        (SPATIAL, input(f64::NAN, [0.0; 2]), "acceleration"),
        (SPATIAL, input(20.1, [0.0; 2]), "acceleration"),
        (SPATIAL, input(-f64::INFINITY, [0.0; 2]), "acceleration"),
        (SPATIAL, input(0.0, [f64::NAN, 0.0]), "angular_acceleration"),
        (SPATIAL, input(0.0, [30.0, 40.1]), "angular_acceleration"),
        (PLANAR, input(0.0, [1e-9, 0.0]), "angular_acceleration[0]"),
        (PLANAR, input(0.0, [0.0, 50.1]), "angular_acceleration"),
    ] {
        assert_eq!(field_of(&l, &i), name, "{i:?}");
    }
    let text = check_input(&PLANAR, &input(0.0, [0.5, 0.0]))
        .expect_err("refused")
        .to_string();
    assert!(text.contains("angular_acceleration[0]") && text.contains("dims = 2"));
    // A refused step leaves the state untouched.
    let s0 = start();
    let mut s = s0;
    assert!(step(&SPATIAL, &mut s, &input(21.0, [0.0; 2]), 0.01).is_err());
    assert!(matches!(
        step(&SPATIAL, &mut s, &input(0.0, [0.0; 2]), -0.01),
        Err(NonholonomicAccelStepError::TimeStep { .. })
    ));
    assert!(matches!(
        step(&PLANAR, &mut s, &input(0.0, [0.0; 2]), 0.01),
        Err(NonholonomicAccelStepError::State {
            field: "angles",
            ..
        })
    ));
    assert_eq!(s, s0);
}

#[test]
fn speed_rates_and_angles_are_exact_polynomials() {
    let s0 = start();
    let u = input(-2.0, [0.7, 1.3]);
    let mut s = s0;
    let (n, dt) = (1000, 0.007);
    for _ in 0..n {
        step(&SPATIAL, &mut s, &u, dt).expect("valid");
    }
    let t = dt * f64::from(n);
    assert!((s.speed - (1.5 - 2.0 * t)).abs() < 1e-12);
    for k in 0..2 {
        let a = u.angular_acceleration[k];
        assert!((s.rates[k] - (s0.rates[k] + a * t)).abs() < 1e-12);
        let theta = s0.angles[k] + s0.rates[k] * t + 0.5 * a * t * t;
        assert!((s.angles[k] - theta).abs() < 1e-10, "{k}");
    }
    // Unwrapped: ψ went well past −π … π.
    assert!(s.angles[1] > PI);
}

#[test]
fn one_step_matches_a_fine_reference_with_fifth_order_local_error() {
    let s = start();
    let u = input(1.7, [-3.0, 2.2]);
    // At a 10 ms step (one sub-step) the step agrees with the reference to
    // rounding.
    assert_eq!(substeps(&s, &u, 0.01), 1);
    let e = distance(&flow(&s, &u, 0.01), &reference(&s, &u, 0.01, 4000));
    assert!(e < 1e-11, "{e}");
    // Local error O(dt⁵) of one Simpson/RK4 sub-step: halving dt divides it by
    // ~32. Fast rates, so that the error is well above rounding.
    let fast = NonholonomicAccelState {
        rates: [1.5, -2.5],
        ..s
    };
    let error = |dt: f64| {
        distance(
            &flow_in(&fast, &u, dt, 1),
            &reference(&fast, &u, dt, 20_000),
        )
    };
    let (e1, e2) = (error(0.2), error(0.1));
    let ratio = e1 / e2;
    assert!(e2 > 1e-10, "{e2}");
    assert!((26.0..38.0).contains(&ratio), "ratio {ratio} ({e1}, {e2})");
    // A long step is sub-divided and stays accurate.
    for dt in [0.2, 2.0] {
        assert!(substeps(&fast, &u, dt) > 1);
        let e = distance(&flow(&fast, &u, dt), &reference(&fast, &u, dt, 200_000));
        assert!(e < 1e-8, "dt {dt}: {e}");
    }
}

#[test]
fn the_step_is_rk4_on_the_time_only_position_equation() {
    // RK4 on y = (q, t) with ẏ = (v(t) r(Θ(t)), 1) is what `flow` does (n = 1).
    let s = start();
    let u = input(0.9, [0.4, -1.1]);
    let dt = 0.03;
    assert_eq!(substeps(&s, &u, dt), 1);
    let g = |y: &Vector4<f64>| {
        let (v, angles, _) = at(&s, &u, y[3]);
        let d = direction(angles) * v;
        Vector4::new(d.x, d.y, d.z, 1.0)
    };
    let y = rk4_step(
        &Vector4::new(s.position.x, s.position.y, s.position.z, 0.0),
        dt,
        g,
    );
    let q = Vector3::new(y[0], y[1], y[2]);
    assert!((flow(&s, &u, dt).position - q).norm() < 1e-15);
}

#[test]
fn no_turn_is_an_exact_straight_line() {
    let s0 = NonholonomicAccelState {
        rates: [0.0; 2],
        ..start()
    };
    let r = direction(s0.angles);
    let mut s = s0;
    let u = input(0.5, [0.0; 2]);
    for k in 1..=1000 {
        step(&SPATIAL, &mut s, &u, 0.01).expect("valid");
        let t = 0.01 * f64::from(k);
        let expected = s0.position + r * (1.5 * t + 0.25 * t * t);
        assert!((s.position - expected).norm() < 1e-11, "{k}");
        assert_eq!(s.angles, s0.angles);
    }
}

#[test]
fn a_constant_turn_closes_its_circle() {
    // v and Ω_ψ constant, θ = 0: a circle of radius v/Ω_ψ, closed after 2π/Ω_ψ s.
    for (speed, rate) in [(2.0, 0.5), (1.0, 3.0)] {
        let s0 = NonholonomicAccelState {
            position: Vec3::new(1.0, -2.0, 7.0),
            speed,
            angles: [0.0, 0.4],
            rates: [0.0, rate],
        };
        let radius = speed / rate;
        let centre = s0.position + Vec3::new(-(0.4_f64).sin(), 0.4_f64.cos(), 0.0) * radius;
        let n = 1000;
        let dt = (TAU / rate) / f64::from(n);
        let mut s = s0;
        for _ in 0..n {
            step(&PLANAR, &mut s, &input(0.0, [0.0; 2]), dt).expect("valid");
            assert!(((s.position - centre).norm() - radius).abs() < 1e-9);
            assert_eq!(s.position.z, 7.0);
        }
        assert!((s.position - s0.position).norm() < 1e-9, "{speed} {rate}");
    }
    // The same in 3D at a climb angle: a helix whose horizontal trace closes.
    let s0 = NonholonomicAccelState {
        position: Vec3::zeros(),
        speed: 1.0,
        angles: [0.2, 0.0],
        rates: [0.0, 1.0],
    };
    let mut s = s0;
    let n = 2000;
    for _ in 0..n {
        step(&SPATIAL, &mut s, &input(0.0, [0.0; 2]), TAU / f64::from(n)).expect("valid");
    }
    assert!(s.position.xy().norm() < 1e-9);
    assert!((s.position.z - TAU * 0.2_f64.sin()).abs() < 1e-12);
}

#[test]
fn planar_variant_keeps_the_altitude() {
    let mut s = NonholonomicAccelState {
        position: Vec3::new(0.0, 0.0, 3.25),
        speed: 0.0,
        angles: [0.0, 1.0],
        rates: [0.0, 0.0],
    };
    for k in 0..5000 {
        let alpha = [0.0, (f64::from(k) * 0.01).sin() * 5.0];
        step(
            &PLANAR,
            &mut s,
            &input(2.0 * (f64::from(k) * 0.003).cos(), alpha),
            0.01,
        )
        .expect("valid");
        assert_eq!(s.position.z, 3.25);
        assert_eq!((s.angles[0], s.rates[0]), (0.0, 0.0));
    }
}

#[test]
fn attitude_body_x_is_r_and_rates_match_its_derivative() {
    for angles in [
        [0.0, 0.0],
        [0.3, -0.7],
        [-1.2, 2.5],
        [FRAC_PI_2, 0.4],
        [2.0, -4.0],
    ] {
        let q = attitude(angles);
        assert!(
            (q * Vec3::x() - direction(angles)).norm() < 1e-15,
            "{angles:?}"
        );
        let y = q * Vec3::y();
        assert!(y.z.abs() < 1e-15, "body y level");
        if angles[0].abs() < FRAC_PI_2 {
            assert!((q * Vec3::z()).z > 0.0, "body z up");
        }
        // Finite-difference the attitude along Θ(t) = Θ + Ω t.
        let rates = [0.37, -0.81];
        let h = 1e-6;
        let shifted = |t: f64| attitude([angles[0] + rates[0] * t, angles[1] + rates[1] * t]);
        // q(t+h) = q(t) exp(ω_body h) to first order.
        let dq = shifted(-h).inverse() * shifted(h);
        let omega = dq.scaled_axis() / (2.0 * h);
        assert!(
            (omega - body_rates(angles, rates)).norm() < 1e-8,
            "{angles:?}: {omega} vs {}",
            body_rates(angles, rates)
        );
    }
}

#[test]
fn acceleration_is_the_derivative_of_the_velocity() {
    let s = start();
    let u = input(1.3, [0.6, -0.9]);
    let h = 1e-5;
    let v = |t: f64| {
        let (speed, angles, rates) = at(&s, &u, t);
        velocity(&NonholonomicAccelState {
            speed,
            angles,
            rates,
            ..s
        })
    };
    let fd = (v(h) - v(-h)) / (2.0 * h);
    assert!((fd - acceleration(&s, &u)).norm() < 1e-8);
}
