//! Decision rules of the authors' sensor-driven behaviors, without the IvP
//! objective (built from the returned summits, mmocic.md §5.1–5.3):
//! BHV_Neural_Network ([`NeuralPolicy`], §4–5), and the baselines
//! BHV_FollowCOM and BHV_MaxReading (§6).

use crate::geom::{angle360, rel_ang};
use crate::network::{Network, NetworkError, NetworkFileError};
use crate::sensor::parse_reading_string;
use std::f64::consts::PI;
use std::path::Path;
use thiserror::Error;

/// Why a baseline behavior produces no objective this iteration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DecisionError {
    /// A field of SECTOR_SENSOR_READING is not a number.
    #[error("bad sensor reading string: {0:?}")]
    BadReading(String),
    /// The reading has the wrong number of values.
    #[error("sensor reading size mismatch: expected {expected}, received {got}")]
    SizeMismatch {
        /// Configured size.
        expected: usize,
        /// Received size.
        got: usize,
    },
    /// No readings at all.
    #[error("empty sensor reading")]
    Empty,
}

/// The decision of a sensor-driven behavior: the summits of its objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// Desired heading change relative to the current heading (deg):
    /// `[0, 360)` for FollowCOM / MaxReading, `(−180, 180)` for the network.
    pub delta_heading: f64,
    /// Desired course `angle360(delta_heading + nav_heading)` (course ZAIC summit).
    pub course: f64,
    /// Desired speed (m/s) (speed ZAIC summit).
    pub speed: f64,
}

/// BHV_FollowCOM configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowComConfig {
    /// `speed` (constructor default 0.2 m/s; the mission sets 1).
    pub speed: f64,
    /// `swimmer_sectors` (8).
    pub swimmer_sectors: usize,
    /// `vehicle_sectors` (8).
    pub vehicle_sectors: usize,
    /// `sense_vehicles`.
    pub sense_vehicles: bool,
}

impl Default for FollowComConfig {
    fn default() -> Self {
        FollowComConfig {
            speed: 0.2,
            swimmer_sectors: 8,
            vehicle_sectors: 8,
            sense_vehicles: false,
        }
    }
}

impl FollowComConfig {
    /// Expected length of SECTOR_SENSOR_READING.
    pub fn expected_size(&self) -> usize {
        self.swimmer_sectors + if self.sense_vehicles { self.vehicle_sectors } else { 0 }
    }
}

/// Body-frame point of a sector reading (the authors' `readingToXY`):
/// sector centre angle `360·k/n`, `(r·sin, r·cos)` with x = starboard, y = ahead.
pub fn reading_to_xy(sectors: usize, k: usize, reading: f64) -> (f64, f64) {
    let angle = 360.0 * k as f64 / sectors as f64;
    let r = angle * PI / 180.0;
    (reading * r.sin(), reading * r.cos())
}

/// FollowCOM heading change from swimmer readings: compass bearing of the
/// reading-weighted sum of sector centre directions; 0 when the sum is zero.
pub fn follow_com_delta_heading(swimmer_readings: &[f64]) -> f64 {
    let n = swimmer_readings.len();
    let (mut sx, mut sy) = (0.0, 0.0);
    for (k, r) in swimmer_readings.iter().enumerate() {
        let (x, y) = reading_to_xy(n, k, *r);
        sx += x;
        sy += y;
    }
    rel_ang(0.0, 0.0, sx, sy)
}

/// BHV_FollowCOM decision from numeric readings (full reading vector:
/// swimmers first, then vehicles if sensed) and the current heading.
pub fn follow_com_decision(
    cfg: &FollowComConfig,
    readings: &[f64],
    nav_heading: f64,
) -> Result<Decision, DecisionError> {
    if readings.len() != cfg.expected_size() {
        return Err(DecisionError::SizeMismatch {
            expected: cfg.expected_size(),
            got: readings.len(),
        });
    }
    if cfg.swimmer_sectors == 0 {
        return Err(DecisionError::Empty);
    }
    let dh = follow_com_delta_heading(&readings[..cfg.swimmer_sectors]);
    Ok(Decision { delta_heading: dh, course: angle360(dh + nav_heading), speed: cfg.speed })
}

/// [`follow_com_decision`] from the SECTOR_SENSOR_READING string.
pub fn follow_com_decision_str(
    cfg: &FollowComConfig,
    reading: &str,
    nav_heading: f64,
) -> Result<Decision, DecisionError> {
    let r =
        parse_reading_string(reading).ok_or_else(|| DecisionError::BadReading(reading.into()))?;
    follow_com_decision(cfg, &r, nav_heading)
}

/// Index of the highest reading, first one on ties (`std::max_element`);
/// `None` for an empty slice. Same comparisons as `std::max_element`
/// (a later NaN never replaces the current best).
pub fn highest_value_index(v: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, x) in v.iter().enumerate() {
        match best {
            None => best = Some(i),
            Some(b) if v[b] < *x => best = Some(i),
            _ => {}
        }
    }
    best
}

/// BHV_MaxReading decision: head for the centre `360·k/n` of the sector
/// with the highest reading (over **all** values of the reading, as the
/// authors' code does), at the configured `speed`.
pub fn max_reading_decision(
    readings: &[f64],
    nav_heading: f64,
    speed: f64,
) -> Result<Decision, DecisionError> {
    let k = highest_value_index(readings).ok_or(DecisionError::Empty)?;
    let dh = 360.0 * k as f64 / readings.len() as f64;
    Ok(Decision { delta_heading: dh, course: angle360(dh + nav_heading), speed })
}

/// Sensor configuration of BHV_Neural_Network (`swimmer_sectors`,
/// `vehicle_sectors`, `sense_vehicles`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SensorLayout {
    /// `swimmer_sectors`.
    pub swimmer_sectors: usize,
    /// `vehicle_sectors`.
    pub vehicle_sectors: usize,
    /// `sense_vehicles`.
    pub sense_vehicles: bool,
}

impl SensorLayout {
    /// Expected length of SECTOR_SENSOR_READING (and network input size).
    pub fn expected_size(&self) -> usize {
        self.swimmer_sectors + if self.sense_vehicles { self.vehicle_sectors } else { 0 }
    }
}

/// Why a network policy could not be set up.
#[derive(Debug, Error)]
pub enum NeuralPolicyError {
    /// The network file is unreadable or malformed.
    #[error(transparent)]
    File(#[from] NetworkFileError),
    /// The network input size does not match the sensor layout.
    #[error("network input size mismatch: network expects {network} inputs, but the sensor configuration expects {expected} (swimmer_sectors={swimmer}, vehicle_sectors={vehicle}, sense_vehicles={sense})")]
    InputMismatch {
        /// Network input size.
        network: usize,
        /// Expected reading size.
        expected: usize,
        /// swimmer_sectors.
        swimmer: usize,
        /// vehicle_sectors.
        vehicle: usize,
        /// sense_vehicles.
        sense: bool,
    },
}

/// BHV_Neural_Network's decision logic: a loaded network plus the sensor
/// layout it must match.
#[derive(Debug, Clone, PartialEq)]
pub struct NeuralPolicy {
    network: Network,
    layout: SensorLayout,
}

impl NeuralPolicy {
    /// Wraps a network, checking its input size against the layout (the
    /// original's `onSetParamComplete` check).
    pub fn new(network: Network, layout: SensorLayout) -> Result<Self, NeuralPolicyError> {
        if network.input_size() != layout.expected_size() {
            return Err(NeuralPolicyError::InputMismatch {
                network: network.input_size(),
                expected: layout.expected_size(),
                swimmer: layout.swimmer_sectors,
                vehicle: layout.vehicle_sectors,
                sense: layout.sense_vehicles,
            });
        }
        Ok(NeuralPolicy { network, layout })
    }

    /// Loads the network file (`csv_directory`, in fact one CSV file).
    pub fn load(path: impl AsRef<Path>, layout: SensorLayout) -> Result<Self, NeuralPolicyError> {
        Self::new(Network::load(path)?, layout)
    }

    /// The network.
    pub fn network(&self) -> &Network {
        &self.network
    }

    /// The sensor layout.
    pub fn layout(&self) -> SensorLayout {
        self.layout
    }

    /// Decision from numeric readings and the current heading: speed =
    /// scaled output 0, course = `angle360(output 1 + nav_heading)`.
    pub fn decide(&self, readings: &[f64], nav_heading: f64) -> Result<Decision, DecisionError> {
        let expected = self.layout.expected_size();
        if readings.len() != expected {
            return Err(DecisionError::SizeMismatch { expected, got: readings.len() });
        }
        let out = self.network.policy(readings).map_err(|e| match e {
            NetworkError::InputSize { expected, got } => {
                DecisionError::SizeMismatch { expected, got }
            }
            _ => DecisionError::Empty,
        })?;
        Ok(Decision {
            delta_heading: out.delta_heading,
            course: out.desired_course(nav_heading),
            speed: out.speed,
        })
    }

    /// [`Self::decide`] from the SECTOR_SENSOR_READING string.
    pub fn decide_str(&self, reading: &str, nav_heading: f64) -> Result<Decision, DecisionError> {
        let r = parse_reading_string(reading)
            .ok_or_else(|| DecisionError::BadReading(reading.into()))?;
        self.decide(&r, nav_heading)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follow_com_basics() {
        let cfg = FollowComConfig { speed: 1.0, ..Default::default() };
        let z = follow_com_decision(&cfg, &[0.0; 8], 33.0).expect("ok");
        assert_eq!((z.delta_heading, z.course, z.speed), (0.0, 33.0, 1.0));
        let mut r = [0.0; 8];
        r[2] = 0.5; // starboard beam
        let d = follow_com_decision(&cfg, &r, 350.0).expect("ok");
        assert!((d.delta_heading - 90.0).abs() < 1e-9 && (d.course - 80.0).abs() < 1e-9);
        r[0] = 0.5; // ahead + starboard -> 45
        let d = follow_com_decision(&cfg, &r, 0.0).expect("ok");
        assert!((d.delta_heading - 45.0).abs() < 1e-9);
        assert!(follow_com_decision(&cfg, &[0.0; 16], 0.0).is_err());
        let cfg16 = FollowComConfig { sense_vehicles: true, ..cfg };
        // vehicle values are ignored
        let mut r16 = [0.0; 16];
        r16[12] = 1.0;
        let d = follow_com_decision(&cfg16, &r16, 0.0).expect("ok");
        assert_eq!(d.delta_heading, 0.0);
        assert!(follow_com_decision_str(&cfg, "0,0,x,0,0,0,0,0", 0.0).is_err());
    }

    #[test]
    fn neural_policy_checks_sizes() {
        let g: Vec<f64> = (0..112).map(|i| (i as f64 * 0.1).cos()).collect();
        let net = Network::from_genome(&[8, 10, 2], &g).expect("net");
        let lay = SensorLayout { swimmer_sectors: 8, vehicle_sectors: 8, sense_vehicles: true };
        assert!(NeuralPolicy::new(net.clone(), lay).is_err());
        let lay = SensorLayout { sense_vehicles: false, ..lay };
        let p = NeuralPolicy::new(net.clone(), lay).expect("policy");
        let d = p.decide(&[0.1; 8], 350.0).expect("ok");
        let y = net.forward(&[0.1; 8]).expect("fwd");
        assert_eq!(d.speed, y[0]);
        assert_eq!(d.course, angle360(y[1] + 350.0));
        assert!(p.decide(&[0.1; 16], 0.0).is_err());
        assert!(p.decide_str("0,0,0,0,0,0,0,0", 0.0).is_ok());
        assert!(p.decide_str("0,0,0,0,0,0,0", 0.0).is_err());
    }

    #[test]
    fn max_reading_basics() {
        let d = max_reading_decision(&[0.1, 0.3, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0], 300.0, 0.5)
            .expect("ok");
        assert_eq!((d.delta_heading, d.course, d.speed), (45.0, 345.0, 0.5));
        let d = max_reading_decision(&[0.0; 8], 10.0, 0.5).expect("ok");
        assert_eq!(d.delta_heading, 0.0);
        assert!(max_reading_decision(&[], 0.0, 1.0).is_err());
    }
}
