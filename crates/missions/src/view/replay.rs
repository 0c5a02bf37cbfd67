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
}

impl Replay {
    /// Loads alog files and the `.alog` files under directories (recursively, sorted).
    /// Times are absolute (LOGSTART + time) when files have different LOGSTARTs, else as
    /// written.
    pub fn load(paths: &[PathBuf]) -> Result<Replay, String> {
        let mut files = Vec::new();
        for p in paths {
            collect(p, &mut files)?;
        }
        if files.is_empty() {
            return Err(format!("no .alog files in {}", show(paths)));
        }
        let mut per_file = Vec::new();
        for f in &files {
            let h = std::fs::File::open(f).map_err(|e| format!("{}: {e}", f.display()))?;
            let r =
                AlogReader::new(BufReader::new(h)).map_err(|e| format!("{}: {e}", f.display()))?;
            let start = r.header().logstart.unwrap_or(0.0);
            let mut ev = Vec::new();
            for item in r {
                match item.map_err(|e| format!("{}: {e}", f.display()))? {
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
        let mut events = Vec::new();
        for (start, ev) in per_file {
            let off = if same { 0.0 } else { start };
            events.extend(ev.into_iter().map(|(t, v, s)| (t + off, v, s)));
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Replay { events, files })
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
        let mut s = ViewState { warp: 1.0, ..ViewState::default() };
        let end = self.events.partition_point(|e| e.0 <= t);
        for (et, var, val) in &self.events[..end] {
            s.apply(*et, var, val);
        }
        s.time = t;
        s
    }
}

fn show(p: &[PathBuf]) -> String {
    p.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
}

fn collect(p: &Path, out: &mut Vec<PathBuf>) -> Result<(), String> {
    let meta = std::fs::metadata(p).map_err(|e| format!("{}: {e}", p.display()))?;
    if meta.is_file() {
        out.push(p.to_path_buf());
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(p)
        .map_err(|e| format!("{}: {e}", p.display()))?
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
