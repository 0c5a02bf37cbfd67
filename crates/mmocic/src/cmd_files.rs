//! `mmocic check | nsplug` (cli.md, "Mission files").

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use mission_files::check::{check_file, has_errors, CheckOptions};

/// Parse and validate .moos and .bhv files (nsplug macros expanded when present).
#[derive(Debug, Parser)]
#[command(name = "mmocic check", bin_name = "mmocic check")]
struct CheckArgs {
    /// Check the grammar only (files for apps/behaviors we do not provide still pass).
    #[arg(long)]
    syntax: bool,
    /// nsplug include directory (repeatable; colon-separated lists allowed).
    #[arg(long = "path", value_name = "DIR")]
    paths: Vec<String>,
    /// VAR=VAL macro definitions and the files to check, in any order.
    #[arg(value_name = "VAR=VAL | FILE", required = true)]
    items: Vec<String>,
}

/// `mmocic check [--syntax] [VAR=VAL ...] FILE ...`: prints `FILE:LINE:COL: message` per
/// problem; exit 1 if any file has an error (warnings alone exit 0).
pub fn check(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match CheckArgs::try_parse_from(args) {
        Ok(a) => a,
        Err(e) => {
            let _ = e.print();
            return Ok(if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS });
        }
    };
    let mut macros = Vec::new();
    let mut files = Vec::new();
    for it in a.items {
        // An argument with '=' is a macro unless it names an existing file.
        if it.contains('=') && !PathBuf::from(&it).exists() {
            macros.push(it);
        } else {
            files.push(PathBuf::from(it));
        }
    }
    if files.is_empty() {
        anyhow::bail!("no file to check (usage: mmocic check [--syntax] [VAR=VAL ...] FILE ...)");
    }
    let opts =
        CheckOptions { syntax_only: a.syntax, macros, paths: a.paths, behaviors: None, apps: None };
    let mut any_error = false;
    for f in &files {
        let diags = check_file(f, &opts);
        for d in &diags {
            println!("{d}");
        }
        any_error |= has_errors(&diags);
        tracing::debug!(file = %f.display(), problems = diags.len(), "checked");
    }
    Ok(if any_error { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

/// `mmocic nsplug IN OUT [VAR=VAL ...] [--path DIR ...] [-f]`: drop-in for MOOS-IvP's nsplug
/// (also `-s`, `-l`, `-x`, `-i`, `-I`, `-t`, `--path=DIRS`, `--tag=TAG`, `--macros=FILE`).
pub fn nsplug(args: &[String]) -> anyhow::Result<ExitCode> {
    let mut err = std::io::stderr();
    let code = mission_files::nsplug::run_cli(args.get(1..).unwrap_or(&[]), &mut err);
    Ok(ExitCode::from(code))
}
