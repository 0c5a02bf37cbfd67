//! The sans-IO helm (pHelmIvP-like) and its behaviors.
//!
//! Modules in layer order: each uses only the ones above it (no import circle; the helm is on
//! top and nothing below it reaches into it).
//!
//! 1. Foundations, no behavior in sight:
//!    * [`geom`]: MOOS-IvP angle and geometry helpers (`angle360`, `relAng`, `projectPoint`, ...).
//!    * `util`: the MBUtils names the helm and behaviors use (the rules live once in
//!      `mission_files::mbutils`).
//!    * [`node_record`]: `NODE_REPORT` strings (`NodeRecord`).
//!    * [`info_buffer`]: the helm's copy of MOOS variables (`InfoBuffer`) and its [`Value`].
//!    * [`extrapolation`]: `LinearExtrapolator` and ledger-style contact extrapolation.
//!    * [`geodesy`]: local grid <-> lat/lon (MOOSGeodesy's local-grid formulas).
//!    * [`polygon`]: convex polygons, buffers and ray range caches for the op region.
//!    * [`cpa`]: the CPA engine (`CPAEngine`) with integer-degree heading tables.
//!    * [`network`]: the policy network, its CSV format and genome mapping.
//!    * [`sensor`]: the authors' sector sensor (pSectorSense) and its reading string.
//! 2. Engines the behaviors are built from:
//!    * [`contact_ledger`]: the one contact ledger (`ContactLedger`, lib_contacts): the latest
//!      node report per contact, as reported or completed; the helm, pSectorSense,
//!      uFldNodeComms and pContactMgrV20 each keep one.
//!    * [`contact_state`]: the per-iteration ownship/contact relations (IvPContactBehavior).
//!    * [`follow_com`]: decisions of BHV_Neural_Network (`NeuralPolicy`), BHV_FollowCOM and
//!      BHV_MaxReading.
//!    * [`opregion`]: BHV_OpRegionV24 polygons and halt/save state logic.
//!    * [`waypoint_engine`]: BHV_Waypoint's arrival logic (`WaypointEngine`).
//! 3. [`behavior`]: the [`Behavior`] trait and [`BehaviorCore`] (IvPBehavior: common parameters,
//!    flags, conditions, durations, postings) and `apply_param`, the one way a parameter reaches
//!    a behavior (from a `.bhv` block or an update).
//! 4. [`registry`]: behavior factories by `.bhv` type name.
//! 5. [`bhv`]: the mission's behaviors (BHV_Waypoint, BHV_OpRegionV24, COLREGs, the network
//!    behaviors, ...).
//! 6. [`check_registry`]: `mmocic check`'s behavior validation (the real behaviors, built the way
//!    the helm builds them).
//! 7. [`helm`]: the helm itself (configuration, modes, the behavior set, the decision loop).

pub mod behavior;
pub mod bhv;
pub mod check_registry;
pub mod contact_ledger;
pub mod contact_state;
pub mod cpa;
pub mod extrapolation;
pub mod follow_com;
pub mod geodesy;
pub mod geom;
pub mod helm;
pub mod info_buffer;
pub mod network;
pub mod node_record;
pub mod opregion;
pub mod polygon;
pub mod registry;
pub mod sensor;
pub(crate) mod util;
pub mod waypoint_engine;

#[cfg(test)]
mod test_rng;

pub use behavior::{Behavior, BehaviorCore, BehaviorState, ConfigError, HelmContext, ParamError};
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

/// Any error of this crate's public API, for a caller that `?`s several of them: each variant
/// wraps one of the crate's typed errors unchanged (its text, and its `FILE:LINE:COL` where it
/// has one, pass through).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// See [`ParamError`](crate::behavior::ParamError).
    #[error(transparent)]
    Param(#[from] crate::behavior::ParamError),
    /// See [`ConfigError`](crate::behavior::ConfigError).
    #[error(transparent)]
    Config(#[from] crate::behavior::ConfigError),
    /// See [`BuildError`](crate::helm::BuildError).
    #[error(transparent)]
    Build(#[from] crate::helm::BuildError),
    /// See [`NetworkError`](crate::network::NetworkError).
    #[error(transparent)]
    Network(#[from] crate::network::NetworkError),
    /// See [`NetworkFileError`](crate::network::NetworkFileError).
    #[error(transparent)]
    NetworkFile(#[from] crate::network::NetworkFileError),
    /// See [`SensorError`](crate::sensor::SensorError).
    #[error(transparent)]
    Sensor(#[from] crate::sensor::SensorError),
    /// See [`SenseMessageError`](crate::sensor::SenseMessageError).
    #[error(transparent)]
    SenseMessage(#[from] crate::sensor::SenseMessageError),
    /// See [`PolygonParseError`](crate::polygon::PolygonParseError).
    #[error(transparent)]
    Polygon(#[from] crate::polygon::PolygonParseError),
    /// See [`SampleError`](crate::polygon::SampleError).
    #[error(transparent)]
    Sample(#[from] crate::polygon::SampleError),
    /// See [`NodeRecordError`](crate::node_record::NodeRecordError).
    #[error(transparent)]
    NodeRecord(#[from] crate::node_record::NodeRecordError),
    /// See [`DecisionError`](crate::follow_com::DecisionError).
    #[error(transparent)]
    Decision(#[from] crate::follow_com::DecisionError),
    /// See [`NeuralPolicyError`](crate::follow_com::NeuralPolicyError).
    #[error(transparent)]
    NeuralPolicy(#[from] crate::follow_com::NeuralPolicyError),
    /// See [`ExtrapolationError`](crate::extrapolation::ExtrapolationError).
    #[error(transparent)]
    Extrapolation(#[from] crate::extrapolation::ExtrapolationError),
}

/// The crate's result type: [`Error`] unless a function names its own error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
