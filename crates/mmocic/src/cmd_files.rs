//! `mmocic check | nsplug` (cli.md, "Mission files").

use crate::setup;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use behaviors::helm::HelmConfig;
use behaviors::CheckRegistry;
use clap::Parser;
use ivp_functions::IvPDomain;
use mission_files::check::{check_file, has_errors, looks_like_template, CheckOptions, FileKind};
use mission_files::moos::{MoosFile, ReadOptions};
use mission_files::nsplug::Nsplug;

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
    // Behavior types and parameters are validated by the helm's own behaviors (over the
    // mission's default domain unless a pHelmIvP block names one), app blocks by each app's
    // own configuration reader.
    let apps = missions::check::app_registry();
    let given: Vec<PathBuf> = files.iter().map(|f| canonical(f)).collect();
    let mut followed: Vec<PathBuf> = Vec::new();
    let mut any_error = false;
    for f in &files {
        // A .bhv file's relative network names resolve against its own folder.
        let registry = CheckRegistry::in_mission(
            Some(mission_files::paths::folder_of(f)),
            behaviors::check_registry::default_domain(),
            None,
        );
        let opts = CheckOptions {
            syntax_only: a.syntax,
            macros: macros.clone(),
            paths: a.paths.clone(),
            behaviors: Some(&registry),
            apps: Some(&apps),
        };
        let diags = check_file(f, &opts);
        for d in &diags {
            println!("{d}");
        }
        any_error |= has_errors(&diags);
        tracing::debug!(file = %f.display(), problems = diags.len(), "checked");
        if a.syntax || FileKind::of(f) != Some(FileKind::Moos) {
            continue;
        }
        // The .bhv files a pHelmIvP block names, checked over that helm's domain.
        // (A missing one was reported by the pHelmIvP check.)
        for target in helm_behavior_files(f, &macros, &a.paths) {
            match target {
                HelmBhv::File(path, domain, sensor) => {
                    let key = canonical(&path);
                    if given.contains(&key) || followed.contains(&key) {
                        continue;
                    }
                    followed.push(key);
                    // Networks resolve against the mission's folder, as the helm does.
                    let reg = CheckRegistry::in_mission(
                        Some(mission_files::paths::folder_of(f)),
                        domain,
                        sensor,
                    );
                    let o = CheckOptions {
                        syntax_only: false,
                        macros: macros.clone(),
                        paths: a.paths.clone(),
                        behaviors: Some(&reg),
                        apps: None,
                    };
                    let diags = check_file(&path, &o);
                    for d in &diags {
                        println!("{d}");
                    }
                    any_error |= has_errors(&diags);
                    tracing::debug!(file = %path.display(), problems = diags.len(), "checked (behaviors of pHelmIvP)");
                }
            }
        }
    }
    Ok(if any_error { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

fn canonical(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// A `behaviors = FILE` of a pHelmIvP block.
enum HelmBhv {
    /// The file (relative names are relative to the .moos file's folder, where pHelmIvP is
    /// launched), the helm's domain and the mission's pSectorSense sectors.
    File(PathBuf, IvPDomain, Option<behaviors::check_registry::SensorSectors>),
}

/// The behavior files named by the pHelmIvP block of `moos` (after nsplug with `macros` when
/// the file is a template). Problems of the .moos file itself were already reported.
fn helm_behavior_files(moos: &Path, macros: &[String], paths: &[String]) -> Vec<HelmBhv> {
    let Ok(bytes) = std::fs::read(moos) else { return Vec::new() };
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let dir = moos.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let source = if looks_like_template(&text, FileKind::Moos) || !macros.is_empty() {
        let mut n = Nsplug::new().with_base_dir(dir);
        for m in macros {
            n.define_arg(m);
        }
        for p in paths {
            n.add_path(p);
        }
        match n.expand_str(&text, moos) {
            Ok(e) => e.to_text(),
            Err(_) => return Vec::new(),
        }
    } else {
        text
    };
    let opts = ReadOptions { use_env: true, ..ReadOptions::default() };
    let (file, _) = MoosFile::parse_diagnostics(&source, moos, &opts);
    let Some(pc) = file.process_config("pHelmIvP") else { return Vec::new() };
    let cfg = HelmConfig::from_process_config(pc);
    // A domain line the helm refused was reported with the pHelmIvP block; the behaviors
    // are then checked over the mission's default domain (not reported a second time).
    let refused = pc
        .get_all("domain")
        .any(|d| cfg.warnings.iter().any(|w| w.location.as_ref() == Some(&d.location)));
    let domain = if cfg.domain.is_empty() || refused {
        behaviors::check_registry::default_domain()
    } else {
        cfg.domain.clone()
    };
    let sensor = missions::check::sensor_sectors(&file);
    let mut out = Vec::new();
    for e in pc.get_all("behaviors") {
        let name = e.spaced.trim();
        if name.is_empty() {
            continue;
        }
        let path = missions::helm_app::resolve_bhv_path(moos, Path::new(name));
        if path.is_file() {
            out.push(HelmBhv::File(path, domain.clone(), sensor.clone()));
        }
    }
    out
}

/// `mmocic nsplug IN OUT [VAR=VAL ...] [--path DIR ...] [-f]`: drop-in for MOOS-IvP's nsplug
/// (also `-s`, `-l`, `-x`, `-i`, `-I`, `-t`, `--path=DIRS`, `--tag=TAG`, `--macros=FILE`).
pub(crate) fn nsplug(args: &[String]) -> anyhow::Result<ExitCode> {
    let mut err = std::io::stderr();
    let code = mission_files::nsplug::run_cli(args.get(1..).unwrap_or(&[]), &mut err);
    Ok(ExitCode::from(code))
}
