//! uSimMarineV22, sans IO: thrust map, turn-speed map, the vehicle model and the
//! app iteration with the embedded PID (sim.md §2).

mod app;
mod thrust_map;
mod turn_speed_map;
mod vehicle;

pub use app::{SimApp, SimIteration, SimMail};
pub use thrust_map::{ThrustMap, ThrustMapError};
pub use turn_speed_map::TurnSpeedMap;
pub use vehicle::{
    snap_to_step, Actuation, NavOutput, PoseUpdate, SimConfig, StartPose, VehicleSim, VehicleState,
};

use thiserror::Error;

/// A malformed `start_pos` / `USM_RESET` / vpositions line.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PoseParseError {
    /// A key other than x, y, heading/hdg/deg, speed/spd, depth/dep (or more than five
    /// positional values).
    #[error("pose spec {spec:?}: unknown field {field:?}")]
    UnknownField {
        /// The whole spec.
        spec: String,
        /// The offending field.
        field: String,
    },
    /// A value that is not a number.
    #[error("pose spec {spec:?}: value {value:?} of {field} is not a number")]
    BadNumber {
        /// The whole spec.
        spec: String,
        /// The field name.
        field: String,
        /// The value as written.
        value: String,
    },
}

impl PoseUpdate {
    /// Parses `x=20, y=-35, speed=2.2, heading=180, depth=20` or the positional form
    /// `x,y,hdg,spd,dep` (MOOS `initPosition`; keys case-insensitive).
    ///
    /// Deviation: the original silently reads a non-numeric value as 0 (`atof`); we reject it.
    pub fn parse(spec: &str) -> Result<Self, PoseParseError> {
        let mut out = PoseUpdate::default();
        for (i, part) in spec.split(',').enumerate() {
            let part = part.trim();
            if part.is_empty() && i > 0 {
                continue;
            }
            let (key, value) = match part.split_once('=') {
                Some((k, v)) => (k.trim().to_ascii_lowercase(), v.trim()),
                None => {
                    let k = match i {
                        0 => "x",
                        1 => "y",
                        2 => "heading",
                        3 => "speed",
                        4 => "depth",
                        _ => {
                            return Err(PoseParseError::UnknownField {
                                spec: spec.to_string(),
                                field: part.to_string(),
                            })
                        }
                    };
                    (k.to_string(), part)
                }
            };
            let v: f64 = value.parse().map_err(|_| PoseParseError::BadNumber {
                spec: spec.to_string(),
                field: key.clone(),
                value: value.to_string(),
            })?;
            match key.as_str() {
                "x" => out.x = Some(v),
                "y" => out.y = Some(v),
                "heading" | "hdg" | "deg" => out.heading = Some(v),
                "speed" | "spd" => out.speed = Some(v),
                "depth" | "dep" => out.depth = Some(v),
                _ => {
                    return Err(PoseParseError::UnknownField { spec: spec.to_string(), field: key })
                }
            }
        }
        Ok(out)
    }
}

impl StartPose {
    /// Parses a `start_pos` value (see [`PoseUpdate::parse`]); missing fields are 0.
    pub fn parse(spec: &str) -> Result<Self, PoseParseError> {
        let p = PoseUpdate::parse(spec)?;
        Ok(Self {
            x: p.x.unwrap_or(0.0),
            y: p.y.unwrap_or(0.0),
            heading: p.heading.unwrap_or(0.0),
            speed: p.speed.unwrap_or(0.0),
            depth: p.depth.unwrap_or(0.0),
        })
    }
}
