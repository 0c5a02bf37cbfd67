//! BHV_Waypoint with the moos-ivp s1_alpha mission blocks (missions-moos-ivp/s1_alpha/
//! alpha.bhv): every parameter of `waypt_survey` (polygon, lead, lead_damper, lead_to_start,
//! capture_line, speed_alt/use_alt_speed, efficiency_measure, flags with macros,
//! wptflag_on_start) must be accepted, and one traversal through the helm must post the
//! documented flags and complete its cycle.

use std::path::Path;

use behaviors::helm::{BehaviorSet, Helm, HelmConfig, Mail, Posting};
use behaviors::info_buffer::Value;
use behaviors::registry::Registry;
use ivp_functions::IvPDomain;
use mission_files::bhv::BhvFile;

use mmocic_tests::read_data;

mod helm_support;
use helm_support::values as find;

/// The text of every `Behavior = <kind>` block of `text` (up to its closing brace).
fn blocks(text: &str, kind: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur: Option<String> = None;
    for line in text.lines() {
        let t = line.trim();
        if let Some(c) = cur.as_mut() {
            c.push_str(line);
            c.push('\n');
            if t == "}" {
                out.push(cur.take().unwrap_or_default());
            }
            continue;
        }
        let compact: String = t.chars().filter(|c| !c.is_whitespace()).collect();
        if compact.eq_ignore_ascii_case(&format!("Behavior={kind}")) {
            cur = Some(format!("{line}\n"));
        }
    }
    out
}

#[test]
fn alpha_survey_block_runs_through_the_helm() {
    let text = read_data("missions-moos-ivp/s1_alpha/alpha.bhv");
    let wpts = blocks(&text, "BHV_Waypoint");
    assert_eq!(wpts.len(), 2, "two waypoint blocks in alpha.bhv");
    let survey = wpts.iter().find(|b| b.contains("waypt_survey")).expect("survey block");
    let bhv = format!("initialize DEPLOY = true\ninitialize RETURN = false\n{survey}");
    let mut dom = IvPDomain::new();
    dom.add_var("course", 0.0, 359.0, 360).expect("course");
    dom.add_var("speed", 0.0, 4.0, 41).expect("speed");
    let mut cfg = HelmConfig::new(dom, "abe");
    cfg.start_engaged = true;
    let file = BhvFile::parse(&bhv, Path::new("alpha.bhv")).expect("bhv parses");
    let mut reg = Registry::new();
    behaviors::bhv::waypoint::register(&mut reg);
    let set = match BehaviorSet::build(&[file], reg, &cfg.domain, &cfg.community) {
        Ok(s) => s,
        Err(e) => panic!("alpha waypt_survey refused: {e}"),
    };
    let mut helm = Helm::new(cfg, set);
    let mut out = helm.start(-1.0);
    let (mut x, mut y, mut hdg) = (0.0, -20.0, 180.0);
    let mut all: Vec<Posting> = Vec::new();
    let mut speeds = Vec::new();
    for k in 0..(4 * 600) {
        let t = k as f64 * 0.25;
        helm.echo(&out, t);
        let mails = vec![
            Mail::new("NAV_X", x, t),
            Mail::new("NAV_Y", y, t),
            Mail::new("NAV_HEADING", hdg, t),
            Mail::new("NAV_SPEED", 1.2, t),
        ];
        helm.on_mail(&mails, t);
        out = helm.iterate(t);
        all.extend(out.iter().cloned());
        if !find(&out, "CINFO").is_empty() {
            break;
        }
        let rep = helm.report().clone();
        let (Some(c), Some(s)) = (rep.decision("course"), rep.decision("speed")) else {
            continue;
        };
        speeds.push(s);
        let (nx, ny) = behaviors::geom::project_point(c, s * 0.25, x, y);
        x = nx;
        y = ny;
        hdg = c;
    }
    // configflag with the behavior macro $[SPEED] (posted as a number: a solo macro).
    assert_eq!(find(&all, "CRUISE_SPD").first(), Some(&&Value::Num(3.0)));
    // activeflags with the common macros.
    let info: Vec<&str> = find(&all, "INFO").iter().filter_map(|v| v.as_str()).collect();
    assert!(info.contains(&"abe") && info.contains(&"waypt_survey"), "INFO {info:?}");
    assert!(info.contains(&"BHV_Waypoint"), "INFO {info:?}");
    // use_alt_speed: the alternate speed 1.2 is the speed summit.
    assert!(speeds.iter().all(|s| (*s - 1.2).abs() < 1e-9), "speeds {:?}", &speeds[..3]);
    // wptflag_on_start: the flags are posted on the first run iteration.
    let test_flags: Vec<&str> = find(&all, "TEST").iter().filter_map(|v| v.as_str()).collect();
    assert_eq!(test_flags.first(), Some(&"0,-20"), "wpt flag at the start position");
    assert!(test_flags.len() >= 6, "a wpt flag per point: {test_flags:?}");
    let next: Vec<&str> = find(&all, "NEXT").iter().filter_map(|v| v.as_str()).collect();
    assert!(next.contains(&"60,-160"), "NEXT macros: {next:?}");
    // The cycle completed (repeat 0 but perpetual): CINFO and the WPT_STAT cycle message.
    let cinfo = find(&all, "CINFO");
    assert_eq!(cinfo.len(), 1);
    let stat: Vec<&str> = find(&all, "WPT_STAT").iter().filter_map(|v| v.as_str()).collect();
    assert!(stat.contains(&"behavior-name=waypt_survey,completed"), "{:?}", stat.last());
    // endflags with the behavior and common macros.
    let summary: Vec<&str> = find(&all, "SUMMARY").iter().filter_map(|v| v.as_str()).collect();
    assert_eq!(summary.len(), 1);
    assert!(summary[0].starts_with("speed=3,time="), "{}", summary[0]);
    // efficiency_measure = all: leg summaries.
    assert!(!find(&all, "WPT_EFF_SUMM_LEG").is_empty());
    assert!(!find(&all, "WPT_ODO").is_empty());
}

#[test]
fn alpha_return_block_is_accepted() {
    let text = read_data("missions-moos-ivp/s1_alpha/alpha.bhv");
    let ret = blocks(&text, "BHV_Waypoint")
        .into_iter()
        .find(|b| b.contains("waypt_return"))
        .expect("return block");
    let mut dom = IvPDomain::new();
    dom.add_var("course", 0.0, 359.0, 360).expect("course");
    dom.add_var("speed", 0.0, 4.0, 41).expect("speed");
    let file = BhvFile::parse(&ret, Path::new("alpha.bhv")).expect("parses");
    let mut reg = Registry::new();
    behaviors::bhv::waypoint::register(&mut reg);
    if let Err(e) = BehaviorSet::build(&[file], reg, &dom, "abe") {
        panic!("waypt_return refused: {e}");
    }
}
