//! The pAntler launch planner (cli.md "Apps", moos-wire.md §14.5): from a mission file's
//! `ProcessConfig = ANTLER` block, the children to start, with pAntler's argv.
//!
//! [`prepare`] nsplug-expands a template mission (strict: an undefined macro is an error)
//! into `.<name>.launch-<pid>.moos` next to it; [`plan_mission`] reads the block and
//! resolves every `Run` line's program before anything starts: a name the caller provides
//! (`mmocic launch` runs its MOOS apps as its own subcommands) runs `me SUBCOMMAND`, any
//! other is looked up in the line's `Path=`, the block's `ExecutablePath` or `PATH`. A child's
//! argv is `PROGRAM MISSION MOOSNAME [args...] [ExtraProcessParams...]` (only
//! `PROGRAM [extra]` with `InhibitMOOSParams`); children run in the mission's folder.
//! [`supervise`] starts the plan and stops every child on a signal or a failed start
//! (SIGTERM, then SIGKILL after 5 s), telling the caller each [`LaunchEvent`].

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::Duration;

use mission_files::check::{looks_like_template, FileKind};
use mission_files::moos::MoosFile;
use mission_files::ParseError;
use thiserror::Error;

/// Why a mission cannot be launched.
#[derive(Debug, Error)]
pub enum LaunchError {
    /// The mission file cannot be read.
    #[error("reading mission file {path}")]
    ReadMission {
        /// The mission file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Strict nsplug expansion failed. The expansion error's text (which names its own
    /// cause) is part of this one's, so it is not chained again.
    #[error("expanding {path} with nsplug: {error}")]
    Expand {
        /// The template.
        path: String,
        /// The expansion error.
        error: ParseError,
    },
    /// The expansion cannot be written next to the mission.
    #[error("writing the expanded mission {path}")]
    WriteExpansion {
        /// The expansion's file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file the children read cannot be read.
    #[error("reading {path}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The mission file does not parse (the error names FILE:LINE).
    #[error("{0}")]
    Parse(ParseError),
    /// The mission has no ANTLER block.
    #[error("{0}: no ProcessConfig = ANTLER block")]
    NoAntler(String),
    /// The ANTLER block starts nothing.
    #[error("{0}: the ANTLER block has no Run lines")]
    NoRuns(String),
    /// A `Run` line's program is neither provided nor found.
    #[error(
        "{location}: {program}: not provided by mmocic and not found (Path=, ExecutablePath, PATH)"
    )]
    NotFound {
        /// The `Run` line's location (FILE:LINE).
        location: String,
        /// The program it names.
        program: String,
    },
}

/// One child to start.
#[derive(Debug, Clone)]
pub struct Planned {
    /// MOOS name (for messages).
    pub name: String,
    /// The executable.
    pub program: PathBuf,
    /// Its arguments (pAntler's argv after the program).
    pub args: Vec<String>,
    /// Its working directory (the mission's folder).
    pub cwd: PathBuf,
    /// A MOOSDB (started before every app).
    pub is_db: bool,
    /// Pause after starting it (ms, the block's `MSBetweenLaunches`).
    pub pause_ms: u64,
    /// `NewConsole = true` on its line.
    pub new_console: bool,
}

/// A mission prepared for launching.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The file the children read (the expansion, or the mission itself).
    pub file: PathBuf,
    /// Remove `file` at the end.
    pub temporary: bool,
    /// The expansion's warnings, for the caller to show.
    pub warnings: Vec<String>,
}

/// `path` ready to launch: itself, or, when it is a template or `macros` (`VAR=VAL`) are
/// given, its strict nsplug expansion written to `.<stem>.launch-<pid>.moos` beside it.
pub fn prepare(path: &Path, macros: &[String]) -> Result<Prepared, LaunchError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| LaunchError::ReadMission { path: path.display().to_string(), source })?;
    // The one .moos template rule (`mmocic check` and `mmocic nsplug` use it too): any nsplug
    // directive, or a `$(` / `%(` macro, which strict expansion then requires to be defined.
    if macros.is_empty() && !looks_like_template(&text, FileKind::Moos) {
        return Ok(Prepared { file: path.to_path_buf(), temporary: false, warnings: Vec::new() });
    }
    let m: Vec<&str> = macros.iter().map(String::as_str).collect();
    let e = mission_files::expand_template(path, &m)
        .map_err(|error| LaunchError::Expand { path: path.display().to_string(), error })?;
    let warnings = e.warnings.iter().map(ToString::to_string).collect();
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let out = dir.join(format!(".{stem}.launch-{}.moos", std::process::id()));
    std::fs::write(&out, e.to_bytes()).map_err(|source| LaunchError::WriteExpansion {
        path: out.display().to_string(),
        source,
    })?;
    Ok(Prepared { file: out, temporary: true, warnings })
}

/// `PATH` lookup (an executable regular file), after `dirs`.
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

/// The children of the prepared mission `prep` (whose original file is `original`, named in
/// errors), in `Run` line order. `provided(name)` is the subcommand of executable `me` that
/// stands in for the program `name`, if any.
pub fn plan_mission(
    prep: &Prepared,
    original: &Path,
    me: &Path,
    provided: &dyn Fn(&str) -> Option<String>,
) -> Result<Vec<Planned>, LaunchError> {
    let text = std::fs::read_to_string(&prep.file)
        .map_err(|source| LaunchError::Read { path: prep.file.display().to_string(), source })?;
    let file = MoosFile::parse(&text, original).map_err(LaunchError::Parse)?;
    let Some(antler) = file.antler() else {
        return Err(LaunchError::NoAntler(original.display().to_string()));
    };
    if antler.runs.is_empty() {
        return Err(LaunchError::NoRuns(original.display().to_string()));
    }
    let mission_arg = std::fs::canonicalize(&prep.file).unwrap_or_else(|_| prep.file.clone());
    let cwd = mission_arg.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    let mut out = Vec::new();
    for run in &antler.runs {
        let base = run.program.rsplit('/').next().unwrap_or(&run.program).to_string();
        let mut args = Vec::new();
        let program = match provided(&run.program) {
            Some(command) => {
                args.push(command);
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
                    None => {
                        return Err(LaunchError::NotFound {
                            location: run.location.to_string(),
                            program: run.program.clone(),
                        })
                    }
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

/// What happens to the children while [`supervise`] runs them, for the caller to report
/// (`Display` is the message `mmocic launch` prints after its prefix).
#[derive(Debug)]
pub enum LaunchEvent<'a> {
    /// A child asks for a console of its own; it shares ours (deviation: no xterm).
    SharedConsole(&'a str),
    /// A child started.
    Started {
        /// MOOS name.
        name: &'a str,
        /// Its process id.
        pid: u32,
    },
    /// A child could not be started (nothing later is started; the others are stopped).
    CannotStart {
        /// MOOS name.
        name: &'a str,
        /// The executable.
        program: &'a Path,
        /// Why.
        error: std::io::Error,
    },
    /// A child ended by itself.
    Exited {
        /// MOOS name.
        name: &'a str,
        /// How.
        status: std::process::ExitStatus,
    },
    /// SIGTERM could not be sent; the child is killed instead.
    NoSigterm(&'a str),
    /// A child still ran 5 s after SIGTERM; it is killed.
    IgnoredSigterm(&'a str),
}

impl std::fmt::Display for LaunchEvent<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LaunchEvent::SharedConsole(name) => {
                write!(f, "{name}: NewConsole = true runs in this terminal")
            }
            LaunchEvent::Started { name, pid } => write!(f, "started {name} (pid {pid})"),
            LaunchEvent::CannotStart { name, program, error } => {
                write!(f, "cannot start {name} ({}): {error}", program.display())
            }
            LaunchEvent::Exited { name, status } => write!(f, "{name} exited ({status})"),
            LaunchEvent::NoSigterm(name) => {
                write!(f, "could not send SIGTERM to {name}; killing it")
            }
            LaunchEvent::IgnoredSigterm(name) => write!(f, "{name} ignored SIGTERM; killing it"),
        }
    }
}

/// How a supervised launch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// Every child ended, each successfully.
    AllExited,
    /// A child could not start (the others were stopped) or ended with a failure.
    Failed,
    /// Ctrl-C or SIGTERM stopped the launch (the children were stopped).
    Interrupted,
}

/// SIGTERM to every running child (what pAntler sends), SIGKILL where it cannot be sent.
fn terminate(children: &mut [(String, Child)], report: &mut dyn FnMut(LaunchEvent<'_>)) {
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
                report(LaunchEvent::NoSigterm(name));
                let _ = c.kill();
            }
        }
    }
}

/// Starts `plan` in order (each child `pause_ms` after the one before) and runs until every
/// child has ended or Ctrl-C / SIGTERM arrives (a child that fails does not stop the others).
/// On a signal, or when a child cannot start, every running child gets SIGTERM, then SIGKILL
/// after 5 s. `report` sees each event.
pub async fn supervise(plan: &[Planned], report: &mut dyn FnMut(LaunchEvent<'_>)) -> Ended {
    let mut children: Vec<(String, Child)> = Vec::new();
    let sig = moos_bridge::app::termination_signal();
    tokio::pin!(sig);
    let mut interrupted = false;
    let mut failed = false;
    for c in plan {
        if c.new_console {
            report(LaunchEvent::SharedConsole(&c.name));
        }
        let child = Command::new(&c.program).args(&c.args).current_dir(&c.cwd).spawn();
        match child {
            Ok(ch) => {
                report(LaunchEvent::Started { name: &c.name, pid: ch.id() });
                children.push((c.name.clone(), ch));
            }
            Err(error) => {
                report(LaunchEvent::CannotStart { name: &c.name, program: &c.program, error });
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
                if let Ok(Some(status)) = ch.try_wait() {
                    ended[i] = true;
                    if !status.success() {
                        failed = true;
                    }
                    report(LaunchEvent::Exited { name, status });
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
        terminate(&mut children, report);
        let deadline = tokio::time::Instant::now() + Duration::from_secs(5);
        loop {
            let running = children.iter_mut().any(|(_, c)| matches!(c.try_wait(), Ok(None)));
            if !running {
                break;
            }
            if tokio::time::Instant::now() >= deadline {
                for (name, c) in children.iter_mut() {
                    if let Ok(None) = c.try_wait() {
                        report(LaunchEvent::IgnoredSigterm(name));
                        let _ = c.kill();
                        let _ = c.wait();
                    }
                }
                break;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
    if interrupted {
        Ended::Interrupted
    } else if failed {
        Ended::Failed
    } else {
        Ended::AllExited
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let e = prepare(&pct, &[]).expect_err("an undefined macro is an error");
        let text = e.to_string();
        assert!(text.starts_with(&format!("expanding {} with nsplug: ", pct.display())), "{text}");
        assert!(text.contains("VNAME"), "{text}");
        let p = prepare(&pct, &["VNAME=abe".to_string()]).unwrap();
        assert!(p.temporary);
        let text = std::fs::read_to_string(&p.file).unwrap();
        // `%(` is the upper-cased substitution.
        assert!(text.contains("Community = ABE"), "{text}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn issue_17_launch_plan_has_pantlers_argv_and_names_a_missing_program() {
        let dir = std::env::temp_dir().join(format!("mmocic-launch-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let m = dir.join("m.moos");
        std::fs::write(
            &m,
            "ServerPort = 9000\nCommunity = alpha\n\nProcessConfig = ANTLER\n{\n  \
             MSBetweenLaunches = 50\n  Run = MOOSDB @ NewConsole = false\n  \
             Run = pHelmIvP @ NewConsole = true ~ pHelmIvP_abe\n}\n",
        )
        .unwrap();
        let me = Path::new("/bin/me");
        let provided = |n: &str| match n {
            "MOOSDB" => Some("db".to_string()),
            "pHelmIvP" => Some("helm".to_string()),
            _ => None,
        };
        let p = prepare(&m, &[]).unwrap();
        let plan = plan_mission(&p, &m, me, &provided).unwrap();
        let canon = std::fs::canonicalize(&m).unwrap().display().to_string();
        assert_eq!(plan.len(), 2);
        assert!(plan[0].is_db && !plan[1].is_db);
        assert_eq!(plan[0].program, me);
        assert_eq!(plan[0].args, vec!["db".to_string(), canon.clone(), "MOOSDB".to_string()]);
        assert_eq!(plan[1].name, "pHelmIvP_abe");
        assert_eq!(plan[1].args, vec!["helm".to_string(), canon, "pHelmIvP_abe".to_string()]);
        assert!(plan[1].new_console && plan[1].pause_ms == 50);
        // Nothing provided, and not on PATH: named with its line.
        let e = plan_mission(&p, &m, me, &|_| None).unwrap_err();
        assert!(matches!(&e, LaunchError::NotFound { program, .. } if program == "MOOSDB"), "{e}");
        assert!(
            e.to_string().ends_with(
                ": MOOSDB: not provided by mmocic and not found (Path=, ExecutablePath, PATH)"
            ),
            "{e}"
        );
        std::fs::write(&m, "ServerPort = 9000\n").unwrap();
        let e = plan_mission(&p, &m, me, &provided).unwrap_err();
        assert_eq!(e.to_string(), format!("{}: no ProcessConfig = ANTLER block", m.display()));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn issue_17_launch_supervisor_reports_exits_and_a_failure() {
        let cwd = std::env::temp_dir();
        let child = |name: &str, program: &str, args: &[&str]| Planned {
            name: name.to_string(),
            program: PathBuf::from(program),
            args: args.iter().map(|a| a.to_string()).collect(),
            cwd: cwd.clone(),
            is_db: false,
            pause_ms: 0,
            new_console: false,
        };
        let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap();
        let mut lines = Vec::new();
        let ok =
            rt.block_on(supervise(&[child("a", "true", &[])], &mut |e| lines.push(e.to_string())));
        assert_eq!(ok, Ended::AllExited, "{lines:?}");
        assert!(lines[0].starts_with("started a (pid "), "{lines:?}");
        assert_eq!(lines[1], "a exited (exit status: 0)");
        let mut lines = Vec::new();
        let plan = [child("s", "sleep", &["1"]), child("f", "false", &[])];
        let ended = rt.block_on(supervise(&plan, &mut |e| lines.push(e.to_string())));
        assert_eq!(ended, Ended::Failed, "{lines:?}");
        // A failed child does not stop the others: `s` ends by itself.
        assert!(lines.iter().any(|l| l == "f exited (exit status: 1)"), "{lines:?}");
        assert!(lines.iter().any(|l| l == "s exited (exit status: 0)"), "{lines:?}");
        let mut lines = Vec::new();
        let missing = [child("m", "/no/such/program", &[])];
        let ended = rt.block_on(supervise(&missing, &mut |e| lines.push(e.to_string())));
        assert_eq!(ended, Ended::Failed);
        assert!(lines[0].starts_with("cannot start m (/no/such/program): "), "{lines:?}");
    }
}
