//! Shared helpers for the missions tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// `/work/shared/data` (as `../shared/data` from the repository root).
pub fn data_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data"))
}

/// Reads a data file or fails the test with a clear message.
pub fn read_data(rel: &str) -> String {
    let p = data_dir().join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| {
        panic!(
            "golden data file {} not found/readable ({e}); the tests need /work/shared/data",
            p.display()
        )
    })
}
