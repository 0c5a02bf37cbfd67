//! `mmocic run SCENARIO [--policy coevolved|baseline] [--nets DIR] [--missions N] [--seed S]
//! [--json] [--plot DIR] [--alog DIR] [--threads N] [--time-limit T] [--bench]` (cli.md "Simulation and
//! learning"): in-process missions with the paper's metrics.
//!
//! Missions run in parallel (rayon) with seeds S, S+1, ..., S+N−1 and are reported in seed
//! order, so the output does not depend on the thread count. The human output is a table with
//! the paper's columns; `--json` prints the cli.md object. `--plot DIR` writes one trajectory
//! map per mission (`DIR/<scenario>_seed<S>.svg` and `.png`). `--bench` times one mission
//! (the first seed) repeatedly and prints the median wall time.

use crate::setup;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::{Parser, ValueEnum};
use missions::runner::record::AlogRecorder;
use missions::runner::report;
use missions::runner::{
    run_mission, run_mission_full, run_mission_recorded, MissionResult, Policy, Scenario,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PolicyArg {
    /// BHV_Neural_Network with the networks of --nets DIR (default: the scenario's own team).
    Coevolved,
    /// BHV_FollowCOM at 1 m/s.
    Baseline,
}

#[derive(Parser, Debug)]
#[command(
    name = "mmocic run",
    bin_name = "mmocic run",
    about = "fast in-process missions (no sockets) with the paper's metrics",
    after_help = "SCENARIO is a scenario .moos file (missions/*.moos) or a built-in name: \
                  paper-8v, paper-4v-adv1, paper-12v, train-pav90."
)]
struct Cli {
    /// A scenario file or built-in name.
    scenario: String,
    /// Primary behavior of the rescue vehicles (default: coevolved if networks are given by
    /// --nets or by the scenario's `nets =`, as the built-in scenarios do, else baseline).
    #[arg(long, value_enum)]
    policy: Option<PolicyArg>,
    /// Directory with neural_network_abe<k>.csv, one per rescue vehicle.
    #[arg(long)]
    nets: Option<PathBuf>,
    /// Number of missions.
    #[arg(long, default_value_t = 10)]
    missions: u64,
    /// Seed of the first mission (mission i uses seed S + i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object (cli.md) instead of the table.
    #[arg(long)]
    json: bool,
    /// Write a trajectory map per mission (SVG and PNG) into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Worker threads (default: rayon's choice, one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Override the scenario's time limit (MOOS seconds).
    #[arg(long)]
    time_limit: Option<f64>,
    /// Time one mission (the first seed) this many times and print the median wall time.
    #[arg(long, value_name = "REPEATS", num_args = 0..=1, default_missing_value = "5")]
    bench: Option<usize>,
    /// Write what each community would log with pLogger: DIR/<scenario>_seed<S>/ with
    /// LOG_<VNAME>.alog per vehicle and XLOG_SHORESIDE.alog (for `mmocic alog`, `mmocic view`).
    #[arg(long, value_name = "DIR")]
    alog: Option<PathBuf>,
}

/// Entry point; `args[0]` is "run".
pub(crate) fn run(args: &[String]) -> anyhow::Result<ExitCode> {
    let cli = match setup::args::<Cli>(args) {
        Ok(c) => c,
        Err(code) => return Ok(code),
    };
    setup::logging(setup::IN_PROCESS);
    let mut sc = Scenario::load(&cli.scenario)?;
    if let Some(t) = cli.time_limit {
        if !(t.is_finite() && t > 0.0) {
            bail!("--time-limit {t}: must be a positive number of seconds");
        }
        sc.time_limit = t;
    }
    // Networks: --nets DIR, else the scenario's `nets =` (for a built-in scenario the
    // repository's own trained team, embedded in the binary), else none.
    let policy = match (cli.policy, cli.nets.clone()) {
        (Some(PolicyArg::Baseline), _) => Policy::Baseline,
        (_, Some(dir)) => {
            // A command-line path: relative to the working directory, resolved once.
            let dir = mission_files::paths::resolve_arg(&dir);
            missions::runner::check_network_dir(&dir, &sc, &cli.scenario)?;
            Policy::NetworkDir(dir)
        }
        (choice, None) => match Policy::from_scenario(&sc)? {
            Some(p) => {
                p.check_networks(&sc, &cli.scenario)?;
                p
            }
            None if choice.is_some() => bail!(
                "--policy coevolved needs --nets DIR (neural_network_abe<k>.csv per rescue vehicle)"
            ),
            None => Policy::Baseline,
        },
    };
    if cli.missions == 0 {
        bail!("--missions must be at least 1");
    }
    // Counts that allocate are bounded (issue 18) before anything is allocated from them.
    if cli.missions > MAX_MISSIONS {
        bail!("--missions {}: at most {MAX_MISSIONS} per run", cli.missions);
    }
    if let Some(r) = cli.bench.filter(|&r| r > MAX_BENCH_REPEATS) {
        bail!("--bench {r}: at most {MAX_BENCH_REPEATS} repeats");
    }
    let pool = match cli.threads {
        Some(0) => bail!("--threads must be at least 1"),
        Some(n) if n > MAX_THREADS => bail!("--threads {n}: at most {MAX_THREADS}"),
        Some(n) => rayon::ThreadPoolBuilder::new().num_threads(n).build()?,
        None => rayon::ThreadPoolBuilder::new().build()?,
    };
    if let Some(repeats) = cli.bench {
        return bench(&sc, &policy, cli.seed, repeats.max(1));
    }
    let seeds: Vec<u64> = (0..cli.missions).map(|i| cli.seed.wrapping_add(i)).collect();
    let with_plot = cli.plot.is_some();
    // Each mission on stderr as it finishes (the table / JSON on stdout keep their cli.md
    // format and seed order).
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = seeds.len();
    let progress = || -> Vec<anyhow::Result<_>> {
        pool.install(|| {
        use rayon::prelude::*;
        seeds
            .par_iter()
            .map(|&seed| {
                let r = if with_plot {
                    run_mission_full(&sc, &policy, seed)
                } else {
                    run_mission(&sc, &policy, seed)
                };
                let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if let Ok(m) = &r {
                    let t = m.time_to_rescue_all.map_or("-".to_string(), |t| format!("{t:.1} s"));
                    eprintln!(
                        "mmocic run: [{k}/{total}] seed {seed}: rescued {}/{}, all rescued at {t}, distance {:.1} m, near misses {}",
                        m.rescued,
                        m.swimmers.len(),
                        m.distance,
                        m.near_misses
                    );
                }
                r
            })
            .map(|r| r.map_err(anyhow::Error::from))
            .collect()
        })
    };
    let results = match &cli.alog {
        None => progress(),
        Some(dir) => pool.install(|| run_missions_logged(&sc, &policy, &seeds, with_plot, dir)),
    };
    let mut ok = Vec::with_capacity(results.len());
    for (seed, r) in seeds.iter().zip(results) {
        ok.push(r.with_context(|| format!("mission with seed {seed}"))?);
    }
    if let Some(dir) = &cli.plot {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for r in &ok {
            plot_mission(&sc, r, dir)?;
        }
    }
    if cli.json {
        println!("{}", report::json_line(&sc, &policy, &ok));
    } else {
        print!("{}", report::table(&sc, &policy, &ok));
    }
    Ok(ExitCode::SUCCESS)
}

/// Most missions one `mmocic run` takes (seeds and results are held in memory).
pub(crate) const MAX_MISSIONS: u64 = 1_000_000;
/// Most `--bench` repeats.
pub(crate) const MAX_BENCH_REPEATS: usize = 100_000;
/// Most worker threads.
pub(crate) const MAX_THREADS: usize = 1024;

fn bench(sc: &Scenario, policy: &Policy, seed: u64, repeats: usize) -> anyhow::Result<ExitCode> {
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let r = missions::runner::run_mission(sc, policy, seed)?;
        times.push(t0.elapsed().as_secs_f64());
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    if let Some(r) = last {
        println!(
            "scenario: {}  policy: {}  seed: {seed}  simulated: {:.1} s  rescued: {}/{}",
            sc.name,
            policy.label(),
            r.duration,
            r.rescued,
            r.swimmers.len()
        );
    }
    println!("repeats: {repeats}");
    println!("mission_wall_ms_median: {:.3}", median * 1000.0);
    Ok(ExitCode::SUCCESS)
}

/// `missions::runner::run_missions` with one [`AlogRecorder`] per mission (`DIR/<scenario>_seed<S>/`); in seed
/// order, as `run_missions`.
fn run_missions_logged(
    sc: &Scenario,
    policy: &Policy,
    seeds: &[u64],
    full: bool,
    dir: &Path,
) -> Vec<anyhow::Result<MissionResult>> {
    use rayon::prelude::*;
    seeds
        .par_iter()
        .map(|&seed| {
            let sub = dir.join(format!("{}_seed{seed}", sc.name));
            let mut rec = AlogRecorder::create(&sub, &sc.vehicle_names())
                .with_context(|| format!("creating the alogs in {}", sub.display()))?;
            let r = run_mission_recorded(sc, policy, seed, full, &mut rec)?;
            rec.finish().with_context(|| format!("writing the alogs in {}", sub.display()))?;
            Ok(r)
        })
        .collect()
}

fn plot_mission(sc: &Scenario, r: &MissionResult, dir: &Path) -> anyhow::Result<()> {
    let map = missions::plot::mission::mission_map(&sc.name, &sc.region.vertices(), r);
    let stem = dir.join(format!("{}_seed{}", sc.name, r.seed));
    map.save(&stem).with_context(|| format!("writing {}", stem.display()))?;
    Ok(())
}
