//! Sector sensor of the authors' `pSectorSense` / `SectorSensor`
//! (mmocic.md §2, §3, verified).
//!
//! For one entity class (swimmers or vehicles) and an ego pose, every entity
//! within the sensor radius contributes `c(d)` (1 inside the saturation
//! radius, falling linearly to 0 at the sensor radius) to the sector that
//! contains its bearing relative to the ego heading; sector 0 is centred on
//! the bow and indices grow clockwise. With DYNAMIC normalisation every
//! sector value is divided by the number of entities kept over all sectors.
//!
//! [`SectorSense`] holds the app state (swimmers learned from
//! `SWIMMER_ALERT`, rescues from `FOUND_SWIMMER`) and produces the
//! `SECTOR_SENSOR_READING` string.

use crate::geom::{angle360, rel_ang};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use thiserror::Error;

/// Values below this are published as exactly 0 (mmocic.md §3 step 6).
pub const READING_FLOOR: f64 = 1e-4;

/// Invalid sensor configuration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SensorError {
    /// The number of sectors must be at least 1.
    #[error("number of sectors must be >= 1 (got {0})")]
    NoSectors(usize),
    /// Radii must be finite and non-negative.
    #[error("invalid radius {name}={value}: must be finite and >= 0")]
    BadRadius {
        /// Parameter name (`sensor_rad` or `saturation_rad`).
        name: &'static str,
        /// Offending value.
        value: f64,
    },
}

/// How raw sector sums are normalised (`NormalizationRule`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normalization {
    /// No normalisation.
    None,
    /// Divide every sector by a fixed factor.
    Fixed(f64),
    /// Divide every sector by the number of entities kept (pSectorSense's choice).
    Dynamic,
}

/// Signed heading difference from `h1` to `h2` in degrees, `[-180, 180]`
/// (the authors' `calcDeltaHeading`): positive = clockwise. Computed from
/// the cross and dot products of the unit vectors with `acos`; identical
/// headings give (nearly) 0 — the dot product may round below 1 — and
/// opposite headings ±180 (the sign follows the
/// rounding of the cross product, e.g. 0 → 180 gives +180).
pub fn calc_delta_heading(h1: f64, h2: f64) -> f64 {
    HeadingTrig::new(h1).delta_to(h2)
}

/// The sine and cosine of a first heading `h1`, computed once for many
/// [`calc_delta_heading`]`(h1, h2)` calls with the same operations (and so
/// the same bits) as each call computing them afresh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingTrig {
    a1: f64,
    a2: f64,
}

impl HeadingTrig {
    /// Sine and cosine of `h1` (degrees).
    pub fn new(h1: f64) -> Self {
        let deg_to_rad = PI / 180.0;
        HeadingTrig { a1: (deg_to_rad * h1).sin(), a2: (deg_to_rad * h1).cos() }
    }

    /// `calc_delta_heading(h1, h2)`.
    pub fn delta_to(&self, h2: f64) -> f64 {
        let deg_to_rad = PI / 180.0;
        let rad_to_deg = 180.0 / PI;
        let (a1, a2) = (self.a1, self.a2);
        let (b1, b2) = (deg_to_rad * h2).sin_cos();
        let k = a1 * b2 - a2 * b1;
        let dot = (a1 * b1 + a2 * b2).clamp(-1.0, 1.0);
        // Negation is exact in IEEE arithmetic, so this equals the original's
        // `rad_to_deg * acos(dot) * (-1.0)`.
        if k >= 0.0 {
            -(rad_to_deg * dot.acos())
        } else {
            rad_to_deg * dot.acos()
        }
    }
}

/// One entity class sensor (`SectorSensor`).
#[derive(Debug, Clone, PartialEq)]
pub struct SectorSensor {
    sensor_rad: f64,
    saturation_rad: f64,
    sectors: usize,
    sector_width: f64,
    normalization: Normalization,
    /// cos of the sector boundaries `(m + 1/2)·w` up to 180 deg, then those above
    /// (see [`SectorSensor::sector_of_entity`]); empty when there are too many sectors.
    upper_cos: Vec<f64>,
    lower_cos: Vec<f64>,
}

/// Above this many sectors the trig-free sector test is not used.
const FAST_SECTORS_MAX: usize = 64;

/// How far (in cosine and cross product) an entity's direction must be from a
/// sector boundary for the trig-free sector test to decide it. The exact path's
/// rounding moves these quantities by ~1e-15, so 1e-9 leaves a wide margin.
const FAST_MARGIN: f64 = 1e-9;

impl SectorSensor {
    /// Creates a sensor with observation radius `sensor_rad`, saturation
    /// radius `saturation_rad` (m), `sectors` sectors and a normalisation rule.
    pub fn new(
        sensor_rad: f64,
        saturation_rad: f64,
        sectors: usize,
        normalization: Normalization,
    ) -> Result<Self, SensorError> {
        if sectors == 0 {
            return Err(SensorError::NoSectors(sectors));
        }
        for (name, value) in [("sensor_rad", sensor_rad), ("saturation_rad", saturation_rad)] {
            if !value.is_finite() || value < 0.0 {
                return Err(SensorError::BadRadius { name, value });
            }
        }
        let sector_width = 360.0 / sectors as f64;
        let (mut upper_cos, mut lower_cos) = (Vec::new(), Vec::new());
        if sectors <= FAST_SECTORS_MAX {
            for m in 0..sectors {
                let b = (m as f64 + 0.5) * sector_width;
                let c = (b * PI / 180.0).cos();
                if b <= 180.0 {
                    upper_cos.push(c);
                } else {
                    lower_cos.push(c);
                }
            }
        }
        Ok(SectorSensor {
            sensor_rad,
            saturation_rad,
            sectors,
            sector_width,
            normalization,
            upper_cos,
            lower_cos,
        })
    }

    /// The configuration pSectorSense runs: DYNAMIC normalisation.
    pub fn dynamic(
        sensor_rad: f64,
        saturation_rad: f64,
        sectors: usize,
    ) -> Result<Self, SensorError> {
        Self::new(sensor_rad, saturation_rad, sectors, Normalization::Dynamic)
    }

    /// Number of sectors.
    pub fn sectors(&self) -> usize {
        self.sectors
    }

    /// Observation radius (m).
    pub fn sensor_rad(&self) -> f64 {
        self.sensor_rad
    }

    /// Saturation radius (m).
    pub fn saturation_rad(&self) -> f64 {
        self.saturation_rad
    }

    /// Sector index of an entity at compass bearing `bearing` seen from a
    /// vehicle with heading `heading`.
    pub fn sector_of_bearing(&self, heading: f64, bearing: f64) -> usize {
        self.sector_of_delta(calc_delta_heading(heading, bearing))
    }

    /// The sector of an entity at `(ex, ey)` seen from `(x, y)` with heading trig `ego`:
    /// `sector_of_bearing(heading, rel_ang(x, y, ex, ey))`, the original's formula.
    ///
    /// Most entities are decided without trigonometry: the sector only depends on which
    /// side of each sector boundary the entity's direction lies, i.e. on the sign of the
    /// cross product and on the dot product against the boundaries' cosines, both of
    /// which follow from the unit vector to the entity. When the entity lies within
    /// [`FAST_MARGIN`] of a boundary (or on an axis, or at the ego position), the
    /// original's arithmetic decides, so the result is the same in every case.
    /// `dist` is the entity's distance from `(x, y)`, `sqrt(dx² + dy²)`.
    fn sector_of_entity(
        &self,
        ego: &HeadingTrig,
        (x, y): (f64, f64),
        (ex, ey): (f64, f64),
        dist: f64,
    ) -> usize {
        self.fast_sector(ego, ex - x, ey - y, dist)
            .unwrap_or_else(|| self.sector_of_delta(ego.delta_to(rel_ang(x, y, ex, ey))))
    }

    /// The trig-free sector test of [`SectorSensor::sector_of_entity`] for an entity at
    /// offset `(dx, dy)` at distance `dist`; `None` where it cannot decide.
    fn fast_sector(&self, ego: &HeadingTrig, dx: f64, dy: f64, dist: f64) -> Option<usize> {
        if self.upper_cos.is_empty() || dx == 0.0 || dy == 0.0 {
            return None;
        }
        let (ux, uy) = (dx / dist, dy / dist);
        let dot = ego.a1 * ux + ego.a2 * uy;
        let cross = ego.a1 * uy - ego.a2 * ux;
        let clear = |t: &f64| (dot - t).abs() >= FAST_MARGIN;
        // Comparisons written so that NaN (a non-finite heading or offset) is undecided.
        let decided = cross.abs() >= FAST_MARGIN
            && self.upper_cos.iter().all(clear)
            && self.lower_cos.iter().all(clear);
        if !decided {
            return None;
        }
        // cross < 0: delta = +acos(dot) in (0, 180); boundary b <= delta iff cos b > dot.
        // cross > 0: delta = 360 - acos(dot) in (180, 360); every boundary up to 180 is
        // below it, one above 180 iff dot > cos b.
        let c = if cross < 0.0 {
            self.upper_cos.iter().filter(|&&t| t > dot).count()
        } else {
            self.upper_cos.len() + self.lower_cos.iter().filter(|&&t| dot > t).count()
        };
        Some(if c >= self.sectors { 0 } else { c })
    }

    /// The sector of a signed heading difference `calc_delta_heading(heading, bearing)`.
    fn sector_of_delta(&self, delta: f64) -> usize {
        let delta = angle360(delta);
        let bucket_angle = delta + self.sector_width / 2.0;
        // C++ `int` conversion truncates toward zero; the angle is >= 0.
        let ix = (bucket_angle / self.sector_width) as usize;
        if ix >= self.sectors {
            // == n wraps to sector 0 as in the original; > n cannot happen
            // for finite input (angle360 < 360) but is mapped to 0 too.
            0
        } else {
            ix
        }
    }

    /// Contribution of one kept entity at distance `d` (≤ sensor radius).
    pub fn contribution(&self, d: f64) -> f64 {
        if d <= self.saturation_rad {
            1.0
        } else {
            -(d - self.saturation_rad) / (self.sensor_rad - self.saturation_rad) + 1.0
        }
    }

    /// Sector readings for `entities` (x, y) seen from `(x, y, heading)`.
    pub fn query(&self, entities: &[(f64, f64)], x: f64, y: f64, heading: f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.sectors);
        self.query_into(entities, x, y, heading, &mut out);
        out
    }

    /// [`SectorSensor::query`], appending the readings to `out` (no allocation once
    /// `out` has room), as the trainer's rollouts call it thousands of times.
    pub fn query_into(
        &self,
        entities: &[(f64, f64)],
        x: f64,
        y: f64,
        heading: f64,
        out: &mut Vec<f64>,
    ) {
        let base = out.len();
        out.resize(base + self.sectors, 0.0);
        let sums = &mut out[base..];
        let ego = HeadingTrig::new(heading);
        let mut kept = 0usize;
        for &(ex, ey) in entities {
            let dx = x - ex;
            let dy = y - ey;
            let dist = (dx * dx + dy * dy).sqrt();
            if dist > self.sensor_rad || dist.is_nan() {
                continue;
            }
            let k = self.sector_of_entity(&ego, (x, y), (ex, ey), dist);
            sums[k] += self.contribution(dist);
            kept += 1;
        }
        match self.normalization {
            Normalization::None => {}
            Normalization::Fixed(f) => {
                for v in sums.iter_mut() {
                    *v /= f;
                }
            }
            Normalization::Dynamic => {
                if kept > 0 {
                    let n = kept as f64;
                    for v in sums.iter_mut() {
                        *v /= n;
                    }
                }
            }
        }
        for v in sums.iter_mut() {
            if *v < READING_FLOOR {
                *v = 0.0;
            }
        }
    }
}

/// Formats a number like C++ `operator<<` on a `double` with the default
/// stream settings (`%g`, 6 significant digits): `0.947368`, `0`, `1`,
/// `1e-05`, `123457`, `1.23457e+06`.
pub fn format_g6(v: f64) -> String {
    format_g(v, 6)
}

pub use mission_files::mbutils::format_g;

/// Joins readings as pSectorSense publishes them (`%g`, comma-separated).
pub fn readings_to_string(readings: &[f64]) -> String {
    readings.iter().map(|v| format_g6(*v)).collect::<Vec<_>>().join(",")
}

/// pSectorSense configuration (mission values: R = 100 in training, S = 5, 8 + 8 sectors).
#[derive(Debug, Clone, PartialEq)]
pub struct SectorSenseConfig {
    /// Observation radius `sensor_rad` (m).
    pub sensor_rad: f64,
    /// `saturation_rad` (m).
    pub saturation_rad: f64,
    /// `num_swimmer_sectors`.
    pub swimmer_sectors: usize,
    /// `num_vehicle_sectors`.
    pub vehicle_sectors: usize,
    /// `sense_vehicles`: append the vehicle readings.
    pub sense_vehicles: bool,
}

impl Default for SectorSenseConfig {
    fn default() -> Self {
        SectorSenseConfig {
            sensor_rad: 100.0,
            saturation_rad: 5.0,
            swimmer_sectors: 8,
            vehicle_sectors: 8,
            sense_vehicles: true,
        }
    }
}

/// A swimmer known to the sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownSwimmer {
    /// Position from the first SWIMMER_ALERT (never updated).
    pub x: f64,
    /// Position from the first SWIMMER_ALERT (never updated).
    pub y: f64,
    /// Marked rescued by FOUND_SWIMMER.
    pub rescued: bool,
}

/// Swimmer / message parsing problems (reported, never fatal).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SenseMessageError {
    /// The message has no parsable `id=` field.
    #[error("message without a valid integer id: {0:?}")]
    NoId(String),
    /// The alert has no parsable `x=`/`y=` fields.
    #[error("swimmer alert without valid x/y: {0:?}")]
    NoPosition(String),
}

/// The pSectorSense app logic (sans IO).
///
/// Deliberate deviation: swimmers are kept in id order (the original uses an
/// `unordered_map`, whose iteration order only affects the floating-point
/// summation order of several swimmers in one sector).
#[derive(Debug, Clone)]
pub struct SectorSense {
    config: SectorSenseConfig,
    swimmer_sensor: SectorSensor,
    vehicle_sensor: SectorSensor,
    swimmers: BTreeMap<i64, KnownSwimmer>,
}

fn kv_fields(s: &str) -> impl Iterator<Item = (String, &str)> {
    s.split(',').filter_map(|f| {
        let (k, v) = f.split_once('=')?;
        Some((k.trim().to_ascii_lowercase(), v.trim()))
    })
}

/// Parses an integer like C++ `std::stoi` would accept (leading integer part).
fn parse_stoi(v: &str) -> Option<i64> {
    let v = v.trim_start();
    let end = v
        .char_indices()
        .find(|&(i, c)| !(c.is_ascii_digit() || (i == 0 && (c == '-' || c == '+'))))
        .map(|(i, _)| i)
        .unwrap_or(v.len());
    v[..end].parse().ok()
}

impl SectorSense {
    /// Creates the app state.
    pub fn new(config: SectorSenseConfig) -> Result<Self, SensorError> {
        let swimmer_sensor = SectorSensor::dynamic(
            config.sensor_rad,
            config.saturation_rad,
            config.swimmer_sectors,
        )?;
        let vehicle_sensor = SectorSensor::dynamic(
            config.sensor_rad,
            config.saturation_rad,
            config.vehicle_sectors,
        )?;
        Ok(SectorSense { config, swimmer_sensor, vehicle_sensor, swimmers: BTreeMap::new() })
    }

    /// Configuration.
    pub fn config(&self) -> &SectorSenseConfig {
        &self.config
    }

    /// Handles `SWIMMER_ALERT = "x=<x>, y=<y>, id=<n>"`: adds the swimmer once
    /// per id (position never updated afterwards).
    pub fn on_swimmer_alert(&mut self, msg: &str) -> Result<(), SenseMessageError> {
        let mut id = None;
        let mut x = None;
        let mut y = None;
        for (k, v) in kv_fields(msg) {
            match k.as_str() {
                "id" => id = parse_stoi(v),
                "x" => x = v.parse::<f64>().ok(),
                "y" => y = v.parse::<f64>().ok(),
                _ => {}
            }
        }
        let id = id.ok_or_else(|| SenseMessageError::NoId(msg.to_string()))?;
        if self.swimmers.contains_key(&id) {
            return Ok(());
        }
        match (x, y) {
            (Some(x), Some(y)) => {
                self.swimmers.insert(id, KnownSwimmer { x, y, rescued: false });
                Ok(())
            }
            _ => Err(SenseMessageError::NoPosition(msg.to_string())),
        }
    }

    /// Handles `FOUND_SWIMMER = "id=<n>, finder=<vname>"`: marks the swimmer
    /// rescued (an unknown id creates a rescued placeholder).
    pub fn on_found_swimmer(&mut self, msg: &str) -> Result<(), SenseMessageError> {
        let id = kv_fields(msg)
            .find(|(k, _)| k == "id")
            .and_then(|(_, v)| parse_stoi(v))
            .ok_or_else(|| SenseMessageError::NoId(msg.to_string()))?;
        self.swimmers.entry(id).and_modify(|s| s.rescued = true).or_insert(KnownSwimmer {
            x: 0.0,
            y: 0.0,
            rescued: true,
        });
        Ok(())
    }

    /// Known swimmers by id.
    pub fn swimmers(&self) -> &BTreeMap<i64, KnownSwimmer> {
        &self.swimmers
    }

    /// Positions of the swimmers still to be sensed (not rescued).
    pub fn sensed_swimmers(&self) -> Vec<(f64, f64)> {
        self.swimmers.values().filter(|s| !s.rescued).map(|s| (s.x, s.y)).collect()
    }

    /// Readings for ownship at `(x, y, heading)`: the swimmer sectors, then
    /// (only if `sense_vehicles`) the vehicle sectors for the given other
    /// vehicles' last reported positions.
    pub fn readings(&self, x: f64, y: f64, heading: f64, vehicles: &[(f64, f64)]) -> Vec<f64> {
        let mut r = self.swimmer_sensor.query(&self.sensed_swimmers(), x, y, heading);
        if self.config.sense_vehicles {
            r.extend(self.vehicle_sensor.query(vehicles, x, y, heading));
        }
        r
    }

    /// The `SECTOR_SENSOR_READING` string for ownship at `(x, y, heading)`.
    pub fn reading_string(&self, x: f64, y: f64, heading: f64, vehicles: &[(f64, f64)]) -> String {
        readings_to_string(&self.readings(x, y, heading, vehicles))
    }
}

/// Parses a `SECTOR_SENSOR_READING` string into numbers; `None` if any field
/// is not a number (the behaviors then produce no objective).
pub fn parse_reading_string(s: &str) -> Option<Vec<f64>> {
    s.split(',').map(|f| f.trim().parse::<f64>().ok()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g6_formatting() {
        assert_eq!(format_g6(0.0), "0");
        assert_eq!(format_g6(1.0), "1");
        assert_eq!(format_g6(18.0 / 19.0), "0.947368");
        assert_eq!(format_g6(0.00044927612), "0.000449276");
        assert_eq!(format_g6(1e-5), "1e-05");
        assert_eq!(format_g6(123456.7), "123457");
        assert_eq!(format_g6(1234567.0), "1.23457e+06");
        assert_eq!(format_g6(-2.5), "-2.5");
        assert_eq!(format_g6(0.1), "0.1");
    }

    #[test]
    fn trig_free_sectors_equal_the_original_formula() {
        let mut rng = crate::test_rng::XorShift::new(7);
        const RANDOM: usize = 20;
        // Of the random bearings, how many the fast path decided.
        let mut decided = 0usize;
        let mut total = 0usize;
        for n in [1usize, 2, 3, 4, 5, 7, 8, 9, 12, 16, 36, 64] {
            let sensor = SectorSensor::dynamic(100.0, 5.0, n).expect("sensor");
            let w = 360.0 / n as f64;
            for i in 0..400 {
                let heading = match i % 5 {
                    0 => (i / 5) as f64 * w / 2.0,
                    1 => 360.0 * rng.next_f64(),
                    2 => (360.0 * rng.next_f64()).round(),
                    3 => -720.0 + 1440.0 * rng.next_f64(),
                    _ => 359.999_999_999,
                };
                let (x, y) = (-50.0 + 100.0 * rng.next_f64(), -50.0 + 100.0 * rng.next_f64());
                let ego = HeadingTrig::new(heading);
                let r = 1e-3 + 80.0 * rng.next_f64();
                // Random bearings, bearings on and next to every boundary, the axes.
                let mut bearings: Vec<f64> = (0..RANDOM).map(|_| 360.0 * rng.next_f64()).collect();
                for m in 0..n {
                    let b = heading + (m as f64 + 0.5) * w;
                    bearings.extend([b, b + 1e-7, b - 1e-7, b + 1e-12, b - 1e-12]);
                }
                bearings.extend([0.0, 90.0, 180.0, 270.0, heading, heading + 180.0]);
                for (j, b) in bearings.into_iter().enumerate() {
                    let rad = b * PI / 180.0;
                    let (ex, ey) = (x + r * rad.sin(), y + r * rad.cos());
                    let exact = sensor.sector_of_bearing(heading, rel_ang(x, y, ex, ey));
                    let (dx, dy) = (ex - x, ey - y);
                    let dist = (dx * dx + dy * dy).sqrt();
                    let fast = sensor.fast_sector(&ego, dx, dy, dist);
                    if j < RANDOM {
                        total += 1;
                        decided += usize::from(fast.is_some());
                    }
                    if let Some(k) = fast {
                        assert_eq!(
                            k, exact,
                            "n {n} heading {heading} ego ({x}, {y}) at ({ex}, {ey})"
                        );
                    }
                    assert_eq!(sensor.sector_of_entity(&ego, (x, y), (ex, ey), dist), exact);
                }
            }
        }
        // The test must exercise the fast path, and most entities take it.
        assert!(decided * 10 > total * 9, "fast path decided {decided} of {total}");
    }

    #[test]
    fn delta_heading_conventions() {
        // Opposite headings give ±180 depending on the rounding of sin(π)
        // (0 → 180 gives +180 in IEEE doubles, as in the C++ original).
        assert_eq!(calc_delta_heading(0.0, 180.0), 180.0);
        assert!(calc_delta_heading(10.0, 10.0).abs() < 1e-6);
        assert!((calc_delta_heading(350.0, 10.0) - 20.0).abs() < 1e-9);
        assert!((calc_delta_heading(10.0, 350.0) + 20.0).abs() < 1e-9);
    }

    #[test]
    fn swimmer_messages() {
        let mut s = SectorSense::new(SectorSenseConfig::default()).expect("cfg");
        s.on_swimmer_alert("x=0, y=10, id=3").expect("alert");
        s.on_swimmer_alert("x=50, y=50, id=3").expect("dup ignored");
        assert_eq!(s.sensed_swimmers(), vec![(0.0, 10.0)]);
        assert!(s.on_swimmer_alert("x=1, y=2").is_err());
        s.on_found_swimmer("id=3, finder=abe1").expect("found");
        s.on_found_swimmer("id=9, finder=abe1").expect("placeholder");
        assert!(s.sensed_swimmers().is_empty());
        assert_eq!(s.swimmers().len(), 2);
        let r = s.reading_string(0.0, 0.0, 0.0, &[(0.0, 10.0)]);
        assert_eq!(r, "0,0,0,0,0,0,0,0,0.947368,0,0,0,0,0,0,0");
    }
}
