//! Which primary behavior the rescue vehicles run, and the behavior registry per vehicle.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use behaviors::bhv::nn::{NeuralNetworkBhv, KIND as NN_KIND};
use behaviors::{Network, Registry};

use super::scenario::{Scenario, ScenarioError};
use super::RunError;

/// A team of networks that does not fit a scenario, found before any mission starts.
#[derive(Debug, thiserror::Error)]
pub enum NetworkCheckError {
    /// The networks directory is not a directory.
    #[error("networks {dir}: not a directory")]
    NotADirectory {
        /// The directory.
        dir: String,
    },
    /// A vehicle's network file cannot be read (the file error keeps its line).
    #[error("network of abe{vehicle}: {path}")]
    Load {
        /// The vehicle's number (1-based).
        vehicle: usize,
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: behaviors::NetworkFileError,
    },
    /// A network takes another number of inputs than the scenario's sensor gives (issue 18
    /// finding 19: such missions used to start with vehicles that never moved).
    #[error("{at}: the scenario's sensor gives {sensor}, but {name} expects {inputs} inputs (structure {structure:?})")]
    Fit {
        /// Where the scenario sets its sensor (`FILE:LINE:COL` of `swimmer_sectors`), else
        /// the scenario as given.
        at: String,
        /// What the sensor gives.
        sensor: String,
        /// The network (its file, or "built-in network of abe<k>").
        name: String,
        /// Its inputs.
        inputs: usize,
        /// Its layer sizes.
        structure: Vec<usize>,
    },
}

/// Every rescue vehicle's network file in `dir` exists, parses and fits the sensor of `sc`
/// (`spec`: the scenario as given, for the error's location); the behavior checks the fit
/// again when it is built.
pub fn check_network_dir(dir: &Path, sc: &Scenario, spec: &str) -> Result<(), NetworkCheckError> {
    if !dir.is_dir() {
        return Err(NetworkCheckError::NotADirectory { dir: dir.display().to_string() });
    }
    for k in 1..=sc.rescue_vehicles {
        let f = dir.join(format!("neural_network_abe{k}.csv"));
        let net = Network::load(&f).map_err(|source| NetworkCheckError::Load {
            vehicle: k,
            path: f.display().to_string(),
            source,
        })?;
        check_network_fit(&net, &f.display().to_string(), sc, spec)?;
    }
    Ok(())
}

/// The network `name` takes as many inputs as the sensor of `sc` (`spec`: the scenario as
/// given) gives.
pub fn check_network_fit(
    net: &Network,
    name: &str,
    sc: &Scenario,
    spec: &str,
) -> Result<(), NetworkCheckError> {
    if net.input_size() == sc.sensor_inputs() {
        return Ok(());
    }
    let at = Scenario::key_location(Path::new(spec), "swimmer_sectors")
        .unwrap_or_else(|| spec.to_string());
    Err(NetworkCheckError::Fit {
        at,
        sensor: sc.describe_sensor_inputs(),
        name: name.to_string(),
        inputs: net.input_size(),
        structure: net.structure().to_vec(),
    })
}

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

    /// Every network of the policy fits the sensor of `sc` ([`check_network_dir`],
    /// [`check_network_fit`]); the baseline has none.
    pub fn check_networks(&self, sc: &Scenario, spec: &str) -> Result<(), NetworkCheckError> {
        match self {
            Policy::NetworkDir(dir) => check_network_dir(dir, sc, spec),
            Policy::Networks(team) => {
                for (k, net) in team.iter().enumerate() {
                    let name = format!("built-in network of abe{}", k + 1);
                    check_network_fit(net, &name, sc, spec)?;
                }
                Ok(())
            }
            Policy::Baseline => Ok(()),
        }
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

#[cfg(test)]
mod check_tests {
    use super::*;

    #[test]
    fn issue_17_network_checks_are_typed_with_the_runs_texts() {
        let sc = Scenario::builtin("paper-4v-adv1").expect("built-in");
        let e = check_network_dir(Path::new("/nonexistent/nets"), &sc, "paper-4v-adv1")
            .expect_err("no directory");
        assert_eq!(e.to_string(), "networks /nonexistent/nets: not a directory");
        let d = std::env::temp_dir().join(format!("policy-nets-{}", std::process::id()));
        std::fs::create_dir_all(&d).expect("mkdir");
        let e = check_network_dir(&d, &sc, "paper-4v-adv1").expect_err("no files");
        let f = d.join("neural_network_abe1.csv");
        assert_eq!(e.to_string(), format!("network of abe1: {}", f.display()));
        assert!(matches!(e, NetworkCheckError::Load { vehicle: 1, .. }), "{e:?}");
        // The scenario's own team fits it.
        let team = Policy::from_scenario(&sc).expect("nets").expect("a team");
        team.check_networks(&sc, "paper-4v-adv1").expect("fits");
        let _ = std::fs::remove_dir_all(&d);
    }
}
