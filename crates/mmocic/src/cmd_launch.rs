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
use std::process::{Child, Command, ExitCode};
use std::time::Duration;

use anyhow::Context;
use missions::launch::{plan_mission, prepare, Planned};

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

fn terminate(children: &mut [(String, Child)]) {
    for (name, c) in children.iter_mut() {
        if let Ok(None) = c.try_wait() {
            // SIGTERM through kill(1): std offers only SIGKILL and we add no libc dependency.
            let ok = Command::new("kill")
                .arg("-TERM")
                .arg(c.id().to_string())
                .status()
                .map(|s| s.success())
                .unwrap_or(false);
            if !ok {
                eprintln!("mmocic launch: could not send SIGTERM to {name}; killing it");
                let _ = c.kill();
            }
        }
    }
}

fn run_plan(plan: &[Planned]) -> anyhow::Result<ExitCode> {
    let rt = setup::runtime(Threads::Current)?;
    rt.block_on(async {
        let mut children: Vec<(String, Child)> = Vec::new();
        let sig = moos_bridge::app::termination_signal();
        tokio::pin!(sig);
        let mut interrupted = false;
        let mut failed = false;
        for c in plan {
            if c.new_console {
                eprintln!("mmocic launch: {}: NewConsole = true runs in this terminal", c.name);
            }
            let child = Command::new(&c.program).args(&c.args).current_dir(&c.cwd).spawn();
            match child {
                Ok(ch) => {
                    eprintln!("mmocic launch: started {} (pid {})", c.name, ch.id());
                    children.push((c.name.clone(), ch));
                }
                Err(e) => {
                    eprintln!(
                        "mmocic launch: cannot start {} ({}): {e}",
                        c.name,
                        c.program.display()
                    );
                    failed = true;
                    break;
                }
            }
            tokio::select! {
                _ = &mut sig => { interrupted = true; break; }
                _ = tokio::time::sleep(Duration::from_millis(c.pause_ms)) => {}
            }
        }
        if !interrupted && !failed {
            // Run until a signal or until every child has ended.
            let mut ended = vec![false; children.len()];
            loop {
                for (i, (name, ch)) in children.iter_mut().enumerate() {
                    if ended[i] {
                        continue;
                    }
                    if let Ok(Some(st)) = ch.try_wait() {
                        ended[i] = true;
                        if !st.success() {
                            failed = true;
                        }
                        eprintln!("mmocic launch: {name} exited ({st})");
                    }
                }
                if ended.iter().all(|e| *e) {
                    break;
                }
                tokio::select! {
                    _ = &mut sig => { interrupted = true; break; }
                    _ = tokio::time::sleep(Duration::from_millis(100)) => {}
                }
            }
        }
        if interrupted || failed {
            terminate(&mut children);
            let deadline = tokio::time::Instant::now() + Duration::from_secs(5);
            loop {
                let running = children.iter_mut().any(|(_, c)| matches!(c.try_wait(), Ok(None)));
                if !running {
                    break;
                }
                if tokio::time::Instant::now() >= deadline {
                    for (name, c) in children.iter_mut() {
                        if let Ok(None) = c.try_wait() {
                            eprintln!("mmocic launch: {name} ignored SIGTERM; killing it");
                            let _ = c.kill();
                            let _ = c.wait();
                        }
                    }
                    break;
                }
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
        if failed && !interrupted {
            Ok(ExitCode::FAILURE)
        } else {
            Ok(ExitCode::SUCCESS)
        }
    })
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
