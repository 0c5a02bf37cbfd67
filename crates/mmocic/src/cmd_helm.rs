//! `mmocic helm` (pHelmIvP) and `mmocic sense` (pSectorSense): cli.md "Apps".
//!
//! Both follow MOOS-IvP app conventions: `APP MISSION.moos [ALIAS] [--alias=NAME]
//! [--moos_KEY=VALUE ...]`, `--help`, `--example`, `--interface`, `--version`. The default MOOS
//! name and `ProcessConfig` block is the original's name; ALIAS overrides both.

use crate::setup::{self, Threads};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use mission_files::moos::MoosFile;
use missions::geodesy::Geodesy;
use missions::helm_app::{self, HelmApp, HelmAppOptions};
use missions::sense_app::{self, SenseApp};
use moos_bridge::app::{run_app, termination_signal, AppSettings, Launch, MoosApp, ProcessConfig};

/// What an app's command line asked for.
enum Action {
    /// Print and exit successfully.
    Print(String),
    /// Run with these (MOOS-convention) arguments.
    Run(Vec<String>),
}

/// Common flags: `--help/-h`, `--example/-e`, `--interface/-i`, `--version/-v`, and
/// `--alias=NAME` (turned into `--moos_app_name`/`--moos_name`).
fn common_flags(args: &[String], help: &str, example: &str, interface: &str, app: &str) -> Action {
    let mut rest = Vec::new();
    for a in args {
        match a.as_str() {
            "--help" | "-h" => return Action::Print(help.to_string()),
            "--example" | "-e" => return Action::Print(example.to_string()),
            "--interface" | "-i" => return Action::Print(interface.to_string()),
            "--version" | "-v" | "-V" => {
                return Action::Print(format!("{app} (mmocic {})\n", env!("CARGO_PKG_VERSION")))
            }
            _ => {}
        }
        if let Some(alias) = a.strip_prefix("--alias=") {
            rest.push(format!("--moos_app_name={alias}"));
            rest.push(format!("--moos_name={alias}"));
        } else {
            rest.push(a.clone());
        }
    }
    Action::Run(rest)
}

fn check_extra(launch: &Launch, cmd: &str) -> anyhow::Result<()> {
    if let Some(x) = launch.extra.first() {
        bail!("unknown argument '{x}' (see mmocic {cmd} --help)");
    }
    if launch.mission.is_none() {
        bail!("a mission file is required: mmocic {cmd} MISSION.moos [ALIAS] (see --help)");
    }
    Ok(())
}

/// Run `app` until Ctrl-C / SIGTERM or a fatal error.
fn run<A: MoosApp + 'static>(
    app: A,
    settings: AppSettings,
    block: ProcessConfig,
) -> anyhow::Result<ExitCode> {
    let rt = setup::runtime(Threads::Two)?;
    let name = settings.app_name.clone();
    rt.block_on(run_app(app, settings, block, termination_signal()))
        .with_context(|| format!("{name} stopped"))?;
    Ok(ExitCode::SUCCESS)
}

const HELM_HELP: &str = "\
Usage: mmocic helm MISSION.moos [ALIAS] [FILE.bhv ...] [NAME=VALUE ...] [OPTIONS]

pHelmIvP-like IvP helm: runs the behaviors of the .bhv files named by the block's
`behaviors =` lines (relative to the mission file's folder) and publishes the decisions
(DESIRED_HEADING, DESIRED_SPEED, ...) and the IVPHELM_* reports. The MOOS name and the
ProcessConfig block read are `pHelmIvP` unless ALIAS (or --alias=NAME) says otherwise.
Configuration problems are printed as FILE:LINE:COL and put the helm in MALCONFIG, as
pHelmIvP does (it runs on but never drives).

Arguments:
  FILE.bhv          extra behavior files (as pHelmIvP's [BEHAVIOR FILES])
  NAME=VALUE        nsplug macros for .moos / .bhv files that are templates

Options:
  --alias=NAME      run under this MOOS name and read this ProcessConfig block
  --strict          refuse to start (exit 1) instead of running MALCONFIG
  --verbose=SETTING accepted for pHelmIvP compatibility (terminal output only; ignored)
  --example, -e     print an example ProcessConfig block
  --interface, -i   print the subscriptions and publications
  --help, -h        this text
  --version, -v     the version
  --moos_host=H --moos_port=P --moos_time_warp=W --moos_app_tick=N ...  MOOS overrides
";

const SENSE_HELP: &str = "\
Usage: mmocic sense MISSION.moos [ALIAS] [OPTIONS]

pSectorSense stand-in (the authors' sector sensor): publishes SECTOR_SENSOR_READING from
the swimmer alerts, the rescued swimmers, the own NAV_* and (with sense_vehicles) the other
vehicles' NODE_REPORTs. The MOOS name and the ProcessConfig block read are `pSectorSense`
unless ALIAS (or --alias=NAME) says otherwise.

Options:
  --alias=NAME      run under this MOOS name and read this ProcessConfig block
  --example, -e     print an example ProcessConfig block
  --interface, -i   print the subscriptions and publications
  --help, -h        this text
  --version, -v     the version
  --moos_host=H --moos_port=P --moos_time_warp=W --moos_app_tick=N ...  MOOS overrides
";

fn is_macro_word(w: &str) -> bool {
    !w.starts_with('-')
        && w.split_once('=').is_some_and(|(k, _)| {
            !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        })
}

/// `mmocic helm MISSION.moos [ALIAS] ...`
pub(crate) fn helm(args: &[String]) -> anyhow::Result<ExitCode> {
    let args = match common_flags(
        &args[1.min(args.len())..],
        HELM_HELP,
        helm_app::EXAMPLE,
        helm_app::INTERFACE,
        helm_app::APP_NAME,
    ) {
        Action::Print(s) => {
            print!("{s}");
            return Ok(ExitCode::SUCCESS);
        }
        Action::Run(a) => a,
    };
    let mut strict = false;
    let mut opts = HelmAppOptions::default();
    let mut moos_args = Vec::new();
    for a in args {
        if a == "--strict" {
            strict = true;
        } else if a.starts_with("--verbose=") {
            // pHelmIvP's terminal verbosity; this helm reports through stderr logging only.
        } else if !a.starts_with('-') && a.ends_with(".bhv") {
            opts.extra_bhv_files.push(PathBuf::from(&a));
        } else if is_macro_word(&a) {
            opts.macros.push(a);
        } else {
            moos_args.push(a);
        }
    }
    let launch = Launch::from_args(helm_app::APP_NAME, &moos_args)?;
    check_extra(&launch, "helm")?;
    setup::logging(setup::APPS);
    let path = launch.mission.clone().unwrap_or_default();
    let mission = read_mission(&path, &opts.macros)?;
    let (settings, block) = launch.settings_from(Some(&mission))?;
    let app = HelmApp::new(mission, &settings.app_name, &settings.moos_name, opts).strict(strict);
    run(app, settings, block)
}

fn read_mission(path: &std::path::Path, macros: &[String]) -> anyhow::Result<MoosFile> {
    let file = if macros.is_empty() {
        MoosFile::read(path)
    } else {
        let m: Vec<&str> = macros.iter().map(String::as_str).collect();
        MoosFile::read_template(path, &m)
    };
    // The error text already names the file, line and cause.
    file.map_err(|e| anyhow::anyhow!("{e}"))
}

/// `mmocic sense MISSION.moos [ALIAS] ...`
pub(crate) fn sense(args: &[String]) -> anyhow::Result<ExitCode> {
    let args = match common_flags(
        &args[1.min(args.len())..],
        SENSE_HELP,
        sense_app::EXAMPLE,
        sense_app::INTERFACE,
        crate::app_table::SENSE.moos_name,
    ) {
        Action::Print(s) => {
            print!("{s}");
            return Ok(ExitCode::SUCCESS);
        }
        Action::Run(a) => a,
    };
    let launch = Launch::from_args(crate::app_table::SENSE.moos_name, &args)?;
    check_extra(&launch, "sense")?;
    setup::logging(setup::APPS);
    let path = launch.mission.clone().unwrap_or_default();
    let mission = read_mission(&path, &[])?;
    let (settings, block) = launch.settings_from(Some(&mission))?;
    if mission.process_config(&settings.app_name).is_none() {
        bail!("{}: no ProcessConfig = {} block", path.display(), settings.app_name);
    }
    // The origin is only needed for node reports that carry LAT/LON without X/Y (0 if absent).
    let geo =
        Geodesy::new(mission.lat_origin()?.unwrap_or(0.0), mission.long_origin()?.unwrap_or(0.0));
    run(SenseApp::new(geo), settings, block)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn flags_and_words() {
        match common_flags(&words(&["m.moos", "--alias=helm2"]), "H", "E", "I", "pHelmIvP") {
            Action::Run(a) => {
                assert_eq!(a, words(&["m.moos", "--moos_app_name=helm2", "--moos_name=helm2"]))
            }
            Action::Print(_) => panic!("expected a run"),
        }
        for (flag, want) in [("-e", "E"), ("--interface", "I"), ("--help", "H")] {
            match common_flags(&words(&["m.moos", flag]), "H", "E", "I", "pHelmIvP") {
                Action::Print(s) => assert_eq!(s, want),
                Action::Run(_) => panic!("expected a print for {flag}"),
            }
        }
        assert!(is_macro_word("VNAME=abe") && is_macro_word("SPD="));
        assert!(!is_macro_word("--moos_port=9000") && !is_macro_word("m.moos"));
        assert!(!is_macro_word("a b=c"));
        let l = Launch::from_args("pHelmIvP", &words(&["m.moos", "pHelmIvP_abe"])).expect("args");
        assert_eq!(l.app_name, "pHelmIvP_abe");
        assert!(check_extra(&l, "helm").is_ok());
        let l = Launch::from_args("pHelmIvP", &words(&["--nope"])).expect("args");
        assert!(check_extra(&l, "helm").is_err());
    }
}
