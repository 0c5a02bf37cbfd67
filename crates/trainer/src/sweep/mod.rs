//! Zero-shot weight sweep (mmocic.md §13): the same team at different
//! NN / COLREGs priority weights, missions per setting with common seeds,
//! mean swimmers rescued and near misses at several times, Pareto fronts.

use crate::exec::{Executor, Job, Task, Wire};
use serde::Serialize;
use std::fmt::Write as _;
use thiserror::Error;

mod journal;
pub use journal::SweepJournal;

/// A sweep that cannot run.
#[derive(Debug, Error)]
pub enum SweepError {
    /// A mission failed.
    #[error(
        "sweep mission (colregs weight {colregs_weight}, time {time} s, seed {seed}): {reason}"
    )]
    Mission {
        /// COLREGs weight.
        colregs_weight: f64,
        /// Time limit.
        time: f64,
        /// Seed.
        seed: u64,
        /// Why.
        reason: String,
    },
    /// Bad settings.
    #[error("sweep: {0}")]
    Settings(String),
    /// Distributing the missions failed (a rank reported an error).
    #[error("sweep: {0}")]
    Exec(#[from] crate::exec::ExecError),
    /// The mission journal cannot be read or written.
    #[error("sweep journal {path}: {reason}")]
    Journal {
        /// The journal file.
        path: String,
        /// Why.
        reason: String,
    },
}

/// What one sweep mission reports at its time limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepOutcome {
    /// Swimmers rescued.
    pub rescued: f64,
    /// Near misses (< 4 m).
    pub near_misses: f64,
}

/// A mission simulator for the sweep; deterministic in its arguments.
pub trait SweepMissions: Sync {
    /// Runs one mission with the given priority weights and `seed` until the last of
    /// `times` (s, ascending) and reports what it had achieved by each of them, in order.
    /// A mission is the same whatever its time limit up to that limit, so one run to the
    /// last time gives what separate runs to each time would.
    fn run(
        &self,
        nn_weight: f64,
        colregs_weight: f64,
        times: &[f64],
        seed: u64,
    ) -> Result<Vec<SweepOutcome>, String>;
}

/// The sweep's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSettings {
    /// NN weight + COLREGs weight (the authors: 450).
    pub total_weight: f64,
    /// COLREGs share of the total, one per setting.
    pub colregs_fractions: Vec<f64>,
    /// Missions per setting.
    pub missions: usize,
    /// Evaluation times (s).
    pub times: Vec<f64>,
    /// Mission i of every setting uses seed `seed + i`.
    pub seed: u64,
}

impl SweepSettings {
    /// The paper's steps: COLREGs 0 %, 10 %, …, 100 %.
    pub fn ten_percent_steps() -> Vec<f64> {
        (0..=10).map(|i| f64::from(i) / 10.0).collect()
    }

    /// The authors' script: NN weight 450, 425, …, 0 of 450 (19 settings).
    pub fn authors_steps() -> Vec<f64> {
        (0..=18).map(|i| f64::from(i) * 25.0 / 450.0).collect()
    }
}

/// One setting at one time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPoint {
    /// Policy label (coevolved / baseline).
    pub policy: String,
    /// COLREGs share.
    pub colregs_fraction: f64,
    /// NN (primary behavior) weight.
    pub nn_weight: f64,
    /// COLREGs weight.
    pub colregs_weight: f64,
    /// Evaluation time (s).
    pub time: f64,
    /// Missions.
    pub missions: usize,
    /// Mean swimmers rescued.
    pub rescued_mean: f64,
    /// Its standard error.
    pub rescued_se: f64,
    /// Mean near misses.
    pub near_misses_mean: f64,
    /// Its standard error.
    pub near_misses_se: f64,
    /// On the Pareto front of its policy and time (max rescued, min near misses).
    pub pareto: bool,
}

/// Mean and standard error (sample standard deviation / √n; 0 for n < 2).
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (m, 0.0);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1) as f64;
    (m, (var / n as f64).sqrt())
}

/// Non-dominated flags for points `(rescued, near_misses)`: a point is
/// dominated if another has rescued ≥ and near misses ≤, one strictly.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(r, n)| !points.iter().any(|&(r2, n2)| r2 >= r && n2 <= n && (r2 > r || n2 < n)))
        .collect()
}

/// The job kind of a sweep's missions.
pub const SWEEP_JOB: &str = "sweep";

impl Wire for SweepOutcome {
    fn put(&self, out: &mut Vec<u8>) {
        self.rescued.put(out);
        self.near_misses.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(SweepOutcome { rescued: f64::take(input)?, near_misses: f64::take(input)? })
    }
}

/// The missions of one policy's sweep as a [`Task`]: index j is setting j / M, mission
/// j % M (seed `seed + j % M`), run to the last evaluation time. Every rank builds it from
/// the same settings; the job's context is the policy's name.
pub struct SweepTask<'a> {
    settings: &'a SweepSettings,
    missions: &'a dyn SweepMissions,
}

impl<'a> SweepTask<'a> {
    /// The task of `missions` under `settings`.
    pub fn new(settings: &'a SweepSettings, missions: &'a dyn SweepMissions) -> Self {
        SweepTask { settings, missions }
    }

    /// NN and COLREGs weight of setting `s`.
    fn weights(&self, s: usize) -> (f64, f64) {
        let c = self.settings.total_weight * self.settings.colregs_fractions[s];
        (self.settings.total_weight - c, c)
    }

    /// (NN weight, COLREGs weight, seed) of mission `j`.
    fn mission(&self, j: usize) -> (f64, f64, u64) {
        let nm = self.settings.missions.max(1);
        let (nn, col) = self.weights(j / nm);
        (nn, col, self.settings.seed.wrapping_add((j % nm) as u64))
    }
}

impl Task for SweepTask<'_> {
    type Out = Result<Vec<SweepOutcome>, String>;

    fn run(&self, j: usize) -> Self::Out {
        let (nn, col, seed) = self.mission(j);
        self.missions.run(nn, col, &self.settings.times, seed)
    }
}

/// Runs the sweep for one policy (missions in parallel on `pool`, results in index
/// order: identical for any thread count). Missions that `journal` holds are taken from
/// it; every other mission is recorded there, in index order, as soon as it and every
/// mission before it have finished. `on_mission` is called after each mission with `true`
/// when the journal had it.
pub fn run_sweep(
    settings: &SweepSettings,
    policy: &str,
    missions: &dyn SweepMissions,
    pool: &rayon::ThreadPool,
    journal: Option<&SweepJournal>,
    on_mission: &(dyn Fn(bool) + Sync),
) -> Result<Vec<SweepPoint>, SweepError> {
    run_sweep_with(&Executor::local(pool), settings, policy, missions, journal, on_mission)
}

/// [`run_sweep`] with the missions run by `exec` (e.g. on MPI ranks, whose workers build
/// the same [`SweepTask`] for the job kind [`SWEEP_JOB`] with the policy name as context):
/// the same points and the same journal, byte for byte, whatever `exec`.
pub fn run_sweep_with(
    exec: &Executor<'_>,
    settings: &SweepSettings,
    policy: &str,
    missions: &dyn SweepMissions,
    journal: Option<&SweepJournal>,
    on_mission: &(dyn Fn(bool) + Sync),
) -> Result<Vec<SweepPoint>, SweepError> {
    if settings.missions == 0 || settings.times.is_empty() || settings.colregs_fractions.is_empty()
    {
        return Err(SweepError::Settings("needs missions, times and settings".into()));
    }
    if let Some(f) = settings.colregs_fractions.iter().find(|f| !(0.0..=1.0).contains(*f)) {
        return Err(SweepError::Settings(format!("COLREGs share {f} is not in [0, 1]")));
    }
    let (ns, nt, nm) = (settings.colregs_fractions.len(), settings.times.len(), settings.missions);
    let task = SweepTask::new(settings, missions);
    let weights = |s: usize| task.weights(s);
    if settings.times.windows(2).any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
    {
        return Err(SweepError::Settings("evaluation times must be ascending".into()));
    }
    let last = settings.times[nt - 1];
    // One mission per (setting, seed), to the last time: runs[s * nm + m][t].
    let mut runs: Vec<Option<Result<Vec<SweepOutcome>, SweepError>>> =
        (0..ns * nm).map(|_| None).collect();
    let mut todo = Vec::new();
    for (j, run) in runs.iter_mut().enumerate() {
        let (nn, col, seed) = task.mission(j);
        match journal.and_then(|jn| jn.get(policy, nn, col, seed)) {
            Some(out) => {
                on_mission(true);
                *run = Some(Ok(out.to_vec()));
            }
            None => todo.push(j),
        }
    }
    let context = || policy.as_bytes().to_vec();
    let job = Job { kind: SWEEP_JOB, label: format!("the {policy} sweep"), context: &context };
    exec.map(&job, &todo, &task, &mut |j, out| {
        let (nn, col, seed) = task.mission(j);
        let mission_error =
            |reason| SweepError::Mission { colregs_weight: col, time: last, seed, reason };
        let checked = out.map_err(mission_error).and_then(|out| {
            if out.len() != nt {
                return Err(mission_error(format!(
                    "{} outcomes for {nt} evaluation times",
                    out.len()
                )));
            }
            if let Some(jn) = journal {
                jn.record(policy, nn, col, seed, &out)?;
            }
            on_mission(false);
            Ok(out)
        });
        runs[j] = Some(checked);
    })?;
    let runs: Vec<Result<Vec<SweepOutcome>, SweepError>> = runs
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(SweepError::Settings("a mission was not run".into()))))
        .collect();
    let runs: Vec<Vec<SweepOutcome>> = runs.into_iter().collect::<Result<_, _>>()?;
    let mut points = Vec::with_capacity(ns * nt);
    for (s, setting) in runs.chunks(nm).enumerate() {
        for t in 0..nt {
            let (rm, rse) = mean_se(&setting.iter().map(|run| run[t].rescued).collect::<Vec<_>>());
            let (nmn, nse) =
                mean_se(&setting.iter().map(|run| run[t].near_misses).collect::<Vec<_>>());
            let (nn, col) = weights(s);
            points.push(SweepPoint {
                policy: policy.to_string(),
                colregs_fraction: settings.colregs_fractions[s],
                nn_weight: nn,
                colregs_weight: col,
                time: settings.times[t],
                missions: nm,
                rescued_mean: rm,
                rescued_se: rse,
                near_misses_mean: nmn,
                near_misses_se: nse,
                pareto: false,
            });
        }
    }
    for &time in &settings.times {
        let idx: Vec<usize> = (0..points.len()).filter(|&i| points[i].time == time).collect();
        let pts: Vec<(f64, f64)> =
            idx.iter().map(|&i| (points[i].rescued_mean, points[i].near_misses_mean)).collect();
        for (&i, p) in idx.iter().zip(pareto_front(&pts)) {
            points[i].pareto = p;
        }
    }
    Ok(points)
}

/// The CSV header of `sweep.csv`.
pub const SWEEP_CSV_HEADER: &str = "policy,colregs_fraction,nn_weight,colregs_weight,time,missions,rescued_mean,rescued_se,near_misses_mean,near_misses_se,pareto";

/// Points as `sweep.csv` rows (with header).
pub fn to_csv(points: &[SweepPoint]) -> String {
    let mut s = String::from(SWEEP_CSV_HEADER);
    s.push('\n');
    for p in points {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{}",
            p.policy,
            p.colregs_fraction,
            p.nn_weight,
            p.colregs_weight,
            p.time,
            p.missions,
            p.rescued_mean,
            p.rescued_se,
            p.near_misses_mean,
            p.near_misses_se,
            p.pareto
        );
    }
    s
}

/// A `sweep.csv` line that is not [`to_csv`]'s (line numbers count from 1, the header being
/// line 1; [`charts`](crate::charts) names the file).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SweepCsvError {
    /// The line does not have the 11 fields.
    #[error("line {line}: expected 11 fields, got {got}")]
    Fields {
        /// Line (1-based).
        line: usize,
        /// Fields it has.
        got: usize,
    },
    /// A field that should be a number.
    #[error("line {line}: field {field} {text:?} is not a number")]
    NotNumber {
        /// Line (1-based).
        line: usize,
        /// Field (1-based).
        field: usize,
        /// Its text.
        text: String,
    },
    /// The missions field is not a count.
    #[error("line {line}: bad mission count")]
    Missions {
        /// Line (1-based).
        line: usize,
    },
}

/// Parses `sweep.csv` (as written by [`to_csv`]).
pub fn from_csv(text: &str) -> Result<Vec<SweepPoint>, SweepCsvError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 11 {
            return Err(SweepCsvError::Fields { line: i + 1, got: f.len() });
        }
        let num = |k: usize| -> Result<f64, SweepCsvError> {
            f[k].parse::<f64>().map_err(|_| SweepCsvError::NotNumber {
                line: i + 1,
                field: k + 1,
                text: f[k].to_string(),
            })
        };
        out.push(SweepPoint {
            policy: f[0].to_string(),
            colregs_fraction: num(1)?,
            nn_weight: num(2)?,
            colregs_weight: num(3)?,
            time: num(4)?,
            missions: f[5].parse().map_err(|_| SweepCsvError::Missions { line: i + 1 })?,
            rescued_mean: num(6)?,
            rescued_se: num(7)?,
            near_misses_mean: num(8)?,
            near_misses_se: num(9)?,
            pareto: f[10] == "true",
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_keeps_non_dominated() {
        let pts = [(10.0, 5.0), (8.0, 2.0), (8.0, 3.0), (10.0, 5.0), (5.0, 2.0), (12.0, 9.0)];
        assert_eq!(pareto_front(&pts), vec![true, true, false, true, false, true]);
    }

    #[test]
    fn steps() {
        let t = SweepSettings::ten_percent_steps();
        assert_eq!(t.len(), 11);
        assert_eq!(t[10], 1.0);
        let a = SweepSettings::authors_steps();
        assert_eq!(a.len(), 19);
        assert!((a[18] - 1.0).abs() < 1e-12);
    }

    /// More COLREGs weight: fewer rescues and fewer near misses, linearly.
    struct Linear;
    impl SweepMissions for Linear {
        fn run(
            &self,
            nn: f64,
            col: f64,
            times: &[f64],
            seed: u64,
        ) -> Result<Vec<SweepOutcome>, String> {
            let noise = (seed % 3) as f64;
            Ok(times
                .iter()
                .map(|t| SweepOutcome {
                    rescued: nn / 45.0 * t / 100.0 + noise,
                    near_misses: nn / 90.0 + col * 0.0,
                })
                .collect())
        }
    }

    /// The paper's 10 % steps of 450, 6 missions per setting from seed 1.
    fn six_missions_at(times: &[f64]) -> SweepSettings {
        SweepSettings {
            total_weight: 450.0,
            colregs_fractions: SweepSettings::ten_percent_steps(),
            missions: 6,
            times: times.to_vec(),
            seed: 1,
        }
    }

    #[test]
    fn sweep_is_ordered_and_thread_independent() {
        let s = six_missions_at(&[100.0, 200.0]);
        let p1 = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let p2 = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let a = run_sweep(&s, "coevolved", &Linear, &p1, None, &|_| {}).unwrap();
        let b = run_sweep(&s, "coevolved", &Linear, &p2, None, &|_| {}).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 22);
        assert_eq!(a[0].nn_weight, 450.0);
        assert_eq!(a[0].time, 100.0);
        assert_eq!(a[1].time, 200.0);
        // Seeds 1..=6: noise 1,2,0,1,2,0 → mean 1, and rescued 10 at t=100.
        assert!((a[0].rescued_mean - 11.0).abs() < 1e-12);
        // A linear trade-off: every setting is on the front.
        assert!(a.iter().all(|p| p.pareto));
        let back = from_csv(&to_csv(&a)).unwrap();
        assert_eq!(back.len(), a.len());
        assert_eq!(back[3].colregs_weight, a[3].colregs_weight);
    }

    /// `Linear`, but failing (as a killed sweep would stop) from seed `fail_from`, and
    /// counting the missions it runs.
    struct Interrupted {
        fail_from: u64,
        ran: std::sync::atomic::AtomicUsize,
    }
    impl SweepMissions for Interrupted {
        fn run(
            &self,
            nn: f64,
            col: f64,
            times: &[f64],
            seed: u64,
        ) -> Result<Vec<SweepOutcome>, String> {
            if seed >= self.fail_from {
                return Err("killed".into());
            }
            self.ran.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            Linear.run(nn, col, times, seed)
        }
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("mmocic-sweep-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn issue_13_the_journal_is_the_same_for_any_thread_count() {
        let s = six_missions_at(&[100.0, 300.0]);
        let dir = scratch("journal-threads");
        let mut texts = Vec::new();
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let path = dir.join(format!("missions-{threads}.csv"));
            let j = SweepJournal::create(&path, "scenario paper-12v", &s.times).unwrap();
            run_sweep(&s, "coevolved", &Linear, &pool, Some(&j), &|_| {}).unwrap();
            drop(j);
            texts.push(std::fs::read_to_string(&path).unwrap());
        }
        assert_eq!(texts[0], texts[1]);
        assert_eq!(texts[0].lines().count(), 2 + 66);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_resumed_sweep_equals_an_uninterrupted_one() {
        let s = six_missions_at(&[100.0, 300.0]);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let whole = run_sweep(&s, "coevolved", &Linear, &pool, None, &|_| {}).unwrap();
        let dir = scratch("resume");
        let path = dir.join("missions.csv");
        let id = "scenario paper-12v";
        // Seeds 1..=3 of every setting finish, then the sweep dies.
        let j = SweepJournal::create(&path, id, &s.times).unwrap();
        let first = Interrupted { fail_from: 4, ran: Default::default() };
        assert!(run_sweep(&s, "coevolved", &first, &pool, Some(&j), &|_| {}).is_err());
        drop(j);
        // A row cut short by the kill.
        let mut text = std::fs::read_to_string(&path).unwrap();
        text.push_str("coevolved,450,0,");
        std::fs::write(&path, &text).unwrap();

        let j = SweepJournal::resume(&path, id, &s.times).unwrap();
        assert_eq!(j.resumed(), 33);
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let rest = Interrupted { fail_from: u64::MAX, ran: Default::default() };
        let on = |from_journal: bool| {
            calls.fetch_add(
                if from_journal { 1000 } else { 1 },
                std::sync::atomic::Ordering::Relaxed,
            );
        };
        let resumed = run_sweep(&s, "coevolved", &rest, &pool, Some(&j), &on).unwrap();
        assert_eq!(resumed, whole);
        assert_eq!(rest.ran.into_inner(), 33, "only the missions the journal lacked ran");
        assert_eq!(calls.into_inner(), 33 * 1000 + 33, "33 from the journal, 33 run");
        drop(j);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 2 + 66, "the torn row is gone: {text}");
        assert!(text.ends_with('\n'));

        // Another sweep's journal, and a broken row, are refused with the reason.
        let e = SweepJournal::resume(&path, "scenario paper-8v", &s.times).unwrap_err();
        assert!(e.to_string().contains("written by another sweep"), "{e}");
        let e = SweepJournal::resume(&path, id, &[100.0]).unwrap_err();
        assert!(e.to_string().contains("another sweep"), "{e}");
        std::fs::write(&path, text.replacen("coevolved,", "coevolved,x", 1)).unwrap();
        let e = SweepJournal::resume(&path, id, &s.times).unwrap_err();
        assert!(e.to_string().contains("line 3: field 2 \"x"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
