//! End-to-end tests across the mmocic crates live in `tests/tests/`; this library is empty on
//! purpose. Shared helpers for those tests go here.
