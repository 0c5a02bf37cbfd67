//! Typed configuration extraction for apps: turn a `ProcessConfig` block into a validated struct.
//!
//! ```
//! use mission_files::config::{extract, ConfigReader, FromProcessConfig};
//! use mission_files::moos::MoosFile;
//!
//! struct Sim { turn_rate: f64, prefix: String, thrust_map: Vec<String>, verbose: bool }
//! impl FromProcessConfig for Sim {
//!     fn from_config(r: &mut ConfigReader<'_>) -> Self {
//!         Sim {
//!             turn_rate: r.f64_in("turn_rate", 70.0, 0.0..=100.0),
//!             prefix: r.string_or("prefix", "NAV"),
//!             thrust_map: r.list("thrust_map").into_iter().map(|e| e.spaced.clone()).collect(),
//!             verbose: r.bool_or("verbose", false),
//!         }
//!     }
//! }
//! let f = MoosFile::parse(
//!     "ProcessConfig = uSim\n{\n AppTick = 4\n turn_rate = 95\n}\n",
//!     std::path::Path::new("m.moos"),
//! ).unwrap();
//! let sim = extract::<Sim>(f.process_config("uSim").unwrap()).unwrap();
//! assert_eq!(sim.value.turn_rate, 95.0);
//! assert_eq!(sim.value.prefix, "NAV");
//! ```
//!
//! Lookup follows `GetConfigurationParam` (first match in file order, case-insensitive key);
//! values are the trimmed text with inner blanks kept ([`crate::moos::Entry::spaced`]).
//! Reported: bad numbers/booleans and out-of-range values (errors, naming key and location),
//! a single-valued key given twice (error: MOOS apps differ in which one they use), unknown keys
//! (warnings, or errors after [`ConfigReader::deny_unknown`]). The keys every CMOOSApp reads
//! (`AppTick`, `CommsTick`, `MaxAppTick`, `IterateMode`, `moos_*`, ...) are always known.

use std::collections::HashMap;
use std::ops::RangeInclusive;

use crate::moos::{Entry, MoosFile, ProcessConfig};
use crate::{Diagnostic, Severity};

/// Keys handled by the MOOS app base classes (moos-wire.md §14.3, helm.md §2).
pub const APP_BASE_KEYS: &[&str] = &[
    "AppTick",
    "CommsTick",
    "MaxAppTick",
    "IterateMode",
    "CatchCommandMessages",
    "SortMailByTime",
    "TERM_REPORT_INTERVAL",
    "MAX_APPCAST_EVENTS",
    "MAX_APPCAST_RUN_WARNINGS",
    "app_logging",
];

/// Every problem found while extracting a configuration.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}", render(.diagnostics))]
pub struct ConfigError {
    /// Errors and warnings, in file order.
    pub diagnostics: Vec<Diagnostic>,
}

fn render(d: &[Diagnostic]) -> String {
    d.iter().map(|d| d.to_string()).collect::<Vec<_>>().join("\n")
}

/// A successfully extracted configuration and its warnings.
#[derive(Debug, Clone)]
pub struct Extracted<T> {
    /// The configuration read.
    pub value: T,
    /// Warnings found while reading it (unknown or ignored keys, ...).
    pub warnings: Vec<Diagnostic>,
}

/// Implemented by an app's configuration struct.
pub trait FromProcessConfig: Sized {
    /// Read the fields; problems are recorded in the reader (use defaults on error).
    fn from_config(r: &mut ConfigReader<'_>) -> Self;
}

/// Extract `T` from a block: `Err` if any error was recorded.
pub fn extract<T: FromProcessConfig>(block: &ProcessConfig) -> Result<Extracted<T>, ConfigError> {
    let mut r = ConfigReader::new(block);
    let value = T::from_config(&mut r);
    let warnings = r.finish()?;
    Ok(Extracted { value, warnings })
}

/// Like [`extract`] with unknown keys as errors.
pub fn extract_strict<T: FromProcessConfig>(
    block: &ProcessConfig,
) -> Result<Extracted<T>, ConfigError> {
    let mut r = ConfigReader::new(block).deny_unknown();
    let value = T::from_config(&mut r);
    let warnings = r.finish()?;
    Ok(Extracted { value, warnings })
}

/// Every diagnostic `T` produces for a block (for `mmocic check` registries).
pub fn diagnostics_for<T: FromProcessConfig>(
    block: &ProcessConfig,
    strict: bool,
) -> Vec<Diagnostic> {
    let mut r = ConfigReader::new(block);
    if strict {
        r = r.deny_unknown();
    }
    let _ = T::from_config(&mut r);
    match r.finish() {
        Ok(w) => w,
        Err(e) => e.diagnostics,
    }
}

/// Reads typed values out of a block and tracks which keys were used.
pub struct ConfigReader<'a> {
    block: &'a ProcessConfig,
    /// Entries in file order.
    entries: Vec<&'a Entry>,
    used: Vec<bool>,
    diags: Vec<Diagnostic>,
    unknown: Severity,
}

impl<'a> ConfigReader<'a> {
    /// A reader of `block`; unknown keys are warnings unless [`ConfigReader::deny_unknown`].
    pub fn new(block: &'a ProcessConfig) -> Self {
        let entries: Vec<&Entry> = block.in_file_order().collect();
        let used = entries
            .iter()
            .map(|e| {
                APP_BASE_KEYS.iter().any(|k| e.is(k))
                    || e.key.to_ascii_lowercase().starts_with("moos_")
            })
            .collect();
        ConfigReader { block, entries, used, diags: Vec::new(), unknown: Severity::Warning }
    }

    /// Report unknown keys as errors (pHelmIvP-style strictness).
    pub fn deny_unknown(mut self) -> Self {
        self.unknown = Severity::Error;
        self
    }

    /// The block being read.
    pub fn block(&self) -> &'a ProcessConfig {
        self.block
    }

    /// Record an error at an entry's value.
    pub fn error_at(&mut self, e: &Entry, msg: impl Into<String>) {
        self.diags.push(Diagnostic::error(e.value_location.clone(), msg));
    }

    /// Record a warning at an entry's value.
    pub fn warn_at(&mut self, e: &Entry, msg: impl Into<String>) {
        self.diags.push(Diagnostic::warning(e.value_location.clone(), msg));
    }

    /// Mark a key as known without reading it.
    pub fn allow(&mut self, key: &str) {
        for (i, e) in self.entries.iter().enumerate() {
            if e.is(key) {
                self.used[i] = true;
            }
        }
    }

    /// The single entry for `key` (first in file order); a second one is an error.
    pub fn entry(&mut self, key: &str) -> Option<&'a Entry> {
        let mut first: Option<&'a Entry> = None;
        for i in 0..self.entries.len() {
            let e = self.entries[i];
            if !e.is(key) {
                continue;
            }
            self.used[i] = true;
            match first {
                None => first = Some(e),
                Some(f) => {
                    let msg = format!(
                        "'{}' is given more than once (first at {}); MOOS apps differ in which \
                         one they use",
                        e.key, f.location
                    );
                    self.diags.push(Diagnostic::error(e.location.clone(), msg));
                }
            }
        }
        first
    }

    /// Every entry for a repeatable key, in file order.
    pub fn list(&mut self, key: &str) -> Vec<&'a Entry> {
        let mut out = Vec::new();
        for i in 0..self.entries.len() {
            if self.entries[i].is(key) {
                self.used[i] = true;
                out.push(self.entries[i]);
            }
        }
        out
    }

    /// A string value (trimmed, inner blanks kept).
    pub fn string(&mut self, key: &str) -> Option<String> {
        self.entry(key).map(|e| e.spaced.clone())
    }

    /// A string value, or `default` without the key.
    pub fn string_or(&mut self, key: &str, default: &str) -> String {
        self.string(key).unwrap_or_else(|| default.to_string())
    }

    /// A value converted by `f`; `Err(msg)` is reported at the value.
    pub fn parse_with<T>(
        &mut self,
        key: &str,
        f: impl FnOnce(&str) -> Result<T, String>,
    ) -> Option<T> {
        let e = self.entry(key)?;
        match f(&e.spaced) {
            Ok(v) => Some(v),
            Err(m) => {
                self.error_at(e, format!("{}: {m}", e.key));
                None
            }
        }
    }

    /// A number (finite).
    pub fn f64(&mut self, key: &str) -> Option<f64> {
        self.parse_with(key, |s| match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("'{s}' is not a number")),
        })
    }

    /// A number, or `default` without the key or when it is not one.
    pub fn f64_or(&mut self, key: &str, default: f64) -> f64 {
        self.f64(key).unwrap_or(default)
    }

    /// A number within `range` (out of range is an error and gives the default).
    pub fn f64_in(&mut self, key: &str, default: f64, range: RangeInclusive<f64>) -> f64 {
        let r = range.clone();
        self.parse_with(key, move |s| match s.parse::<f64>() {
            Ok(v) if v.is_finite() && r.contains(&v) => Ok(v),
            Ok(v) if v.is_finite() => {
                Err(format!("{v} is out of range [{}, {}]", r.start(), r.end()))
            }
            _ => Err(format!("'{s}' is not a number")),
        })
        .unwrap_or(default)
    }

    /// An integer.
    pub fn i64(&mut self, key: &str) -> Option<i64> {
        self.parse_with(key, |s| s.parse::<i64>().map_err(|_| format!("'{s}' is not an integer")))
    }

    /// An integer, or `default` without the key or when it is not one.
    pub fn i64_or(&mut self, key: &str, default: i64) -> i64 {
        self.i64(key).unwrap_or(default)
    }

    /// A non-negative integer.
    pub fn u64(&mut self, key: &str) -> Option<u64> {
        self.parse_with(key, |s| {
            s.parse::<u64>().map_err(|_| format!("'{s}' is not a non-negative integer"))
        })
    }

    /// A non-negative integer, or `default` without the key or when it is not one.
    pub fn u64_or(&mut self, key: &str, default: u64) -> u64 {
        self.u64(key).unwrap_or(default)
    }

    /// A boolean: `true/false`, `yes/no`, `on/off`, `1/0` (case-insensitive).
    pub fn bool(&mut self, key: &str) -> Option<bool> {
        self.parse_with(key, |s| {
            parse_bool(s).ok_or_else(|| format!("'{s}' is not a boolean (true/false)"))
        })
    }

    /// A boolean, or `default` without the key or when it is not one.
    pub fn bool_or(&mut self, key: &str, default: bool) -> bool {
        self.bool(key).unwrap_or(default)
    }

    /// One of a set of words (case-insensitive); returns the canonical spelling.
    pub fn one_of(&mut self, key: &str, choices: &[&'static str]) -> Option<&'static str> {
        self.parse_with(key, |s| {
            choices
                .iter()
                .find(|c| c.eq_ignore_ascii_case(s))
                .copied()
                .ok_or_else(|| format!("'{s}' is not one of {}", choices.join(", ")))
        })
    }

    /// Finish: unknown keys are reported; `Err` if any error was recorded, else the warnings.
    pub fn finish(mut self) -> Result<Vec<Diagnostic>, ConfigError> {
        for (i, e) in self.entries.iter().enumerate() {
            if !self.used[i] {
                let msg = format!("unknown parameter '{}' for {}", e.key, self.block.name);
                self.diags.push(Diagnostic {
                    severity: self.unknown,
                    location: e.location.clone(),
                    message: msg,
                });
            }
        }
        self.diags.sort_by(|a, b| a.location.cmp(&b.location));
        if self.diags.iter().any(|d| d.is_error()) {
            Err(ConfigError { diagnostics: self.diags })
        } else {
            Ok(self.diags)
        }
    }
}

/// Boolean spellings accepted by [`ConfigReader::bool`].
pub fn parse_bool(s: &str) -> Option<bool> {
    match s.trim().to_ascii_lowercase().as_str() {
        "true" | "yes" | "on" | "1" => Some(true),
        "false" | "no" | "off" | "0" => Some(false),
        _ => None,
    }
}

/// Checks process blocks of apps it knows (the extension point of `mmocic check`).
pub trait AppRegistry {
    /// Diagnostics for `block`, or `None` if this app is unknown to the registry.
    fn check_block(
        &self,
        app: &str,
        block: &ProcessConfig,
        file: &MoosFile,
    ) -> Option<Vec<Diagnostic>>;
}

type BlockChecker = Box<dyn Fn(&ProcessConfig, &MoosFile) -> Vec<Diagnostic> + Send + Sync>;

/// An [`AppRegistry`] built from per-app check functions or [`FromProcessConfig`] types.
#[derive(Default)]
pub struct AppTable {
    apps: HashMap<String, BlockChecker>,
}

impl AppTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Register an app whose block is read by `T` (unknown keys are errors when `strict`).
    pub fn with_config<T: FromProcessConfig + 'static>(mut self, app: &str, strict: bool) -> Self {
        self.apps.insert(
            app.to_ascii_lowercase(),
            Box::new(move |b: &ProcessConfig, _: &MoosFile| diagnostics_for::<T>(b, strict)),
        );
        self
    }

    /// Register an app with a custom check.
    pub fn with_checker(
        mut self,
        app: &str,
        f: impl Fn(&ProcessConfig, &MoosFile) -> Vec<Diagnostic> + Send + Sync + 'static,
    ) -> Self {
        self.apps.insert(app.to_ascii_lowercase(), Box::new(f));
        self
    }
}

impl AppRegistry for AppTable {
    fn check_block(
        &self,
        app: &str,
        block: &ProcessConfig,
        file: &MoosFile,
    ) -> Option<Vec<Diagnostic>> {
        self.apps.get(&app.to_ascii_lowercase()).map(|f| f(block, file))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[derive(Debug)]
    struct C {
        a: f64,
        b: bool,
        n: u64,
        mode: Option<&'static str>,
    }
    impl FromProcessConfig for C {
        fn from_config(r: &mut ConfigReader<'_>) -> Self {
            C {
                a: r.f64_or("a", 1.0),
                b: r.bool_or("b", false),
                n: r.u64_or("n", 7),
                mode: r.one_of("mode", &["fast", "slow"]),
            }
        }
    }

    fn block(body: &str) -> MoosFile {
        MoosFile::parse(&format!("ProcessConfig = X\n{{\n{body}}}\n"), Path::new("c.moos")).unwrap()
    }

    #[test]
    fn typed_values_and_errors() {
        let f = block(" AppTick = 4\n a = 2.5\n B = TRUE\n mode = Slow\n");
        let c = extract::<C>(f.process_config("X").unwrap()).unwrap();
        assert_eq!((c.value.a, c.value.b, c.value.n, c.value.mode), (2.5, true, 7, Some("slow")));
        assert!(c.warnings.is_empty());

        let f = block(" a = fast\n b = maybe\n n = -3\n zz = 1\n a = 3\n");
        let e = extract::<C>(f.process_config("X").unwrap()).unwrap_err();
        let msgs: Vec<String> = e.diagnostics.iter().map(|d| d.to_string()).collect();
        assert_eq!(
            msgs,
            [
                "c.moos:3:6: a: 'fast' is not a number",
                "c.moos:4:6: b: 'maybe' is not a boolean (true/false)",
                "c.moos:5:6: n: '-3' is not a non-negative integer",
                "c.moos:6:2: warning: unknown parameter 'zz' for X",
                "c.moos:7:2: 'a' is given more than once (first at c.moos:3:2); MOOS apps differ in which one they use",
            ]
        );
        let f = block(" zz = 1\n");
        assert!(extract_strict::<C>(f.process_config("X").unwrap()).is_err());
        assert!(extract::<C>(f.process_config("X").unwrap()).is_ok());
    }
}
