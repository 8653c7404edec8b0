//! The tether against physics computed here: the static blow-down in steady
//! wind, the lateral equilibrium with the sail set, the line's oscillation
//! frequency, a slack line leaving the free aerostat, the winch's energy,
//! a moving anchor and the step's stability check; the fins that make the
//! hull a weathervane; the bundled tethered missions flown in every mode and
//! on the GPU as on the CPU.

use crate::SMALL;
use skysail::model::aero::{self, GridSpec};
use skysail::model::design::Design;
use skysail::model::dynamics::{rk4_step, Body, Controls, State};
use skysail::model::flight::Outcome;
use skysail::model::mass::MassProps;
use skysail::model::real::V2;
use skysail::model::result::Limit;
use skysail::model::tether::{anchor_at, tether_force, AnchorSegment, TetherParams, TetherStep};
use skysail::model::vertical::VerticalParams;
use skysail::scenario::{self, Overrides};
use std::path::Path;

const RHO: f64 = 1.2;

fn body() -> (Design, MassProps, Body<f64>) {
    let d = Design::reference();
    let m = MassProps::new(&d, RHO, 0.0);
    let b = Body::new(&m, d.engines.arm_m, 1.0, 1.0, 0.0);
    (d, m, b)
}

/// A fixed anchor at the origin, the line attached `arm` m ahead of G at
/// `h` m, with stiffness `ea` (N), damping `c` (N s/m) and drag `drag_k`
/// (0.5 rho C_d d).
fn line(arm: f64, h: f64, ea: f64, c: f64, drag_k: f64) -> TetherParams<f64> {
    TetherParams {
        on: true,
        vertical: false,
        weight: 0.0,
        friction_w: 0.0,
        arm,
        height: h,
        ea,
        damping: c,
        drag_k,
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

/// Flies `steps` steps with the heading held at `heading` (the test holds
/// the yaw; the hull alone is unstable in yaw) and the controls `c`.
#[allow(clippy::too_many_arguments)]
fn settle(
    tp: &TetherParams<f64>,
    l0: f64,
    start: V2<f64>,
    heading: f64,
    c: &Controls<f64>,
    w: V2<f64>,
    steps: usize,
) -> State<f64> {
    let (d, _, b) = body();
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let ts = TetherStep {
        anchor: V2::zero(),
        anchor_vel: V2::zero(),
        l0,
        reel: 0.0,
        ..TetherStep::default()
    };
    let mut s = State {
        pos: start,
        heading,
        ..Default::default()
    };
    for _ in 0..steps {
        s = rk4_step(
            &table,
            &b,
            &s,
            c,
            w,
            w,
            0.02,
            tp,
            &VerticalParams::off(),
            &ts,
        )
        .0;
        s.heading = heading;
        s.yaw_rate = 0.0;
    }
    s
}

#[test]
fn static_blow_down_balances_the_tables_drag() {
    let (d, _, _) = body();
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let (u, h, l0, ea) = (5.0, 100.0, 150.0, 2e4);
    let tp = line(3.75, h, ea, 300.0, 0.0);
    // Wind from the west, the nose into it: the aerostat hangs east of the anchor.
    let w = V2::new(u, 0.0);
    let s = settle(
        &tp,
        l0,
        V2::new(100.0, 0.0),
        std::f64::consts::PI,
        &Controls::default(),
        w,
        60_000,
    );
    // Independently: the horizontal tension is the drag at beta = 0, and the
    // line's length L = L0 (1 + T / EA) with T = T_h L / r_h.
    let drag = table.table_lookup(0.0, 0.0, u)[0];
    let mut r = 100.0;
    for _ in 0..200 {
        let len = (r * r + h * h).sqrt();
        let t = drag * len / r;
        let l = l0 * (1.0 + t / ea);
        r = (l * l - h * h).sqrt();
    }
    let attach = s.pos + V2::from_angle(s.heading).scale(3.75);
    assert!(
        (attach.x - r).abs() < 1e-3 && attach.y.abs() < 1e-6,
        "{attach:?} vs r = {r}"
    );
    let ts = TetherStep {
        anchor: V2::zero(),
        anchor_vel: V2::zero(),
        l0,
        reel: 0.0,
        ..TetherStep::default()
    };
    let load = tether_force(&tp, &ts, &s, w, 0.0);
    let len = (r * r + h * h).sqrt();
    assert!(
        (load.tension - drag * len / r).abs() < 1e-3 * drag,
        "T = {}",
        load.tension
    );
    assert!((load.pull_down - load.tension * h / len).abs() < 1e-9);
    assert!(s.vel.norm() < 1e-6);
}

#[test]
fn a_set_sail_moves_the_aerostat_across_the_wind_by_p2_over_p1() {
    let (d, _, _) = body();
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let (u, gamma) = (6.0, 20f64.to_radians());
    let tp = line(0.0, 100.0, 2e4, 300.0, 0.0);
    let w = V2::new(u, 0.0);
    let c = Controls {
        sail: gamma,
        f1: 0.0,
        f2: 0.0,
    };
    let s = settle(
        &tp,
        150.0,
        V2::new(100.0, 0.0),
        std::f64::consts::PI,
        &c,
        w,
        60_000,
    );
    // Stationary with the nose into the wind: beta = 0, and the line lies
    // along the aerodynamic force (P1 downstream, P2 to the left of the flow).
    let [p1, p2, _, _] = table.table_lookup(0.0, gamma, u);
    let want = p2.atan2(p1);
    let got = s.pos.y.atan2(s.pos.x);
    assert!(p2.abs() > 10.0, "the sail should lift: P2 = {p2}");
    assert!(
        (got - want).abs() < 1e-3,
        "azimuth {got} vs atan(P2/P1) {want}"
    );
}

#[test]
fn a_stiff_line_oscillates_at_sqrt_k_over_m() {
    let (_, m, _) = body();
    let (h, l0, ea, thrust) = (100.0, 150.0, 3e5, 40.0);
    let tp = line(0.0, h, ea, 0.0, 0.0);
    // Still air, the engines pushing the nose away from the anchor: the
    // line holds the thrust; displaced along it, the aerostat oscillates.
    let c = Controls {
        sail: 0.0,
        f1: 0.5 * thrust,
        f2: 0.5 * thrust,
    };
    let mut r = 110.0;
    for _ in 0..200 {
        let len = (r * r + h * h).sqrt();
        let t = thrust * len / r;
        r = ((l0 * (1.0 + t / ea)).powi(2) - h * h).sqrt();
    }
    let len = (r * r + h * h).sqrt();
    let t = thrust * len / r;
    // Horizontal stiffness of the line along its own direction.
    let k = ea / l0 * (r / len).powi(2) + t * h * h / len.powi(3);
    let omega = (k / (m.mass_kg + m.added_axial_kg)).sqrt();
    let (d, _, b) = body();
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let ts = TetherStep {
        anchor: V2::zero(),
        anchor_vel: V2::zero(),
        l0,
        reel: 0.0,
        ..TetherStep::default()
    };
    let mut s = State {
        pos: V2::new(r + 0.01, 0.0),
        heading: 0.0,
        ..Default::default()
    };
    let dt = 0.002;
    let (mut crossings, mut first, mut last) = (0, 0.0, 0.0);
    let mut prev = s.pos.x - r;
    for i in 1..200_000 {
        s = rk4_step(
            &table,
            &b,
            &s,
            &c,
            V2::zero(),
            V2::zero(),
            dt,
            &tp,
            &VerticalParams::off(),
            &ts,
        )
        .0;
        s.heading = 0.0;
        s.yaw_rate = 0.0;
        let x = s.pos.x - r;
        if prev > 0.0 && x <= 0.0 {
            let t = i as f64 * dt;
            if crossings == 0 {
                first = t;
            }
            last = t;
            crossings += 1;
            if crossings == 11 {
                break;
            }
        }
        prev = x;
    }
    let period = (last - first) / 10.0;
    let measured = 2.0 * std::f64::consts::PI / period;
    assert!(
        (measured / omega - 1.0).abs() < 0.01,
        "omega {measured} vs {omega}"
    );
}

fn with_tether(extra: &str) -> String {
    format!("{SMALL}\n[tether]\nanchor_m = [-120.0, 30.0]\n{extra}")
}

#[test]
fn a_slack_line_without_drag_leaves_the_free_aerostat() {
    let free = scenario::from_str(SMALL, "s.toml", Path::new("."), &Overrides::default()).unwrap();
    // 5 km of line paid out, never reeled: never taut; no line drag.
    let cpu = skysail::engine::cpu::CpuEngine::default();
    use skysail::engine::Engine;
    let a = cpu.run(&free.plan, 0, &|_| {}).unwrap();
    let mut plan = free.plan.clone();
    plan.tether = Some(slack_tether());
    let b = cpu.run(&plan, 0, &|_| {}).unwrap();
    for (x, y) in a.results.iter().zip(&b.results) {
        assert_eq!(x.energy_j, y.energy_j);
        assert_eq!(x.rms_cross_track_m, y.rms_cross_track_m);
        assert_eq!(x.outcome, y.outcome);
    }
}

/// A line whose unstretched length starts at the longest the drum holds.
fn slack_tether() -> skysail::model::tether::Tether {
    skysail::model::tether::Tether {
        anchor: skysail::model::tether::Anchor::Fixed([-120.0, 30.0]),
        attach_from_nose_m: 2.0,
        length_m: Some(5000.0),
        max_length_m: 5000.0,
        ea_n: 3e5,
        damping_n_s_per_m: 100.0,
        diameter_m: 0.0,
        drag_coefficient: 1.1,
        mass_per_length_kg_m: 0.0,
        ground_friction: 0.0,
        free_lift_n: 150.0,
        reel_speed_mps: 0.0,
        reel_accel_mps2: 0.0,
        winch_efficiency: 0.7,
        regenerative: false,
    }
}

#[test]
fn a_towed_anchor_follows_its_polyline() {
    let mut tp = line(0.0, 100.0, 1e5, 0.0, 0.0);
    tp.anchor = vec![
        AnchorSegment {
            start: V2::new(0.0, 0.0),
            tangent: V2::new(1.0, 0.0),
            length: 100.0,
            s0: 0.0,
        },
        AnchorSegment {
            start: V2::new(100.0, 0.0),
            tangent: V2::new(0.0, 1.0),
            length: 50.0,
            s0: 100.0,
        },
    ];
    tp.anchor_speed = 2.0;
    for (t, want) in [
        (0.0, (0.0, 0.0)),
        (25.0, (50.0, 0.0)),
        (50.0, (100.0, 0.0)),
        (60.0, (100.0, 20.0)),
        (500.0, (100.0, 50.0)),
    ] {
        let a = anchor_at(&tp, t);
        assert!(
            (a.x - want.0).abs() < 1e-12 && (a.y - want.1).abs() < 1e-12,
            "t = {t}: {a:?}"
        );
    }
}

#[test]
fn the_step_check_refuses_a_line_too_stiff_for_the_step() {
    let e = scenario::from_str(
        &with_tether("ea_n = 1e8\n"),
        "stiff.toml",
        Path::new("."),
        &Overrides::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("stiff.toml") && e.contains("step_s") && e.contains("ea_n"),
        "{e}"
    );
    assert!(scenario::from_str(
        &with_tether(""),
        "ok.toml",
        Path::new("."),
        &Overrides::default()
    )
    .is_ok());
}

#[test]
fn winch_energy_is_the_integral_of_tension_times_reel_in_speed() {
    use skysail::engine::{cpu::CpuEngine, Precision};
    let run = scenario::from_str(
        &with_tether("damping_n_s_per_m = 0.0\nwinch_efficiency = 0.6\nreel_speed_mps = 2.0\nreel_accel_mps2 = 1.0\n"),
        "w.toml",
        Path::new("."),
        &Overrides::default(),
    )
    .unwrap();
    let cpu = CpuEngine {
        precision: Precision::F64,
        ..Default::default()
    };
    let out = cpu.run_ids(&run.plan, &[0, 1, 2], 1, &|_| {}).unwrap();
    let dt = run.plan.mission.step_s;
    let mut checked = 0;
    for ((id, rows), r) in out.traces.iter().zip(&out.results) {
        let t = r.tether.unwrap();
        // Trapezoid over each step of T times the reel-in speed over the
        // efficiency (the winch is not regenerative: paying out is free).
        let mut e = 0.0;
        for w in rows.windows(2) {
            let reel = (w[1].line_length_m.unwrap() - w[0].line_length_m.unwrap()) / dt;
            let p = |tension: f64| {
                if reel < 0.0 {
                    -tension * reel / 0.6
                } else {
                    0.0
                }
            };
            e += 0.5 * dt * (p(w[0].tension_n.unwrap()) + p(w[1].tension_n.unwrap()));
        }
        let scale = t.winch_energy_j.abs().max(1.0);
        assert!(
            (e - t.winch_energy_j).abs() < 1e-6 * scale,
            "trajectory {id}: {e} vs {}",
            t.winch_energy_j
        );
        if t.winch_energy_j > 1.0 {
            checked += 1;
        }
    }
    assert!(checked > 0, "no trajectory reeled in under tension");
}

#[test]
fn the_tension_quantile_reads_the_histogram() {
    use skysail::model::tether::{tension_bin, tension_quantile, TENSION_BINS};
    let mut hist = vec![0u32; TENSION_BINS];
    // 900 steps at 10 N, 90 at 100 N, 10 at 1000 N; 1000 more slack.
    for (t, n) in [(10.0f64, 900u32), (100.0, 90), (1000.0, 10)] {
        hist[tension_bin(t)] += n;
    }
    let q = |p| tension_quantile(&hist, 2000, p);
    // Bins are 20 % wide: each quantile lands in its tension's bin.
    assert!((q(0.99) / 100.0 - 1.0).abs() < 0.2, "P99 {}", q(0.99));
    assert!((q(0.9) / 10.0 - 1.0).abs() < 0.2, "P90 {}", q(0.9));
    assert!((q(0.999) / 1000.0 - 1.0).abs() < 0.2, "P99.9 {}", q(0.999));
    assert_eq!(q(0.4), 0.0, "below the slack share the line is slack");
}

#[test]
fn the_gpu_flies_the_tether_as_the_cpu() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    let Some(g) = crate::gpu::gpu() else {
        return;
    };
    let run = scenario::from_str(
        &with_tether("")
            .replace("[control]", "[control]\nmode = \"engines\"")
            .replace(
                "[monte_carlo]",
                "[control]\nmode = \"engines\"\n[monte_carlo]",
            ),
        "t.toml",
        Path::new("."),
        &Overrides::default(),
    )
    .unwrap();
    let cpu = CpuEngine::default().run(&run.plan, 2, &|_| {}).unwrap();
    let gpu = g.run(&run.plan, 2, &|_| {}).unwrap();
    // Step by step along the traced trajectories for 10 s, while both fly:
    // the same flight and line, f32 rounding apart. (Tensions are compared
    // through the motion they cause: a tension is EA / L0 = 2000 N/m times a
    // stretch of centimetres, and a line at the edge of slack is 0 N in one
    // and 0.5 N in the other; past 10 s the snatches of a line at the edge
    // of slack make the two diverge, as near a wind limit in free flight.)
    let same = agree("engines", &cpu, &gpu);
    assert!(
        same * 10 >= cpu.results.len() * 8,
        "{same} of {} outcomes agree",
        cpu.results.len()
    );
    let both: Vec<f64> = cpu
        .results
        .iter()
        .zip(&gpu.results)
        .filter_map(|(a, b)| {
            let (x, y) = (a.tether?, b.tether?);
            Some((x.winch_energy_j - y.winch_energy_j).abs() / x.winch_energy_j.abs().max(1.0))
        })
        .collect();
    let mut sorted = both.clone();
    sorted.sort_by(f64::total_cmp);
    eprintln!(
        "tethered GPU vs CPU: {same} of {} outcomes agree; winch energy median difference {:.1e}",
        cpu.results.len(),
        sorted[sorted.len() / 2]
    );
    assert!(sorted[sorted.len() / 2] < 1e-2);
}

#[test]
fn a_tethered_run_reports_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(
        d.join("t.toml"),
        with_tether("").replace("trajectories = 64", "trajectories = 16"),
    )
    .unwrap();
    let out = crate::skysail()
        .current_dir(d)
        .args([
            "run",
            "t.toml",
            "--backend",
            "cpu",
            "--out",
            "out",
            "--require",
            "max_tension_n.max <= 100 kN",
            "--require",
            "tether.min_lift_margin_n.min > -1e6 N",
        ])
        .output()
        .unwrap();
    crate::assert_success(&out);
    // The console's outcome line counts every outcome, pull-downs included;
    // the line's loads and margin can be gated.
    let console = String::from_utf8_lossy(&out.stdout);
    assert!(console.contains("numerical 0, pulled down "), "{console}");
    let verdicts = String::from_utf8_lossy(&out.stderr);
    for key in [
        "metrics_tether.max_tension_n.max",
        "metrics_tether.min_lift_margin_n.min",
    ] {
        assert!(
            verdicts
                .lines()
                .any(|l| l.contains("passed") && l.contains(key)),
            "{verdicts}"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["metrics_tether"]["over"], "all");
    assert_eq!(s["metrics_tether"]["n"], 16);
    assert!(
        s["metrics_tether"]["max_tension_n"]["max"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert_eq!(s["free_lift_n"], 150.0);
    // The anchor, in the summary and on the track maps.
    let anchor = &s["anchor_path_m"];
    assert_eq!(anchor.as_array().map(Vec::len), Some(1), "{anchor}");
    for map in ["tracks.svg", "tracks_overview.svg"] {
        let svg = std::fs::read_to_string(d.join("out").join(map)).unwrap();
        assert!(svg.contains("tether anchor"), "{map}");
    }
    for figure in ["tension.svg", "ground.svg", "lift_margin.svg"] {
        assert!(d.join("out").join(figure).exists(), "{figure}");
    }
    let page = std::fs::read_to_string(d.join("out/index.html")).unwrap();
    assert!(
        page.contains("Tether over every trajectory")
            && page.contains("tension.svg")
            && page.contains("ground.svg")
            && page.contains("lift_margin.svg")
    );
    let tension = std::fs::read_to_string(d.join("out/tension.svg")).unwrap();
    assert!(tension.contains("largest tension at the anchor"));
    let ground = std::fs::read_to_string(d.join("out/ground.svg")).unwrap();
    assert!(
        ground.contains("over 16 tethered trajectories")
            && ground.contains("elevation at the anchor"),
        "ground.svg"
    );
    let rows = std::fs::read_to_string(d.join("out/trajectories.csv")).unwrap();
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "max_tension_n").unwrap();
    assert!(rows
        .lines()
        .skip(1)
        .all(|l| !l.split(',').nth(col).unwrap().is_empty()));
}

/// The bundled tethered aerostat's fin damping at 5 m/s, N m s/rad, as
/// docs/model.md gives it.
const BUNDLED_FIN_DAMPING: f64 = 1370.0;

#[test]
fn fins_make_the_hull_a_weathervane_and_damp_its_yaw() {
    let mut d = Design::reference();
    let bare = aero::SemiEmpirical::new(&d);
    d.fins.count = 2;
    let finned = aero::SemiEmpirical::new(&d);
    let (v, db) = (5.0, 0.01);
    let slope = |m: &aero::SemiEmpirical| {
        (m.eval(db, 0.0, v, RHO)[2] - m.eval(-db, 0.0, v, RHO)[2]) / (2.0 * db)
    };
    // The bare hull turns away from the wind (Munk), the finned one back.
    assert!(slope(&bare) > 0.0 && slope(&finned) < 0.0);
    // The fins' part, computed here: lift eta q S a beta at the quarter
    // chord, l aft of G, with Helmbold's slope at the end-plate factor times
    // the geometric aspect ratio: by default Pitts, Nielsen and Kaattari's
    // slender-body K_W(B) (NACA Report 1307) at the hull's radius at the
    // fins' mid chord, and the wake's 0.9; their drag adds about 1 %.
    let f = &d.fins;
    let x_mid = f.le_from_nose_m + 0.5 * f.chord_m;
    let u: f64 = (x_mid - d.hull.semi_length_m) / d.hull.semi_length_m;
    let r = d.hull.semi_diameter_m * (1.0 - u * u).sqrt();
    let t = r / (r + f.span_m);
    let pi = std::f64::consts::PI;
    let k = 2.0 / pi
        * ((1.0 + t.powi(4)) * (0.5 * (0.5 * (1.0 / t - t)).atan() + pi / 4.0)
            - t * t * ((1.0 / t - t) + 2.0 * t.atan()))
        / (1.0 - t).powi(2);
    assert!(k > 1.0 && k < 2.0, "end-plate factor {k}");
    let helmbold = |ar: f64| 2.0 * pi * ar / (2.0 + (ar * ar + 4.0).sqrt());
    let a = helmbold(k * f.span_m / f.chord_m);
    let eta = 0.9;
    let area = f.count as f64 * f.chord_m * f.span_m;
    let l = f.le_from_nose_m + 0.25 * f.chord_m - d.hull.cg_from_nose_m;
    let q = 0.5 * RHO * v * v;
    let fins = slope(&finned) - slope(&bare);
    let expected = -eta * q * area * a * l;
    assert!(
        (fins - expected).abs() < 0.03 * expected.abs(),
        "fins' moment slope {fins} vs {expected} N m/rad"
    );
    // Their damping coefficient, 0.5 rho eta S a l^2, and none without fins.
    let c = 0.5 * RHO * eta * area * a * l * l;
    assert!((finned.fin_yaw_damping(RHO) - c).abs() < 1e-9 * c);
    assert_eq!(bare.fin_yaw_damping(RHO), 0.0);
    // A given end-plate factor and wake efficiency replace the defaults:
    // a full reflection plane and no wake scale the fins' slope by the
    // ratio of Helmbold's slopes and 1 / eta.
    let mut plate = d.clone();
    plate.fins.end_plate = Some(2.0);
    plate.fins.wake_efficiency = 1.0;
    let plated = aero::SemiEmpirical::new(&plate);
    let ratio = (slope(&plated) - slope(&bare)) / fins;
    let expected_ratio = helmbold(2.0 * f.span_m / f.chord_m) / a / eta;
    assert!(
        (ratio - expected_ratio).abs() < 0.02 * expected_ratio,
        "{ratio} vs {expected_ratio}"
    );
    // The figure docs/model.md gives: the bundled tethered aerostat's fins
    // at 5 m/s at its 100 m altitude.
    let bundled_damping = bundled("tethered-sweep", "combined", 60.0, 1)
        .plan
        .fin_yaw_damping()
        * 5.0;
    assert!(
        (bundled_damping - BUNDLED_FIN_DAMPING).abs() < 1.0,
        "fins' damping {bundled_damping} N m s/rad at 5 m/s"
    );
    // In the equations of motion: the moment -c V r at airspeed V and yaw
    // rate r, nothing else changed.
    let m = MassProps::new(&d, RHO, 0.0);
    let (with, without) = (
        Body::new(&m, d.engines.arm_m, 1.0, 1.0, c),
        Body::new(&m, d.engines.arm_m, 1.0, 1.0, 0.0),
    );
    let table = aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(RHO);
    let s = State {
        yaw_rate: 0.2,
        ..Default::default()
    };
    let off = TetherParams::off();
    let voff = VerticalParams::off();
    let ts = TetherStep::default();
    let w = V2::new(v, 0.0);
    let c0 = Controls::default();
    let d = |b: &Body<f64>| {
        skysail::model::dynamics::derivative(
            &table,
            b,
            &s,
            &c0,
            w,
            V2::zero(),
            &off,
            &voff,
            &ts,
            0.0,
        )
        .0
    };
    let (d1, d0) = (d(&with), d(&without));
    let expected = -c * v * 0.2 / with.inertia;
    assert!((d1.yaw_acc - d0.yaw_acc - expected).abs() < 1e-12 * expected.abs());
    assert_eq!((d1.acc.x, d1.acc.y), (d0.acc.x, d0.acc.y));
}

/// A bundled tethered scenario, shortened to `duration` s and `n`
/// trajectories, in control mode `mode`.
fn bundled(name: &str, mode: &str, duration: f64, n: u32) -> skysail::scenario::Run {
    let text = std::fs::read_to_string(crate::root().join(format!("scenarios/{name}.toml")))
        .unwrap()
        .replace("duration_s = 1200.0", &format!("duration_s = {duration}"))
        .replace("mode = \"combined\"", &format!("mode = \"{mode}\""));
    with_trajectories(&text, name, n)
}

/// The scenario `text` (a bundled file `name`, edited) with `n`
/// trajectories.
fn with_trajectories(text: &str, name: &str, n: u32) -> skysail::scenario::Run {
    scenario::from_str(
        text,
        &format!("{name}.toml"),
        Path::new("."),
        &Overrides {
            trajectories: Some(n),
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn the_bundled_tethered_missions_fly_in_every_mode() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    // The fixed-anchor sweep: the sails and engines together reach its
    // end on the line, most of them inside the corridor; the sail alone,
    // engines off, flies lines inside the wind window on the line's
    // reaction but not within the 10 m corridor (off track); the engines
    // alone, holding the hull's tilt across the wind, reach it in nearly
    // every mission, about two in three inside the corridor
    // (docs/tethered.md gives the rates over 200 trajectories).
    for (mode, reached_least, completed_least, rms_max) in [
        ("combined", 0.55, 0.4, 4.0),
        ("sail", 0.25, 0.0, 12.0),
        ("engines", 0.9, 0.5, 10.0),
    ] {
        let run = bundled("tethered-sweep", mode, 1200.0, 24);
        let out = CpuEngine::default().run(&run.plan, 0, &|_| {}).unwrap();
        let n = out.results.len() as f64;
        if mode != "sail" {
            assert!(
                out.results.iter().all(|r| r.limit != Some(Limit::Sail)),
                "{mode}"
            );
            // With the engines on, no mission is abandoned with thrust,
            // line and lift to spare.
            assert!(
                out.results.iter().all(|r| r.limit != Some(Limit::None)),
                "{mode}: a stall with no limit reached"
            );
        }
        let done: Vec<_> = out
            .results
            .iter()
            .filter(|r| matches!(r.outcome, Outcome::Completed | Outcome::OffTrack))
            .collect();
        let completed = done
            .iter()
            .filter(|r| r.outcome == Outcome::Completed)
            .count() as f64;
        let frac = done.len() as f64 / n;
        assert!(frac >= reached_least, "{mode}: {frac} reached the end");
        assert!(
            completed / n >= completed_least,
            "{mode}: {completed} of {n} completed"
        );
        let mut rms: Vec<f64> = done.iter().map(|r| r.rms_cross_track_m).collect();
        rms.sort_by(f64::total_cmp);
        assert!(
            rms[rms.len() / 2] < rms_max,
            "{mode}: median RMS {}",
            rms[rms.len() / 2]
        );
        // The engines are off in the sail mode: its energy is the winch's
        // and the buoyancy control's, and no failure is the engines'; some
        // stall with the sail at its angle limit.
        if mode == "sail" {
            let named = |l: Limit| out.results.iter().filter(|r| r.limit == Some(l)).count();
            assert_eq!(named(Limit::Engines), 0);
            assert!(named(Limit::Sail) >= 1, "no sail-limited stall");
            for r in &out.results {
                let w = r.tether.unwrap().winch_energy_j + r.vertical.unwrap().buoyancy_energy_j;
                assert!((r.energy_j - w).abs() <= 1e-5 * w.abs().max(1.0), "{r:?}");
            }
        }
    }
}

#[test]
fn the_gpu_flies_the_bundled_tethered_missions_as_the_cpu() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    let Some(g) = crate::gpu::gpu() else {
        return;
    };
    for name in ["tethered-sweep", "towed-survey"] {
        let run = bundled(name, "combined", 60.0, 16);
        let cpu = CpuEngine::default().run(&run.plan, 2, &|_| {}).unwrap();
        let gpu = g.run(&run.plan, 2, &|_| {}).unwrap();
        let same = agree(name, &cpu, &gpu);
        assert!(
            same * 10 >= cpu.results.len() * 9,
            "{name}: {same} outcomes agree"
        );
    }
}

/// Checks the first 10 s of the traced trajectories of two runs of the
/// same tethered plan step by step (positions and line lengths within
/// 1 cm) and returns how many outcomes agree.
fn agree(name: &str, cpu: &skysail::engine::RunOutput, gpu: &skysail::engine::RunOutput) -> usize {
    for ((_, a), (_, b)) in cpu.traces.iter().zip(&gpu.traces) {
        for (x, y) in a.iter().zip(b).take(200) {
            let dp = (x.x_m - y.x_m).hypot(x.y_m - y.y_m);
            let dl = (x.line_length_m.unwrap() - y.line_length_m.unwrap()).abs();
            assert!(
                dp < 1e-2 && dl < 1e-2,
                "{name}, t = {}: positions {dp} m, line lengths {dl} m apart",
                x.t_s
            );
        }
    }
    cpu.results
        .iter()
        .zip(&gpu.results)
        .filter(|(a, b)| a.outcome == b.outcome)
        .count()
}

/// The step that pulls the aerostat down is flown: the trajectory's lift
/// margin goes negative on it (it is the free lift less the line's
/// downward pull), and its trace ends on that step's state rather than
/// repeating the one before; the GPU agrees.
#[test]
fn a_pulled_down_trajectory_ends_on_the_step_that_pulls_it_down() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    let run = scenario::from_str(
        // The altitude pinned, the line massless: the pull-down is the
        // line's pull exceeding the free lift.
        &with_tether(
            "free_lift_n = 4.0\nmass_per_length_kg_m = 0.0\n[aerostat.vertical]\nenabled = false\n",
        ),
        "t.toml",
        Path::new("."),
        &Overrides::default(),
    )
    .unwrap();
    let cpu = CpuEngine::default().run(&run.plan, 8, &|_| {}).unwrap();
    let pulled: Vec<_> = cpu
        .results
        .iter()
        .filter(|r| r.outcome == Outcome::PulledDown)
        .collect();
    assert!(pulled.len() >= 8, "{} of 64 pulled down", pulled.len());
    for r in &pulled {
        let margin = r.tether.as_ref().unwrap().min_lift_margin_n;
        assert!(margin < 0.0, "trajectory {}: margin {margin} N", r.id);
    }
    // Pull-downs beyond the first trajectories join the track sample, as
    // the other failures do.
    let sample = skysail::summary::failed_sample(&cpu.results);
    let later: Vec<u32> = pulled
        .iter()
        .map(|r| r.id)
        .filter(|&id| id >= skysail::summary::TRACK_SAMPLE)
        .take(skysail::summary::FAILED_SAMPLE)
        .collect();
    assert!(!later.is_empty() && later.iter().all(|id| sample.contains(id)));
    for (id, trace) in &cpu.traces {
        let r = &cpu.results[*id as usize];
        if r.outcome != Outcome::PulledDown {
            continue;
        }
        let (last, before) = (&trace[trace.len() - 1], &trace[trace.len() - 2]);
        assert!(
            (last.t_s - r.flight_time_s).abs() < 1e-9,
            "trace {id} ends at {}",
            last.t_s
        );
        assert!(last.t_s > before.t_s && (last.x_m, last.y_m) != (before.x_m, before.y_m));
    }
    if let Some(g) = crate::gpu::gpu() {
        let gpu = g.run(&run.plan, 8, &|_| {}).unwrap();
        for (a, b) in cpu.results.iter().zip(&gpu.results) {
            if a.outcome == Outcome::PulledDown && b.outcome == Outcome::PulledDown {
                assert!(b.tether.as_ref().unwrap().min_lift_margin_n < 0.0);
            }
        }
        let both = cpu
            .results
            .iter()
            .zip(&gpu.results)
            .filter(|(a, b)| {
                (a.outcome == Outcome::PulledDown) == (b.outcome == Outcome::PulledDown)
            })
            .count();
        assert!(both >= 60, "{both} of 64 agree on the pull-down");
        for ((_, tc), (_, tg)) in cpu.traces.iter().zip(&gpu.traces) {
            assert_eq!(tc.len(), tg.len());
        }
    }
}

/// The tethered sweep in a steady light westerly (2 m/s, no turbulence,
/// gusts or drift), `n` trajectories, each engine good for `thrust` N: the
/// scenario's text.
fn light_sweep_text(thrust: f64, n: u32) -> String {
    let text =
        std::fs::read_to_string(crate::root().join("scenarios/tethered-sweep.toml")).unwrap();
    let mut doc: toml_edit::DocumentMut = text.parse().unwrap();
    let wind = doc["wind"].as_table_mut().unwrap();
    wind.remove("drift");
    wind.remove("gusts");
    wind["speed"] = toml_edit::table();
    wind["speed"]["distribution"] = toml_edit::value("fixed");
    wind["speed"]["speed_mps"] = toml_edit::value(2.0);
    wind["direction"] = toml_edit::table();
    wind["direction"]["distribution"] = toml_edit::value("fixed");
    wind["direction"]["from_deg"] = toml_edit::value(270.0);
    wind["turbulence"] = toml_edit::table();
    wind["turbulence"]["model"] = toml_edit::value("none");
    doc["aerostat"]["engines"]["max_thrust_n"] = toml_edit::value(thrust);
    doc["monte_carlo"]["trajectories"] = toml_edit::value(i64::from(n));
    doc.to_string()
}

/// `light_sweep_text` as a run.
fn light_sweep(thrust: f64, n: u32) -> skysail::scenario::Run {
    with_trajectories(&light_sweep_text(thrust, n), "tethered-sweep", n)
}

#[test]
fn in_light_wind_the_engines_push_the_aerostat_out_against_a_heavy_line() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    // In 2 m/s the 6.8 g/m line pulls the aerostat in with more than the
    // hull's drag pushes it out (MODEL.md section 17: about 17 N at 220 m
    // against 2 N): the engines must push, and with 80 N each they can.
    // Planned on the winch's 5 N floor instead of the pull the sagging line
    // keeps, the controller stalled here until the mission was abandoned.
    let able = CpuEngine::default()
        .run(&light_sweep(80.0, 4).plan, 0, &|_| {})
        .unwrap();
    for r in &able.results {
        assert_eq!(r.outcome, Outcome::Completed, "trajectory {}: {r:?}", r.id);
        assert!(
            r.saturated_frac < 0.05,
            "trajectory {}: {}",
            r.id,
            r.saturated_frac
        );
    }
    // Those that reach the end name no limit.
    assert!(able.results.iter().all(|r| r.limit.is_none()));
    // With 5 N each the push the line needs is beyond the engines: no
    // mission completes, and each failure is named for the engines' limit
    // (over most of its last stall the controls were at it), in its row of
    // trajectories.csv, in summary.json's counts and in the run page's
    // table of what held the failures back.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("weak.toml"), light_sweep_text(5.0, 4)).unwrap();
    let out = crate::run_in(tmp.path(), &crate::quiet_cpu("run", "weak.toml", "out"));
    crate::assert_success(&out);
    let rows = std::fs::read_to_string(tmp.path().join("out/trajectories.csv")).unwrap();
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (outcome, limit) = (column("outcome"), column("limit"));
    let rows: Vec<Vec<&str>> = rows
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4);
    for row in &rows {
        assert_ne!(row[outcome], "completed", "{row:?}");
        assert_eq!(row[limit], "engines", "{row:?}");
    }
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(s["limits"]["engines"], 4, "{}", s["limits"]);
    for other in ["line", "lift", "none"] {
        assert_eq!(s["limits"][other], 0, "{}", s["limits"]);
    }
    let page = std::fs::read_to_string(tmp.path().join("out/index.html")).unwrap();
    assert!(
        page.contains("What held back the 4 missions that did not reach their end")
            && page.contains("<td id=\"limit-engines\">4</td>")
            && page.contains("<td id=\"limit-none\">0</td>"),
        "the page's limit table"
    );
}

#[test]
fn in_near_calm_the_engines_alone_bring_the_aerostat_back_to_its_path() {
    use skysail::engine::{cpu::CpuEngine, Engine};
    // In a steady 0.5 m/s the line draws the aerostat off each line's end
    // while its hull turns there (engines only: the hull's tilt is its only
    // side force), and the profile is at rest: the guidance's speed back to
    // the path and a winch that pays out a line pulling harder than asked
    // bring it back with most of its thrust unused. Flown with the
    // profile's speed and the line kept at its tension, 3 of these 8 were
    // drawn off and abandoned (limit `none`).
    let mut doc: toml_edit::DocumentMut = light_sweep_text(80.0, 8).parse().unwrap();
    doc["wind"]["speed"]["speed_mps"] = toml_edit::value(0.5);
    doc["control"]["mode"] = toml_edit::value("engines");
    let run = with_trajectories(&doc.to_string(), "tethered-sweep", 8);
    let out = CpuEngine::default().run(&run.plan, 0, &|_| {}).unwrap();
    for r in &out.results {
        assert_eq!(r.outcome, Outcome::Completed, "trajectory {}: {r:?}", r.id);
        assert!(r.limit.is_none(), "trajectory {}: {:?}", r.id, r.limit);
        assert!(
            r.saturated_frac < 0.05,
            "trajectory {}: {}",
            r.id,
            r.saturated_frac
        );
    }
}

#[test]
fn a_failure_is_named_for_the_limit_its_last_stall_held() {
    use skysail::model::result::{limit_of, StallWindow};
    let window = |saturated, drum_end, lift_bound| StallWindow {
        steps: 100,
        saturated,
        drum_end,
        lift_bound,
        sail_bound: 0,
    };
    let stalled = Outcome::TimedOut;
    assert_eq!(limit_of(stalled, &window(51, 0, 0)), Some(Limit::Engines));
    assert_eq!(limit_of(stalled, &window(50, 0, 0)), Some(Limit::None));
    // The line and the lift come before the engines: at the drum's end the
    // engines saturate pulling against a line that cannot pay out.
    assert_eq!(limit_of(stalled, &window(90, 60, 0)), Some(Limit::Line));
    assert_eq!(limit_of(stalled, &window(90, 0, 60)), Some(Limit::Lift));
    assert_eq!(
        limit_of(Outcome::PulledDown, &window(0, 0, 0)),
        Some(Limit::Lift)
    );
    assert_eq!(
        limit_of(Outcome::BlownOff, &window(80, 0, 0)),
        Some(Limit::Engines)
    );
    for reached in [Outcome::Completed, Outcome::OffTrack] {
        assert_eq!(limit_of(reached, &window(100, 100, 100)), None);
    }
    // The sail flown alone at its angle limit comes after the engines
    // (counted only with them off, so the two do not meet in a real stall).
    let sail = |sail_bound| StallWindow {
        sail_bound,
        ..window(0, 0, 0)
    };
    assert_eq!(limit_of(stalled, &sail(51)), Some(Limit::Sail));
    assert_eq!(limit_of(stalled, &sail(50)), Some(Limit::None));
    assert_eq!(
        limit_of(
            stalled,
            &StallWindow {
                saturated: 80,
                ..sail(90)
            }
        ),
        Some(Limit::Engines)
    );
    // An empty window (abandoned for lack of time just after a gain).
    assert_eq!(
        limit_of(stalled, &StallWindow::default()),
        Some(Limit::None)
    );
}
