//! `mmocic check`'s app side: every app's own `ProcessConfig` validation, so that `check`
//! refuses what `mmocic sim`, `helm`, `pid`, ... refuse, with the apps' own messages.
//!
//! [`app_registry`] maps each original's name (uSimMarineV22, pHelmIvP, ...) to the checks
//! its app runs at start-up: the [`FromProcessConfig`] reader of its configuration, plus for
//! pHelmIvP the helm's configuration warnings ([`crate::helm_app::helm_config`]) and the
//! `behaviors =` files, for uFldRescueMgr the `swim_file`. [`sensor_sectors`] gives the
//! sectors of a mission's pSectorSense (what a BHV_Neural_Network must read).

use std::path::Path;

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
