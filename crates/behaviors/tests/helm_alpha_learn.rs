//! The modes of moos-ivp-learn's `alpha_learn/meta_vehicle.bhv` (after nsplug) driven through
//! the helm with test behaviors: the mode transitions and flags of helm.md §11.5 / §16.

mod helm_support;

use behaviors::helm::{Helm, Posting};
use behaviors::info_buffer::Value;
use helm_support::*;
use mission_files::nsplug::Nsplug;

/// The rescue-vehicle .bhv as the launch script expands it for vehicle `abe` with the
/// neural-network policy (weights 100 / 350).
fn alpha_learn_bhv() -> String {
    let path = data_dir().join("moos-ivp-learn/missions/alpha_learn/meta_vehicle.bhv");
    assert!(path.is_file(), "missing fixture {}", path.display());
    let mut n = Nsplug::new();
    for (k, v) in [
        ("VNAME", "abe"),
        ("VROLE", "rescue"),
        ("PRIMARY_BEHAVIOR", "NeuralNetwork"),
        ("PRIMARY_BEHAVIOR_WEIGHT", "100"),
        ("COLREGS_WEIGHT", "350"),
        ("NEURAL_NETWORK_CONFIG", "neural_network_abe1.csv"),
        ("SWIMMER_SECTORS", "8"),
        ("VEHICLE_SECTORS", "8"),
        ("START_POS", "0,0"),
    ] {
        n.define(k, Some(v));
    }
    match n.expand_file(&path) {
        Ok(e) => e.to_text(),
        Err(e) => panic!("nsplug failed on {}: {e}", path.display()),
    }
}

fn mission_helm() -> Helm {
    let mut cfg = config();
    cfg.goals_mandatory = true;
    cfg.hold_on_apps = vec!["pContactMgrV20".to_string()];
    helm_from(&alpha_learn_bhv(), cfg)
}

fn modes(p: &[Posting]) -> Vec<(&str, &str)> {
    p.iter()
        .filter(|x| x.aux == "HELM_MODE")
        .map(|x| (x.var.as_str(), x.value.as_str().unwrap_or("?")))
        .collect()
}

#[test]
fn startup_postings() {
    let mut helm = mission_helm();
    let names = helm.behaviors().names();
    assert_eq!(names, ["neural_network_bhv1", "station-keep", "waypt_return", "opreg"]);
    let out = helm.start(100.0);
    assert_eq!(
        one_str(&out, "IVPHELM_MODESET"),
        Some(
            "MODE#---,ACTIVE#---,INACTIVE#ACTIVE,STATION-KEEPING#ACTIVE,SURVEYING#ACTIVE,RETURNING"
        )
    );
    assert_eq!(one_str(&out, "IVPHELM_DOMAIN"), Some("course,0,359,360:speed,0,3,31"));
    let inits: Vec<(&str, String)> = out
        .iter()
        .filter(|p| p.aux == "HELM_VAR_INIT")
        .map(|p| (p.var.as_str(), p.value.to_string()))
        .collect();
    assert_eq!(
        inits,
        [
            ("DEPLOY", "false".to_string()),
            ("RETURN", "false".into()),
            ("SURVEY", "false".into()),
            ("AVOID", "true".into()),
            ("SURVEY", "true".into()),
            ("STATION_KEEP", "false".into())
        ]
    );
    // The spawn template ran its helm-start hook, but hold_on_app delays the posting.
    assert!(!has(&out, "BCM_ALERT_REQUEST"));
    let regs: Vec<&str> = helm.registrations().collect();
    for v in [
        "CONTACT_INFO",
        "DEPLOY",
        "RETURN",
        "MODE",
        "SURVEY_UPDATE",
        "RETURN_UPDATE",
        "NAV_X",
        "IVPHELM_STATE",
    ] {
        assert!(regs.contains(&v), "{v} not registered: {regs:?}");
    }
    for v in [0.0, 0.0, 0.0, 0.0] {
        assert_eq!(values(&out, "IVPHELM_BHV_ACTIVE_CNT"), [&Value::Double(v)]);
    }
}

#[test]
fn mode_transitions_and_flags() {
    let mut helm = mission_helm();
    helm.start(100.0);
    // Before DB_CLIENTS lists the contact manager: no helm-start postings.
    let mut m = nav(100.5);
    let out = tick(&mut helm, m.clone(), 100.5);
    assert!(!has(&out, "BCM_ALERT_REQUEST"));
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("PARK"));
    // PARK: all-stop ManualOverride with immediate zeros, even in the first second.
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("ManualOverride"));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(0.0));
    assert_eq!(last_f64(&out, "DESIRED_SPEED"), Some(0.0));

    m = vec![mail("DB_CLIENTS", "pContactMgrV20,pHelmIvP,pNodeReporter", 100.75)];
    let out = tick(&mut helm, m, 100.75);
    let req: Vec<&Posting> = out.iter().filter(|p| p.var == "BCM_ALERT_REQUEST").collect();
    assert_eq!(req.len(), 1);
    assert_eq!(req[0].aux, "HELM_STARTUP_MSG");
    assert!(req[0].value.as_str().unwrap_or("").starts_with("id=avdcol_,"), "{:?}", req[0]);
    assert!(!has(&out, "IVPHELM_ALLSTOP"), "ManualOverride is posted once per change");

    // Deploy: DRIVE, MODE=ACTIVE:SURVEYING, the NN behavior runs.
    let m = vec![mail("MOOS_MANUAL_OVERRIDE", "false", 101.25), mail("DEPLOY", "true", 101.25)];
    let out = tick(&mut helm, m, 101.25);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("DRIVE"));
    assert_eq!(modes(&out), [("MODE", "ACTIVE:SURVEYING")]);
    assert_eq!(one_str(&out, "IVPHELM_BHV_ACTIVE"), Some("neural_network_bhv1"));
    assert_eq!(one_str(&out, "IVPHELM_BHV_RUNNING"), Some("opreg"));
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("clear"));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(90.0));
    assert_eq!(last_f64(&out, "DESIRED_SPEED"), Some(1.5));
    assert_eq!(last_f64(&out, "IVPHELM_IPF_CNT"), Some(1.0));
    let ipf: Vec<&Posting> = out.iter().filter(|p| p.var == "BHV_IPF").collect();
    assert!(!ipf.is_empty() && ipf.iter().all(|p| p.aux == "neural_network_bhv1"));
    assert!(ipf[0].value.as_str().unwrap_or("").starts_with("P,neural_network_bhv1^1,"));
    let status = strs(&out, "BHV_STATUS");
    let pcs = peak_fn(&domain(), 90.0, 1.5).map(|f| f.pdmap().len()).unwrap_or(0);
    let expect =
        format!("name=neural_network_bhv1,pwt=100.00000,pcs={pcs},state=active,updates=0/0");
    assert!(status.contains(&expect.as_str()), "{status:?}");
    assert!(
        status.contains(&"name=station-keep,pc=MODE==STATION-KEEPING,state=idle,updates=n/a"),
        "{status:?}"
    );
    assert!(status.contains(&"name=opreg,state=running,updates=0/0"), "{status:?}");
    assert!(
        status.contains(&"name=waypt_return,pc=MODE==RETURNING,state=idle,updates=0/0"),
        "{status:?}"
    );

    // Same situation: the mode is not re-posted, BHV_STATUS is de-duplicated, decisions are
    // posted every iteration.
    let out = tick(&mut helm, vec![], 101.5);
    assert!(modes(&out).is_empty());
    assert!(strs(&out, "BHV_STATUS").is_empty(), "{:?}", strs(&out, "BHV_STATUS"));
    assert!(!has(&out, "IVPHELM_ALLSTOP"));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(90.0));

    // RETURN=true: ACTIVE:RETURNING, the return waypoint takes over; arm its test completion.
    let m = vec![
        mail("RETURN", "true", 101.75),
        mail("RETURN_UPDATE", "test_complete_var=ARRIVED", 101.75),
    ];
    let out = tick(&mut helm, m, 101.75);
    assert_eq!(modes(&out), [("MODE", "ACTIVE:RETURNING")]);
    assert_eq!(one_str(&out, "IVPHELM_BHV_ACTIVE"), Some("waypt_return"));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(270.0));
    assert_eq!(last_f64(&out, "DESIRED_SPEED"), Some(1.0));
    let upd = strs(&out, "IVPHELM_UPDATE_RESULT");
    assert_eq!(upd.len(), 1);
    assert!(upd[0].starts_with("bhv=waypt_return,var=RETURN_UPDATE,time="), "{upd:?}");
    assert!(upd[0].ends_with(",result=success,val=test_complete_var=ARRIVED"), "{upd:?}");

    // Arrival: the waypoint completes (perpetual: it stays), endflags posted with the
    // behavior's aux; no function this iteration -> NothingToDo, grace (no zeros yet).
    let out = tick(&mut helm, vec![mail("ARRIVED", "true", 102.0)], 102.0);
    let ends: Vec<(&str, String, &str)> = out
        .iter()
        .filter(|p| p.var == "RETURN" || p.var == "STATION_KEEP")
        .map(|p| (p.var.as_str(), p.value.to_string(), p.aux.as_str()))
        .collect();
    assert_eq!(
        ends,
        [
            ("RETURN", "false".to_string(), "4:waypt_return"),
            ("STATION_KEEP", "true".into(), "4:waypt_return")
        ]
    );
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("NothingToDo"));
    assert!(!has(&out, "DESIRED_HEADING"));
    assert_eq!(helm.behaviors().state_of("waypt_return"), Some("running"));

    // The flags reached the buffer after all behaviors ran: now ACTIVE:STATION-KEEPING, and
    // entry (3) sees MODE=ACTIVE:STATION-KEEPING so it produces nothing.
    let out = tick(&mut helm, vec![], 102.25);
    assert_eq!(modes(&out), [("MODE", "ACTIVE:STATION-KEEPING")]);
    assert_eq!(one_str(&out, "IVPHELM_BHV_ACTIVE"), Some("station-keep"));
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("clear"));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(0.0));
    assert_eq!(last_f64(&out, "DESIRED_SPEED"), Some(0.0));

    // DEPLOY=false: INACTIVE (else value), everything idle: NothingToDo twice, zeros on the
    // second iteration, then silence.
    let out = tick(&mut helm, vec![mail("DEPLOY", "false", 102.5)], 102.5);
    assert_eq!(modes(&out), [("MODE", "INACTIVE")]);
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("NothingToDo"));
    assert!(!has(&out, "DESIRED_HEADING"));
    assert_eq!(one_str(&out, "IVPHELM_BHV_ACTIVE"), Some(""));
    let out = tick(&mut helm, vec![], 102.75);
    assert_eq!(one_str(&out, "IVPHELM_ALLSTOP"), Some("NothingToDo"));
    assert_eq!(values(&out, "DESIRED_HEADING"), [&Value::Double(0.0)]);
    assert_eq!(values(&out, "DESIRED_SPEED"), [&Value::Double(0.0)]);
    let out = tick(&mut helm, vec![], 103.0);
    assert!(!has(&out, "IVPHELM_ALLSTOP"));
    assert!(!has(&out, "DESIRED_HEADING"));
    assert!(modes(&out).is_empty());
    assert_eq!(helm.info().string("MODE"), Some("INACTIVE"));
}

#[test]
fn contact_spawning_and_death() {
    let mut helm = mission_helm();
    helm.start(100.0);
    let mut m = nav(101.0);
    m.push(mail("DB_CLIENTS", "pContactMgrV20", 101.0));
    m.push(mail("MOOS_MANUAL_OVERRIDE", "false", 101.0));
    m.push(mail("DEPLOY", "true", 101.0));
    tick(&mut helm, m, 101.0);
    let report = "NAME=ben,X=20,Y=0,SPD=1.2,HDG=270,TYPE=kayak,GROUP=blue,TIME=101.5,LENGTH=3";
    let m = vec![
        mail("NODE_REPORT", report, 101.5),
        mail("CONTACT_INFO", "name=ben # contact=ben", 101.5),
    ];
    let out = tick(&mut helm, m, 101.5);
    let life = strs(&out, "IVPHELM_LIFE_EVENT");
    assert!(
        life.iter().any(|s| s.contains(
            "bname=avdcol_ben, btype=BHV_AvdColregsV22, event=spawn, seed=name=ben # contact=ben"
        )),
        "{life:?}"
    );
    assert_eq!(helm.behaviors().names().last().map(String::as_str), Some("avdcol_ben"));
    assert_eq!(last_f64(&out, "IVPHELM_BHV_CNT"), Some(5.0));
    // Both functions are solved (name order avdcol_ben < neural_network_bhv1): 350 vs 100.
    assert_eq!(one_str(&out, "IVPHELM_BHV_ACTIVE"), Some("neural_network_bhv1,avdcol_ben"));
    assert_eq!(last_f64(&out, "IVPHELM_IPF_CNT"), Some(2.0));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(180.0));
    assert_eq!(last_f64(&out, "DESIRED_SPEED"), Some(2.0));
    assert_eq!(helm.info().string("BEN_NAV_GROUP"), Some("blue"));
    let upd = strs(&out, "IVPHELM_UPDATE_RESULT");
    assert!(
        upd.iter().any(|u| u.starts_with("bhv=avdcol_ben,") && u.contains("result=success")),
        "{upd:?}"
    );

    // The same CONTACT_INFO again: no second spawn; the instance sees a duplicate update.
    let out = tick(&mut helm, vec![mail("CONTACT_INFO", "name=ben # contact=ben", 101.75)], 101.75);
    assert!(strs(&out, "IVPHELM_LIFE_EVENT").is_empty());
    assert!(strs(&out, "IVPHELM_UPDATE_RESULT").iter().any(|u| u.contains("result=duplicate")));

    // Station keeping excludes the avoidance behavior (MODE!=ACTIVE:STATION-KEEPING).
    // The contact goes silent: it stays in the ledger for 2 x 45 s because a behavior reasons
    // about it, then the instance completes with its endflag and dies.
    let out = tick(&mut helm, vec![], 150.0);
    assert_eq!(helm.behaviors().state_of("avdcol_ben"), Some("active"));
    assert!(!has(&out, "CONTACT_RESOLVED"));
    let out = tick(&mut helm, vec![], 192.0);
    assert_eq!(strs(&out, "CONTACT_RESOLVED"), ["ben"]);
    let life = strs(&out, "IVPHELM_LIFE_EVENT");
    assert!(
        life.iter().any(|s| s.contains("bname=avdcol_ben, btype=BHV_AvdColregsV22, event=death")),
        "{life:?}"
    );
    assert!(helm.behaviors().state_of("avdcol_ben").is_none());
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(90.0));
    // The count is posted before completed behaviors are removed: it changes next iteration.
    assert!(!has(&out, "IVPHELM_BHV_CNT"));
    let out = tick(&mut helm, vec![], 192.25);
    assert_eq!(last_f64(&out, "IVPHELM_BHV_CNT"), Some(4.0));
}
