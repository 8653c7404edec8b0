//! `skysail bench`: throughput of the engines, the RK4 kernel alone, and the
//! mission in calm air against its energy floor.

use super::*;
pub use crate::cli::BenchArgs;
use crate::cli::EngineChoice;

/// `skysail bench --compare A,B,...`: the scenario flown on each backend in
/// turn, `rounds` times, each backend's median rate against the first's.
/// The scenario at `path` with `trajectories` and no traces: a benchmark
/// times the flying alone.
fn untraced(path: &Path, trajectories: Option<u32>) -> Result<scenario::Run> {
    Ok(scenario::load(
        path,
        &Overrides {
            trajectories,
            traces: Some(0),
            ..Default::default()
        },
    )?)
}

fn bench_compare(
    path: &Path,
    trajectories: Option<u32>,
    threads: Option<usize>,
    choices: &[EngineChoice],
    gpu_table: Option<TableRead>,
    rounds: u32,
    json: bool,
) -> Result<()> {
    let run = untraced(path, trajectories)?;
    let engines = choices
        .iter()
        .map(|c| {
            let table = c.table.map(Into::into).or(match c.backend {
                Backend::Gpu | Backend::Auto => gpu_table,
                _ => None,
            });
            choose_engine(c.backend, threads, Precision::F32, table, true)
        })
        .collect::<Result<Vec<_>>>()?;
    let rounds = rounds.max(1);
    let mut rates = vec![Vec::new(); engines.len()];
    let mut names = vec![String::new(); engines.len()];
    let mut steps = vec![0u64; engines.len()];
    for _ in 0..rounds {
        for (i, e) in engines.iter().enumerate() {
            let t0 = Instant::now();
            let out = e.run(&run.plan, 0, &|_| {})?;
            let wall = t0.elapsed().as_secs_f64();
            let summary = run.summary(&out, wall);
            rates[i].push(summary.throughput_traj_steps_per_s);
            names[i] = format!("{} ({})", out.backend, out.adapter);
            steps[i] = summary.integrated_steps;
        }
    }
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let base = median(&rates[0]);
    if json {
        let rows: Vec<_> = (0..engines.len())
            .map(|i| {
                serde_json::json!({
                    "engine": names[i],
                    "traj_steps_per_s": rates[i],
                    "median_traj_steps_per_s": median(&rates[i]),
                    "against_first": median(&rates[i]) / base,
                    "integrated_steps": steps[i],
                })
            })
            .collect();
        say!(
            "{}",
            serde_json::json!({"scenario": run.name, "trajectories": run.plan.trajectories, "rounds": rounds, "engines": rows})
        );
    } else {
        say!(
            "{}: {} trajectories x up to {} steps, {} rounds (median trajectory-steps/s)",
            run.name,
            run.plan.trajectories,
            run.plan.steps(),
            rounds
        );
        for i in 0..engines.len() {
            say!(
                "  {:<40} {:.3e}  {:.2}x  ({} steps integrated)",
                names[i],
                median(&rates[i]),
                median(&rates[i]) / base,
                steps[i]
            );
        }
    }
    Ok(())
}

/// `skysail bench --kernel`: the RK4 step (table lookups and tether
/// included) of the scalar model against its lane version, 8 x f32, on one
/// thread, each lane a trajectory of the scenario in its own mean wind,
/// restarted at rest every 2,000 steps.
fn bench_kernel(path: &Path, json: bool) -> Result<()> {
    use crate::model::dynamics::{self as scalar, rk4_step, Body, Controls, State};
    use crate::model::flight::{Context, TrajectoryConsts};
    use crate::model::lanes::L;
    use crate::model::num::Lanes;
    use crate::model::real::V2;
    use crate::model::tether::TetherStep;
    const N: usize = 8;
    const STEPS: u32 = 400_000;
    const RESTART: u32 = 2_000;
    let run = scenario::load(path, &Overrides::default())?;
    let plan = &run.plan;
    let ctx = Context::<f32>::new(plan);
    let tc: Vec<TrajectoryConsts<f32>> = (0..N as u32)
        .map(|i| TrajectoryConsts::new(plan, i))
        .collect();
    let wind: Vec<V2<f32>> = tc
        .iter()
        .map(|t| {
            let (s, c) = t.wind.from_rad.sin_cos();
            V2::new(-s, -c).scale(t.wind.mean_speed)
        })
        .collect();
    let rest = |i: usize| scalar::State {
        heading: (-wind[i]).angle(),
        ..Default::default()
    };
    let controls = scalar::Controls {
        sail: 0.1,
        f1: 10.0,
        f2: 12.0,
    };
    let dt = ctx.dt;
    let ts = TetherStep {
        anchor: crate::model::tether::anchor_at(&ctx.tether, 0.0),
        l0: 1e4,
        ..Default::default()
    };
    let t0 = Instant::now();
    let mut check = 0.0f64;
    for i in 0..N {
        let mut s = rest(i);
        for k in 0..STEPS / N as u32 {
            if k % RESTART == 0 {
                s = rest(i);
            }
            s = scalar::rk4_step(
                &ctx.table,
                &tc[i].body,
                &s,
                &controls,
                wind[i],
                wind[i],
                dt,
                &ctx.tether,
                &ctx.vertical,
                &ts,
            )
            .0;
        }
        check += s.pos.x as f64;
    }
    let scalar_rate = STEPS as f64 / t0.elapsed().as_secs_f64();
    let body = Body::<L<f32, N>>::from_lanes(|i| tc[i].body);
    let c = Controls::<L<f32, N>>::splat(&controls);
    let w = V2::<L<f32, N>>::from_lanes(|i| wind[i]);
    let lts = TetherStep::<L<f32, N>>::splat(&ts);
    let start = State::<L<f32, N>>::from_lanes(rest);
    let fly = || {
        let mut s = start;
        for k in 0..STEPS / N as u32 {
            if k % RESTART == 0 {
                s = start;
            }
            s = rk4_step(
                &ctx.table,
                &body,
                &s,
                &c,
                w,
                w,
                L::splat(dt),
                &ctx.tether,
                &ctx.vertical,
                &lts,
            )
            .0;
        }
        s
    };
    let t0 = Instant::now();
    let s = fly();
    let lane_rate = STEPS as f64 / t0.elapsed().as_secs_f64();
    let lane_check: f64 = s.pos.x.0.iter().map(|&x| x as f64).sum();
    // Both flew the same steps: the lane version gives the scalar's bits.
    let same = lane_check == check;
    if json {
        say!(
            "{}",
            serde_json::json!({
                "scenario": run.name,
                "scalar_steps_per_s": scalar_rate,
                "lanes": N,
                "lane_steps_per_s": lane_rate,
                "same_result": same,
            })
        );
    } else {
        say!(
            "{}: RK4 step on one thread: scalar {:.3e} steps/s, lanes (8 x f32) {:.3e} steps/s ({:.1}x){}",
            run.name,
            scalar_rate,
            lane_rate,
            lane_rate / scalar_rate,
            if same { "" } else { "; the results differ" }
        );
    }
    Ok(())
}

/// `skysail bench --calm`: the scenario's mission in calm air (nominal
/// aerostat, f64, CPU) against its energy floor (`model::ideal`).
fn bench_calm(path: &Path, json: bool) -> Result<()> {
    let run = scenario::load(path, &Overrides::default())?;
    let t0 = Instant::now();
    let (flown, floor) = crate::model::ideal::calm_check(&run.plan);
    let wall = t0.elapsed().as_secs_f64();
    let ratio = flown.energy_j / floor.straight_j();
    let ratio_to_plan = flown.energy_j / floor.planned_j();
    if json {
        say!(
            "{}",
            serde_json::json!({
                "scenario": run.name,
                "outcome": flown.outcome.name(),
                "energy_j": flown.energy_j,
                "straight_j": floor.straight_j(),
                "pivot_j": floor.pivot_j(),
                "planned_j": floor.planned_j(),
                "ideal_drag_j": floor.drag_j,
                "ideal_kinetic_j": floor.kinetic_j,
                "ideal_turn_j": floor.turn_j,
                "pivot_kinetic_j": floor.pivot_kinetic_j,
                "ratio": ratio,
                "ratio_to_plan": ratio_to_plan,
                "target_ratio": CALM_TARGET_RATIO,
                "rms_cross_track_m": flown.rms_cross_track_m,
                "max_cross_track_m": flown.max_cross_track_m,
                "flight_time_s": flown.flight_time_s,
                "wall_s": wall,
            })
        );
    } else {
        say!(
            "{} in calm air (nominal aerostat, f64): {}, {:.0} s, RMS cross-track {:.2} m, max {:.2} m",
            run.name,
            flown.outcome.name(),
            flown.flight_time_s,
            flown.rms_cross_track_m,
            flown.max_cross_track_m
        );
        say!("  electrical energy {:.2} kJ", flown.energy_j * 1e-3);
        say!(
            "  floors: straight line {:.2} kJ (drag along the legs); stop and pivot at every corner {:.2} kJ (+ {:.2} kJ of speed-ups); planned turns {:.2} kJ (+ {:.2} kJ of speed-ups, + {:.2} kJ carrying the arcs)",
            floor.straight_j() * 1e-3,
            floor.pivot_j() * 1e-3,
            floor.pivot_kinetic_j * 1e-3,
            floor.planned_j() * 1e-3,
            floor.kinetic_j * 1e-3,
            floor.turn_j * 1e-3
        );
        say!(
            "  ratio to the straight line {:.2} (target at most {:.1}); to the planned turns' floor {:.2}",
            ratio,
            CALM_TARGET_RATIO,
            ratio_to_plan
        );
    }
    Ok(())
}

/// One batch size of `bench --coverage`: how often a batch's 95 % interval
/// of the limit holds the pool's limit.
#[derive(Debug, Default, serde::Serialize)]
struct Coverage {
    trajectories: u32,
    replications: u32,
    /// Batches that establish the limit, and of those, whose interval
    /// holds the pool's, lies wholly above it, or wholly below it.
    established: u32,
    covered: u32,
    above: u32,
    below: u32,
    coverage: f64,
    /// Batches fitted with the logistic and with the spline.
    logistic: u32,
    spline: u32,
    /// Batches whose 95 % Wilson interval of success holds the pool's rate.
    success_covered: u32,
}

/// `skysail bench --coverage N --batch 400,1000`: the replication study
/// of the wind limit's interval (docs/outputs.md).
fn bench_coverage(
    path: &Path,
    backend: Backend,
    threads: Option<usize>,
    reps: u32,
    batches: &[u32],
    json: bool,
) -> Result<()> {
    use crate::stats::envelope::Shape;
    use crate::stats::logistic::{wind_limit, Trend, WindLimit};
    use rayon::prelude::*;
    let largest = batches.iter().copied().max().unwrap_or(0);
    if reps == 0 || largest == 0 {
        return Err(Error::Flag {
            flag: if reps == 0 { "--coverage" } else { "--batch" }.into(),
            value: if reps == 0 {
                reps.to_string()
            } else {
                format!("{batches:?}")
            },
            valid: "at least 1 replication of at least 1 trajectory".into(),
        }
        .into());
    }
    let pool = reps.checked_mul(largest).ok_or_else(|| Error::Flag {
        flag: "--coverage".into(),
        value: reps.to_string(),
        valid: format!(
            "at most {} batches of {largest} trajectories",
            u32::MAX / largest
        ),
    })?;
    let run = untraced(path, Some(pool))?;
    let engine = choose_engine(backend, threads, Precision::F32, None, json)?;
    let t0 = Instant::now();
    let out = engine.run(&run.plan, 0, &|_| {})?;
    let fly_s = t0.elapsed().as_secs_f64();
    let outcomes = |rs: &[crate::model::flight::FlightResult]| -> (Vec<f64>, Vec<bool>) {
        (
            rs.iter().map(|r| r.mean_wind_speed_mps).collect(),
            rs.iter()
                .map(|r| r.outcome == crate::model::flight::Outcome::Completed)
                .collect(),
        )
    };
    // The limit on the trend's side of a run: the highest wind at 90 %
    // success, or the lowest where success rises with wind.
    let limit = |w: &WindLimit| match w.trend {
        Some(Trend::Rises) => (w.min_p90, w.min_p90_ci95),
        _ => (w.p90, w.p90_ci95),
    };
    let (u, ok) = outcomes(&out.results);
    let long = wind_limit(&u, &ok, run.plan.seed);
    let rate = ok.iter().filter(|&&o| o).count() as f64 / ok.len() as f64;
    let (Some(truth), _) = limit(&long) else {
        return Err(Error::Incomparable {
            message: format!(
                "{}: the pool of {pool} trajectories does not establish a 90 % wind limit ({}); \
                 a coverage study needs one",
                path.display(),
                long.headline()
            ),
        }
        .into());
    };
    let t1 = Instant::now();
    let rows: Vec<Coverage> = batches
        .iter()
        .map(|&b| {
            let per: Vec<(Option<(f64, [f64; 2])>, Option<Shape>, bool)> = (0..reps)
                .into_par_iter()
                .map(|r| {
                    let lo = (r * b) as usize;
                    let (u, ok) = outcomes(&out.results[lo..lo + b as usize]);
                    let w = wind_limit(&u, &ok, run.plan.seed ^ u64::from(r));
                    let ci = w.success_interval();
                    let got = match limit(&w) {
                        (Some(v), Some(ci)) => Some((v, ci)),
                        _ => None,
                    };
                    (got, w.shape, ci[0] <= rate && rate <= ci[1])
                })
                .collect();
            let mut c = Coverage {
                trajectories: b,
                replications: reps,
                ..Default::default()
            };
            for (got, shape, s) in per {
                c.success_covered += s as u32;
                c.logistic += (shape == Some(Shape::Logistic)) as u32;
                c.spline += (shape == Some(Shape::Spline)) as u32;
                if let Some((_, [a, z])) = got {
                    c.established += 1;
                    c.covered += (a <= truth && truth <= z) as u32;
                    c.above += (a > truth) as u32;
                    c.below += (z < truth) as u32;
                }
            }
            c.coverage = c.covered as f64 / c.established.max(1) as f64;
            c
        })
        .collect();
    let stats_s = t1.elapsed().as_secs_f64();
    if json {
        say!(
            "{}",
            serde_json::json!({
                "scenario": run.name,
                "pool": pool,
                "long_run": {
                    "limit_mps": truth,
                    "ci95": limit(&long).1,
                    "trend": long.trend,
                    "shape": long.shape,
                    "success": rate,
                    "headline": long.headline(),
                },
                "batches": rows,
                "fly_s": fly_s,
                "statistics_s": stats_s,
            })
        );
        return Ok(());
    }
    say!(
        "{}: {pool} trajectories flown in {fly_s:.0} s; the pool's {}",
        run.name,
        long.headline()
    );
    say!("  envelope: {}", long.fit_words());
    for c in &rows {
        say!(
            "  {} batches of {}: {} establish a limit; their 95 % interval holds the pool's {truth:.2} m/s in {} ({:.1} %), lies wholly above it in {} ({:.1} %) and wholly below in {}; {} logistic, {} spline; the success interval holds the pool's {:.2} % in {} ({:.1} %)",
            c.replications,
            c.trajectories,
            c.established,
            c.covered,
            100.0 * c.coverage,
            c.above,
            100.0 * c.above as f64 / c.established.max(1) as f64,
            c.below,
            c.logistic,
            c.spline,
            100.0 * rate,
            c.success_covered,
            100.0 * c.success_covered as f64 / c.replications as f64
        );
    }
    Ok(())
}

/// The calm-air energy ratio the controller is held to (docs/controller.md).
pub const CALM_TARGET_RATIO: f64 = 1.5;

/// `skysail bench`.
pub fn bench(args: &BenchArgs) -> Result<()> {
    let BenchArgs {
        ref scenario,
        backend,
        trajectories,
        threads,
        json,
        gpu_table,
        calm,
        kernel,
        ref compare,
        rounds,
        coverage,
        ref batch,
    } = *args;
    let t_build = Instant::now();
    let default = Path::new("scenarios/crop-survey.toml");
    let path = scenario.as_deref().unwrap_or(default);
    if calm {
        return bench_calm(path, json);
    }
    if kernel {
        return bench_kernel(path, json);
    }
    if let Some(reps) = coverage {
        return bench_coverage(path, backend, threads, reps, batch, json);
    }
    if !compare.is_empty() {
        return bench_compare(
            path,
            trajectories,
            threads,
            compare,
            gpu_table.map(Into::into),
            rounds,
            json,
        );
    }
    let run = untraced(path, trajectories)?;
    let table_build_s = t_build.elapsed().as_secs_f64();
    let gpu_table = gpu_table.map(Into::into);
    let engine = choose_engine(backend, threads, Precision::F32, gpu_table, json)?;
    let t0 = Instant::now();
    let out = engine.run(&run.plan, 0, &|_| {})?;
    let wall = t0.elapsed().as_secs_f64();
    let t_stats = Instant::now();
    let summary = run.summary(&out, wall);
    let stats_s = t_stats.elapsed().as_secs_f64();
    let t = &out.timings;
    let report = serde_json::json!({
        "scenario": run.name,
        "backend": out.backend,
        "adapter": out.adapter,
        "trajectories": run.plan.trajectories,
        "steps_per_trajectory": run.plan.steps(),
        "integrated_steps": summary.integrated_steps,
        "wall_s": wall,
        "traj_steps_per_s": summary.throughput_traj_steps_per_s,
        "table_build_s": table_build_s,
        "setup_upload_s": t.setup_s,
        "trajectory_upload_s": t.upload_s,
        "dispatch_s": t.dispatch_s,
        "readback_s": t.readback_s,
        "statistics_s": stats_s,
        "gpu_table": gpu_table.map(|t: TableRead| t.name()),
        "dispatches": t.dispatches,
        "longest_dispatch_s": t.longest_dispatch_s,
        "compile_s": t.compile_s,
        "slots": t.slots,
        "steps_per_dispatch_cap": t.steps_per_dispatch_cap,
        "outcomes": summary.stats.outcomes,
    });
    if json {
        say!("{report}");
    } else {
        say!(
            "{} on {} ({}): {} trajectories x up to {} steps",
            run.name,
            out.backend,
            out.adapter,
            run.plan.trajectories,
            run.plan.steps()
        );
        say!(
            "  {:.3e} trajectory-steps/s ({} steps integrated in {:.3} s)",
            summary.throughput_traj_steps_per_s,
            summary.integrated_steps,
            wall
        );
        say!(
            "  table build {:.3} s, setup and upload {:.3} s, per-trajectory upload {:.3} s, flying {:.3} s, readback {:.3} s, statistics {:.3} s",
            table_build_s, t.setup_s, t.upload_s, t.dispatch_s, t.readback_s, stats_s
        );
        if t.dispatches > 0 {
            say!(
                "  pipeline compile {:.3} s, {} dispatches (at most {} steps each), longest {:.3} s, {} invocations",
                t.compile_s,
                t.dispatches,
                t.steps_per_dispatch_cap,
                t.longest_dispatch_s,
                t.slots
            );
        }
    }
    Ok(())
}
