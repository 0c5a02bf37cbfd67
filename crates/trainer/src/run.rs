//! A training run: generations, rollouts in parallel, the run directory
//! (resolved config, seeds, checkpoints, fitness.csv, best networks, log)
//! and resumption.
//!
//! Run directory `OUT/`:
//! * `config.json`: the resolved configuration (a resume refuses a changed
//!   configuration, except `num_generations` and the thread count);
//! * `trial_<t>/fitness.csv`: the authors' column layout (`generation`, then
//!   per team i in formation order `team_i_team_fitness`,
//!   `team_i_agent_a_shaped_fitness`, per rollout j `team_i_rollout_j_team_fitness`,
//!   `team_i_rollout_j_agent_a_shaped_fitness`), numbers as Python prints them;
//! * `trial_<t>/seeds.csv`: `generation,generation_seed,rollout_seeds`;
//! * `trial_<t>/checkpoint_<g>.json`: populations and team summaries after
//!   generation g, floats stored as their IEEE bits (exact);
//! * `trial_<t>/gen_<g>/neural_network_abe<k>.csv` and `trial_<t>/best/…`:
//!   the best team of generation g / of the newest generation, in the
//!   authors' network format (3 decimals) with a `# Source:` line;
//! * `trial_<t>/trial.log`: selection and rollout details;
//! * `trial_<t>/journal.csv`, while a generation runs: its finished rollouts, exact
//!   ([`crate::journal`]); `--resume` takes them and runs only the others, and the file
//!   is deleted once the generation's checkpoint is written.
//!
//! Determinism: every rollout's seed comes from its index (team t, rollout r
//! uses the generation's r-th rollout seed); results are collected in index
//! order, so the run is identical for any thread count (and, through
//! [`crate::exec`], any number of MPI ranks), and a run resumed
//! from a checkpoint continues bit-identically (every generation reseeds), also when it
//! was killed in the middle of a generation (the journal's results are bit-exact, and a
//! rollout depends only on its index and the generation's context).

use crate::ccea::{
    form_teams, generation_rng, generation_seed, random_populations, rank_teams, rollout_seeds,
    seeded_populations, select_and_mutate, Genome, Team, TeamSummary,
};
use crate::config::TrainConfig;
use crate::exec::{from_bytes, to_bytes, ExecError, Executor, Job, RemoteTask, Task, Wire};
use crate::fitness::{rollout_fitness, RolloutFitness, Scoring};
use crate::journal::{context_digest, Journal, JournalError, JournalKey, Outcome, JOURNAL_FILE};
use crate::rollout::{spawn_swimmers, RolloutSpec, Rollouts};
use behaviors::{Network, WeightFormat};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use thiserror::Error;

/// Fitness given to a rollout whose mission failed (the authors give
/// −(100 + i) for failing pipeline step i; ours has one step).
pub const FAILED_ROLLOUT_FITNESS: f64 = -100.0;

/// Errors of a training run.
#[derive(Debug, Error)]
pub enum TrainError {
    /// File system problem, naming the path.
    #[error("{path}: {reason}")]
    Io {
        /// Path.
        path: String,
        /// Why.
        reason: String,
    },
    /// The run directory holds a run of another configuration.
    #[error(
        "{path} was written with a different configuration (changed: {keys}); use another --out or the same config"
    )]
    ConfigChanged {
        /// The stored config.
        path: String,
        /// The keys whose values differ, comma-separated.
        keys: String,
    },
    /// Checkpoints exist but resuming was not asked for.
    #[error("{path} already holds checkpoints; pass --resume (or load_checkpoint: true) or use another --out")]
    NotResuming {
        /// The trial directory.
        path: String,
    },
    /// A generation's journal exists but resuming was not asked for.
    #[error("{path} holds the journal of an interrupted generation; pass --resume (or load_checkpoint: true) to go on from it, or use another --out")]
    NotResumingJournal {
        /// The journal.
        path: String,
    },
    /// The mid-generation journal cannot be used.
    #[error("{0}")]
    Journal(#[from] JournalError),
    /// A checkpoint that cannot be used.
    #[error("checkpoint {path}: {reason}")]
    BadCheckpoint {
        /// File.
        path: String,
        /// Why.
        reason: String,
    },
    /// A genome that is not a valid network for the configuration.
    #[error("network: {0}")]
    Network(String),
    /// A generation's results do not add up (a bug, not bad input).
    #[error("generation: {0}")]
    Generation(String),
    /// Swimmer placement failed.
    #[error("{0}")]
    Spawn(#[from] crate::rollout::SpawnError),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Pool(String),
    /// Distributing the rollouts failed (a rank reported an error).
    #[error("{0}")]
    Exec(#[from] ExecError),
}

/// The checkpoints (`checkpoint_<g>.json`) in a trial directory, by generation, oldest first.
pub fn checkpoints(trial_dir: &Path) -> Result<Vec<(usize, PathBuf)>, TrainError> {
    let rd = std::fs::read_dir(trial_dir).map_err(|e| io_err(trial_dir, e))?;
    let mut v = Vec::new();
    for e in rd.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if let Some(g) = name
            .strip_prefix("checkpoint_")
            .and_then(|s| s.strip_suffix(".json"))
            .and_then(|s| s.parse::<usize>().ok())
        {
            v.push((g, e.path()));
        }
    }
    v.sort();
    Ok(v)
}

/// A run-directory file (`seeds.csv`, `baseline.csv`) that cannot be read or parsed, naming
/// the file and line.
#[derive(Debug, Error)]
pub enum RunDirError {
    /// The file cannot be read.
    #[error("reading {path}")]
    Read {
        /// File.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is not the JSON it should be.
    #[error("parsing {path}")]
    Parse {
        /// File.
        path: String,
        /// Why.
        #[source]
        source: serde_json::Error,
    },
    /// A line does not have the file's columns.
    #[error("{path}:{line}: expected {columns}")]
    Columns {
        /// File.
        path: String,
        /// Line number (1-based).
        line: usize,
        /// The columns the file has, comma-separated.
        columns: &'static str,
    },
    /// A generation number that is not a non-negative integer.
    #[error("{path}:{line}: bad generation")]
    Generation {
        /// File.
        path: String,
        /// Line number (1-based).
        line: usize,
        /// Why.
        #[source]
        source: std::num::ParseIntError,
    },
    /// A rollout seed that is not an unsigned 64-bit integer.
    #[error("{path}:{line}: bad seed {seed:?}")]
    Seed {
        /// File.
        path: String,
        /// Line number (1-based).
        line: usize,
        /// The text.
        seed: String,
        /// Why.
        #[source]
        source: std::num::ParseIntError,
    },
    /// A run directory's configuration has more generations than the run was started with,
    /// and `--resume` was not given (training on would silently extend the run).
    #[error(
        "{dir}: num_generations grew from {old} to {new}; pass --resume to extend the run (or use another --out)"
    )]
    Grown {
        /// The run directory.
        dir: String,
        /// Its stored `num_generations`.
        old: u64,
        /// The configuration's.
        new: usize,
    },
}

/// What `mmocic train` will do in a run directory that already holds checkpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResumeNote {
    /// Every generation is done: nothing to run.
    Complete {
        /// The newest checkpoint's generation.
        newest: usize,
    },
    /// Training goes on after the newest checkpoint.
    Resuming {
        /// The newest checkpoint's generation.
        newest: usize,
    },
}

/// What a run of `cfg` in `out` will do with the checkpoints already there (`resume`: the
/// `--resume` flag): `None` when there are none, or when neither `--resume` nor the config's
/// `load_checkpoint` asks for them. A grown `num_generations` without `--resume` is refused.
pub fn resume_note(
    cfg: &TrainConfig,
    out: &Path,
    resume: bool,
) -> Result<Option<ResumeNote>, RunDirError> {
    let newest = checkpoints(&out.join("trial_0")).ok().and_then(|c| c.last().map(|(g, _)| *g));
    let Some(g) = newest else { return Ok(None) };
    if !resume {
        if let Some(old) = stored_num_generations(out).filter(|&o| (cfg.num_generations as u64) > o)
        {
            return Err(RunDirError::Grown {
                dir: out.display().to_string(),
                old,
                new: cfg.num_generations,
            });
        }
    }
    if !(resume || cfg.load_checkpoint) {
        return Ok(None);
    }
    Ok(Some(if g >= cfg.num_generations {
        ResumeNote::Complete { newest: g }
    } else {
        ResumeNote::Resuming { newest: g }
    }))
}

fn read_text(path: &Path) -> Result<String, RunDirError> {
    std::fs::read_to_string(path)
        .map_err(|source| RunDirError::Read { path: path.display().to_string(), source })
}

/// The resolved configuration a run directory holds (`run_dir/config.json`).
pub fn read_config(run_dir: &Path) -> Result<TrainConfig, RunDirError> {
    let p = run_dir.join("config.json");
    let text = read_text(&p)?;
    serde_json::from_str(&text)
        .map_err(|source| RunDirError::Parse { path: p.display().to_string(), source })
}

/// The `num_generations` of the configuration a run directory holds, if its `config.json`
/// can be read and has one.
pub fn stored_num_generations(run_dir: &Path) -> Option<u64> {
    std::fs::read_to_string(run_dir.join("config.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("num_generations").and_then(serde_json::Value::as_u64))
}

/// The rollout seeds of every generation in `trial_dir/seeds.csv`
/// (`generation,generation_seed,rollout_seeds`, the seeds space-separated), in file order.
pub fn read_seeds(trial_dir: &Path) -> Result<Vec<(usize, Vec<u64>)>, RunDirError> {
    let p = trial_dir.join("seeds.csv");
    let text = read_text(&p)?;
    let path = || p.display().to_string();
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate().skip(1) {
        let line = i + 1;
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != 3 {
            return Err(RunDirError::Columns {
                path: path(),
                line,
                columns: "generation,generation_seed,rollout_seeds",
            });
        }
        let g = f[0].parse().map_err(|source| RunDirError::Generation {
            path: path(),
            line,
            source,
        })?;
        let seeds = f[2]
            .split_whitespace()
            .map(|s| {
                s.parse::<u64>().map_err(|source| RunDirError::Seed {
                    path: path(),
                    line,
                    seed: s.to_string(),
                    source,
                })
            })
            .collect::<Result<_, _>>()?;
        out.push((g, seeds));
    }
    Ok(out)
}

/// The FollowCOM baseline file `generation,mean,se` (`trial_<t>/baseline.csv`): one
/// `(generation, mean G, standard error)` per non-empty line after the header.
pub fn read_baseline(path: &Path) -> Result<Vec<(f64, f64, f64)>, RunDirError> {
    let text = read_text(path)?;
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| {
            let f: Vec<f64> = l.split(',').filter_map(|v| v.parse().ok()).collect();
            match f.as_slice() {
                [g, m, s] => Ok((*g, *m, *s)),
                // Counted among the non-empty lines, after the header.
                _ => Err(RunDirError::Columns {
                    path: path.display().to_string(),
                    line: i + 2,
                    columns: "generation,mean,se",
                }),
            }
        })
        .collect()
}

/// The lines of a baseline file by generation, as stored (a missing file holds none; a line
/// whose first field is not a generation is skipped), so that an update keeps them verbatim.
pub fn baseline_lines(
    path: &Path,
) -> Result<std::collections::BTreeMap<usize, String>, RunDirError> {
    let mut have = std::collections::BTreeMap::new();
    if path.exists() {
        let text = read_text(path)?;
        for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
            if let Some(g) = line.split(',').next().and_then(|g| g.parse::<usize>().ok()) {
                have.insert(g, line.to_string());
            }
        }
    }
    Ok(have)
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> TrainError {
    TrainError::Io { path: path.display().to_string(), reason: e.to_string() }
}

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Run directory.
    pub out: PathBuf,
    /// Resume from the newest checkpoint (also when `load_checkpoint` is set).
    pub resume: bool,
    /// Stop (as if killed) after this generation's checkpoint is written.
    pub stop_after: Option<usize>,
    /// Stop (as if killed) once this many missions run by this invocation are in the
    /// journal: the generation they belong to is left unfinished, its journal on disk.
    /// 0: stop as soon as the next generation's journal is opened (and reported).
    pub stop_after_missions: Option<usize>,
    /// Worker threads (default: the config's).
    pub threads: Option<usize>,
}

/// Progress after one generation.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationReport {
    /// Trial.
    pub trial: usize,
    /// Generation.
    pub generation: usize,
    /// Last generation of the run.
    pub num_generations: usize,
    /// Mean G of the best team.
    pub best_g: f64,
    /// Mean over teams of their mean G.
    pub mean_g: f64,
    /// Missions in this generation.
    pub missions: usize,
    /// Of them, taken from the journal of an interrupted run (not run again).
    pub reused: usize,
    /// Missions run per second of wall time in this generation.
    pub missions_per_second: f64,
}

impl GenerationReport {
    /// The progress line printed on stderr.
    pub fn line(&self) -> String {
        let mut s = format!(
            "trial {} gen {}/{}: best_G {:.4} mean_G {:.4} missions {} missions/s {:.2}",
            self.trial,
            self.generation,
            self.num_generations,
            self.best_g,
            self.mean_g,
            self.missions,
            self.missions_per_second
        );
        if self.reused > 0 {
            let _ = write!(s, " ({} reused from the journal)", self.reused);
        }
        s
    }
}

/// What [`train`] reports as it goes.
#[derive(Debug, Clone, Copy)]
pub enum TrainEvent<'a> {
    /// A generation starts.
    Started {
        /// Trial.
        trial: usize,
        /// Generation.
        generation: usize,
        /// Missions in the generation.
        missions: usize,
        /// Of them, taken from the journal (they are not run).
        reused: usize,
        /// The generation's journal.
        journal: &'a Path,
        /// What was done to an existing journal (a torn last line ignored, an old
        /// journal discarded).
        notes: &'a [String],
    },
    /// A generation is done: its checkpoint is written next.
    Finished(&'a GenerationReport),
}

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunSummary {
    /// Missions simulated by this invocation.
    pub missions: usize,
    /// Missions taken from journals instead (not simulated again).
    pub reused: usize,
    /// Wall time spent in rollouts (s).
    pub rollout_seconds: f64,
    /// Whether `stop_after` or `stop_after_missions` ended the run early.
    pub stopped: bool,
    /// The generation `stop_after_missions` left unfinished (its journal on disk).
    pub stopped_in_generation: Option<usize>,
    /// Generations evaluated by this invocation.
    pub generations: usize,
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    trial: usize,
    generation: usize,
    /// `populations[k][i]` = genome bits.
    populations: Vec<Vec<Vec<u64>>>,
    teams: Vec<CheckpointTeam>,
}

#[derive(Serialize, Deserialize)]
struct CheckpointTeam {
    team: Team,
    team_fitness: Vec<u64>,
    shaped: Vec<Vec<u64>>,
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn unbits(v: &[u64]) -> Vec<f64> {
    v.iter().map(|&b| f64::from_bits(b)).collect()
}

/// A float as Python's `repr` prints it (pandas' `to_csv` default).
pub fn py_float(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return if v.is_sign_negative() { "-0.0".into() } else { "0.0".into() };
    }
    let e_form = format!("{:e}", v.abs());
    let (mant, exp) = e_form.split_once('e').unwrap_or((&e_form, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let digits: String = mant.chars().filter(|c| c.is_ascii_digit()).collect();
    let sign = if v < 0.0 { "-" } else { "" };
    if (-4..16).contains(&exp) {
        let body = if exp >= 0 {
            let e = exp as usize;
            if digits.len() <= e + 1 {
                format!("{}{}.0", digits, "0".repeat(e + 1 - digits.len()))
            } else {
                format!("{}.{}", &digits[..e + 1], &digits[e + 1..])
            }
        } else {
            format!("0.{}{}", "0".repeat((-exp - 1) as usize), digits)
        };
        format!("{sign}{body}")
    } else {
        let m =
            if digits.len() > 1 { format!("{}.{}", &digits[..1], &digits[1..]) } else { digits };
        let es = if exp < 0 { '-' } else { '+' };
        format!("{sign}{m}e{es}{:02}", exp.abs())
    }
}

/// The header of fitness.csv.
pub fn fitness_header(teams: usize, agents: usize, rollouts: usize) -> String {
    let mut cols = vec!["generation".to_string()];
    for i in 0..teams {
        cols.push(format!("team_{i}_team_fitness"));
        for a in 0..agents {
            cols.push(format!("team_{i}_agent_{a}_shaped_fitness"));
        }
        for j in 0..rollouts {
            cols.push(format!("team_{i}_rollout_{j}_team_fitness"));
            for a in 0..agents {
                cols.push(format!("team_{i}_rollout_{j}_agent_{a}_shaped_fitness"));
            }
        }
    }
    cols.join(",")
}

/// One fitness.csv row.
pub fn fitness_row(generation: usize, summaries: &[TeamSummary]) -> String {
    let mut s = generation.to_string();
    for t in summaries {
        let _ = write!(s, ",{}", py_float(t.mean_team()));
        for a in 0..t.team.members.len() {
            let _ = write!(s, ",{}", py_float(t.mean_shaped(a)));
        }
        for r in &t.rollouts {
            let _ = write!(s, ",{}", py_float(r.team));
            for d in &r.shaped {
                let _ = write!(s, ",{}", py_float(*d));
            }
        }
    }
    s
}

/// A genome as the deployed network: weights rounded to 3 decimals as the
/// authors' CSV writer does (the helm loads that file).
pub fn phenotype(cfg: &TrainConfig, genome: &[f64]) -> Result<Network, TrainError> {
    let w: Vec<f64> =
        genome.iter().map(|g| format!("{g:.3}").parse::<f64>().unwrap_or(*g)).collect();
    Network::new(&cfg.structure, w, cfg.action_bounds.clone())
        .map_err(|e| TrainError::Network(e.to_string()))
}

/// The rollouts of one generation as a [`Task`]: index j is team j / R on rollout j % R.
/// Rank 0 builds it from the populations; a worker rank from their [`Wire`] context.
pub struct GenerationTask<'a> {
    cfg: &'a TrainConfig,
    rollouts: &'a dyn Rollouts,
    nets: Vec<Vec<Network>>,
    seeds: Vec<u64>,
    swimmers: Vec<Vec<(f64, f64)>>,
}

/// The job kind of a generation's rollouts.
pub const GENERATION_JOB: &str = "generation";

impl Wire for RolloutFitness {
    fn put(&self, out: &mut Vec<u8>) {
        self.team.put(out);
        self.shaped.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(RolloutFitness { team: f64::take(input)?, shaped: Vec::take(input)? })
    }
}

/// A generation's context: populations (gene bits), team members, rollout seeds.
fn generation_context(pops: &[Vec<Genome>], teams: &[Team], seeds: &[u64]) -> Vec<u8> {
    let members: Vec<Vec<usize>> = teams.iter().map(|t| t.members.clone()).collect();
    to_bytes(&(pops.to_vec(), (members, seeds.to_vec())))
}

impl<'a> GenerationTask<'a> {
    /// The rollouts of `teams` (members index `pops`) on `seeds`.
    pub fn new(
        cfg: &'a TrainConfig,
        rollouts: &'a dyn Rollouts,
        pops: &[Vec<Genome>],
        teams: &[Team],
        seeds: &[u64],
    ) -> Result<Self, TrainError> {
        let nets: Vec<Vec<Network>> = teams
            .iter()
            .map(|t| {
                t.members
                    .iter()
                    .enumerate()
                    .map(|(a, &m)| {
                        let g = pops.get(a).and_then(|p| p.get(m)).ok_or_else(|| {
                            TrainError::Network(format!("team member {m} of population {a}"))
                        })?;
                        phenotype(cfg, g)
                    })
                    .collect()
            })
            .collect::<Result<_, _>>()?;
        let swimmers = seeds
            .iter()
            .enumerate()
            .map(|(ri, &s)| spawn_swimmers(&cfg.swimmers, ri, s))
            .collect::<Result<_, _>>()?;
        Ok(GenerationTask { cfg, rollouts, nets, seeds: seeds.to_vec(), swimmers })
    }

    /// The task a worker rank rebuilds from a generation's context.
    pub fn from_context(
        cfg: &'a TrainConfig,
        rollouts: &'a dyn Rollouts,
        context: &[u8],
    ) -> Result<Self, String> {
        type Context = (Vec<Vec<Genome>>, (Vec<Vec<usize>>, Vec<u64>));
        let (pops, (members, seeds)) =
            from_bytes::<Context>(context).ok_or("unreadable generation context")?;
        let n = members.len();
        let teams: Vec<Team> = members
            .into_iter()
            .enumerate()
            .map(|(t, members)| Team { team_id: n - t, members })
            .collect();
        Self::new(cfg, rollouts, &pops, &teams, &seeds).map_err(|e| e.to_string())
    }
}

impl Task for GenerationTask<'_> {
    type Out = (RolloutFitness, Option<String>);

    fn run(&self, j: usize) -> Self::Out {
        let cfg = self.cfg;
        let r = self.seeds.len().max(1);
        let (t, ri) = (j / r, j % r);
        let scoring = Scoring { time_bonus: cfg.time_bonus, max_time: cfg.max_db_uptime };
        let difference = cfg.shaping == crate::config::Shaping::Difference;
        let failed = |why: String| {
            (
                RolloutFitness {
                    team: FAILED_ROLLOUT_FITNESS,
                    shaped: vec![FAILED_ROLLOUT_FITNESS; cfg.team_size()],
                },
                Some(why),
            )
        };
        let (Some(nets), Some(swimmers), Some(&seed)) =
            (self.nets.get(t), self.swimmers.get(ri), self.seeds.get(ri))
        else {
            return failed(format!("team {t} rollout {ri}: no such rollout"));
        };
        let spec = RolloutSpec::for_config(cfg, nets, swimmers, seed);
        match self.rollouts.rollout(&spec) {
            Ok(traj) => (rollout_fitness(&traj, swimmers, scoring, difference), None),
            Err(e) => failed(format!("team {t} rollout {ri} (seed {seed}): {e}")),
        }
    }
}

/// What a worker rank of a training run can be asked to run: the generations' rollouts
/// (and the FollowCOM baseline of [`crate::report`]).
pub fn worker_tasks<'a>(
    cfg: &'a TrainConfig,
    rollouts: &'a dyn Rollouts,
) -> impl Fn(&str, &[u8]) -> Result<Box<dyn RemoteTask + 'a>, String> + 'a {
    move |kind, context| match kind {
        GENERATION_JOB => Ok(Box::new(GenerationTask::from_context(cfg, rollouts, context)?)),
        other => Err(format!("a training run has no {other:?} jobs")),
    }
}

/// Evaluates every team on the generation's rollouts through `exec`; results in (team,
/// rollout) order. `done[j]` is rollout j's result when it is already known (from the
/// journal): only the others run, and `record(j, result)` is called for each as soon as
/// it reaches this process. Failed missions get [`FAILED_ROLLOUT_FITNESS`] and are
/// returned as log lines.
pub fn evaluate(
    exec: &Executor<'_>,
    label: String,
    task: &GenerationTask<'_>,
    pops: &[Vec<Genome>],
    teams: &[Team],
    mut done: Vec<Option<Outcome>>,
    record: &mut dyn FnMut(usize, &Outcome),
) -> Result<(Vec<TeamSummary>, Vec<String>), TrainError> {
    let r = task.seeds.len();
    let total = teams.len() * r;
    if done.len() != total {
        return Err(TrainError::Generation(format!(
            "{} known results for a generation of {total} rollouts",
            done.len()
        )));
    }
    let context = || generation_context(pops, teams, &task.seeds);
    let job = Job { kind: GENERATION_JOB, label, context: &context };
    let todo: Vec<usize> = (0..total).filter(|&j| done[j].is_none()).collect();
    exec.map_as_done(&job, &todo, task, &mut |j, out| {
        record(j, &out);
        if let Some(slot) = done.get_mut(j) {
            *slot = Some(out);
        }
    })?;
    let results: Vec<Outcome> = done
        .into_iter()
        .enumerate()
        .map(|(j, d)| d.ok_or_else(|| TrainError::Generation(format!("rollout {j} has no result"))))
        .collect::<Result<_, _>>()?;
    let mut failures = Vec::new();
    let mut iter = results.into_iter();
    let mut summaries = Vec::with_capacity(teams.len());
    for team in teams {
        let mut rs = Vec::with_capacity(r);
        for _ in 0..r {
            if let Some((f, err)) = iter.next() {
                failures.extend(err);
                rs.push(f);
            }
        }
        summaries.push(TeamSummary { team: team.clone(), rollouts: rs });
    }
    Ok((summaries, failures))
}

/// The warm-start genomes: `dir/neural_network_abe<k>.csv` for every vehicle, each
/// with the configured structure.
fn seed_genomes(cfg: &TrainConfig, dir: &Path) -> Result<Vec<Genome>, TrainError> {
    (1..=cfg.team_size())
        .map(|k| {
            let file = dir.join(format!("neural_network_abe{k}.csv"));
            let net = Network::load(&file).map_err(|e| io_err(&file, e))?;
            if net.structure() != cfg.structure.as_slice() {
                return Err(TrainError::Network(format!(
                    "{}: structure {:?}, the config's neural_network_structure is {:?}",
                    file.display(),
                    net.structure(),
                    cfg.structure
                )));
            }
            Ok(net.genome().to_vec())
        })
        .collect()
}

/// The top-level keys whose values differ between two JSON configurations.
fn changed_keys(old: &str, new: &str) -> String {
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) =
        (serde_json::from_str::<serde_json::Value>(old), serde_json::from_str(new))
    else {
        return "unknown keys".into();
    };
    let mut keys: Vec<&str> =
        a.keys().chain(b.keys()).filter(|k| a.get(*k) != b.get(*k)).map(String::as_str).collect();
    keys.sort_unstable();
    keys.dedup();
    keys.join(", ")
}

/// Whether `out` holds a run of `cfg` (the same configuration but for `num_generations`
/// and the thread count): `Ok(false)` when it holds no run yet, an error when it holds
/// another configuration's.
fn check_identity(cfg: &TrainConfig, out: &Path) -> Result<bool, TrainError> {
    let identity_path = out.join(".config-identity.json");
    let identity = config_identity(cfg);
    match std::fs::read_to_string(&identity_path) {
        Ok(old) if old != identity => Err(TrainError::ConfigChanged {
            path: out.join("config.json").display().to_string(),
            keys: changed_keys(&old, &identity),
        }),
        Ok(_) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(io_err(&identity_path, e)),
    }
}

/// Checks that `out` is a run directory of `cfg` (see [`train`]), without writing to it.
pub fn check_run_dir(cfg: &TrainConfig, out: &Path) -> Result<(), TrainError> {
    if check_identity(cfg, out)? {
        Ok(())
    } else {
        Err(TrainError::Io {
            path: out.display().to_string(),
            reason: "not a run directory of this config (no .config-identity.json): train first"
                .into(),
        })
    }
}

/// The comparable part of a configuration (what a resume must not change).
fn config_identity(cfg: &TrainConfig) -> String {
    let mut c = cfg.clone();
    c.num_generations = 0;
    c.threads = 0;
    c.load_checkpoint = false;
    c.delete_previous_checkpoint = false;
    c.to_json()
}

/// Generation, populations and team summaries read from a checkpoint.
type Resumed = (usize, Vec<Vec<Genome>>, Vec<TeamSummary>);

struct Trial<'a> {
    cfg: &'a TrainConfig,
    dir: PathBuf,
    trial: usize,
    log: std::fs::File,
}

fn write_atomic(path: &Path, text: &str) -> Result<(), TrainError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).map_err(|e| io_err(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
}

/// Keeps the lines of a CSV whose first field (generation) is ≤ `gen`.
fn truncate_csv(path: &Path, gen: usize) -> Result<(), TrainError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err(path, e)),
    };
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let keep = i == 0
            || line
                .split(',')
                .next()
                .and_then(|g| g.parse::<usize>().ok())
                .is_some_and(|g| g <= gen);
        if keep {
            out.push_str(line);
            out.push('\n');
        }
    }
    write_atomic(path, &out)
}

fn append_line(path: &Path, line: &str) -> Result<(), TrainError> {
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| io_err(path, e))?;
    writeln!(f, "{line}").map_err(|e| io_err(path, e))
}

impl Trial<'_> {
    fn log(&mut self, msg: &str) {
        // The log is informational; a failing write must not stop training.
        let _ = writeln!(self.log, "{msg}");
        tracing::debug!(trial = self.trial, "{msg}");
    }

    fn checkpoints(&self) -> Result<Vec<(usize, PathBuf)>, TrainError> {
        checkpoints(&self.dir)
    }

    fn save_checkpoint(
        &self,
        g: usize,
        pops: &[Vec<Genome>],
        sums: &[TeamSummary],
    ) -> Result<(), TrainError> {
        let ck = Checkpoint {
            trial: self.trial,
            generation: g,
            populations: pops.iter().map(|p| p.iter().map(|gn| bits(gn)).collect()).collect(),
            teams: sums
                .iter()
                .map(|s| CheckpointTeam {
                    team: s.team.clone(),
                    team_fitness: s.rollouts.iter().map(|r| r.team.to_bits()).collect(),
                    shaped: s.rollouts.iter().map(|r| bits(&r.shaped)).collect(),
                })
                .collect(),
        };
        let path = self.dir.join(format!("checkpoint_{g}.json"));
        let text = serde_json::to_string(&ck).map_err(|e| io_err(&path, e))?;
        write_atomic(&path, &text)?;
        if self.cfg.delete_previous_checkpoint {
            for (pg, p) in self.checkpoints()? {
                if pg < g {
                    std::fs::remove_file(&p).map_err(|e| io_err(&p, e))?;
                }
            }
        }
        Ok(())
    }

    fn load_checkpoint(&self, path: &Path) -> Result<Resumed, TrainError> {
        let bad =
            |reason: String| TrainError::BadCheckpoint { path: path.display().to_string(), reason };
        let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
        let ck: Checkpoint = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        let (k, n, len) = (self.cfg.team_size(), self.cfg.population_size, self.cfg.genome_len());
        let pops: Vec<Vec<Genome>> =
            ck.populations.iter().map(|p| p.iter().map(|g| unbits(g)).collect()).collect();
        if pops.len() != k || pops.iter().any(|p| p.len() != n || p.iter().any(|g| g.len() != len))
        {
            return Err(bad(format!("expected {k} populations of {n} genomes of {len} genes")));
        }
        let sums: Vec<TeamSummary> = ck
            .teams
            .iter()
            .map(|t| TeamSummary {
                team: t.team.clone(),
                rollouts: t
                    .team_fitness
                    .iter()
                    .zip(&t.shaped)
                    .map(|(&g, d)| RolloutFitness { team: f64::from_bits(g), shaped: unbits(d) })
                    .collect(),
            })
            .collect();
        if sums.len() != n
            || sums
                .iter()
                .any(|s| s.team.members.len() != k || s.team.members.iter().any(|&m| m >= n))
        {
            return Err(bad(format!("expected {n} teams of {k} members")));
        }
        Ok((ck.generation, pops, sums))
    }

    fn write_best(
        &self,
        g: usize,
        pops: &[Vec<Genome>],
        sums: &[TeamSummary],
    ) -> Result<(), TrainError> {
        let Some(&best) = rank_teams(sums).first() else { return Ok(()) };
        let team = &sums[best].team;
        let inds: Vec<String> = team.members.iter().map(|m| m.to_string()).collect();
        let source = format!(
            "# Source: trial_{}/gen_{g}/team_{}_inds_{} (mean G {})",
            self.trial,
            team.team_id,
            inds.join("_"),
            py_float(sums[best].mean_team())
        );
        let gen_dir = self.dir.join(format!("gen_{g}"));
        let best_dir = self.dir.join("best");
        for d in [&gen_dir, &best_dir] {
            std::fs::create_dir_all(d).map_err(|e| io_err(d, e))?;
        }
        for (a, &m) in team.members.iter().enumerate() {
            let mut net = Network::new(
                &self.cfg.structure,
                pops[a][m].clone(),
                self.cfg.action_bounds.clone(),
            )
            .map_err(|e| TrainError::Network(e.to_string()))?;
            net.set_comments(vec![source.clone()]);
            let text = net.to_csv_string(WeightFormat::Fixed3);
            let name = format!("neural_network_abe{}.csv", a + 1);
            write_atomic(&gen_dir.join(&name), &text)?;
            write_atomic(&best_dir.join(&name), &text)?;
        }
        Ok(())
    }

    fn log_selection(&mut self, g: usize, sums: &[TeamSummary]) {
        let order = rank_teams(sums);
        let ids: Vec<String> = order.iter().map(|&t| sums[t].team.team_id.to_string()).collect();
        let fits: Vec<String> = order.iter().map(|&t| py_float(sums[t].mean_team())).collect();
        self.log(&format!("gen {g}: teams by fitness: ids [{}]", ids.join(", ")));
        self.log(&format!("gen {g}: team fits [{}]", fits.join(", ")));
        for s in sums {
            let d: Vec<String> =
                (0..s.team.members.len()).map(|a| py_float(s.mean_shaped(a))).collect();
            self.log(&format!(
                "gen {g}: team_id {} inds {:?} G {} shaped [{}]",
                s.team.team_id,
                s.team.members,
                py_float(s.mean_team()),
                d.join(", ")
            ));
        }
    }
}

/// Runs (or resumes) the configured trials with `rollouts` on a pool of the
/// configured threads; `progress` is called when a generation starts and ends.
pub fn train(
    cfg: &TrainConfig,
    rollouts: &dyn Rollouts,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&TrainEvent<'_>),
) -> Result<RunSummary, TrainError> {
    let threads = opts.threads.unwrap_or(cfg.threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| TrainError::Pool(e.to_string()))?;
    train_with(&Executor::local(&pool), cfg, rollouts, opts, progress)
}

/// [`train`] with the rollouts run by `exec` (e.g. on MPI ranks; `opts.threads` is then
/// the executor's business). The run directory is the same byte for byte whatever `exec`.
pub fn train_with(
    exec: &Executor<'_>,
    cfg: &TrainConfig,
    rollouts: &dyn Rollouts,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&TrainEvent<'_>),
) -> Result<RunSummary, TrainError> {
    if cfg.n_team_elites + cfg.n_individual_elites + cfg.n_tourn_teams > cfg.population_size {
        return Err(TrainError::Network(format!(
            "n_team_elites + n_individual_elites + n_tourn_teams ({}) exceed population_size ({})",
            cfg.n_team_elites + cfg.n_individual_elites + cfg.n_tourn_teams,
            cfg.population_size
        )));
    }
    std::fs::create_dir_all(&opts.out).map_err(|e| io_err(&opts.out, e))?;
    let resume = opts.resume || cfg.load_checkpoint;
    let cfg_path = opts.out.join("config.json");
    if !check_identity(cfg, &opts.out)? {
        write_atomic(&opts.out.join(".config-identity.json"), &config_identity(cfg))?;
    }
    write_atomic(&cfg_path, &cfg.to_json())?;

    let mut summary = RunSummary::default();
    let mut budget = opts.stop_after_missions;
    let (k, n, r) = (cfg.team_size(), cfg.population_size, cfg.rollouts_per_team);
    for trial in 0..cfg.num_trials {
        let dir = opts.out.join(format!("trial_{trial}"));
        std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
        let log_path = dir.join("trial.log");
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log_path)
            .map_err(|e| io_err(&log_path, e))?;
        let mut tr = Trial { cfg, dir: dir.clone(), trial, log };
        let fitness_path = dir.join("fitness.csv");
        let seeds_path = dir.join("seeds.csv");
        let journal_path = dir.join(JOURNAL_FILE);

        // The last finished generation: its number, populations and team summaries.
        let cks = tr.checkpoints()?;
        let mut last = match cks.last() {
            Some((_, path)) if resume => {
                let (g, pops, sums) = tr.load_checkpoint(path)?;
                truncate_csv(&fitness_path, g)?;
                truncate_csv(&seeds_path, g)?;
                tr.log(&format!("resumed from {} (generation {g})", path.display()));
                Some((g, pops, sums))
            }
            Some(_) => return Err(TrainError::NotResuming { path: dir.display().to_string() }),
            None if !resume && journal_path.exists() => {
                return Err(TrainError::NotResumingJournal {
                    path: journal_path.display().to_string(),
                })
            }
            None => {
                write_atomic(&fitness_path, &(fitness_header(n, k, r) + "\n"))?;
                write_atomic(&seeds_path, "generation,generation_seed,rollout_seeds\n")?;
                tr.log(&format!("starting trial {trial}"));
                None
            }
        };
        loop {
            let g = last.as_ref().map_or(0, |(g, _, _)| g + 1);
            if g > cfg.num_generations {
                break;
            }
            let s = generation_seed(cfg, trial, g);
            let mut rng = generation_rng(s);
            let pops = match &last {
                None => match &cfg.seed_networks {
                    None => random_populations(&mut rng, k, n, cfg.genome_len()),
                    Some(dir) => {
                        let seeds = seed_genomes(cfg, Path::new(dir))?;
                        tr.log(&format!("generation 0 warm-started from {dir}"));
                        seeded_populations(&mut rng, &seeds, n, cfg.mut_indpb, cfg.mut_std)
                    }
                },
                Some((prev, pops, sums)) => {
                    tr.log_selection(*prev, sums);
                    select_and_mutate(&mut rng, cfg, pops, sums)
                }
            };
            let teams = form_teams(&mut rng, k, n);
            let seeds = rollout_seeds(s, cfg.rollouts_per_team);
            let key = JournalKey {
                trial,
                generation: g,
                context: context_digest(trial, g, &pops, &teams, &seeds),
                rollouts: teams.len() * seeds.len(),
                vehicles: k,
            };
            let opened = Journal::open(&journal_path, key)?;
            let mut journal = opened.journal;
            let reused = opened.done.iter().filter(|d| d.is_some()).count();
            for note in &opened.notes {
                tracing::info!("{note}");
                tr.log(note);
            }
            if reused > 0 {
                tr.log(&format!(
                    "gen {g}: {reused} of {} missions reused from {}",
                    key.rollouts,
                    journal_path.display()
                ));
            }
            progress(&TrainEvent::Started {
                trial,
                generation: g,
                missions: key.rollouts,
                reused,
                journal: &journal_path,
                notes: &opened.notes,
            });
            let gen = Generation { g, seed: s, seeds: &seeds, pops: &pops, teams: &teams };
            let Some(sums) = run_generation(
                &mut tr,
                rollouts,
                exec,
                &gen,
                opened.done,
                &mut journal,
                &mut budget,
                &mut summary,
                progress,
            )?
            else {
                summary.stopped = true;
                summary.stopped_in_generation = Some(g);
                return Ok(summary);
            };
            tr.save_checkpoint(g, &pops, &sums)?;
            journal.remove()?;
            if opts.stop_after == Some(g) {
                summary.stopped = true;
                return Ok(summary);
            }
            last = Some((g, pops, sums));
        }
    }
    Ok(summary)
}

/// The generation being run: its number, seed, rollout seeds, populations and teams.
struct Generation<'a> {
    g: usize,
    seed: u64,
    seeds: &'a [u64],
    pops: &'a [Vec<Genome>],
    teams: &'a [Team],
}

/// Runs generation `gen`'s missing rollouts (`done` holds the journal's), journaling each,
/// and writes its fitness row, seeds and best team. `None`: `budget` (missions this
/// invocation may still journal) ran out, and the generation is left as a kill would.
#[allow(clippy::too_many_arguments)]
fn run_generation(
    tr: &mut Trial<'_>,
    rollouts: &dyn Rollouts,
    exec: &Executor<'_>,
    gen: &Generation<'_>,
    done: Vec<Option<Outcome>>,
    journal: &mut Journal,
    budget: &mut Option<usize>,
    summary: &mut RunSummary,
    progress: &mut dyn FnMut(&TrainEvent<'_>),
) -> Result<Option<Vec<TeamSummary>>, TrainError> {
    let cfg = tr.cfg;
    let Generation { g, seed, seeds, pops, teams } = *gen;
    if *budget == Some(0) {
        // Nothing more may be journaled: stop before running anything (with
        // `stop_after_missions: 0`, a check that the journal is taken, and of how much).
        return Ok(None);
    }
    let task = GenerationTask::new(cfg, rollouts, pops, teams, seeds)?;
    let reused = done.iter().filter(|d| d.is_some()).count();
    let start = Instant::now();
    let label = format!("generation {g} in {}", tr.dir.display());
    let mut journal_error = None;
    let mut record = |j: usize, out: &Outcome| {
        match budget {
            Some(0) => return,
            Some(b) => *b -= 1,
            None => {}
        }
        if let Err(e) = journal.record(j, out) {
            journal_error.get_or_insert(e);
        }
    };
    let (sums, failures) = evaluate(exec, label, &task, pops, teams, done, &mut record)?;
    if let Some(e) = journal_error {
        // The generation's results are in memory: it goes on without a journal.
        tracing::warn!("the journal stopped: {e}");
        tr.log(&format!("gen {g}: the journal stopped: {e}"));
    }
    if *budget == Some(0) {
        return Ok(None);
    }
    let secs = start.elapsed().as_secs_f64();
    for f in &failures {
        tracing::warn!("{f}");
        tr.log(&format!("gen {g}: FAILED {f}"));
    }
    let missions = teams.len() * seeds.len();
    let ran = missions - reused;
    summary.missions += ran;
    summary.reused += reused;
    summary.rollout_seconds += secs;
    summary.generations += 1;
    append_line(&tr.dir.join("fitness.csv"), &fitness_row(g, &sums))?;
    let seed_list: Vec<String> = seeds.iter().map(u64::to_string).collect();
    append_line(&tr.dir.join("seeds.csv"), &format!("{g},{seed},{}", seed_list.join(" ")))?;
    tr.write_best(g, pops, &sums)?;
    let order = rank_teams(&sums);
    let best_g = order.first().map_or(0.0, |&t| sums[t].mean_team());
    let mean_g = if sums.is_empty() {
        0.0
    } else {
        sums.iter().map(TeamSummary::mean_team).sum::<f64>() / sums.len() as f64
    };
    let report = GenerationReport {
        trial: tr.trial,
        generation: g,
        num_generations: cfg.num_generations,
        best_g,
        mean_g,
        missions,
        reused,
        missions_per_second: if secs > 0.0 { ran as f64 / secs } else { 0.0 },
    };
    tr.log(&report.line());
    progress(&TrainEvent::Finished(&report));
    Ok(Some(sums))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_float_repr() {
        assert_eq!(py_float(0.0), "0.0");
        assert_eq!(py_float(1.0), "1.0");
        assert_eq!(py_float(0.5), "0.5");
        assert_eq!(py_float(1.0 / 3.0), "0.3333333333333333");
        assert_eq!(py_float(-100.0), "-100.0");
        assert_eq!(py_float(0.0001), "0.0001");
        assert_eq!(py_float(0.00001), "1e-05");
        assert_eq!(py_float(1.5e-7), "1.5e-07");
        assert_eq!(py_float(1e16), "1e+16");
        assert_eq!(py_float(123456.789), "123456.789");
        assert_eq!(py_float(0.05), "0.05");
    }

    #[test]
    fn header_layout() {
        let h = fitness_header(2, 2, 1);
        assert_eq!(
            h,
            "generation,team_0_team_fitness,team_0_agent_0_shaped_fitness,team_0_agent_1_shaped_fitness,\
team_0_rollout_0_team_fitness,team_0_rollout_0_agent_0_shaped_fitness,team_0_rollout_0_agent_1_shaped_fitness,\
team_1_team_fitness,team_1_agent_0_shaped_fitness,team_1_agent_1_shaped_fitness,\
team_1_rollout_0_team_fitness,team_1_rollout_0_agent_0_shaped_fitness,team_1_rollout_0_agent_1_shaped_fitness"
        );
    }

    /// `e` and its causes, as `mmocic` prints an error (`{:#}` of anyhow).
    fn chain(e: &dyn std::error::Error) -> String {
        let mut s = e.to_string();
        let mut src = e.source();
        while let Some(c) = src {
            s.push_str(&format!(": {c}"));
            src = c.source();
        }
        s
    }

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("trainer-rundir-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("scratch dir");
        d
    }

    #[test]
    fn issue_17_run_dir_readers_parse_seeds_and_baseline() {
        let d = scratch("ok");
        std::fs::write(
            d.join("seeds.csv"),
            "generation,generation_seed,rollout_seeds\n0,11,5 6 7\n1,12,8\n2,13,\n",
        )
        .expect("write");
        assert_eq!(
            read_seeds(&d).expect("seeds"),
            vec![(0, vec![5, 6, 7]), (1, vec![8]), (2, vec![])]
        );
        let b = d.join("baseline.csv");
        std::fs::write(&b, "generation,mean,se\n0,0.5,0.1\n\n1,0.25,0\nx,1,2\n").expect("write");
        let e = read_baseline(&b).expect_err("x is not a number");
        assert_eq!(chain(&e), format!("{}:4: expected generation,mean,se", b.display()));
        std::fs::write(&b, "generation,mean,se\n0,0.5,0.1\n\n1,0.25,0\n").expect("write");
        assert_eq!(read_baseline(&b).expect("baseline"), vec![(0.0, 0.5, 0.1), (1.0, 0.25, 0.0)]);
        std::fs::write(&b, "generation,mean,se\n0,0.5,0.1\n\nx,1,2\n3,0.25,0\n").expect("write");
        let have = baseline_lines(&b).expect("lines");
        assert_eq!(
            have.into_iter().collect::<Vec<_>>(),
            vec![(0, "0,0.5,0.1".to_string()), (3, "3,0.25,0".to_string())]
        );
        assert!(baseline_lines(&d.join("none.csv")).expect("missing is empty").is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn issue_17_run_dir_config_is_read_back_or_named() {
        let d = scratch("cfg");
        let e = read_config(&d).expect_err("no config.json");
        let p = d.join("config.json");
        assert!(chain(&e).starts_with(&format!("reading {}: ", p.display())), "{}", chain(&e));
        assert_eq!(stored_num_generations(&d), None);
        std::fs::write(&p, "{\"num_generations\": ").expect("write");
        let e = read_config(&d).expect_err("truncated");
        assert!(chain(&e).starts_with(&format!("parsing {}: ", p.display())), "{}", chain(&e));
        let cfg = TrainConfig { num_generations: 7, ..TrainConfig::default() };
        std::fs::write(&p, cfg.to_json()).expect("write");
        assert_eq!(read_config(&d).expect("config").to_json(), cfg.to_json());
        assert_eq!(stored_num_generations(&d), Some(7));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn issue_17_resume_note_says_what_a_run_dir_will_do() {
        let d = scratch("resume");
        let stored = TrainConfig { num_generations: 2, ..TrainConfig::default() };
        // No checkpoint: nothing to say.
        assert_eq!(resume_note(&stored, &d, false).expect("fresh"), None);
        std::fs::create_dir_all(d.join("trial_0")).expect("mkdir");
        std::fs::write(d.join("trial_0/checkpoint_2.json"), "{}").expect("write");
        std::fs::write(d.join("config.json"), stored.to_json()).expect("write");
        let done = resume_note(&stored, &d, true).expect("complete");
        assert_eq!(done, Some(ResumeNote::Complete { newest: 2 }));
        let grown = TrainConfig { num_generations: 5, ..stored.clone() };
        let e = resume_note(&grown, &d, false).expect_err("grown without --resume");
        assert_eq!(
            e.to_string(),
            format!(
                "{}: num_generations grew from 2 to 5; pass --resume to extend the run (or use \
                 another --out)",
                d.display()
            )
        );
        assert_eq!(
            resume_note(&grown, &d, true).expect("go on"),
            Some(ResumeNote::Resuming { newest: 2 })
        );
        let fresh = TrainConfig { load_checkpoint: false, ..stored };
        assert_eq!(resume_note(&fresh, &d, false).expect("not asked"), None);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn issue_17_run_dir_errors_keep_the_binarys_texts() {
        let d = scratch("bad");
        let p = d.join("seeds.csv");
        let e = read_seeds(&d).expect_err("no seeds.csv");
        assert!(chain(&e).starts_with(&format!("reading {}: ", p.display())), "{}", chain(&e));
        for (text, want) in [
            (
                "h\n0,1\n",
                format!("{}:2: expected generation,generation_seed,rollout_seeds", p.display()),
            ),
            (
                "h\n0,1,2\n-1,1,2\n",
                format!("{}:3: bad generation: invalid digit found in string", p.display()),
            ),
            (
                "h\n0,1,2 x3\n",
                format!("{}:2: bad seed \"x3\": invalid digit found in string", p.display()),
            ),
        ] {
            std::fs::write(&p, text).expect("write");
            assert_eq!(chain(&read_seeds(&d).expect_err(text)), want);
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
