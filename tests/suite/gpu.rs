//! The GPU engine against the CPU reference: one case, every path.
//!
//! Tests that need an adapter skip (saying so) when there is none, unless
//! SKYSAIL_REQUIRE_GPU=1 (set by `.ci/run`, where Mesa's lavapipe is
//! installed), which makes a missing adapter a failure.

use skysail::engine::cpu::CpuEngine;
use skysail::engine::gpu::{shader, GpuEngine, Stages, TableRead, Want};
use skysail::engine::{Engine, Precision, RunOutput};
use skysail::model::flight::{FlightResult, Outcome};
use skysail::model::wind::philox;
use skysail::scenario::{self, Overrides, Run};
use skysail::stats::sensitivity::mean_sd;

type MetricOf = fn(&FlightResult) -> f64;

#[test]
fn shader_validates() {
    let source = shader();
    let module = naga::front::wgsl::parse_str(&source)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{e:?}"));
    for entry in ["fly", "philox_check"] {
        assert!(
            module.entry_points.iter().any(|e| e.name == entry),
            "entry point {entry} missing"
        );
    }
}

/// The functions a pipeline of the kernel can call from `fly` once wgpu has
/// put `stages`' override constants in (naga's own `process_overrides`,
/// what wgpu runs before handing the module to the driver): a branch
/// whose condition folds to a constant is followed on its live side only,
/// as the driver's compiler removes the other.
fn reachable_from_fly(stages: Stages) -> std::collections::BTreeSet<String> {
    use naga::{Block, Expression, Handle, Literal, Module, Statement, UnaryOperator};
    fn constant(m: &Module, f: &naga::Function, e: Handle<Expression>) -> Option<bool> {
        match &f.expressions[e] {
            Expression::Literal(Literal::Bool(b)) => Some(*b),
            Expression::Constant(c) => match m.global_expressions[m.constants[*c].init] {
                Expression::Literal(Literal::Bool(b)) => Some(b),
                _ => None,
            },
            Expression::Unary {
                op: UnaryOperator::LogicalNot,
                expr,
            } => constant(m, f, *expr).map(|b| !b),
            _ => None,
        }
    }
    fn walk(
        m: &Module,
        f: &naga::Function,
        b: &Block,
        out: &mut std::collections::BTreeSet<String>,
    ) {
        for st in b.iter() {
            match st {
                Statement::Block(inner) => walk(m, f, inner, out),
                Statement::If {
                    condition,
                    accept,
                    reject,
                } => match constant(m, f, *condition) {
                    Some(true) => walk(m, f, accept, out),
                    Some(false) => walk(m, f, reject, out),
                    None => {
                        walk(m, f, accept, out);
                        walk(m, f, reject, out);
                    }
                },
                Statement::Switch { cases, .. } => {
                    for c in cases {
                        walk(m, f, &c.body, out);
                    }
                }
                Statement::Loop {
                    body, continuing, ..
                } => {
                    walk(m, f, body, out);
                    walk(m, f, continuing, out);
                }
                Statement::Call { function, .. } => {
                    let callee = &m.functions[*function];
                    let name = callee.name.clone().unwrap_or_default();
                    if out.insert(name) {
                        walk(m, callee, &callee.body, out);
                    }
                }
                _ => {}
            }
        }
    }
    let module = naga::front::wgsl::parse_str(&shader()).unwrap();
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap();
    let mut constants = naga::back::PipelineConstants::default();
    for (name, value) in stages.constants() {
        constants.insert(name.to_string(), value);
    }
    let (m, _) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((naga::ShaderStage::Compute, "fly")),
        &constants,
    )
    .unwrap();
    let fly = &m
        .entry_points
        .iter()
        .find(|e| e.name == "fly")
        .unwrap()
        .function;
    let mut out = std::collections::BTreeSet::new();
    walk(&m, fly, &fly.body, &mut out);
    out
}

/// A free flight's pipeline holds no tether, winch, vertical, buoyancy,
/// measured-record, gust or trace code: with every stage off none of their
/// functions can be called from `fly`, with every stage on each can (so
/// the inspection itself sees them), and each stage alone brings its own.
#[test]
fn a_free_flight_pipeline_holds_no_stage_code() {
    let stage_functions: [(&str, &[&str]); 6] = [
        (
            "tether",
            &[
                "tether_force",
                "catenary",
                "winch_command",
                "winch_reel",
                "winch_power",
                "anchor_at",
                "tension_bin",
                "starting_length",
            ],
        ),
        ("vertical", &["vertical_acc", "turb_w"]),
        ("buoyancy", &["buoyancy_command", "buoyancy_lift"]),
        ("record", &["record_mean_wind", "record_since"]),
        ("gusts", &["gust"]),
        ("traces", &["write_trace"]),
    ];
    let none = Stages {
        tether: false,
        vertical: false,
        buoyancy: false,
        record: false,
        gusts: false,
        traces: false,
    };
    let free = reachable_from_fly(none);
    let all = reachable_from_fly(Stages::ALL);
    for (stage, functions) in stage_functions {
        let mut alone = none;
        match stage {
            "tether" => alone.tether = true,
            "vertical" => alone.vertical = true,
            "buoyancy" => alone.buoyancy = true,
            "record" => alone.record = true,
            "gusts" => alone.gusts = true,
            _ => alone.traces = true,
        }
        let with = reachable_from_fly(alone);
        for f in functions {
            assert!(!free.contains(*f), "free flight can call {f} ({stage})");
            assert!(all.contains(*f), "every stage on, yet {f} is not called");
            assert!(with.contains(*f), "{stage} alone, yet {f} is not called");
        }
    }
    // The buoyancy's energy is counted where the altitude is a state and
    // buoyancy control moves it: both stages on.
    let mut both = none;
    both.vertical = true;
    both.buoyancy = true;
    assert!(
        !free.contains("buoyancy_energy") && reachable_from_fly(both).contains("buoyancy_energy")
    );
    // What every flight needs stays.
    for f in [
        "rk4_step",
        "control_allocate",
        "path_nearest",
        "table_lookup",
        "wind_step",
    ] {
        assert!(free.contains(f), "free flight lost {f}");
    }
}

pub fn gpu() -> Option<GpuEngine> {
    match GpuEngine::open(Want::Any) {
        Ok(g) => Some(g),
        Err(e) if std::env::var("SKYSAIL_REQUIRE_GPU").as_deref() == Ok("1") => {
            panic!("SKYSAIL_REQUIRE_GPU=1 but no usable adapter: {e}")
        }
        Err(e) => {
            eprintln!(
                "SKIPPED: no GPU adapter ({e}); set SKYSAIL_REQUIRE_GPU=1 to make this a failure"
            );
            None
        }
    }
}

/// Whether the adapter evaluates f32 as the CPU does: every operation
/// IEEE-rounded and none fused (Mesa's llvmpipe, what CI runs). There the
/// kernel's twins must give the CPU's bits; a hardware GPU's compiler
/// contracts a * b + c into one rounding, so there they are only close.
fn rounds_as_the_cpu(g: &GpuEngine) -> bool {
    g.gpu.describe().contains("llvmpipe")
}

#[test]
fn philox_streams_are_identical() {
    let Some(g) = gpu() else { return };
    for seed in [0u64, 1, 0xDEAD_BEEF_1234_5678] {
        let key = philox::key_for_seed(seed);
        let n = 4096;
        let got = g.philox_stream(key, n).unwrap();
        for (i, r) in got.iter().enumerate() {
            let i = i as u32;
            assert_eq!(
                *r,
                philox::draw(key, i, i % 4, 7 * i),
                "seed {seed}, counter {i}"
            );
        }
    }
}

/// The overrides of the bundled runs here: `trajectories`, two traced.
fn traced(trajectories: u32) -> Overrides {
    Overrides {
        trajectories: Some(trajectories),
        traces: Some(2),
        ..Default::default()
    }
}

fn bundled(name: &str, trajectories: u32) -> Run {
    let path = crate::root().join(format!("scenarios/{name}.toml"));
    scenario::load(&path, &traced(trajectories)).unwrap()
}

/// `bundled` flown in another control mode.
fn bundled_in_mode(name: &str, mode: &str, trajectories: u32) -> Run {
    let path = crate::root().join(format!("scenarios/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    let text = text.replace("mode = \"combined\"", &format!("mode = \"{mode}\""));
    scenario::from_str(
        &text,
        &format!("{name}.toml"),
        &crate::root().join("scenarios"),
        &traced(trajectories),
    )
    .unwrap()
}

/// Uniform f32 draws in [0, 1) from an xorshift64 stream seeded with `seed`
/// (24 bits each): test points, reproducible without a generator crate.
fn uniform_from(seed: u64) -> impl FnMut() -> f32 {
    let mut rng = seed;
    move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-9)
}

/// Relative difference of the means of `f` between two runs of the same
/// trajectories, over those that flew the same mission in both: both
/// completed, in flight times within 2 %. A trajectory near the wind limit
/// whose path diverged (it completes in one run and times out in the other,
/// or finishes 30 s later) would otherwise move the mean of a small set;
/// such pairs are counted and bounded instead (at most 1 + 10 %).
fn same_mission_mean_difference(
    name: &str,
    a: &[FlightResult],
    b: &[FlightResult],
    f: MetricOf,
) -> f64 {
    let same = |x: &FlightResult, y: &FlightResult| {
        x.outcome == Outcome::Completed
            && y.outcome == Outcome::Completed
            && rel(x.flight_time_s, y.flight_time_s) < 0.02
    };
    let pairs: Vec<_> = a.iter().zip(b).filter(|(x, y)| same(x, y)).collect();
    let diverged = a
        .iter()
        .zip(b)
        .filter(|(x, y)| {
            (x.outcome == Outcome::Completed || y.outcome == Outcome::Completed) && !same(x, y)
        })
        .count();
    assert!(
        diverged <= 1 + a.len() / 10,
        "{name}: {diverged} of {} trajectories flew different missions",
        a.len()
    );
    let n = pairs.len() as f64;
    let mean_a = pairs.iter().map(|p| f(p.0)).sum::<f64>() / n;
    let mean_b = pairs.iter().map(|p| f(p.1)).sum::<f64>() / n;
    rel(mean_b, mean_a)
}

fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Per-trajectory agreement of the GPU with the CPU f32 path.
///
/// Both run the same f32 arithmetic, but not bit for bit: WGSL's sin, cos,
/// log and sqrt are not correctly rounded and a GPU compiler may fuse
/// multiply-adds. The controller then amplifies last-bit differences in the
/// odd trajectory, because its choices are discontinuous decisions: the
/// cheapest sail angle, which end of the hull leads, the corner's bisector
/// that moves guidance to the next leg while the aerostat is nearly stopped
/// there (the same happens between f32 and f64 on the CPU). So most
/// trajectories agree to ~1e-5 while a few drift apart by percent; the
/// tolerance bounds the median and the 90th percentile per trajectory, and
/// the ensemble means over completed missions.
fn assert_agrees(name: &str, cpu: &RunOutput, gpu: &RunOutput) {
    let metrics: [(&str, MetricOf); 4] = [
        ("energy_j", |r| r.energy_j),
        ("rms_cross_track_m", |r| r.rms_cross_track_m),
        ("time_in_corridor_frac", |r| r.time_in_corridor_frac),
        ("progress_frac", |r| r.progress_frac),
    ];
    for (metric, f) in metrics {
        let d: Vec<f64> = cpu
            .results
            .iter()
            .zip(&gpu.results)
            .filter(|(a, b)| a.outcome.flown_to_end() && b.outcome.flown_to_end())
            .map(|(a, b)| rel(f(b), f(a)))
            .collect();
        let (p50, p90) = (quantile(d.clone(), 0.5), quantile(d, 0.9));
        eprintln!(
            "{name} {metric}: GPU vs CPU f32 per trajectory, median {p50:.1e}, p90 {p90:.1e}"
        );
        assert!(
            p50 < 1e-4,
            "{name} {metric}: median relative difference {p50}"
        );
        assert!(
            p90 < 2e-2,
            "{name} {metric}: 90th percentile relative difference {p90}"
        );
        let e = same_mission_mean_difference(name, &cpu.results, &gpu.results, f);
        assert!(
            e < 0.02,
            "{name} {metric}: means differ by {e} (GPU vs CPU)"
        );
    }
    let completed = |o: &RunOutput| {
        o.results
            .iter()
            .filter(|r| r.outcome == Outcome::Completed)
            .count() as i64
    };
    assert!((completed(cpu) - completed(gpu)).abs() <= 1 + cpu.results.len() as i64 / 50);
    // Traces: the same rows as the CPU's for the first trajectories.
    for ((ic, tc), (ig, tg)) in cpu.traces.iter().zip(&gpu.traces) {
        assert_eq!(ic, ig);
        assert!(
            tc.len().abs_diff(tg.len()) <= tc.len() / 20,
            "{name}: trace {ic} lengths {} vs {}",
            tc.len(),
            tg.len()
        );
        for k in [0usize, 1, 10, 100] {
            let (a, b) = (&tc[k], &tg[k]);
            assert_eq!(a.t_s, b.t_s);
            let close = (a.x_m - b.x_m).abs() < 1e-3
                && (a.heading_deg - b.heading_deg).abs() < 1e-3
                && (a.wind_x_mps - b.wind_x_mps).abs() < 1e-5
                && (a.wind_y_mps - b.wind_y_mps).abs() < 1e-5
                && (a.f1_n - b.f1_n).abs() < 1e-2;
            assert!(close, "{name}: trace {ic} row {k}: {a:?} vs {b:?}");
        }
    }
}

#[test]
fn every_backend_thread_count_and_chunking_agrees() {
    let gpu_engine = gpu();
    for (name, n) in [
        ("crop-survey", 48u32),
        ("forest-transect", 32),
        ("crop-survey-measured", 32),
    ] {
        let run = bundled(name, n);
        let plan = &run.plan;
        let cpu = |threads: usize, chunk: usize, precision: Precision| {
            CpuEngine {
                threads: Some(threads),
                chunk,
                precision,
                ..Default::default()
            }
            .run(plan, run.traces, &|_| {})
            .unwrap()
        };
        let reference = cpu(1, 1, Precision::F32);
        for (threads, chunk) in [(2, 1), (2, 5), (1, 16)] {
            let other = cpu(threads, chunk, Precision::F32);
            assert_eq!(
                other.results, reference.results,
                "{name}: {threads} threads, chunk {chunk}"
            );
            assert_eq!(other.traces, reference.traces);
        }
        // The f32 error against the f64 reference: small per trajectory in
        // the typical case, larger in the odd chaotic one.
        let f64_run = cpu(2, 4, Precision::F64);
        for (metric, f) in [
            (
                "energy_j",
                (|r: &FlightResult| r.energy_j) as fn(&FlightResult) -> f64,
            ),
            ("rms_cross_track_m", |r| r.rms_cross_track_m),
        ] {
            let d: Vec<f64> = reference
                .results
                .iter()
                .zip(&f64_run.results)
                .map(|(a, b)| rel(f(a), f(b)))
                .collect();
            let p50 = quantile(d, 0.5);
            let e = same_mission_mean_difference(name, &reference.results, &f64_run.results, f);
            eprintln!("{name} {metric}: f32 vs f64 reference, median per trajectory {p50:.1e}, mean {e:.1e}");
            assert!(
                p50 < 0.02 && e < 0.05,
                "{name} {metric}: f32 vs f64 median {p50}, mean {e}"
            );
        }
        let Some(mut g) = gpu_engine
            .as_ref()
            .map(|_| GpuEngine::open(Want::Any).unwrap())
        else {
            continue;
        };
        g.steps_per_dispatch = Some(500);
        let base = g.run(plan, run.traces, &|_| {}).unwrap();
        assert_agrees(name, &reference, &base);
        // Chunk size, dispatch length and how many invocations share the
        // work queue (which invocation flies which trajectory, and when)
        // change nothing on the device.
        for (chunk, per, slots) in [
            (Some(7), Some(1237), Some(3)),
            (Some(n), Some(2048), Some(16)),
            (Some(n), Some(333), Some(n)),
            (None, None, None),
        ] {
            g.chunk = chunk;
            g.steps_per_dispatch = per;
            g.slots = slots;
            let other = g.run(plan, run.traces, &|_| {}).unwrap();
            assert_eq!(
                other.results, base.results,
                "{name}: chunk {chunk:?}, steps per dispatch {per:?}, slots {slots:?}"
            );
            assert_eq!(other.traces, base.traces);
        }
    }
}

/// Lookups at random points across the whole table (hull angle, sail angle
/// within the limits, speeds below, inside and above the axis).
fn probe_points(n: usize) -> Vec<[f32; 3]> {
    let key = philox::key_for_seed(42);
    (0..n as u32)
        .map(|i| {
            let r = philox::draw(key, i, 9, 0);
            let u = |x: u32| philox::uniform01(x) as f32;
            [
                (u(r[0]) * 2.0 - 1.0) * std::f32::consts::PI,
                (u(r[1]) * 2.0 - 1.0) * 30f32.to_radians(),
                u(r[2]) * 18.0,
            ]
        })
        .collect()
}

#[test]
fn texture_lookup_matches_the_cpu_and_filtered_error_is_bounded() {
    let Some(exact) = gpu() else { return };
    let run = bundled("crop-survey", 1);
    let ctx = skysail::model::flight::Context::<f32>::new(&run.plan);
    let points = probe_points(20_000);
    let want: Vec<[f32; 4]> = points
        .iter()
        .map(|p| ctx.table.table_lookup(p[0], p[1], p[2]))
        .collect();
    // Force scale: the largest magnitude of each channel over the probe.
    let scale: Vec<f32> = (0..3)
        .map(|k| want.iter().map(|w| w[k].abs()).fold(1e-6, f32::max))
        .collect();
    let worst = |got: &[[f32; 4]]| -> [f32; 3] {
        let mut w = [0f32; 3];
        for (g, x) in got.iter().zip(&want) {
            for k in 0..3 {
                w[k] = w[k].max((g[k] - x[k]).abs() / scale[k]);
            }
        }
        w
    };
    let got = exact.table_probe(&run.plan, &points).unwrap();
    let e = worst(&got);
    let bits = got
        .iter()
        .zip(&want)
        .filter(|(g, w)| (0..3).any(|k| g[k].to_bits() != w[k].to_bits()))
        .count();
    eprintln!(
        "texel-load lookup vs CPU: worst error / channel scale = {e:?}; {bits} of {} not bit-identical",
        points.len()
    );
    if rounds_as_the_cpu(&exact) {
        assert_eq!(
            bits, 0,
            "texel-load lookups that differ from the CPU's bits"
        );
    }
    assert!(e.iter().all(|&x| x < 1e-5), "{e:?}");

    let mut filtered = GpuEngine::new(exact.gpu.clone(), TableRead::Filtered).unwrap();
    for half in [false, true] {
        filtered.half_table = half;
        let got = filtered.table_probe(&run.plan, &points).unwrap();
        let e = worst(&got);
        eprintln!(
            "filtered lookup ({:?}) vs CPU: worst error / channel scale = {e:?}",
            filtered.table_format()
        );
        assert!(e.iter().all(|&x| x < 2e-2), "{e:?}");
    }
}

/// The ids of the trajectories whose results differ in any bit between two
/// runs of the same plan.
fn differing(a: &RunOutput, b: &RunOutput) -> Vec<u32> {
    a.results
        .iter()
        .zip(&b.results)
        .filter(|(x, y)| x != y)
        .map(|(x, _)| x.id)
        .collect()
}

/// The share of trajectories on which the GPU and the CPU f32 engine part
/// ways: of 256 of the default survey, those with another outcome or with
/// energy, RMS cross-track, time in the corridor or progress more than
/// 1e-3 apart (relative). The kernel's twins do the CPU's operations in
/// the CPU's order, the model's own sine, cosine, logarithm and atan2 on
/// both sides, and `kept` where the driver's algebra would change a value
/// (docs/performance.md): on lavapipe, which rounds as the CPU, every
/// result of all 256 is the CPU's to the bit; on other adapters at most 25
/// (10 %) part.
#[test]
fn per_trajectory_agreement_of_gpu_and_cpu() {
    let Some(engine) = gpu() else { return };
    let run = bundled("crop-survey", 256);
    let cpu = CpuEngine::default().run(&run.plan, 0, &|_| {}).unwrap();
    let gpu = engine.run(&run.plan, 0, &|_| {}).unwrap();
    let metrics: [MetricOf; 5] = [
        |r| r.energy_j,
        |r| r.rms_cross_track_m,
        |r| r.time_in_corridor_frac,
        |r| r.corridor_coverage_frac,
        |r| r.progress_frac,
    ];
    let apart = cpu
        .results
        .iter()
        .zip(&gpu.results)
        .filter(|(a, b)| {
            a.outcome != b.outcome
                || metrics.iter().any(|f| {
                    let (x, y) = (f(a), f(b));
                    (x.is_finite() || y.is_finite()) && (rel(y, x).is_nan() || rel(y, x) > 1e-3)
                })
        })
        .count();
    let identical = 256 - differing(&cpu, &gpu).len();
    eprintln!(
        "GPU vs CPU f32: {apart} of 256 trajectories more than 1e-3 apart in some metric, {identical} identical"
    );
    if rounds_as_the_cpu(&engine) {
        assert_eq!(
            identical,
            256,
            "{} of 256 trajectories differ from the CPU's",
            256 - identical
        );
    }
    assert!(
        apart <= 25,
        "{apart} of 256 trajectories apart (at most 25)"
    );
}

/// Tethered and towed flight on the GPU against the CPU f32 path: on
/// lavapipe, which rounds as the CPU, every trajectory's result is the
/// CPU's to the bit (the line, the winch and the vertical balance included);
/// on other adapters, as an ensemble, no trajectory may change its outcome
/// beyond 1 + 2 % of the run and the means of energy, cross-track error and
/// peak line tension may move by under a quarter of their standard error.
#[test]
fn tethered_and_towed_ensembles_agree_with_the_cpu() {
    let Some(engine) = gpu() else { return };
    for (name, mode) in [
        ("tethered-sweep", "combined"),
        ("towed-survey", "combined"),
        ("tethered-sweep", "engines"),
        ("tethered-sweep", "sail"),
    ] {
        let run = bundled_in_mode(name, mode, 64);
        let name = format!("{name} ({mode})");
        let cpu = CpuEngine::default().run(&run.plan, 0, &|_| {}).unwrap();
        let gpu = engine.run(&run.plan, 0, &|_| {}).unwrap();
        let n = cpu.results.len();
        if rounds_as_the_cpu(&engine) {
            let apart = differing(&cpu, &gpu);
            assert!(
                apart.is_empty(),
                "{name}: {} of {n} trajectories differ from the CPU's (the first: {:?})",
                apart.len(),
                &apart[..apart.len().min(8)]
            );
        }
        let flips = cpu
            .results
            .iter()
            .zip(&gpu.results)
            .filter(|(a, b)| a.outcome != b.outcome)
            .count();
        assert!(
            flips <= 1 + n / 50,
            "{name}: {flips} of {n} trajectories change their outcome"
        );
        let metrics: [(&str, MetricOf); 3] = [
            ("energy_j", |r| r.energy_j),
            ("rms_cross_track_m", |r| r.rms_cross_track_m),
            ("max_tension_n", |r| r.tether.unwrap().max_tension_n),
        ];
        for (metric, f) in metrics {
            let a: Vec<f64> = cpu.results.iter().map(f).collect();
            let b: Vec<f64> = gpu.results.iter().map(f).collect();
            let (m, sd) = mean_sd(&a);
            let (m_gpu, _) = mean_sd(&b);
            let shift = (m_gpu - m) / (sd / (n as f64).sqrt());
            eprintln!(
                "{name} {metric}: GPU mean {m_gpu:.4} against CPU {m:.4}, {shift:+.3} standard errors"
            );
            assert!(
                shift.abs() < 0.25,
                "{name} {metric}: the GPU's mean is {shift:+.3} standard errors from the CPU's"
            );
        }
    }
}

/// The structs shared with the kernel, read from `src/engine/gpu/layout.rs`
/// as written: (name, fields as (name, element type, count, array)).
type Fields = Vec<(String, String, u32, bool)>;

fn rust_layouts() -> Vec<(String, Fields)> {
    let text = std::fs::read_to_string(crate::root().join("src/engine/gpu/layout.rs")).unwrap();
    let mut out = Vec::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        let Some(name) = l
            .strip_prefix("pub struct ")
            .and_then(|r| r.strip_suffix(" {"))
        else {
            continue;
        };
        let mut fields = Vec::new();
        for f in lines.by_ref() {
            let f = f.trim();
            if f == "}" {
                break;
            }
            let Some((field, ty)) = f.strip_prefix("pub ").and_then(|r| r.split_once(": ")) else {
                continue;
            };
            let ty = ty.trim_end_matches(',');
            let (elem, n, array) = match ty.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
                Some(inner) => {
                    let (e, n) = inner.split_once("; ").unwrap();
                    (e.to_string(), n.parse().unwrap(), true)
                }
                None => (ty.to_string(), 1, false),
            };
            fields.push((field.to_string(), elem, n, array));
        }
        out.push((name.to_string(), fields));
    }
    out
}

/// Every Rust struct shared with the kernel against the WGSL struct of the
/// same name, through naga's layouter (no GPU needed): the same size, and
/// each Rust field a scalar starting where the WGSL member of the same name
/// and scalar type starts, the fields covering the struct.
#[test]
fn rust_and_wgsl_structs_have_one_layout() {
    let module = naga::front::wgsl::parse_str(&shader()).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let sizes = [
        (
            "Params",
            std::mem::size_of::<skysail::engine::gpu::layout::Params>(),
        ),
        (
            "TrajIn",
            std::mem::size_of::<skysail::engine::gpu::layout::TrajIn>(),
        ),
        (
            "TrajState",
            std::mem::size_of::<skysail::engine::gpu::layout::TrajState>(),
        ),
        (
            "Segment",
            std::mem::size_of::<skysail::engine::gpu::layout::Segment>(),
        ),
    ];
    let rust = rust_layouts();
    for (name, size) in sizes {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no WGSL struct {name}"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct in WGSL")
        };
        assert_eq!(
            layouter[handle].size as usize, size,
            "{name}: WGSL size vs Rust size_of"
        );
        let kind = |m: &naga::StructMember| match module.types[m.ty].inner {
            naga::TypeInner::Scalar(s) => match s.kind {
                naga::ScalarKind::Float => "f32",
                naga::ScalarKind::Uint => "u32",
                naga::ScalarKind::Sint => "i32",
                _ => "other",
            },
            _ => "other",
        };
        let fields = &rust.iter().find(|(n, _)| n == name).unwrap().1;
        let mut offset = 0u32;
        for (field, elem, n, array) in fields {
            let at = members
                .iter()
                .position(|m| m.offset == offset)
                .unwrap_or_else(|| panic!("{name}.{field}: no WGSL member at offset {offset}"));
            assert!(
                !array,
                "{name}.{field}: an array; name each field as the WGSL does"
            );
            let m = &members[at];
            assert_eq!(
                m.name.as_deref(),
                Some(field.as_str()),
                "{name} at offset {offset}"
            );
            assert_eq!(kind(m), elem, "{name}.{field}: scalar type");
            offset += 4 * n;
        }
        assert_eq!(
            offset as usize, size,
            "{name}: the Rust fields cover the struct"
        );
    }
}

/// The WGSL twins of the model's own functions give the CPU's bits (on an
/// adapter that rounds as the CPU does; within 4 units in the last place
/// elsewhere): sine, cosine, logarithm, atan2, the angle wrap and the
/// vector norm at angles and magnitudes a flight sees (including sign
/// changes and the octant boundaries of atan2).
#[test]
fn the_model_functions_have_bit_identical_gpu_twins() {
    use skysail::model::real::{fast_atan2, ln_f32, sin_cos_f32, wrap_pi, V2};
    let Some(g) = gpu() else { return };
    let exact = rounds_as_the_cpu(&g);
    let mut next = uniform_from(0x2545_F491_4F6C_DD1D);
    let mut points: Vec<[f32; 2]> = (0..8192)
        .map(|k| {
            let scale = [0.01f32, 1.0, 10.0, 400.0][k % 4];
            [(2.0 * next() - 1.0) * scale, (2.0 * next() - 1.0) * scale]
        })
        .collect();
    points.extend([
        [1.0, 1.0],
        [-1.0, 1.0],
        [0.5, -0.5],
        [std::f32::consts::PI, 0.0],
        [-std::f32::consts::PI, 0.0],
    ]);
    let got = g.math_probe(&points).unwrap();
    let names = ["sin", "cos", "ln", "atan2", "wrap_pi", "norm"];
    let mut apart = [0usize; 6];
    let mut example: [Option<String>; 6] = Default::default();
    for (p, d) in points.iter().zip(&got) {
        let (s, c) = sin_cos_f32([p[0]]);
        let want = [
            s[0],
            c[0],
            ln_f32([p[0].abs()])[0],
            fast_atan2(p[1], p[0]),
            wrap_pi(p[0]),
            V2::new(p[0], p[1]).norm(),
        ];
        for j in 0..6 {
            let close = (want[j] - d[j]).abs() <= 4.0 * f32::EPSILON * want[j].abs().max(1.0);
            if if exact {
                want[j].to_bits() != d[j].to_bits()
            } else {
                !close
            } {
                apart[j] += 1;
                example[j].get_or_insert(format!("{p:?}: CPU {:e}, GPU {:e}", want[j], d[j]));
            }
        }
    }
    let failures: Vec<String> = (0..6)
        .filter(|&j| apart[j] > 0)
        .map(|j| {
            format!(
                "{}: {} of {} points differ from the CPU's, e.g. {}",
                names[j],
                apart[j],
                points.len(),
                example[j].as_deref().unwrap_or("")
            )
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The line's solve on the device against the CPU's: the catenary (hanging
/// free and lying on the ground, with and without ground friction) and the
/// winch's planned length, at 4096 points across the bundled missions'
/// geometry. On lavapipe every output is the CPU's to the bit; elsewhere
/// within 1e-4 (relative) for the points that are not at a regime's edge.
#[test]
fn the_line_solve_has_a_bit_identical_gpu_twin() {
    use skysail::model::tether::{catenary, unstretched_for, TetherParams};
    let Some(g) = gpu() else { return };
    let exact = rounds_as_the_cpu(&g);
    let mut next = uniform_from(0x9E37_79B9_7F4A_7C15);
    let w = (0.0068 * 9.80665) as f32;
    let ea = 5e4f32;
    for mu in [0.0f32, 0.5] {
        let points: Vec<[f32; 6]> = (0..4096)
            .map(|_| {
                let span = 5.0 + 395.0 * next();
                let rise = 20.0 + 180.0 * next();
                let chord = span.hypot(rise);
                let l0 = chord * (0.98 + 0.6 * next());
                [span, rise, l0, chord, span / chord, 1.0 + 199.0 * next()]
            })
            .collect();
        let got = g.line_probe(w, ea, mu * w, &points).unwrap();
        let mut tp = TetherParams::<f32>::off();
        tp.on = true;
        tp.weight = w;
        tp.ea = ea;
        tp.friction_w = mu * w;
        let mut apart = 0;
        let mut first = None;
        for (p, d) in points.iter().zip(&got) {
            let c = catenary::<f32>(p[0], p[1], p[2], w, ea, mu * w);
            let cpu = [
                c.h,
                c.v,
                c.anchor_tension,
                c.grounded,
                c.radial_stiffness,
                unstretched_for::<f32>(&tp, p[3], p[4], p[5]),
            ];
            let differs = cpu.iter().zip(d).any(|(a, b)| {
                if exact {
                    a.to_bits() != b.to_bits()
                } else {
                    (a - b).abs() > 1e-4 * a.abs().max(1.0)
                }
            });
            if differs {
                apart += 1;
                first.get_or_insert((*p, cpu, *d));
            }
        }
        let most = if exact { 0 } else { points.len() / 100 };
        assert!(
            apart <= most,
            "friction {mu}: {apart} of {} points apart (the first: {first:?})",
            points.len()
        );
    }
}
