//! The sans-IO helm (pHelmIvP-like) and its behaviors.
//!
//! This crate currently provides the IvP-independent numeric foundations the
//! behaviors are built on:
//! * [`geom`]: MOOS-IvP angle and geometry helpers (`angle360`, `relAng`,
//!   `projectPoint`, ...).
//! * [`extrapolation`]: `LinearExtrapolator` and ledger-style contact extrapolation.
//! * [`sensor`]: the authors' sector sensor (pSectorSense) and its reading string.
//! * [`network`]: the policy network, its CSV format and genome mapping.
//! * [`follow_com`]: decisions of BHV_Neural_Network (`NeuralPolicy`), BHV_FollowCOM and BHV_MaxReading.
//! * [`polygon`]: convex polygons, buffers and ray range caches for the op region.
//! * [`opregion`]: BHV_OpRegionV24 polygons and halt/save state logic.
//! * [`waypoint_engine`]: BHV_Waypoint's arrival logic (`WaypointEngine`).
//! * [`contact_state`]: the per-iteration ownship/contact relations (IvPContactBehavior).
//! * [`cpa`]: the CPA engine (`CPAEngine`) with integer-degree heading tables.

pub mod behavior;
pub mod bhv;
pub mod check_registry;
pub mod contact_state;
pub mod cpa;
pub mod extrapolation;
pub mod follow_com;
pub mod geom;
pub mod helm;
pub mod info_buffer;
pub mod network;
pub mod node_record;
pub mod opregion;
pub mod polygon;
pub mod registry;
pub mod sensor;
pub mod waypoint_engine;

#[cfg(test)]
mod test_rng;

pub use behavior::{Behavior, BehaviorCore, HelmContext, ParamError};
pub use check_registry::CheckRegistry;
pub use contact_state::{ContactState, Pose};
pub use cpa::CpaEngine;
pub use extrapolation::{ContactFix, LinearExtrapolator};
pub use follow_com::{Decision, NeuralPolicy, SensorLayout};
pub use helm::{BehaviorSet, Helm, HelmConfig, Mail, Posting};
pub use info_buffer::{InfoBuffer, Value};
pub use network::{Network, NetworkError, NetworkFileError, PolicyOutput, WeightFormat};
pub use polygon::{Polygon, RangeCache};
pub use registry::Registry;
pub use sensor::{SectorSense, SectorSenseConfig, SectorSensor};
pub use waypoint_engine::{WaypointEngine, WaypointStatus};
