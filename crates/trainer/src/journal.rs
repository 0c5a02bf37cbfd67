//! The mid-generation journal, `trial_<t>/journal.csv`: every rollout of the running
//! generation is appended the moment its result reaches rank 0, one whole line at a time,
//! so a run killed after an hour of a generation of full missions loses only the missions
//! that were running. `--resume` reloads the newest checkpoint, rebuilds the next
//! generation from it (selection and mutation are seeded, so it is the same generation),
//! takes the journal's results and runs only the missing rollouts. The journal is deleted
//! once the generation's checkpoint is written.
//!
//! Layout:
//!
//! ```text
//! # mmocic train journal: trial 0, generation 5, context 9c1b0a2f3e4d5c6b, 1000 rollouts of 4 vehicles
//! generation,index,context,team_fitness,shaped_fitness,failure
//! 5,17,9c1b0a2f3e4d5c6b,3fe0000000000000,3fd0000000000000;3fc0000000000000;0;0,
//! ```
//!
//! * `index` is the rollout's task index (team `index / R`, rollout `index % R`, R rollouts
//!   per team); lines come in the order the rollouts finished, which depends on threads and
//!   ranks (the outputs made from them do not);
//! * `context` is a digest of what the generation evaluates (its populations' gene bits, the
//!   teams' members, the rollout seeds), so the results of another generation, or of the
//!   same generation number of another run, are never taken;
//! * fitness values are their IEEE-754 bits in hex (exact), `shaped_fitness` one per vehicle
//!   separated by `;`; `failure` is the message of a failed mission (escaped: `\\`, `\n`,
//!   `\r`), empty when it succeeded.
//!
//! What a resume does with the file it finds:
//! * a last line without its newline (the process was killed while writing it) is ignored
//!   and cut off before new lines are appended;
//! * a journal of an older generation (the process was killed after that generation's
//!   checkpoint was written, before the journal was deleted) is discarded, with a message;
//! * a journal of this generation with another context, another trial or another size, or of
//!   a later generation, is refused with an error: the run directory mixes files of two runs
//!   (or the trainer changed how it selects), and its results cannot be this generation's.
//!   Deleting the file reruns the generation from its start;
//! * any other malformed line is an error naming the file and line.

use crate::ccea::{Genome, Team};
use crate::fitness::RolloutFitness;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write as _};
use std::path::{Path, PathBuf};

/// The journal's file name in a trial directory.
pub const JOURNAL_FILE: &str = "journal.csv";

/// One rollout's result: its fitness and, when the mission failed, why.
pub type Outcome = (RolloutFitness, Option<String>);

const COLUMNS: &str = "generation,index,context,team_fitness,shaped_fitness,failure";

/// A 64-bit FNV-1a digest, written out here (not `std`'s hasher, which may change between
/// Rust releases) so a journal committed on one machine is accepted on another.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
}

/// The digest of a generation's context: trial, generation, every population's genes (as
/// bits), every team's members, the rollout seeds.
pub fn context_digest(
    trial: usize,
    generation: usize,
    pops: &[Vec<Genome>],
    teams: &[Team],
    seeds: &[u64],
) -> u64 {
    let mut h = Fnv::new();
    h.bytes(b"mmocic train generation");
    h.u64(trial as u64);
    h.u64(generation as u64);
    h.u64(pops.len() as u64);
    for p in pops {
        h.u64(p.len() as u64);
        for g in p {
            h.u64(g.len() as u64);
            for x in g {
                h.u64(x.to_bits());
            }
        }
    }
    h.u64(teams.len() as u64);
    for t in teams {
        h.u64(t.members.len() as u64);
        for &m in &t.members {
            h.u64(m as u64);
        }
    }
    h.u64(seeds.len() as u64);
    for &s in seeds {
        h.u64(s);
    }
    h.0
}

/// What the journal belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JournalKey {
    /// Trial.
    pub trial: usize,
    /// Generation.
    pub generation: usize,
    /// [`context_digest`] of the generation.
    pub context: u64,
    /// Rollouts in the generation (teams x rollouts per team).
    pub rollouts: usize,
    /// Vehicles per team (shaped fitness values per rollout).
    pub vehicles: usize,
}

impl JournalKey {
    fn header(&self) -> String {
        format!(
            "# mmocic train journal: trial {}, generation {}, context {:016x}, {} rollouts of {} vehicles",
            self.trial, self.generation, self.context, self.rollouts, self.vehicles
        )
    }

    fn parse_header(line: &str) -> Option<JournalKey> {
        let rest = line.strip_prefix("# mmocic train journal: trial ")?;
        let (trial, rest) = rest.split_once(", generation ")?;
        let (generation, rest) = rest.split_once(", context ")?;
        let (context, rest) = rest.split_once(", ")?;
        let (rollouts, rest) = rest.split_once(" rollouts of ")?;
        let vehicles = rest.strip_suffix(" vehicles")?;
        Some(JournalKey {
            trial: trial.parse().ok()?,
            generation: generation.parse().ok()?,
            context: u64::from_str_radix(context, 16).ok()?,
            rollouts: rollouts.parse().ok()?,
            vehicles: vehicles.parse().ok()?,
        })
    }
}

/// A journal that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// File system problem.
    #[error("{path}: {reason}")]
    Io {
        /// The journal.
        path: String,
        /// Why.
        reason: String,
    },
    /// The journal belongs to another generation or run.
    #[error("{path}: {reason}; it cannot hold this generation's results. Delete it to rerun the generation from its start (or use another --out)")]
    Foreign {
        /// The journal.
        path: String,
        /// What it belongs to and what was expected.
        reason: String,
    },
    /// A malformed line (other than a torn last line).
    #[error("{path}:{line}: {reason}")]
    Malformed {
        /// The journal.
        path: String,
        /// 1-based line.
        line: usize,
        /// Why.
        reason: String,
    },
}

/// The journal of the running generation, open for appending.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    key: JournalKey,
    /// `None` after a failed write: the generation goes on without a journal.
    file: Option<File>,
}

/// A journal opened for a generation: the file, the results it held (by task index), and
/// what was done to it (for the trial log and the user).
#[derive(Debug)]
pub struct Opened {
    /// The journal, open for appending.
    pub journal: Journal,
    /// `done[index]`: the journal's result of that rollout.
    pub done: Vec<Option<Outcome>>,
    /// Messages: a discarded old journal, a torn last line.
    pub notes: Vec<String>,
}

fn io(path: &Path, e: impl std::fmt::Display) -> JournalError {
    JournalError::Io { path: path.display().to_string(), reason: e.to_string() }
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('\n', "\\n").replace('\r', "\\r")
}

fn unescape(s: &str) -> Result<String, String> {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('\\') => out.push('\\'),
            Some('n') => out.push('\n'),
            Some('r') => out.push('\r'),
            other => {
                return Err(format!("bad escape \\{}", other.map(String::from).unwrap_or_default()))
            }
        }
    }
    Ok(out)
}

fn hex_f64(s: &str) -> Result<f64, String> {
    if s.len() != 16 {
        return Err(format!("{s:?} is not 16 hex digits"));
    }
    u64::from_str_radix(s, 16).map(f64::from_bits).map_err(|_| format!("{s:?} is not hex"))
}

/// One line (without its newline): `(index, outcome)`.
fn parse_line(line: &str, key: &JournalKey) -> Result<(usize, Outcome), String> {
    let f: Vec<&str> = line.splitn(6, ',').collect();
    let [generation, index, context, team, shaped, failure] = f.as_slice() else {
        return Err(format!("expected 6 fields ({COLUMNS}), got {}", f.len()));
    };
    let generation: usize =
        generation.parse().map_err(|_| format!("generation {generation:?} is not a number"))?;
    let context = u64::from_str_radix(context, 16).map_err(|_| format!("context {context:?}"))?;
    if generation != key.generation || context != key.context {
        return Err(format!(
            "a result of generation {generation} context {context:016x} in the journal of generation {} context {:016x}",
            key.generation, key.context
        ));
    }
    let index: usize = index.parse().map_err(|_| format!("index {index:?} is not a number"))?;
    if index >= key.rollouts {
        return Err(format!("index {index} beyond the generation's {} rollouts", key.rollouts));
    }
    let team = hex_f64(team)?;
    let shaped = shaped.split(';').map(hex_f64).collect::<Result<Vec<f64>, String>>()?;
    if shaped.len() != key.vehicles {
        return Err(format!(
            "{} shaped fitness values for {} vehicles",
            shaped.len(),
            key.vehicles
        ));
    }
    let failure = if failure.is_empty() { None } else { Some(unescape(failure)?) };
    Ok((index, (RolloutFitness { team, shaped }, failure)))
}

fn same(a: &Outcome, b: &Outcome) -> bool {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    a.0.team.to_bits() == b.0.team.to_bits() && bits(&a.0.shaped) == bits(&b.0.shaped) && a.1 == b.1
}

impl Journal {
    /// Opens the journal at `path` for the generation `key`: reads what it holds (see the
    /// module's rules), and leaves it ready for appending. No file: an empty journal.
    pub fn open(path: &Path, key: JournalKey) -> Result<Opened, JournalError> {
        let mut done: Vec<Option<Outcome>> = vec![None; key.rollouts];
        let mut notes = Vec::new();
        let whole = match File::open(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(io(path, e)),
            Ok(f) => Self::read(path, f, &key, &mut done, &mut notes)?,
        };
        let file = match whole {
            // Whole lines end at `len`; anything after it was being written when killed.
            Some(len) => {
                let f = OpenOptions::new().write(true).open(path).map_err(|e| io(path, e))?;
                f.set_len(len).map_err(|e| io(path, e))?;
                drop(f);
                OpenOptions::new().append(true).open(path).map_err(|e| io(path, e))?
            }
            None => {
                let tmp = path.with_extension("csv.tmp");
                std::fs::write(&tmp, format!("{}\n{COLUMNS}\n", key.header()))
                    .map_err(|e| io(&tmp, e))?;
                std::fs::rename(&tmp, path).map_err(|e| io(path, e))?;
                OpenOptions::new().append(true).open(path).map_err(|e| io(path, e))?
            }
        };
        Ok(Opened {
            journal: Journal { path: path.to_path_buf(), key, file: Some(file) },
            done,
            notes,
        })
    }

    /// Reads an existing journal into `done`; the length of its whole lines, or `None`
    /// when it is to be started afresh (empty, torn header, an older generation).
    fn read(
        path: &Path,
        f: File,
        key: &JournalKey,
        done: &mut [Option<Outcome>],
        notes: &mut Vec<String>,
    ) -> Result<Option<u64>, JournalError> {
        let shown = path.display().to_string();
        let mut r = BufReader::new(f);
        let mut buf = Vec::new();
        let mut len = 0u64;
        let mut line_no = 0usize;
        let mut columns = false;
        loop {
            buf.clear();
            let n = r.read_until(b'\n', &mut buf).map_err(|e| io(path, e))?;
            if n == 0 {
                break;
            }
            line_no += 1;
            if buf.last() != Some(&b'\n') {
                notes.push(format!(
                    "{shown}:{line_no}: ignored a torn last line (the run was killed while writing it)"
                ));
                break;
            }
            let malformed = |reason: String| JournalError::Malformed {
                path: shown.clone(),
                line: line_no,
                reason,
            };
            let text = std::str::from_utf8(&buf[..n - 1])
                .map_err(|_| malformed("not UTF-8".into()))?
                .trim_end_matches('\r');
            match line_no {
                1 => {
                    let got = JournalKey::parse_header(text)
                        .ok_or_else(|| malformed(format!("not a journal header: {text:?}")))?;
                    if got.trial == key.trial && got.generation < key.generation {
                        notes.push(format!(
                            "{shown}: discarded the journal of generation {} (that generation's checkpoint was written before the run stopped)",
                            got.generation
                        ));
                        return Ok(None);
                    }
                    if got != *key {
                        return Err(JournalError::Foreign {
                            path: shown,
                            reason: format!(
                                "it is the journal of trial {}, generation {} (context {:016x}, {} rollouts of {} vehicles), this run's next generation is trial {}, generation {} (context {:016x}, {} rollouts of {} vehicles)",
                                got.trial, got.generation, got.context, got.rollouts, got.vehicles,
                                key.trial, key.generation, key.context, key.rollouts, key.vehicles
                            ),
                        });
                    }
                }
                2 if text == COLUMNS => columns = true,
                2 => return Err(malformed(format!("expected the column line {COLUMNS:?}"))),
                _ => {
                    let (i, out) = parse_line(text, key).map_err(malformed)?;
                    match &done[i] {
                        Some(prev) if !same(prev, &out) => {
                            return Err(malformed(format!(
                                "rollout {i} appears twice with different results"
                            )))
                        }
                        Some(_) => {}
                        None => done[i] = Some(out),
                    }
                }
            }
            len += n as u64;
        }
        // Empty, or killed while writing its first two lines: nothing to keep, start afresh.
        Ok(columns.then_some(len))
    }

    /// The journal's file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends rollout `index`'s result as one whole line (one write, no buffering). After
    /// a failed write the journal stops (the error is returned once) and the generation
    /// goes on without it.
    pub fn record(&mut self, index: usize, out: &Outcome) -> Result<(), JournalError> {
        let Some(file) = self.file.as_mut() else { return Ok(()) };
        let shaped: Vec<String> =
            out.0.shaped.iter().map(|x| format!("{:016x}", x.to_bits())).collect();
        let line = format!(
            "{},{index},{:016x},{:016x},{},{}\n",
            self.key.generation,
            self.key.context,
            out.0.team.to_bits(),
            shaped.join(";"),
            out.1.as_deref().map(escape).unwrap_or_default()
        );
        if let Err(e) = file.write_all(line.as_bytes()) {
            self.file = None;
            return Err(io(&self.path, e));
        }
        Ok(())
    }

    /// Deletes the journal (its generation's checkpoint is written).
    pub fn remove(self) -> Result<(), JournalError> {
        drop(self.file);
        match std::fs::remove_file(&self.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io(&self.path, e)),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(generation: usize, context: u64) -> JournalKey {
        JournalKey { trial: 0, generation, context, rollouts: 4, vehicles: 2 }
    }

    fn outcome(x: f64, failure: Option<&str>) -> Outcome {
        (RolloutFitness { team: x, shaped: vec![x / 3.0, -0.0] }, failure.map(String::from))
    }

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("mmocic-journal-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(JOURNAL_FILE)
    }

    #[test]
    fn results_round_trip_bit_for_bit_and_a_torn_line_is_cut() {
        let path = scratch("roundtrip");
        let mut o = Journal::open(&path, key(3, 7)).unwrap();
        assert!(o.done.iter().all(Option::is_none));
        o.journal.record(2, &outcome(0.1 + 0.2, None)).unwrap();
        o.journal.record(0, &outcome(-100.0, Some("a,b\\c\nd"))).unwrap();
        drop(o);
        // Killed while writing a third line.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"3,1,0000000000000007,3fe0").unwrap();
        drop(f);
        let mut o = Journal::open(&path, key(3, 7)).unwrap();
        assert!(o.notes[0].contains(":5: ignored a torn last line"), "{:?}", o.notes);
        let got = o.done.clone();
        assert!(same(got[2].as_ref().unwrap(), &outcome(0.1 + 0.2, None)));
        assert!(same(got[0].as_ref().unwrap(), &outcome(-100.0, Some("a,b\\c\nd"))));
        assert!(got[1].is_none() && got[3].is_none());
        // The torn tail is gone before new lines are appended.
        o.journal.record(1, &outcome(0.5, None)).unwrap();
        drop(o);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 5, "{text}");
        let o = Journal::open(&path, key(3, 7)).unwrap();
        assert!(o.notes.is_empty() && o.done.iter().filter(|d| d.is_some()).count() == 3);
        o.journal.remove().unwrap();
        assert!(!path.exists());
    }

    #[test]
    fn an_older_journal_is_discarded_and_a_foreign_one_refused() {
        let path = scratch("stale");
        let mut o = Journal::open(&path, key(3, 7)).unwrap();
        o.journal.record(1, &outcome(0.25, None)).unwrap();
        drop(o);
        for (k, what) in [(key(3, 8), "context 0000000000000008"), (key(2, 7), "generation 2")] {
            let e = Journal::open(&path, k).unwrap_err();
            let m = e.to_string();
            assert!(m.contains("journal of trial 0, generation 3") && m.contains(what), "{m}");
            assert!(m.contains("Delete it to rerun the generation"), "{m}");
        }
        let o = Journal::open(&path, key(4, 9)).unwrap();
        assert!(o.notes[0].contains("discarded the journal of generation 3"), "{:?}", o.notes);
        assert!(o.done.iter().all(Option::is_none));
        drop(o);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            format!("{}\n{COLUMNS}\n", key(4, 9).header())
        );
    }

    #[test]
    fn a_malformed_line_names_its_line() {
        let path = scratch("malformed");
        let head = format!("{}\n{COLUMNS}\n", key(1, 5).header());
        for (row, why) in [
            (
                "1,9,0000000000000005,3fe0000000000000,0000000000000000;0000000000000000,\n",
                "index 9",
            ),
            ("1,0,0000000000000005,3fe0000000000000,0000000000000000,\n", "1 shaped fitness"),
            (
                "1,0,0000000000000006,3fe0000000000000,0000000000000000;0000000000000000,\n",
                "context 0000000000000006",
            ),
            ("1,0,0000000000000005,0.5,0000000000000000;0000000000000000,\n", "\"0.5\""),
        ] {
            std::fs::write(&path, format!("{head}{row}")).unwrap();
            let m = Journal::open(&path, key(1, 5)).unwrap_err().to_string();
            assert!(m.contains(":3: ") && m.contains(why), "{m}");
        }
        let a = "1,0,0000000000000005,3fe0000000000000,0000000000000000;0000000000000000,\n";
        let b = "1,0,0000000000000005,3fd0000000000000,0000000000000000;0000000000000000,\n";
        std::fs::write(&path, format!("{head}{a}{a}")).unwrap();
        assert_eq!(Journal::open(&path, key(1, 5)).unwrap().done[0].as_ref().unwrap().0.team, 0.5);
        std::fs::write(&path, format!("{head}{a}{b}")).unwrap();
        let m = Journal::open(&path, key(1, 5)).unwrap_err().to_string();
        assert!(m.contains(":4: rollout 0 appears twice"), "{m}");
    }

    #[test]
    fn the_digest_sees_every_part_of_the_context() {
        let pops = vec![vec![vec![0.5, -1.0]; 2]; 2];
        let teams = vec![
            Team { team_id: 2, members: vec![0, 1] },
            Team { team_id: 1, members: vec![1, 0] },
        ];
        let d = context_digest(0, 1, &pops, &teams, &[3, 4]);
        let mut p2 = pops.clone();
        p2[1][0][1] = -1.0000000000000002;
        let mut t2 = teams.clone();
        t2[0].members = vec![1, 1];
        assert_ne!(d, context_digest(0, 1, &p2, &teams, &[3, 4]));
        assert_ne!(d, context_digest(0, 1, &pops, &t2, &[3, 4]));
        assert_ne!(d, context_digest(0, 1, &pops, &teams, &[3, 5]));
        assert_ne!(d, context_digest(0, 2, &pops, &teams, &[3, 4]));
        assert_ne!(d, context_digest(1, 1, &pops, &teams, &[3, 4]));
        assert_eq!(d, context_digest(0, 1, &pops, &teams, &[3, 4]));
    }
}
