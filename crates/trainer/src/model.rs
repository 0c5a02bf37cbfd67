//! Which mission and which rollout model a configuration names (`scenario`, `rollout_model`),
//! for training, for its FollowCOM baseline, and for a run directory read back.

use crate::config::TrainConfig;
use crate::dynamic::DynamicRollouts;
use crate::kinematic::KinematicRollouts;
use crate::mission::MissionRollouts;
use crate::rollout::Rollouts;
use missions::runner::{Scenario, ScenarioError, BUILTIN_NAMES};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A configuration's mission or model that cannot be set up.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The mission (a built-in name or a scenario file) cannot be read; the scenario's error
    /// keeps its `FILE:LINE:COL`.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The FollowCOM baseline was asked of a model that has no FollowCOM.
    #[error(
        "the FollowCOM baseline needs the mission or dynamic model (this run used rollout_model: {model})"
    )]
    NoBaseline {
        /// The run's `rollout_model`.
        model: String,
    },
}

/// The mission of a config: a built-in name, else a file relative to the config file
/// `config_path`.
pub fn scenario(cfg: &TrainConfig, config_path: &Path) -> Result<Scenario, ScenarioError> {
    if BUILTIN_NAMES.contains(&cfg.scenario.as_str()) {
        return Scenario::builtin(&cfg.scenario);
    }
    let p = PathBuf::from(&cfg.scenario);
    let p =
        if p.is_relative() { config_path.parent().unwrap_or(Path::new(".")).join(p) } else { p };
    Scenario::from_file(&p)
}

/// The mission of a run directory's config (`dir/config.json`): as [`scenario`], else (a
/// relative file named from where the run was started) as [`Scenario::load`] reads it from
/// the current directory.
pub fn run_dir_scenario(cfg: &TrainConfig, dir: &Path) -> Result<Scenario, ScenarioError> {
    scenario(cfg, &dir.join("config.json")).or_else(|_| Scenario::load(&cfg.scenario))
}

/// The rollout model a config trains with (`rollout_model`: kinematic, dynamic, else the
/// full mission of [`scenario`]).
pub fn rollouts(cfg: &TrainConfig, config_path: &Path) -> Result<Box<dyn Rollouts>, ModelError> {
    Ok(match cfg.rollout_model.as_str() {
        "kinematic" => Box::new(KinematicRollouts::default()),
        "dynamic" => Box::new(DynamicRollouts::default()),
        _ => Box::new(MissionRollouts::new(scenario(cfg, config_path)?)),
    })
}

/// FollowCOM in the model of a config (`config_path` resolves its scenario); `None` for the
/// kinematic model, which has no FollowCOM.
pub fn follow_com(
    cfg: &TrainConfig,
    config_path: &Path,
) -> Result<Option<Box<dyn Rollouts>>, ModelError> {
    Ok(match cfg.rollout_model.as_str() {
        "kinematic" => None,
        "dynamic" => {
            Some(Box::new(DynamicRollouts { baseline: true, ..DynamicRollouts::default() }))
        }
        _ => {
            let mut m = MissionRollouts::new(scenario(cfg, config_path)?);
            m.baseline = true;
            Some(Box::new(m))
        }
    })
}

/// The run directory `dir`'s own rollout model running FollowCOM, so that the baseline curve
/// and the training curve measure the same thing; the mission and dynamic models only.
pub fn run_dir_follow_com(cfg: &TrainConfig, dir: &Path) -> Result<Box<dyn Rollouts>, ModelError> {
    Ok(match cfg.rollout_model.as_str() {
        "mission" => {
            let mut m = MissionRollouts::new(run_dir_scenario(cfg, dir)?);
            m.baseline = true;
            Box::new(m)
        }
        "dynamic" => Box::new(DynamicRollouts { baseline: true, ..DynamicRollouts::default() }),
        other => return Err(ModelError::NoBaseline { model: other.to_string() }),
    })
}
