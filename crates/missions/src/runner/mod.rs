//! The in-process mission runner: whole rescue missions without sockets or threads.
//!
//! One mission = N vehicle communities (our sans-IO helm [`behaviors::Helm`] built from the
//! scenario's `.bhv` templates through nsplug and [`behaviors::BehaviorSet::build`], exactly
//! as `mmocic helm` builds it; pSectorSense; uSimMarineV22 with its PID, optionally the CBF
//! filter; pNodeReporter; pContactMgrV20 so that one BHV_AvdColregsV22 is spawned per
//! contact) and the shoreside (uFldNodeComms, uFldCollisionDetect, uFldRescueMgr with a seeded
//! RNG, pMissionMonitor), stepped in MOOS-time order on a fixed schedule (see `world`).
//! A mission ends when every swimmer is rescued, every vehicle is out of bounds, or at the
//! scenario's time limit.
//!
//! ```ignore
//! use missions::runner::{run_mission, Policy, Scenario};
//! let sc = Scenario::builtin("train-pav90")?;
//! // A trainer's team: one network per rescue vehicle, in memory.
//! let policy = Policy::Networks(team.iter().cloned().map(std::sync::Arc::new).collect());
//! let r = run_mission(&sc, &policy, seed)?;
//! // mmocic.md §9, the trainer's fitness: G and D_k with each vehicle's positions removed.
//! let f = r.fitness(Scoring { time_bonus: false, max_time: 300.0 }, true);
//! ```
//!
//! * Deterministic: everything random (swimmers, rescue rolls, comms drops, disruptive tours)
//!   comes from ChaCha8 streams of `seed`; no clocks, no threads, no hash-order iteration.
//!   [`run_missions`] runs seeds in parallel with rayon and returns them in seed order, so the
//!   result is the same for any thread count.
//! * Cheap: a [`Scenario`] is plain data (`Clone + Send + Sync`); [`Policy`] shares networks
//!   through `Arc`. Everything else is built inside [`run_mission`].
//! * Trajectories: every rescue vehicle's node-report positions (4 Hz, what the authors'
//!   trainer logs and scores), with [`MissionResult::fitness`] scoring G and D_k through
//!   [`crate::fitness`], the same code the trainer scores its rollouts with.
//! * Metrics (cli.md `mmocic run`): swimmers rescued (uFldRescueMgr's rule), time to rescue
//!   all, total distance of the rescue vehicles, close encounters (< 8 m) and near misses
//!   (< 4 m) counted by the uFldCollisionDetect monitor on node reports (its *near_miss* and
//!   *collision* ranks, sim.md §6), rescue vehicles ever out of bounds (outside the region
//!   buffered by `evaluation_area_offset`, pMissionMonitor's test), and the minimum true
//!   separation of any two vehicles. The continuous encounter counts are reported alongside.
//!   Deviation: no MOOS app computes distance, time to rescue all or out-of-bounds counts
//!   (mmocic.md §8.6); these definitions are ours.
//! * Disruptive agents (`adv<k>`): the paper's "random points" drivers, which are not in the
//!   authors' code (mmocic.md §7.2): a BHV_Waypoint tour through `disruptive_waypoints`
//!   points drawn uniformly in the region from the seed, plus the rescue vehicles' COLREGs and
//!   op-region behaviors; no sensor, no rescue requests.

mod policy;
pub mod record;
pub mod report;
pub mod scenario;
pub(crate) mod world;

use crate::fitness::{rollout_fitness, RolloutFitness, Sample, Scoring, Trajectories};
use std::path::PathBuf;

use rayon::prelude::*;
use thiserror::Error;

pub use policy::{check_network_dir, check_network_fit, NetworkCheckError, Policy};
pub use scenario::{Scenario, ScenarioError, BUILTIN_NAMES};

pub use crate::termination::TerminationCause;

/// Why a mission could not be run.
#[derive(Debug, Error)]
pub enum RunError {
    /// The policy gives a different number of networks than there are rescue vehicles.
    #[error("scenario: {networks} networks for {rescue_vehicles} rescue vehicles")]
    Networks {
        /// Networks given.
        networks: usize,
        /// Rescue vehicles of the scenario.
        rescue_vehicles: usize,
    },
    /// The CBF safety filter refused its configuration or an input.
    #[error("scenario: cbf: {0}")]
    Cbf(#[from] crate::cbf::CbfError),
    /// The sector sensor refused its configuration.
    #[error("scenario: sensor: {0}")]
    Sensor(#[from] behaviors::sensor::SensorError),
    /// The runner's own pHelmIvP block is missing (a bug of the runner).
    #[error("behaviors: internal helm block missing")]
    HelmBlock,
    /// The helm configuration has a warning (with its location in the helm block).
    #[error("behaviors: helm configuration: {0}")]
    HelmConfig(behaviors::helm::ConfigWarning),
    /// A vehicle's behavior set does not build.
    #[error("behaviors: {vehicle}: {source}")]
    BehaviorSet {
        /// The vehicle.
        vehicle: String,
        /// Why (boxed: a build error is large and rare).
        source: Box<behaviors::helm::BuildError>,
    },
    /// A behavior of a vehicle could not initialize (a missing network, one that does not fit
    /// the sensor).
    #[error("behaviors: {vehicle}: {message}")]
    BehaviorInit {
        /// The vehicle.
        vehicle: String,
        /// The behavior's init error.
        message: String,
    },
    /// A behavior (or the helm's) file does not parse; the error keeps its `FILE:LINE:COL`.
    #[error("behaviors: {0}")]
    BehaviorFile(#[from] mission_files::ParseError),
    /// A behavior template does not expand (nsplug, with its location).
    #[error("behaviors: {file}: nsplug: {source}")]
    Nsplug {
        /// The template's name.
        file: String,
        /// Why.
        source: mission_files::nsplug::NsplugError,
    },
    /// The mission's swim file does not parse.
    #[error("scenario: {0}")]
    SwimFile(#[from] crate::swim_file::SwimFileError),
    /// The region gives too few swimmers or waypoints.
    #[error("scenario: {what}: {source}")]
    Sample {
        /// `swimmers` or `<vehicle> waypoints`.
        what: String,
        /// The sampler's error.
        source: behaviors::polygon::SampleError,
    },
    /// A network could not be loaded.
    #[error("network {path}: {reason}")]
    Network {
        /// File.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// uFldNodeComms refused a message another model produced (a bug, reported not hidden).
    #[error("model: {0}")]
    Comms(#[from] crate::comms::CommsError),
    /// The collision detector refused a node report.
    #[error("model: {0}")]
    Collision(#[from] crate::collision::CollisionReportError),
    /// The rescue manager refused a node report or a rescue request.
    #[error("model: {0}")]
    Rescue(#[from] crate::rescue::RescueMailError),
    /// A contact manager refused a node report.
    #[error("model: {0}")]
    ContactMgr(#[from] crate::contact_mgr::ContactMgrError),
    /// A vehicle's contact manager refused its helm's `BCM_ALERT_REQUEST`.
    #[error("model: {vehicle}: BCM_ALERT_REQUEST: {source}")]
    AlertRequest {
        /// The vehicle.
        vehicle: String,
        /// Why.
        source: crate::contact_mgr::ContactMgrError,
    },
    /// The sector sensor refused a swimmer message.
    #[error("model: {0}")]
    SenseMessage(#[from] behaviors::sensor::SenseMessageError),
}

/// The result of the mission runner.
pub type Result<T, E = RunError> = std::result::Result<T, E>;

/// One vehicle's recorded path: `(time, x, y)` at every node report.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Vehicle name.
    pub name: String,
    /// A rescue vehicle (else a disruptive agent).
    pub rescue: bool,
    /// `(t, x, y)` samples.
    pub points: Vec<(f64, f64, f64)>,
}

/// Per-vehicle figures.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleResult {
    /// Name.
    pub name: String,
    /// Rescue vehicle (else disruptive).
    pub rescue: bool,
    /// Distance travelled (m, true simulator path).
    pub distance: f64,
    /// Ever outside the buffered region.
    pub out_of_bounds: bool,
    /// Rescues credited by the rescue manager.
    pub rescues: u32,
}

/// The outcome of one mission.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionResult {
    /// The mission seed.
    pub seed: u64,
    /// Swimmer positions.
    pub swimmers: Vec<(f64, f64)>,
    /// Per swimmer (same order): rescued by the end of the mission.
    pub swimmer_rescued: Vec<bool>,
    /// Per swimmer (same order): the vehicle that rescued it (empty if none).
    pub swimmer_rescuer: Vec<String>,
    /// Swimmers rescued (uFldRescueMgr).
    pub rescued: usize,
    /// `(time, swimmer id, finder)` per rescue.
    pub rescue_events: Vec<(f64, String, String)>,
    /// Time of the last rescue if all were rescued.
    pub time_to_rescue_all: Option<f64>,
    /// When the mission ended (s after deployment).
    pub duration: f64,
    /// Why it ended.
    pub cause: TerminationCause,
    /// Total distance of the rescue vehicles (m).
    pub distance: f64,
    /// Close encounters (< 8 m): the collision detector's near-miss events.
    pub close_encounters: u32,
    /// Near misses (< 4 m): the collision detector's collision events.
    pub near_misses: u32,
    /// All encounter events (< 20 m).
    pub encounters: u32,
    /// Time of each close encounter (< 8 m), in order: `close_encounters` entries.
    pub close_encounter_times: Vec<f64>,
    /// Time of each near miss (< 4 m), in order: `near_misses` entries.
    pub near_miss_times: Vec<f64>,
    /// Close encounters by the continuous metric (true positions every simulator step).
    pub continuous_close_encounters: u32,
    /// Near misses by the continuous metric.
    pub continuous_near_misses: u32,
    /// Rescue vehicles that were ever out of bounds.
    pub out_of_bounds: usize,
    /// Smallest true distance between any two vehicles (∞ with one vehicle).
    pub min_separation: f64,
    /// Per-vehicle figures (all vehicles, index order).
    pub vehicles: Vec<VehicleResult>,
    /// Trajectories of the rescue vehicles (and of the disruptive agents when asked).
    pub trajectories: Vec<Trajectory>,
}

impl MissionResult {
    /// The rescue vehicles' recorded positions (rescue-vehicle order), as the fitness of
    /// mmocic.md §9 reads them.
    pub fn fitness_trajectories(&self) -> Trajectories {
        let vehicles = self
            .trajectories
            .iter()
            .filter(|t| t.rescue)
            .map(|t| t.points.iter().map(|&(t, x, y)| Sample { t, x, y }).collect())
            .collect();
        Trajectories { vehicles }
    }

    /// Team fitness G and, with `difference`, the D_k of every rescue vehicle: the trainer's
    /// fitness ([`crate::fitness::rollout_fitness`]) of this mission's recording.
    pub fn fitness(&self, scoring: Scoring, difference: bool) -> RolloutFitness {
        rollout_fitness(&self.fitness_trajectories(), &self.swimmers, scoring, difference)
    }
}

/// Runs one mission of `scenario` with `policy` and `seed`; trajectories of the rescue
/// vehicles only.
pub fn run_mission(
    scenario: &Scenario,
    policy: &Policy,
    seed: u64,
) -> Result<MissionResult, RunError> {
    world::run(scenario, policy, seed, false)
}

/// As [`run_mission`], also recording the disruptive agents' trajectories (for plots).
pub fn run_mission_full(
    scenario: &Scenario,
    policy: &Policy,
    seed: u64,
) -> Result<MissionResult, RunError> {
    world::run(scenario, policy, seed, true)
}

/// As [`run_mission`] (rescue trajectories only), with every helm iteration's postings shown
/// to `observer` as `(vehicle index, MOOS time, postings)`, start-up included, and BHV_IPF
/// postings on when `post_ipfs` (the runner routes them nowhere, so the mission is the same).
/// For pinned digests of whole runs and for benches of the encoder in a mission.
pub fn run_mission_observed(
    scenario: &Scenario,
    policy: &Policy,
    seed: u64,
    post_ipfs: bool,
    observer: &mut dyn FnMut(usize, f64, &[behaviors::helm::Posting]),
) -> Result<MissionResult, RunError> {
    world::run_observed(scenario, policy, seed, false, post_ipfs, Some(observer), None)
}

/// As [`run_mission`], with every posting of every community shown to `recorder` (e.g. an
/// [`record::AlogRecorder`] writing one `.alog` per community); the mission is the same.
pub fn run_mission_recorded(
    scenario: &Scenario,
    policy: &Policy,
    seed: u64,
    full_trajectories: bool,
    recorder: &mut dyn record::MissionRecorder,
) -> Result<MissionResult, RunError> {
    world::run_observed(scenario, policy, seed, full_trajectories, false, None, Some(recorder))
}

/// Runs one mission per seed in parallel (rayon's current pool) and returns the results in
/// the order of `seeds`.
pub fn run_missions(
    scenario: &Scenario,
    policy: &Policy,
    seeds: &[u64],
    full_trajectories: bool,
) -> Vec<Result<MissionResult, RunError>> {
    seeds.par_iter().map(|&s| world::run(scenario, policy, s, full_trajectories)).collect()
}

/// Means over missions of the cli.md metrics (`time_to_rescue_all` averaged over the
/// missions that rescued everyone; `None` if none did).
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Missions.
    pub missions: usize,
    /// Mean swimmers rescued.
    pub rescued: f64,
    /// Mean swimmers.
    pub swimmers: f64,
    /// Mean time to rescue all (over the missions that did).
    pub time_to_rescue_all: Option<f64>,
    /// Mean total distance.
    pub distance: f64,
    /// Mean close encounters.
    pub close_encounters: f64,
    /// Mean near misses.
    pub near_misses: f64,
    /// Mean vehicles out of bounds.
    pub out_of_bounds: f64,
    /// Mean minimum separation.
    pub min_separation: f64,
}

impl Summary {
    /// Averages `results`.
    pub fn of(results: &[MissionResult]) -> Summary {
        let n = results.len().max(1) as f64;
        let mean = |f: &dyn Fn(&MissionResult) -> f64| results.iter().map(f).sum::<f64>() / n;
        let done: Vec<f64> = results.iter().filter_map(|r| r.time_to_rescue_all).collect();
        Summary {
            missions: results.len(),
            rescued: mean(&|r| r.rescued as f64),
            swimmers: mean(&|r| r.swimmers.len() as f64),
            time_to_rescue_all: (!done.is_empty())
                .then(|| done.iter().sum::<f64>() / done.len() as f64),
            distance: mean(&|r| r.distance),
            close_encounters: mean(&|r| f64::from(r.close_encounters)),
            near_misses: mean(&|r| f64::from(r.near_misses)),
            out_of_bounds: mean(&|r| r.out_of_bounds as f64),
            min_separation: mean(&|r| r.min_separation),
        }
    }
}
