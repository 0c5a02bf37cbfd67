//! pSectorSense (EverardoG/moos-ivp-learn `src/pSectorSense`, mmocic.md §1 and §3) as a
//! [`MoosApp`] on moos-bridge's sans-IO harness.
//!
//! Interface of the original:
//! * subscribes `SWIMMER_ALERT`, `FOUND_SWIMMER`, `NAV_X`, `NAV_Y`, `NAV_HEADING`, and
//!   `NODE_REPORT` only when `sense_vehicles` is on;
//! * publishes every iteration `SECTOR_SENSOR_READING` (the swimmer sectors, then the vehicle
//!   sectors when `sense_vehicles`, 6 significant digits, comma-separated), and, when enabled,
//!   one `VIEW_POLYGON` wedge per sector (`visualize_swim_sectors`: labels `sector_<k>`;
//!   `visualize_vehicle_sectors`: labels `vehicle_sector_<k>`; transparency = 0.5 × reading).
//!
//! The readings come from [`behaviors::sensor::SectorSense`]. The pose is the latest
//! NAV_X/NAV_Y/NAV_HEADING (0 until received, as the original). Vehicles are every contact with
//! a valid record in a ledger fed by NODE_REPORT, at its last reported position (no
//! extrapolation, no retirement).

use behaviors::sensor::{SectorSense, SectorSenseConfig};
use mission_files::config::{extract, ConfigReader, FromProcessConfig};
use mission_files::mbutils::{double_to_string as fmt_fixed, double_to_string_x as fmt_x};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::{DataType, Message};

use crate::geodesy::Geodesy;
use behaviors::contact_ledger::ContactLedger;

/// The reading variable.
pub const SECTOR_SENSOR_READING: &str = "SECTOR_SENSOR_READING";
/// The visuals.
pub const VIEW_POLYGON: &str = "VIEW_POLYGON";

/// pSectorSense's parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SenseAppConfig {
    /// `sensor_rad`, `saturation_rad`, `num_swimmer_sectors`, `num_vehicle_sectors`,
    /// `sense_vehicles`.
    pub sensor: SectorSenseConfig,
    /// `arc_points`: vertices along each wedge's arc.
    pub arc_points: usize,
    /// `visualize_swim_sectors`.
    pub visualize_swim_sectors: bool,
    /// `visualize_vehicle_sectors` (only with `sense_vehicles`).
    pub visualize_vehicle_sectors: bool,
}

impl Default for SenseAppConfig {
    /// Deviation: the original leaves parameters that the block does not set uninitialized
    /// (undefined values); we use the mission's values R = 100 m, S = 5 m, 8 + 8 sectors,
    /// vehicle sensing on, 5 arc points, no visuals.
    fn default() -> Self {
        SenseAppConfig {
            sensor: SectorSenseConfig::default(),
            arc_points: 5,
            visualize_swim_sectors: false,
            visualize_vehicle_sectors: false,
        }
    }
}

impl FromProcessConfig for SenseAppConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = SenseAppConfig::default();
        let sensor_rad = r.f64_in("sensor_rad", d.sensor.sensor_rad, 0.0..=f64::MAX);
        let saturation_rad = r.f64_in("saturation_rad", d.sensor.saturation_rad, 0.0..=f64::MAX);
        let count = |r: &mut ConfigReader<'_>, key: &str, dflt: usize| -> usize {
            let v = r.u64_or(key, dflt as u64);
            if v == 0 || v > 3600 {
                if let Some(e) = r.block().get(key) {
                    r.error_at(e, format!("{key} must be an integer in 1..=3600"));
                }
                return dflt;
            }
            v as usize
        };
        let swimmer_sectors = count(r, "num_swimmer_sectors", d.sensor.swimmer_sectors);
        let vehicle_sectors = count(r, "num_vehicle_sectors", d.sensor.vehicle_sectors);
        let arc_points = count(r, "arc_points", d.arc_points);
        SenseAppConfig {
            sensor: SectorSenseConfig {
                sensor_rad,
                saturation_rad,
                swimmer_sectors,
                vehicle_sectors,
                sense_vehicles: r.bool_or("sense_vehicles", d.sensor.sense_vehicles),
            },
            arc_points,
            visualize_swim_sectors: r.bool_or("visualize_swim_sectors", d.visualize_swim_sectors),
            visualize_vehicle_sectors: r
                .bool_or("visualize_vehicle_sectors", d.visualize_vehicle_sectors),
        }
    }
}

/// pSectorSense as a [`MoosApp`].
pub struct SenseApp {
    cfg: SenseAppConfig,
    sense: Option<SectorSense>,
    nav: [f64; 3],
    vehicles: ContactLedger,
    bad_mail: u64,
    last_reading: String,
}

impl SenseApp {
    /// An app; `geodesy` (the mission's LatOrigin/LongOrigin) completes node reports that
    /// carry only LAT/LON.
    pub fn new(geodesy: Geodesy) -> Self {
        SenseApp {
            cfg: SenseAppConfig::default(),
            sense: None,
            nav: [0.0; 3],
            vehicles: ContactLedger::completing(geodesy),
            bad_mail: 0,
            last_reading: String::new(),
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &SenseAppConfig {
        &self.cfg
    }

    /// The sensor state (after start-up).
    pub fn sensor(&self) -> Option<&SectorSense> {
        self.sense.as_ref()
    }

    /// Messages that could not be used (bad alerts, bad node reports).
    pub fn bad_mail(&self) -> u64 {
        self.bad_mail
    }

    /// The last published reading.
    pub fn last_reading(&self) -> &str {
        &self.last_reading
    }

    /// Positions of the vehicles sensed.
    fn vehicle_positions(&self) -> Vec<(f64, f64)> {
        self.vehicles
            .iter()
            .map(|(_, e)| e)
            .filter_map(|e| Some((e.record.x?, e.record.y?)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect()
    }

    /// The sector wedges of one sensor (the original's `generatePolygons` geometry: sector k
    /// spans math angles `90 - k·w ± w/2` offset by the heading, centre at ownship).
    fn wedges(&self, readings: &[f64], label: &str, msg: &str, color: &str) -> Vec<Posting> {
        let n = readings.len();
        if n == 0 {
            return Vec::new();
        }
        let [x, y, hdg] = self.nav;
        let w = 360.0 / n as f64;
        let radius = self.cfg.sensor.sensor_rad;
        let arcs = self.cfg.arc_points.max(1);
        readings
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let start = (-(k as f64) * w + 90.0 - w / 2.0 - hdg).to_radians();
                let end = (-(k as f64) * w + 90.0 + w / 2.0 - hdg).to_radians();
                let step = (end - start) / arcs as f64;
                let mut pts = vec![format!("{},{}", fmt_x(x, 1), fmt_x(y, 1))];
                for i in 0..=arcs {
                    let a = start + i as f64 * step;
                    pts.push(format!(
                        "{},{}",
                        fmt_x(x + radius * a.cos(), 1),
                        fmt_x(y + radius * a.sin(), 1)
                    ));
                }
                // XYPolygon::get_spec: vertices with 1 decimal, then label, msg, the colours
                // (ColorPack(r,g,b) prints as r:g:b), fill_transparency with 2 decimals.
                Posting::notify(
                    VIEW_POLYGON,
                    format!(
                        "pts={{{}}},label={label}_{k},msg={msg}={},edge_color={color},\
                         vertex_color={color},fill_color={color},fill_transparency={}",
                        pts.join(":"),
                        fmt_fixed(*r, 2),
                        fmt_x((r * 0.5).clamp(0.0, 1.0), 2)
                    ),
                )
            })
            .collect()
    }
}

/// `doubleToString(v, digits)`: fixed digits.
fn text_of(m: &Message) -> Option<&str> {
    std::str::from_utf8(&m.sval).ok()
}

impl MoosApp for SenseApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let ex =
            extract::<SenseAppConfig>(cfg).map_err(|e| AppError::config_plain(e.to_string()))?;
        for w in &ex.warnings {
            // pSectorSense reports unknown lines as configuration warnings and runs on.
            eprintln!("{w}");
        }
        let sense = SectorSense::new(ex.value.sensor.clone()).map_err(|e| AppError::Config {
            location: format!("{}: ", cfg.location),
            message: format!("pSectorSense configuration: {e}"),
        })?;
        self.cfg = ex.value;
        self.sense = Some(sense);
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        let mut v: Vec<Subscription> = ["SWIMMER_ALERT", "FOUND_SWIMMER", "NAV_X", "NAV_Y"]
            .iter()
            .chain(["NAV_HEADING"].iter())
            .map(|n| Subscription::var(*n, 0.0))
            .collect();
        if self.cfg.sensor.sense_vehicles {
            v.push(Subscription::var("NODE_REPORT", 0.0));
        }
        v
    }

    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting> {
        for m in mail {
            let key = m.key.as_ref();
            let is_double = m.data_type == DataType::Double;
            match key {
                b"NAV_X" | b"NAV_Y" | b"NAV_HEADING" => {
                    let k = match key {
                        b"NAV_X" => 0,
                        b"NAV_Y" => 1,
                        _ => 2,
                    };
                    // The original takes GetDouble() of whatever arrives (0 for a string);
                    // we keep the previous value instead of jumping to 0.
                    if is_double && m.dval.is_finite() {
                        self.nav[k] = m.dval;
                    } else {
                        self.bad_mail += 1;
                    }
                }
                b"SWIMMER_ALERT" | b"FOUND_SWIMMER" => {
                    let (Some(sense), Some(text)) = (self.sense.as_mut(), text_of(m)) else {
                        self.bad_mail += 1;
                        continue;
                    };
                    let r = if key == b"SWIMMER_ALERT" {
                        sense.on_swimmer_alert(text)
                    } else {
                        sense.on_found_swimmer(text)
                    };
                    if let Err(e) = r {
                        self.bad_mail += 1;
                        tracing::warn!(error = %e, "pSectorSense: unusable swimmer message");
                    }
                }
                b"NODE_REPORT" if self.cfg.sensor.sense_vehicles => {
                    let Some(text) = text_of(m) else {
                        self.bad_mail += 1;
                        continue;
                    };
                    if let Err(e) = self.vehicles.process_report(text, now, "") {
                        self.bad_mail += 1;
                        tracing::warn!(error = %e, "pSectorSense: failed to process vehicle report");
                    }
                }
                _ => {}
            }
        }
        Vec::new()
    }

    fn iterate(&mut self, _now: f64) -> Vec<Posting> {
        let Some(sense) = self.sense.as_ref() else { return Vec::new() };
        let [x, y, hdg] = self.nav;
        let vehicles = self.vehicle_positions();
        let readings = sense.readings(x, y, hdg, &vehicles);
        let nswim = self.cfg.sensor.swimmer_sectors.min(readings.len());
        self.last_reading = behaviors::sensor::readings_to_string(&readings);
        let mut out = vec![Posting::notify(SECTOR_SENSOR_READING, self.last_reading.clone())];
        if self.cfg.visualize_swim_sectors {
            out.extend(self.wedges(&readings[..nswim], "sector", "reading", "0:1:0"));
        }
        if self.cfg.visualize_vehicle_sectors && self.cfg.sensor.sense_vehicles {
            out.extend(self.wedges(
                &readings[nswim..],
                "vehicle_sector",
                "vehicle_reading",
                "0:0:1",
            ));
        }
        out
    }
}

/// `--example` text: a complete block with the defaults.
pub const EXAMPLE: &str = "\
ProcessConfig = pSectorSense
{
  AppTick   = 4
  CommsTick = 4

  sensor_rad          = 100     // observation radius (m); an entity at exactly R counts
  saturation_rad      = 5       // closer than this contributes 1
  num_swimmer_sectors = 8
  num_vehicle_sectors = 8
  sense_vehicles      = true    // append the vehicle sectors (NODE_REPORT contacts)

  visualize_swim_sectors    = false  // VIEW_POLYGON wedges, labels sector_<k>
  visualize_vehicle_sectors = false  // VIEW_POLYGON wedges, labels vehicle_sector_<k>
  arc_points                = 5      // vertices along each wedge's arc
}
";

/// `--interface` text.
pub const INTERFACE: &str = "\
pSectorSense INTERFACE (mmocic sense)

SUBSCRIPTIONS:
  SWIMMER_ALERT   = x=<x>, y=<y>, id=<n>    (a swimmer is added once per id)
  FOUND_SWIMMER   = id=<n>, finder=<vname>  (the swimmer is no longer sensed)
  NAV_X, NAV_Y, NAV_HEADING                  (ownship pose)
  NODE_REPORT     (only with sense_vehicles = true: the other vehicles)

PUBLICATIONS:
  SECTOR_SENSOR_READING = r0,r1,...  every iteration: the swimmer sectors, then (with
                          sense_vehicles) the vehicle sectors; 6 significant digits;
                          sector 0 on the bow, indices clockwise
  VIEW_POLYGON          = one wedge per sector when visualize_*_sectors is on
  PSECTORSENSE_STATUS   = the MOOS app status (every 2 s)
";

#[cfg(test)]
mod tests {
    use super::*;
    use mission_files::moos::MoosFile;
    use std::path::Path;

    /// The formatting copies this module and pCBF's app had before they used mbutils' one
    /// `doubleToString` / `doubleToStringX` (issue 17), kept as the oracle of the move.
    fn old_fmt_x(v: f64, digits: usize) -> String {
        let s = format!("{v:.digits$}");
        let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { &s };
        if s == "-0" {
            "0".to_string()
        } else {
            s.to_string()
        }
    }

    fn old_cbf_fmt2(v: f64) -> String {
        let s = format!("{v:.2}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".into()
        } else {
            s.to_string()
        }
    }

    #[test]
    fn issue_17_mbutils_formatting_is_the_old_copies() {
        let mut vals = vec![
            0.0,
            -0.0,
            0.05,
            -0.05,
            0.005,
            -0.004,
            0.125,
            1.25,
            2.5,
            100.0,
            -100.0,
            1e15,
            -1e16,
            1e-300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.1 + 0.2,
            47.594,
            1.20,
        ];
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let m = (x >> 11) as f64 / (1u64 << 53) as f64;
            let e = (x % 13) as i32 - 4;
            vals.push((m - 0.5) * 10f64.powi(e));
        }
        for v in vals {
            for d in [1, 2] {
                assert_eq!(fmt_x(v, d), old_fmt_x(v, d), "{v:e} {d}");
                assert_eq!(fmt_fixed(v, d), format!("{v:.d$}"), "{v:e} {d}");
            }
            assert_eq!(crate::cbf::app::fmt2(v), old_cbf_fmt2(v), "{v:e}");
        }
    }

    fn app(block: &str) -> Result<SenseApp, AppError> {
        let text = format!("ProcessConfig = pSectorSense\n{{\n{block}}}\n");
        let f = MoosFile::parse(&text, Path::new("s.moos")).map_err(AppError::from)?;
        let mut a = SenseApp::new(Geodesy::new(43.8253, -70.3304));
        let b = f.process_config("pSectorSense").cloned().unwrap_or_else(|| unreachable!());
        a.on_startup(&b)?;
        Ok(a)
    }

    #[test]
    fn reading_of_one_swimmer_ahead() {
        let mut a =
            app("sensor_rad = 100\nsaturation_rad = 5\nsense_vehicles = false\n").expect("config");
        let subs = a.registrations();
        assert!(!subs.contains(&Subscription::var("NODE_REPORT", 0.0)));
        let mail = vec![
            Message::notify_string("x", "SWIMMER_ALERT", "x=0, y=10, id=3", 1.0),
            Message::notify_double("x", "NAV_HEADING", 0.0, 1.0),
        ];
        a.on_new_mail(&mail, 1.0);
        let out = a.iterate(1.1);
        assert_eq!(out, vec![Posting::notify(SECTOR_SENSOR_READING, "0.947368,0,0,0,0,0,0,0")]);
        // Rescued: no longer sensed.
        a.on_new_mail(
            &[Message::notify_string("x", "FOUND_SWIMMER", "id=3, finder=abe", 2.0)],
            2.0,
        );
        assert_eq!(a.iterate(2.1)[0], Posting::notify(SECTOR_SENSOR_READING, "0,0,0,0,0,0,0,0"));
    }

    #[test]
    fn vehicles_and_wedges() {
        let mut a = app("sense_vehicles = true\nvisualize_swim_sectors = true\n\
                         visualize_vehicle_sectors = true\nnum_swimmer_sectors = 4\n\
                         num_vehicle_sectors = 4\n")
        .expect("config");
        assert!(a.registrations().contains(&Subscription::var("NODE_REPORT", 0.0)));
        let rep = "NAME=ben,X=20,Y=0,SPD=1,HDG=90,TIME=5,TYPE=kayak";
        a.on_new_mail(&[Message::notify_string("x", "NODE_REPORT", rep, 5.0)], 5.0);
        let out = a.iterate(5.1);
        assert_eq!(out.len(), 1 + 4 + 4);
        // Contact 20 m to starboard (heading 0): vehicle sector 1 of 4.
        let Posting::Notify { value, .. } = &out[0] else { unreachable!() };
        assert_eq!(value, &moos_bridge::client::Value::from("0,0,0,0,0,0.842105,0,0"));
        let Posting::Notify { value, .. } = &out[6] else { unreachable!() };
        let moos_bridge::client::Value::String(s) = value else { unreachable!() };
        assert!(s.starts_with("pts={0,0:"), "{s}");
        assert!(s.contains("label=vehicle_sector_1,msg=vehicle_reading=0.84"), "{s}");
        assert!(
            s.ends_with(
                ",edge_color=0:0:1,vertex_color=0:0:1,fill_color=0:0:1,fill_transparency=0.42"
            ),
            "{s}"
        );
    }

    #[test]
    fn bad_values_are_located_errors() {
        let e = app("sensor_rad = far\n").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("s.moos:3:"), "{e}");
        let e = app("num_swimmer_sectors = 0\n").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("num_swimmer_sectors"), "{e}");
    }
}
