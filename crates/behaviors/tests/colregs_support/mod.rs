//! Shared driver for the BHV_AvdColregsV22 golden tests: configures the behavior as the helm
//! does (common parameters first, then the behavior's), feeds an info buffer with NAV_* and a
//! ledger snapshot, and calls on_every_state / on_run_state every 0.25 s (README of
//! shared/data/moos-ivp).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext};
use behaviors::bhv::colregs::{AvdColregsV22, KIND};
use behaviors::helm::ContactLedger;
use behaviors::info_buffer::InfoBuffer;
use behaviors::node_record::NodeRecord;
use behaviors::BehaviorState;
use behaviors::Pose;
use ivp_functions::{IvPDomain, IvPFunction};

pub(crate) fn golden_dir() -> PathBuf {
    mmocic_tests::data_path("moos-ivp/golden")
}

pub(crate) fn read_golden(name: &str) -> String {
    mmocic_tests::read_data(Path::new("moos-ivp/golden").join(name))
}

pub(crate) fn helm_domain() -> IvPDomain {
    match IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31") {
        Ok(d) => d,
        Err(e) => panic!("domain: {e}"),
    }
}

/// The mission's parameter block (moos-ivp-learn alpha_learn meta_vehicle.bhv), in file order.
pub(crate) fn mission_params(
    headon_only: bool,
    refinery: bool,
) -> Vec<(&'static str, &'static str)> {
    vec![
        ("name", "avdcol_abe2"),
        ("pwt", "350"),
        ("contact", "abe2"),
        ("on_no_contact_ok", "true"),
        ("extrapolate", "true"),
        ("decay", "30,60"),
        ("headon_only", if headon_only { "true" } else { "false" }),
        ("use_refinery", if refinery { "true" } else { "false" }),
        ("pwt_outer_dist", "20"),
        ("pwt_inner_dist", "10"),
        ("completed_dist", "30"),
        ("min_util_cpa_dist", "10"),
        ("max_util_cpa_dist", "13"),
        ("pwt_grade", "linear"),
    ]
}

pub(crate) struct Driver {
    pub bhv: AvdColregsV22,
    pub info: InfoBuffer,
    pub ledger: ContactLedger,
    pub domain: IvPDomain,
    pub iteration: u64,
}

impl Driver {
    pub(crate) fn new(params: &[(&str, &str)]) -> Driver {
        let domain = helm_domain();
        let mut core = BehaviorCore::new(KIND, domain.clone());
        let _ = core.set_param("us", "abe");
        let mut bhv = AvdColregsV22::new(core);
        for (p, v) in params {
            if *p == "name" {
                if let Err(e) = bhv.core_mut().set_name(v) {
                    panic!("name: {e}");
                }
                continue;
            }
            let ok = match bhv.core_mut().set_param(p, v) {
                Ok(true) => true,
                _ => matches!(bhv.set_param(p, v), Ok(true)),
            };
            assert!(ok, "parameter {p} = {v} refused");
        }
        Driver {
            bhv,
            info: InfoBuffer::new(),
            ledger: ContactLedger::default(),
            domain,
            iteration: 0,
        }
    }

    /// One helm iteration at time `t` with the given poses; returns the function (if any).
    pub(crate) fn step(&mut self, t: f64, os: Pose, cn: Pose) -> Option<IvPFunction> {
        self.iteration += 1;
        self.info.set_now(t);
        self.info.set_double("NAV_X", os.x, t);
        self.info.set_double("NAV_Y", os.y, t);
        self.info.set_double("NAV_HEADING", os.heading, t);
        self.info.set_double("NAV_SPEED", os.speed, t);
        let mut r = NodeRecord::new("abe2");
        r.x = Some(cn.x);
        r.y = Some(cn.y);
        r.heading = Some(cn.heading);
        r.speed = Some(cn.speed);
        r.time = Some(t);
        self.ledger.insert(r, t);
        let ctx = HelmContext {
            info: &self.info,
            iteration: self.iteration,
            domain: &self.domain,
            ownship: "abe",
            contacts: &self.ledger,
        };
        let state = if self.bhv.core().is_completed() {
            BehaviorState::Completed
        } else {
            BehaviorState::Running
        };
        self.bhv.on_every_state(&ctx, state);
        if state == BehaviorState::Completed {
            self.bhv.on_complete_state(&ctx);
            return None;
        }
        self.bhv.on_run_state(&ctx)
    }
}

/// A pose from (x, y, heading, speed).
pub(crate) fn pose0(p: (f64, f64, f64, f64)) -> Pose {
    Pose { x: p.0, y: p.1, heading: p.2, speed: p.3 }
}

/// One step of ideal constant-velocity motion as the golden harness did it: the displacement
/// `v·dt·(sin h, cos h)` is added every helm iteration (accumulated rounding included).
pub(crate) fn advance(p: Pose, dt: f64) -> Pose {
    let h = p.heading.to_radians();
    Pose { x: p.x + p.speed * dt * h.sin(), y: p.y + p.speed * dt * h.cos(), ..p }
}

/// Argmax with float ties: the lowest course, then the lowest speed, whose value is within
/// `eps` of the maximum. The golden harness resolves exact ties that way; our piece values
/// differ from the original's in the last bits (summation order), so "exactly equal" there is
/// "equal within 1e-9" here.
pub(crate) fn argmax_tied(f: &IvPFunction, eps: f64) -> (i32, i32, f64) {
    let mut vals = Vec::with_capacity(360 * 31);
    let mut max = f64::NEG_INFINITY;
    for c in 0..360 {
        for s in 0..31 {
            let v = f.eval(&[c, s]);
            max = max.max(v);
            vals.push((c, s, v));
        }
    }
    vals.into_iter().find(|p| p.2 >= max - eps).unwrap_or((0, 0, max))
}

/// Argmax over the full domain grid: ties go to the lowest course, then the lowest speed.
pub(crate) fn argmax(f: &IvPFunction) -> (i32, i32, f64) {
    let mut best = (0, 0, f64::NEG_INFINITY);
    for c in 0..360 {
        for s in 0..31 {
            let v = f.eval(&[c, s]);
            if v > best.2 {
                best = (c, s, v);
            }
        }
    }
    best
}

/// One grid golden: rows of (course, speed index, ipf_normalized, aof_raw).
pub(crate) fn read_grid(name: &str) -> Vec<(i32, i32, f64, f64)> {
    let text = read_golden(name);
    let mut out = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<f64> =
            line.split(',').map(|x| x.trim().parse::<f64>().unwrap_or(f64::NAN)).collect();
        assert_eq!(f.len(), 4, "bad grid row '{line}' in {name}");
        out.push((f[0] as i32, (f[1] * 10.0).round() as i32, f[2], f[3]));
    }
    assert_eq!(out.len(), 360 * 31, "{name}: expected the full 360x31 grid");
    out
}

#[derive(Debug, Clone)]
pub(crate) struct TraceRow {
    pub t: f64,
    pub os: (f64, f64, f64),
    pub cn: (f64, f64, f64),
    pub range: f64,
    pub mode: String,
    pub rel: f64,
    pub pwt: f64,
    pub argmax: (i32, f64),
    pub state: String,
}

#[derive(Debug, Clone)]
pub(crate) struct Trace {
    pub name: String,
    pub headon_only: bool,
    pub follow: bool,
    pub rows: Vec<TraceRow>,
}

fn num(s: &str) -> f64 {
    match s.trim().parse::<f64>() {
        Ok(v) => v,
        Err(_) => panic!("bad number '{s}' in the trace"),
    }
}

pub(crate) fn read_traces() -> Vec<Trace> {
    let text = read_golden("colregs_trace.txt");
    let mut out: Vec<Trace> = Vec::new();
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("## COLREGS trace ") {
            let name = rest.split_whitespace().next().unwrap_or("").to_string();
            out.push(Trace {
                name,
                headon_only: rest.contains("headon_only=1"),
                follow: rest.contains("follow_argmax=1"),
                rows: Vec::new(),
            });
            continue;
        }
        let l = line.trim_start();
        if l.is_empty() || l.starts_with('t') || l.starts_with('[') {
            continue;
        }
        let Some(tr) = out.last_mut() else { panic!("trace row before a header") };
        let f: Vec<&str> = l.split_whitespace().collect();
        assert_eq!(f.len(), 13, "bad trace row '{line}'");
        let am = f[11].trim_start_matches('(').trim_end_matches(')');
        let (c, s) = am.split_once(',').unwrap_or(("x", "x"));
        tr.rows.push(TraceRow {
            t: num(f[0]),
            os: (num(f[1]), num(f[2]), num(f[3])),
            cn: (num(f[4]), num(f[5]), num(f[6])),
            range: num(f[7]),
            mode: f[8].to_string(),
            rel: num(f[9]),
            pwt: num(f[10]),
            argmax: (num(c) as i32, num(s)),
            state: f[12].to_string(),
        });
    }
    out
}
