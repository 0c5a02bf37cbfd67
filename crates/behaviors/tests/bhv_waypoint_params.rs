//! BHV_Waypoint parameters: order, repeat, capture line, lead (with damper, lead_to_start and
//! lead_condition), xpoints, currix, greedy tour, reset_on_idle, status variables and suffix.

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext};
use behaviors::bhv::waypoint::{Waypoint, KIND};
use behaviors::helm::{ContactLedger, Helm, Mail, Posting};
use behaviors::info_buffer::{InfoBuffer, Value};
use behaviors::waypoint_engine::WaypointStatus;
use ivp_functions::IvPDomain;

mod helm_support;
use helm_support::{helm_registered, values as find};

fn domain() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").expect("domain")
}

struct Rig {
    b: Waypoint,
    info: InfoBuffer,
    ledger: ContactLedger,
    dom: IvPDomain,
    it: u64,
}

impl Rig {
    fn new(params: &[(&str, &str)]) -> Rig {
        let dom = domain();
        let mut b = Waypoint::new(BehaviorCore::new(KIND, dom.clone()));
        for (p, v) in params {
            assert_eq!(b.set_param(p, v), Ok(true), "{p}={v}");
        }
        Rig { b, info: InfoBuffer::new(), ledger: ContactLedger::default(), dom, it: 0 }
    }

    fn run(&mut self, x: f64, y: f64, h: f64) -> bool {
        self.it += 1;
        let t = self.it as f64 * 0.25;
        self.info.set_now(t);
        for (v, d) in [("NAV_X", x), ("NAV_Y", y), ("NAV_HEADING", h), ("NAV_SPEED", 1.0)] {
            self.info.set_double(v, d, t);
        }
        let ctx = HelmContext {
            info: &self.info,
            iteration: self.it,
            domain: &self.dom,
            ownship: "abe",
            contacts: &self.ledger,
        };
        self.b.on_run_state(&ctx).is_some()
    }
}

#[test]
fn refused_values() {
    let mut r = Rig::new(&[]);
    for (p, v) in [
        ("speed", "-1"),
        ("speed", "fast"),
        ("capture_radius", "0"),
        ("slip_radius", "-2"),
        ("order", "sideways"),
        ("repeat", "-1"),
        ("repeat", "two"),
        ("lead_damper", "0"),
        ("crs_spd_zaic_ratio", "100"),
        ("efficiency_measure", "some"),
        ("capture_line", "maybe"),
        ("points", "1,2:3"),
        ("wpt_status", "A B"),
        ("post_suffix", "a b"),
        ("lead_condition", "((("),
    ] {
        assert!(r.b.set_param(p, v).is_err(), "{p}={v} must be refused");
    }
    assert_eq!(r.b.set_param("ipf_type", "bogus"), Ok(true), "ignored as the original");
    assert_eq!(r.b.set_param("nonsense", "1"), Ok(false));
    assert_eq!(r.b.set_param("speed", "9"), Ok(true));
    assert_eq!(r.b.speed(), 3.0, "clipped to the domain high");
}

#[test]
fn reverse_and_toggle_order() {
    let mut r = Rig::new(&[("points", "0,10:0,20:0,30"), ("order", "reverse")]);
    assert_eq!(r.b.engine().points()[0], (0.0, 30.0));
    r.b.set_param("order", "toggle").expect("toggle");
    assert_eq!(r.b.engine().points()[0], (0.0, 10.0));
    r.b.set_param("order", "toggle").expect("toggle");
    assert_eq!(r.b.engine().points()[0], (0.0, 30.0));
    r.b.set_param("order", "normal").expect("normal");
    assert_eq!(r.b.engine().points()[0], (0.0, 10.0));
}

#[test]
fn repeat_forever_is_perpetual_and_never_completes() {
    let mut r = Rig::new(&[("points", "0,0:0,10"), ("repeat", "forever"), ("radius", "2")]);
    assert!(r.b.core().perpetual());
    for k in 0..20 {
        let y = if k % 2 == 0 { 0.0 } else { 10.0 };
        r.run(0.0, y, 0.0);
        assert!(!r.b.core().is_completed());
    }
    assert!(r.b.engine().cycle_count() >= 9);
}

#[test]
fn completion_without_repeat() {
    let mut r = Rig::new(&[("points", "0,10"), ("radius", "2")]);
    assert!(r.run(0.0, 0.0, 0.0));
    assert!(!r.run(0.0, 9.0, 0.0), "captured: no function");
    assert_eq!(r.b.last_status(), Some(WaypointStatus::Completed));
    assert!(r.b.core().is_completed());
}

#[test]
fn capture_line_absolute() {
    let mut r = Rig::new(&[("points", "0,10:0,20"), ("capture_line", "absolute")]);
    // Radii are 0: only crossing the line through the point (perpendicular to the leg from
    // the previous point) counts. First point: previous point = start position (0,0).
    r.run(0.0, 0.0, 0.0);
    r.run(5.0, 9.9, 0.0);
    assert_eq!(r.b.engine().curr_index(), 0, "not yet past the line");
    r.run(5.0, 10.1, 0.0);
    assert_eq!(r.b.engine().curr_index(), 1, "passed the capture line 5 m off the point");
}

#[test]
fn lead_point_on_the_trackline() {
    let mut r = Rig::new(&[("points", "0,0:100,0"), ("lead", "10"), ("radius", "3")]);
    r.run(0.0, 1.0, 90.0);
    assert_eq!(r.b.engine().curr_index(), 1);
    // Second leg: anchor (0,0) -> (100,0); ownship (20,5): foot (20,0), lead 10 -> (30,0).
    r.run(20.0, 5.0, 90.0);
    let (tx, ty) = r.b.trackpt();
    assert!((tx - 30.0).abs() < 1e-9 && ty.abs() < 1e-9, "trackpt ({tx},{ty})");
    // With a damper of 10 m: 5 m off the line -> factor 1 + 2 * 0.5 = 2 -> 20 m lead.
    r.b.set_param("lead_damper", "10").expect("damper");
    r.run(20.0, 5.0, 90.0);
    let (tx, _) = r.b.trackpt();
    assert!((tx - 40.0).abs() < 1e-9, "damped lead {tx}");
}

#[test]
fn lead_to_start_and_lead_condition() {
    let mut r = Rig::new(&[
        ("points", "100,0"),
        ("lead", "10"),
        ("lead_to_start", "true"),
        ("lead_condition", "LEAD = on"),
    ]);
    // The condition is false (LEAD unknown): steer straight at the point.
    r.run(0.0, 20.0, 90.0);
    assert_eq!(r.b.trackpt(), (100.0, 0.0));
    r.info.set_string("LEAD", "on", 0.5);
    // Anchor is the position at the first lead iteration.
    r.run(0.0, 20.0, 90.0);
    let (tx, ty) = r.b.trackpt();
    assert!((tx - 100.0).abs() > 1.0 || (ty - 0.0).abs() > 1.0, "lead applied: ({tx},{ty})");
    assert!(r.b.core().info_vars().iter().any(|v| v == "LEAD"), "condition var registered");
}

#[test]
fn xpoints_keeps_index_and_size() {
    let mut r = Rig::new(&[("points", "0,10:0,20:0,30"), ("radius", "2")]);
    r.run(0.0, 9.5, 0.0);
    assert_eq!(r.b.engine().curr_index(), 1);
    assert!(r.b.set_param("xpoints", "1,1:2,2").is_err(), "size must match");
    r.b.set_param("xpoints", "5,10:5,20:5,30").expect("xpoints");
    assert_eq!(r.b.engine().curr_index(), 1);
    assert_eq!(r.b.engine().curr_point(), Some((5.0, 20.0)));
    r.b.set_param("currix", "2").expect("currix");
    assert_eq!(r.b.engine().curr_point(), Some((5.0, 30.0)));
}

#[test]
fn greedy_tour_from_ownship() {
    let mut r = Rig::new(&[("points", "50,0:10,0:30,0"), ("greedy_tour", "true")]);
    r.run(0.0, 0.0, 90.0);
    assert_eq!(r.b.engine().points(), &[(10.0, 0.0), (30.0, 0.0), (50.0, 0.0)]);
}

fn helm(text: &str) -> Helm {
    helm_registered(text, "w.bhv", domain(), behaviors::bhv::waypoint::register)
}

#[test]
fn status_variables_suffix_and_reset_on_idle() {
    let text = "
initialize GO = true
Behavior = BHV_Waypoint
{
  name = w
  condition = GO = true
  speed = 1
  points = 0,10:0,20
  radius = 2
  slip_radius = 1
  repeat = 1
  post_suffix = A
  wpt_index = silent
  wpt_dist_to_next = DNEXT
  wpt_dist_to_prev = DPREV
  reset_on_idle = true
}
";
    let mut h = helm(text);
    let mut out = h.start(-1.0);
    let mut all: Vec<(f64, Posting)> = Vec::new();
    let path = [0.0, 5.0, 9.5, 15.0, 19.5, 10.0, 9.5, 5.0, 5.0, 5.0];
    for (k, y) in path.iter().enumerate() {
        let t = k as f64 * 0.25;
        h.echo(&out, t);
        let mut mails = vec![
            Mail::new("NAV_X", 0.0, t),
            Mail::new("NAV_Y", *y, t),
            Mail::new("NAV_HEADING", 0.0, t),
            Mail::new("NAV_SPEED", 1.0, t),
        ];
        if k == 7 {
            mails.push(Mail::new("GO", "false", t));
        }
        if k == 8 {
            mails.push(Mail::new("GO", "true", t));
        }
        h.on_mail(&mails, t);
        out = h.iterate(t);
        all.extend(out.iter().cloned().map(|p| (t, p)));
    }
    let posts: Vec<Posting> = all.iter().map(|(_, p)| p.clone()).collect();
    assert!(find(&posts, "WPT_INDEX").is_empty() && find(&posts, "WPT_INDEX_A").is_empty());
    let stat: Vec<&str> = find(&posts, "WPT_STAT_A").iter().filter_map(|v| v.as_str()).collect();
    assert!(stat.iter().any(|s| s.contains(",index=1,")), "{stat:?}");
    assert!(stat.contains(&"behavior-name=w,cycled"), "{stat:?}");
    let cyc = find(&posts, "CYCLE_INDEX_A");
    assert_eq!(cyc, vec![&Value::Num(1.0)], "cycle index posted on change only");
    assert!(!find(&posts, "WPT_ODO_A").is_empty());
    let dnext: Vec<f64> = find(&posts, "DNEXT").iter().filter_map(|v| v.as_f64()).collect();
    assert_eq!(dnext.first(), Some(&10.0));
    assert!(dnext.contains(&-1.0), "-1 posted on going idle");
    let dprev: Vec<f64> = find(&posts, "DPREV").iter().filter_map(|v| v.as_f64()).collect();
    assert_eq!(dprev.first(), Some(&0.0), "previous point = start position");
    // After the idle period the traversal restarts at index 0: at y = 5 the distance to the
    // next point is 5 again (point 0 at y = 10).
    let last_next =
        all.iter().rev().find(|(_, p)| p.var == "DNEXT").map(|(t, p)| (*t, p.value.clone()));
    assert_eq!(last_next, Some((2.0, Value::Num(5.0))), "reset on idle (else 15: index 1)");
}

fn function_at(params: &[(&str, &str)], x: f64, y: f64, h: f64) -> ivp_functions::IvPFunction {
    let dom = domain();
    let mut b = Waypoint::new(BehaviorCore::new(KIND, dom.clone()));
    for (p, v) in params {
        assert_eq!(b.set_param(p, v), Ok(true), "{p}={v}");
    }
    let mut info = InfoBuffer::new();
    info.set_now(1.0);
    for (v, d) in [("NAV_X", x), ("NAV_Y", y), ("NAV_HEADING", h), ("NAV_SPEED", 1.0)] {
        info.set_double(v, d, 1.0);
    }
    let ledger = ContactLedger::default();
    let ctx =
        HelmContext { info: &info, iteration: 1, domain: &dom, ownship: "abe", contacts: &ledger };
    b.on_run_state(&ctx).expect("function")
}

fn argmax(f: &ivp_functions::IvPFunction) -> (i32, i32) {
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
fn roc_and_zaic_spd_objectives() {
    // Point due east; the rate-of-closure function peaks at course 90 and the desired speed.
    let f =
        function_at(&[("points", "100,0"), ("speed", "1.5"), ("ipf_type", "roc")], 0.0, 0.0, 0.0);
    assert!(f.pdmap().len() >= 600, "600 uniform + smart pieces: {}", f.pdmap().len());
    let (c, s) = argmax(&f);
    assert!((80..=100).contains(&c), "roc course {c}");
    assert!((13..=17).contains(&s), "roc speed index {s}");
    // zaic_spd: ZAIC_SPD(1.5, 0.1, 1.9, 70, 20) -> the speed peak is at 1.5.
    let f = function_at(
        &[("points", "0,100"), ("speed", "1.5"), ("ipf_type", "zaic_spd")],
        0.0,
        0.0,
        0.0,
    );
    assert_eq!(argmax(&f), (0, 15));
    // crs_spd_zaic_ratio 80: course weighs more than speed.
    let f = function_at(
        &[("points", "0,100"), ("speed", "1"), ("crs_spd_zaic_ratio", "80")],
        0.0,
        0.0,
        0.0,
    );
    let drop_crs = f.eval(&[0, 10]) - f.eval(&[90, 10]);
    let g = function_at(&[("points", "0,100"), ("speed", "1")], 0.0, 0.0, 0.0);
    let drop_crs_50 = g.eval(&[0, 10]) - g.eval(&[90, 10]);
    assert!(drop_crs > drop_crs_50, "{drop_crs} vs {drop_crs_50}");
}
