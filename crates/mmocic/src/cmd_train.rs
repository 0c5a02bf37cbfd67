//! `mmocic train | sweep | plot` (cli.md, "Simulation and learning").

use crate::setup;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::Parser;
use missions::runner::{Policy, Scenario};
use trainer::charts;
use trainer::sweep::{run_sweep_with, SweepJournal, SweepSettings, SweepTask};
use trainer::{Executor, MissionSweep, RunOptions, TrainConfig};

fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .context("building the thread pool")
}

/// Where `train` and `sweep` run their missions: this process's thread pool, or (feature
/// `mpi`, started by mpirun/srun) the ranks of an MPI job, `threads` threads each.
struct Ranks {
    pool: rayon::ThreadPool,
    #[cfg(feature = "mpi")]
    cluster: Option<trainer::exec::mpi::Cluster>,
}

impl Ranks {
    /// `threads`: the --threads option; else `default` in one process, and per MPI rank
    /// SLURM's --cpus-per-task, else OMP_NUM_THREADS, else 1 (one rank per core).
    fn start(threads: Option<usize>, default: usize) -> anyhow::Result<Self> {
        if let Some(n) = threads.filter(|&n| n > crate::cmd_run::MAX_THREADS) {
            anyhow::bail!("--threads {n}: at most {}", crate::cmd_run::MAX_THREADS);
        }
        #[cfg(feature = "mpi")]
        if trainer::exec::mpi::launched_by_mpi() {
            let from_env = |v: &str| std::env::var(v).ok().and_then(|s| s.trim().parse().ok());
            let per_rank = threads
                .or_else(|| from_env("SLURM_CPUS_PER_TASK"))
                .or_else(|| from_env("OMP_NUM_THREADS"))
                .unwrap_or(1);
            let cluster = trainer::exec::mpi::Cluster::init(per_rank)?;
            return Ok(Ranks { pool: pool(1)?, cluster: Some(cluster) });
        }
        Ok(Ranks {
            pool: pool(threads.unwrap_or(default))?,
            #[cfg(feature = "mpi")]
            cluster: None,
        })
    }

    /// Whether this process is an MPI rank other than 0.
    fn is_worker(&self) -> bool {
        #[cfg(feature = "mpi")]
        if let Some(c) = &self.cluster {
            return !c.is_root();
        }
        false
    }

    /// On a worker rank: serves rank 0's jobs, then the exit code; `None` on rank 0.
    fn serve(&self, factory: &trainer::exec::TaskFactory<'_>) -> anyhow::Result<Option<ExitCode>> {
        #[cfg(feature = "mpi")]
        if let Some(c) = self.cluster.as_ref().filter(|c| !c.is_root()) {
            c.serve(factory)?;
            return Ok(Some(ExitCode::SUCCESS));
        }
        let _ = factory;
        Ok(None)
    }

    fn executor(&self) -> Executor<'_> {
        #[cfg(feature = "mpi")]
        if let Some(c) = &self.cluster {
            return Executor::mpi(c);
        }
        Executor::local(&self.pool)
    }

    /// "N threads", or "R MPI ranks x N threads".
    fn describe(&self) -> String {
        #[cfg(feature = "mpi")]
        if let Some(c) = &self.cluster {
            let t = c.threads_per_rank();
            let all_same = t.windows(2).all(|w| w[0] == w[1]);
            return if all_same {
                format!("{} MPI ranks x {} threads", c.size(), c.threads())
            } else {
                format!("{} MPI ranks, threads {t:?}", c.size())
            };
        }
        format!("{} threads", self.pool.current_num_threads())
    }

    /// Rank 0's communication figures on stderr (MPI with more than one rank).
    fn report(&self, what: &str) {
        #[cfg(feature = "mpi")]
        if let Some(c) = self.cluster.as_ref().filter(|c| c.size() > 1) {
            let s = c.stats();
            let per = |x: f64| if s.maps > 0 { x / s.maps as f64 } else { 0.0 };
            eprintln!(
                "{what}: mpi: {}; {} jobs, {} batches; per job: broadcast {:.0} B in {:.6} s, \
                 gather {:.0} B of results + {:.0} B of batches in {:.6} s, wall {:.3} s",
                self.describe(),
                s.maps,
                s.batches,
                per(s.job_bytes as f64),
                per(s.broadcast_seconds),
                per(s.result_bytes as f64),
                per(s.batch_bytes as f64),
                per(s.gather_seconds),
                per(s.map_seconds)
            );
        }
        let _ = what;
    }
}

/// Cooperative coevolution (CCEA with difference rewards) of one network per vehicle.
#[derive(Debug, Parser)]
#[command(name = "mmocic train", bin_name = "mmocic train")]
struct TrainArgs {
    /// YAML configuration (the authors' coevolve.py keys, plus ours).
    config: PathBuf,
    /// Run directory (default: ./<config stem>.run).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue from the newest checkpoint in the run directory, reusing the missions its
    /// journal holds of the generation that was running (trial_<t>/journal.csv).
    #[arg(long)]
    resume: bool,
    /// Run a fixed short workload (2 generations, 8 teams, 2 rollouts each) and print
    /// `missions_per_second: X` as the last line.
    #[arg(long)]
    bench: bool,
    /// Worker threads (default: the config's num_processes); under mpirun, threads per
    /// rank (default: SLURM_CPUS_PER_TASK, else OMP_NUM_THREADS, else 1). Results do not
    /// depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Stop after this generation (its checkpoint written), as if interrupted.
    #[arg(long, value_name = "GEN")]
    stop_after: Option<usize>,
    /// Stop once this many missions run by this invocation are in the generation's journal
    /// (trial_<t>/journal.csv), as if killed in the middle of the generation; `--resume`
    /// reuses them. With 0 and --resume: checks the journal (how many missions it gives the
    /// next generation) and stops without running any.
    #[arg(long, value_name = "N")]
    stop_after_missions: Option<usize>,
    /// Do not train: (re)draw the training curve of the run directory (--out), e.g. of a
    /// run in progress or resumed. Writes DIR/training_curve.csv (per generation: missions
    /// so far, best team's G and standard error over its rollouts, mean G of all teams,
    /// FollowCOM's G and standard error on the same rollouts) and training_curve.svg/.png.
    /// FollowCOM runs in the run's model on the generations not yet in
    /// trial_<t>/baseline.csv (kept there); the kinematic model has no FollowCOM.
    #[arg(long, conflicts_with_all = ["bench", "resume", "stop_after", "stop_after_missions"])]
    curve: bool,
}

/// `mmocic train CONFIG [--out DIR] [--resume] [--bench]`.
pub(crate) fn train(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match setup::args::<TrainArgs>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
    };
    setup::logging(setup::IN_PROCESS);
    let mut cfg = TrainConfig::load(&a.config)?;
    let rollouts = trainer::model::rollouts(&cfg, &a.config)?;
    let stem = a.config.file_stem().map_or("train".into(), |s| s.to_string_lossy().to_string());
    if a.bench {
        // The fixed workload: the config's mission, a small population.
        cfg.num_trials = 1;
        cfg.num_generations = 1;
        cfg.population_size = 8;
        cfg.rollouts_per_team = 2;
        cfg.n_team_elites = cfg.n_team_elites.min(2);
        cfg.n_individual_elites = cfg.n_individual_elites.min(2);
        cfg.n_tourn_teams = cfg.n_tourn_teams.min(2);
        cfg.load_checkpoint = false;
    }
    // FollowCOM in the run's model, for --curve.
    let base_model = if a.curve { trainer::model::follow_com(&cfg, &a.config)? } else { None };
    let ranks = Ranks::start(a.threads, cfg.threads)?;
    let gen_tasks = trainer::worker_tasks(&cfg, rollouts.as_ref());
    let base_tasks = base_model.as_deref().map(|m| trainer::report::baseline_tasks(&cfg, m));
    let factory = |kind: &str, context: &[u8]| match &base_tasks {
        Some(b) if kind == trainer::report::BASELINE_JOB => b(kind, context),
        _ => gen_tasks(kind, context),
    };
    if let Some(code) = ranks.serve(&factory)? {
        return Ok(code);
    }
    if a.curve {
        let out = a.out.clone().unwrap_or_else(|| PathBuf::from(format!("{stem}.run")));
        trainer::run::check_run_dir(&cfg, &out)?;
        let exec = ranks.executor();
        for t in 0..cfg.num_trials {
            let tdir = out.join(format!("trial_{t}"));
            if !tdir.join("fitness.csv").exists() {
                continue;
            }
            if let Some(m) = &base_model {
                charts::update_baseline(&cfg, &tdir, m.as_ref(), &exec, &mut print_baseline)?;
            }
            let files = charts::write_curve(&cfg, &out, &tdir, t, base_model.is_some())?;
            println!("curve_csv: {}", files.csv.display());
            println!("curve_plot: {}", files.svg.display());
            println!("curve_png: {}", files.png.display());
        }
        ranks.report("mmocic train --curve");
        return Ok(ExitCode::SUCCESS);
    }
    let mut temp_out = None;
    let out = if a.bench {
        match a.out.clone() {
            Some(o) => o,
            None => {
                let d =
                    std::env::temp_dir().join(format!("mmocic-train-bench-{}", std::process::id()));
                let _ = std::fs::remove_dir_all(&d);
                temp_out = Some(d.clone());
                d
            }
        }
    } else {
        a.out.clone().unwrap_or_else(|| PathBuf::from(format!("{stem}.run")))
    };
    if !a.bench {
        explain_resume(&cfg, &out, a.resume)?;
    }
    let opts = RunOptions {
        out: out.clone(),
        resume: a.resume,
        stop_after: a.stop_after,
        stop_after_missions: a.stop_after_missions,
        threads: a.threads,
    };
    eprintln!(
        "mmocic train: {} vehicles, population {}, {} rollouts/team, generations 0..={}, {}, model {} ({}), out {}",
        cfg.team_size(),
        cfg.population_size,
        cfg.rollouts_per_team,
        cfg.num_generations,
        ranks.describe(),
        cfg.rollout_model,
        cfg.scenario,
        out.display()
    );
    let start = Instant::now();
    // Within a generation, missions done (on every rank) every 10 s (a generation of full
    // missions takes minutes); the generation's line follows it.
    let progress = MissionProgress::new(
        "mmocic train: this generation".into(),
        cfg.population_size * cfg.rollouts_per_team,
        false,
    );
    let on_mission = || progress.mission_done(false);
    let exec = ranks.executor().with_progress(&on_mission);
    let summary = trainer::train_with(&exec, &cfg, rollouts.as_ref(), &opts, &mut |e| match e {
        trainer::TrainEvent::Started { trial, generation, missions, reused, journal, notes } => {
            for n in *notes {
                eprintln!("mmocic train: {n}");
            }
            if *reused > 0 {
                eprintln!(
                    "mmocic train: trial {trial} gen {generation}: {reused} of {missions} missions reused from {}, {} to run",
                    journal.display(),
                    missions - reused
                );
            }
            progress.begin(*missions, *reused);
        }
        trainer::TrainEvent::Finished(r) => eprintln!("{}", r.line()),
    })?;
    ranks.report("mmocic train");
    let wall = start.elapsed().as_secs_f64();
    if let Some(d) = temp_out {
        let _ = std::fs::remove_dir_all(d);
    }
    println!("generations: {}", summary.generations);
    println!("missions: {}", summary.missions);
    println!("seconds: {wall:.3}");
    if summary.reused > 0 {
        println!("reused_missions: {}", summary.reused);
    }
    if let Some(g) = summary.stopped_in_generation {
        println!(
            "stopped: after {} missions, in generation {g} (its journal is kept for --resume)",
            a.stop_after_missions.unwrap_or(0)
        );
    } else if summary.stopped {
        println!("stopped: after generation {}", a.stop_after.unwrap_or(0));
    } else if !a.bench {
        println!("run_dir: {}", out.display());
    }
    let mps = if summary.rollout_seconds > 0.0 {
        summary.missions as f64 / summary.rollout_seconds
    } else {
        0.0
    };
    println!("missions_per_second: {mps:.3}");
    Ok(ExitCode::SUCCESS)
}

/// Says what a run directory that already holds checkpoints will do, and refuses a grown
/// `num_generations` without `--resume` (it would silently extend the run).
fn explain_resume(cfg: &TrainConfig, out: &Path, resume: bool) -> anyhow::Result<()> {
    match trainer::run::resume_note(cfg, out, resume)? {
        Some(trainer::run::ResumeNote::Complete { newest: g }) => eprintln!(
            "mmocic train: {} is already complete (generations 0..={g} done, num_generations {}): nothing to run",
            out.display(),
            cfg.num_generations
        ),
        Some(trainer::run::ResumeNote::Resuming { newest: g }) => eprintln!(
            "mmocic train: resuming from generation {} (checkpoint of generation {g} in {}), up to generation {}",
            g + 1,
            out.display(),
            cfg.num_generations
        ),
        None => {}
    }
    Ok(())
}

/// Zero-shot weight sweep: NN vs COLREGs priority weights, Pareto fronts of
/// swimmers rescued vs near misses.
#[derive(Debug, Parser)]
#[command(name = "mmocic sweep", bin_name = "mmocic sweep")]
struct SweepArgs {
    /// Scenario (built-in name or file); default paper-12v (4 rescue vehicles + 8 COLREGs
    /// disruptive agents, 20 swimmers: the paper's ablation experiment).
    #[arg(long, default_value = "paper-12v")]
    scenario: String,
    /// Directory of neural_network_abe<k>.csv files (the coevolved team); default: the
    /// scenario's `nets`.
    #[arg(long)]
    nets: Option<PathBuf>,
    /// Which policies: coevolved, baseline (FollowCOM) or both.
    #[arg(long, default_value = "both")]
    policy: String,
    /// Missions per setting.
    #[arg(long, default_value_t = 50)]
    missions: usize,
    /// The authors' script steps (NN weight 450, 425, ..., 0) instead of 10 % steps.
    #[arg(long)]
    authors_steps: bool,
    /// NN + COLREGs weight.
    #[arg(long, default_value_t = 450.0)]
    total: f64,
    /// Evaluation times (s), comma-separated.
    #[arg(long, default_value = "100,200,300")]
    times: String,
    /// Mission i of every setting uses seed SEED + i.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (sweep.csv, pareto.svg/png, and missions.csv: every mission as it
    /// finishes).
    #[arg(long, default_value = "sweep.run")]
    out: PathBuf,
    /// Go on with the sweep in --out: the missions its missions.csv holds are not run again
    /// (the result equals an uninterrupted sweep's). Without it, missions.csv starts afresh.
    #[arg(long)]
    resume: bool,
    /// Worker threads (default: the cores); under mpirun, threads per rank (default:
    /// SLURM_CPUS_PER_TASK, else OMP_NUM_THREADS, else 1). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

/// Missions finished of a batch (a sweep's policy, a training generation) on stderr, at most
/// every 10 s. After the batch's last mission it starts over: the next generation.
struct MissionProgress {
    /// What the line starts with, e.g. "mmocic sweep: coevolved".
    label: String,
    /// Missions in a batch.
    total: usize,
    /// Also print a batch's last mission, and how many came from the sweep's journal.
    sweep: bool,
    state: std::sync::Mutex<ProgressState>,
}

struct ProgressState {
    start: Instant,
    last: Instant,
    done: usize,
    reused: usize,
    /// Missions in the current batch.
    total: usize,
}

impl MissionProgress {
    fn new(label: String, total: usize, sweep: bool) -> Self {
        let now = Instant::now();
        let state = ProgressState { start: now, last: now, done: 0, reused: 0, total };
        MissionProgress { label, total, sweep, state: std::sync::Mutex::new(state) }
    }

    /// A batch (a training generation) of `total` missions starts, `reused` of them taken
    /// from a journal (they are counted done and not run).
    fn begin(&self, total: usize, reused: usize) {
        let Ok(mut st) = self.state.lock() else { return };
        let now = Instant::now();
        *st = ProgressState { start: now, last: now, done: reused, reused, total };
    }

    /// Counts one mission (`reused`: taken from the journal, not run).
    fn mission_done(&self, reused: bool) {
        let Ok(mut st) = self.state.lock() else { return };
        st.done += 1;
        st.reused += usize::from(reused);
        let total = st.total;
        let last_of_batch = st.done >= total;
        if (last_of_batch && self.sweep) || (!last_of_batch && st.last.elapsed().as_secs() >= 10) {
            st.last = Instant::now();
            let secs = st.start.elapsed().as_secs_f64();
            let ran = st.done - st.reused;
            let rate = if secs > 0.0 { ran as f64 / secs } else { 0.0 };
            let left = total.saturating_sub(st.done);
            let secs_left = if rate > 0.0 { left as f64 / rate } else { 0.0 };
            let eta = if secs_left < 120.0 {
                format!("{secs_left:.0} s")
            } else {
                format!("{:.0} min", secs_left / 60.0)
            };
            let reused = if self.sweep {
                format!(" ({} from missions.csv)", st.reused)
            } else if st.reused > 0 {
                format!(" ({} reused from the journal)", st.reused)
            } else {
                String::new()
            };
            eprintln!(
                "{}: {}/{total} missions{reused}, {rate:.2} missions/s, about {eta} left",
                self.label, st.done
            );
        }
        if last_of_batch {
            let now = Instant::now();
            *st = ProgressState { start: now, last: now, done: 0, reused: 0, total: self.total };
        }
    }
}

/// `mmocic sweep ...`.
pub(crate) fn sweep(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match setup::args::<SweepArgs>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
    };
    setup::logging(setup::IN_PROCESS);
    let scenario = Scenario::load(&a.scenario)?;
    let times: Vec<f64> = a
        .times
        .split(',')
        .map(|t| t.trim().parse::<f64>().with_context(|| format!("--times: {t:?} is not a number")))
        .collect::<anyhow::Result<_>>()?;
    if times.iter().any(|t| !(t.is_finite() && *t > 0.0)) {
        bail!("--times must be positive seconds");
    }
    if let Some(t) = times.iter().find(|t| **t > scenario.time_limit) {
        bail!(
            "--times {t}: beyond the scenario's time limit of {} s (a mission ends there)",
            scenario.time_limit
        );
    }
    if !(a.total.is_finite() && a.total > 0.0) {
        bail!("--total must be a positive weight, got {}", a.total);
    }
    if a.missions == 0 {
        bail!("--missions must be at least 1");
    }
    if a.missions as u64 > crate::cmd_run::MAX_MISSIONS {
        bail!("--missions {}: at most {} per setting", a.missions, crate::cmd_run::MAX_MISSIONS);
    }
    let mut times = times;
    times.sort_by(f64::total_cmp);
    times.dedup();
    let settings = SweepSettings {
        total_weight: a.total,
        colregs_fractions: if a.authors_steps {
            SweepSettings::authors_steps()
        } else {
            SweepSettings::ten_percent_steps()
        },
        missions: a.missions,
        times,
        seed: a.seed,
    };
    let mut policies: Vec<(&str, Policy)> = Vec::new();
    if matches!(a.policy.as_str(), "coevolved" | "both") {
        // --nets DIR, else the scenario's `nets =` (a built-in's own team is embedded).
        let policy = match a.nets.clone() {
            Some(dir) => Policy::NetworkDir(mission_files::paths::resolve_arg(&dir)),
            None => Policy::from_scenario(&scenario)?.context(
                "the coevolved policy needs --nets DIR (neural_network_abe<k>.csv files), or use --policy baseline",
            )?,
        };
        policies.push(("coevolved", policy));
    }
    if matches!(a.policy.as_str(), "baseline" | "both") {
        policies.push(("baseline", Policy::Baseline));
    }
    if policies.is_empty() {
        bail!("--policy must be coevolved, baseline or both, got {:?}", a.policy);
    }
    let ranks =
        Ranks::start(a.threads, std::thread::available_parallelism().map_or(1, |n| n.get()))?;
    let sweeps: Vec<(&str, MissionSweep)> = policies
        .into_iter()
        .map(|(name, policy)| (name, MissionSweep { scenario: scenario.clone(), policy }))
        .collect();
    let factory = |kind: &str, context: &[u8]| {
        let name = std::str::from_utf8(context).unwrap_or_default();
        match sweeps.iter().find(|(n, _)| *n == name) {
            Some((_, m)) if kind == trainer::sweep::SWEEP_JOB => {
                Ok(Box::new(SweepTask::new(&settings, m)) as Box<dyn trainer::exec::RemoteTask>)
            }
            _ => Err(format!("a sweep has no {kind:?} job for policy {name:?}")),
        }
    };
    if let Some(code) = ranks.serve(&factory)? {
        return Ok(code);
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let journal_path = a.out.join("missions.csv");
    let identity = format!(
        "mmocic sweep of scenario {}, team {}",
        a.scenario,
        a.nets.as_ref().map_or("of the scenario".to_string(), |d| d.display().to_string())
    );
    let journal = if a.resume {
        SweepJournal::resume(&journal_path, &identity, &settings.times)?
    } else {
        SweepJournal::create(&journal_path, &identity, &settings.times)?
    };
    let mut points = Vec::new();
    let start = Instant::now();
    let exec = ranks.executor();
    for (name, m) in &sweeps {
        eprintln!(
            "mmocic sweep: {name}: {} settings x {} missions, each evaluated at {:?} s",
            settings.colregs_fractions.len(),
            settings.missions,
            settings.times
        );
        let progress = MissionProgress::new(
            format!("mmocic sweep: {name}"),
            settings.colregs_fractions.len() * settings.missions,
            true,
        );
        let on_mission = |from_journal| progress.mission_done(from_journal);
        points.extend(run_sweep_with(&exec, &settings, name, m, Some(&journal), &on_mission)?);
    }
    ranks.report("mmocic sweep");
    let csv_path = a.out.join("sweep.csv");
    std::fs::write(&csv_path, trainer::sweep::to_csv(&points))
        .with_context(|| format!("writing {}", csv_path.display()))?;
    print!("{}", charts::sweep_table(&points, settings.missions));
    let (svg, _) = charts::save_pareto(&points, &a.out.join("pareto"))?;
    println!("sweep_csv: {}", csv_path.display());
    println!("pareto_plot: {}", svg.display());
    println!("seconds: {:.3}", start.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

/// Training curves, Pareto fronts and trajectories of a run directory.
#[derive(Debug, Parser)]
#[command(name = "mmocic plot", bin_name = "mmocic plot")]
struct PlotArgs {
    /// A `mmocic train` run directory (config.json, trial_<t>/fitness.csv) or a `mmocic
    /// sweep` output directory (sweep.csv).
    run_dir: PathBuf,
    /// Compute the FollowCOM baseline on every generation's swimmer configurations (cached
    /// in trial_<t>/baseline.csv; an existing file is always drawn).
    #[arg(long)]
    baseline: bool,
    /// Skip the trajectory map (it re-runs one mission of the best team).
    #[arg(long)]
    no_trajectories: bool,
    /// Worker threads for the baseline missions.
    #[arg(long)]
    threads: Option<usize>,
}

/// `mmocic plot RUN_DIR`.
pub(crate) fn plot(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match setup::args::<PlotArgs>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
    };
    let dir = &a.run_dir;
    if !dir.is_dir() {
        bail!("{}: no such directory (give a `mmocic train` run directory or a `mmocic sweep` output directory)", dir.display());
    }
    let mut made = Vec::new();
    let sweep_csv = dir.join("sweep.csv");
    if sweep_csv.exists() {
        let (svg, png) = charts::plot_sweep_dir(dir)?;
        made.extend([svg, png]);
    }
    let cfg_path = dir.join("config.json");
    if cfg_path.exists() {
        let cfg = trainer::run::read_config(dir)?;
        // The baseline's missions may run on MPI ranks; the other ranks only serve them.
        let ranks = if a.baseline { Some(Ranks::start(a.threads, cfg.threads)?) } else { None };
        if let Some(r) = ranks.as_ref().filter(|r| r.is_worker()) {
            let m = trainer::model::run_dir_follow_com(&cfg, dir)?;
            let tasks = trainer::report::baseline_tasks(&cfg, m.as_ref());
            if let Some(code) = r.serve(&tasks)? {
                return Ok(code);
            }
        }
        for t in 0..cfg.num_trials {
            let tdir = dir.join(format!("trial_{t}"));
            let fpath = tdir.join("fitness.csv");
            if !fpath.exists() {
                continue;
            }
            let base_path = tdir.join("baseline.csv");
            if let Some(r) = &ranks {
                let m = trainer::model::run_dir_follow_com(&cfg, dir)?;
                charts::update_baseline(
                    &cfg,
                    &tdir,
                    m.as_ref(),
                    &r.executor(),
                    &mut print_baseline,
                )?;
            }
            let files = charts::write_curve(&cfg, dir, &tdir, t, base_path.exists())?;
            made.extend([files.svg, files.png]);
            if !a.no_trajectories {
                if let Some(files) = charts::trajectory_map(&cfg, dir, &tdir, t)? {
                    made.extend(files);
                }
            }
        }
    }
    if made.is_empty() {
        bail!("{}: neither a training run (config.json + trial_<t>/fitness.csv) nor a sweep (sweep.csv)", dir.display());
    }
    for m in made {
        println!("{}", m.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// A FollowCOM generation of the baseline that ran, on stderr.
fn print_baseline(g: usize, mean: f64, se: f64) {
    eprintln!("baseline gen {g}: G {mean:.4} ± {se:.4}");
}
