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
//! * [`kinematic`]: a simplified point-mass rollout model;
//! * [`model`]: which mission and rollout model a configuration (or a run directory) names;
//! * [`report`]: the training curve and the FollowCOM baseline read from a run directory;
//! * [`charts`]: the run directory's charts and curve files (`train --curve`, `plot`);
//! * [`sweep`]: the zero-shot weight sweep and its journal.

pub mod ccea;
pub mod charts;
pub mod config;
pub mod dynamic;
pub mod exec;
pub use missions::fitness;
pub mod journal;
pub mod kinematic;
pub mod mission;
pub mod model;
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

/// Any error of this crate's public API, for a caller that `?`s several of them: each variant
/// wraps one of the crate's typed errors unchanged (its text, and its `FILE:LINE:COL` where it
/// has one, pass through).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// See [`TrainError`](crate::run::TrainError).
    #[error(transparent)]
    Train(#[from] crate::run::TrainError),
    /// See [`ConfigError`](crate::config::ConfigError).
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// See [`RolloutError`](crate::rollout::RolloutError).
    #[error(transparent)]
    Rollout(#[from] crate::rollout::RolloutError),
    /// See [`SpawnError`](crate::rollout::SpawnError).
    #[error(transparent)]
    Spawn(#[from] crate::rollout::SpawnError),
    /// See [`SweepError`](crate::sweep::SweepError).
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    /// See [`JournalError`](crate::journal::JournalError).
    #[error(transparent)]
    Journal(#[from] crate::journal::JournalError),
    /// See [`ExecError`](crate::exec::ExecError).
    #[error(transparent)]
    Exec(#[from] crate::exec::ExecError),
    /// See [`ChartError`](crate::charts::ChartError).
    #[error(transparent)]
    Chart(#[from] crate::charts::ChartError),
    /// See [`ModelError`](crate::model::ModelError).
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// See [`RunDirError`](crate::run::RunDirError).
    #[error(transparent)]
    RunDir(#[from] crate::run::RunDirError),
}

/// The crate's result type: [`Error`] unless a function names its own error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
