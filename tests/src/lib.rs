//! Shared test support for every crate of the workspace, and the home of the cross-crate tests
//! (`tests/tests/`).
//!
//! The crates dev-depend on this library (it has no dependencies itself, so no cycle arises) for
//! one thing written once: where the golden data recorded from the C++ MOOS / MOOS-IvP lives
//! (`../shared/data` relative to the repository root) and how a test reads it. A test that cannot
//! find the data FAILS with one message naming the path it looked at; it never skips.

use std::path::{Path, PathBuf};

/// The repository root (this crate lives in `<root>/tests`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The golden data directory, `../shared/data` relative to the repository root. Fails the test
/// when it is missing.
pub fn data_dir() -> PathBuf {
    let p = repo_root().join("../shared/data");
    if !p.is_dir() {
        missing(&p, "directory", None);
    }
    p
}

/// A path under the golden data directory that must exist (file or directory); fails the test
/// when it does not.
pub fn data_path(rel: impl AsRef<Path>) -> PathBuf {
    let p = data_dir().join(rel);
    if !p.exists() {
        missing(&p, "path", None);
    }
    p
}

/// A file under the golden data directory read as text; fails the test when it cannot be read.
pub fn read_data(rel: impl AsRef<Path>) -> String {
    let p = data_dir().join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| missing(&p, "file", Some(&e)))
}

/// A file under the golden data directory read as bytes; fails the test when it cannot be read.
pub fn read_data_bytes(rel: impl AsRef<Path>) -> Vec<u8> {
    let p = data_dir().join(rel);
    std::fs::read(&p).unwrap_or_else(|e| missing(&p, "file", Some(&e)))
}

/// Every file under `dir`, as (path relative to `dir`, bytes), directories walked in sorted
/// order: the one reader the run-directory comparisons (train, resume, MPI) filter and compare.
pub fn dir_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        let fail = |e: std::io::Error| -> ! { panic!("reading {}: {e}", d.display()) };
        let mut entries: Vec<PathBuf> = std::fs::read_dir(d)
            .unwrap_or_else(|e| fail(e))
            .map(|e| e.unwrap_or_else(|e| fail(e)).path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap_or(&p).display().to_string();
                let bytes =
                    std::fs::read(&p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()));
                out.push((rel, bytes));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out
}

/// SplitMix64 (Steele, Lea and Flood; the `splitmix64` of Vigna's generators): the one small
/// deterministic random stream of the tests that need draws without a `rand` dependency (the
/// weight-format sweep, the fuzz mutator). The same seed gives the same sequence everywhere.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A stream starting from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform draw in [0, 1) from the top 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A draw in `0..n` (by remainder; 0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }
}

/// The one failure message of a missing golden file.
fn missing(p: &Path, what: &str, err: Option<&std::io::Error>) -> ! {
    let why = err.map(|e| format!(" ({e})")).unwrap_or_default();
    panic!(
        "golden data {what} {} not found{why}: the tests need ../shared/data relative to the \
         repository root (the goldens recorded from the C++ MOOS / MOOS-IvP)",
        p.display()
    )
}

/// The wire captures of `shared/data/moos-wire/*.hex` (format in that folder's README).
pub mod moos_wire {
    /// Every capture the spec's index (§19) lists; a missing one fails the tests.
    pub const CAPTURES: &[&str] = &[
        "handshake",
        "register",
        "notify_double",
        "notify_string",
        "notify_binary",
        "mail_throttle",
        "wildcard",
        "unregister",
        "db_variables",
        "server_request",
        "duplicate_name",
        "big_binary",
        "umm_app",
        "timewarp",
        "consolidation",
        "sync_client",
        "edge_banner",
        "edge_silent",
        "edge_banner_only",
        "edge_garbage",
        "edge_neg_len",
        "edge_huge_len",
        "edge_neg_strlen",
        "edge_msglen_lie",
        "edge_misc",
        "edge_no_heartbeat",
    ];

    /// The captures made with library clients (LIBCLIENT / umm), per the README: the first 15.
    pub const LIB_CAPTURES: &[&str] = CAPTURES.split_at(15).0;

    /// The `moos-wire` directory.
    pub fn dir() -> std::path::PathBuf {
        super::data_path("moos-wire")
    }
}

/// The golden CSV files (ivp-golden, moos-ivp-learn/golden): commas, double-quoted fields with
/// `""` escapes, empty lines and `#` comment lines skipped.
pub mod csv {
    use std::path::Path;

    /// Every record of a golden CSV file, the header row included.
    pub fn read_rows(rel: impl AsRef<Path>) -> Vec<Vec<String>> {
        super::read_data(rel)
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
            .map(split_line)
            .collect()
    }

    /// The header and the data rows of a golden CSV file; fails the test when it has no header.
    pub fn read(rel: impl AsRef<Path>) -> (Vec<String>, Vec<Vec<String>>) {
        let rel = rel.as_ref();
        let mut rows = read_rows(rel);
        assert!(!rows.is_empty(), "golden file {} is empty", rel.display());
        let header = rows.remove(0);
        (header, rows)
    }

    /// The data rows as maps column -> value.
    pub fn read_maps(rel: impl AsRef<Path>) -> Vec<std::collections::HashMap<String, String>> {
        let (h, rows) = read(rel);
        rows.into_iter().map(|r| h.iter().cloned().zip(r).collect()).collect()
    }

    /// One CSV record: a quote opens a field only at its start; `""` inside quotes is a quote.
    pub fn split_line(line: &str) -> Vec<String> {
        let mut out = Vec::new();
        let mut cur = String::new();
        let mut quoted = false;
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match (c, quoted) {
                ('"', false) if cur.is_empty() => quoted = true,
                ('"', true) => {
                    if chars.peek() == Some(&'"') {
                        cur.push('"');
                        chars.next();
                    } else {
                        quoted = false;
                    }
                }
                (',', false) => out.push(std::mem::take(&mut cur)),
                (c, _) => cur.push(c),
            }
        }
        out.push(cur);
        out
    }
}
