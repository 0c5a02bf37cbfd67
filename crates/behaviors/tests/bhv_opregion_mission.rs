//! The authors' mission blocks (moos-ivp-learn missions/alpha_learn/meta_vehicle.bhv) of
//! BHV_OpRegionV24 (`opreg`) and BHV_StationKeep (`station-keep`) build with our behaviors
//! (every parameter accepted) and behave: the op region posts its polygons and a recovery
//! function once outside the save polygon; RESCUE_REGION replaces the core.

use std::path::Path;

use behaviors::helm::{BehaviorSet, Helm, HelmConfig, Mail};
use behaviors::registry::Registry;
use ivp_functions::IvPDomain;
use mission_files::bhv::BhvFile;

use mmocic_tests::read_data;

mod helm_support;
use helm_support::values as find;

/// The text of the `Behavior = <kind>` block of `text` named `name`.
fn block(text: &str, kind: &str, name: &str) -> String {
    let mut cur: Option<String> = None;
    for line in text.lines() {
        let t = line.trim();
        if let Some(c) = cur.as_mut() {
            c.push_str(line);
            c.push('\n');
            if t == "}" {
                let b = cur.take().unwrap_or_default();
                if b.lines().any(|l| {
                    let l: String = l.chars().filter(|c| !c.is_whitespace()).collect();
                    l == format!("name={name}")
                }) {
                    return b;
                }
            }
            continue;
        }
        let compact: String = t.chars().filter(|c| !c.is_whitespace()).collect();
        if compact.eq_ignore_ascii_case(&format!("Behavior={kind}")) {
            cur = Some(format!("{line}\n"));
        }
    }
    panic!("no {kind} block named {name}");
}

fn domain() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").expect("domain")
}

fn registry() -> Registry {
    let mut reg = Registry::new();
    behaviors::bhv::opregion::register(&mut reg);
    behaviors::bhv::stationkeep::register(&mut reg);
    reg
}

#[test]
fn mission_opreg_block() {
    let text = read_data("moos-ivp-learn/missions/alpha_learn/meta_vehicle.bhv");
    let opreg = block(&text, "BHV_OpRegionV24", "opreg");
    let bhv = format!("initialize MODE = ACTIVE\ninitialize RETURN = false\n{opreg}");
    let mut cfg = HelmConfig::new(domain(), "abe");
    cfg.start_engaged = true;
    let file = BhvFile::parse(&bhv, Path::new("meta_vehicle.bhv")).expect("parses");
    let set = match BehaviorSet::build(&[file], registry(), &cfg.domain, &cfg.community) {
        Ok(s) => s,
        Err(e) => panic!("opreg refused: {e}"),
    };
    let mut helm = Helm::new(cfg, set);
    let mut out = helm.start(-1.0);
    let mut all = Vec::new();
    let mut first_fn = None;
    for k in 0..80 {
        let t = k as f64 * 0.25;
        // Straight north-east out of pav90 from (50,0).
        let (x, y) = behaviors::geom::project_point(45.0, 1.2 * t, 50.0, 0.0);
        helm.echo(&out, t);
        let mut mails = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", y, t),
            Mail::new("NAV_HEADING", 45.0, t),
            Mail::new("NAV_SPEED", 1.2, t),
        ];
        if k == 4 {
            // The swim file's region (same polygon, as the trainer posts it).
            mails.push(Mail::new(
                "RESCUE_REGION",
                "pts={60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}",
                t,
            ));
        }
        helm.on_mail(&mails, t);
        out = helm.iterate(t);
        all.extend(out.iter().cloned());
        let rep = helm.report().clone();
        if !rep.active.is_empty() && first_fn.is_none() {
            first_fn = Some(t);
            assert_eq!(rep.active[0].1, 300.0, "mission pwt");
        }
    }
    let f = first_fn.expect("recovery function");
    assert!(f > 13.0 && f <= 14.0, "leaves the save polygon at {f}");
    let polys: Vec<&str> = find(&all, "VIEW_POLYGON").iter().filter_map(|v| v.as_str()).collect();
    assert!(polys.iter().any(|p| p.contains("label=opreg_save_abe")), "save polygon posted");
    assert!(polys.iter().any(|p| p.contains("label=opreg_halt_abe")), "halt polygon posted");
}

#[test]
fn mission_station_keep_block() {
    let text = read_data("moos-ivp-learn/missions/alpha_learn/meta_vehicle.bhv");
    let sk = block(&text, "BHV_StationKeep", "station-keep");
    let bhv = format!("initialize MODE = STATION-KEEPING\n{sk}");
    let mut cfg = HelmConfig::new(domain(), "abe");
    cfg.start_engaged = true;
    let file = BhvFile::parse(&bhv, Path::new("meta_vehicle.bhv")).expect("parses");
    let set = match BehaviorSet::build(&[file], registry(), &cfg.domain, &cfg.community) {
        Ok(s) => s,
        Err(e) => panic!("station-keep refused: {e}"),
    };
    let mut helm = Helm::new(cfg, set);
    let mut out = helm.start(-1.0);
    let mut settings = Vec::new();
    let mut last = None;
    for k in 0..80 {
        let t = k as f64 * 0.25;
        // Drifts east at 1 m/s: the station is set during the 7 s swing time, then fixed.
        let x = t;
        helm.echo(&out, t);
        let mails = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", 0.0, t),
            Mail::new("NAV_HEADING", 90.0, t),
            Mail::new("NAV_SPEED", 1.0, t),
        ];
        helm.on_mail(&mails, t);
        out = helm.iterate(t);
        for v in find(&out, "BHV_SETTINGS") {
            settings.push(v.clone());
        }
        last = Some((t, find(&out, "DIST_TO_STATION").first().and_then(|v| v.as_f64())));
    }
    let (t, d) = last.expect("iterations");
    // Station fixed at x = 7 (end of the swing time): distance = t - 7.
    let d = d.expect("DIST_TO_STATION posted on change");
    assert!((d - (t - 7.0)).abs() < 1e-9, "dist {d} at t={t}");
    let rep = helm.report().clone();
    assert_eq!(rep.decision("course"), Some(270.0), "back west to the station");
    assert_eq!(rep.decision("speed"), Some(1.3), "transit speed beyond the outer radius");
    assert!(settings.iter().any(|v| v
        .as_str()
        .is_some_and(|s| s.contains("name=station-keep") && s.contains("inner_radius=5.0"))));
}
