//! BHV_OpRegionV24 as a helm behavior against moos-ivp/golden/opregion_trace.txt: mission
//! configuration (pav90 core, save 2 m, halt 15 m, pwt 300), ownship driven straight out at
//! 45 deg, 1.2 m/s from (50,0), helm at 4 Hz. Every printed row must match: no function while
//! inside the save polygon, a recovery function of pwt 300 with argmax (course, 0.8) between
//! the save and halt polygons, then BHV_ERROR -> helm all-stop (`BehaviorError`, desired
//! heading/speed 0) 0.5 s after leaving the halt polygon, staying halted.

use std::path::Path;

use behaviors::geom::project_point;
use behaviors::helm::{BehaviorSet, Helm, HelmConfig, Mail, Posting};
use behaviors::info_buffer::Value;
use behaviors::registry::Registry;
use ivp_functions::IvPDomain;
use mission_files::bhv::BhvFile;

use mmocic_tests::read_data as read_golden;

mod helm_support;
use helm_support::values as find;

const BHV: &str = "
Behavior = BHV_OpRegionV24
{
  name      = opreg
  pwt       = 300
  core_poly = pts={60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}
  save_dist = 2
  halt_dist = 15
  breached_poly_flag = OPR_OUT = $[SECS_OUT_HALT_POLY]
  save_flag = OPR_SAVE = exited
  savex_flag = OPR_SAVEX = $[SECS_OUT_SAVE_POLY]
}
";

fn helm() -> Helm {
    let mut dom = IvPDomain::new();
    dom.add_var("course", 0.0, 359.0, 360).expect("course");
    dom.add_var("speed", 0.0, 3.0, 31).expect("speed");
    let mut cfg = HelmConfig::new(dom, "abe");
    cfg.start_engaged = true;
    let file = BhvFile::parse(BHV, Path::new("opreg.bhv")).expect("bhv parses");
    let mut reg = Registry::new();
    behaviors::bhv::opregion::register(&mut reg);
    let set = BehaviorSet::build(&[file], reg, &cfg.domain, &cfg.community).expect("set");
    Helm::new(cfg, set)
}

struct Row {
    t: f64,
    x: f64,
    y: f64,
    ok: bool,
    ipf: bool,
    pwt: f64,
    crs: f64,
    spd: f64,
}

fn rows() -> Vec<Row> {
    let text = read_golden("moos-ivp/golden/opregion_trace.txt");
    let mut out = Vec::new();
    for l in text.lines().filter(|l| l.trim_start().starts_with("t=")) {
        let field = |k: &str| -> String {
            let i = l.find(k).unwrap_or_else(|| panic!("{k} in {l}")) + k.len();
            l[i..].split_whitespace().next().unwrap_or("").to_string()
        };
        let pos = field("pos=");
        let pos = pos.trim_start_matches('(').trim_end_matches(')');
        let (x, y) = pos.split_once(',').expect("x,y");
        let am = field("argmax=");
        let am = am.trim_start_matches('(').trim_end_matches(')');
        let (c, s) = am.split_once(',').expect("crs,spd");
        out.push(Row {
            t: field("t=").parse().expect("t"),
            x: x.parse().expect("x"),
            y: y.parse().expect("y"),
            ok: field("state_ok=") == "1",
            ipf: field("ipf=") == "yes",
            pwt: field("pwt=").parse().expect("pwt"),
            crs: c.parse().expect("crs"),
            spd: s.parse().expect("spd"),
        });
    }
    out
}

#[test]
fn opregion_trace_through_the_helm() {
    let rows = rows();
    assert!(rows.len() >= 30, "trace rows");
    let mut helm = helm();
    // Start 1 s early so that the helm decides from t = 0 (helm.md §5.2 step 7).
    let mut out = helm.start(-1.0);
    let mut ri = 0;
    let mut first_fn = None;
    let mut first_halt = None;
    let mut saw_allstop_zero = false;
    let mut save_flag_posts = 0;
    for k in 0..=120 {
        let t = k as f64 * 0.25;
        let (x, y) = project_point(45.0, 1.2 * t, 50.0, 0.0);
        helm.echo(&out, t);
        let mails = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", y, t),
            Mail::new("NAV_HEADING", 45.0, t),
            Mail::new("NAV_SPEED", 1.2, t),
        ];
        helm.on_mail(&mails, t);
        out = helm.iterate(t);
        let rep = helm.report().clone();
        let errors = find(&out, "BHV_ERROR");
        let halted = rep.halted;
        assert_eq!(halted, !errors.is_empty(), "t={t}: halt iff BHV_ERROR");
        let active = rep.active.iter().find(|(n, _, _)| n == "opreg").cloned();
        if active.is_some() && first_fn.is_none() {
            first_fn = Some(t);
        }
        if halted && first_halt.is_none() {
            first_halt = Some(t);
            assert!(
                errors.iter().any(|v| v.as_str() == Some("opreg: OpRegion HaltPoly Failure")),
                "error text: {errors:?}"
            );
            let allstop: Vec<_> = find(&out, "IVPHELM_ALLSTOP");
            assert!(
                allstop.iter().any(|v| v.as_str() == Some("BehaviorError")),
                "t={t}: all-stop {allstop:?}"
            );
            assert_eq!(find(&out, "DESIRED_HEADING"), vec![&Value::Num(0.0)]);
            assert_eq!(find(&out, "DESIRED_SPEED"), vec![&Value::Num(0.0)]);
            saw_allstop_zero = true;
            assert!(!find(&out, "OPR_OUT").is_empty(), "breached_poly_flag posted");
        }
        save_flag_posts += find(&out, "OPR_SAVE").len();
        if active.is_some() {
            let savex = find(&out, "OPR_SAVEX");
            assert_eq!(savex.len(), 1, "t={t}: savex_flag each recovery iteration");
            let committed = find(&out, "COMMITTED");
            assert_eq!(committed.len(), 1, "t={t}: COMMITTED posted");
        }
        if ri < rows.len() && (rows[ri].t - t).abs() < 1e-9 {
            let r = &rows[ri];
            assert!((x - r.x).abs() <= 0.0051 && (y - r.y).abs() <= 0.0051, "t={t}: pos");
            assert_eq!(!halted, r.ok, "t={t}: state_ok");
            assert_eq!(active.is_some(), r.ipf, "t={t}: ipf");
            if let Some((_, pwt, pcs)) = &active {
                assert_eq!(*pwt, r.pwt, "t={t}: pwt");
                assert!(*pcs > 0);
                let crs = rep.decision("course").expect("course decision");
                let spd = rep.decision("speed").expect("speed decision");
                assert_eq!(crs, r.crs, "t={t}: argmax course");
                assert!((spd - r.spd).abs() < 1e-9, "t={t}: argmax speed {spd}");
                let dh = find(&out, "DESIRED_HEADING");
                assert_eq!(dh, vec![&Value::Num(r.crs)], "t={t}: DESIRED_HEADING");
            } else {
                assert!(rep.decision("course").is_none(), "t={t}: no decision");
            }
            ri += 1;
        }
    }
    assert_eq!(ri, rows.len(), "all rows visited");
    let f = first_fn.expect("recovery function");
    assert!(f > 13.0 && f <= 14.0, "first recovery function at {f}");
    let h = first_halt.expect("halt");
    assert!(h > 24.0 && h <= 25.0, "halt at {h}");
    assert!(saw_allstop_zero);
    assert_eq!(save_flag_posts, 1, "save_flag posted once on leaving the save polygon");
}

#[test]
fn dynamic_region_and_reset_via_updates() {
    let text = "
Behavior = BHV_OpRegionV24
{
  name      = opreg
  pwt       = 300
  core_poly = pts={0,0:100,0:100,100:0,100}
  save_dist = 0
  halt_dist = 10
  dynamic_region_var = RESCUE_REGION
  updates = OPR_UPDATES
}
";
    let mut dom = IvPDomain::new();
    dom.add_var("course", 0.0, 359.0, 360).expect("course");
    dom.add_var("speed", 0.0, 3.0, 31).expect("speed");
    let mut cfg = HelmConfig::new(dom, "abe");
    cfg.start_engaged = true;
    let file = BhvFile::parse(text, Path::new("o.bhv")).expect("bhv");
    let mut reg = Registry::new();
    behaviors::bhv::opregion::register(&mut reg);
    let set = BehaviorSet::build(&[file], reg, &cfg.domain, &cfg.community).expect("set");
    let mut helm = Helm::new(cfg, set);
    let mut out = helm.start(-1.0);
    let step = |helm: &mut Helm, out: &mut Vec<Posting>, t: f64, x: f64, extra: Vec<Mail>| {
        helm.echo(out, t);
        let mut mails = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", 50.0, t),
            Mail::new("NAV_HEADING", 90.0, t),
            Mail::new("NAV_SPEED", 1.0, t),
        ];
        mails.extend(extra);
        helm.on_mail(&mails, t);
        *out = helm.iterate(t);
        helm.report().clone()
    };
    // Inside for 2 s: armed, no function.
    for k in 0..8 {
        let rep = step(&mut helm, &mut out, k as f64 * 0.25, 50.0, vec![]);
        assert!(rep.active.is_empty() && !rep.halted);
    }
    // The region moves away: now 5 m outside the new core (= save) -> recovery function,
    // still inside the new halt polygon (10 m).
    let region = "pts={55,0:155,0:155,100:55,100}";
    let rep = step(&mut helm, &mut out, 2.0, 50.0, vec![Mail::new("RESCUE_REGION", region, 2.0)]);
    assert_eq!(rep.active.len(), 1, "recovery after the region moved");
    let crs = rep.decision("course").expect("course");
    assert!((45.0..=135.0).contains(&crs), "heads back east: {crs}");
    // 15 m outside the new region: halt after 0.5 s.
    let mut halted_at = None;
    for k in 0..6 {
        let t = 2.25 + k as f64 * 0.25;
        let rep = step(&mut helm, &mut out, t, 40.0, vec![]);
        if rep.halted && halted_at.is_none() {
            halted_at = Some(t);
        }
    }
    let h = halted_at.expect("halt");
    assert!((2.75..=3.0).contains(&h), "halted at {h}");
    // reset = true re-arms: outside and not armed again -> no halt, no function (never
    // inside the save polygon since the reset).
    let rep =
        step(&mut helm, &mut out, 4.0, 40.0, vec![Mail::new("OPR_UPDATES", "reset=true", 4.0)]);
    let rep2 = step(&mut helm, &mut out, 4.25, 40.0, vec![]);
    assert!(!rep2.halted, "reset clears the breach");
    assert!(rep2.active.is_empty());
    let _ = rep;
}
