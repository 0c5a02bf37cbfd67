//! `mmocic check | nsplug` (cli.md, "Mission files").

use crate::setup;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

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
pub(crate) fn check(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match setup::args::<CheckArgs>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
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
    let req =
        missions::check::CheckRequest { files, macros, paths: a.paths, syntax_only: a.syntax };
    let any_error = missions::check::check_files(&req, &mut |_, diags| {
        for d in diags {
            println!("{d}");
        }
    });
    Ok(if any_error { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

/// `mmocic nsplug IN OUT [VAR=VAL ...] [--path DIR ...] [-f]`: drop-in for MOOS-IvP's nsplug
/// (also `-s`, `-l`, `-x`, `-i`, `-I`, `-t`, `--path=DIRS`, `--tag=TAG`, `--macros=FILE`).
pub(crate) fn nsplug(args: &[String]) -> anyhow::Result<ExitCode> {
    let mut err = std::io::stderr();
    let code = mission_files::nsplug::run_cli(args.get(1..).unwrap_or(&[]), &mut err);
    Ok(ExitCode::from(code))
}
