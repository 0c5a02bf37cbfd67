//! `mmocic check`: grammar and consistency checks of `.moos` and `.bhv` files.
//!
//! A file is expanded with nsplug first when it looks like a template (a line starting with
//! `#include`, `#define`, `#ifdef`, `#ifndef` or `<tag>`) or when macros are given; locations are
//! mapped back to the template lines. Undefined macros are errors in `.moos` files (warnings
//! with `syntax_only`) and warnings in `.bhv` files (where `$(NAME)` is also the
//! behavior-macro spelling); mixed `||`/`&&` and an
//! unclosed `#ifdef` are errors (nsplug silently evaluates/accepts them).
//!
//! Extension points: a [`BehaviorRegistry`] (the helm's known behavior kinds and parameters) and
//! an [`AppRegistry`] (apps' [`crate::config::FromProcessConfig`] types). Without them only the
//! grammar and the common behavior parameters are checked. `syntax_only` skips the registries.

use std::path::{Path, PathBuf};

use crate::bhv::{BehaviorSpec, BhvFile, Param};
pub use crate::config::AppRegistry;
use crate::moos::{MoosFile, ReadOptions};
use crate::nsplug::{Nsplug, NsplugError};
use crate::{Diagnostic, Location, Severity};

/// Known behavior kinds and their parameters (supplied by the helm crate).
pub trait BehaviorRegistry {
    /// Whether `kind` (e.g. `BHV_Waypoint`) is provided.
    fn knows_kind(&self, kind: &str) -> bool;
    /// Check one behavior-specific parameter of a known kind; `Err` if it is unknown or its
    /// value is invalid (reported at the parameter's location).
    fn check_param(&self, kind: &str, param: &Param) -> Result<(), ParamRejection>;
    /// Whole-behavior checks (parameter combinations, required parameters).
    fn check_behavior(&self, _spec: &BehaviorSpec) -> Vec<Diagnostic> {
        Vec::new()
    }
    /// The kinds provided (listed when a file names an unknown one).
    fn kinds(&self) -> Vec<String> {
        Vec::new()
    }
}

/// Why a [`BehaviorRegistry`] refuses one behavior-specific parameter (its text follows the
/// parameter's name in the diagnostic).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParamRejection {
    /// The kind has no such parameter.
    #[error("unknown parameter for behavior type {kind}")]
    Unknown {
        /// The behavior kind (e.g. `BHV_Waypoint`).
        kind: String,
    },
    /// The parameter is known but refuses the value.
    #[error("bad value '{value}': {reason}")]
    BadValue {
        /// The refused value.
        value: String,
        /// Why, as the behavior says it.
        reason: String,
    },
}

/// What a file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// A `.moos` mission file.
    Moos,
    /// A `.bhv` behavior file.
    Bhv,
}

impl FileKind {
    /// By extension.
    pub fn of(path: &Path) -> Option<FileKind> {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()) {
            Some(e) if e == "moos" => Some(FileKind::Moos),
            Some(e) if e == "bhv" => Some(FileKind::Bhv),
            _ => None,
        }
    }
}

/// Options of a check.
#[derive(Default)]
pub struct CheckOptions<'a> {
    /// Grammar only: no registry checks.
    pub syntax_only: bool,
    /// nsplug macros (`VAR=VAL`, `VAR=`, `VAR`).
    pub macros: Vec<String>,
    /// nsplug include directories.
    pub paths: Vec<String>,
    /// Checks each behavior block's type and parameters (none: only the grammar).
    pub behaviors: Option<&'a dyn BehaviorRegistry>,
    /// Checks each ProcessConfig block of a known app (none: not checked).
    pub apps: Option<&'a dyn AppRegistry>,
}

/// Check one file; diagnostics sorted by location.
pub fn check_file(path: &Path, opts: &CheckOptions<'_>) -> Vec<Diagnostic> {
    let Some(kind) = FileKind::of(path) else {
        return vec![Diagnostic::error(
            Location::new(path, 1, 1),
            "unknown file type (expected a .moos or .bhv file)",
        )];
    };
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) => {
            return vec![Diagnostic::error(Location::new(path, 1, 1), format!("cannot read: {e}"))]
        }
    };
    let text = String::from_utf8_lossy(&bytes);
    check_text(&text, path, kind, opts)
}

/// Whether a text needs nsplug: directives, or (in a `.moos` file, where `$(`/`%(` has no other
/// meaning) macros.
pub fn looks_like_template(text: &str, kind: FileKind) -> bool {
    text.lines().any(|l| {
        let t = l.trim_start();
        ["#include", "#define", "#ifdef", "#ifndef", "#else", "#endif", "<tag>"]
            .iter()
            .any(|k| t.starts_with(k))
            || (kind == FileKind::Moos && (l.contains("$(") || l.contains("%(")))
    })
}

/// Whether the helm expands a `.bhv` text with nsplug before reading it: a directive, or `$(` /
/// `%(` anywhere. This is the helm's rule, not [`looks_like_template`]'s `.bhv` rule: `check`
/// reads `$(NAME)` in a `.bhv` as the behavior-macro spelling, while the helm expands it. It is
/// kept beside the other rule so that the two stay visible as two.
pub fn helm_bhv_is_template(text: &str) -> bool {
    text.contains("$(")
        || text.contains("%(")
        || text.lines().any(|l| {
            let t = l.trim_start();
            ["#include", "#define", "#ifdef", "#ifndef", "#else", "#endif"]
                .iter()
                .any(|d| t.starts_with(d))
        })
}

/// Check text as the file `path` of the given kind (includes are read relative to its folder).
pub fn check_text(
    text: &str,
    path: &Path,
    kind: FileKind,
    opts: &CheckOptions<'_>,
) -> Vec<Diagnostic> {
    let mut diags = Vec::new();
    let expanded;
    let mut expansion = None;
    let source: &str = if looks_like_template(text, kind) || !opts.macros.is_empty() {
        let base = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let mut n = Nsplug::new().with_base_dir(base);
        for m in &opts.macros {
            n.define_arg(m);
        }
        for p in &opts.paths {
            n.add_path(p);
        }
        let display = PathBuf::from(path.file_name().unwrap_or(path.as_os_str()));
        match n.expand_str(text, &display) {
            Ok(mut e) => {
                for mut w in std::mem::take(&mut e.warnings) {
                    w.location = relocate(&w.location, path, base);
                    let undefined = w.message.starts_with("undefined macro");
                    // Grammar only (`--syntax`): an undefined macro of a template is a
                    // warning (launch scripts define them); a full check refuses it.
                    let severe = (undefined && kind == FileKind::Moos && !opts.syntax_only)
                        || w.message.starts_with("mixed")
                        || w.message.starts_with("conditional is never closed");
                    if severe {
                        w.severity = Severity::Error;
                    }
                    diags.push(w);
                }
                expanded = e.take_text();
                expansion = Some(e);
                &expanded
            }
            Err(NsplugError::At(mut d)) => {
                d.location = relocate(&d.location, path, base);
                return vec![d];
            }
            Err(e) => return vec![Diagnostic::error(Location::new(path, 1, 1), e.to_string())],
        }
    } else {
        text
    };

    let remap = |loc: &Location| -> Location {
        match &expansion {
            Some(e) => {
                let base =
                    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
                relocate(&e.remap(loc), path, base)
            }
            None => loc.clone(),
        }
    };

    match kind {
        FileKind::Moos => {
            let opts_r = ReadOptions { use_env: true, ..ReadOptions::default() };
            let (file, d) = MoosFile::parse_diagnostics(source, path, &opts_r);
            diags.extend(d.into_iter().map(|mut x| {
                x.location = remap(&x.location);
                x
            }));
            if !opts.syntax_only {
                if let Some(apps) = opts.apps {
                    let mut seen: Vec<String> = Vec::new();
                    for b in file.process_configs() {
                        let lname = b.name.to_ascii_lowercase();
                        if seen.contains(&lname) {
                            continue;
                        }
                        seen.push(lname);
                        if let Some(ds) = apps.check_block(&b.name, b, &file) {
                            // A value with an undefined macro was reported as such (one
                            // problem, one report).
                            let macro_lines: Vec<(std::sync::Arc<Path>, u32)> = diags
                                .iter()
                                .filter(|d| d.message.starts_with("undefined macro"))
                                .map(|d| (d.location.file.clone(), d.location.line))
                                .collect();
                            diags.extend(
                                ds.into_iter()
                                    .map(|mut x| {
                                        x.location = remap(&x.location);
                                        x
                                    })
                                    .filter(|x| {
                                        !macro_lines
                                            .contains(&(x.location.file.clone(), x.location.line))
                                    }),
                            );
                        }
                    }
                }
            }
        }
        FileKind::Bhv => {
            let (file, d) = BhvFile::parse_diagnostics(source, path);
            diags.extend(d.into_iter().map(|mut x| {
                x.location = remap(&x.location);
                x
            }));
            if !opts.syntax_only {
                if let Some(reg) = opts.behaviors {
                    for b in &file.behaviors {
                        diags.extend(check_behavior(reg, b).into_iter().map(|mut x| {
                            x.location = remap(&x.location);
                            x
                        }));
                    }
                }
            }
        }
    }
    diags.sort_by(|a, b| a.location.cmp(&b.location));
    diags.dedup();
    diags
}

fn check_behavior(reg: &dyn BehaviorRegistry, b: &BehaviorSpec) -> Vec<Diagnostic> {
    if !reg.knows_kind(&b.kind) {
        let mut kinds = reg.kinds();
        kinds.sort();
        let known = if kinds.is_empty() {
            String::new()
        } else {
            format!(" (the behaviors we have: {})", kinds.join(", "))
        };
        return vec![Diagnostic::error(
            b.location.clone(),
            format!("unknown behavior kind '{}'{known}", b.kind),
        )];
    }
    let mut out = Vec::new();
    for p in b.specific_params() {
        if let Err(m) = reg.check_param(&b.kind, p) {
            out.push(Diagnostic::error(p.location.clone(), format!("{}: {m}", p.raw_name)));
        }
    }
    out.extend(reg.check_behavior(b));
    out
}

/// Express a location of an included/expanded file relative to where the checked file lives.
fn relocate(loc: &Location, checked: &Path, base: &Path) -> Location {
    let f = &loc.file;
    if **f == *Path::new(checked.file_name().unwrap_or_default()) {
        Location::new(checked, loc.line, loc.col)
    } else if f.is_relative() && base != Path::new(".") {
        Location::new(base.join(f), loc.line, loc.col)
    } else {
        loc.clone()
    }
}

/// Whether any diagnostic is an error.
pub fn has_errors(d: &[Diagnostic]) -> bool {
    d.iter().any(Diagnostic::is_error)
}
