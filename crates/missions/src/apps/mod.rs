//! The world models as MOOS apps on moos-bridge's sans-IO harness ([`moos_bridge::app`]).
//!
//! Each adapter reads the original's `ProcessConfig` keys, subscribes to what the original
//! subscribes to, feeds the mail to the sans-IO model and publishes the model's postings:
//!
//! | module | stands in for | `mmocic` command |
//! |---|---|---|
//! | [`sim`] | uSimMarineV22 | `sim` |
//! | [`pid`] | pMarinePIDV22 | `pid` |
//! | [`report`] | pNodeReporter | `report` |
//! | [`contacts`] | pContactMgrV20 | `contacts` |
//! | [`comms`] | uFldNodeComms | `comms` |
//! | [`rescue`] | uFldRescueMgr | `rescue` |
//! | [`collisions`] | uFldCollisionDetect | `collisions` |
//! | [`crate::cbf::CbfApp`] | pCBF | `cbf` |
//! | [`bridge`] | pMOOSBridge | `bridge` |
//! | [`logger`] | pLogger | `log` |
//!
//! The apps never panic on mail: malformed values are counted and logged (`tracing`), as the
//! originals report them as run warnings.

pub mod bridge;
pub mod collisions;
pub mod comms;
pub mod contacts;
pub mod logger;
pub mod pid;
pub mod report;
pub mod rescue;
pub mod sim;

use std::path::{Path, PathBuf};

use mission_files::config::{extract, ConfigReader, FromProcessConfig};
use mission_files::moos::MoosFile;
use moos_bridge::app::{AppError, Posting as AppPosting, ProcessConfig};
use moos_bridge::codec::{DataType, Message};

use crate::geodesy::Geodesy;
use crate::posting::{Flag, PostValue, Posting};

/// What an app takes from the mission file besides its block (global keys).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MissionContext {
    /// `Community` (the vehicle name in a vehicle community).
    pub community: Option<String>,
    /// `LatOrigin` / `LongOrigin`, when both are given.
    pub geodesy: Option<Geodesy>,
    /// The folder of the mission file (relative file names in blocks resolve against it,
    /// `mission_files::paths`).
    pub mission_dir: Option<PathBuf>,
}

impl MissionContext {
    /// Reads the globals of a mission file (`None`: no mission, all defaults).
    pub fn from_file(file: Option<&MoosFile>) -> Result<Self, AppError> {
        let Some(f) = file else {
            return Ok(Self::default());
        };
        let community = f.community().filter(|c| !c.is_empty()).map(str::to_string);
        let geodesy = match (f.lat_origin()?, f.long_origin()?) {
            (Some(lat), Some(lon)) => Some(Geodesy::new(lat, lon)),
            _ => None,
        };
        let mission_dir = f.path().parent().map(Path::to_path_buf);
        Ok(Self { community, geodesy, mission_dir })
    }

    /// Resolves a file named in a block by the one rule of [`mission_files::paths`]:
    /// relative to the mission file's folder (where pAntler starts the apps).
    pub fn resolve(&self, name: &str) -> PathBuf {
        mission_files::paths::resolve_in(self.mission_dir.as_deref(), Path::new(name))
    }
}

/// Every `key = VAR=VALUE` flag of a block; a refused one is reported at its value.
pub(crate) fn flags(r: &mut ConfigReader<'_>, key: &str) -> Vec<Flag> {
    let mut out = Vec::new();
    for e in r.list(key) {
        match Flag::parse(&e.spaced) {
            Ok(f) => out.push(f),
            Err(m) => r.error_at(e, m.to_string()),
        }
    }
    out
}

/// A model posting as a harness posting.
pub(crate) fn to_app(p: Posting) -> AppPosting {
    match p.value {
        PostValue::Str(s) => AppPosting::notify(p.var, s),
        PostValue::Num(v) => AppPosting::notify(p.var, v),
    }
}

/// Model postings as harness postings.
pub(crate) fn to_app_all(v: Vec<Posting>) -> Vec<AppPosting> {
    v.into_iter().map(to_app).collect()
}

/// The variable name of a mail message (empty if not UTF-8).
pub(crate) fn key(m: &Message) -> &str {
    std::str::from_utf8(&m.key).unwrap_or("")
}

/// The string value of a mail message (`None` for doubles and non-UTF-8).
pub(crate) fn text(m: &Message) -> Option<&str> {
    if m.data_type == DataType::Double {
        return None;
    }
    std::str::from_utf8(&m.sval).ok()
}

/// The double value of a mail message (`None` for strings or non-finite values).
pub(crate) fn num(m: &Message) -> Option<f64> {
    (m.data_type == DataType::Double && m.dval.is_finite()).then_some(m.dval)
}

/// A boolean carried as a string (`true`/`false`, case-insensitive) or a double (≠ 0).
pub(crate) fn boolean(m: &Message) -> Option<bool> {
    match m.data_type {
        DataType::Double => Some(m.dval != 0.0),
        _ => mission_files::config::parse_bool(text(m)?.trim()),
    }
}

/// Extracts a configuration, logging its warnings; errors become one [`AppError::Config`].
pub(crate) fn read_config<T: FromProcessConfig>(block: &ProcessConfig) -> Result<T, AppError> {
    let ex = extract::<T>(block).map_err(|e| AppError::config_plain(e.to_string()))?;
    for w in &ex.warnings {
        tracing::warn!("{w}");
    }
    Ok(ex.value)
}

/// Counts and logs unusable mail (the originals' run warnings).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MailProblems {
    /// Messages that were dropped.
    pub count: u64,
    /// The last reason.
    pub last: Option<String>,
}

impl MailProblems {
    pub(crate) fn note(&mut self, app: &str, var: &str, why: impl std::fmt::Display) {
        self.count += 1;
        let msg = format!("{var}: {why}");
        tracing::warn!(app, "{msg}");
        self.last = Some(msg);
    }
}
