//! The vertical balance against statics and dynamics computed here: the
//! catenary solve against Irvine's equations, the static elevation on a
//! massless line (tan e = FL / D) and on a heavy one (Irvine's elastic
//! catenary: radius, height and both end tensions), the vertical
//! oscillation on a taut line, the lumped line drag against the line
//! solved along its own shape, buoyancy control within and beyond its
//! authority with its energy by direction, the hold's band in steady wind,
//! and free flight untouched by it.

use crate::SMALL;
use skysail::model::aero::{self, GridSpec};
use skysail::model::design::Design;
use skysail::model::dynamics::{rk4_step, Body, Controls, State};
use skysail::model::flight::Outcome;
use skysail::model::mass::MassProps;
use skysail::model::real::V2;
use skysail::model::tether::{catenary, tether_force, AnchorSegment, TetherParams, TetherStep};
use skysail::model::vertical::VerticalParams;
use skysail::scenario::{self, Overrides};
use std::path::Path;

const RHO: f64 = 1.2;

/// Irvine's elastic catenary (Cable Structures, 1981) from the tensions at
/// its upper end: the (span, rise) of a line of unstretched length `l0`
/// (m), weight `w` (N/m) and stiffness `ea` (N) with horizontal tension `h`
/// and vertical tension `v` (N) at the top, written as the book does.
fn irvine(h: f64, v: f64, l0: f64, w: f64, ea: f64) -> (f64, f64) {
    let va = v - w * l0;
    let span = h * l0 / ea + h / w * ((v / h).asinh() - (va / h).asinh());
    let rise = (va * l0 + 0.5 * w * l0 * l0) / ea
        + h / w * ((1.0 + (v / h).powi(2)).sqrt() - (1.0 + (va / h).powi(2)).sqrt());
    (span, rise)
}

/// The line's solve in the working precision, f32, from the f64 arguments
/// of `catenary` (span, rise, unstretched length, weight per metre, EA and
/// the ground's friction per metre).
fn catenary_f32(a: [f64; 6]) -> skysail::model::tether::Catenary<f32> {
    let [span, rise, l0, w, ea, mu_w] = a.map(|x| x as f32);
    catenary(span, rise, l0, w, ea, mu_w)
}

#[test]
fn catenary_solves_irvines_equations() {
    // Taut and sagging lines, light and heavy, the anchor's end pulled up
    // (V > W) or nearly horizontal there (the last case); below, a
    // line that would leave the anchor downwards lies on the ground.
    let cases = [
        (7.0, 10.0, 150.0, 0.066, 5e4),
        (20.0, 30.0, 150.0, 0.066, 5e4),
        (5.0, 21.0, 300.0, 0.066, 5e4),
        (100.0, 150.0, 400.0, 0.17, 3e5),
        (2.0, 11.0, 150.0, 0.066, 5e4),
        (50.0, 5.0, 100.0, 0.02, 3e5),
        (3.0, 10.0, 150.0, 0.066, 5e4),
    ];
    for (h, v, l0, w, ea) in cases {
        let (span, rise) = irvine(h, v, l0, w, ea);
        let c = catenary::<f64>(span, rise, l0, w, ea, 0.0);
        assert!(
            (c.h - h).abs() < 1e-8 * h && (c.v - v).abs() < 1e-8 * v.abs().max(h),
            "f64 {h} {v} {l0} {w}: got ({}, {})",
            c.h,
            c.v
        );
        // f32 resolves the ends to about 1e-7 of the span: EA times that
        // in tension.
        let c = catenary_f32([span, rise, l0, w, ea, 0.0]);
        let tol = 2e-7 * ea * (span.max(rise) / l0) + 1e-4 * h;
        assert!(
            (c.h as f64 - h).abs() < tol && (c.v as f64 - v).abs() < tol,
            "f32 {h} {v} {l0} {w}: got ({}, {}), tolerance {tol}",
            c.h,
            c.v
        );
    }
    // Without weight, the straight line: T = EA (L - L0) / L0 along it.
    let c = catenary::<f64>(80.0, 60.0, 99.0, 1e-9, 5e4, 0.0);
    let t = 5e4 * (100.0 - 99.0) / 99.0;
    assert!((c.h - 0.8 * t).abs() < 1e-3 && (c.v - 0.6 * t).abs() < 1e-3);
    assert!((c.stretch_share - 1.0).abs() < 1e-6);
}

/// The mooring line's catenary with bottom contact (Faltinsen 1990, ch. 8,
/// with Irvine's elastic terms; MODEL.md section 17), from the horizontal
/// tension `h` (N) and the inextensible height `height` (m) of the
/// suspended part: a = H / w, L_s = sqrt(h^2 + 2 h a), x_s = a asinh(L_s /
/// a); the grounded part L_g = L0 - L_s carries H at the touchdown point
/// falling by mu w per metre towards the anchor. Returns where the top lies
/// (span, rise), its vertical tension w L_s, the touchdown point's distance
/// from the anchor and the anchor's tension.
fn lying_line(h: f64, height: f64, l0: f64, w: f64, ea: f64, mu: f64) -> [f64; 5] {
    let a = h / w;
    let ls = (height * height + 2.0 * height * a).sqrt();
    let xs = a * (ls / a).asinh();
    let lg = l0 - ls;
    // The length of the grounded part under tension, and its stretch.
    let loaded = if mu > 0.0 { lg.min(h / (mu * w)) } else { lg };
    let stretch = (h * loaded - 0.5 * mu * w * loaded * loaded) / ea;
    [
        lg + stretch + xs + h * ls / ea,
        height + w * ls * ls / (2.0 * ea),
        w * ls,
        lg + stretch,
        (h - mu * w * lg).max(0.0),
    ]
}

#[test]
fn a_line_on_the_ground_lies_as_the_mooring_lines_catenary_with_bottom_contact() {
    // The bundled 2.5 mm polyester line (6.8 g/m, EA 5e4 N) and a heavier,
    // stiffer one, 100 and 250 m up, from a light horizontal pull (most of
    // the line on the ground) to one that nearly lifts it; frictionless,
    // with friction, and with so much friction that the grounded part's
    // far end carries nothing.
    let mut lying = 0;
    for (w, ea) in [(0.0068 * 9.80665, 5e4), (0.17, 3e5)] {
        for height in [100.0f64, 250.0] {
            for h in [2.0, 5.0, 17.1, 60.0] {
                for l0 in [300.0, 600.0, 1200.0] {
                    for mu in [0.0, 0.5, 5.0] {
                        let ls = (height * height + 2.0 * height * h / w).sqrt();
                        if ls >= 0.98 * l0 {
                            continue;
                        }
                        lying += 1;
                        let [span, rise, v, touchdown, anchor] =
                            lying_line(h, height, l0, w, ea, mu);
                        let c = catenary::<f64>(span, rise, l0, w, ea, mu * w);
                        let case =
                            format!("w {w}, EA {ea}, {height} m up, H {h}, L0 {l0}, mu {mu}");
                        let rel = |got: f64, want: f64, scale: f64| (got - want).abs() / scale;
                        assert!(rel(c.h, h, h) < 1e-6, "{case}: H {} against {h}", c.h);
                        assert!(rel(c.v, v, v) < 1e-6, "{case}: V {} against {v}", c.v);
                        assert!(
                            rel(c.grounded, touchdown, touchdown) < 1e-6,
                            "{case}: touchdown {} m from the anchor against {touchdown}",
                            c.grounded
                        );
                        assert!(
                            rel(c.anchor_tension, anchor, h) < 1e-6 && c.anchor_v == 0.0,
                            "{case}: anchor {} N at {} against {anchor}",
                            c.anchor_tension,
                            c.anchor_v
                        );
                        // The working precision, f32: the ends resolved to
                        // about 1e-7 of the span, a grounded line's pull
                        // to about 1e-4 of itself.
                        let c = catenary_f32([span, rise, l0, w, ea, mu * w]);
                        assert!(
                            rel(c.h as f64, h, h) < 2e-4 && rel(c.v as f64, v, v) < 2e-4,
                            "{case}: f32 ({}, {}) against ({h}, {v})",
                            c.h,
                            c.v
                        );
                    }
                }
            }
        }
    }
    assert!(lying > 60, "{lying} cases on the ground");
    // Where the line just reaches the ground at the anchor the two forms
    // meet: the free catenary with V = W and the lying one with L_g = 0.
    let (w, ea, h, l0) = (0.0667, 5e4, 10.0, 300.0);
    let (span, rise) = irvine(h, w * l0, l0, w, ea);
    for (dl, grounded) in [(-0.01, false), (0.01, true)] {
        let c = catenary::<f64>(span, rise, l0 + dl, w, ea, 0.0);
        assert_eq!(c.grounded > 0.0, grounded, "{dl} m of line more: {c:?}");
        assert!(
            (c.h - h).abs() < 0.02 * h && c.anchor_v.abs() < 0.05 * h,
            "{c:?}"
        );
    }
    // A line longer than the span and the rise together heaps on the
    // ground: no horizontal pull, the weight of the line hanging straight
    // down at the top.
    let c = catenary::<f64>(50.0, 100.0, 300.0, w, ea, 0.0);
    assert!(
        c.h < 0.01 && (c.v - w * 100.0).abs() < 0.15 * w * 100.0,
        "{c:?}"
    );
}

fn body(free_lift: f64) -> (Design, Body<f64>) {
    let d = Design::reference();
    let m = MassProps::new(&d, RHO, free_lift);
    let b = Body::new(&m, d.engines.arm_m, 1.0, 1.0, 0.0);
    (d, b)
}

/// A fixed anchor at the origin, the line attached `arm` m ahead of G
/// with its altitude the state's, weight `w` (N/m), stiffness `ea` and
/// damping `c`, no drag.
fn line(arm: f64, w: f64, ea: f64, c: f64) -> TetherParams<f64> {
    TetherParams {
        on: true,
        vertical: true,
        weight: w,
        friction_w: 0.0,
        arm,
        height: 0.0,
        ea,
        damping: c,
        drag_k: 0.0,
        free_lift: 1e9,
        ceiling_lift: 1e9,
        reel_max: 0.0,
        reel_step: 0.0,
        l_min: 1.0,
        l_max: 1e4,
        l_start: 0.0,
        efficiency: 1.0,
        regen: 0.0,
        anchor: vec![AnchorSegment::default()],
        anchor_speed: 0.0,
    }
}

/// The vertical balance with free lift `lift` (N), no buoyancy control,
/// the hull's vertical drag on.
fn balance(lift: f64) -> VerticalParams<f64> {
    let d = Design::reference();
    VerticalParams {
        on: true,
        drag_k: 0.5 * RHO * 0.78 * d.hull.side_area_m2(),
        lift,
        target: 100.0,
        floor: 0.0,
        ..VerticalParams::off()
    }
}

/// Flies `steps` steps of `dt` with the heading held at `heading` (the
/// hull alone is unstable in yaw) from `s` in wind `w`.
#[allow(clippy::too_many_arguments)]
fn fly(
    tp: &TetherParams<f64>,
    vp: &VerticalParams<f64>,
    b: &Body<f64>,
    l0: f64,
    mut s: State<f64>,
    w: V2<f64>,
    steps: usize,
    dt: f64,
    mut each: impl FnMut(usize, &State<f64>),
) -> State<f64> {
    let d = Design::reference();
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let ts = TetherStep {
        l0,
        lift: vp.lift,
        ..TetherStep::default()
    };
    let heading = s.heading;
    for i in 0..steps {
        s = rk4_step(&table, b, &s, &Controls::default(), w, w, dt, tp, vp, &ts).0;
        s.heading = heading;
        s.yaw_rate = 0.0;
        each(i, &s);
    }
    s
}

/// The aerostat settled on a line of unstretched length `l0` with weight
/// `w` in a steady 5 m/s westerly, nose into it, with free lift `lift`:
/// (attachment point's horizontal distance, its altitude, the line's load
/// there, the hull's drag).
fn settled(
    lift: f64,
    w: f64,
    l0: f64,
    ea: f64,
) -> (f64, f64, skysail::model::tether::TetherLoad<f64>, f64) {
    let (d, b) = body(lift);
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let u = 5.0;
    let arm = 3.75;
    let (tp, vp) = (line(arm, w, ea, 300.0), balance(lift));
    let start = State {
        pos: V2::new(100.0, 0.0),
        heading: std::f64::consts::PI,
        z: 100.0,
        ..Default::default()
    };
    let wind = V2::new(u, 0.0);
    let s = fly(&tp, &vp, &b, l0, start, wind, 60_000, 0.02, |_, _| {});
    assert!(
        s.vel.norm() < 1e-5 && s.vz.abs() < 1e-5,
        "not settled: {s:?}"
    );
    let attach = s.pos + V2::from_angle(s.heading).scale(arm);
    assert!(attach.y.abs() < 1e-6);
    let ts = TetherStep {
        l0,
        lift,
        ..TetherStep::default()
    };
    let load = tether_force(&tp, &ts, &s, wind, 0.0);
    (attach.x, s.z, load, table.table_lookup(0.0, 0.0, u)[0])
}

#[test]
fn on_a_massless_line_the_aerostat_rides_where_free_lift_and_drag_put_it() {
    let (lift, l0, ea) = (10.0, 150.0, 5e4);
    let (r, z, load, drag) = settled(lift, 0.0, l0, ea);
    // tan e = FL / D, along a line stretched by its tension.
    let e = (lift / drag).atan();
    let t = lift.hypot(drag);
    let len = l0 * (1.0 + t / ea);
    assert!(
        (r - len * e.cos()).abs() < 1e-3 && (z - len * e.sin()).abs() < 1e-3,
        "({r}, {z}) against ({}, {}), elevation {} deg",
        len * e.cos(),
        len * e.sin(),
        e.to_degrees()
    );
    assert!((load.tension - t).abs() < 1e-6 * t && (load.pull_down - lift).abs() < 1e-6 * t);
}

#[test]
fn on_a_heavy_line_the_aerostat_rides_on_irvines_elastic_catenary() {
    // 2.5 mm polyester (0.066 N/m) of 150 m, free lift 20 N.
    let (lift, w, l0, ea) = (20.0, 0.066, 150.0, 5e4);
    let (r, z, load, drag) = settled(lift, w, l0, ea);
    // At rest the line holds the drag and the free lift at the top.
    let (span, rise) = irvine(drag, lift, l0, w, ea);
    assert!(
        (r - span).abs() < 1e-3 && (z - rise).abs() < 1e-3,
        "({r}, {z}) against Irvine's ({span}, {rise})"
    );
    assert!((load.tension - drag.hypot(lift)).abs() < 1e-6 * lift);
    // The anchor's end: the same horizontal tension, the weight less.
    let c = catenary::<f64>(r, z, l0, w, ea, 0.0);
    let bottom = c.h.hypot(c.v - w * l0);
    let want = drag.hypot(lift - w * l0);
    assert!((bottom - want).abs() < 1e-6 * lift, "{bottom} vs {want}");
    // The weight draws the aerostat down against a massless line (and out:
    // the chord lies flatter than the line's tangent at the top).
    let (r0, z0, _, _) = settled(lift, 0.0, l0, ea);
    assert!(z < z0 && r > r0, "heavy ({r}, {z}), massless ({r0}, {z0})");
}

#[test]
fn on_a_taut_vertical_line_the_altitude_oscillates_at_sqrt_k_over_m() {
    let (lift, l0, ea) = (150.0, 100.0, 2e4);
    let (_, b) = body(lift);
    let tp = line(0.0, 0.0, ea, 0.0);
    let vp = VerticalParams {
        drag_k: 0.0,
        ..balance(lift)
    };
    let z_eq = l0 * (1.0 + lift / ea);
    let start = State {
        z: z_eq + 0.05,
        ..Default::default()
    };
    let dt = 0.01;
    let (mut crossings, mut first, mut last, mut prev) = (0, 0.0, 0.0, 0.05);
    fly(&tp, &vp, &b, l0, start, V2::zero(), 20_000, dt, |i, s| {
        let x = s.z - z_eq;
        if prev > 0.0 && x <= 0.0 {
            let t = (i + 1) as f64 * dt;
            if crossings == 0 {
                first = t;
            }
            last = t;
            crossings += 1;
        }
        prev = x;
    });
    let omega = 2.0 * std::f64::consts::PI * (crossings - 1) as f64 / (last - first);
    // The line's vertical stiffness EA / L0 on the vertical mass m + a2.
    let want = (ea / l0 / b.mass_lateral).sqrt();
    assert!(
        (omega / want - 1.0).abs() < 2e-3,
        "omega {omega} vs {want} ({crossings} crossings)"
    );
}

/// The small scenario on a line from (-120, 30) with the `[aerostat.vertical]`
/// lines `vertical` and the buoyancy control's `buoyancy`.
fn tethered(vertical: &str, buoyancy: &str) -> skysail::scenario::Run {
    let text = format!(
        "{SMALL}\n[tether]\nanchor_m = [-120.0, 30.0]\n[aerostat.vertical]\n{vertical}\n\
         [aerostat.vertical.buoyancy]\n{buoyancy}"
    );
    scenario::from_str(&text, "t.toml", Path::new("."), &Overrides::default()).unwrap()
}

#[test]
fn buoyancy_control_holds_the_altitude_within_its_authority_and_counts_its_energy() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    let run = tethered(
        "free_lift_n = 20.0\n",
        "min_free_lift_n = -50.0\nmax_free_lift_n = 150.0\nrate_n_per_s = 10.0\n\
         raise_j_per_n = 20.0\nlower_j_per_n = 50.0\n",
    );
    let out = CpuEngine::default().run(&run.plan, 2, &|_| {}).unwrap();
    // The same aerostat without the control rides where its balance puts it.
    let mut passive = run.plan.clone();
    passive.vertical.as_mut().unwrap().buoyancy = None;
    let free = CpuEngine::default().run(&passive, 0, &|_| {}).unwrap();
    let median = |o: &skysail::engine::RunOutput| {
        let mut v: Vec<f64> = o
            .results
            .iter()
            .map(|r| r.vertical.unwrap().rms_altitude_error_m)
            .collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (held, rode) = (median(&out), median(&free));
    assert!(
        held * 5.0 < rode,
        "RMS altitude error {held} m held, {rode} m passive"
    );
    // Within its authority (the free lift never at its most: a strong
    // wind's pull can exceed even 150 N), every trajectory holds.
    let within: Vec<_> = out
        .results
        .iter()
        .filter(|r| {
            let v = r.vertical.unwrap();
            v.max_free_lift_n < 149.0 && v.min_free_lift_n > -49.0
        })
        .collect();
    assert!(
        within.len() * 4 >= out.results.len() * 3,
        "{} within",
        within.len()
    );
    for r in within {
        let v = r.vertical.unwrap();
        assert!(
            v.rms_altitude_error_m < 6.0 && v.min_altitude_m > 85.0,
            "trajectory {}: {v:?}",
            r.id
        );
    }
    for r in &out.results {
        let v = r.vertical.unwrap();
        assert!(v.min_free_lift_n >= -50.0 && v.max_free_lift_n <= 150.0);
        assert!(v.buoyancy_energy_j > 0.0 && r.energy_j > v.buoyancy_energy_j);
    }
    // The energy is each direction's law times the free lift moved that
    // way: 20 J per newton gained, 50 per newton lost.
    for (id, trace) in &out.traces {
        let (mut up, mut down) = (0.0, 0.0);
        for w in trace.windows(2) {
            let d = w[1].free_lift_n.unwrap() - w[0].free_lift_n.unwrap();
            if d > 0.0 {
                up += d;
            } else {
                down -= d;
            }
        }
        let e = out.results[*id as usize]
            .vertical
            .unwrap()
            .buoyancy_energy_j;
        assert!(
            up > 1.0 && down > 1.0,
            "trajectory {id}: {up} N up, {down} N down"
        );
        assert!(
            (e - (20.0 * up + 50.0 * down)).abs() < 1e-4 * e,
            "trajectory {id}: {e} J against 20 J/N x {up} N + 50 J/N x {down} N"
        );
    }
}

/// The hold of `band` m flown for 1200 s on a heavy line in a steady
/// 5 m/s westerly, the aerostat settled over a fixed point (its heading
/// held), from a free lift `trim` N away from the line's pull: the
/// buoyancy energy at 50 J per newton either way, J, the free lift the line
/// needs, N, and the largest altitude error, m.
fn steady_hold(band: f64, trim: f64) -> (f64, f64, f64) {
    use skysail::model::vertical::{buoyancy_command, buoyancy_energy, buoyancy_lift};
    let (w, l0, ea) = (0.066, 160.0, 5e4);
    // Settled first with the free lift fixed at 20 N: its altitude and the
    // line's pull down there.
    let (d, b) = body(20.0);
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let arm = 3.75;
    let tp = line(arm, w, ea, 300.0);
    let wind = V2::new(5.0, 0.0);
    let start = State {
        pos: V2::new(100.0, 0.0),
        heading: std::f64::consts::PI,
        z: 100.0,
        ..Default::default()
    };
    let mut s = fly(
        &tp,
        &balance(20.0),
        &b,
        l0,
        start,
        wind,
        60_000,
        0.02,
        |_, _| {},
    );
    let target = s.z;
    let ts0 = TetherStep {
        l0,
        lift: 20.0,
        ..TetherStep::default()
    };
    let need = tether_force(&tp, &ts0, &s, wind, 0.0).pull_down;
    let m = MassProps::new(&d, RHO, 20.0);
    let (m_z, omega, dt, period) = (m.mass_kg + m.added_lateral_kg, 0.1, 0.05, 0.1);
    let vp = VerticalParams {
        control: true,
        lift_min: 0.0,
        lift_max: 80.0,
        lift_step: 5.0 * dt,
        cost_raise: 50.0,
        cost_lower: 50.0,
        k_p: m_z * omega * omega,
        k_d: 2.0 * m_z * omega,
        ff_gain: 1.0 - (-omega * period).exp(),
        deadband: 0.5,
        band,
        lead: 1.0 / omega,
        target,
        ..balance(need + trim)
    };
    let (mut lift, mut ff, mut cmd, mut awake) = (need + trim, need, need + trim, true);
    let (mut energy, mut worst) = (0.0, 0.0f64);
    let heading = s.heading;
    for k in 0..24_000 {
        let ts = TetherStep {
            l0,
            lift,
            ..TetherStep::default()
        };
        if k % 2 == 0 {
            let pull = tether_force(&tp, &ts, &s, wind, 0.0).pull_down;
            (cmd, awake) = buoyancy_command(&vp, &s, pull, ff, awake);
            ff = cmd;
        }
        let next = buoyancy_lift(&vp, lift, cmd);
        let ts = TetherStep { lift: next, ..ts };
        s = rk4_step(
            &table,
            &b,
            &s,
            &Controls::default(),
            wind,
            wind,
            dt,
            &tp,
            &vp,
            &ts,
        )
        .0;
        s.heading = heading;
        s.yaw_rate = 0.0;
        energy += buoyancy_energy(&vp, lift, next);
        lift = next;
        worst = worst.max((s.z - target).abs());
    }
    (energy, need, worst)
}

#[test]
fn in_steady_wind_the_hold_keeps_its_band_without_hunting() {
    // Started 10 N above the line's pull: the trim costs 10 N x 50 J/N,
    // and with the band nothing more (within the deadband's last step):
    // 550 J, less than 1 % of the tethered sweep's median mission
    // (67.5 kJ, docs/tethered.md).
    let (held, need, worst) = steady_hold(2.0, 10.0);
    assert!(
        held <= 50.0 * (10.0 + 1.0),
        "{held} J to hold {need} N of pull"
    );
    assert!(worst <= 2.5, "altitude {worst} m off");
    // Awake throughout (no band), the loop answers its own deadband's
    // steps for the whole 1200 s.
    let (hunting, _, _) = steady_hold(0.0, 10.0);
    assert!(
        hunting > 2.0 * held,
        "{hunting} J hunting, {held} J with the band"
    );
}

#[test]
fn beyond_its_authority_the_aerostat_is_pulled_down_or_drifts_up() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    // Too little lift to carry the line: down to the floor, the margin
    // negative on the last step.
    let run = tethered("free_lift_n = 2.0\n", "max_free_lift_n = 2.0\n");
    let mut plan = run.plan.clone();
    plan.vertical.as_mut().unwrap().floor_m = 90.0;
    let out = CpuEngine::default().run(&plan, 0, &|_| {}).unwrap();
    let down: Vec<_> = out
        .results
        .iter()
        .filter(|r| r.outcome == Outcome::PulledDown)
        .collect();
    assert!(
        down.len() * 10 >= out.results.len() * 9,
        "{} pulled down",
        down.len()
    );
    for r in down {
        assert!(r.vertical.unwrap().min_altitude_m < 90.0);
        assert!(r.tether.unwrap().min_lift_margin_n < 0.0, "{r:?}");
    }
    // Unable to give lift away: it rises above the mission altitude, as a
    // kite balloon does, unless the wind blows it down (the pull of a
    // strong wind exceeds even 140 N of lift).
    let run = tethered("", "min_free_lift_n = 140.0\n");
    let out = CpuEngine::default().run(&run.plan, 0, &|_| {}).unwrap();
    let up = out
        .results
        .iter()
        .filter(|r| {
            let v = r.vertical.unwrap();
            v.max_altitude_error_m > 10.0 && v.min_altitude_m > 99.0
        })
        .count();
    assert!(
        up * 2 >= out.results.len(),
        "{up} of {} drifted up",
        out.results.len()
    );
    for r in &out.results {
        assert!(r.vertical.unwrap().min_free_lift_n >= 140.0);
    }
}

#[test]
fn free_flight_is_untouched_by_the_vertical_balance_code() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    // Off by default for a free design: no vertical columns, and the
    // explicit switch changes nothing.
    let base = scenario::from_str(SMALL, "s.toml", Path::new("."), &Overrides::default()).unwrap();
    assert!(base.plan.vertical.is_none());
    let off = scenario::from_str(
        &format!("{SMALL}\n[aerostat.vertical]\nenabled = false\n"),
        "s.toml",
        Path::new("."),
        &Overrides::default(),
    )
    .unwrap();
    let a = CpuEngine::default().run(&base.plan, 2, &|_| {}).unwrap();
    let b = CpuEngine::default().run(&off.plan, 2, &|_| {}).unwrap();
    assert_eq!(
        skysail::report::csv::trajectories(&a.results),
        skysail::report::csv::trajectories(&b.results)
    );
    assert!(a.results.iter().all(|r| r.vertical.is_none()));
    for (_, t) in &a.traces {
        assert!(t.iter().all(|r| r.altitude_m.is_none()));
    }
    // Switched on with no free lift, the aerostat is neutral and the
    // vertical turbulence moves it: its altitude varies, its plan flies.
    let on = scenario::from_str(
        &format!("{SMALL}\n[aerostat.vertical]\nenabled = true\n"),
        "s.toml",
        Path::new("."),
        &Overrides::default(),
    )
    .unwrap();
    let c = CpuEngine::default().run(&on.plan, 0, &|_| {}).unwrap();
    assert!(c.results.iter().all(|r| r.vertical.is_some()));
}

/// The line's equilibrium under its weight and its drag along its own
/// shape, solved here by shooting: a line of unstretched length `l0` (m),
/// weight `w` (N/m), stiffness `ea` (N) and drag `k` (0.5 rho C_d d, kg/m^2)
/// in a uniform horizontal wind `u` (m/s), from an anchor at the origin to
/// an upper end held at (`span`, `rise`). Returns the force the line puts on
/// the upper end (horizontal, vertical), N.
fn line_along_its_shape(
    span: f64,
    rise: f64,
    l0: f64,
    w: f64,
    ea: f64,
    k: f64,
    u: f64,
) -> (f64, f64) {
    const STEPS: usize = 4000;
    // d(x, z, Tx, Tz)/ds along the unstretched length from the anchor; T
    // the tension the part above exerts, along the tangent.
    let rate = |y: [f64; 4]| {
        let t = y[2].hypot(y[3]);
        let (tx, tz) = (y[2] / t, y[3] / t);
        let stretch = 1.0 + t / ea;
        // The wind's part normal to the tangent, and its drag per length.
        let (vx, vz) = (u - u * tx * tx, -u * tx * tz);
        let vn = vx.hypot(vz);
        [
            tx * stretch,
            tz * stretch,
            -k * vn * vx * stretch,
            -k * vn * vz * stretch + w,
        ]
    };
    let end = |t0: [f64; 2]| {
        let mut y = [0.0, 0.0, t0[0], t0[1]];
        let ds = l0 / STEPS as f64;
        for _ in 0..STEPS {
            let add = |a: [f64; 4], b: [f64; 4], f: f64| {
                std::array::from_fn::<f64, 4, _>(|i| a[i] + f * b[i])
            };
            let k1 = rate(y);
            let k2 = rate(add(y, k1, 0.5 * ds));
            let k3 = rate(add(y, k2, 0.5 * ds));
            let k4 = rate(add(y, k3, ds));
            y = std::array::from_fn(|i| {
                y[i] + ds / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        y
    };
    // Newton's method on the anchor's tension, from the weight-only
    // catenary's.
    let c = catenary::<f64>(span, rise, l0, w, ea, 0.0);
    let mut t0 = [c.h, c.v - w * l0];
    for _ in 0..30 {
        let y = end(t0);
        let (fx, fz) = (y[0] - span, y[1] - rise);
        if fx.abs().max(fz.abs()) < 1e-9 * l0 {
            break;
        }
        let d = 1e-6 * (t0[0].abs() + t0[1].abs());
        let yh = end([t0[0] + d, t0[1]]);
        let yv = end([t0[0], t0[1] + d]);
        let (a, b) = ((yh[0] - y[0]) / d, (yv[0] - y[0]) / d);
        let (cc, dd) = ((yh[1] - y[1]) / d, (yv[1] - y[1]) / d);
        let det = a * dd - b * cc;
        t0[0] -= (dd * fx - b * fz) / det;
        t0[1] -= (a * fz - cc * fx) / det;
    }
    let y = end(t0);
    assert!(
        (y[0] - span).abs() < 1e-6 && (y[1] - rise).abs() < 1e-6,
        "shooting did not close: {y:?}"
    );
    (-y[2], -y[3])
}

#[test]
fn the_lumped_line_drag_is_within_its_stated_error_of_the_drag_along_the_line() {
    // The bundled 2.5 mm polyester line (6.8 g/m, EA 5e4 N, C_d 1.1), its
    // upper end 100 m up and 150 or 250 m out, nearly taut (0.3 and 0.6 m
    // of slack against the chord), in 4, 6 and 8 m/s: the lumped form (the
    // catenary of the weight alone, half the drag along the chord at the
    // aerostat) against the line solved along its own shape at the same
    // ends and length. The drag bows a nearly taut line, which then pulls
    // harder: docs/model.md, "Tether", states these errors.
    let (w, ea, k) = (0.0068 * 9.80665, 5e4, 0.5 * RHO * 1.1 * 0.0025);
    let mut tp = line(0.0, w, ea, 0.0);
    tp.drag_k = k;
    // Without wind the shooting gives Irvine's catenary.
    let c = catenary::<f64>(150.0, 100.0, 180.0, w, ea, 0.0);
    let (fx, fz) = line_along_its_shape(150.0, 100.0, 180.0, w, ea, k, 0.0);
    assert!((fx + c.h).abs() < 1e-6 * c.h && (fz + c.v).abs() < 1e-6 * c.h);
    // The largest relative error of the pull on the aerostat at 4, 6, 8 m/s.
    let bound = [0.045, 0.09, 0.15];
    for (span, extra) in [(150.0, 0.3), (250.0, 0.6)] {
        let l0 = f64::hypot(span, 100.0) - extra;
        let mut last = 0.0;
        for (u, most) in [4.0, 6.0, 8.0].into_iter().zip(bound) {
            let s = State {
                pos: V2::new(span, 0.0),
                heading: std::f64::consts::PI,
                z: 100.0,
                ..Default::default()
            };
            let ts = TetherStep {
                l0,
                ..TetherStep::default()
            };
            let load = tether_force(&tp, &ts, &s, V2::new(u, 0.0), 0.0);
            let (fx, fz) = line_along_its_shape(span, 100.0, l0, w, ea, k, u);
            let error = (load.force.x - fx).hypot(-load.pull_down - fz) / fx.hypot(fz);
            assert!(
                error <= most && error > last,
                "{span} m out, {u} m/s: {:.1} % (at most {:.1} %, above {:.1} % at the lighter wind)",
                100.0 * error,
                100.0 * most,
                100.0 * last
            );
            last = error;
        }
    }
}
