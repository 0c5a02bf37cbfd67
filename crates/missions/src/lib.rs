//! World models (vehicle simulator, PID, node reports, comms, contacts, collisions, rescue),
//! sans IO: exact, allocation-light re-implementations of the MOOS-IvP apps the mission
//! uses. The MOOS apps and the in-process mission runner call these.
//!
//! * [`sim`]: uSimMarineV22 (vehicle model, thrust/turn maps, app iteration with embedded PID).
//! * [`pid`]: `ScalarPID` / `PIDEngine` (embedded and pMarinePIDV22).
//! * [`swim_file`], [`rescue`]: swim files and uFldRescueMgr.
//! * [`collision`]: uFldCollisionDetect and a continuous encounter metric.
//! * [`node_reporter`]: pNodeReporter's per-iteration logic.
//! * [`comms`]: uFldNodeComms (node reports between vehicles); [`geodesy`] (behaviors'):
//!   lat/lon fill.
//! * [`contact_mgr`]: pContactMgrV20 (ledger, alerts, retirement, summaries).
//!
//! The apps' contact ledgers are all behaviors' one [`ContactLedger`]: completing in
//! uFldNodeComms and pSectorSense, as reported in pContactMgrV20 (as in the helm).
//! * [`termination`]: mission end conditions.
//! * [`posting`]: the MOOS postings the models emit.
//! * [`runner`]: the in-process mission runner (`mmocic run`, the trainer's rollouts).
//! * [`fitness`]: team fitness G and difference fitness D_k (mmocic.md §9), for the runner and
//!   the trainer.
//! * [`helm_app`], [`sense_app`]: pHelmIvP and pSectorSense as MOOS apps.
//! * [`launch`]: pAntler's launch planner (`mmocic launch`): the children of an ANTLER block.
//! * [`apps`]: the models as MOOS apps on moos-bridge's harness (one module per original).
//! * [`cbf`]: pCBF, the control-barrier-function safety filter (QP and app).
//! * [`check`]: `mmocic check`'s app side (each app's own `ProcessConfig` checks) and the walk
//!   over a mission's files.
//! * [`plot`]: trajectory maps, training curves and Pareto fronts as SVG and PNG.
//! * [`view`]: `mmocic view`, the pMarineViewer-like browser viewer (live or replayed).

pub mod apps;
pub mod cbf;
pub mod check;
pub mod collision;
pub mod comms;
pub mod contact_mgr;
pub mod fitness;
pub mod helm_app;
pub mod launch;
pub mod node_reporter;
pub mod pid;
pub mod plot;
pub mod posting;
pub mod rescue;
pub mod runner;
pub mod sense_app;
pub mod sim;
pub mod swim_file;
pub mod termination;
pub mod view;

pub use behaviors::contact_ledger::{Contact, ContactLedger, LedgerError};
pub use behaviors::geodesy::{self, Geodesy};
pub use cbf::{CbfApp, CbfConfig, CbfFilter, ControlInput, EgoState, FilterStatus, OtherVehicle};
pub use collision::{
    CollisionConfig, CollisionDetector, CollisionTotals, ContinuousCpa, CpaEvent, Rank,
};
pub use comms::{
    CommsConfig, CommsError, CommsMode, MessageConfig, MessageQueue, NodeComms, NodeMessage,
    NodeMessageError,
};
pub use contact_mgr::{Alert, ContactMgr, ContactMgrConfig, ContactMgrError};
pub use node_reporter::{NodeReporter, ReportPosted, ReporterConfig};
pub use pid::{MarinePidApp, MarinePidPost, PidConfig, PidEngine, PidGains, PidOutput, ScalarPid};
pub use posting::{Flag, FlagError, PostValue, Posting};
pub use rescue::{RescueConfig, RescueMailError, RescueMgr, Swimmer, TrainerRescueCounter};
pub use sim::{
    Actuation, NavOutput, SimApp, SimConfig, SimIteration, SimMail, StartPose, ThrustMap,
    TurnSpeedMap, VehicleSim, VehicleState,
};
pub use swim_file::{Polygon, SwimFile, SwimFileError, SwimmerError, SwimmerKind, SwimmerSpec};
pub use termination::{BoundsCondition, MissionMonitor, TerminationCause};

/// Any error of this crate's public API, for a caller that `?`s several of them: each variant
/// wraps one of the crate's typed errors unchanged (its text, and its `FILE:LINE:COL` where it
/// has one, pass through).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// See [`RunError`](crate::runner::RunError).
    #[error(transparent)]
    Run(#[from] crate::runner::RunError),
    /// See [`ScenarioError`](crate::runner::ScenarioError).
    #[error(transparent)]
    Scenario(#[from] crate::runner::ScenarioError),
    /// See [`SwimFileError`](crate::swim_file::SwimFileError).
    #[error(transparent)]
    SwimFile(#[from] crate::swim_file::SwimFileError),
    /// See [`ContactMgrError`](crate::contact_mgr::ContactMgrError).
    #[error(transparent)]
    ContactMgr(#[from] crate::contact_mgr::ContactMgrError),
    /// See [`LedgerError`](behaviors::contact_ledger::LedgerError).
    #[error(transparent)]
    Ledger(#[from] LedgerError),
    /// See [`RescueMailError`](crate::rescue::RescueMailError).
    #[error(transparent)]
    RescueMail(#[from] crate::rescue::RescueMailError),
    /// See [`CommsError`](crate::comms::CommsError).
    #[error(transparent)]
    Comms(#[from] crate::comms::CommsError),
    /// See [`NodeMessageError`](crate::comms::NodeMessageError).
    #[error(transparent)]
    NodeMessage(#[from] crate::comms::NodeMessageError),
    /// See [`Refusal`](crate::comms::Refusal).
    #[error(transparent)]
    Refusal(#[from] crate::comms::Refusal),
    /// See [`CollisionReportError`](crate::collision::CollisionReportError).
    #[error(transparent)]
    Collision(#[from] crate::collision::CollisionReportError),
    /// See [`CbfError`](crate::cbf::CbfError).
    #[error(transparent)]
    Cbf(#[from] crate::cbf::CbfError),
    /// See [`ThrustMapError`](crate::sim::ThrustMapError).
    #[error(transparent)]
    ThrustMap(#[from] crate::sim::ThrustMapError),
    /// See [`PlotError`](crate::plot::PlotError).
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// See [`NetworkCheckError`](crate::runner::NetworkCheckError).
    #[error(transparent)]
    NetworkCheck(#[from] crate::runner::NetworkCheckError),
    /// See [`ReplayError`](crate::view::ReplayError).
    #[error(transparent)]
    Replay(#[from] crate::view::ReplayError),
}

/// The crate's result type: [`Error`] unless a function names its own error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
