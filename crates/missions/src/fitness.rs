//! Team fitness G and difference fitness D from recorded trajectories
//! (mmocic.md §9), written once: the trainer scores its rollouts with it and the runner's
//! [`crate::runner::MissionResult::fitness`] scores a mission with it.
//!
//! * Each vehicle's logged positions lose their **last sample** (the
//!   authors' guard against a truncated final node report).
//! * Swimmer j is captured if any remaining position of any included vehicle
//!   is strictly closer than [`CAPTURE_RADIUS`].
//! * G = captured / swimmers; D_k = G(T) − G(T_−k) with vehicle k's
//!   positions removed from the same recording (no re-simulation).
//! * Optional time bonus (ours, the paper's ablation fitness):
//!   `(T − t_all)/T` added when every swimmer is captured at `t_all < T`.

use serde::{Deserialize, Serialize};

/// Capture radius (m): uFldRescueMgr's `rescue_rng_max`.
pub const CAPTURE_RADIUS: f64 = 5.0;

/// One logged vehicle position.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Mission time (s).
    pub t: f64,
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
}

/// What a rollout recorded: per vehicle (team order) its logged positions.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectories {
    /// `vehicles[k]` = the samples of vehicle k in time order.
    pub vehicles: Vec<Vec<Sample>>,
}

/// How G is scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scoring {
    /// Add the time bonus.
    pub time_bonus: bool,
    /// Mission duration cap T (s) for the bonus.
    pub max_time: f64,
}

/// G of one rollout and the D_k of every vehicle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RolloutFitness {
    /// Team fitness.
    pub team: f64,
    /// Shaped fitness per vehicle.
    pub shaped: Vec<f64>,
}

/// Per-swimmer earliest capture time by each vehicle (`None` = never),
/// after dropping each vehicle's last sample.
fn capture_times(traj: &Trajectories, swimmers: &[(f64, f64)]) -> Vec<Vec<Option<f64>>> {
    traj.vehicles
        .iter()
        .map(|samples| {
            let kept = &samples[..samples.len().saturating_sub(1)];
            swimmers
                .iter()
                .map(|&(sx, sy)| {
                    kept.iter().find_map(|p| {
                        let (dx, dy) = (p.x - sx, p.y - sy);
                        ((dx * dx + dy * dy).sqrt() < CAPTURE_RADIUS).then_some(p.t)
                    })
                })
                .collect()
        })
        .collect()
}

/// G over the vehicles for which `include(k)` holds.
fn score(
    times: &[Vec<Option<f64>>],
    n_swimmers: usize,
    include: impl Fn(usize) -> bool,
    scoring: Scoring,
) -> f64 {
    if n_swimmers == 0 {
        return 0.0;
    }
    let mut captured = 0usize;
    let mut t_all = f64::NEG_INFINITY;
    for j in 0..n_swimmers {
        let first = times
            .iter()
            .enumerate()
            .filter(|(k, _)| include(*k))
            .filter_map(|(_, v)| v[j])
            .fold(None, |acc: Option<f64>, t| Some(acc.map_or(t, |a| a.min(t))));
        if let Some(t) = first {
            captured += 1;
            t_all = t_all.max(t);
        }
    }
    let mut g = captured as f64 / n_swimmers as f64;
    if scoring.time_bonus && captured == n_swimmers && t_all < scoring.max_time {
        g += (scoring.max_time - t_all) / scoring.max_time;
    }
    g
}

/// G(T) of the whole team.
pub fn team_fitness(traj: &Trajectories, swimmers: &[(f64, f64)], scoring: Scoring) -> f64 {
    let times = capture_times(traj, swimmers);
    score(&times, swimmers.len(), |_| true, scoring)
}

/// G(T) and, with `difference`, D_k = G(T) − G(T_−k) for every vehicle;
/// otherwise every shaped fitness is G.
pub fn rollout_fitness(
    traj: &Trajectories,
    swimmers: &[(f64, f64)],
    scoring: Scoring,
    difference: bool,
) -> RolloutFitness {
    let times = capture_times(traj, swimmers);
    let g = score(&times, swimmers.len(), |_| true, scoring);
    let shaped =
        (0..traj.vehicles.len())
            .map(|k| {
                if difference {
                    g - score(&times, swimmers.len(), |i| i != k, scoring)
                } else {
                    g
                }
            })
            .collect();
    RolloutFitness { team: g, shaped }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(pts: &[(f64, f64)]) -> Vec<Sample> {
        pts.iter().enumerate().map(|(i, &(x, y))| Sample { t: i as f64, x, y }).collect()
    }

    const NO_BONUS: Scoring = Scoring { time_bonus: false, max_time: 100.0 };

    #[test]
    fn two_vehicles_on_one_swimmer_both_get_zero_for_it() {
        let swimmers = [(0.0, 0.0), (50.0, 0.0)];
        let traj = Trajectories {
            vehicles: vec![
                path(&[(10.0, 0.0), (1.0, 0.0), (20.0, 20.0)]),
                path(&[(10.0, 0.0), (0.5, 0.5), (20.0, 20.0)]),
                path(&[(40.0, 0.0), (49.0, 0.0), (60.0, 0.0)]),
            ],
        };
        let f = rollout_fitness(&traj, &swimmers, NO_BONUS, true);
        assert_eq!(f.team, 1.0);
        assert_eq!(f.shaped, vec![0.0, 0.0, 0.5]);
        let g = rollout_fitness(&traj, &swimmers, NO_BONUS, false);
        assert_eq!(g.shaped, vec![1.0, 1.0, 1.0]);
    }

    #[test]
    fn capture_is_strict_and_last_sample_is_dropped() {
        let swimmers = [(0.0, 0.0)];
        // Exactly 5 m: not captured.
        let t = Trajectories { vehicles: vec![path(&[(5.0, 0.0), (30.0, 0.0)])] };
        assert_eq!(team_fitness(&t, &swimmers, NO_BONUS), 0.0);
        // Inside, but only in the last sample: dropped.
        let t = Trajectories { vehicles: vec![path(&[(30.0, 0.0), (1.0, 0.0)])] };
        assert_eq!(team_fitness(&t, &swimmers, NO_BONUS), 0.0);
        let t = Trajectories { vehicles: vec![path(&[(4.999, 0.0), (30.0, 0.0)])] };
        assert_eq!(team_fitness(&t, &swimmers, NO_BONUS), 1.0);
    }

    #[test]
    fn time_bonus_only_when_all_captured_before_the_cap() {
        let swimmers = [(0.0, 0.0), (10.0, 0.0)];
        let bonus = Scoring { time_bonus: true, max_time: 100.0 };
        // Captures at t=1 and t=3 (samples t = index).
        let t = Trajectories {
            vehicles: vec![path(&[(50.0, 0.0), (0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (50.0, 50.0)])],
        };
        let g = team_fitness(&t, &swimmers, bonus);
        assert!((g - (1.0 + 97.0 / 100.0)).abs() < 1e-12, "{g}");
        let one = [(0.0, 0.0), (90.0, 90.0)];
        assert_eq!(team_fitness(&t, &one, bonus), 0.5);
        // D with the bonus: removing the only vehicle loses everything.
        let f = rollout_fitness(&t, &swimmers, bonus, true);
        assert_eq!(f.shaped, vec![g]);
    }
}
