//! Shared test helpers: the golden data directory (never skipped when missing).
#![allow(dead_code, unused_imports)]

pub(crate) use mmocic_tests::{data_dir, data_path as data_file};
