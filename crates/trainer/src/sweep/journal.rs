//! The sweep's mission journal (`missions.csv`): each mission is appended the moment it
//! finishes, so a sweep that is killed after hours resumes where it stopped, with the
//! results an uninterrupted sweep would give.
//!
//! Layout: a `# <identity>` line naming what was swept (scenario, team), a CSV header
//! `policy,nn_weight,colregs_weight,seed,rescued@T,near_misses@T,...` naming the
//! evaluation times, then one row per mission in the sweep's order (setting, then seed), which
//! does not depend on how many threads or ranks ran them. Numbers are
//! written in Rust's shortest round-trip form, so a resumed sweep reads back the exact bits.

use super::{SweepError, SweepOutcome};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// A mission of the sweep: policy, NN weight and COLREGs weight (as bits), seed.
type Key = (String, u64, u64, u64);

/// Finished missions of a sweep, on disk.
#[derive(Debug)]
pub struct SweepJournal {
    path: PathBuf,
    times: usize,
    file: Mutex<File>,
    done: HashMap<Key, Vec<SweepOutcome>>,
}

fn journal_err(path: &Path, reason: impl std::fmt::Display) -> SweepError {
    SweepError::Journal { path: path.display().to_string(), reason: reason.to_string() }
}

fn header(identity: &str, times: &[f64]) -> String {
    // One line whatever the identity holds.
    let identity = identity.replace(['\n', '\r'], " ");
    let mut h = format!("# {identity}\npolicy,nn_weight,colregs_weight,seed");
    for t in times {
        let _ = write!(h, ",rescued@{t},near_misses@{t}");
    }
    h.push('\n');
    h
}

impl SweepJournal {
    /// Starts an empty journal at `path` for a sweep described by `identity` and
    /// evaluated at `times`; an old file there is replaced.
    pub fn create(path: &Path, identity: &str, times: &[f64]) -> Result<Self, SweepError> {
        let mut file = File::create(path).map_err(|e| journal_err(path, e))?;
        file.write_all(header(identity, times).as_bytes()).map_err(|e| journal_err(path, e))?;
        // Rows are appended (O_APPEND), as after a resume: a second sweep writing the same
        // journal by mistake then adds whole rows instead of overwriting the first one's
        // (a non-append handle wrote at its own offset, over the other's rows).
        drop(file);
        let file = OpenOptions::new().append(true).open(path).map_err(|e| journal_err(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            times: times.len(),
            file: Mutex::new(file),
            done: HashMap::new(),
        })
    }

    /// Opens the journal at `path` to go on with it: the missions it holds are not run
    /// again. Its first two lines must be the ones this sweep would write (same identity
    /// and times). A last row cut short by a kill is dropped from the file. No file at
    /// `path` starts an empty journal.
    pub fn resume(path: &Path, identity: &str, times: &[f64]) -> Result<Self, SweepError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Self::create(path, identity, times)
            }
            Err(e) => return Err(journal_err(path, e)),
        };
        let want = header(identity, times);
        if !text.starts_with(&want) {
            let got: Vec<&str> = text.lines().take(2).collect();
            return Err(journal_err(
                path,
                format!(
                    "was written by another sweep: its header is {:?}, this sweep's is {:?} \
                     (run without --resume, or use another --out)",
                    got.join("\n"),
                    want.trim_end()
                ),
            ));
        }
        // Whole rows end in a newline; anything after the last one was being written.
        let whole = text.rfind('\n').map_or(0, |i| i + 1);
        let mut done = HashMap::new();
        for (i, row) in text[want.len()..whole].lines().enumerate() {
            let line = i + 3;
            let (key, out) = parse_row(row, times.len())
                .map_err(|reason| journal_err(path, format!("line {line}: {reason}")))?;
            done.insert(key, out);
        }
        let file = OpenOptions::new().write(true).open(path).map_err(|e| journal_err(path, e))?;
        file.set_len(whole as u64).map_err(|e| journal_err(path, e))?;
        let file = OpenOptions::new().append(true).open(path).map_err(|e| journal_err(path, e))?;
        Ok(Self { path: path.to_path_buf(), times: times.len(), file: Mutex::new(file), done })
    }

    /// How many missions the journal held when it was opened.
    pub fn resumed(&self) -> usize {
        self.done.len()
    }

    /// The outcomes of a mission the journal held when it was opened.
    pub fn get(&self, policy: &str, nn: f64, col: f64, seed: u64) -> Option<&[SweepOutcome]> {
        self.done.get(&(policy.to_string(), nn.to_bits(), col.to_bits(), seed)).map(Vec::as_slice)
    }

    /// Appends a finished mission (one whole row, flushed to the file at once).
    pub fn record(
        &self,
        policy: &str,
        nn: f64,
        col: f64,
        seed: u64,
        out: &[SweepOutcome],
    ) -> Result<(), SweepError> {
        if out.len() != self.times {
            return Err(journal_err(
                &self.path,
                format!("{} outcomes for {} evaluation times", out.len(), self.times),
            ));
        }
        if policy.contains([',', '\n']) {
            return Err(journal_err(&self.path, format!("policy name {policy:?}")));
        }
        let mut row = format!("{policy},{nn},{col},{seed}");
        for o in out {
            let _ = write!(row, ",{},{}", o.rescued, o.near_misses);
        }
        row.push('\n');
        let mut file = self.file.lock().map_err(|_| journal_err(&self.path, "lock poisoned"))?;
        file.write_all(row.as_bytes()).map_err(|e| journal_err(&self.path, e))
    }
}

fn parse_row(row: &str, times: usize) -> Result<(Key, Vec<SweepOutcome>), String> {
    let f: Vec<&str> = row.split(',').collect();
    if f.len() != 4 + 2 * times {
        return Err(format!("expected {} fields, got {}", 4 + 2 * times, f.len()));
    }
    let num = |k: usize| -> Result<f64, String> {
        f[k].parse::<f64>().map_err(|_| format!("field {} {:?} is not a number", k + 1, f[k]))
    };
    let seed = f[3].parse::<u64>().map_err(|_| format!("field 4 {:?} is not a seed", f[3]))?;
    let out = (0..times)
        .map(|t| Ok(SweepOutcome { rescued: num(4 + 2 * t)?, near_misses: num(5 + 2 * t)? }))
        .collect::<Result<_, String>>()?;
    Ok(((f[0].to_string(), num(1)?.to_bits(), num(2)?.to_bits(), seed), out))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two sweeps writing one journal by mistake (found running the ablation sweep's two
    /// policies as two processes into one --out): the first sweep's handle was not in append
    /// mode and wrote its rows over the second's, losing some and leaving torn ones.
    #[test]
    fn two_writers_of_one_journal_keep_every_row_whole() {
        let dir = std::env::temp_dir().join(format!("mmocic-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        let path = dir.join("missions.csv");
        let times = [100.0];
        let first = SweepJournal::create(&path, "x", &times).unwrap_or_else(|e| panic!("{e}"));
        let second = SweepJournal::resume(&path, "x", &times).unwrap_or_else(|e| panic!("{e}"));
        let out = [SweepOutcome { rescued: 3.0, near_misses: 1.0 }];
        first.record("baseline", 450.0, 0.0, 1, &out).unwrap_or_else(|e| panic!("{e}"));
        second.record("coevolved", 450.0, 0.0, 1, &out).unwrap_or_else(|e| panic!("{e}"));
        first.record("baseline", 450.0, 0.0, 2, &out).unwrap_or_else(|e| panic!("{e}"));
        let back = SweepJournal::resume(&path, "x", &times).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.resumed(), 3);
        for (policy, seed) in [("baseline", 1), ("coevolved", 1), ("baseline", 2)] {
            assert_eq!(back.get(policy, 450.0, 0.0, seed), Some(&out[..]), "{policy} {seed}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
