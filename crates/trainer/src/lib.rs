//! Cooperative coevolution (CCEA with difference rewards) as the authors of
//! MMOCIC ran it (`../shared/spec/mmocic.md` §9–§11), and the zero-shot
//! weight sweep (§13).
//!
//! * [`config`]: the authors' YAML keys plus ours, every key checked;
//! * [`fitness`]: G and D_k from recorded trajectories (`missions::fitness`, which the
//!   runner's `MissionResult::fitness` uses too);
//! * [`ccea`]: team formation, selection, mutation, the seed schedule;
//! * [`rollout`]: the [`Rollouts`] trait a mission simulator implements,
//!   swimmer placement;
//! * [`exec`]: where missions run (a thread pool, or MPI ranks with feature `mpi`);
//! * [`run`]: generations, run directory, checkpoints, resumption;
//! * [`journal`]: the running generation's finished rollouts, for a resume mid-generation;
//! * [`dynamic`]: the mission's vehicle dynamics driven by the networks, no helm.
//! * [`kinematic`]: a simplified point-mass rollout model.

pub mod ccea;
pub mod config;
pub mod dynamic;
pub mod exec;
pub use missions::fitness;
pub mod journal;
pub mod kinematic;
pub mod mission;
pub mod report;
pub mod rollout;
pub mod run;
pub mod sweep;

pub use config::{ConfigError, Pose, Shaping, SwimmerSpawner, TrainConfig};
pub use dynamic::DynamicRollouts;
pub use exec::Executor;
pub use fitness::{rollout_fitness, team_fitness, RolloutFitness, Sample, Scoring, Trajectories};
pub use kinematic::KinematicRollouts;
pub use mission::{MissionRollouts, MissionSweep};
pub use rollout::{spawn_swimmers, RolloutError, RolloutSpec, Rollouts};
pub use run::{
    train, train_with, worker_tasks, GenerationReport, GenerationTask, RunOptions, RunSummary,
    TrainError, TrainEvent,
};
