//! Shared helpers of the `core_*` golden tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// Root of the shared golden data (`/work/shared/data` next to the repo).
pub fn data_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data"))
}

/// Reads a golden file; panics (test failure) with a clear message if it is missing.
pub fn read_golden(rel: &str) -> String {
    let p = data_root().join(rel);
    match std::fs::read_to_string(&p) {
        Ok(s) => s,
        Err(e) => panic!(
            "golden data file {} not found/readable ({e}); the tests need ../shared/data \
             relative to the repository root",
            p.display()
        ),
    }
}

/// Compares `got` to a golden value printed with `decimals` decimals:
/// passes if within half a unit of the last printed digit (plus 1e-12) or
/// within 1e-9 relative.
pub fn close_printed(got: f64, want: f64, decimals: i32) -> bool {
    let abs_tol = 0.5 * 10f64.powi(-decimals) + 1e-12;
    let d = (got - want).abs();
    d <= abs_tol || d <= 1e-9 * want.abs()
}
