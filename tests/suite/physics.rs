//! Physics checks against closed-form expectations.

use skysail::model::aero::{self, AeroTable, Axis, GridSpec, Source};
use skysail::model::design::Design;
use skysail::model::dynamics::{rk4_step, Body, Controls, State};
use skysail::model::mass::MassProps;
use skysail::model::real::V2;
use skysail::model::tether::{TetherParams, TetherStep};
use skysail::model::vertical::VerticalParams;

fn reference_body(rho: f64) -> (Design, MassProps, Body<f64>) {
    let d = Design::reference();
    let m = MassProps::new(&d, rho, 0.0);
    let b = Body::new(&m, d.engines.arm_m, 1.0, 1.0, 0.0);
    (d, m, b)
}

#[test]
fn drifting_aerostat_reaches_wind_speed() {
    // Engines off, sail at zero, constant wind: the hull is carried along
    // until it moves with the air.
    let rho = 1.2;
    let (d, _, body) = reference_body(rho);
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(rho);
    let w = V2::new(3.0, -4.0);
    let mut s = State {
        heading: 0.3,
        ..Default::default()
    };
    let c = Controls::default();
    let dt = 0.05;
    for _ in 0..(1200.0 / dt) as usize {
        s = rk4_step(
            &table,
            &body,
            &s,
            &c,
            w,
            w,
            dt,
            &TetherParams::off(),
            &VerticalParams::off(),
            &TetherStep::default(),
        )
        .0;
    }
    let rel = (s.vel - w).norm() / w.norm();
    assert!(rel < 0.01, "relative speed difference {rel}");
    assert!((s.vel.norm() / w.norm() - 1.0).abs() < 0.01);
}

#[test]
fn terminal_speed_matches_table_drag_balance() {
    let rho = 1.2;
    let (d, _, mut body) = reference_body(rho);
    // The bare hull is directionally unstable (Munk moment): hold the heading
    // as a perfect yaw controller would, so only the drag balance remains.
    body.inertia = f64::INFINITY;
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(rho);
    let thrust = 6.0;
    // Speed where the table's drag at zero hull and sail angle equals 2 T.
    let (mut lo, mut hi) = (0.1, 30.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if table.table_lookup(0.0, 0.0, mid)[0] < 2.0 * thrust {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v_star = 0.5 * (lo + hi);
    let mut s = State::default();
    let c = Controls {
        sail: 0.0,
        f1: thrust,
        f2: thrust,
    };
    for _ in 0..(1500.0 / 0.05) as usize {
        s = rk4_step(
            &table,
            &body,
            &s,
            &c,
            V2::zero(),
            V2::zero(),
            0.05,
            &TetherParams::off(),
            &VerticalParams::off(),
            &TetherStep::default(),
        )
        .0;
    }
    assert!(
        s.vel.y.abs() < 1e-6 && s.heading == 0.0,
        "symmetric flight stays straight"
    );
    let err = (s.vel.x / v_star - 1.0).abs();
    assert!(
        err < 0.005,
        "terminal speed {} vs drag balance {v_star} ({:.3} %)",
        s.vel.x,
        err * 100.0
    );
}

/// A table whose entries are affine in every axis, so trilinear interpolation
/// is exact and the right-hand side is smooth.
fn smooth_table(rho: f64) -> skysail::model::aero::Lookup<f64> {
    use std::f64::consts::PI;
    AeroTable::from_fn(
        Axis::spanning(-PI, PI, 0.5),
        Axis::spanning(-0.5, 0.5, 0.25),
        Axis::spanning(0.5, 20.0, 0.5),
        rho,
        Source::Builtin,
        |b, g, v| [2.0 + 0.8 * v, -30.0 * b - 10.0 * g, 40.0 * b + 5.0 * g],
    )
    .lookup_at_density(rho)
}

/// The state after 8 s of flight with a fixed control history at step `dt`.
fn fly_smooth(dt: f64) -> State<f64> {
    let (_, _, body) = reference_body(1.2);
    let table = smooth_table(1.2);
    let c = Controls {
        sail: 0.1,
        f1: 30.0,
        f2: 40.0,
    };
    let w = V2::new(4.0, 1.0);
    let mut s = State {
        heading: 0.2,
        vel: V2::new(1.0, 0.0),
        ..Default::default()
    };
    for _ in 0..(8.0 / dt).round() as usize {
        s = rk4_step(
            &table,
            &body,
            &s,
            &c,
            w,
            w,
            dt,
            &TetherParams::off(),
            &VerticalParams::off(),
            &TetherStep::default(),
        )
        .0;
    }
    s
}

fn flight_error(dt: f64, reference: &State<f64>) -> f64 {
    let s = fly_smooth(dt);
    ((s.pos.x - reference.pos.x).powi(2) + (s.pos.y - reference.pos.y).powi(2)).sqrt()
        + (s.heading - reference.heading).abs()
}

#[test]
fn rk4_converges_at_fourth_order() {
    let reference = fly_smooth(0.4 / 64.0);
    let errors: Vec<f64> = [0.4, 0.2, 0.1]
        .iter()
        .map(|&dt| flight_error(dt, &reference))
        .collect();
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (3.6..4.5).contains(&order),
            "observed order {order:.2} from errors {errors:?}"
        );
    }
}

#[test]
fn added_mass_off_is_paper_equation_6() {
    // Without added mass, m a = P + F exactly.
    let mut d = Design::reference();
    d.added_mass = false;
    let m = MassProps::new(&d, 1.2, 0.0);
    let body = Body::<f64>::new(&m, d.engines.arm_m, 1.0, 1.0, 0.0);
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(1.2);
    let s = State {
        heading: 0.4,
        vel: V2::new(1.0, 0.5),
        yaw_rate: 0.1,
        ..Default::default()
    };
    let c = Controls {
        sail: 0.2,
        f1: 10.0,
        f2: 20.0,
    };
    let w = V2::new(3.0, 0.0);
    let (deriv, _) = skysail::model::dynamics::derivative(
        &table,
        &body,
        &s,
        &c,
        w,
        V2::new(0.3, 0.1),
        &TetherParams::off(),
        &VerticalParams::off(),
        &TetherStep::default(),
        0.0,
    );
    let air = skysail::model::dynamics::airflow(s.heading, w - s.vel);
    let (p, mp, _) = skysail::model::dynamics::aero_force(&table, &body, &air, c.sail);
    let thrust = V2::from_angle(s.heading).scale(30.0);
    let want = (p + thrust).scale(1.0 / m.mass_kg);
    assert!((deriv.acc - want).norm() < 1e-12);
    let want_yaw = (mp + 10.0 * d.engines.arm_m) / m.inertia_kg_m2;
    assert!((deriv.yaw_acc - want_yaw).abs() < 1e-12);
}
