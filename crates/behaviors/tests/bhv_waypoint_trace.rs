//! BHV_Waypoint as a helm behavior against moos-ivp/golden/waypoint_trace.txt: the
//! adversary diamond (speed 1, capture 8, slip 16, repeat 10) from (13,-20) heading 181, the
//! ownship taking the helm's decision with ideal kinematics every 0.25 s. Every printed row
//! (position, heading, decided course and speed, WPT_INDEX postings) must be reproduced, and
//! the objective must match waypoint_of_example.txt.

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext};
use behaviors::bhv::waypoint::{zaic_objective, Waypoint, WaypointObjective, KIND};
use behaviors::geom::project_point;
use behaviors::helm::{ContactLedger, Helm, Mail};
use behaviors::info_buffer::{InfoBuffer, Value};
use ivp_functions::IvPDomain;

use mmocic_tests::read_data as read_golden;

mod helm_support;
use helm_support::{helm_registered, values as find};

fn domain() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").expect("domain")
}

fn helm(text: &str) -> Helm {
    helm_registered(text, "wpt.bhv", domain(), behaviors::bhv::waypoint::register)
}

const DIAMOND: &str = "
Behavior = BHV_Waypoint
{
  name     = waypt_adv
  pwt      = 100
  speed    = 1.0
  capture_radius = 8
  slip_radius    = 16
  repeat   = 10
  points   = 14.82,-11.42 : -17.51,-59.95 : 40.52,-65.63 : 72.85,-17.11
  cycleflag = CYCLED = $[OSX]
  wptflag  = HIT = $[X],$[Y]
  updates  = WPT_UPDATE
}
";

struct Row {
    t: f64,
    x: f64,
    y: f64,
    hdg: f64,
    crs: f64,
    spd: f64,
    index: Option<f64>,
}

fn rows() -> Vec<Row> {
    let text = read_golden("moos-ivp/golden/waypoint_trace.txt");
    let mut out = Vec::new();
    for l in text.lines().filter(|l| l.trim_start().starts_with("t=")) {
        let field = |k: &str| -> Option<String> {
            let i = l.find(k)? + k.len();
            Some(l[i..].split_whitespace().next().unwrap_or("").to_string())
        };
        let pos = field("pos=").expect("pos");
        let pos = pos.trim_start_matches('(').trim_end_matches(')');
        let (x, y) = pos.split_once(',').expect("x,y");
        let am = field("argmax=").expect("argmax");
        let am = am.trim_start_matches('(').trim_end_matches(')');
        let (c, s) = am.split_once(',').expect("crs,spd");
        out.push(Row {
            t: field("t=").expect("t").parse().expect("t"),
            x: x.parse().expect("x"),
            y: y.parse().expect("y"),
            hdg: field("hdg=").expect("hdg").parse().expect("hdg"),
            crs: c.parse().expect("crs"),
            spd: s.parse().expect("spd"),
            index: field("WPT_INDEX=").map(|v| v.parse().expect("index")),
        });
    }
    out
}

#[test]
fn waypoint_trace_through_the_helm() {
    let rows = rows();
    assert!(rows.len() >= 25);
    let mut helm = helm(DIAMOND);
    let mut out = helm.start(-1.0);
    let (mut x, mut y, mut hdg) = (13.0, -20.0, 181.0);
    let mut ri = 0;
    let mut cycled = 0;
    let mut hits = 0;
    let t_end = rows.last().expect("rows").t;
    for k in 0..=((t_end * 4.0).round() as usize) {
        let t = k as f64 * 0.25;
        helm.echo(&out, t);
        let mails = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", y, t),
            Mail::new("NAV_HEADING", hdg, t),
            Mail::new("NAV_SPEED", 1.0, t),
        ];
        helm.on_mail(&mails, t);
        out = helm.iterate(t);
        let rep = helm.report().clone();
        assert!(!rep.halted, "t={t}: {}", rep.halt_msg);
        let crs = rep.decision("course").expect("course decision");
        let spd = rep.decision("speed").expect("speed decision");
        let idx = find(&out, "WPT_INDEX");
        cycled += find(&out, "CYCLED").len();
        hits += find(&out, "HIT").len();
        let stat = find(&out, "WPT_STAT");
        for s in &stat {
            let s = s.as_str().expect("WPT_STAT string");
            assert!(
                s.starts_with("vname=abe,behavior-name=waypt_adv,index=")
                    || s == "behavior-name=waypt_adv,cycled",
                "t={t}: WPT_STAT {s}"
            );
        }
        if ri < rows.len() && (rows[ri].t - t).abs() < 1e-9 {
            let r = &rows[ri];
            assert!((x - r.x).abs() <= 0.0051 && (y - r.y).abs() <= 0.0051, "t={t}: pos");
            assert_eq!(hdg.round(), r.hdg, "t={t}: heading");
            assert_eq!(crs, r.crs, "t={t}: course");
            assert!((spd - r.spd).abs() < 1e-9, "t={t}: speed {spd}");
            match r.index {
                Some(i) => assert_eq!(idx, vec![&Value::Num(i)], "t={t}: WPT_INDEX"),
                None => assert!(idx.is_empty(), "t={t}: unexpected WPT_INDEX {idx:?}"),
            }
            ri += 1;
        } else {
            assert!(idx.is_empty(), "t={t}: unexpected WPT_INDEX {idx:?}");
        }
        let (nx, ny) = project_point(crs, spd * 0.25, x, y);
        x = nx;
        y = ny;
        hdg = crs;
    }
    assert_eq!(ri, rows.len(), "all rows visited");
    assert_eq!(cycled, 1, "one cycle flag");
    assert_eq!(hits, 5, "a wpt flag per reached point (5 advances)");
}

#[test]
fn points_update_replaces_the_route_and_completion_posts_endflag() {
    let text = "
Behavior = BHV_Waypoint
{
  name    = rnd
  speed   = 2
  capture_radius = 3
  slip_radius = 5
  points  = 0,100
  endflag = DONE = true
  updates = WPT_UPDATE
}
";
    let mut helm = helm(text);
    let mut out = helm.start(-1.0);
    let (mut x, mut y, mut hdg) = (0.0, 0.0, 0.0);
    let mut done_at = None;
    for k in 0..400 {
        let t = k as f64 * 0.25;
        helm.echo(&out, t);
        let mut mails = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", y, t),
            Mail::new("NAV_HEADING", hdg, t),
            Mail::new("NAV_SPEED", 2.0, t),
        ];
        if k == 8 {
            mails.push(Mail::new("WPT_UPDATE", "points = 30,0 # speed = 1.5", t));
        }
        helm.on_mail(&mails, t);
        out = helm.iterate(t);
        if !find(&out, "DONE").is_empty() {
            done_at = Some(t);
            break;
        }
        let rep = helm.report().clone();
        let Some(crs) = rep.decision("course") else { continue };
        let spd = rep.decision("speed").unwrap_or(0.0);
        if k > 12 {
            assert!((spd - 1.5).abs() < 1e-9, "t={t}: updated speed {spd}");
        }
        let (nx, ny) = project_point(crs, spd * 0.25, x, y);
        x = nx;
        y = ny;
        hdg = crs;
    }
    let t = done_at.expect("completed");
    assert!((x - 30.0).hypot(y) < 3.0 + 0.5, "completed near the updated point ({x},{y}) at {t}");
    assert!(y < 10.0, "never went to the original point");
}

#[test]
fn objective_matches_golden_example() {
    let text = read_golden("moos-ivp/golden/waypoint_of_example.txt");
    let dom = domain();
    // os (0,0) heading 30, track point (100,0): bearing 90, cruise 1.
    let obj = WaypointObjective { speed: 1.0, zaic_spd_speed: 1.0, course_pct: 50.0 };
    let f = zaic_objective(&dom, obj, false, 90.0, 30.0).expect("objective");
    let mut rows = 0;
    for l in text.lines().skip_while(|l| !l.starts_with("coupled")).skip(1) {
        let Some(rest) = l.trim().strip_prefix("crs=") else { break };
        let (crs, vals) = rest.split_once(':').expect("crs:");
        let crs: i32 = crs.trim().parse().expect("crs");
        let vals: Vec<f64> = vals.split_whitespace().map(|v| v.parse().expect("v")).collect();
        // Columns: speeds 0, 0.5, 1.0, 1.5, 2.0, 3.0 (recovered from the utilities).
        for (j, want) in [0, 5, 10, 15, 20, 30].iter().zip(&vals) {
            let got = f.eval(&[crs, *j]);
            assert!((got - want).abs() < 6e-3, "crs={crs} spd_ix={j}: {got} vs {want}");
        }
        rows += 1;
    }
    assert!(rows >= 7, "coupled rows: {rows}");

    // The behavior builds the same function from its buffer.
    let mut b = Waypoint::new(BehaviorCore::new(KIND, dom.clone()));
    for (p, v) in [("points", "100,0"), ("speed", "1")] {
        assert_eq!(b.set_param(p, v), Ok(true));
    }
    let mut info = InfoBuffer::new();
    info.set_now(1.0);
    for (v, d) in [("NAV_X", 0.0), ("NAV_Y", 0.0), ("NAV_HEADING", 30.0), ("NAV_SPEED", 1.0)] {
        info.set_double(v, d, 1.0);
    }
    let ledger = ContactLedger::default();
    let ctx =
        HelmContext { info: &info, iteration: 1, domain: &dom, ownship: "abe", contacts: &ledger };
    let g = b.on_run_state(&ctx).expect("function");
    assert_eq!(g.pwt(), 100.0);
    for c in [0, 90, 180, 270] {
        for s in [0, 10, 30] {
            assert_eq!(g.eval(&[c, s]), f.eval(&[c, s]), "crs {c} spd {s}");
        }
    }
}
