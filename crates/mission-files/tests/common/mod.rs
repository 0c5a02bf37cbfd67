//! Shared test helpers: the golden data directory (never skipped when missing).
#![allow(dead_code)]

use std::path::PathBuf;

/// `../shared/data` relative to the repository root. Panics (fails the test) if absent.
pub fn data_dir() -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data"));
    assert!(
        p.is_dir(),
        "golden data directory {} not found: tests need ../shared/data next to the repository",
        p.display()
    );
    p
}

/// A file under the data directory; fails the test if it does not exist.
pub fn data_file(rel: &str) -> PathBuf {
    let p = data_dir().join(rel);
    assert!(p.is_file(), "golden data file {} not found", p.display());
    p
}
