//! World models (vehicle simulator, PID, node reports, comms, contacts, collisions, rescue),
//! sans IO: exact, allocation-light re-implementations of the MOOS-IvP apps the mission
//! uses. The MOOS apps and the in-process mission runner call these.

pub mod pid;
pub mod sim;

pub use pid::{PidConfig, PidEngine, PidGains, PidOutput, ScalarPid};
pub use sim::{
    Actuation, NavOutput, SimApp, SimConfig, SimIteration, SimMail, StartPose, ThrustMap,
    TurnSpeedMap, VehicleSim, VehicleState,
};
