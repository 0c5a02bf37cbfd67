//! Trainer configuration: the authors' YAML keys (`coevolve.py` /
//! `simple_evo.py`, mmocic.md §10.1) plus ours.
//!
//! The authors' files use **flat keys containing dots**
//! (`swimmer_spawner.random.num`), not nested maps; values may be maps or
//! lists (poses, points). Every key is checked: an unknown key or a value of
//! the wrong type is an error naming the key.
//!
//! Defaults are the code defaults of `coevolve.py` (not the example file's
//! values), so a key left out means what it meant to the authors.
//!
//! Keys that only concern the MOOS/Apptainer pipeline (`moos_timewarp`,
//! timeouts, `trim_logs`) are accepted and validated but have no effect on
//! in-process rollouts.

use behaviors::Polygon;
use serde::{Deserialize, Serialize};
use serde_yaml::Value;
use std::path::Path;
use thiserror::Error;

/// The authors' default swim polygon (pav90, the training region).
pub const PAV90: &str = "pts={60,10:-75.5402,-54.2561:-36.9866,-135.58:98.5536,-71.3241}";

/// A configuration problem, naming the key.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config {file}")]
    Io {
        /// File name.
        file: String,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// Not YAML, or not a mapping at the top.
    #[error("config {file}: {reason}")]
    Syntax {
        /// File name.
        file: String,
        /// Why.
        reason: String,
    },
    /// A key's problem at its place in the file (`FILE:LINE:COL: ...`).
    #[error("{at}: {inner}")]
    At {
        /// `FILE:LINE:COL` of the key.
        at: String,
        /// The problem.
        inner: Box<ConfigError>,
    },
    /// A key the trainer does not know.
    #[error("unknown config key '{key}'")]
    UnknownKey {
        /// The key.
        key: String,
    },
    /// A value of the wrong type or out of range.
    #[error("config key '{key}': {reason}")]
    BadValue {
        /// The key.
        key: String,
        /// Why.
        reason: String,
    },
}

/// Most individuals per population (`population_size`).
pub const MAX_POPULATION_SIZE: usize = 100_000;
/// Most rollouts per team and generation (`num_rollouts_per_team`).
pub const MAX_ROLLOUTS_PER_TEAM: usize = 100_000;
/// Most neurons in one layer of `neural_network_structure`.
pub const MAX_LAYER_WIDTH: usize = 100_000;
/// Most layers in `neural_network_structure`.
pub const MAX_LAYERS: usize = 1_000;
/// Most weights of one network (the genome length).
pub const MAX_GENOME_LEN: usize = 10_000_000;
/// Most weights held by all populations together (team size x population x genome length;
/// 2^27 doubles = 1 GiB per copy of the populations).
pub const MAX_POPULATION_WEIGHTS: usize = 1 << 27;
/// Most fitness cells per generation (population x rollouts x (team size + 1)): the columns
/// of a `fitness.csv` row and the rollout results held in memory.
pub const MAX_GENERATION_CELLS: usize = 1 << 22;
/// Most trials (`num_trials`).
pub const MAX_TRIALS: usize = 1_000_000;
/// Most generations per trial.
pub const MAX_GENERATIONS: usize = 10_000_000;
/// Most worker threads (`num_processes`, `num_threads`).
pub const MAX_THREADS: usize = 1024;

fn bad(key: &str, reason: impl Into<String>) -> ConfigError {
    ConfigError::BadValue { key: key.to_string(), reason: reason.into() }
}

/// A vehicle start pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// x (m, east).
    pub x: f64,
    /// y (m, north).
    pub y: f64,
    /// Compass heading (deg).
    pub heading: f64,
}

/// How swimmers are placed for each rollout (`swimmer_spawner`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SwimmerSpawner {
    /// The same points every rollout.
    Fixed(Vec<(f64, f64)>),
    /// Rollout r uses set `r mod n`.
    Rotate(Vec<Vec<(f64, f64)>>),
    /// `num` points uniform in a polygon (rejection sampling from its
    /// bounding box), drawn from the rollout seed.
    Uniform {
        /// Number of swimmers.
        num: usize,
        /// Polygon spec `pts={x,y:...}`.
        polygon: String,
    },
    /// `num` points uniform in a disc, drawn from the rollout seed.
    Circle {
        /// Number of swimmers.
        num: usize,
        /// Centre.
        center: (f64, f64),
        /// Radius (m).
        radius: f64,
    },
}

/// Which fitness drives the individual selection (`rewards`, `rewards.same`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Shaping {
    /// Every shaped fitness equals G (`rewards.same: Global`, the code default).
    Global,
    /// Difference rewards D_k = G(T) − G(T_−k) (`rewards.same: difference`).
    Difference,
}

/// The complete, resolved trainer configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Resume from the newest checkpoint when one exists (`load_checkpoint`).
    pub load_checkpoint: bool,
    /// Keep only the newest checkpoint (`delete_previous_checkpoint`).
    pub delete_previous_checkpoint: bool,
    /// Worker threads for rollouts (`num_processes`; 1 when
    /// `use_multiprocessing: false`). Results do not depend on it.
    pub threads: usize,
    /// Independent trials (`num_trials`).
    pub num_trials: usize,
    /// Generations after generation 0 (`num_generations`).
    pub num_generations: usize,
    /// Base seed (`config_seed`).
    pub config_seed: u64,
    /// Add the trial id to the seeds (`increment_seed_every_trial`).
    pub increment_seed_every_trial: bool,
    /// Sensor observation radius (m) (`rescue_observation_radius`).
    pub observation_radius: f64,
    /// Swimmer sectors (`num_swimmer_sectors`).
    pub num_swimmer_sectors: usize,
    /// Whether the network also sees vehicles (`sense_vehicles`).
    pub sense_vehicles: bool,
    /// Vehicle sectors (`num_vehicle_sectors`).
    pub num_vehicle_sectors: usize,
    /// Layer sizes, the input size resolved (`neural_network_structure`).
    pub structure: Vec<usize>,
    /// Output bounds (`neural_network_action_bounds`).
    pub action_bounds: Vec<[f64; 2]>,
    /// Individuals per population (`population_size`).
    pub population_size: usize,
    /// Rollouts per team and generation (`num_rollouts_per_team`).
    pub rollouts_per_team: usize,
    /// Teams copied unmutated (`n_team_elites`).
    pub n_team_elites: usize,
    /// Individuals copied unmutated per population (`n_individual_elites`).
    pub n_individual_elites: usize,
    /// Team tournaments (`n_tourn_teams`).
    pub n_tourn_teams: usize,
    /// Individual tournament size (`tournament_size`).
    pub tournament_size: usize,
    /// Per-gene mutation probability (`mut_indpb`).
    pub mut_indpb: f64,
    /// Mutation standard deviation (`mut_std`).
    pub mut_std: f64,
    /// Swimmer placement.
    pub swimmers: SwimmerSpawner,
    /// One start pose per vehicle: the team size.
    pub vehicle_poses: Vec<Pose>,
    /// Mission duration cap (s) (`max_db_uptime`).
    pub max_db_uptime: f64,
    /// Shaped fitness.
    pub shaping: Shaping,
    /// Ours: COLREGs behaviors active during training rollouts
    /// (`colregs`, default true as the authors ran).
    pub colregs: bool,
    /// Ours: time bonus `(T − t_all)/T` added to G when every swimmer is
    /// captured at `t_all < T` (`time_bonus`, default false).
    pub time_bonus: bool,
    /// Ours: rollout model (`rollout_model`): `mission` (the in-process
    /// mission runner), `dynamic` (the mission's vehicle dynamics driven by
    /// the networks without a helm, [`crate::dynamic`]) or `kinematic` (the
    /// simplified point-mass model of [`crate::kinematic`]).
    pub rollout_model: String,
    /// Ours: the mission of the `mission` model (`scenario`): a built-in name
    /// (`train-pav90`, the authors' training mission) or a scenario file.
    pub scenario: String,
    /// Ours: warm start (`seed_networks`): a directory of
    /// `neural_network_abe<k>.csv` (one per vehicle, in the authors' format).
    /// Generation 0's population k then holds vehicle k's network unmutated
    /// plus mutated copies of it (`mut_indpb`, `mut_std`) instead of U(−1, 1)
    /// genomes. A relative path is resolved against the config file's directory.
    pub seed_networks: Option<String>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            load_checkpoint: true,
            delete_previous_checkpoint: false,
            threads: 5,
            num_trials: 1,
            num_generations: 100,
            config_seed: 0,
            increment_seed_every_trial: true,
            observation_radius: 100.0,
            num_swimmer_sectors: 8,
            sense_vehicles: false,
            num_vehicle_sectors: 8,
            structure: vec![8, 10, 5, 2],
            action_bounds: vec![[0.0, 1.0], [-180.0, 180.0]],
            population_size: 50,
            rollouts_per_team: 2,
            n_team_elites: 3,
            n_individual_elites: 3,
            n_tourn_teams: 10,
            tournament_size: 3,
            mut_indpb: 0.2,
            mut_std: 1.0,
            swimmers: SwimmerSpawner::Fixed(vec![(12.0, -60.0)]),
            vehicle_poses: vec![Pose { x: 13.0, y: -20.0, heading: 181.0 }],
            max_db_uptime: 120.0,
            shaping: Shaping::Global,
            colregs: true,
            time_bonus: false,
            rollout_model: "mission".to_string(),
            scenario: "train-pav90".to_string(),
            seed_networks: None,
        }
    }
}

fn as_bool(key: &str, v: &Value) -> Result<bool, ConfigError> {
    v.as_bool().ok_or_else(|| bad(key, format!("expected true or false, got {}", show(v))))
}

fn as_f64(key: &str, v: &Value) -> Result<f64, ConfigError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(bad(key, format!("expected a finite number, got {}", show(v)))),
    }
}

fn as_usize(key: &str, v: &Value) -> Result<usize, ConfigError> {
    v.as_u64()
        .and_then(|x| usize::try_from(x).ok())
        .ok_or_else(|| bad(key, format!("expected a non-negative integer, got {}", show(v))))
}

fn as_str<'a>(key: &str, v: &'a Value) -> Result<&'a str, ConfigError> {
    v.as_str().ok_or_else(|| bad(key, format!("expected a string, got {}", show(v))))
}

fn show(v: &Value) -> String {
    serde_yaml::to_string(v).map(|s| s.trim().replace('\n', " ")).unwrap_or_default()
}

fn point(key: &str, v: &Value) -> Result<(f64, f64), ConfigError> {
    let m = v
        .as_mapping()
        .ok_or_else(|| bad(key, format!("expected a point {{x: .., y: ..}}, got {}", show(v))))?;
    let (mut x, mut y) = (None, None);
    for (k, val) in m {
        match k.as_str() {
            Some("x") => x = Some(as_f64(&format!("{key}.x"), val)?),
            Some("y") => y = Some(as_f64(&format!("{key}.y"), val)?),
            _ => return Err(bad(key, format!("unknown point field {}", show(k)))),
        }
    }
    match (x, y) {
        (Some(x), Some(y)) => Ok((x, y)),
        _ => Err(bad(key, "a point needs both x and y")),
    }
}

fn points(key: &str, v: &Value) -> Result<Vec<(f64, f64)>, ConfigError> {
    let s = v.as_sequence().ok_or_else(|| bad(key, "expected a list of points"))?;
    s.iter().map(|p| point(key, p)).collect()
}

fn pose(key: &str, v: &Value) -> Result<Pose, ConfigError> {
    let m = v.as_mapping().ok_or_else(|| {
        bad(key, format!("expected a pose {{x: .., y: .., heading: ..}}, got {}", show(v)))
    })?;
    let (mut x, mut y, mut h) = (None, None, None);
    for (k, val) in m {
        match k.as_str() {
            Some("x") => x = Some(as_f64(&format!("{key}.x"), val)?),
            Some("y") => y = Some(as_f64(&format!("{key}.y"), val)?),
            Some("heading") => h = Some(as_f64(&format!("{key}.heading"), val)?),
            _ => return Err(bad(key, format!("unknown pose field {}", show(k)))),
        }
    }
    match (x, y, h) {
        (Some(x), Some(y), Some(heading)) => Ok(Pose { x, y, heading }),
        _ => Err(bad(key, "a pose needs x, y and heading")),
    }
}

fn timeout(key: &str, v: &Value) -> Result<(), ConfigError> {
    if v.as_str() == Some("auto") {
        return Ok(());
    }
    match v.as_f64() {
        Some(x) if x > 0.0 => Ok(()),
        _ => Err(bad(
            key,
            format!("expected a positive number of seconds or 'auto', got {}", show(v)),
        )),
    }
}

impl TrainConfig {
    /// Reads and resolves a YAML config file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let p = path.as_ref();
        let file = p.display().to_string();
        let text = std::fs::read_to_string(p)
            .map_err(|source| ConfigError::Io { file: file.clone(), source })?;
        let mut c = Self::parse(&text, &file)?;
        if let Some(dir) = c.seed_networks.as_mut() {
            let d = Path::new(dir.as_str());
            if d.is_relative() {
                *dir = p.parent().unwrap_or(Path::new(".")).join(d).display().to_string();
            }
        }
        Ok(c)
    }

    /// Parses YAML text; `file` names it in errors, which carry the key's `FILE:LINE:COL`.
    pub fn parse(text: &str, file: &str) -> Result<Self, ConfigError> {
        Self::parse_unlocated(text, file).map_err(|e| {
            let key = match &e {
                ConfigError::UnknownKey { key } | ConfigError::BadValue { key, .. } => key.clone(),
                _ => return e,
            };
            // The first top-level line that starts with the key (`key:`).
            let found = text.lines().enumerate().find_map(|(i, l)| {
                let rest = l.strip_prefix(key.as_str())?;
                rest.trim_start().starts_with(':').then_some(i + 1)
            });
            match found {
                Some(line) => {
                    ConfigError::At { at: format!("{file}:{line}:1"), inner: Box::new(e) }
                }
                None => e,
            }
        })
    }

    fn parse_unlocated(text: &str, file: &str) -> Result<Self, ConfigError> {
        let doc: Value = serde_yaml::from_str(text)
            .map_err(|e| ConfigError::Syntax { file: file.to_string(), reason: e.to_string() })?;
        let map = match doc {
            Value::Mapping(m) => m,
            // Deviation: coevolve.py would crash on an empty file (a None config); an empty
            // (or comments-only) file is refused here rather than run with every default.
            Value::Null => {
                return Err(ConfigError::Syntax {
                    file: file.to_string(),
                    reason: "the config is empty (no keys); give at least one key, e.g. \
                             `population_size: 50`"
                        .into(),
                })
            }
            _ => {
                return Err(ConfigError::Syntax {
                    file: file.to_string(),
                    reason: "the top level must be a mapping of keys to values".into(),
                })
            }
        };
        let mut c = TrainConfig::default();
        let mut use_mp = true;
        let mut processes = 5usize;
        let mut structure: Vec<Value> = vec![Value::from("auto"), 10.into(), 5.into(), 2.into()];
        let mut structure_given = false;
        let mut spawner = "fixed".to_string();
        let mut spawner_given = false;
        let mut fixed_pts = vec![(12.0, -60.0)];
        let mut rotate_pts = vec![vec![(12.0, -60.0)], vec![(22.0, -50.0)]];
        let mut random_num = 1usize;
        let mut distribution = "uniform".to_string();
        let mut polygon = PAV90.to_string();
        let mut circle_radius = 30.0;
        let mut circle_center = (0.0, 0.0);
        let mut rewards = "same".to_string();
        let mut rewards_same = "Global".to_string();
        let mut vehicle_spawner = "fixed".to_string();
        let mut n_elites: Option<usize> = None;
        let mut ablation = false;
        let mut colregs: Option<bool> = None;
        let mut time_bonus: Option<bool> = None;

        for (k, v) in &map {
            let key = k.as_str().ok_or_else(|| ConfigError::UnknownKey { key: show(k) })?;
            match key {
                "load_checkpoint" => c.load_checkpoint = as_bool(key, v)?,
                "delete_previous_checkpoint" => c.delete_previous_checkpoint = as_bool(key, v)?,
                "use_multiprocessing" => use_mp = as_bool(key, v)?,
                "num_processes" => processes = as_usize(key, v)?,
                "num_trials" => c.num_trials = as_usize(key, v)?,
                "num_generations" => c.num_generations = as_usize(key, v)?,
                "config_seed" => {
                    c.config_seed = v.as_u64().ok_or_else(|| {
                        bad(
                            key,
                            format!(
                                "expected a non-negative integer seed, got {} (unseeded runs are not supported)",
                                show(v)
                            ),
                        )
                    })?
                }
                "increment_seed_every_trial" => c.increment_seed_every_trial = as_bool(key, v)?,
                "rescue_observation_radius" => c.observation_radius = as_f64(key, v)?,
                "num_swimmer_sectors" => c.num_swimmer_sectors = as_usize(key, v)?,
                "sense_vehicles" => c.sense_vehicles = as_bool(key, v)?,
                "num_vehicle_sectors" => c.num_vehicle_sectors = as_usize(key, v)?,
                "neural_network_structure" => {
                    structure = v
                        .as_sequence()
                        .ok_or_else(|| bad(key, "expected a list of layer sizes"))?
                        .clone();
                    structure_given = true;
                }
                "neural_network_action_bounds" => {
                    let s = v.as_sequence().ok_or_else(|| bad(key, "expected [[lo, hi], ...]"))?;
                    c.action_bounds = s
                        .iter()
                        .map(|b| match b.as_sequence().map(|p| p.as_slice()) {
                            Some([lo, hi]) => {
                                let (lo, hi) = (as_f64(key, lo)?, as_f64(key, hi)?);
                                if lo > hi {
                                    return Err(bad(
                                        key,
                                        format!("bound [{lo}, {hi}] is reversed (lo > hi)"),
                                    ));
                                }
                                Ok([lo, hi])
                            }
                            _ => Err(bad(key, "each bound must be a pair [lo, hi]")),
                        })
                        .collect::<Result<_, _>>()?;
                }
                "population_size" => c.population_size = as_usize(key, v)?,
                "num_rollouts_per_team" | "num_rollouts_per_individual" => {
                    c.rollouts_per_team = as_usize(key, v)?
                }
                "n_team_elites" => c.n_team_elites = as_usize(key, v)?,
                "n_individual_elites" => c.n_individual_elites = as_usize(key, v)?,
                "n_tourn_teams" => c.n_tourn_teams = as_usize(key, v)?,
                "tournament_size" => c.tournament_size = as_usize(key, v)?,
                // simple_evo.py (single-agent EA): elitism by fitness.
                "n_elites" => n_elites = Some(as_usize(key, v)?),
                "mut_indpb" => c.mut_indpb = as_f64(key, v)?,
                "mut_std" => c.mut_std = as_f64(key, v)?,
                "swimmer_spawner" => {
                    spawner = as_str(key, v)?.to_string();
                    spawner_given = true;
                }
                "swimmer_spawner.fixed.pts" => fixed_pts = points(key, v)?,
                "swimmer_spawner.rotate.pts" => {
                    let s = v.as_sequence().ok_or_else(|| bad(key, "expected a list of point lists"))?;
                    rotate_pts = s.iter().map(|r| points(key, r)).collect::<Result<_, _>>()?;
                }
                "swimmer_spawner.random.num" => random_num = as_usize(key, v)?,
                "swimmer_spawner.random.distribution" => distribution = as_str(key, v)?.to_string(),
                "swimmer_spawner.random.polygon" | "swimmer_spawner.polygon" => {
                    polygon = as_str(key, v)?.to_string()
                }
                "swimmer_spawner.random.circle.radius" => circle_radius = as_f64(key, v)?,
                "swimmer_spawner.random.circle.center" => circle_center = point(key, v)?,
                "vehicle_spawner" => vehicle_spawner = as_str(key, v)?.to_string(),
                "vehicle_spawner.fixed.vehicle_poses" => {
                    let s = v.as_sequence().ok_or_else(|| bad(key, "expected a list of poses"))?;
                    c.vehicle_poses = s.iter().map(|p| pose(key, p)).collect::<Result<_, _>>()?;
                }
                "moos_timewarp" => {
                    if as_f64(key, v)? <= 0.0 {
                        return Err(bad(key, "must be positive"));
                    }
                }
                "max_db_uptime" => c.max_db_uptime = as_f64(key, v)?,
                "trim_logs" => {
                    as_bool(key, v)?;
                }
                "launch_timeout" | "process_nodes_timeout" | "filter_csv_timeout" => timeout(key, v)?,
                "rewards" => rewards = as_str(key, v)?.to_string(),
                "rewards.same" => rewards_same = as_str(key, v)?.to_string(),
                // Ours.
                "colregs" => colregs = Some(as_bool(key, v)?),
                "time_bonus" => time_bonus = Some(as_bool(key, v)?),
                "ablation" => ablation = as_bool(key, v)?,
                "num_threads" => processes = as_usize(key, v)?,
                "rollout_model" => c.rollout_model = as_str(key, v)?.to_string(),
                "scenario" => c.scenario = as_str(key, v)?.to_string(),
                "seed_networks" => c.seed_networks = Some(as_str(key, v)?.to_string()),
                _ => return Err(ConfigError::UnknownKey { key: key.to_string() }),
            }
        }

        c.threads = if use_mp { processes.max(1) } else { 1 };
        c.colregs = colregs.unwrap_or(!ablation);
        c.time_bonus = time_bonus.unwrap_or(ablation);
        if let Some(n) = n_elites {
            // simple_evo.py: one population, n_elites by fitness, the rest
            // by tournaments; no team machinery.
            c.n_individual_elites = n;
            c.n_team_elites = 0;
            c.n_tourn_teams = 0;
        }
        if !matches!(c.rollout_model.as_str(), "mission" | "dynamic" | "kinematic") {
            return Err(bad(
                "rollout_model",
                format!("expected mission, dynamic or kinematic, got {}", c.rollout_model),
            ));
        }
        c.shaping = match (rewards.as_str(), rewards_same.as_str()) {
            ("same", "difference") => Shaping::Difference,
            ("same", "Global" | "global") => Shaping::Global,
            ("same", other) => {
                return Err(bad(
                    "rewards.same",
                    format!("expected Global or difference, got {other}"),
                ))
            }
            (other, _) => return Err(bad("rewards", format!("expected same, got {other}"))),
        };
        if vehicle_spawner != "fixed" {
            return Err(bad(
                "vehicle_spawner",
                format!("only 'fixed' is supported, got {vehicle_spawner}"),
            ));
        }
        if !spawner_given {
            // coevolve.py without `swimmer_spawner`: one fixed swimmer.
            spawner = "fixed".into();
        }
        c.swimmers = match spawner.as_str() {
            "fixed" => SwimmerSpawner::Fixed(fixed_pts),
            "rotate" => {
                if rotate_pts.is_empty() {
                    return Err(bad("swimmer_spawner.rotate.pts", "needs at least one point set"));
                }
                SwimmerSpawner::Rotate(rotate_pts)
            }
            "random" => match distribution.as_str() {
                "uniform" => {
                    let poly = Polygon::parse(&polygon)
                        .map_err(|e| bad("swimmer_spawner.random.polygon", e.to_string()))?;
                    if poly.area() <= 0.0 {
                        return Err(bad("swimmer_spawner.random.polygon", "polygon has no area"));
                    }
                    SwimmerSpawner::Uniform { num: random_num, polygon }
                }
                "circle" => {
                    if circle_radius < 0.0 {
                        return Err(bad("swimmer_spawner.random.circle.radius", "must be >= 0"));
                    }
                    SwimmerSpawner::Circle {
                        num: random_num,
                        center: circle_center,
                        radius: circle_radius,
                    }
                }
                other => {
                    return Err(bad(
                        "swimmer_spawner.random.distribution",
                        format!("expected uniform or circle, got {other}"),
                    ))
                }
            },
            other => {
                return Err(bad(
                    "swimmer_spawner",
                    format!("expected fixed, rotate or random, got {other}"),
                ))
            }
        };
        let swimmer_count = match &c.swimmers {
            SwimmerSpawner::Fixed(p) => p.len(),
            SwimmerSpawner::Rotate(r) => r.iter().map(Vec::len).min().unwrap_or(0),
            SwimmerSpawner::Uniform { num, .. } | SwimmerSpawner::Circle { num, .. } => *num,
        };
        if swimmer_count == 0 {
            return Err(bad("swimmer_spawner", "every rollout needs at least one swimmer"));
        }

        let max_sectors = missions::runner::scenario::MAX_SECTORS;
        for (key, n) in [
            ("num_swimmer_sectors", c.num_swimmer_sectors),
            ("num_vehicle_sectors", c.num_vehicle_sectors),
        ] {
            if n > max_sectors {
                return Err(bad(key, format!("{n}: at most {max_sectors}")));
            }
        }
        let inputs =
            c.num_swimmer_sectors + if c.sense_vehicles { c.num_vehicle_sectors } else { 0 };
        c.structure = structure
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if i == 0 && v.as_str() == Some("auto") {
                    Ok(inputs)
                } else {
                    as_usize("neural_network_structure", v)
                }
            })
            .collect::<Result<_, _>>()?;
        let key = "neural_network_structure";
        if c.structure.len() > MAX_LAYERS {
            return Err(bad(key, format!("{} layers: at most {MAX_LAYERS}", c.structure.len())));
        }
        if let Some(&w) = c.structure.iter().find(|&&w| w > MAX_LAYER_WIDTH) {
            return Err(bad(key, format!("a layer of {w} neurons: at most {MAX_LAYER_WIDTH}")));
        }
        if c.structure.len() < 3 {
            return Err(bad(key, "needs at least input, hidden and output layers"));
        }
        if c.structure.contains(&0) {
            return Err(bad(key, "layer sizes must be positive"));
        }
        if c.structure[0] != inputs {
            return Err(bad(
                key,
                format!(
                    "input size {} does not match the sensor ({} swimmer sectors{}){}",
                    c.structure[0],
                    c.num_swimmer_sectors,
                    if c.sense_vehicles {
                        format!(" + {} vehicle sectors", c.num_vehicle_sectors)
                    } else {
                        String::new()
                    },
                    if structure_given { "" } else { " (default structure)" }
                ),
            ));
        }
        let outputs = c.structure[c.structure.len() - 1];
        if outputs != 2 {
            return Err(bad(
                key,
                format!("the policy needs 2 outputs (speed, heading), got {outputs}"),
            ));
        }
        if c.action_bounds.len() != outputs {
            return Err(bad(
                "neural_network_action_bounds",
                format!("{} bounds for {} outputs", c.action_bounds.len(), outputs),
            ));
        }
        if c.population_size == 0 {
            return Err(bad("population_size", "must be at least 1"));
        }
        // Sizes that allocate are bounded (issue 18) before anything is built from them.
        let limit = |key: &str, n: usize, max: usize| {
            if n > max {
                Err(bad(key, format!("{n}: at most {max}")))
            } else {
                Ok(())
            }
        };
        limit("population_size", c.population_size, MAX_POPULATION_SIZE)?;
        limit("num_rollouts_per_team", c.rollouts_per_team, MAX_ROLLOUTS_PER_TEAM)?;
        limit("num_trials", c.num_trials, MAX_TRIALS)?;
        limit("num_generations", c.num_generations, MAX_GENERATIONS)?;
        limit("num_processes", c.threads, MAX_THREADS)?;
        limit(
            "swimmer_spawner.random.num",
            swimmer_count,
            missions::runner::scenario::MAX_SWIMMERS,
        )?;
        limit(
            "vehicle_spawner.fixed.vehicle_poses",
            c.vehicle_poses.len(),
            missions::runner::scenario::MAX_VEHICLES,
        )?;
        let genome = c.genome_len();
        limit("neural_network_structure", genome, MAX_GENOME_LEN).map_err(|_| {
            bad(key, format!("{genome} weights per network: at most {MAX_GENOME_LEN}"))
        })?;
        let weights = genome.saturating_mul(c.population_size).saturating_mul(c.team_size());
        if weights > MAX_POPULATION_WEIGHTS {
            return Err(bad(
                "population_size",
                format!(
                    "{} vehicles x {} individuals x {genome} weights = {weights} weights: at most {MAX_POPULATION_WEIGHTS}",
                    c.team_size(),
                    c.population_size
                ),
            ));
        }
        let cells = c
            .population_size
            .saturating_mul(c.rollouts_per_team)
            .saturating_mul(c.team_size().saturating_add(1));
        if cells > MAX_GENERATION_CELLS {
            return Err(bad(
                "num_rollouts_per_team",
                format!(
                    "{} teams x {} rollouts x ({} vehicles + 1) = {cells} fitness values per generation: at most {MAX_GENERATION_CELLS}",
                    c.population_size,
                    c.rollouts_per_team,
                    c.team_size()
                ),
            ));
        }
        if c.rollouts_per_team == 0 {
            return Err(bad("num_rollouts_per_team", "must be at least 1"));
        }
        if c.tournament_size == 0 {
            return Err(bad("tournament_size", "must be at least 1"));
        }
        if !(0.0..=1.0).contains(&c.mut_indpb) {
            return Err(bad(
                "mut_indpb",
                format!("must be a probability in [0, 1], got {}", c.mut_indpb),
            ));
        }
        if c.mut_std < 0.0 {
            return Err(bad("mut_std", "must be >= 0"));
        }
        if c.vehicle_poses.is_empty() {
            return Err(bad("vehicle_spawner.fixed.vehicle_poses", "needs at least one pose"));
        }
        if c.max_db_uptime <= 0.0 {
            return Err(bad("max_db_uptime", "must be positive"));
        }
        if c.observation_radius <= 5.0 {
            return Err(bad("rescue_observation_radius", "must exceed the 5 m saturation radius"));
        }
        if c.num_trials == 0 {
            return Err(bad("num_trials", "must be at least 1"));
        }
        Ok(c)
    }

    /// Number of vehicles (team size).
    pub fn team_size(&self) -> usize {
        self.vehicle_poses.len()
    }

    /// Genome length.
    pub fn genome_len(&self) -> usize {
        behaviors::network::weight_count(&self.structure)
    }

    /// The resolved configuration as JSON (stored in the run directory).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
