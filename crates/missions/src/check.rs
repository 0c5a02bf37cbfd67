//! `mmocic check`'s app side: every app's own `ProcessConfig` validation, so that `check`
//! refuses what `mmocic sim`, `helm`, `pid`, ... refuse, with the apps' own messages.
//!
//! [`app_registry`] maps each original's name (uSimMarineV22, pHelmIvP, ...) to the checks
//! its app runs at start-up: the [`FromProcessConfig`] reader of its configuration, plus for
//! pHelmIvP the helm's configuration warnings ([`crate::helm_app::helm_config`]) and the
//! `behaviors =` files, for uFldRescueMgr the `swim_file`. [`sensor_sectors`] gives the
//! sectors of a mission's pSectorSense (what a BHV_Neural_Network must read).
//! [`check_files`] is the whole of `mmocic check`: the files given, and the behavior files
//! each mission's pHelmIvP names, over that helm's domain.

use std::path::{Path, PathBuf};

use behaviors::helm::HelmConfig;
use behaviors::CheckRegistry;
use ivp_functions::IvPDomain;
use mission_files::check::{check_file, has_errors, looks_like_template, CheckOptions, FileKind};
use mission_files::moos::ReadOptions;
use mission_files::nsplug::Nsplug;

use behaviors::check_registry::SensorSectors;
use mission_files::config::{diagnostics_for, extract, AppTable};
use mission_files::moos::{MoosFile, ProcessConfig};
use mission_files::paths::{folder_of, resolve_in};
use mission_files::Diagnostic;

use crate::apps::{collisions, comms, contacts, pid, report, rescue, sim};
use crate::sense_app::SenseAppConfig;

/// The block name pSectorSense reads.
pub const SENSE_NAME: &str = "pSectorSense";

/// Every app we provide, by its original's name (the block it reads).
pub fn app_registry() -> AppTable {
    AppTable::new()
        .with_config::<sim::SimAppConfig>(sim::MOOS_NAME, false)
        .with_config::<pid::PidAppConfig>(pid::MOOS_NAME, false)
        .with_config::<crate::node_reporter::ReporterConfig>(report::MOOS_NAME, false)
        .with_config::<contacts::ContactsConfig>(contacts::MOOS_NAME, false)
        .with_config::<comms::CommsAppConfig>(comms::MOOS_NAME, false)
        .with_config::<collisions::CollisionsAppConfig>(collisions::MOOS_NAME, false)
        .with_config::<crate::cbf::CbfConfig>("pCBF", false)
        .with_config::<SenseAppConfig>(SENSE_NAME, false)
        .with_checker(rescue::MOOS_NAME, check_rescue)
        .with_checker(crate::helm_app::APP_NAME, check_helm)
        .with_checker(crate::runner::scenario::SCENARIO_BLOCK, check_scenario)
}

/// A scenario of `mmocic run` (the `MMOCIC_RUN` block): it loads as `run` loads it, and each
/// rescue vehicle's network of `nets =` exists and has as many inputs as the sensor's sectors.
fn check_scenario(block: &ProcessConfig, file: &MoosFile) -> Vec<Diagnostic> {
    let sc = match crate::runner::Scenario::from_file(file.path()) {
        Ok(sc) => sc,
        Err(e) => return vec![Diagnostic::error(block.location.clone(), e.to_string())],
    };
    let Some(dir) = &sc.nets else { return Vec::new() };
    let at = block.get("nets").map_or(block.location.clone(), |e| e.value_location.clone());
    let layout = behaviors::follow_com::SensorLayout {
        swimmer_sectors: sc.swimmer_sectors,
        vehicle_sectors: sc.vehicle_sectors,
        sense_vehicles: sc.sense_vehicles,
    };
    let mut out = Vec::new();
    for k in 1..=sc.rescue_vehicles {
        let f = dir.join(format!("neural_network_abe{k}.csv"));
        match behaviors::Network::load(&f) {
            Err(e) => out.push(Diagnostic::error(at.clone(), format!("network of abe{k}: {e}"))),
            Ok(n) if n.input_size() != layout.expected_size() => out.push(Diagnostic::error(
                at.clone(),
                format!(
                    "network {}: {} inputs, but the sensor gives {} (swimmer_sectors={}, vehicle_sectors={}, sense_vehicles={})",
                    f.display(),
                    n.input_size(),
                    layout.expected_size(),
                    sc.swimmer_sectors,
                    sc.vehicle_sectors,
                    sc.sense_vehicles
                ),
            )),
            Ok(_) => {}
        }
    }
    out
}

fn check_rescue(block: &ProcessConfig, file: &MoosFile) -> Vec<Diagnostic> {
    let mut out = diagnostics_for::<rescue::RescueAppConfig>(block, false);
    if let Some(e) = block.get("swim_file") {
        let path = resolve_in(Some(&folder_of(file.path())), Path::new(&e.value));
        if !path.is_file() {
            out.push(Diagnostic::error(
                e.value_location.clone(),
                format!("swim_file {}: no such file", path.display()),
            ));
        }
    }
    out
}

/// pHelmIvP: its configuration warnings (the helm is MALCONFIG with any of them) and the
/// `behaviors =` files it cannot read. The behavior files themselves are checked by
/// `mmocic check` with the behaviors' own validation.
fn check_helm(block: &ProcessConfig, file: &MoosFile) -> Vec<Diagnostic> {
    let (_, cfg) = crate::helm_app::helm_config(file, block);
    let mut out: Vec<Diagnostic> = cfg
        .warnings
        .iter()
        .map(|w| {
            let at = w.location.clone().unwrap_or_else(|| block.location.clone());
            Diagnostic::error(at, w.message.clone())
        })
        .collect();
    for e in block.get_all("behaviors") {
        let name = e.spaced.trim();
        if name.is_empty() || name.contains("$(") {
            // An undefined macro is reported as such.
            continue;
        }
        let path = crate::helm_app::resolve_bhv_path(file.path(), Path::new(name));
        if !path.is_file() {
            let shown =
                file.path().parent().map_or(Path::new(name).to_path_buf(), |d| d.join(name));
            out.push(Diagnostic::error(
                e.value_location.clone(),
                format!("pHelmIvP: behaviors file {} not found", shown.display()),
            ));
        }
    }
    out
}

/// The sectors of the mission's pSectorSense block, if it has one that reads.
pub fn sensor_sectors(file: &MoosFile) -> Option<SensorSectors> {
    let block = file.process_config(SENSE_NAME)?;
    let cfg = extract::<SenseAppConfig>(block).ok()?.value;
    Some(SensorSectors {
        swimmer_sectors: cfg.sensor.swimmer_sectors,
        vehicle_sectors: cfg.sensor.vehicle_sectors,
        sense_vehicles: cfg.sensor.sense_vehicles,
        block: block.location.to_string(),
    })
}

/// What `mmocic check` checks.
#[derive(Debug, Clone, Default)]
pub struct CheckRequest {
    /// The files (.moos, .bhv), in order.
    pub files: Vec<PathBuf>,
    /// nsplug macros (`VAR=VAL`).
    pub macros: Vec<String>,
    /// nsplug include directories.
    pub paths: Vec<String>,
    /// Grammar only (files for apps/behaviors we do not provide still pass), and no
    /// behavior files followed from a mission.
    pub syntax_only: bool,
}

/// Checks each file of `req` and, after each mission (not `syntax_only`), the behavior files
/// its pHelmIvP block names (each once, and none given on the command line), over that
/// helm's domain and the mission's pSectorSense sectors. `report(file, problems)` is told of
/// each file checked, in order. Returns whether any problem is an error.
///
/// Behavior types and parameters are validated by the helm's own behaviors (over the
/// mission's default domain unless a pHelmIvP block names one), app blocks by each app's
/// own configuration reader ([`app_registry`]).
pub fn check_files(req: &CheckRequest, report: &mut dyn FnMut(&Path, &[Diagnostic])) -> bool {
    let apps = app_registry();
    let given: Vec<PathBuf> = req.files.iter().map(|f| canonical(f)).collect();
    let mut followed: Vec<PathBuf> = Vec::new();
    let mut any_error = false;
    for f in &req.files {
        // A .bhv file's relative network names resolve against its own folder.
        let registry = CheckRegistry::in_mission(
            Some(folder_of(f)),
            behaviors::check_registry::default_domain(),
            None,
        );
        let opts = CheckOptions {
            syntax_only: req.syntax_only,
            macros: req.macros.clone(),
            paths: req.paths.clone(),
            behaviors: Some(&registry),
            apps: Some(&apps),
        };
        let diags = check_file(f, &opts);
        report(f, &diags);
        any_error |= has_errors(&diags);
        tracing::debug!(file = %f.display(), problems = diags.len(), "checked");
        if req.syntax_only || FileKind::of(f) != Some(FileKind::Moos) {
            continue;
        }
        // The .bhv files a pHelmIvP block names, checked over that helm's domain.
        // (A missing one was reported by the pHelmIvP check.)
        for HelmBhv { path, domain, sensor } in helm_behavior_files(f, &req.macros, &req.paths) {
            let key = canonical(&path);
            if given.contains(&key) || followed.contains(&key) {
                continue;
            }
            followed.push(key);
            // Networks resolve against the mission's folder, as the helm does.
            let reg = CheckRegistry::in_mission(Some(folder_of(f)), domain, sensor);
            let o = CheckOptions {
                syntax_only: false,
                macros: req.macros.clone(),
                paths: req.paths.clone(),
                behaviors: Some(&reg),
                apps: None,
            };
            let diags = check_file(&path, &o);
            report(&path, &diags);
            any_error |= has_errors(&diags);
            tracing::debug!(file = %path.display(), problems = diags.len(), "checked (behaviors of pHelmIvP)");
        }
    }
    any_error
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// A `behaviors = FILE` of a pHelmIvP block: the file (relative names are relative to the
/// .moos file's folder, where pHelmIvP is launched), the helm's domain and the mission's
/// pSectorSense sectors.
struct HelmBhv {
    path: PathBuf,
    domain: IvPDomain,
    sensor: Option<SensorSectors>,
}

/// The behavior files named by the pHelmIvP block of `moos` (after nsplug with `macros` when
/// the file is a template). Problems of the .moos file itself were already reported.
fn helm_behavior_files(moos: &Path, macros: &[String], paths: &[String]) -> Vec<HelmBhv> {
    let Ok(bytes) = std::fs::read(moos) else { return Vec::new() };
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let dir = moos.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let source = if looks_like_template(&text, FileKind::Moos) || !macros.is_empty() {
        let mut n = Nsplug::new().with_base_dir(dir);
        for m in macros {
            n.define_arg(m);
        }
        for p in paths {
            n.add_path(p);
        }
        match n.expand_str(&text, moos) {
            Ok(e) => e.to_text(),
            Err(_) => return Vec::new(),
        }
    } else {
        text
    };
    let opts = ReadOptions { use_env: true, ..ReadOptions::default() };
    let (file, _) = MoosFile::parse_diagnostics(&source, moos, &opts);
    let Some(pc) = file.process_config("pHelmIvP") else { return Vec::new() };
    let cfg = HelmConfig::from_process_config(pc);
    // A domain line the helm refused was reported with the pHelmIvP block; the behaviors
    // are then checked over the mission's default domain (not reported a second time).
    let refused = pc
        .get_all("domain")
        .any(|d| cfg.warnings.iter().any(|w| w.location.as_ref() == Some(&d.location)));
    let domain = if cfg.domain.is_empty() || refused {
        behaviors::check_registry::default_domain()
    } else {
        cfg.domain.clone()
    };
    let sensor = sensor_sectors(&file);
    let mut out = Vec::new();
    for e in pc.get_all("behaviors") {
        let name = e.spaced.trim();
        if name.is_empty() {
            continue;
        }
        let path = crate::helm_app::resolve_bhv_path(moos, Path::new(name));
        if path.is_file() {
            out.push(HelmBhv { path, domain: domain.clone(), sensor: sensor.clone() });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `check_files` reports the mission and then the behavior file its pHelmIvP names
    /// (once, even when it is given too), as `mmocic check` prints them.
    #[test]
    fn issue_17_check_files_follows_the_helms_behavior_files_once() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions/minimal");
        let (moos, bhv) = (dir.join("minimal.moos"), dir.join("minimal.bhv"));
        let mut seen = Vec::new();
        let req = CheckRequest { files: vec![moos.clone()], ..CheckRequest::default() };
        let errors = check_files(&req, &mut |f, d| seen.push((f.to_path_buf(), d.len())));
        assert!(!errors, "{seen:?}");
        assert_eq!(seen.len(), 2, "{seen:?}");
        assert_eq!(seen[0].0, moos);
        assert_eq!(canonical(&seen[1].0), canonical(&bhv));
        // Given as well: checked once, where it was given.
        seen.clear();
        let req = CheckRequest { files: vec![moos.clone(), bhv.clone()], ..req };
        check_files(&req, &mut |f, d| seen.push((f.to_path_buf(), d.len())));
        assert_eq!(seen.iter().map(|s| s.0.clone()).collect::<Vec<_>>(), vec![moos, bhv]);
        // Grammar only: no behavior file followed.
        seen.clear();
        let req = CheckRequest { files: req.files[..1].to_vec(), syntax_only: true, ..req };
        check_files(&req, &mut |f, d| seen.push((f.to_path_buf(), d.len())));
        assert_eq!(seen.len(), 1, "{seen:?}");
    }
}
