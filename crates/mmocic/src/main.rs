//! `mmocic`: one binary for every tool and app of the project (see `../shared/spec/cli.md`).
//!
//! This file only dispatches on the first argument; each area owns one module that parses its
//! own flags (so MOOS-style flags such as `--moos_port=N` can be accepted verbatim).

mod app_table;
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
mod setup;

use std::process::ExitCode;

/// A tool (a subcommand that is not one of the MOOS apps of [`app_table::APPS`]): its name, a
/// one-line summary and the function that runs it.
struct Command {
    name: &'static str,
    summary: &'static str,
    run: fn(&[String]) -> anyhow::Result<ExitCode>,
}

const COMMANDS: &[Command] = &[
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
    Command { name: "alog", summary: "alog tools: grep, clip, csv, info", run: cmd_alog::alog },
    Command { name: "view", summary: "pMarineViewer-like browser viewer", run: cmd_view::view },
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

/// Tools that answer `--version` themselves (as the apps with `own_version` do).
const TOOLS_WITH_OWN_VERSION: &[&str] = &["nsplug"];

fn usage() -> String {
    let mut s = String::from(
        "usage: mmocic <COMMAND> [ARGS...]   (mmocic <COMMAND> --help)\n\ncommands:\n",
    );
    for c in COMMANDS {
        s.push_str(&format!("  {:<10} {}\n", c.name, c.summary));
    }
    s.push_str("\nMOOS apps (run by `mmocic launch` for the originals they stand in for):\n");
    for a in app_table::APPS {
        s.push_str(&format!("  {:<10} {}\n", a.command, a.listing()));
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
    let found = match app_table::by_command(name) {
        Some(a) => Some((a.run, a.own_version)),
        None => COMMANDS
            .iter()
            .find(|c| c.name == name)
            .map(|c| (c.run, TOOLS_WITH_OWN_VERSION.contains(&c.name))),
    };
    if let Some((run, own_version)) = found {
        // The apps answer it themselves (with their MOOS name, as MOOS apps do).
        if args.len() == 3 && is_version(&args[2]) && !own_version {
            println!("mmocic {name} {}", env!("CARGO_PKG_VERSION"));
            return ExitCode::SUCCESS;
        }
        // args[1] is the subcommand name; clap-style parsers expect it as argv[0].
        return match run(&args[1..]) {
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
