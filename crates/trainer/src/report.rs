//! Reading a run directory back: the training curve (the best team's mean G
//! with its standard error over its rollouts, per generation, as the
//! authors' plot notebook) and the FollowCOM baseline on the same swimmer
//! configurations (`run_baseline.py`). [`charts`](crate::charts) writes them as files.

use crate::config::TrainConfig;
use crate::exec::ExecError;
use crate::exec::{from_bytes, to_bytes, Executor, Job, RemoteTask, Task};
use crate::fitness::{team_fitness, Scoring};
use crate::rollout::{spawn_swimmers, RolloutSpec, Rollouts};
use crate::sweep::mean_se;
use thiserror::Error;

/// Why a fixed policy's missions (the FollowCOM baseline) gave no G.
#[derive(Debug, Error)]
pub enum BaselineError {
    /// Distributing the missions failed.
    #[error(transparent)]
    Exec(#[from] ExecError),
    /// A mission failed; the text is its error's (it crosses MPI ranks as text).
    #[error("{0}")]
    Mission(String),
}

/// One generation of the training curve.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePoint {
    /// Generation.
    pub generation: usize,
    /// Best team's mean G (by `team_i_team_fitness`, first on ties).
    pub mean: f64,
    /// Standard error of that team's rollout G values.
    pub se: f64,
    /// Mean over all teams.
    pub population_mean: f64,
}

/// A `fitness.csv` text that is not the trainer's (its line numbers count from 1, the
/// header being line 1; [`charts`](crate::charts) names the file).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CurveError {
    /// No header line.
    #[error("fitness.csv is empty")]
    Empty,
    /// The header does not start with `generation`.
    #[error("fitness.csv: first column must be 'generation'")]
    FirstColumn,
    /// The header has no team columns.
    #[error("fitness.csv: no team_<i>_team_fitness columns")]
    NoTeams,
    /// A fitness cell that is missing or not a number.
    #[error("fitness.csv line {line}: column {column} is not a number")]
    NotNumber {
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
    },
    /// A generation that is not a non-negative integer.
    #[error("fitness.csv line {line}: bad generation")]
    Generation {
        /// Line (1-based).
        line: usize,
    },
}

/// The training curve of a `fitness.csv` text.
pub fn training_curve(csv: &str) -> Result<Vec<CurvePoint>, CurveError> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().ok_or(CurveError::Empty)?.split(',').collect();
    if header.first() != Some(&"generation") {
        return Err(CurveError::FirstColumn);
    }
    // team index -> (team column, rollout columns)
    let mut teams: Vec<(usize, Vec<usize>)> = Vec::new();
    for (c, h) in header.iter().enumerate() {
        let Some(rest) = h.strip_prefix("team_") else { continue };
        let Some((i, tail)) = rest.split_once('_') else { continue };
        let Ok(i) = i.parse::<usize>() else { continue };
        if teams.len() <= i {
            teams.resize(i + 1, (usize::MAX, Vec::new()));
        }
        if tail == "team_fitness" {
            teams[i].0 = c;
        } else if tail.starts_with("rollout_")
            && tail.ends_with("_team_fitness")
            && !tail.contains("_agent_")
        {
            teams[i].1.push(c);
        }
    }
    if teams.is_empty() || teams.iter().any(|t| t.0 == usize::MAX) {
        return Err(CurveError::NoTeams);
    }
    let mut out = Vec::new();
    for (ln, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let num = |c: usize| -> Result<f64, CurveError> {
            f.get(c)
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or(CurveError::NotNumber { line: ln + 2, column: c + 1 })
        };
        let generation =
            f[0].parse::<usize>().map_err(|_| CurveError::Generation { line: ln + 2 })?;
        let mut best = 0;
        let mut best_g = f64::NEG_INFINITY;
        let mut sum = 0.0;
        for (i, (c, _)) in teams.iter().enumerate() {
            let g = num(*c)?;
            sum += g;
            if g > best_g {
                best_g = g;
                best = i;
            }
        }
        let rollouts: Vec<f64> = teams[best].1.iter().map(|&c| num(c)).collect::<Result<_, _>>()?;
        let (mean, se) = mean_se(&rollouts);
        out.push(CurvePoint { generation, mean, se, population_mean: sum / teams.len() as f64 });
    }
    Ok(out)
}

/// G of a fixed policy on rollout seeds `seeds` (swimmers from the
/// config's spawner, rollout ids in order), in parallel, in seed order.
pub fn fixed_policy_fitness(
    cfg: &TrainConfig,
    rollouts: &dyn Rollouts,
    pool: &rayon::ThreadPool,
    networks: &[behaviors::Network],
    seeds: &[u64],
) -> Result<Vec<f64>, BaselineError> {
    let task = FixedPolicyTask { cfg, rollouts, networks, seeds: seeds.to_vec() };
    fixed_policy_map(&Executor::local(pool), &task, "a fixed policy".into())
}

/// The job kind of the FollowCOM baseline's missions.
pub const BASELINE_JOB: &str = "baseline";

/// The FollowCOM baseline (`rollouts` runs it, without networks) on `seeds`, as
/// [`fixed_policy_fitness`], its missions run by `exec` (e.g. on MPI ranks, whose workers
/// serve [`baseline_tasks`]).
pub fn baseline_fitness_with(
    exec: &Executor<'_>,
    cfg: &TrainConfig,
    rollouts: &dyn Rollouts,
    seeds: &[u64],
    label: String,
) -> Result<Vec<f64>, BaselineError> {
    let task = FixedPolicyTask { cfg, rollouts, networks: &[], seeds: seeds.to_vec() };
    fixed_policy_map(exec, &task, label)
}

/// What a worker rank can be asked to run for the baseline curve: [`BASELINE_JOB`] with
/// the rollout seeds as context.
pub fn baseline_tasks<'a>(
    cfg: &'a TrainConfig,
    rollouts: &'a dyn Rollouts,
) -> impl Fn(&str, &[u8]) -> Result<Box<dyn RemoteTask + 'a>, String> + 'a {
    move |kind, context| match kind {
        BASELINE_JOB => {
            let seeds = from_bytes::<Vec<u64>>(context).ok_or("unreadable baseline seeds")?;
            Ok(Box::new(FixedPolicyTask { cfg, rollouts, networks: &[], seeds }))
        }
        other => Err(format!("the baseline curve has no {other:?} jobs")),
    }
}

/// Rollout i of a fixed policy: seed `seeds[i]`, rollout id i.
struct FixedPolicyTask<'a> {
    cfg: &'a TrainConfig,
    rollouts: &'a dyn Rollouts,
    networks: &'a [behaviors::Network],
    seeds: Vec<u64>,
}

impl Task for FixedPolicyTask<'_> {
    type Out = Result<f64, String>;

    fn run(&self, ri: usize) -> Self::Out {
        let cfg = self.cfg;
        let seed = *self.seeds.get(ri).ok_or("no such rollout")?;
        let scoring = Scoring { time_bonus: cfg.time_bonus, max_time: cfg.max_db_uptime };
        let swimmers = spawn_swimmers(&cfg.swimmers, ri, seed).map_err(|e| e.to_string())?;
        let spec = RolloutSpec::for_config(cfg, self.networks, &swimmers, seed);
        let traj = self.rollouts.rollout(&spec).map_err(|e| e.to_string())?;
        Ok(team_fitness(&traj, &swimmers, scoring))
    }
}

fn fixed_policy_map(
    exec: &Executor<'_>,
    task: &FixedPolicyTask<'_>,
    label: String,
) -> Result<Vec<f64>, BaselineError> {
    let context = || to_bytes(&task.seeds);
    let job = Job { kind: BASELINE_JOB, label, context: &context };
    let todo: Vec<usize> = (0..task.seeds.len()).collect();
    let mut out = Vec::with_capacity(todo.len());
    exec.map(&job, &todo, task, &mut |_, g| out.push(g))?;
    out.into_iter().collect::<Result<_, _>>().map_err(BaselineError::Mission)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_team_curve() {
        let csv = "generation,team_0_team_fitness,team_0_agent_0_shaped_fitness,team_0_rollout_0_team_fitness,team_0_rollout_0_agent_0_shaped_fitness,team_0_rollout_1_team_fitness,team_0_rollout_1_agent_0_shaped_fitness,team_1_team_fitness,team_1_agent_0_shaped_fitness,team_1_rollout_0_team_fitness,team_1_rollout_0_agent_0_shaped_fitness,team_1_rollout_1_team_fitness,team_1_rollout_1_agent_0_shaped_fitness\n\
0,0.5,0.5,0.25,0.25,0.75,0.75,0.25,0.0,0.25,0.0,0.25,0.0\n\
1,0.25,0.0,0.25,0.0,0.25,0.0,0.5,0.1,1.0,0.1,0.0,0.1\n";
        let c = training_curve(csv).unwrap();
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].mean, 0.5);
        assert!((c[0].se - 0.25).abs() < 1e-12);
        assert_eq!(c[0].population_mean, 0.375);
        assert_eq!(c[1].mean, 0.5);
        assert!((c[1].se - 0.5).abs() < 1e-12);
        assert!(training_curve("x,y\n").is_err());
    }
}
