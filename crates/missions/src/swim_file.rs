//! Swim files (uFldRescueMgr / lib_swimmers format, sim.md §7.1) and the rescue region
//! polygon.

use std::collections::BTreeSet;

use thiserror::Error;

/// Why a swim file (or one of its lines) was rejected. Line numbers are 1-based.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SwimFileError {
    /// The file could not be read.
    #[error("swim file {path}: cannot read: {reason}")]
    Io {
        /// Path as given.
        path: String,
        /// OS error text.
        reason: String,
    },
    /// The file has no non-comment content.
    #[error("swim file {source_name}: empty (no swimmers, no region)")]
    Empty {
        /// Where the text came from.
        source_name: String,
    },
    /// A line is not `param = value`.
    #[error("swim file {source_name}:{line}: expected `param = value`, got {text:?}")]
    NotAssignment {
        /// Where the text came from.
        source_name: String,
        /// Line number.
        line: usize,
        /// The line.
        text: String,
    },
    /// A parameter other than `swimmer`, `poly`, `region`.
    #[error("swim file {source_name}:{line}: unknown parameter {param:?}")]
    UnknownParam {
        /// Where the text came from.
        source_name: String,
        /// Line number.
        line: usize,
        /// The parameter.
        param: String,
    },
    /// A malformed swimmer specification.
    #[error("swim file {source_name}:{line}: bad swimmer: {reason}")]
    BadSwimmer {
        /// Where the text came from.
        source_name: String,
        /// Line number.
        line: usize,
        /// What is wrong.
        reason: SwimmerError,
    },
    /// Two swimmers share a name.
    #[error("swim file {source_name}:{line}: duplicate swimmer name {name:?}")]
    DuplicateName {
        /// Where the text came from.
        source_name: String,
        /// Line number.
        line: usize,
        /// The name.
        name: String,
    },
    /// A malformed polygon specification.
    #[error("swim file {source_name}:{line}: bad polygon: {reason}")]
    BadPolygon {
        /// Where the text came from.
        source_name: String,
        /// Line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// The rescue region is not convex (the original rejects the file).
    #[error("swim file {source_name}:{line}: rescue region is not convex")]
    NotConvex {
        /// Where the text came from.
        source_name: String,
        /// Line number.
        line: usize,
    },
}

/// The rescue region: the one `pts={}` polygon type (MOOS `XYPolygon`), re-exported.
pub use behaviors::polygon::Polygon;

/// Registered (broadcast, counts for finishing) or unregistered (must be scouted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SwimmerKind {
    /// `type=reg` / `person` (default).
    Reg,
    /// `type=unreg` / `floater`.
    Unreg,
}

impl SwimmerKind {
    /// `reg` / `unreg`.
    pub fn as_str(self) -> &'static str {
        match self {
            SwimmerKind::Reg => "reg",
            SwimmerKind::Unreg => "unreg",
        }
    }
}

/// One swimmer line of a swim file.
#[derive(Debug, Clone, PartialEq)]
pub struct SwimmerSpec {
    /// `name`.
    pub name: String,
    /// `type` (default reg).
    pub kind: SwimmerKind,
    /// Start x (`x` or `start_x`).
    pub start_x: f64,
    /// Start y.
    pub start_y: f64,
    /// Current x (`x` or `curr_x`).
    pub curr_x: f64,
    /// Current y.
    pub curr_y: f64,
    /// `id` if given.
    pub id: Option<String>,
    /// `state=rescued` if given.
    pub rescued: bool,
    /// `savior` if given.
    pub savior: Option<String>,
    /// `rescue_tries` if given.
    pub rescue_tries: u32,
    /// `scout_tries` if given.
    pub scout_tries: u32,
}

/// Why [`SwimmerSpec::parse`] refused a `swimmer = ...` value (the reason of
/// [`SwimFileError::BadSwimmer`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SwimmerError {
    /// A field without `=`.
    #[error("field {0:?} is not key=value")]
    NotKeyValue(String),
    /// A coordinate or time that is not a finite number.
    #[error("{key}={value:?} is not a number")]
    NotNumber {
        /// The key (lower case).
        key: String,
        /// The value.
        value: String,
    },
    /// A try count that is not a whole number.
    #[error("{key}={value:?} is not a count")]
    NotCount {
        /// The key (lower case).
        key: String,
        /// The value.
        value: String,
    },
    /// A `type` other than reg/unreg.
    #[error("unknown type {0:?} (reg|unreg)")]
    UnknownType(String),
    /// A `state` other than swimming/rescued.
    #[error("unknown state {0:?} (swimming|rescued)")]
    UnknownState(String),
    /// A key a swimmer does not have.
    #[error("unknown key {0:?}")]
    UnknownKey(String),
    /// No `name`, or an empty one.
    #[error("missing name")]
    MissingName,
    /// The named swimmer has no position.
    #[error("swimmer {0}: missing x/y")]
    MissingXY(String),
}

impl SwimmerSpec {
    /// Parses the value of a `swimmer = ...` line: comma-separated `key=value`, keys
    /// case-insensitive, blanks trimmed. Requires a name and both coordinates.
    ///
    /// Deviation: unknown keys and non-numeric coordinates are errors (the original
    /// ignores/atof's them).
    pub fn parse(value: &str) -> Result<Self, SwimmerError> {
        let mut name = None;
        let mut kind = SwimmerKind::Reg;
        let (mut sx, mut sy, mut cx, mut cy) = (None, None, None, None);
        let mut out_id = None;
        let mut rescued = false;
        let mut savior = None;
        let (mut rt, mut st) = (0u32, 0u32);
        for part in value.split(',') {
            let part = part.trim();
            if part.is_empty() {
                continue;
            }
            let (k, v) =
                part.split_once('=').ok_or_else(|| SwimmerError::NotKeyValue(part.to_string()))?;
            let k = k.trim().to_ascii_lowercase();
            let v = v.trim();
            let num = |v: &str| -> Result<f64, SwimmerError> {
                v.parse::<f64>()
                    .ok()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| SwimmerError::NotNumber { key: k.clone(), value: v.to_string() })
            };
            let count = |v: &str| -> Result<u32, SwimmerError> {
                v.parse::<u32>()
                    .map_err(|_| SwimmerError::NotCount { key: k.clone(), value: v.to_string() })
            };
            match k.as_str() {
                "name" => name = Some(v.to_string()),
                "x" => {
                    let f = num(v)?;
                    sx = Some(f);
                    cx = Some(f);
                }
                "y" => {
                    let f = num(v)?;
                    sy = Some(f);
                    cy = Some(f);
                }
                "start_x" => sx = Some(num(v)?),
                "start_y" => sy = Some(num(v)?),
                "curr_x" => cx = Some(num(v)?),
                "curr_y" => cy = Some(num(v)?),
                "type" => {
                    kind = match v.to_ascii_lowercase().as_str() {
                        "reg" | "person" => SwimmerKind::Reg,
                        "unreg" | "floater" => SwimmerKind::Unreg,
                        _ => return Err(SwimmerError::UnknownType(v.to_string())),
                    }
                }
                "id" => out_id = Some(v.to_string()),
                "state" => {
                    rescued = match v.to_ascii_lowercase().as_str() {
                        "rescued" => true,
                        "swimming" => false,
                        _ => return Err(SwimmerError::UnknownState(v.to_string())),
                    }
                }
                "savior" => savior = Some(v.to_string()),
                "time_enter" | "time_rescued" => {
                    num(v)?;
                }
                "rescue_tries" => rt = count(v)?,
                "scout_tries" => st = count(v)?,
                _ => return Err(SwimmerError::UnknownKey(k.clone())),
            }
        }
        let name = name.filter(|n: &String| !n.is_empty()).ok_or(SwimmerError::MissingName)?;
        let (Some(sx), Some(sy)) = (sx.or(cx), sy.or(cy)) else {
            return Err(SwimmerError::MissingXY(name));
        };
        Ok(Self {
            name,
            kind,
            start_x: sx,
            start_y: sy,
            curr_x: cx.unwrap_or(sx),
            curr_y: cy.unwrap_or(sy),
            id: out_id,
            rescued,
            savior,
            rescue_tries: rt,
            scout_tries: st,
        })
    }
}

/// A parsed swim file: optional rescue region and the swimmers in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct SwimFile {
    /// The rescue region (`poly =` / `region =`), convex.
    pub region: Option<Polygon>,
    /// Swimmers in load order (unique names).
    pub swimmers: Vec<SwimmerSpec>,
}

impl SwimFile {
    /// Reads and parses a swim file from disk.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, SwimFileError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|e| SwimFileError::Io {
            path: p.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::parse(&text, &p.display().to_string())
    }

    /// Parses swim-file text; `source_name` names it in errors. `//` starts a comment,
    /// blank lines are skipped, each line is `param = value` split at the first '='.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, SwimFileError> {
        let src = || source_name.to_string();
        let mut region = None;
        let mut swimmers: Vec<SwimmerSpec> = Vec::new();
        let mut names = BTreeSet::new();
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let line = raw.split("//").next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let (param, value) =
                line.split_once('=').ok_or_else(|| SwimFileError::NotAssignment {
                    source_name: src(),
                    line: line_no,
                    text: raw.to_string(),
                })?;
            match param.trim() {
                "swimmer" => {
                    let s = SwimmerSpec::parse(value).map_err(|reason| {
                        SwimFileError::BadSwimmer { source_name: src(), line: line_no, reason }
                    })?;
                    if !names.insert(s.name.clone()) {
                        return Err(SwimFileError::DuplicateName {
                            source_name: src(),
                            line: line_no,
                            name: s.name,
                        });
                    }
                    swimmers.push(s);
                }
                "poly" | "region" => {
                    let poly = Polygon::parse(value).map_err(|e| SwimFileError::BadPolygon {
                        source_name: src(),
                        line: line_no,
                        reason: e.to_string(),
                    })?;
                    if !poly.is_convex() {
                        return Err(SwimFileError::NotConvex { source_name: src(), line: line_no });
                    }
                    region = Some(poly);
                }
                other => {
                    return Err(SwimFileError::UnknownParam {
                        source_name: src(),
                        line: line_no,
                        param: other.to_string(),
                    })
                }
            }
        }
        if region.is_none() && swimmers.is_empty() {
            return Err(SwimFileError::Empty { source_name: src() });
        }
        Ok(Self { region, swimmers })
    }
}
