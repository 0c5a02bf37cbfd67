//! Which primary behavior the rescue vehicles run, and the behavior registry per vehicle.

use std::path::PathBuf;
use std::sync::Arc;

use behaviors::behavior::{parse_flag_bool, Behavior, BehaviorCore, HelmContext, ParamError};
use behaviors::bhv::nn::{parse_reading, sensor_objective, KIND as NN_KIND};
use behaviors::follow_com::{NeuralPolicy, SensorLayout};
use behaviors::geom::angle360;
use behaviors::{Network, Registry};
use ivp_functions::IvPFunction;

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
    /// team). BHV_Neural_Network is then built as [`InMemoryNeuralNetwork`].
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
            let net = nets.get(index).cloned().ok_or_else(|| {
                RunError::Scenario(format!(
                    "{} networks for {} rescue vehicles",
                    nets.len(),
                    sc.rescue_vehicles
                ))
            })?;
            reg.register(NN_KIND, move |core| {
                Box::new(InMemoryNeuralNetwork::new(core, Arc::clone(&net)))
            });
        }
    }
    Ok(reg)
}

/// BHV_Neural_Network with its network given in memory instead of read from
/// `csv_directory` (which is accepted and ignored). Everything else, parameters, sensor
/// parsing, the forward pass and the objective, is the authors' behavior
/// (`behaviors::bhv::nn`), so a file and the same network in memory steer identically.
pub struct InMemoryNeuralNetwork {
    core: BehaviorCore,
    network: Arc<Network>,
    layout: SensorLayout,
    policy: Option<NeuralPolicy>,
    load_error: Option<String>,
}

impl InMemoryNeuralNetwork {
    /// A behavior around `core` steering with `network`.
    pub fn new(mut core: BehaviorCore, network: Arc<Network>) -> Self {
        let _ = core.set_name("defaultname");
        if let Some(d) = core.domain.sub_domain(&["course", "speed"]) {
            core.domain = d;
        }
        core.add_info_vars("NAV_HEADING", false);
        core.add_info_vars("SECTOR_SENSOR_READING", false);
        InMemoryNeuralNetwork {
            core,
            network,
            layout: SensorLayout { swimmer_sectors: 0, vehicle_sectors: 0, sense_vehicles: false },
            policy: None,
            load_error: None,
        }
    }
}

fn sectors(param: &str, value: &str) -> Result<usize, ParamError> {
    match value.trim().parse::<f64>() {
        Ok(v) if (0.0..=1.0e6).contains(&v) => Ok(v.trunc() as usize),
        _ => Err(ParamError::bad(param, value, "must be a non-negative sector count")),
    }
}

impl Behavior for InMemoryNeuralNetwork {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        match param {
            "csv_directory" => {}
            "swimmer_sectors" => self.layout.swimmer_sectors = sectors(param, value)?,
            "vehicle_sectors" => self.layout.vehicle_sectors = sectors(param, value)?,
            "sense_vehicles" => {
                self.layout.sense_vehicles =
                    parse_flag_bool(param, self.layout.sense_vehicles, value)?
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn check_config(&self) -> Result<(), String> {
        if self.core.domain.sub_domain(&["course", "speed"]).is_none() {
            return Err(format!("{NN_KIND} needs a helm domain with course and speed"));
        }
        Ok(())
    }

    fn on_set_param_complete(&mut self, _ctx: &HelmContext<'_>) {
        match NeuralPolicy::new((*self.network).clone(), self.layout) {
            Ok(p) => self.policy = Some(p),
            Err(e) => {
                tracing::warn!(error = %e, "in-memory network does not fit the sensor layout");
                self.core.post_warning(&format!("Neural Network failed to initialize. {e}"));
                self.load_error = Some(e.to_string());
            }
        }
    }

    fn init_error(&self) -> Option<String> {
        self.load_error
            .as_ref()
            .map(|e| format!("{NN_KIND} {}: in-memory network: {e}", self.core.name()))
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        let s = self.core.buffer_string(ctx.info, "SECTOR_SENSOR_READING")?;
        let readings = parse_reading(&s).ok()?;
        if readings.len() != self.layout.expected_size() {
            self.core.post_warning("Sensor reading size mismatch.");
            return None;
        }
        let heading = self.core.buffer_double(ctx.info, "NAV_HEADING")?;
        let policy = self.policy.as_ref()?;
        let d = match policy.decide(&readings, heading) {
            Ok(d) => d,
            Err(e) => {
                self.core.post_warning(&e.to_string());
                return None;
            }
        };
        let course = angle360(d.delta_heading + heading);
        match sensor_objective(&self.core.domain, course, d.speed, self.core.pwt()) {
            Ok(f) => Some(f),
            Err(e) => {
                self.core.post_warning(&format!("ZAIC problems {e}"));
                None
            }
        }
    }
}
