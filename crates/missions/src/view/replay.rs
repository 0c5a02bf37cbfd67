//! Replay of alog files: the drawable postings of every file, in time order.

use std::io::BufReader;
use std::path::{Path, PathBuf};

use mission_files::alog::{AlogItem, AlogReader};

use super::state::ViewState;

/// The variables the viewer draws (everything else in the logs is skipped on load).
fn drawn(var: &str) -> bool {
    matches!(
        var,
        "NODE_REPORT"
            | "NODE_REPORT_LOCAL"
            | "RESCUED_SWIMMER"
            | "FOUND_SWIMMER"
            | "RESCUE_REGION"
            | "VIEW_POLYGON"
            | "VIEW_POINT"
            | "VIEW_SEGLIST"
            | "VIEW_CIRCLE"
            | "VIEW_MARKER"
    ) || var.starts_with("SWIMMER_ALERT")
}

/// The drawable postings of a set of alogs, sorted by time (stable: file order at ties).
#[derive(Debug, Clone, Default)]
pub struct Replay {
    events: Vec<(f64, String, String)>,
    files: Vec<PathBuf>,
    /// The state after every [`CHECKPOINT`]-th event (`checkpoints[k]`: after `k *
    /// CHECKPOINT` events), so that a seek applies at most that many events: a 12-vehicle
    /// mission has some 10^5 drawable postings, far too many to apply from the start at
    /// every frame.
    checkpoints: Vec<ViewState>,
    /// The MOOS time shown as 0 (the earliest LOGSTART when times are absolute).
    start: f64,
}

/// Why a replay cannot be loaded; each names the file or directory (the cause is in the
/// text, as `mmocic view` has always printed it).
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A file or directory cannot be read, or a file is not a readable .alog.
    #[error("{path}: {error}")]
    Io {
        /// The file or directory.
        path: String,
        /// Why.
        error: std::io::Error,
    },
    /// The paths hold no .alog file.
    #[error("no .alog files in {paths}")]
    NoFiles {
        /// The paths given, comma-separated.
        paths: String,
    },
}

impl ReplayError {
    fn io(path: &Path, error: std::io::Error) -> Self {
        ReplayError::Io { path: path.display().to_string(), error }
    }
}

/// Events between two replay checkpoints.
const CHECKPOINT: usize = 2000;

impl Replay {
    /// Loads alog files and the `.alog` files under directories (recursively, sorted).
    /// Times are absolute (LOGSTART + time) when files have different LOGSTARTs, else as
    /// written.
    pub fn load(paths: &[PathBuf]) -> Result<Replay, ReplayError> {
        let mut files = Vec::new();
        for p in paths {
            collect(p, &mut files)?;
        }
        if files.is_empty() {
            return Err(ReplayError::NoFiles { paths: show(paths) });
        }
        let mut per_file = Vec::new();
        for f in &files {
            let h = std::fs::File::open(f).map_err(|e| ReplayError::io(f, e))?;
            let r = AlogReader::new(BufReader::new(h)).map_err(|e| ReplayError::io(f, e))?;
            let start = r.header().logstart.unwrap_or(0.0);
            let mut ev = Vec::new();
            for item in r {
                match item.map_err(|e| ReplayError::io(f, e))? {
                    AlogItem::Entry(e) if drawn(&e.var) => {
                        let val = e.value_str().into_owned();
                        ev.push((e.time, e.var, val))
                    }
                    _ => {}
                }
            }
            per_file.push((start, ev));
        }
        let same = per_file.windows(2).all(|w| w[0].0 == w[1].0);
        let start =
            if same { 0.0 } else { per_file.iter().map(|f| f.0).fold(f64::INFINITY, f64::min) };
        let mut events = Vec::new();
        for (start, ev) in per_file {
            let off = if same { 0.0 } else { start };
            events.extend(ev.into_iter().map(|(t, v, s)| (t + off, v, s)));
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Replay::from_events(events, files, start))
    }

    /// A replay of `events` (sorted by time), with its checkpoints.
    fn from_events(events: Vec<(f64, String, String)>, files: Vec<PathBuf>, start: f64) -> Replay {
        let mut checkpoints = Vec::with_capacity(events.len() / CHECKPOINT + 1);
        let mut s = ViewState { warp: 1.0, start, ..ViewState::default() };
        for (i, (t, var, val)) in events.iter().enumerate() {
            if i % CHECKPOINT == 0 {
                checkpoints.push(s.clone());
            }
            s.apply(*t, var, val);
        }
        Replay { events, files, checkpoints, start }
    }

    /// The files read.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// The first and last time.
    pub fn range(&self) -> (f64, f64) {
        match (self.events.first(), self.events.last()) {
            (Some(a), Some(b)) => (a.0, b.0),
            _ => (0.0, 0.0),
        }
    }

    /// The state at time `t`: every posting up to `t` applied.
    pub fn state_at(&self, t: f64) -> ViewState {
        let end = self.events.partition_point(|e| e.0 <= t);
        // The last checkpoint at or before `end`, then the events after it: the same state
        // as applying every event from the start (`apply` depends only on the order).
        let k = (end / CHECKPOINT).min(self.checkpoints.len().saturating_sub(1));
        let mut s = match self.checkpoints.get(k) {
            Some(c) => c.clone(),
            None => ViewState { warp: 1.0, start: self.start, ..ViewState::default() },
        };
        let from = if self.checkpoints.is_empty() { 0 } else { k * CHECKPOINT };
        for (et, var, val) in &self.events[from..end] {
            s.apply(*et, var, val);
        }
        s.time = t;
        s
    }
}

fn show(p: &[PathBuf]) -> String {
    p.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
}

fn collect(p: &Path, out: &mut Vec<PathBuf>) -> Result<(), ReplayError> {
    let meta = std::fs::metadata(p).map_err(|e| ReplayError::io(p, e))?;
    if meta.is_file() {
        out.push(p.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(p)
        .map_err(|e| ReplayError::io(p, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for e in entries {
        if e.is_dir() {
            collect(&e, out)?;
        } else if e.extension().is_some_and(|x| x == "alog") {
            out.push(e);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seek_from_a_checkpoint_is_the_state_from_the_start() {
        let mut events = Vec::new();
        for i in 0..(3 * CHECKPOINT + 77) {
            let t = i as f64 * 0.05;
            let v = i % 12;
            let r = format!("NAME=v{v},X={},Y={},HDG={},SPD=1", i % 97, i % 31, i % 360);
            events.push((t, "NODE_REPORT".to_string(), r));
            if i % 500 == 0 {
                events.push((t, "SWIMMER_ALERT".to_string(), format!("x=1,y=2,id={i}")));
            }
        }
        let replay = Replay::from_events(events.clone(), Vec::new(), 0.0);
        for t in [0.0, 12.34, 100.0, 199.99, 300.0, 1e9] {
            let mut want = ViewState { warp: 1.0, ..ViewState::default() };
            for (et, var, val) in events.iter().filter(|e| e.0 <= t) {
                want.apply(*et, var, val);
            }
            want.time = t;
            assert_eq!(replay.state_at(t), want, "t = {t}");
        }
    }
}

#[cfg(test)]
mod error_tests {
    use super::*;

    #[test]
    fn issue_17_replay_errors_name_the_path() {
        let missing = PathBuf::from("/nonexistent/replay/dir");
        let e = Replay::load(std::slice::from_ref(&missing)).err().unwrap();
        assert!(matches!(e, ReplayError::Io { .. }), "{e:?}");
        assert!(e.to_string().starts_with("/nonexistent/replay/dir: "), "{e}");
        let empty = std::env::temp_dir().join(format!("replay-empty-{}", std::process::id()));
        std::fs::create_dir_all(&empty).unwrap();
        let e = Replay::load(std::slice::from_ref(&empty)).err().unwrap();
        assert_eq!(e.to_string(), format!("no .alog files in {}", empty.display()));
        let _ = std::fs::remove_dir_all(&empty);
    }
}
