//! Scenarios: what one mission of `mmocic run` (or one trainer rollout) looks like.
//!
//! A scenario is read from the `ProcessConfig = MMOCIC_RUN` block of a `.moos` file (the
//! repository's `missions/*.moos`); the behavior files it names are nsplug templates read
//! relative to the scenario file. The built-in scenarios are those files, embedded.

use std::path::{Path, PathBuf};

use mission_files::moos::MoosFile;
use mission_files::paths::{folder_of, resolve_in};
use thiserror::Error;

use crate::swim_file::Polygon;

/// The block of a `.moos` file that describes a scenario.
pub const SCENARIO_BLOCK: &str = "MMOCIC_RUN";

/// Built-in scenario names (cli.md `mmocic run`).
pub const BUILTIN_NAMES: &[&str] = &["paper-8v", "paper-4v-adv1", "paper-12v", "train-pav90"];

/// The embedded files as `(path under missions/, text)`: each file's path is written once, and
/// a team directory's networks (`DIR/neural_network_abe<i>.csv`) by the directory and the
/// vehicle numbers, so no path can be mistyped.
macro_rules! embedded {
    ($($file:literal),* ; $($dir:literal => [$($i:literal),+]),* $(,)?) => {
        &[
            $(($file, include_str!(concat!("../../../../missions/", $file))),)*
            $($((
                concat!($dir, "/neural_network_abe", $i, ".csv"),
                include_str!(concat!("../../../../missions/", $dir, "/neural_network_abe", $i, ".csv")),
            ),)+)*
        ]
    };
}

const EMBEDDED: &[(&str, &str)] = embedded![
    "paper-8v.moos", "paper-4v-adv1.moos", "paper-12v.moos", "train-pav90.moos",
    "rescue.bhv", "disruptive.bhv";
    "nets/team4" => [1, 2, 3, 4],
    "nets/ablation/colregs-team" => [1, 2, 3, 4],
    "nets/team8" => [1, 2, 3, 4, 5, 6, 7, 8],
];

/// Problems building a scenario (each names the file and the key).
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// Not a built-in name and not a readable file.
    #[error("scenario {0:?} is neither a built-in ({builtins}) nor a readable file", builtins = BUILTIN_NAMES.join(", "))]
    Unknown(String),
    /// I/O error reading a file.
    #[error("{path}: {reason}")]
    Io {
        /// File.
        path: String,
        /// Why.
        reason: String,
    },
    /// The .moos file does not parse.
    #[error("{0}")]
    Parse(String),
    /// The file has no MMOCIC_RUN block.
    #[error("{path}: no `ProcessConfig = {SCENARIO_BLOCK}` block")]
    NoBlock {
        /// File.
        path: String,
    },
    /// A key has a bad value.
    #[error("{path}: {key} = {value:?}: {reason}")]
    BadValue {
        /// File.
        path: String,
        /// Key.
        key: String,
        /// Value.
        value: String,
        /// Why.
        reason: String,
    },
}

/// A scenario (see the module docs). All fields are public so a trainer can adjust them.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name (`name =`, else the file stem).
    pub name: String,
    /// The operating / rescue region (convex, counter-clockwise or clockwise).
    pub region: Polygon,
    /// Number of rescue vehicles (named `abe1..abeN`).
    pub rescue_vehicles: usize,
    /// Number of disruptive agents (named `adv1..advM`).
    pub disruptive_vehicles: usize,
    /// Swimmers per mission, uniform in the region (ignored when `swimmer_positions` is set).
    pub swimmers: usize,
    /// Fixed swimmer positions (`swim_file =`), the same for every seed.
    pub swimmer_positions: Option<Vec<(f64, f64)>>,
    /// Mission time limit in MOOS seconds after deployment.
    pub time_limit: f64,
    /// pMissionMonitor's `evaluation_area_offset` (m).
    pub evaluation_area_offset: f64,
    /// pSectorSense `sensor_rad`.
    pub sensor_rad: f64,
    /// pSectorSense `saturation_rad`.
    pub saturation_rad: f64,
    /// Swimmer sectors.
    pub swimmer_sectors: usize,
    /// Vehicle sectors.
    pub vehicle_sectors: usize,
    /// Whether the sensor reports vehicles too (16-input networks).
    pub sense_vehicles: bool,
    /// Priority weight of the primary behavior (NN / FollowCOM).
    pub primary_behavior_weight: f64,
    /// Priority weight of the COLREGs behavior.
    pub colregs_weight: f64,
    /// Distance between neighbouring start poses (m).
    pub start_spacing: f64,
    /// Start poses lie this far inside the first region edge (m).
    pub start_inset: f64,
    /// Explicit start poses `(x, y, heading)` (`start_pos =`, one per vehicle in order).
    pub start_poses: Vec<(f64, f64, f64)>,
    /// Random tour points per disruptive agent.
    pub disruptive_waypoints: usize,
    /// Run the CBF safety filter between the PID and the simulator.
    pub cbf: bool,
    /// Text of the rescue vehicles' behavior template.
    pub rescue_bhv: String,
    /// Text of the disruptive agents' behavior template.
    pub disruptive_bhv: String,
    /// Directory the scenario came from (relative network paths resolve against it).
    pub base_dir: Option<PathBuf>,
    /// Default network directory (`nets =`), if the scenario names one.
    pub nets: Option<PathBuf>,
    /// A built-in scenario: its `nets =` directory names networks embedded in the binary
    /// (see [`Scenario::embedded_team`]), not files on disk.
    pub builtin: bool,
}

/// Most rescue (and most disruptive) vehicles a scenario may ask for.
pub const MAX_VEHICLES: usize = 1000;
/// Most swimmers (and disruptive waypoints) a scenario may ask for.
pub const MAX_SWIMMERS: usize = 100_000;
/// Most sensor sectors.
pub const MAX_SECTORS: usize = 360;

impl Scenario {
    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
        if !BUILTIN_NAMES.contains(&name) {
            return Err(ScenarioError::Unknown(name.to_string()));
        }
        let file = format!("{name}.moos");
        let text = embedded(&file).ok_or_else(|| ScenarioError::Unknown(name.to_string()))?;
        let mut s = Scenario::parse(text, Path::new(&file), &|f| {
            embedded(f).map(str::to_string).ok_or_else(|| ScenarioError::Io {
                path: f.to_string(),
                reason: "not an embedded mission file".into(),
            })
        })?;
        s.builtin = true;
        Ok(s)
    }

    /// The team a built-in scenario names with `nets =` (the repository's own trained
    /// networks under `missions/nets/`, embedded in the binary): one network per rescue
    /// vehicle, `abe1` first. `None` for a scenario without `nets =` or read from a file
    /// (whose directory is on disk and read by BHV_Neural_Network itself).
    pub fn embedded_team(&self) -> Result<Option<Vec<behaviors::Network>>, ScenarioError> {
        let Some(dir) = self.nets.as_ref().filter(|_| self.builtin) else { return Ok(None) };
        let dir = dir.to_string_lossy().trim_end_matches('/').to_string();
        (1..=self.rescue_vehicles)
            .map(|k| {
                let file = format!("{dir}/neural_network_abe{k}.csv");
                let text = embedded(&file).ok_or_else(|| ScenarioError::Io {
                    path: file.clone(),
                    reason: "not an embedded network".into(),
                })?;
                behaviors::Network::parse_csv(text, &file)
                    .map_err(|e| ScenarioError::Parse(e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    /// A built-in name, or a scenario `.moos` file.
    pub fn load(spec: &str) -> Result<Scenario, ScenarioError> {
        if BUILTIN_NAMES.contains(&spec) {
            return Scenario::builtin(spec);
        }
        let path = Path::new(spec);
        if !path.is_file() {
            return Err(ScenarioError::Unknown(spec.to_string()));
        }
        Scenario::from_file(path)
    }

    /// Reads a scenario `.moos` file. The files it names (`nets`, `rescue_bhv`,
    /// `disruptive_bhv`, `swim_file`, and a template's own `csv_directory`) resolve against
    /// its folder by the one rule of [`mission_files::paths`], once: `nets` and `base_dir`
    /// are absolute afterwards.
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = read(path)?;
        let dir = folder_of(path);
        let mut s = Scenario::parse(&text, path, &|f| read(&resolve_in(Some(&dir), Path::new(f))))?;
        s.nets = s.nets.as_deref().map(|n| resolve_in(Some(&dir), n));
        s.base_dir = Some(dir);
        Ok(s)
    }

    /// Parses scenario text (`path` names it); `read_rel` reads the files it names.
    pub fn parse(
        text: &str,
        path: &Path,
        read_rel: &dyn Fn(&str) -> Result<String, ScenarioError>,
    ) -> Result<Scenario, ScenarioError> {
        let pstr = path.display().to_string();
        let moos = MoosFile::parse(text, path).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        let block = moos
            .process_config(SCENARIO_BLOCK)
            .ok_or_else(|| ScenarioError::NoBlock { path: pstr.clone() })?;
        let bad = |key: &str, value: &str, reason: &str| ScenarioError::BadValue {
            path: pstr.clone(),
            key: key.to_string(),
            value: value.to_string(),
            reason: reason.to_string(),
        };
        let get = |key: &str| block.get(key).map(|e| e.value.clone());
        let num = |key: &str, default: f64| -> Result<f64, ScenarioError> {
            match get(key) {
                None => Ok(default),
                Some(v) => match v.parse::<f64>() {
                    Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
                    _ => Err(bad(key, &v, "expected a non-negative number")),
                },
            }
        };
        // Counts are bounded (issue 18) before anything is allocated from them.
        let count = |key: &str, default: usize| -> Result<usize, ScenarioError> {
            let max = match key {
                "swimmers" | "disruptive_waypoints" => MAX_SWIMMERS,
                "swimmer_sectors" | "vehicle_sectors" => MAX_SECTORS,
                _ => MAX_VEHICLES,
            };
            match get(key) {
                None => Ok(default),
                Some(v) => match v.parse::<usize>() {
                    Ok(n) if n <= max => Ok(n),
                    Ok(_) => Err(bad(key, &v, &format!("at most {max}"))),
                    Err(_) => Err(bad(key, &v, "expected a count")),
                },
            }
        };
        let boolean = |key: &str, default: bool| -> Result<bool, ScenarioError> {
            match get(key).map(|v| v.to_ascii_lowercase()) {
                None => Ok(default),
                Some(v) if v == "true" || v == "yes" => Ok(true),
                Some(v) if v == "false" || v == "no" => Ok(false),
                Some(v) => Err(bad(key, &v, "expected true or false")),
            }
        };
        let name = get("name").unwrap_or_else(|| {
            path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
        });
        let region_spec = get("region").ok_or_else(|| bad("region", "", "missing"))?;
        let region = Polygon::parse(&region_spec)
            .map_err(|e| bad("region", &region_spec, &e.to_string()))?;
        if !region.is_convex() {
            return Err(bad("region", &region_spec, "the region must be a convex polygon"));
        }
        let swimmer_positions = match block.get("swim_file") {
            None => None,
            Some(e) => {
                let text = read_rel(&e.value)?;
                let sf = crate::swim_file::SwimFile::parse(&text, &e.value)
                    .map_err(|err| bad("swim_file", &e.value, &err.to_string()))?;
                Some(sf.swimmers.iter().map(|s| (s.curr_x, s.curr_y)).collect())
            }
        };
        let mut start_poses = Vec::new();
        for e in block.get_all("start_pos") {
            let p = crate::sim::StartPose::parse(&e.value)
                .map_err(|err| bad("start_pos", &e.value, &err.to_string()))?;
            start_poses.push((p.x, p.y, p.heading));
        }
        let rescue_file = get("rescue_bhv").unwrap_or_else(|| "rescue.bhv".into());
        let disruptive_file = get("disruptive_bhv").unwrap_or_else(|| "disruptive.bhv".into());
        let rescue_vehicles = count("rescue_vehicles", 4)?;
        let disruptive_vehicles = count("disruptive_vehicles", 0)?;
        let s = Scenario {
            name,
            region,
            rescue_vehicles,
            disruptive_vehicles,
            swimmers: count("swimmers", 20)?,
            swimmer_positions,
            time_limit: num("time_limit", 300.0)?,
            evaluation_area_offset: num("evaluation_area_offset", 10.0)?,
            sensor_rad: num("sensor_rad", 100.0)?,
            saturation_rad: num("saturation_rad", 5.0)?,
            swimmer_sectors: count("swimmer_sectors", 8)?,
            vehicle_sectors: count("vehicle_sectors", 8)?,
            sense_vehicles: boolean("sense_vehicles", true)?,
            primary_behavior_weight: num("primary_behavior_weight", 100.0)?,
            colregs_weight: num("colregs_weight", 350.0)?,
            start_spacing: num("start_spacing", 8.0)?,
            start_inset: num("start_inset", 5.0)?,
            start_poses,
            disruptive_waypoints: count("disruptive_waypoints", 20)?.max(1),
            cbf: boolean("cbf", false)?,
            rescue_bhv: read_rel(&rescue_file)?,
            disruptive_bhv: if disruptive_vehicles > 0 {
                read_rel(&disruptive_file)?
            } else {
                String::new()
            },
            base_dir: None,
            nets: get("nets").map(PathBuf::from),
            builtin: false,
        };
        if s.rescue_vehicles == 0 {
            return Err(bad("rescue_vehicles", "0", "at least one rescue vehicle is needed"));
        }
        let n = s.rescue_vehicles + s.disruptive_vehicles;
        if !s.start_poses.is_empty() && s.start_poses.len() != n {
            return Err(bad(
                "start_pos",
                &s.start_poses.len().to_string(),
                &format!("give one start_pos per vehicle ({n}) or none"),
            ));
        }
        if s.sensor_rad <= s.saturation_rad {
            return Err(bad("sensor_rad", &s.sensor_rad.to_string(), "must exceed saturation_rad"));
        }
        Ok(s)
    }

    /// Inputs each rescue vehicle's network gets from pSectorSense: the swimmer sectors, plus
    /// the vehicle sectors when vehicles are sensed.
    pub fn sensor_inputs(&self) -> usize {
        self.swimmer_sectors + if self.sense_vehicles { self.vehicle_sectors } else { 0 }
    }

    /// A one-line account of [`Scenario::sensor_inputs`] for error messages, e.g.
    /// `swimmer_sectors = 9 + vehicle_sectors = 8 (sense_vehicles = true) = 17 inputs`.
    pub fn describe_sensor_inputs(&self) -> String {
        if self.sense_vehicles {
            format!(
                "swimmer_sectors = {} + vehicle_sectors = {} (sense_vehicles = true) = {} inputs",
                self.swimmer_sectors,
                self.vehicle_sectors,
                self.sensor_inputs()
            )
        } else {
            format!(
                "swimmer_sectors = {} (sense_vehicles = false) = {} inputs",
                self.swimmer_sectors,
                self.sensor_inputs()
            )
        }
    }

    /// `FILE:LINE:COL` of `key` in the scenario block of the file `path`, if the file sets it
    /// (for error messages about a value read from it).
    pub fn key_location(path: &Path, key: &str) -> Option<String> {
        let text = std::fs::read_to_string(path).ok()?;
        let moos = MoosFile::parse(&text, path).ok()?;
        let e = moos.process_config(SCENARIO_BLOCK)?.get(key)?;
        Some(e.location.to_string())
    }

    /// Total vehicle count.
    pub fn vehicle_count(&self) -> usize {
        self.rescue_vehicles + self.disruptive_vehicles
    }

    /// Vehicle names in index order: `abe1..abeN` then `adv1..advM`.
    pub fn vehicle_names(&self) -> Vec<String> {
        (1..=self.rescue_vehicles)
            .map(|k| format!("abe{k}"))
            .chain((1..=self.disruptive_vehicles).map(|k| format!("adv{k}")))
            .collect()
    }

    /// Start poses `(x, y, heading)` of all vehicles: the explicit ones, else points along
    /// the region's first edge (centred on its midpoint, `start_spacing` apart, `start_inset`
    /// inside), heading perpendicular into the region.
    pub fn start_poses(&self) -> Vec<(f64, f64, f64)> {
        if !self.start_poses.is_empty() {
            return self.start_poses.clone();
        }
        let n = self.vehicle_count();
        let pts = &self.region.vertices();
        let (a, b) = (pts[0], pts[1 % pts.len()]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy).max(1e-9);
        let (ux, uy) = (dx / len, dy / len);
        // Inward normal: towards the centroid.
        let (cx, cy) = centroid(pts);
        let (mut nx, mut ny) = (-uy, ux);
        if (cx - a.0) * nx + (cy - a.1) * ny < 0.0 {
            nx = -nx;
            ny = -ny;
        }
        let heading = crate::runner::world::compass_bearing(nx, ny);
        let (mx, my) = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0);
        (0..n)
            .map(|i| {
                let off = (i as f64 - (n as f64 - 1.0) / 2.0) * self.start_spacing;
                let x = mx + ux * off + nx * self.start_inset;
                let y = my + uy * off + ny * self.start_inset;
                (round2(x), round2(y), round2(heading))
            })
            .collect()
    }
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

fn centroid(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len().max(1) as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(sx, sy), p| (sx + p.0, sy + p.1));
    (sx / n, sy / n)
}

fn embedded(file: &str) -> Option<&'static str> {
    EMBEDDED.iter().find(|(n, _)| *n == file).map(|(_, t)| *t)
}

fn read(path: &Path) -> Result<String, ScenarioError> {
    std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::Io { path: path.display().to_string(), reason: e.to_string() })
}

#[cfg(test)]
mod tests {
    use super::EMBEDDED;
    use std::collections::BTreeSet;
    use std::path::Path;

    #[test]
    fn issue_17_embedded_files_are_the_missions_files_and_each_team_whole() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions");
        for (name, text) in EMBEDDED {
            let disk = std::fs::read_to_string(root.join(name)).expect(name);
            assert_eq!(disk, *text, "{name}");
        }
        let names: BTreeSet<&str> = EMBEDDED.iter().map(|(n, _)| *n).collect();
        assert_eq!(names.len(), EMBEDDED.len(), "no file twice");
        for dir in ["nets/team4", "nets/ablation/colregs-team", "nets/team8"] {
            let on_disk: BTreeSet<String> = std::fs::read_dir(root.join(dir))
                .expect(dir)
                .flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("neural_network_abe") && n.ends_with(".csv"))
                .map(|n| format!("{dir}/{n}"))
                .collect();
            let embedded: BTreeSet<String> = names
                .iter()
                .filter(|n| n.strip_prefix(dir).is_some_and(|r| r.starts_with("/neural_network")))
                .map(|n| n.to_string())
                .collect();
            assert_eq!(embedded, on_disk, "{dir}");
        }
    }
}
