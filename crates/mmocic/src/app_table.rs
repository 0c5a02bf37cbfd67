//! The one table of the MOOS apps this binary stands in for: each app's original MOOS name,
//! our subcommand, what it does and the function that runs it. `main.rs` dispatches and lists
//! the apps from it, every app's `--help` and `--version` take their names and summary from it,
//! and `mmocic launch` runs an Antler `Run` line naming one of them as our subcommand.

use std::process::ExitCode;

use missions::apps;

use crate::{cmd_apps, cmd_helm, cmd_moos};

/// One app: the original we stand in for and our subcommand.
pub(crate) struct App {
    /// The original's MOOS name (what an Antler `Run` line names; the default block and
    /// MOOS name of the app).
    pub moos_name: &'static str,
    /// Our subcommand.
    pub command: &'static str,
    /// What it does (one line, lower case).
    pub summary: &'static str,
    /// The app answers `--version` itself, with its MOOS name, as MOOS apps do.
    pub own_version: bool,
    /// Runs the subcommand (`args[0]` is the subcommand's name).
    pub run: fn(&[String]) -> anyhow::Result<ExitCode>,
}

impl App {
    /// The line of `mmocic --help`.
    pub(crate) fn listing(&self) -> String {
        format!("{} ({} stand-in)", self.summary, self.moos_name)
    }
}

/// `mmocic db`.
pub(crate) const DB: App = App {
    moos_name: "MOOSDB",
    command: "db",
    summary: "MOOS database server",
    own_version: false,
    run: cmd_moos::db,
};

/// `mmocic helm`.
pub(crate) const HELM: App = App {
    moos_name: missions::helm_app::APP_NAME,
    command: "helm",
    summary: "IvP helm",
    own_version: true,
    run: cmd_helm::helm,
};

/// `mmocic sim`.
pub(crate) const SIM: App = App {
    moos_name: apps::sim::MOOS_NAME,
    command: "sim",
    summary: "vehicle simulator with optional embedded PID",
    own_version: true,
    run: cmd_apps::sim,
};

/// `mmocic report`.
pub(crate) const REPORT: App = App {
    moos_name: apps::report::MOOS_NAME,
    command: "report",
    summary: "node reports of this vehicle",
    own_version: true,
    run: cmd_apps::report,
};

/// `mmocic contacts`.
pub(crate) const CONTACTS: App = App {
    moos_name: apps::contacts::MOOS_NAME,
    command: "contacts",
    summary: "contact manager",
    own_version: true,
    run: cmd_apps::contacts,
};

/// `mmocic sense`.
pub(crate) const SENSE: App = App {
    moos_name: missions::check::SENSE_NAME,
    command: "sense",
    summary: "the authors' sector sensor",
    own_version: true,
    run: cmd_helm::sense,
};

/// `mmocic comms`.
pub(crate) const COMMS: App = App {
    moos_name: apps::comms::MOOS_NAME,
    command: "comms",
    summary: "shoreside node report relay",
    own_version: true,
    run: cmd_apps::comms,
};

/// `mmocic rescue`.
pub(crate) const RESCUE: App = App {
    moos_name: apps::rescue::MOOS_NAME,
    command: "rescue",
    summary: "shoreside swimmer rescue manager",
    own_version: true,
    run: cmd_apps::rescue,
};

/// `mmocic collisions`.
pub(crate) const COLLISIONS: App = App {
    moos_name: apps::collisions::MOOS_NAME,
    command: "collisions",
    summary: "shoreside collision / near-miss detector",
    own_version: true,
    run: cmd_apps::collisions,
};

/// `mmocic cbf`.
pub(crate) const CBF: App = App {
    moos_name: "pCBF",
    command: "cbf",
    summary: "control-barrier-function safety filter",
    own_version: true,
    run: cmd_apps::cbf,
};

/// `mmocic bridge`.
pub(crate) const BRIDGE: App = App {
    moos_name: apps::bridge::MOOS_NAME,
    command: "bridge",
    summary: "forwards variables between MOOS communities",
    own_version: true,
    run: cmd_apps::bridge,
};

/// `mmocic pid`.
pub(crate) const PID: App = App {
    moos_name: apps::pid::MOOS_NAME,
    command: "pid",
    summary: "heading/speed/depth PID",
    own_version: true,
    run: cmd_apps::pid,
};

/// `mmocic log`.
pub(crate) const LOG: App = App {
    moos_name: apps::logger::MOOS_NAME,
    command: "log",
    summary: "the community's asynchronous log (.alog)",
    own_version: true,
    run: cmd_apps::log,
};

/// Every app, in the launcher's order (the MOOSDB first).
pub(crate) const APPS: &[&App] = &[
    &DB,
    &HELM,
    &SIM,
    &REPORT,
    &CONTACTS,
    &SENSE,
    &COMMS,
    &RESCUE,
    &COLLISIONS,
    &CBF,
    &BRIDGE,
    &PID,
    &LOG,
];

/// The app standing in for the original named `moos_name`.
pub(crate) fn by_moos_name(moos_name: &str) -> Option<&'static App> {
    APPS.iter().copied().find(|a| a.moos_name == moos_name)
}

/// The app of subcommand `command`.
pub(crate) fn by_command(command: &str) -> Option<&'static App> {
    APPS.iter().copied().find(|a| a.command == command)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_17_one_app_table_names_each_app_and_original_once() {
        for (i, a) in APPS.iter().enumerate() {
            for b in &APPS[i + 1..] {
                assert_ne!(a.command, b.command);
                assert_ne!(a.moos_name, b.moos_name);
            }
            assert_eq!(by_command(a.command).map(|b| b.moos_name), Some(a.moos_name));
            assert_eq!(by_moos_name(a.moos_name).map(|b| b.command), Some(a.command));
        }
        assert_eq!(APPS[0].moos_name, "MOOSDB", "the launcher lists the DB first");
        assert!(by_moos_name("pNoSuchApp").is_none());
    }
}
