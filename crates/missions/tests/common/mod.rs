//! Shared helpers for the missions tests: the golden data locator of the workspace.
#![allow(dead_code, unused_imports)]

pub(crate) use mmocic_tests::{data_dir, read_data};
