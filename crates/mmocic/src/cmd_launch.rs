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

use anyhow::{bail, Context};
use mission_files::check::{looks_like_template, FileKind};
use mission_files::moos::MoosFile;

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

/// One child to start.
#[derive(Debug, Clone)]
struct Planned {
    /// MOOS name (for messages).
    name: String,
    program: PathBuf,
    args: Vec<String>,
    cwd: PathBuf,
    is_db: bool,
    /// Pause after starting it (ms).
    pause_ms: u64,
    new_console: bool,
}

/// A mission prepared for launching.
struct Prepared {
    /// The file the children read (the expansion, or the mission itself).
    file: PathBuf,
    /// Remove `file` at the end.
    temporary: bool,
}

fn prepare(path: &Path, macros: &[String]) -> anyhow::Result<Prepared> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading mission file {}", path.display()))?;
    // The one .moos template rule (`mmocic check` and `mmocic nsplug` use it too): any nsplug
    // directive, or a `$(` / `%(` macro, which strict expansion then requires to be defined.
    if macros.is_empty() && !looks_like_template(&text, FileKind::Moos) {
        return Ok(Prepared { file: path.to_path_buf(), temporary: false });
    }
    let m: Vec<&str> = macros.iter().map(String::as_str).collect();
    let e = mission_files::expand_template(path, &m)
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| format!("expanding {} with nsplug", path.display()))?;
    for w in &e.warnings {
        eprintln!("mmocic launch: {w}");
    }
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let out = dir.join(format!(".{stem}.launch-{}.moos", std::process::id()));
    std::fs::write(&out, e.to_bytes())
        .with_context(|| format!("writing the expanded mission {}", out.display()))?;
    Ok(Prepared { file: out, temporary: true })
}

/// `PATH` lookup (an executable regular file).
fn which(name: &str, dirs: &[PathBuf]) -> Option<PathBuf> {
    let path_dirs = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect::<Vec<_>>())
        .unwrap_or_default();
    dirs.iter().chain(path_dirs.iter()).map(|d| d.join(name)).find(|p| is_executable(p))
}

fn is_executable(p: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        p.metadata().map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0).unwrap_or(false)
    }
    #[cfg(not(unix))]
    {
        p.is_file()
    }
}

fn plan_mission(prep: &Prepared, original: &Path, me: &Path) -> anyhow::Result<Vec<Planned>> {
    let text = std::fs::read_to_string(&prep.file)
        .with_context(|| format!("reading {}", prep.file.display()))?;
    let file = MoosFile::parse(&text, original).map_err(|e| anyhow::anyhow!("{e}"))?;
    let Some(antler) = file.antler() else {
        bail!("{}: no ProcessConfig = ANTLER block", original.display());
    };
    if antler.runs.is_empty() {
        bail!("{}: the ANTLER block has no Run lines", original.display());
    }
    let mission_arg = std::fs::canonicalize(&prep.file).unwrap_or_else(|_| prep.file.clone());
    let cwd = mission_arg.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    let mut out = Vec::new();
    for run in &antler.runs {
        let base = run.program.rsplit('/').next().unwrap_or(&run.program).to_string();
        let mut args = Vec::new();
        let program = match app_table::by_moos_name(&run.program) {
            Some(app) => {
                args.push(app.command.to_string());
                me.to_path_buf()
            }
            None => {
                let mut dirs = Vec::new();
                if let Some(p) = run.option("Path") {
                    dirs.push(PathBuf::from(p));
                }
                if let Some(p) = &antler.executable_path {
                    dirs.push(PathBuf::from(p));
                }
                let found = if run.program.contains('/') {
                    let p = PathBuf::from(&run.program);
                    let p = if p.is_relative() { cwd.join(p) } else { p };
                    is_executable(&p).then_some(p)
                } else {
                    which(&run.program, &dirs)
                };
                match found {
                    Some(p) => p,
                    None => bail!(
                        "{}: {}: not provided by mmocic and not found (Path=, ExecutablePath, \
                         PATH)",
                        run.location,
                        run.program
                    ),
                }
            }
        };
        if !run.inhibit_moos_params() {
            args.push(mission_arg.display().to_string());
            args.push(run.moos_name().to_string());
            args.extend(run.args.iter().cloned());
        }
        args.extend(run.extra_process_params(&file));
        out.push(Planned {
            name: run.moos_name().to_string(),
            program,
            args,
            cwd: cwd.clone(),
            is_db: base == "MOOSDB",
            pause_ms: antler.ms_between_launches,
            new_console: run.new_console(),
        });
    }
    Ok(out)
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
            prepared.push(p);
            let Some(p) = prepared.last() else { continue };
            for c in plan_mission(p, m, &me)? {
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

    #[test]
    fn issue_17_launch_uses_the_one_moos_template_rule() {
        let dir = std::env::temp_dir().join(format!("mmocic-launch-tpl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A plain mission is launched as it is.
        let plain = dir.join("plain.moos");
        std::fs::write(&plain, "ServerPort = 9000\nCommunity = alpha\n").unwrap();
        let p = prepare(&plain, &[]).unwrap();
        assert!(!p.temporary && p.file == plain);
        // A `%(` macro makes it a template (the old launch rule only knew `$(`): strict
        // expansion refuses the undefined macro instead of launching the text unexpanded.
        let pct = dir.join("pct.moos");
        std::fs::write(&pct, "ServerPort = 9000\nCommunity = %(VNAME)\n").unwrap();
        let e = prepare(&pct, &[]).err().expect("an undefined macro is an error");
        assert!(format!("{e:#}").contains("VNAME"), "{e:#}");
        let p = prepare(&pct, &["VNAME=abe".to_string()]).unwrap();
        assert!(p.temporary);
        let text = std::fs::read_to_string(&p.file).unwrap();
        // `%(` is the upper-cased substitution.
        assert!(text.contains("Community = ABE"), "{text}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
