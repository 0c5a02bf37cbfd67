//! The sans-IO helm (pHelmIvP-like) and its behaviors.
//!
//! This crate currently provides the IvP-independent numeric foundations the
//! behaviors are built on:
//! * [`geom`]: MOOS-IvP angle and geometry helpers (`angle360`, `relAng`,
//!   `projectPoint`, ...).

pub mod geom;
pub mod node_record;
