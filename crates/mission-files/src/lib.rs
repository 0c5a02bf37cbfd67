//! MOOS mission files: `.moos` and `.bhv` parsing and nsplug expansion, with precise locations.
//!
//! * [`alog`]: pLogger's `.alog` format (writer and streaming reader); [`alog_tools`]: the
//!   `mmocic alog grep | clip | csv | info` tools over it.
//! * [`moos`]: the `.moos` reader (global keys, `ProcessConfig` blocks, the ANTLER block), with the
//!   reading rules of core-moos' `CMOOSFileReader` / `CProcessConfigReader`.
//! * [`bhv`]: the `.bhv` reader (initialize, modes, behavior blocks with common parameters).
//! * [`logic`]: logic conditions (parser, typed AST, evaluator over a [`logic::VarLookup`]).
//! * [`mbutils`]: the MOOS vocabulary (MBUtils string and number helpers), used by every crate.
//! * [`value`]: the one MOOS [`Value`] (a string or a double) of conditions, `.bhv` postings and
//!   the simulated apps.
//! * [`nsplug`]: nsplug-compatible macro expansion (byte-exact output) and its command line.
//! * [`config`]: typed extraction of an app's `ProcessConfig` block.
//! * [`paths`]: the one rule for relative file names in mission files.
//! * [`check`]: `mmocic check` (grammar, macros, conditions, duplicates; registries as extension
//!   points).
//! * `text` (private): the readers' blank rules, case-blind compares and columns.
//!
//! Every item carries a [`Location`] (`FILE:LINE:COL`, 1-based, columns count characters).
//! Problems are reported as [`Diagnostic`]s; a hard problem makes the parse return
//! [`ParseError`].

pub mod alog;
pub mod alog_tools;
pub mod bhv;
pub mod check;
pub mod config;
pub mod logic;
pub mod mbutils;
pub mod moos;
pub mod nsplug;
pub mod paths;
pub(crate) mod text;
pub mod value;

pub use value::Value;

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A position in a file: 1-based line and column (columns count characters).
///
/// The file name is shared: the readers give every location of one file the same
/// [`Arc<Path>`], so a million-line file does not hold a million copies of its name
/// (issue 18, finding 15).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Location {
    /// The file, shared by every location in it.
    pub file: Arc<Path>,
    /// 1-based line.
    pub line: u32,
    /// 1-based column, in characters.
    pub col: u32,
}

impl Location {
    /// A location in `file` (which gets its own shared name).
    pub fn new(file: impl AsRef<Path>, line: u32, col: u32) -> Self {
        Location { file: Arc::from(file.as_ref()), line, col }
    }

    /// A location in `file`, sharing its name.
    pub fn shared(file: &Arc<Path>, line: u32, col: u32) -> Self {
        Location { file: Arc::clone(file), line, col }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.col)
    }
}

/// How serious a [`Diagnostic`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Severity {
    /// Accepted (the C++ readers silently ignore or tolerate it) but probably not what was meant.
    Warning,
    /// The file is wrong: the C++ tools would misread it, crash, or we refuse it.
    Error,
}

/// One problem found in a file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Where in the file.
    pub location: Location,
    /// What is wrong, without the location.
    pub message: String,
}

impl Diagnostic {
    /// An error at `location`.
    pub fn error(location: Location, message: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Error, location, message: message.into() }
    }
    /// A warning at `location`.
    pub fn warning(location: Location, message: impl Into<String>) -> Self {
        Diagnostic { severity: Severity::Warning, location, message: message.into() }
    }
    /// Whether this is an error (not a warning).
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

impl fmt::Display for Diagnostic {
    /// `FILE:LINE:COL: message` for errors, `FILE:LINE:COL: warning: message` for warnings.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.severity {
            Severity::Error => write!(f, "{}: {}", self.location, self.message),
            Severity::Warning => write!(f, "{}: warning: {}", self.location, self.message),
        }
    }
}

/// Why a file could not be read or parsed.
#[derive(Debug, thiserror::Error)]
pub enum ParseError {
    /// The file could not be read.
    #[error("{}: cannot read file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The first error found; `all` holds every diagnostic (errors and warnings) of the parse.
    #[error("{first}")]
    Syntax {
        /// The first error.
        first: Diagnostic,
        /// Every diagnostic of the parse, errors and warnings.
        all: Vec<Diagnostic>,
    },
}

impl ParseError {
    /// Every diagnostic carried by this error (an I/O error has none).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            ParseError::Io { .. } => &[],
            ParseError::Syntax { all, .. } => all,
        }
    }

    /// Build a syntax error from a diagnostic list, if it holds an error.
    pub(crate) fn from_diagnostics(all: Vec<Diagnostic>) -> Result<Vec<Diagnostic>, ParseError> {
        match all.iter().find(|d| d.is_error()).cloned() {
            Some(first) => Err(ParseError::Syntax { first, all }),
            None => Ok(all),
        }
    }
}

/// Expand a template the way the launch scripts do (`nsplug FILE OUT MACROS...` run in the
/// file's folder), in strict mode: an undefined macro is an error naming its line. Macros are
/// `NAME=VALUE`, `NAME=` or `NAME` strings.
pub fn expand_template(path: &Path, macros: &[&str]) -> Result<nsplug::Expansion, ParseError> {
    let base = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut n = nsplug::Nsplug::new().with_base_dir(base);
    n.undefined = nsplug::UndefinedMacros::Strict;
    for m in macros {
        n.define_arg(m);
    }
    let name = PathBuf::from(path.file_name().unwrap_or(path.as_os_str()));
    tracing::debug!(file = %path.display(), macros = macros.len(), "nsplug expansion");
    match n.expand_file(&name) {
        Ok(mut e) => {
            e.map_files(|f| base.join(f));
            Ok(e)
        }
        Err(nsplug::NsplugError::Io { path: p, source }) => {
            Err(ParseError::Io { path: base.join(p), source })
        }
        Err(nsplug::NsplugError::At(mut d)) => {
            if d.location.file.is_relative() {
                d.location.file = base.join(&d.location.file).into();
            }
            Err(ParseError::Syntax { first: d.clone(), all: vec![d] })
        }
        Err(other) => {
            let d = Diagnostic::error(Location::new(path, 1, 1), other.to_string());
            Err(ParseError::Syntax { first: d.clone(), all: vec![d] })
        }
    }
}

/// Map parser diagnostics on expanded text back to the template lines.
pub(crate) fn remap_all(e: &nsplug::Expansion, diags: Vec<Diagnostic>) -> Vec<Diagnostic> {
    diags
        .into_iter()
        .map(|mut d| {
            d.location = e.remap(&d.location);
            d
        })
        .collect()
}

/// Read a whole file as UTF-8 (invalid bytes are replaced, like a byte-oriented C++ reader
/// would pass them through; a NUL-free text file is expected).
pub(crate) fn read_text(path: &Path) -> Result<String, ParseError> {
    let bytes = std::fs::read(path)
        .map_err(|source| ParseError::Io { path: path.to_path_buf(), source })?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// Any error of this crate's public API, for a caller that `?`s several of them: each variant
/// wraps one of the crate's typed errors unchanged (its text, and its `FILE:LINE:COL` where it
/// has one, pass through).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// See [`ParseError`](crate::ParseError).
    #[error(transparent)]
    Parse(#[from] crate::ParseError),
    /// See [`NsplugError`](crate::nsplug::NsplugError).
    #[error(transparent)]
    Nsplug(#[from] crate::nsplug::NsplugError),
    /// See [`CommonParamError`](crate::bhv::CommonParamError).
    #[error(transparent)]
    CommonParam(#[from] crate::bhv::CommonParamError),
    /// See [`AlogError`](crate::alog::AlogError).
    #[error(transparent)]
    Alog(#[from] crate::alog::AlogError),
    /// See [`GlobalError`](crate::moos::GlobalError).
    #[error(transparent)]
    Global(#[from] crate::moos::GlobalError),
    /// See [`ConfigError`](crate::config::ConfigError).
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// See [`ConditionError`](crate::logic::ConditionError).
    #[error(transparent)]
    Condition(#[from] crate::logic::ConditionError),
}

/// The crate's result type: [`Error`] unless a function names its own error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
