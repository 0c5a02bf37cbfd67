//! Shared helpers of the `core_*` golden tests.
#![allow(dead_code, unused_imports)]

pub(crate) use mmocic_tests::{data_dir as data_root, read_data as read_golden};

/// Compares `got` to a golden value printed with `decimals` decimals:
/// passes if within half a unit of the last printed digit (plus 1e-12) or
/// within 1e-9 relative.
pub(crate) fn close_printed(got: f64, want: f64, decimals: i32) -> bool {
    let abs_tol = 0.5 * 10f64.powi(-decimals) + 1e-12;
    let d = (got - want).abs();
    d <= abs_tol || d <= 1e-9 * want.abs()
}
