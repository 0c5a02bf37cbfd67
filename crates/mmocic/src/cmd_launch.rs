//! `mmocic launch MISSION.moos [MISSION2.moos ...] [VAR=VAL ...]`: pAntler-like launcher
//! (cli.md "Apps", moos-wire.md §14.5).
//!
//! For each mission file (one community each: vehicles and the shoreside in one launch):
//! nsplug-expand it when it is a template or macros are given (strict: an undefined macro is
//! an error), read its `ProcessConfig = ANTLER` block and start its `Run` lines. Every
//! community's MOOSDB is started first (all DBs before any app), then the apps in file order,
//! `MSBetweenLaunches` ms apart. A child's argv is pAntler's: `PROGRAM MISSION MOOSNAME
//! [args...] [ExtraProcessParams...]` (only `PROGRAM [extra]` with `InhibitMOOSParams`).
//!
//! Names we provide (the originals of [`app_table::APPS`]: MOOSDB, pHelmIvP, uSimMarineV22, ...)
//! run as subcommands of this very binary; any other name is looked up
//! in the Run line's `Path=`, the block's `ExecutablePath`, or `PATH`. Every program is resolved
//! before anything starts, so a missing one is a clear error naming its line.
//!
//! Ctrl-C / SIGTERM: every child gets SIGTERM (what pAntler sends), then SIGKILL after 5 s.
//!
//! Deviations: `NewConsole = true` does not open an xterm (the child shares our terminal);
//! children run in their mission file's folder (so relative `behaviors =`, `swim_file =` work
//! wherever `mmocic launch` is started); the expanded template is written next to the mission
//! as `.<name>.launch-<pid>.moos` and removed at the end; distributed/headless Antler and the
//! `--KEY=value` mission overloads are not supported.

use crate::setup::{self, Threads};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use missions::launch::{plan_mission, prepare, supervise, Ended, Planned};

use crate::app_table;

/// The launcher's help; the names this binary provides come from the app table, wrapped as
/// the rest of the text.
fn help() -> String {
    let mut provided = String::new();
    let mut line = String::from(" ");
    for a in app_table::APPS {
        let word = format!("{}={}", a.moos_name, a.command);
        if line.len() + 1 + word.len() > 92 {
            provided.push_str(&line);
            provided.push('\n');
            line = String::from(" ");
        }
        line.push(' ');
        line.push_str(&word);
    }
    provided.push_str(&line);
    format!(
        "mmocic launch: pAntler-like mission launcher\n\n\
usage: mmocic launch MISSION.moos [MISSION2.moos ...] [VAR=VAL ...] [--dry-run]\n\n\
Starts the ANTLER block of every mission (one MOOS community each): all MOOSDBs first, then\n\
the apps in file order, MSBetweenLaunches ms apart. VAR=VAL are nsplug macros (a template is\n\
expanded strictly: an undefined macro is an error). Names this binary provides run as its\n\
subcommands:\n{provided}\n\
any other name is run from Path=, ExecutablePath or PATH; a missing one is an error before\n\
anything starts. Ctrl-C / SIGTERM stops every child (SIGTERM, then SIGKILL after 5 s).\n\n\
options:\n  \
--dry-run    print the command lines (one per child, in launch order) and exit\n  \
--help, -h   this text\n"
    )
}

fn usage_error(msg: &str) -> anyhow::Result<ExitCode> {
    eprintln!("mmocic launch: {msg}\n\n{}", help());
    Ok(ExitCode::from(2))
}

/// `mmocic launch`.
pub(crate) fn launch(args: &[String]) -> anyhow::Result<ExitCode> {
    let mut missions = Vec::new();
    let mut macros = Vec::new();
    let mut dry_run = false;
    for a in &args[1..] {
        match a.as_str() {
            "--help" | "-h" => {
                print!("{}", help());
                return Ok(ExitCode::SUCCESS);
            }
            "--dry-run" => dry_run = true,
            s if s.starts_with('-') => return usage_error(&format!("unknown option '{s}'")),
            s if s.contains('=') && !Path::new(s).exists() => macros.push(s.to_string()),
            s => missions.push(PathBuf::from(s)),
        }
    }
    if missions.is_empty() {
        return usage_error("a mission file is required");
    }
    let me = std::env::current_exe().context("locating this executable")?;
    let mut prepared = Vec::new();
    let result = (|| -> anyhow::Result<ExitCode> {
        let mut dbs = Vec::new();
        let mut apps = Vec::new();
        for m in &missions {
            let p = prepare(m, &macros)?;
            for w in &p.warnings {
                eprintln!("mmocic launch: {w}");
            }
            prepared.push(p);
            let Some(p) = prepared.last() else { continue };
            let provided =
                |name: &str| app_table::by_moos_name(name).map(|a| a.command.to_string());
            for c in plan_mission(p, m, &me, &provided)? {
                if c.is_db {
                    dbs.push(c);
                } else {
                    apps.push(c);
                }
            }
        }
        let plan: Vec<Planned> = dbs.into_iter().chain(apps).collect();
        if dry_run {
            for c in &plan {
                println!("{} {}", c.program.display(), c.args.join(" "));
            }
            return Ok(ExitCode::SUCCESS);
        }
        run_plan(&plan)
    })();
    for p in &prepared {
        if p.temporary {
            let _ = std::fs::remove_file(&p.file);
        }
    }
    result
}

/// Runs the plan (missions::launch::supervise) with its events on stderr; exit 1 if a child
/// could not start or failed, 0 when every child ended well or Ctrl-C / SIGTERM stopped it.
fn run_plan(plan: &[Planned]) -> anyhow::Result<ExitCode> {
    let rt = setup::runtime(Threads::Current)?;
    let ended = rt.block_on(supervise(plan, &mut |e| eprintln!("mmocic launch: {e}")));
    Ok(if ended == Ended::Failed { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The help's list of provided names is the app table's, in its order, wrapped as the
    /// text that was written by hand before (three lines of at most 92 columns).
    #[test]
    fn issue_17_launch_help_lists_the_app_table() {
        let h = help();
        let words: Vec<String> =
            app_table::APPS.iter().map(|a| format!("{}={}", a.moos_name, a.command)).collect();
        let listed: Vec<&str> = h
            .lines()
            .skip_while(|l| !l.starts_with("subcommands:"))
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .flat_map(|l| l.split_whitespace())
            .collect();
        assert_eq!(listed, words);
        assert!(h.contains(
            "  MOOSDB=db pHelmIvP=helm uSimMarineV22=sim pNodeReporter=report pContactMgrV20=contacts\n"
        ));
        assert!(
            h.contains("  pCBF=cbf pMOOSBridge=bridge pMarinePIDV22=pid pLogger=log\nany other")
        );
    }
}
