//! `mmocic`: one binary for every tool and app of the project (see `../shared/spec/cli.md`).
//!
//! This file only dispatches on the first argument; each area owns one module that parses its
//! own flags (so MOOS-style flags such as `--moos_port=N` can be accepted verbatim).

mod cmd_alog;
mod cmd_apps;
mod cmd_db;
mod cmd_files;
mod cmd_helm;
mod cmd_ivp;
mod cmd_launch;
mod cmd_moos;
mod cmd_run;
mod cmd_train;
mod cmd_view;
mod logging;

use std::process::ExitCode;

/// A subcommand: its name, a one-line summary and the function that runs it.
struct Command {
    name: &'static str,
    summary: &'static str,
    run: fn(&[String]) -> anyhow::Result<ExitCode>,
}

const COMMANDS: &[Command] = &[
    Command { name: "db", summary: "standalone MOOSDB", run: cmd_moos::db },
    Command {
        name: "poke",
        summary: "write variables to a MOOSDB (like uPokeDB)",
        run: cmd_moos::poke,
    },
    Command {
        name: "scope",
        summary: "watch variables in a MOOSDB (like uXMS)",
        run: cmd_moos::scope,
    },
    Command {
        name: "bench-db",
        summary: "load generator against any MOOSDB",
        run: cmd_moos::bench_db,
    },
    Command {
        name: "check",
        summary: "parse and validate .moos and .bhv files",
        run: cmd_files::check,
    },
    Command {
        name: "nsplug",
        summary: "nsplug-compatible macro expansion",
        run: cmd_files::nsplug,
    },
    Command { name: "ivp", summary: "IvP function tools: eval, solve, zaic", run: cmd_ivp::run },
    Command { name: "sim", summary: "uSimMarineV22 stand-in", run: cmd_apps::sim },
    Command { name: "pid", summary: "pMarinePIDV22 stand-in", run: cmd_apps::pid },
    Command { name: "report", summary: "pNodeReporter stand-in", run: cmd_apps::report },
    Command { name: "contacts", summary: "pContactMgrV20 stand-in", run: cmd_apps::contacts },
    Command { name: "comms", summary: "uFldNodeComms stand-in", run: cmd_apps::comms },
    Command { name: "rescue", summary: "uFldRescueMgr stand-in", run: cmd_apps::rescue },
    Command {
        name: "collisions",
        summary: "uFldCollisionDetect stand-in",
        run: cmd_apps::collisions,
    },
    Command { name: "cbf", summary: "pCBF stand-in", run: cmd_apps::cbf },
    Command { name: "bridge", summary: "pMOOSBridge stand-in", run: cmd_apps::bridge },
    Command { name: "log", summary: "pLogger stand-in (.alog files)", run: cmd_apps::log },
    Command { name: "alog", summary: "alog tools: grep, clip, csv, info", run: cmd_alog::alog },
    Command { name: "view", summary: "pMarineViewer-like browser viewer", run: cmd_view::view },
    Command { name: "helm", summary: "pHelmIvP-like IvP helm", run: cmd_helm::helm },
    Command { name: "sense", summary: "pSectorSense stand-in", run: cmd_helm::sense },
    Command {
        name: "run",
        summary: "fast in-process missions with the paper's metrics",
        run: cmd_run::run,
    },
    Command { name: "launch", summary: "pAntler-like mission launcher", run: cmd_launch::launch },
    Command { name: "train", summary: "cooperative coevolution", run: cmd_train::train },
    Command { name: "sweep", summary: "zero-shot weight sweep", run: cmd_train::sweep },
    Command {
        name: "plot",
        summary: "training curves, Pareto fronts, trajectories",
        run: cmd_train::plot,
    },
];

fn usage() -> String {
    let mut s = String::from(
        "usage: mmocic <COMMAND> [ARGS...]   (mmocic <COMMAND> --help)\n\ncommands:\n",
    );
    for c in COMMANDS {
        s.push_str(&format!("  {:<10} {}\n", c.name, c.summary));
    }
    s
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let Some(name) = args.get(1) else {
        eprint!("{}", usage());
        return ExitCode::from(2);
    };
    if name == "--help" || name == "-h" || name == "help" {
        print!("{}", usage());
        return ExitCode::SUCCESS;
    }
    // `-v`, `-V` and `--version` mean the same everywhere (MOOS apps use `-v`).
    let is_version = |a: &str| a == "--version" || a == "-V" || a == "-v";
    if is_version(name) {
        println!("mmocic {}", env!("CARGO_PKG_VERSION"));
        return ExitCode::SUCCESS;
    }
    if let Some(cmd) = COMMANDS.iter().find(|c| c.name == name) {
        // The apps answer it themselves (with their MOOS name, as MOOS apps do).
        const OWN_VERSION: &[&str] = &[
            "sim",
            "log",
            "pid",
            "report",
            "contacts",
            "comms",
            "rescue",
            "collisions",
            "cbf",
            "bridge",
            "log",
            "helm",
            "sense",
            "nsplug",
            "log",
        ];
        if args.len() == 3 && is_version(&args[2]) && !OWN_VERSION.contains(&name.as_str()) {
            println!("mmocic {name} {}", env!("CARGO_PKG_VERSION"));
            return ExitCode::SUCCESS;
        }
        // args[1] is the subcommand name; clap-style parsers expect it as argv[0].
        return match (cmd.run)(&args[1..]) {
            Ok(code) => code,
            Err(e) => {
                eprintln!("mmocic {name}: error: {e:#}");
                ExitCode::FAILURE
            }
        };
    }
    eprintln!("mmocic: unknown command '{name}'\n\n{}", usage());
    ExitCode::from(2)
}
