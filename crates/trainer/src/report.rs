//! Reading a run directory back: the training curve (the best team's mean G
//! with its standard error over its rollouts, per generation, as the
//! authors' plot notebook) and the FollowCOM baseline on the same swimmer
//! configurations (`run_baseline.py`).

use crate::config::TrainConfig;
use crate::exec::{from_bytes, to_bytes, Executor, Job, RemoteTask, Task};
use crate::fitness::{team_fitness, Scoring};
use crate::rollout::{spawn_swimmers, RolloutSpec, Rollouts};
use crate::sweep::mean_se;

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

/// The training curve of a `fitness.csv` text.
pub fn training_curve(csv: &str) -> Result<Vec<CurvePoint>, String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().ok_or("fitness.csv is empty")?.split(',').collect();
    if header.first() != Some(&"generation") {
        return Err("fitness.csv: first column must be 'generation'".into());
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
        return Err("fitness.csv: no team_<i>_team_fitness columns".into());
    }
    let mut out = Vec::new();
    for (ln, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let num = |c: usize| -> Result<f64, String> {
            f.get(c).and_then(|v| v.parse::<f64>().ok()).ok_or_else(|| {
                format!("fitness.csv line {}: column {} is not a number", ln + 2, c + 1)
            })
        };
        let generation = f[0]
            .parse::<usize>()
            .map_err(|_| format!("fitness.csv line {}: bad generation", ln + 2))?;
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
) -> Result<Vec<f64>, String> {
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
) -> Result<Vec<f64>, String> {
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
) -> Result<Vec<f64>, String> {
    let context = || to_bytes(&task.seeds);
    let job = Job { kind: BASELINE_JOB, label, context: &context };
    let todo: Vec<usize> = (0..task.seeds.len()).collect();
    let mut out = Vec::with_capacity(todo.len());
    exec.map(&job, &todo, task, &mut |_, g| out.push(g)).map_err(|e| e.to_string())?;
    out.into_iter().collect()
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
