//! Which primary behavior the rescue vehicles run, and the behavior registry per vehicle.

use std::path::PathBuf;
use std::sync::Arc;

use behaviors::bhv::nn::{NeuralNetworkBhv, KIND as NN_KIND};
use behaviors::{Network, Registry};

use super::scenario::{Scenario, ScenarioError};
use super::RunError;

/// The rescue vehicles' primary behavior.
#[derive(Debug, Clone)]
pub enum Policy {
    /// BHV_FollowCOM at 1 m/s (the paper's baseline).
    Baseline,
    /// BHV_Neural_Network reading `DIR/neural_network_<vname>.csv` (the authors' files,
    /// loaded by the behavior itself as in the MOOS mission).
    NetworkDir(PathBuf),
    /// One network per rescue vehicle in index order (`abe1` first), in memory (a trainer's
    /// team). BHV_Neural_Network is then built with the network in memory
    /// ([`NeuralNetworkBhv::with_network`]).
    Networks(Vec<Arc<Network>>),
}

impl Policy {
    /// The `PRIMARY_BEHAVIOR` macro of the rescue template.
    pub fn primary_behavior(&self) -> &'static str {
        match self {
            Policy::Baseline => "FollowCOM",
            Policy::NetworkDir(_) | Policy::Networks(_) => "NeuralNetwork",
        }
    }

    /// The `NET_FILE` macro for vehicle `name`: an absolute path (a relative directory is
    /// taken as given on the command line, relative to the working directory), so the
    /// template's behavior does not resolve it again (`mission_files::paths`).
    pub fn net_file(&self, name: &str) -> String {
        match self {
            Policy::NetworkDir(d) => {
                let f = d.join(format!("neural_network_{name}.csv"));
                mission_files::paths::resolve_arg(&f).display().to_string()
            }
            Policy::Baseline | Policy::Networks(_) => format!("in-memory:{name}"),
        }
    }

    /// The networks a scenario names with `nets =`: a built-in scenario's embedded team, or
    /// the directory on disk; `None` when it names none.
    pub fn from_scenario(sc: &Scenario) -> Result<Option<Policy>, ScenarioError> {
        Ok(match (sc.embedded_team()?, &sc.nets) {
            (Some(team), _) => Some(Policy::Networks(team.into_iter().map(Arc::new).collect())),
            (None, Some(dir)) => Some(Policy::NetworkDir(dir.clone())),
            (None, None) => None,
        })
    }

    /// `baseline` or `coevolved` (cli.md).
    pub fn label(&self) -> &'static str {
        match self {
            Policy::Baseline => "baseline",
            Policy::NetworkDir(_) | Policy::Networks(_) => "coevolved",
        }
    }
}

/// The registry vehicle `index` builds its behaviors with.
pub(crate) fn registry_for(
    policy: &Policy,
    index: usize,
    sc: &Scenario,
) -> Result<Registry, RunError> {
    let mut reg = Registry::new();
    behaviors::bhv::register_standard_in(&mut reg, sc.base_dir.clone());
    if let Policy::Networks(nets) = policy {
        if index < sc.rescue_vehicles {
            let net = nets.get(index).cloned().ok_or(RunError::Networks {
                networks: nets.len(),
                rescue_vehicles: sc.rescue_vehicles,
            })?;
            reg.register(NN_KIND, move |core| {
                Box::new(NeuralNetworkBhv::with_network(core, Arc::clone(&net)))
            });
        }
    }
    Ok(reg)
}
