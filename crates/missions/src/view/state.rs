//! The viewer's state: what pMarineViewer shows, built from postings.

use std::collections::{BTreeMap, VecDeque};

use serde::Serialize;

/// Trail points kept per vehicle.
pub(super) const TRAIL_POINTS: usize = 600;

/// One vehicle as its latest node report gives it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Vehicle {
    /// Position (m, local grid).
    pub x: f64,
    /// Position (m).
    pub y: f64,
    /// Heading (deg, compass).
    pub heading: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// `TYPE=` of the report.
    pub kind: String,
    /// `COLOR=` of the report.
    pub color: String,
    /// `MODE=` (helm state) of the report.
    pub mode: String,
    /// The report as posted.
    pub report: String,
    /// MOOS time of the report (s).
    pub t: f64,
    /// Recent positions, oldest first.
    pub trail: VecDeque<(f64, f64)>,
}

/// One swimmer: alerted position and whether (and by whom) it was rescued.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Swimmer {
    /// Position (m).
    pub x: f64,
    /// Position (m).
    pub y: f64,
    /// Rescued (found).
    pub found: bool,
    /// The rescuing vehicle.
    pub finder: String,
}

/// Everything the page draws.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ViewState {
    /// MOOS time of the latest posting (replay: the requested time).
    pub time: f64,
    /// MOOS time at the start (live: the DB's start, DB_TIME - DB_UPTIME; replay: 0, alog
    /// times count from LOGSTART): the page shows `time - start`, as pMarineViewer shows
    /// the time since start, not epoch seconds.
    pub start: f64,
    /// MOOS time warp (live: measured from the DB's clock, DB_UPTIME against wall time).
    pub warp: f64,
    /// Vehicles by name.
    pub vehicles: BTreeMap<String, Vehicle>,
    /// Swimmers by id.
    pub swimmers: BTreeMap<String, Swimmer>,
    /// VIEW_* specs by `KIND/label` (the page parses them as pMarineViewer does).
    pub objects: BTreeMap<String, String>,
    /// The op region's spec (RESCUE_REGION or an op-region VIEW_POLYGON).
    pub region: Option<String>,
}

/// `KEY=VALUE` of a comma list, blanks trimmed (`tok` of MOOS-IvP's MBUtils).
fn field<'a>(s: &'a str, key: &str) -> Option<&'a str> {
    s.split(',').find_map(|kv| {
        let (k, v) = kv.split_once('=')?;
        k.trim().eq_ignore_ascii_case(key).then_some(v.trim())
    })
}

/// The `label=` of a VIEW spec (`pts={..}` may contain commas, so look after it).
fn label_of(spec: &str) -> String {
    let tail = match spec.find('}') {
        Some(i) => &spec[i..],
        None => spec,
    };
    field(tail, "label").unwrap_or("").to_string()
}

impl ViewState {
    /// Applies one posting at MOOS time `t`; true if it changed what is drawn.
    pub fn apply(&mut self, t: f64, var: &str, value: &str) -> bool {
        if t > self.time {
            self.time = t;
        }
        match var {
            "NODE_REPORT" | "NODE_REPORT_LOCAL" => self.node_report(t, value),
            "RESCUED_SWIMMER" | "FOUND_SWIMMER" => {
                let id = field(value, "id").unwrap_or("").to_string();
                let finder = field(value, "finder").unwrap_or("").to_string();
                let s = self.swimmers.entry(id).or_insert(Swimmer {
                    x: f64::NAN,
                    y: f64::NAN,
                    found: false,
                    finder: String::new(),
                });
                s.found = true;
                s.finder = finder;
                true
            }
            "RESCUE_REGION" => {
                self.region = Some(value.to_string());
                true
            }
            "DB_TIME" => false,
            v if v.starts_with("SWIMMER_ALERT") => {
                let (Some(x), Some(y), Some(id)) = (
                    field(value, "x").and_then(|v| v.parse::<f64>().ok()),
                    field(value, "y").and_then(|v| v.parse::<f64>().ok()),
                    field(value, "id"),
                ) else {
                    return false;
                };
                let s = self.swimmers.entry(id.to_string()).or_insert(Swimmer {
                    x,
                    y,
                    found: false,
                    finder: String::new(),
                });
                s.x = x;
                s.y = y;
                true
            }
            "VIEW_POLYGON" | "VIEW_POINT" | "VIEW_SEGLIST" | "VIEW_CIRCLE" | "VIEW_MARKER" => {
                let key = format!("{}/{}", &var[5..], label_of(value));
                let inactive = value.contains("active=false");
                if inactive {
                    self.objects.remove(&key);
                } else {
                    self.objects.insert(key, value.to_string());
                }
                true
            }
            _ => false,
        }
    }

    fn node_report(&mut self, t: f64, r: &str) -> bool {
        let num = |k: &str| field(r, k).and_then(|v| v.parse::<f64>().ok());
        let (Some(name), Some(x), Some(y)) = (field(r, "NAME"), num("X"), num("Y")) else {
            return false;
        };
        let v = self.vehicles.entry(name.to_string()).or_insert(Vehicle {
            x,
            y,
            heading: 0.0,
            speed: 0.0,
            kind: String::new(),
            color: String::new(),
            mode: String::new(),
            report: String::new(),
            t,
            trail: VecDeque::new(),
        });
        if v.trail.back() != Some(&(x, y)) {
            if v.trail.len() == TRAIL_POINTS {
                v.trail.pop_front();
            }
            v.trail.push_back((x, y));
        }
        v.x = x;
        v.y = y;
        v.heading = num("HDG").unwrap_or(v.heading);
        v.speed = num("SPD").unwrap_or(v.speed);
        v.kind = field(r, "TYPE").unwrap_or("").to_string();
        v.color = field(r, "COLOR").unwrap_or("").to_string();
        v.mode = field(r, "MODE").unwrap_or("").to_string();
        v.report = r.to_string();
        v.t = t;
        true
    }

    /// The state as JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_swimmers_and_views() {
        let mut s = ViewState::default();
        assert!(s.apply(
            1.0,
            "NODE_REPORT",
            "NAME=abe1,X=1.5,Y=-2,SPD=1,HDG=90,TYPE=KAYAK,COLOR=yellow,MODE=MODE@ACTIVE"
        ));
        assert!(s.apply(2.0, "NODE_REPORT", "NAME=abe1,X=2.5,Y=-2,SPD=1,HDG=91"));
        let v = &s.vehicles["abe1"];
        assert_eq!((v.x, v.y, v.heading, v.t), (2.5, -2.0, 91.0, 2.0));
        assert_eq!(v.trail.len(), 2);
        assert!(s.apply(2.0, "SWIMMER_ALERT_ABE1", "x=73, y=-20.8, id=31"));
        assert!(!s.swimmers["31"].found);
        assert!(s.apply(3.0, "RESCUED_SWIMMER", "id=31, finder=abe1"));
        assert!(s.swimmers["31"].found && s.swimmers["31"].finder == "abe1");
        assert!(s.apply(3.0, "VIEW_POINT", "x=1,y=2,label=wpt"));
        assert!(s.objects.contains_key("POINT/wpt"));
        s.apply(3.0, "VIEW_POINT", "x=1,y=2,label=wpt,active=false");
        assert!(s.objects.is_empty());
        assert!(s.apply(3.0, "VIEW_POLYGON", "pts={1,2:3,4:5,6},label=op,edge_color=gray"));
        assert!(s.objects.contains_key("POLYGON/op"));
        assert!(!s.apply(4.0, "NODE_REPORT", "garbage"));
        assert_eq!(s.time, 4.0);
    }
}
