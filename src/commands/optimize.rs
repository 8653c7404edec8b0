//! `skysail optimize`: the search flown, screened and confirmed into the
//! optimisation's folder, the optimum re-flown with its report beside the
//! base design, then the summaries and figures.

use super::*;
pub use crate::cli::OptimizeArgs;
use crate::optimize::{self, page, search, Evaluation, Problem, Stage};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// A design some evaluation needs that is not flown yet: what `--pending`
/// lists and `--evaluation` flies.
#[derive(Clone, Debug)]
struct Pending {
    folder: String,
    values: Vec<f64>,
    trajectories: u32,
}

/// Why an evaluation has no result.
enum Missing {
    /// Not flown yet, and this pass only plans (`--pending`).
    Pending,
    Failed(anyhow::Error),
}

/// Flies (or finds) evaluations into `dir`, once per design and count.
struct Flyer<'a> {
    p: &'a Problem,
    dir: PathBuf,
    how: Execution,
    engine_key: String,
    /// Fly what is missing, or only list it.
    fly: bool,
    slots: Mutex<HashMap<String, Arc<Mutex<Option<Evaluation>>>>>,
    /// Every evaluation at its first use, in the order the search used them.
    log: Mutex<Vec<Evaluation>>,
    pending: Mutex<Vec<Pending>>,
}

impl<'a> Flyer<'a> {
    /// The study case an evaluation is flown as: its key, shards and
    /// manifest are a study case's.
    fn case(&self, values: &[f64], trajectories: u32) -> crate::error::Result<crate::study::Case> {
        let (toml, run) = self.p.scenario(values, trajectories)?;
        Ok(crate::study::Case {
            name: optimize::folder_of(values, trajectories),
            labels: Vec::new(),
            toml,
            run,
            until: String::new(),
        })
    }

    /// The evaluation of `values` at `trajectories`, flown unless a
    /// finished one (verified) or its complete shards are there.
    fn get(
        &self,
        engine: &dyn Engine,
        values: &[f64],
        trajectories: u32,
        stage: Stage,
        generation: usize,
    ) -> std::result::Result<Evaluation, Missing> {
        let folder = optimize::folder_of(values, trajectories);
        let slot = self
            .slots
            .lock()
            .expect("not poisoned")
            .entry(folder.clone())
            .or_default()
            .clone();
        let mut slot = slot.lock().expect("not poisoned");
        if let Some(e) = slot.as_ref() {
            return Ok(e.clone());
        }
        let case = self
            .case(values, trajectories)
            .map_err(|e| Missing::Failed(e.into()))?;
        let dir = self.dir.join(&folder);
        let key = crate::study::case_key(&case, &self.engine_key);
        // Finished earlier (verified), or merged now from its shards. An
        // evaluation whose files changed is named, then flown (or listed)
        // again.
        let finished = crate::study::finished(&dir, &key);
        if let Err(why) = &finished {
            if dir.join("manifest.json").exists() {
                note!(
                    "evaluation {folder}: {why}; {}",
                    if self.fly {
                        "flying it again"
                    } else {
                        "listed as pending again"
                    }
                );
            }
        }
        let there = finished.is_ok()
            || super::sweep::merge_case_shards(
                &case,
                &case.run,
                &self.dir.join(format!("{folder}.shards")),
                &dir,
                &self.how,
            )
            .map_err(Missing::Failed)?;
        let summary: Value = if there {
            read_json(&dir.join("summary.json")).map_err(Missing::Failed)?
        } else if !self.fly {
            self.pending.lock().expect("not poisoned").push(Pending {
                folder,
                values: values.to_vec(),
                trajectories,
            });
            return Err(Missing::Pending);
        } else {
            let finish = |d: &Path, s: &crate::summary::Summary| {
                let ran = format!("{} {}", s.backend, s.precision);
                crate::study::Manifest::write(d, &crate::study::case_key(&case, &ran), &ran)
            };
            execute(engine, &case.run, &dir, &self.how, &finish).map_err(Missing::Failed)?;
            // Read back as a reused evaluation is, so that a fresh one and
            // a reused one score the same to the last bit.
            read_json(&dir.join("summary.json")).map_err(Missing::Failed)?
        };
        let e = optimize::assess(
            self.p,
            &summary,
            &folder,
            stage,
            generation,
            values,
            trajectories,
        );
        self.log.lock().expect("not poisoned").push(e.clone());
        *slot = Some(e.clone());
        Ok(e)
    }
}

impl Flyer<'_> {
    /// Whether `folder` has been evaluated in this process.
    fn has(&self, folder: &str) -> bool {
        self.slots
            .lock()
            .expect("not poisoned")
            .get(folder)
            .is_some_and(|s| s.lock().expect("not poisoned").is_some())
    }
}

fn read_json(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| {
        Error::Malformed {
            file: path.display().to_string(),
            message: format!("not JSON: {e}"),
        }
        .into()
    })
}

use serde_json::Value;

/// The incumbent: the best design confirmed feasible so far, with its
/// screening evaluation (which later candidates' screens are ranked
/// against: the same seeds, the same count).
#[derive(Clone)]
struct Incumbent {
    screen: Evaluation,
    confirm: Evaluation,
}

/// `skysail optimize`.
pub fn optimize(args: &OptimizeArgs) -> Result<()> {
    let p = optimize::load(&args.file, &args.fly.require)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("reports").join("optimize").join(&p.name));
    if let (Some(text), None) = (&args.shard, &args.evaluation) {
        return Err(Error::Flag {
            flag: "--shard".into(),
            value: text.clone(),
            valid: "shards one evaluation: give --evaluation FOLDER with it (not --pending)".into(),
        }
        .into());
    }
    if let Some(text) = &args.shard {
        parse_shard(text)?;
    }
    check_summary_to(args.fly.summary_to.as_deref())?;
    let plan_only = args.pending || args.evaluation.is_some();
    let engine = choose_engine(
        args.fly.backend,
        args.fly.threads,
        Precision::F32,
        None,
        args.fly.quiet || plan_only,
    )?;
    let how = Execution {
        backend: args.fly.backend,
        threads: args.fly.threads,
        precision: Precision::F32,
        quiet: true,
        no_report: true,
        max_memory_gib: args.fly.max_memory_gib,
    };
    let engine_key = format!("{} {}", engine.backend(), Precision::F32.name());
    let flyer = Flyer {
        p: &p,
        dir: out.join("evaluations"),
        how,
        engine_key,
        fly: !plan_only,
        slots: Mutex::default(),
        log: Mutex::default(),
        pending: Mutex::default(),
    };
    check_search_memory(&p, &flyer, args.fly.max_memory_gib, args.fly.threads)?;
    // Everything is checked: the folder is claimed now.
    report::files::claim(&out)?;
    if plan_only {
        return plan(&p, &flyer, engine.as_ref(), args, &out);
    }
    // Held for the whole optimisation: a second one into the same folder
    // fails at once.
    let staged = report::Staged::begin(&out)?;
    let quiet = args.fly.quiet;
    let searched = search_all(&p, &flyer, engine.as_ref(), args.fly.backend, quiet)?;
    let Searched {
        base,
        incumbent,
        convergence,
        ended,
        generations,
    } = searched;

    // Slices through the optimum, at the screening count.
    let mut slices = Vec::new();
    if let Some(inc) = &incumbent {
        for (i, v) in p.variables.iter().enumerate() {
            let mut xs = v.spread(p.budget.slice_points as usize);
            if p.budget.slice_points == 0 {
                break;
            }
            if !xs.contains(&inc.confirm.values[i]) {
                xs.push(inc.confirm.values[i]);
                xs.sort_by(f64::total_cmp);
            }
            let mut points = Vec::with_capacity(xs.len());
            for x in xs {
                let mut values = inc.confirm.values.clone();
                values[i] = x;
                let e = flyer
                    .get(
                        engine.as_ref(),
                        &values,
                        p.budget.screen_trajectories,
                        Stage::Slice,
                        usize::MAX,
                    )
                    .map_err(missing)?;
                points.push(e.folder);
            }
            if !quiet {
                say!(
                    "slice through the optimum along {}: {} designs",
                    v.name,
                    points.len()
                );
            }
            slices.push(page::Slice {
                variable: v.name.clone(),
                folders: points,
            });
        }
    }

    // The optimum re-flown at the confirmation count with its full report.
    let optimum_dir = out.join("optimum");
    let optimum = match &incumbent {
        Some(inc) => {
            let case = flyer.case(&inc.confirm.values, p.budget.confirm_trajectories)?;
            let key = crate::study::case_key(&case, &format!("report {}", flyer.engine_key));
            let run = Run {
                gates: p.gates.clone(),
                ..case.run.clone()
            };
            let summary = if crate::study::finished(&optimum_dir, &key).is_ok() {
                read_json(&optimum_dir.join("summary.json"))?
            } else {
                let how = Execution {
                    no_report: false,
                    ..flyer.how
                };
                let finish = |d: &Path, _: &crate::summary::Summary| {
                    crate::study::Manifest::write(d, &key, &flyer.engine_key)
                };
                let s = execute(engine.as_ref(), &run, &optimum_dir, &how, &finish)?;
                serde_json::to_value(&s).expect("summary serialises")
            };
            let base_dir = flyer.dir.join(&base.confirm.folder);
            let contrast = crate::study::contrast::contrast_named(
                &base_dir,
                "the base design",
                &optimum_dir,
                "the optimum",
                crate::study::contrast::Missions::MayDiffer,
            )?;
            let load = crate::report::data::RunData::load;
            let (da, db) = (load(&base_dir)?, load(&optimum_dir)?);
            let objective = crate::optimize::objective::objective_contrast(
                &p.objective.key,
                &da.results,
                &db.results,
                contrast.paired,
                da.summary.seed ^ 0x0b1e_c7,
            );
            Some(page::Optimum {
                evaluation: inc.confirm.clone(),
                screen: inc.screen.clone(),
                gates: gates::evaluate(&p.gates, &summary),
                contrast,
                objective,
                scenario: case.toml,
            })
        }
        None => None,
    };

    let log = flyer.log.into_inner().expect("not poisoned");
    let result = page::Found {
        base,
        optimum,
        convergence,
        slices,
        evaluations: log,
        generations,
        ended,
    };
    let summary = page::write(&p, &result, staged.dir())?;
    staged.commit_keeping_all(&["evaluations", "optimum"])?;
    if !quiet {
        say!("{}", summary.headline);
        say!("wrote {}", out.join("index.html").display());
    }
    let written = args.fly.summary_to.as_ref().map(|file| {
        let prefix = format!("{}/", out.display());
        let md = page::markdown(&p, &summary, &prefix);
        append_section(
            file,
            &md,
            &format!("optimisation {}", summary.optimisation),
            &out,
        )
    });
    let valued = result.evaluations.iter().any(|e| e.objective.is_some());
    let verdict = match &result_optimum(&summary) {
        None => Err(Error::NoFeasibleDesign {
            file: p.file.display().to_string(),
            why: if !valued {
                format!(
                    "no design gave the objective `{}` a value: it is undefined for every design flown (a tether quantity of a free flight, or a statistic of completed missions where none completed)",
                    p.objective.key
                )
            } else if p.constraints.is_empty() {
                "no design was judged on a defined objective".to_string()
            } else {
                "no design met every constraint on its 95 % interval".to_string()
            },
        }
        .into()),
        Some(opt) => judge(
            opt.iter().map(|v| ("optimum", v)),
            &out.display().to_string(),
        ),
    };
    verdict_and_summary(verdict, written)
}

fn result_optimum(s: &page::Summary) -> Option<Vec<gates::Verdict>> {
    s.optimum.as_ref().map(|o| o.gates.clone())
}

use crate::summary::gates;

fn missing(m: Missing) -> anyhow::Error {
    match m {
        Missing::Failed(e) => e,
        Missing::Pending => anyhow::anyhow!("an evaluation is not flown yet"),
    }
}

/// Memory one design holds while it flies beyond what its trajectories
/// need (its summary, statistics, figures' data and folder), bytes: about
/// 2.7 MB measured, with room.
const DESIGN_OVERHEAD_BYTES: f64 = 4e6;

/// Designs of a generation flown at once on the CPU: one a thread, so that
/// a generation's memory and rayon's nesting stay bounded whatever the
/// population.
fn designs_at_once(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(rayon::current_num_threads).max(1)
}

/// Refuses, before anything flies, a search whose confirmation runs or
/// whose generations would need more memory than a run may use.
fn check_search_memory(
    p: &Problem,
    flyer: &Flyer,
    limit_gib: Option<f64>,
    threads: Option<usize>,
) -> Result<()> {
    let n = threads.unwrap_or_else(rayon::current_num_threads);
    let start = p.start();
    let confirm = flyer.case(&start, p.budget.confirm_trajectories)?;
    let file = p.file.display();
    check_memory(
        &confirm.run.plan,
        0,
        limit_gib,
        n,
        &format!("budget.confirm_trajectories (in {file})"),
    )?;
    let screen = flyer.case(&start, p.budget.screen_trajectories)?;
    let at_once = designs_at_once(threads).min(p.budget.population as usize);
    let need = at_once as f64 * (memory_estimate(&screen.run.plan, 0) + DESIGN_OVERHEAD_BYTES);
    check_memory_bytes(
        need,
        &format!(
            "a generation, {at_once} designs of {} trajectories at once,",
            p.budget.screen_trajectories
        ),
        &format!("budget.screen_trajectories (in {file})"),
        u64::from(p.budget.screen_trajectories),
        limit_gib,
        n,
    )?;
    Ok(())
}

/// What the search left.
struct Searched {
    base: page::Base,
    incumbent: Option<Incumbent>,
    convergence: Vec<page::Progress>,
    ended: String,
    generations: usize,
}

/// The base design screened and confirmed, then the search's generations,
/// each flown (on the CPU several designs at once) and followed by the
/// confirmation of its most promising candidates.
fn search_all(
    p: &Problem,
    flyer: &Flyer,
    engine: &dyn Engine,
    backend: Backend,
    quiet: bool,
) -> Result<Searched> {
    let goal = p.objective.goal;
    let start = p.start();
    let base_screen = flyer
        .get(engine, &start, p.budget.screen_trajectories, Stage::Base, 0)
        .map_err(missing)?;
    let base_confirm = flyer
        .get(
            engine,
            &start,
            p.budget.confirm_trajectories,
            Stage::Base,
            0,
        )
        .map_err(missing)?;
    let mut incumbent = base_confirm.feasible.then(|| Incumbent {
        screen: base_screen.clone(),
        confirm: base_confirm.clone(),
    });
    let line = |e: &Evaluation| page::objective_text(p, e);
    if !quiet {
        say!(
            "base design: {} at {} trajectories, {}",
            line(&base_confirm),
            base_confirm.trajectories,
            if base_confirm.feasible {
                "feasible on the intervals"
            } else {
                "not feasible on the intervals"
            }
        );
    }
    let spent = |log: &[Evaluation], c: Stage| log.iter().filter(|e| e.stage == c).count();
    let progress = |inc: &Option<Incumbent>| {
        let log = flyer.log.lock().expect("not poisoned");
        page::Progress {
            screened: spent(&log, Stage::Screen) + 1,
            confirmed: spent(&log, Stage::Confirm),
            trajectories: log.iter().map(|e| u64::from(e.trajectories)).sum(),
            best: inc.as_ref().and_then(|i| i.confirm.objective),
            best_folder: inc.as_ref().map(|i| i.confirm.folder.clone()),
        }
    };
    let mut convergence = vec![progress(&incumbent)];
    let settings = search::Settings {
        start: p
            .variables
            .iter()
            .zip(&start)
            .map(|(v, &x)| v.unit(x))
            .collect(),
        step: search::FIRST_STEP,
        population: p.budget.population as usize,
        seed: p.seed,
    };
    // On the CPU a generation's designs fly at once, each on rayon's
    // threads too; a GPU flies them one after another.
    let cpu = (engine.backend() == "cpu").then(|| CpuEngine {
        threads: flyer.how.threads,
        lanes: backend != Backend::CpuScalar,
        ..Default::default()
    });
    let mut scores = search::Scores::new();
    let mut generations = 0;
    let ended = loop {
        let (generation, points) = match search::ask(&settings, &scores) {
            search::Ask::Score { generation, points } => (generation, points),
            search::Ask::Converged {
                generations: g,
                why,
            } => {
                generations = g;
                break format!("the search converged ({why})");
            }
        };
        let designs: Vec<Vec<f64>> = points
            .iter()
            .map(|u| {
                p.variables
                    .iter()
                    .zip(u)
                    .map(|(v, &x)| v.value(x))
                    .collect()
            })
            .collect();
        // Each design once, in the order first drawn.
        let mut distinct: Vec<&Vec<f64>> = Vec::new();
        for d in &designs {
            if !distinct.contains(&d) {
                distinct.push(d);
            }
        }
        // The search stops before a generation that would screen more
        // designs than the budget has; one that proposes only designs it
        // has flown (integers and choices) ends after as many generations
        // as the budget has designs.
        let screened = convergence.last().map_or(0, |c| c.screened);
        let new = distinct
            .iter()
            .filter(|d| !flyer.has(&optimize::folder_of(d, p.budget.screen_trajectories)))
            .count();
        if screened + new > p.budget.evaluations as usize
            || generation > p.budget.evaluations as usize
        {
            break "the budget of designs was spent".to_string();
        }
        generations = generation;
        let fly = |d: &Vec<f64>, e: &dyn Engine| {
            flyer.get(
                e,
                d,
                p.budget.screen_trajectories,
                Stage::Screen,
                generation,
            )
        };
        let flown: Vec<std::result::Result<Evaluation, Missing>> = match &cpu {
            Some(cpu) => distinct
                .chunks(designs_at_once(flyer.how.threads))
                .flat_map(|chunk| chunk.par_iter().map(|d| fly(d, cpu)).collect::<Vec<_>>())
                .collect(),
            None => distinct.iter().map(|d| fly(d, engine)).collect(),
        };
        let mut fresh = Vec::with_capacity(flown.len());
        for f in flown {
            fresh.push(f.map_err(missing)?);
        }
        for (u, d) in points.iter().zip(&designs) {
            let i = distinct.iter().position(|x| *x == d).expect("listed");
            scores.insert(search::key(u), fresh[i].score(goal));
        }
        // The generation's designs new to the log, best first (they were
        // logged in the order they finished in).
        let mut new: Vec<Evaluation> = fresh
            .iter()
            .filter(|e| e.stage == Stage::Screen && e.generation == generation)
            .cloned()
            .collect();
        new.sort_by(|a, b| {
            a.score(goal)
                .total_cmp(&b.score(goal))
                .then(a.folder.cmp(&b.folder))
        });
        {
            let mut log = flyer.log.lock().expect("not poisoned");
            log.retain(|e| !(e.stage == Stage::Screen && e.generation == generation));
            log.extend(new.iter().cloned());
        }
        let bar = incumbent
            .as_ref()
            .map_or(f64::INFINITY, |i| i.screen.score(goal));
        let promising: Vec<&Evaluation> = new
            .iter()
            .filter(|e| e.objective.is_some() && e.feasible_point && e.score(goal) < bar)
            .take(p.budget.confirm_per_generation as usize)
            .collect();
        let mut confirmed = 0;
        for s in promising {
            let c = flyer
                .get(
                    engine,
                    &s.values,
                    p.budget.confirm_trajectories,
                    Stage::Confirm,
                    generation,
                )
                .map_err(missing)?;
            let better = match (&incumbent, c.objective) {
                (_, None) => false,
                (None, Some(_)) => true,
                (Some(i), Some(v)) => i.confirm.objective.is_none_or(|w| goal.better(v, w)),
            };
            if c.feasible && better {
                incumbent = Some(Incumbent {
                    screen: s.clone(),
                    confirm: c.clone(),
                });
            }
            confirmed += 1;
        }
        convergence.push(progress(&incumbent));
        if !quiet {
            let best = new.first().map_or("none new".to_string(), line);
            let inc = incumbent
                .as_ref()
                .map_or("none feasible yet".to_string(), |i| line(&i.confirm));
            say!(
                "generation {generation}: {} new designs, best screened {best}; {confirmed} confirmed; incumbent {inc}",
                new.len()
            );
        }
    };
    Ok(Searched {
        base: page::Base {
            screen: base_screen,
            confirm: base_confirm,
            in_domain: p.base_in_domain(),
            note: p.base_note(),
        },
        incumbent,
        convergence,
        ended,
        generations,
    })
}

/// `--pending` and `--evaluation`: the search replayed over the finished
/// evaluations up to the first it lacks; lists those of that step, or
/// flies the one named (or one shard of it).
fn plan(
    p: &Problem,
    flyer: &Flyer,
    engine: &dyn Engine,
    args: &OptimizeArgs,
    out: &Path,
) -> Result<()> {
    let done = match search_all(p, flyer, engine, args.fly.backend, true) {
        Ok(_) => true,
        Err(_) if !flyer.pending.lock().expect("not poisoned").is_empty() => false,
        Err(e) => return Err(e),
    };
    let mut pending = flyer.pending.lock().expect("not poisoned").clone();
    pending.sort_by(|a, b| a.folder.cmp(&b.folder));
    pending.dedup_by(|a, b| a.folder == b.folder);
    let Some(which) = &args.evaluation else {
        for q in &pending {
            say!("{}", q.folder);
        }
        if done && !args.fly.quiet {
            note!(
                "every evaluation of the search is flown; `skysail optimize {}` finishes it",
                p.file.display()
            );
        }
        return Ok(());
    };
    let q = pending
        .iter()
        .find(|q| q.folder == *which)
        .ok_or_else(|| Error::Flag {
            flag: "--evaluation".into(),
            value: which.clone(),
            valid: if pending.is_empty() {
                "nothing is pending: every evaluation the search needs now is flown".into()
            } else {
                format!(
                    "one of the pending evaluations: {}",
                    pending
                        .iter()
                        .map(|q| q.folder.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
        })?;
    let case = flyer.case(&q.values, q.trajectories)?;
    let summary = match args.shard.as_deref() {
        Some(text) => {
            let (i, n) = parse_shard(text)?;
            let run = case.run.clone().sharded(i, n)?;
            let dir = out
                .join("evaluations")
                .join(format!("{}.shards", q.folder))
                .join(format!("{i}-of-{n}"));
            execute(engine, &run, &dir, &flyer.how, &|_, _| Ok(()))?
        }
        None => {
            let dir = out.join("evaluations").join(&q.folder);
            let finish = |d: &Path, s: &crate::summary::Summary| {
                let ran = format!("{} {}", s.backend, s.precision);
                crate::study::Manifest::write(d, &crate::study::case_key(&case, &ran), &ran)
            };
            execute(engine, &case.run, &dir, &flyer.how, &finish)?
        }
    };
    if !args.fly.quiet {
        say!("{}", task_line(&q.folder, &summary));
    }
    Ok(())
}
