//! Helm state machine (helm.md §3-§5): PARK/DRIVE, manual override, allow_park,
//! park_on_allstop, all-stop reasons and grace, nav hold, the 1 s start delay, helm_prefix,
//! configuration (reverse domain order, MALCONFIG).

mod helm_support;

use std::path::Path;

use behaviors::helm::{HelmConfig, HelmStatus};
use behaviors::info_buffer::Value;
use helm_support::*;
use mission_files::moos::MoosFile;

const ONE_NN: &str = "
initialize DEPLOY = false
Behavior = BHV_Neural_Network
{
  name = nn
  pwt = 100
  condition = DEPLOY = true
  test_error_var = FAIL
}
";

fn engaged() -> HelmConfig {
    let mut c = config();
    c.start_engaged = true;
    c
}

#[test]
fn nav_hold_and_one_second_delay() {
    let mut helm = helm_from(ONE_NN, engaged());
    helm.start(10.0);
    // No NAV_*: only the state is posted, no iteration happens.
    let out = tick(&mut helm, vec![mail("DEPLOY", "true", 10.5)], 10.5);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("DRIVE"));
    assert!(!has(&out, "IVPHELM_ITER"));
    assert!(!has(&out, "IVPHELM_ALLSTOP"));
    // NAV known but less than 1 s since start: still no decision.
    let out = tick(&mut helm, nav(10.9), 10.9);
    assert!(!has(&out, "IVPHELM_ITER"));
    assert!(!has(&out, "DESIRED_HEADING"));
    assert_eq!(helm.iteration(), 0);
    let out = tick(&mut helm, vec![], 11.0);
    assert_eq!(last_f64(&out, "IVPHELM_ITER"), Some(1.0));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(90.0));
    assert_eq!(last_f64(&out, "DESIRED_SPEED"), Some(1.5));
}

#[test]
fn nav_depth_required_with_depth_domain() {
    let mut cfg = engaged();
    cfg.domain.add_var("depth", 0.0, 100.0, 101).expect("depth");
    cfg.optional_vars.push("depth".into());
    let mut helm = helm_from(ONE_NN, cfg);
    helm.start(0.0);
    let out = tick(&mut helm, nav(2.0), 2.0);
    assert!(!has(&out, "IVPHELM_ITER"), "NAV_DEPTH is required with a depth variable");
    let out = tick(&mut helm, vec![mail("NAV_DEPTH", 0.0, 2.5), mail("DEPLOY", "true", 2.5)], 2.5);
    assert!(has(&out, "IVPHELM_ITER"));
    // depth is optional: no decision for it is fine.
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("clear"));
    assert!(!has(&out, "DESIRED_DEPTH"));
}

#[test]
fn manual_override_and_allow_park() {
    let mut helm = helm_from(ONE_NN, config());
    helm.start(0.0);
    let out = tick(&mut helm, nav(0.5), 0.5);
    assert_eq!(helm.status(), HelmStatus::Park);
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("ManualOverride"));
    assert_eq!(values(&out, "DESIRED_HEADING"), [&Value::Num(0.0)]);
    // Override zeros are posted without helm_prefix, once.
    let out = tick(&mut helm, vec![], 2.0);
    assert!(!has(&out, "IVPHELM_ALLSTOP") && !has(&out, "DESIRED_HEADING"));
    // The legacy spelling works too.
    let m = vec![mail("MOOS_MANUAL_OVERIDE", "FALSE", 2.25), mail("DEPLOY", "true", 2.25)];
    let out = tick(&mut helm, m, 2.25);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("DRIVE"));
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("clear"));
    assert_eq!(helm.info().string("MOOS_MANUAL_OVERIDE"), Some("FALSE"));
    let out = tick(&mut helm, vec![mail("MOOS_MANUAL_OVERRIDE", "true", 2.5)], 2.5);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("PARK"));
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("ManualOverride"));

    // allow_park = false: the override cannot take control away.
    let mut cfg = engaged();
    cfg.allow_park = false;
    let mut helm = helm_from(ONE_NN, cfg);
    helm.start(0.0);
    tick(&mut helm, nav(1.0), 1.0);
    let out = tick(&mut helm, vec![mail("MOOS_MANUAL_OVERRIDE", "true", 1.5)], 1.5);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("DRIVE"));

    // other_override_var behaves like MOOS_MANUAL_OVERRIDE.
    let mut cfg = config();
    cfg.other_override_var = Some("MY_OVERRIDE".into());
    let mut helm = helm_from(ONE_NN, cfg);
    helm.start(0.0);
    let out = tick(&mut helm, vec![mail("MY_OVERRIDE", "false", 1.5)], 1.5);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("DRIVE"));
    assert!(helm.registrations().any(|r| r == "MY_OVERRIDE"));
}

#[test]
fn nothing_to_do_grace_then_zeros_and_park_on_allstop() {
    let mut cfg = engaged();
    cfg.park_on_allstop = true;
    let mut helm = helm_from(ONE_NN, cfg);
    helm.start(0.0);
    let out = tick(&mut helm, nav(1.0), 1.0);
    // DEPLOY=false: no function. First empty iteration: all-stop message, no zeros.
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("NothingToDo"));
    assert!(!has(&out, "DESIRED_HEADING"));
    // park_on_allstop: control is lost after any non-clear all-stop.
    assert!(!helm.has_control());
    let out = tick(&mut helm, vec![], 1.25);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("PARK"));
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("ManualOverride"));
    assert_eq!(values(&out, "DESIRED_SPEED"), [&Value::Num(0.0)]);

    // Without park_on_allstop: NothingToDo, then NothingToDo + zeros, then silence; when a
    // function returns: clear once, decisions every iteration.
    let mut helm = helm_from(ONE_NN, engaged());
    helm.start(0.0);
    let a = tick(&mut helm, nav(1.0), 1.0);
    let b = tick(&mut helm, vec![], 1.25);
    let c = tick(&mut helm, vec![], 1.5);
    assert_eq!(strs(&a, "IVPHELM_ALLSTOP"), ["NothingToDo"]);
    assert!(!has(&a, "DESIRED_HEADING"));
    assert_eq!(strs(&b, "IVPHELM_ALLSTOP"), ["NothingToDo"]);
    assert_eq!(values(&b, "DESIRED_HEADING"), [&Value::Num(0.0)]);
    assert_eq!(values(&b, "DESIRED_SPEED"), [&Value::Num(0.0)]);
    assert!(!has(&c, "IVPHELM_ALLSTOP") && !has(&c, "DESIRED_HEADING"));
    let d = tick(&mut helm, vec![mail("DEPLOY", "true", 1.75)], 1.75);
    let e = tick(&mut helm, vec![], 2.0);
    assert_eq!(strs(&d, "IVPHELM_ALLSTOP"), ["clear"]);
    assert!(!has(&e, "IVPHELM_ALLSTOP"));
    assert_eq!(last_f64(&e, "DESIRED_HEADING"), Some(90.0));
    // Back to nothing: the grace applies again (the count restarted after clear).
    let f = tick(&mut helm, vec![mail("DEPLOY", "false", 2.25)], 2.25);
    assert_eq!(strs(&f, "IVPHELM_ALLSTOP"), ["NothingToDo"]);
    assert!(!has(&f, "DESIRED_HEADING"));
}

#[test]
fn behavior_error_halts_the_decision() {
    let text = "
Behavior = BHV_Neural_Network
{
  name = aa_first
  test_error_var = FAIL
}
Behavior = BHV_Waypoint
{
  name = later
}
";
    let mut helm = helm_from(text, engaged());
    helm.start(0.0);
    let out = tick(&mut helm, nav(1.0), 1.0);
    assert_eq!(strs(&out, "IVPHELM_ALLSTOP"), ["clear"]);
    let out = tick(&mut helm, vec![mail("FAIL", "true", 1.25)], 1.25);
    assert_eq!(strs(&out, "BHV_ERROR"), ["aa_first: test error"]);
    assert_eq!(strs(&out, "IVPHELM_ALLSTOP"), ["BehaviorError"]);
    // BehaviorError has no grace: zeros at once.
    assert_eq!(values(&out, "DESIRED_HEADING"), [&Value::Num(0.0)]);
    assert!(helm.report().halted);
    assert_eq!(helm.report().halt_msg, "BHV_ERROR: aa_first: test error");
    // The remaining behavior did not run this iteration (no BHV_STATUS, no BHV_IPF).
    assert!(!out.iter().any(|p| p.aux.ends_with(":later")));
    assert!(!out.iter().any(|p| p.var == "BHV_IPF" && p.aux == "later"));
}

#[test]
fn missing_decision_variables() {
    // A course-only function: speed has no decision.
    let text = "
Behavior = BHV_StationKeep
{
  name = crs
}
";
    let mut reg = behaviors::registry::Registry::new();
    reg.register("BHV_StationKeep", |c| {
        Box::new(TestBhv::new(c, Output::Constant { vars: vec!["course"], value: 50.0 }))
    });
    let cfg = engaged();
    let files = vec![bhv(text, "t.bhv")];
    let set =
        behaviors::helm::BehaviorSet::build(&files, reg.clone(), &cfg.domain, "abe").expect("set");
    let mut helm = behaviors::helm::Helm::new(cfg, set);
    helm.start(0.0);
    let a = tick(&mut helm, nav(1.0), 1.0);
    assert_eq!(strs(&a, "IVPHELM_ALLSTOP"), ["MissingDecVars:speed"]);
    assert_eq!(strs(&a, "BHV_ERROR"), ["MissingDecVars:speed"]);
    assert!(!has(&a, "DESIRED_HEADING"), "grace on the first incomplete decision");
    let b = tick(&mut helm, vec![], 1.25);
    assert_eq!(values(&b, "DESIRED_HEADING"), [&Value::Num(0.0)]);

    // With speed optional the decision is complete; a degree-0 plateau resolves to the
    // integer midpoint of its piece (ivp.md §3.2): 0 + 359/2 = 179.
    let mut cfg = engaged();
    cfg.optional_vars.push("speed".into());
    cfg.helm_prefix = "X_".into();
    let set = behaviors::helm::BehaviorSet::build(&files, reg, &cfg.domain, "abe").expect("set");
    let mut helm = behaviors::helm::Helm::new(cfg, set);
    helm.start(0.0);
    let a = tick(&mut helm, nav(1.0), 1.0);
    assert_eq!(strs(&a, "IVPHELM_ALLSTOP"), ["clear"]);
    assert_eq!(last_f64(&a, "X_DESIRED_HEADING"), Some(179.0));
    assert!(!has(&a, "X_DESIRED_SPEED") && !has(&a, "DESIRED_HEADING"));
    let summary = one_str(&a, "IVPHELM_SUMMARY").unwrap_or("");
    assert!(summary.contains("var=course:179,var=speed:varbalk"), "{summary}");
}

#[test]
fn goals_mandatory_no_goal_behavior() {
    let text = "
Behavior = BHV_AvdColregsV22
{
  name = avoid
  pwt = 350
}
Behavior = BHV_Neural_Network
{
  name = nn
  condition = DEPLOY = true
}
";
    let mut cfg = engaged();
    cfg.goals_mandatory = true;
    let mut helm = helm_from(text, cfg);
    helm.start(0.0);
    let a = tick(&mut helm, nav(1.0), 1.0);
    assert_eq!(strs(&a, "IVPHELM_ALLSTOP"), ["NoGoalBehavior"]);
    assert!(!has(&a, "DESIRED_HEADING"));
    let b = tick(&mut helm, vec![], 1.25);
    assert_eq!(strs(&b, "IVPHELM_ALLSTOP"), ["NoGoalBehavior"]);
    assert_eq!(values(&b, "DESIRED_HEADING"), [&Value::Num(0.0)]);
    let c = tick(&mut helm, vec![mail("DEPLOY", "true", 1.5)], 1.5);
    assert_eq!(strs(&c, "IVPHELM_ALLSTOP"), ["clear"]);
    // Both functions: the heavier constraint wins (course 180 / speed 2).
    assert_eq!(last_f64(&c, "DESIRED_HEADING"), Some(180.0));
}

#[test]
fn config_from_moos_reverses_domain_and_flags_malconfig() {
    let path = data_dir().join("missions-moos-ivp/s1_alpha/alpha.moos");
    let moos = match MoosFile::read(&path) {
        Ok(m) => m,
        Err(e) => panic!("cannot read {}: {e}", path.display()),
    };
    let cfg = HelmConfig::from_moos(&moos, "pHelmIvP");
    assert!(cfg.warnings.is_empty(), "{:?}", cfg.warnings);
    assert_eq!(cfg.domain.to_moos_string(), "speed,0,4,41:course,0,359,360");
    assert_eq!(cfg.behavior_files, ["alpha.bhv"]);
    assert_eq!(cfg.community, "alpha");

    let text = "ServerHost = localhost\nCommunity = abe\nLatOrigin = 43.8\nLongOrigin = -70.3\n\
ProcessConfig = pHelmIvP\n{\n  AppTick = 4\n  behaviors = a.bhv\n  domain = course:0:359:360\n  \
domain = speed:0:3:delta=0.1\n  allow_disengaged = true\n  goals_mandatory = true\n}\n";
    let moos = MoosFile::parse(text, Path::new("t.moos")).expect("moos parses");
    let cfg = HelmConfig::from_moos(&moos, "pHelmIvP");
    assert_eq!(cfg.domain.to_moos_string(), "speed,0,3,31:course,0,359,360");
    assert!(cfg.goals_mandatory);
    assert_eq!(cfg.warnings.len(), 1, "{:?}", cfg.warnings);
    let w = cfg.warnings[0].to_string();
    assert!(w.contains("t.moos:11:") && w.contains("allow_disengaged"), "{w}");
    // MALCONFIG: the helm never drives.
    let mut helm = helm_from(ONE_NN, HelmConfig { start_engaged: true, ..cfg });
    let out = helm.start(0.0);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("MALCONFIG"));
    let out = tick(&mut helm, nav(2.0), 2.0);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("MALCONFIG"));
    assert!(!has(&out, "DESIRED_HEADING") && !has(&out, "IVPHELM_ITER"));

    let no_origin =
        "Community = abe\nProcessConfig = pHelmIvP\n{\n  domain = course:0:359:360\n}\n";
    let moos = MoosFile::parse(no_origin, Path::new("o.moos")).expect("moos parses");
    let cfg = HelmConfig::from_moos(&moos, "pHelmIvP");
    assert_eq!(cfg.warnings.len(), 2, "missing LatOrigin and LongOrigin: {:?}", cfg.warnings);
}

#[test]
fn skewed_mail_is_dropped() {
    let mut helm = helm_from(ONE_NN, engaged());
    helm.start(100.0);
    let mut m = nav(101.0);
    m.push(mail("DEPLOY", "true", 30.0));
    let out = tick(&mut helm, m, 101.0);
    assert!(strs(&out, "IVPHELM_SKEW").iter().any(|s| s.starts_with("var=DEPLOY,")));
    assert_eq!(helm.info().string("DEPLOY"), Some("false"));
    let mut cfg = engaged();
    cfg.ok_skew = None;
    let mut helm = helm_from(ONE_NN, cfg);
    helm.start(100.0);
    helm.on_mail(&[mail("DEPLOY", "true", 30.0)], 101.0);
    assert_eq!(helm.info().string("DEPLOY"), Some("true"));
}
