//! BHV_StationKeep: station point, speed rule, objective, center activation with swing time,
//! hibernation state machine, and life-cycle through the helm (re-centring after idle).

use std::path::Path;

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext};
use behaviors::bhv::stationkeep::{StationKeep, KIND};
use behaviors::helm::{BehaviorSet, ContactLedger, Helm, HelmConfig, Mail};
use behaviors::info_buffer::{InfoBuffer, Value};
use behaviors::registry::Registry;
use ivp_functions::{IvPDomain, IvPFunction};
use mission_files::bhv::BhvFile;

mod helm_support;
use helm_support::values as find;

fn domain() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").expect("domain")
}

struct Rig {
    b: StationKeep,
    info: InfoBuffer,
    ledger: ContactLedger,
    dom: IvPDomain,
    it: u64,
}

impl Rig {
    fn new(params: &[(&str, &str)]) -> Rig {
        let dom = domain();
        let mut b = StationKeep::new(BehaviorCore::new(KIND, dom.clone()));
        for (p, v) in params {
            assert_eq!(b.set_param(p, v), Ok(true), "{p}={v}");
        }
        Rig { b, info: InfoBuffer::new(), ledger: ContactLedger::default(), dom, it: 0 }
    }

    fn run(&mut self, t: f64, x: f64, y: f64) -> Option<IvPFunction> {
        self.it += 1;
        self.info.set_now(t);
        self.info.set_double("NAV_X", x, t);
        self.info.set_double("NAV_Y", y, t);
        let ctx = HelmContext {
            info: &self.info,
            iteration: self.it,
            domain: &self.dom,
            ownship: "abe",
            contacts: &self.ledger,
        };
        self.b.on_run_state(&ctx)
    }
}

fn argmax(f: &IvPFunction) -> (i32, i32) {
    let mut best = (0, 0);
    let mut bu = f64::MIN;
    for c in 0..360 {
        for s in 0..31 {
            let u = f.eval(&[c, s]);
            if u > bu {
                bu = u;
                best = (c, s);
            }
        }
    }
    best
}

#[test]
fn station_point_speed_rule_and_objective() {
    let mut r = Rig::new(&[("station_pt", "0,0")]);
    assert!(r.b.set_param("station_pt", "0;0").is_err());
    assert!(r.b.set_param("inner_radius", "0").is_err());
    // Quirk of the original: the iteration that applies the centre keeps the old distance and
    // sets the state to hibernating -> speed 0 once.
    let f = r.run(1.0, 0.0, -30.0).expect("function");
    assert_eq!(r.b.last_speed(), Some(0.0));
    assert_eq!(r.b.station(), Some((0.0, 0.0)));
    assert_eq!(argmax(&f), (0, 0));
    // Far away (>= outer 15): transit speed 2.5 toward the station (north).
    let f = r.run(1.25, 0.0, -30.0).expect("function");
    assert_eq!(r.b.last_speed(), Some(2.5));
    assert_eq!(argmax(&f), (0, 25));
    assert_eq!(f.pwt(), 100.0, "default pwt");
    // Between the radii: linear in distance; station to the west.
    let f = r.run(1.5, 9.5, 0.0).expect("function");
    let s = r.b.last_speed().expect("speed");
    assert!((s - 0.6).abs() < 1e-12, "speed {s}");
    assert_eq!(argmax(&f), (270, 6));
    // Inside the inner radius: speed 0.
    r.run(1.75, 1.0, 1.0).expect("function");
    assert_eq!(r.b.last_speed(), Some(0.0));
    // Objective values: course peak at the bearing with base width 180 (100 -> 0 at the
    // opposite course), speed peak 25 at the summit, base 0.4; coupled 50/50, normalized.
    let f = r.run(2.0, 0.0, -30.0).expect("function");
    assert!((f.eval(&[0, 25]) - 100.0).abs() < 1e-9);
    assert!((f.eval(&[180, 25]) - 50.0).abs() < 1e-9);
    assert!((f.eval(&[0, 0]) - 50.0).abs() < 1e-9, "speed far from the summit: 0");
    assert!((f.eval(&[90, 23]) - (25.0 + 25.0)).abs() < 1e-9, "0.2 off the speed summit: half");
}

#[test]
fn no_station_no_function() {
    let mut r = Rig::new(&[]);
    assert!(r.run(1.0, 5.0, 5.0).is_none());
    assert!(r.b.station().is_none());
}

#[test]
fn center_activate_with_swing_time() {
    let mut r = Rig::new(&[("center_activate", "true"), ("swing_time", "1")]);
    r.run(10.0, 5.0, 5.0);
    assert_eq!(r.b.station(), Some((5.0, 5.0)));
    // Within the swing time the centre follows ownship.
    r.run(10.5, 6.0, 5.0);
    assert_eq!(r.b.station(), Some((6.0, 5.0)));
    r.run(11.0, 7.0, 5.0);
    assert_eq!(r.b.station(), Some((7.0, 5.0)), "last update at mark + swing");
    r.run(11.25, 8.0, 5.0);
    assert_eq!(r.b.station(), Some((7.0, 5.0)), "fixed after the swing time");
    assert!((r.b.dist_to_station() - 1.0).abs() < 1e-12);
    assert!(r.b.set_param("center_activate", "maybe").is_err());
    assert_eq!(r.b.set_param("swing_time", "100"), Ok(true));
}

#[test]
fn hibernation_state_machine() {
    let mut r = Rig::new(&[("station_pt", "0,0"), ("hibernation_radius", "20")]);
    assert_eq!(r.b.pskeep_state(), "hibernating");
    r.run(1.0, 0.0, -10.0);
    r.run(1.25, 0.0, -10.0);
    assert_eq!(r.b.pskeep_state(), "hibernating", "inside the hibernation radius");
    assert_eq!(r.b.last_speed(), Some(0.0), "hibernating: no speed");
    // Drift out beyond the hibernation radius: seek the station at transit speed.
    r.run(1.5, 0.0, -25.0);
    assert_eq!(r.b.pskeep_state(), "seeking_station");
    assert_eq!(r.b.last_speed(), Some(2.5));
    // Approach until the inner radius: hibernate again.
    let mut t = 1.5;
    let mut y = -25.0;
    while y < -3.0 {
        t += 0.25;
        y += 0.5;
        r.run(t, 0.0, y);
    }
    assert_eq!(r.b.pskeep_state(), "hibernating");
    assert_eq!(r.b.set_param("hibernation_radius", "off"), Ok(true));
    assert_eq!(r.b.pskeep_state(), "disabled");
    assert!(r.b.set_param("hibernation_radius", "-5").is_err());
}

#[test]
fn recentres_after_idle_through_the_helm() {
    let text = "
initialize HOLD = true
Behavior = BHV_StationKeep
{
  name = hold
  pwt  = 50
  condition = HOLD = true
  center_activate = true
  inner_radius = 2
  outer_radius = 10
  outer_speed  = 1.0
}
";
    let mut cfg = HelmConfig::new(domain(), "abe");
    cfg.start_engaged = true;
    let file = BhvFile::parse(text, Path::new("sk.bhv")).expect("bhv");
    let mut reg = Registry::new();
    behaviors::bhv::stationkeep::register(&mut reg);
    let set = BehaviorSet::build(&[file], reg, &cfg.domain, &cfg.community).expect("set");
    let mut helm = Helm::new(cfg, set);
    let mut out = helm.start(-1.0);
    let mut step = |t: f64, x: f64, extra: Vec<Mail>| {
        helm.echo(&out, t);
        let mut m = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", 0.0, t),
            Mail::new("NAV_HEADING", 0.0, t),
            Mail::new("NAV_SPEED", 0.0, t),
        ];
        m.extend(extra);
        helm.on_mail(&m, t);
        out = helm.iterate(t);
        (out.clone(), helm.report().clone())
    };
    step(0.0, 0.0, vec![]);
    let (_, rep) = step(0.25, 0.0, vec![]);
    assert_eq!(rep.active.len(), 1, "station keeping active");
    // 6 m east of the station: heads west at 0.5 m/s (linear between 2 and 10).
    let (o, rep) = step(0.5, 6.0, vec![]);
    assert_eq!(rep.decision("course"), Some(270.0));
    assert_eq!(rep.decision("speed"), Some(0.5));
    assert_eq!(find(&o, "DIST_TO_STATION"), vec![&Value::Num(6.0)]);
    // Idle, then active again at x = 6: the station is re-centred on the current position.
    let (o, rep) = step(0.75, 6.0, vec![Mail::new("HOLD", "false", 0.75)]);
    assert!(rep.active.is_empty());
    let erased = find(&o, "VIEW_POLYGON");
    assert!(
        erased.iter().all(|v| v.as_str().is_some_and(|s| s.ends_with(",active=false"))),
        "circles erased on going idle: {erased:?}"
    );
    step(1.0, 6.0, vec![Mail::new("HOLD", "true", 1.0)]);
    let (_, rep) = step(1.25, 6.0, vec![]);
    assert_eq!(rep.decision("speed"), Some(0.0), "re-centred: at the station");
}
