//! Rollouts on the in-process mission runner ([`missions::runner`]): the
//! full rescue mission (helm with the NN behavior, COLREGs, op region,
//! simulator + PID, node reports, contact manager, rescue manager).

use crate::fitness::Trajectories;
use crate::rollout::{RolloutError, RolloutSpec, Rollouts};
use missions::runner::{run_mission, Policy, Scenario};
use std::sync::Arc;

/// The mission runner as a [`Rollouts`] implementation. Each rollout runs
/// `scenario` with the spec's vehicles (rescue vehicles `abe1..abeK` at the
/// spec's poses), swimmers, time limit, sensor settings and seed; with
/// COLREGs off the COLREGs behavior's priority weight is 0.
#[derive(Debug, Clone)]
pub struct MissionRollouts {
    /// The mission template.
    pub scenario: Scenario,
    /// Run the FollowCOM baseline instead of the spec's networks.
    pub baseline: bool,
}

impl MissionRollouts {
    /// Rollouts of `scenario`.
    pub fn new(scenario: Scenario) -> Self {
        MissionRollouts { scenario, baseline: false }
    }

    /// The scenario of one rollout.
    pub fn scenario_for(&self, spec: &RolloutSpec<'_>) -> Scenario {
        let mut sc = self.scenario.clone();
        sc.rescue_vehicles = spec.poses.len();
        sc.swimmers = spec.swimmers.len();
        sc.swimmer_positions = Some(spec.swimmers.to_vec());
        sc.time_limit = spec.max_time;
        sc.sensor_rad = spec.observation_radius;
        sc.sense_vehicles = spec.sense_vehicles;
        // Our rescue vehicles at the spec's poses; disruptive agents keep the
        // scenario's poses.
        let all = self.scenario.start_poses();
        let mut poses: Vec<(f64, f64, f64)> =
            spec.poses.iter().map(|p| (p.x, p.y, p.heading)).collect();
        poses.extend(all.iter().skip(self.scenario.rescue_vehicles).copied());
        sc.start_poses = poses;
        if !spec.colregs {
            sc.colregs_weight = 0.0;
        }
        sc
    }
}

impl Rollouts for MissionRollouts {
    fn rollout(&self, spec: &RolloutSpec<'_>) -> Result<Trajectories, RolloutError> {
        let sc = self.scenario_for(spec);
        let policy = if self.baseline {
            Policy::Baseline
        } else {
            if spec.networks.len() != spec.poses.len() {
                return Err(RolloutError::Networks {
                    networks: spec.networks.len(),
                    vehicles: spec.poses.len(),
                    what: "vehicles",
                });
            }
            Policy::Networks(spec.networks.iter().cloned().map(Arc::new).collect())
        };
        let r = run_mission(&sc, &policy, spec.seed)?;
        Ok(r.fitness_trajectories())
    }
}

/// Sweep missions on the runner: `scenario` with `policy`, the primary
/// behavior and COLREGs weights set per setting; rescued = swimmers the
/// rescue manager credited, near misses = the collision detector's < 4 m
/// events, both by each evaluation time of one mission run to the last.
#[derive(Debug, Clone)]
pub struct MissionSweep {
    /// The mission.
    pub scenario: Scenario,
    /// The rescue vehicles' policy.
    pub policy: Policy,
}

impl crate::sweep::SweepMissions for MissionSweep {
    fn run(
        &self,
        nn_weight: f64,
        colregs_weight: f64,
        times: &[f64],
        seed: u64,
    ) -> Result<Vec<crate::sweep::SweepOutcome>, String> {
        let mut sc = self.scenario.clone();
        sc.primary_behavior_weight = nn_weight;
        sc.colregs_weight = colregs_weight;
        sc.time_limit = times.iter().copied().fold(0.0, f64::max);
        let r = run_mission(&sc, &self.policy, seed).map_err(|e| e.to_string())?;
        // Events carry the time of the iteration that posted them (multiples of the 0.05 s
        // step, up to rounding); a mission that ended early (everyone rescued) keeps its
        // final counts.
        let by = |t: f64, x: f64| x <= t + 1e-6;
        Ok(times
            .iter()
            .map(|&t| crate::sweep::SweepOutcome {
                rescued: r.rescue_events.iter().filter(|e| by(t, e.0)).count() as f64,
                near_misses: r.near_miss_times.iter().filter(|&&x| by(t, x)).count() as f64,
            })
            .collect())
    }
}
