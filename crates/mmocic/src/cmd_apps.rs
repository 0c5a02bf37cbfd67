//! The world apps: `mmocic sim | pid | report | contacts | comms | rescue | collisions | cbf |
//! bridge | log` (cli.md "Apps"), stand-ins for uSimMarineV22, pMarinePIDV22, pNodeReporter,
//! pContactMgrV20, uFldNodeComms, uFldRescueMgr, uFldCollisionDetect, pCBF and pMOOSBridge.
//!
//! Command line, MOOS style: `mmocic CMD [MISSION.moos] [ALIAS] [--alias=NAME]
//! [--moos_KEY=VALUE ...]`; `--help`, `--example` (the complete ProcessConfig block with
//! defaults), `--interface` (what the app subscribes to and publishes), `--version`. The
//! default block and MOOS name is the original's; ALIAS overrides both.

use crate::setup::{self, Threads};
use std::process::ExitCode;

use crate::app_table::{self, App};
use anyhow::{bail, Context};
use mission_files::moos::MoosFile;
use missions::apps::{self, MissionContext};
use missions::cbf::{self, CbfApp};
use moos_bridge::app::{run_app, termination_signal, AppSettings, Launch, MoosApp, ProcessConfig};

/// An app's texts: its names and summary from the app table, its example block and
/// interface from the app.
struct Texts {
    app: &'static App,
    example: fn() -> String,
    interface: fn() -> String,
}

impl Texts {
    fn moos_name(&self) -> &'static str {
        self.app.moos_name
    }
    fn command(&self) -> &'static str {
        self.app.command
    }
}

fn help(t: &Texts) -> String {
    format!(
        "mmocic {cmd}: {summary} ({name} stand-in)\n\n\
         usage: mmocic {cmd} MISSION.moos [ALIAS] [--alias=NAME] [--moos_KEY=VALUE ...]\n\n\
         Reads `ProcessConfig = {name}` (or ALIAS) from MISSION.moos and connects to the\n\
         mission's MOOSDB (ServerHost, ServerPort, MOOSTimeWarp) under that name.\n\n\
         options:\n  \
         --example, -e      print a complete ProcessConfig block with the defaults\n  \
         --interface, -i    print what the app subscribes to and publishes\n  \
         --alias=NAME       block and MOOS name (same as the ALIAS argument)\n  \
         --moos_host=H --moos_port=P --moos_time_warp=W --moos_app_tick=F\n  \
         --moos_iterate_mode=0|1|2 --moos_name=N --moos_app_name=N\n  \
         --version, -v      print the version\n  \
         --help, -h         this text\n",
        cmd = t.command(),
        summary = t.app.summary,
        name = t.moos_name(),
    )
}

enum Action {
    Print(String),
    Run(Vec<String>),
}

fn common_flags(args: &[String], t: &Texts) -> Action {
    let mut rest = Vec::new();
    for a in args {
        match a.as_str() {
            "--help" | "-h" => return Action::Print(help(t)),
            "--example" | "-e" => return Action::Print((t.example)()),
            "--interface" | "-i" => return Action::Print((t.interface)()),
            "--version" | "-v" | "-V" => {
                return Action::Print(format!(
                    "{} (mmocic {})\n",
                    t.moos_name(),
                    env!("CARGO_PKG_VERSION")
                ))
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

/// Parsed command line plus the mission: settings, block, globals.
struct Loaded {
    launch: Launch,
    file: MoosFile,
    settings: AppSettings,
    block: ProcessConfig,
    ctx: MissionContext,
}

fn load(t: &Texts, args: &[String]) -> anyhow::Result<Result<Loaded, ExitCode>> {
    let rest = match common_flags(args, t) {
        Action::Print(s) => {
            print!("{s}");
            return Ok(Err(ExitCode::SUCCESS));
        }
        Action::Run(r) => r,
    };
    let launch = Launch::from_args(t.moos_name(), &rest)?;
    if let Some(x) = launch.extra.first() {
        bail!("unknown argument '{x}' (see mmocic {} --help)", t.command());
    }
    let Some(path) = launch.mission.clone() else {
        bail!(
            "a mission file is required: mmocic {} MISSION.moos [ALIAS] (see --help)",
            t.command()
        );
    };
    let file = MoosFile::read(&path).with_context(|| format!("reading {}", path.display()))?;
    let (settings, block) = launch.settings_from(Some(&file))?;
    if file.process_config(&launch.app_name).is_none() {
        tracing::warn!(
            "{}: no ProcessConfig = {} block, running with defaults",
            path.display(),
            launch.app_name
        );
    }
    let ctx = MissionContext::from_file(Some(&file))?;
    Ok(Ok(Loaded { launch, file, settings, block, ctx }))
}

fn run_generic<A: MoosApp + 'static>(
    t: &Texts,
    args: &[String],
    make: fn(MissionContext) -> A,
) -> anyhow::Result<ExitCode> {
    setup::logging(setup::APPS);
    let l = match load(t, &args[1..])? {
        Ok(l) => l,
        Err(code) => return Ok(code),
    };
    let app = make(l.ctx);
    let rt = setup::runtime(Threads::Two)?;
    rt.block_on(run_app(app, l.settings, l.block, termination_signal()))
        .with_context(|| format!("{} ({})", l.launch.app_name, t.moos_name()))?;
    Ok(ExitCode::SUCCESS)
}

const SIM: Texts = Texts {
    app: &app_table::SIM,
    example: apps::sim::example_block,
    interface: apps::sim::interface_text,
};

/// `mmocic sim`: uSimMarineV22.
pub(crate) fn sim(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&SIM, args, apps::sim::SimMoosApp::new)
}

const PID: Texts = Texts {
    app: &app_table::PID,
    example: apps::pid::example_block,
    interface: apps::pid::interface_text,
};

/// `mmocic pid`: pMarinePIDV22.
pub(crate) fn pid(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&PID, args, |_| apps::pid::PidApp::new())
}

const REPORT: Texts = Texts {
    app: &app_table::REPORT,
    example: apps::report::example_block,
    interface: apps::report::interface_text,
};

/// `mmocic report`: pNodeReporter.
pub(crate) fn report(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&REPORT, args, apps::report::ReportApp::new)
}

const CONTACTS: Texts = Texts {
    app: &app_table::CONTACTS,
    example: apps::contacts::example_block,
    interface: apps::contacts::interface_text,
};

/// `mmocic contacts`: pContactMgrV20.
pub(crate) fn contacts(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&CONTACTS, args, apps::contacts::ContactsApp::new)
}

const COMMS: Texts = Texts {
    app: &app_table::COMMS,
    example: apps::comms::example_block,
    interface: apps::comms::interface_text,
};

/// `mmocic comms`: uFldNodeComms.
pub(crate) fn comms(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&COMMS, args, apps::comms::CommsApp::new)
}

const RESCUE: Texts = Texts {
    app: &app_table::RESCUE,
    example: apps::rescue::example_block,
    interface: apps::rescue::interface_text,
};

/// `mmocic rescue`: uFldRescueMgr.
pub(crate) fn rescue(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&RESCUE, args, apps::rescue::RescueApp::new)
}

const COLLISIONS: Texts = Texts {
    app: &app_table::COLLISIONS,
    example: apps::collisions::example_block,
    interface: apps::collisions::interface_text,
};

/// `mmocic collisions`: uFldCollisionDetect.
pub(crate) fn collisions(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&COLLISIONS, args, |_| apps::collisions::CollisionsApp::new())
}

const CBF: Texts = Texts {
    app: &app_table::CBF,
    example: cbf::app::example_block,
    interface: cbf::app::interface_text,
};

/// `mmocic cbf`: pCBF (the vehicle name, to skip its own reports, is the Community).
pub(crate) fn cbf(args: &[String]) -> anyhow::Result<ExitCode> {
    run_generic(&CBF, args, |ctx| CbfApp::new(ctx.community))
}

const BRIDGE: Texts = Texts {
    app: &app_table::BRIDGE,
    example: apps::bridge::example_block,
    interface: apps::bridge::interface_text,
};

/// `mmocic bridge`: pMOOSBridge.
pub(crate) fn bridge(args: &[String]) -> anyhow::Result<ExitCode> {
    setup::logging(setup::APPS);
    let l = match load(&BRIDGE, &args[1..])? {
        Ok(l) => l,
        Err(code) => return Ok(code),
    };
    let cfg = apps::bridge::BridgeConfig::from_mission(Some(&l.file), &l.block)?;
    if cfg.routes.is_empty() {
        tracing::warn!("pMOOSBridge: no SHARE lines; waiting for PMB_REGISTER");
    }
    let rt = setup::runtime(Threads::Two)?;
    let report = rt
        .block_on(apps::bridge::run_bridge(
            cfg,
            &l.launch.app_name,
            l.settings.time_warp,
            termination_signal(),
        ))
        .context("pMOOSBridge")?;
    tracing::info!(forwarded = report.forwarded, routes = report.routes, "pMOOSBridge stopped");
    Ok(ExitCode::SUCCESS)
}

const LOG: Texts = Texts {
    app: &app_table::LOG,
    example: apps::logger::example_block,
    interface: apps::logger::interface_text,
};

/// `mmocic log`: pLogger (the mission file is copied beside the alog).
pub(crate) fn log(args: &[String]) -> anyhow::Result<ExitCode> {
    setup::logging(setup::APPS);
    let l = match load(&LOG, &args[1..])? {
        Ok(l) => l,
        Err(code) => return Ok(code),
    };
    let global = l.file.global("GlobalLogPath").map(|e| e.spaced.clone());
    let app = apps::logger::LoggerApp::new(Some(l.file.path().to_path_buf()), global);
    let rt = setup::runtime(Threads::Two)?;
    let app = rt
        .block_on(run_app(app, l.settings, l.block, termination_signal()))
        .with_context(|| format!("{} ({})", l.launch.app_name, LOG.moos_name()))?;
    tracing::info!(logged = app.logged(), "pLogger stopped");
    Ok(ExitCode::SUCCESS)
}
