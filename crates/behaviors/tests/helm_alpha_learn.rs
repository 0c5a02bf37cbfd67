//! The modes of moos-ivp-learn's `alpha_learn/meta_vehicle.bhv` (after nsplug) driven through
//! the helm with test behaviors: the mode transitions and flags of helm.md §11.5 / §16.

mod helm_support;

use behaviors::bhv::nn::sensor_objective;
use behaviors::geom::angle360;
use behaviors::helm::{BehaviorSet, Helm, Posting};
use behaviors::info_buffer::Value;
use behaviors::network::Network;
use behaviors::registry::Registry;
use behaviors::BehaviorState;
use helm_support::*;
use mission_files::nsplug::Nsplug;

/// The rescue-vehicle .bhv as the launch script expands it for vehicle `abe` with the
/// neural-network policy (weights 100 / 350).
fn alpha_learn_bhv() -> String {
    alpha_learn_bhv_with(&[
        ("PRIMARY_BEHAVIOR", "NeuralNetwork"),
        ("NEURAL_NETWORK_CONFIG", "neural_network_abe1.csv"),
    ])
}

/// The .bhv expanded with the launch script's macros for `abe` plus `extra` (later wins).
fn alpha_learn_bhv_with(extra: &[(&str, &str)]) -> String {
    let path = data_dir().join("moos-ivp-learn/missions/alpha_learn/meta_vehicle.bhv");
    assert!(path.is_file(), "missing fixture {}", path.display());
    let mut n = Nsplug::new();
    let base = [
        ("VNAME", "abe"),
        ("VROLE", "rescue"),
        ("PRIMARY_BEHAVIOR_WEIGHT", "100"),
        ("COLREGS_WEIGHT", "350"),
        ("SWIMMER_SECTORS", "8"),
        ("VEHICLE_SECTORS", "8"),
        ("START_POS", "0,0"),
    ];
    for (k, v) in base.iter().chain(extra.iter()) {
        n.define(k, Some(v));
    }
    match n.expand_file(&path) {
        Ok(e) => e.to_text(),
        Err(e) => panic!("nsplug failed on {}: {e}", path.display()),
    }
}

/// The standard registry (the real behaviors); kinds not provided yet fall back to the test
/// stand-ins of `helm_support` so the mission still loads.
fn real_registry() -> (Registry, Vec<String>) {
    let mut reg = behaviors::bhv::standard_registry();
    let stubs = mission_registry();
    let mut stubbed = Vec::new();
    for kind in stubs.kinds() {
        if !reg.contains(kind) {
            stubbed.push(kind.to_string());
        }
    }
    for kind in &stubbed {
        let stubs = stubs.clone();
        let k = kind.clone();
        reg.register(kind, move |core| match stubs.create(&k, core) {
            Some(b) => b,
            None => unreachable!("stub registry lost {k}"),
        });
    }
    (reg, stubbed)
}

fn real_helm(text: &str) -> Helm {
    let mut cfg = config();
    cfg.goals_mandatory = true;
    let files = vec![bhv(text, "abe.bhv")];
    let (reg, _) = real_registry();
    let set = match BehaviorSet::build(&files, reg, &cfg.domain, &cfg.community) {
        Ok(s) => s,
        Err(e) => panic!("the alpha_learn .bhv does not build with the standard registry: {e}"),
    };
    Helm::new(cfg, set)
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
        assert_eq!(values(&out, "IVPHELM_BHV_ACTIVE_CNT"), [&Value::Num(v)]);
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
    assert_eq!(helm.behaviors().state_of("waypt_return"), Some(BehaviorState::Running));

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
    assert_eq!(values(&out, "DESIRED_HEADING"), [&Value::Num(0.0)]);
    assert_eq!(values(&out, "DESIRED_SPEED"), [&Value::Num(0.0)]);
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
    assert_eq!(helm.behaviors().state_of("avdcol_ben"), Some(BehaviorState::Active));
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

/// The authors' policy behaviors are the real ones of the standard registry.
#[test]
fn standard_registry_has_the_policy_behaviors() {
    let (reg, stubbed) = real_registry();
    for k in ["BHV_Neural_Network", "BHV_FollowCOM", "BHV_MaxReading", "BHV_AvdColregsV22"] {
        assert!(reg.contains(k), "{k} missing");
        assert!(!stubbed.iter().any(|s| s == k), "{k} is stubbed");
    }
}

/// Each policy variant of the .bhv builds with the standard registry: every behavior it
/// names, with every parameter, is accepted.
#[test]
fn every_policy_variant_builds_with_the_standard_registry() {
    let net = data_dir()
        .join("moos-ivp-learn/missions/alpha_learn/net-bv/2025_09_09/neural_network_abe1.csv");
    let net = net.display().to_string();
    type Variant<'a> = (&'a str, Vec<(&'a str, &'a str)>, &'a str);
    let variants: [Variant<'_>; 4] = [
        ("NeuralNetwork", vec![("NEURAL_NETWORK_CONFIG", net.as_str())], "neural_network_bhv1"),
        (
            "NeuralNetwork",
            vec![("NEURAL_NETWORK_CONFIG", net.as_str()), ("R_SENSE_VEHICLES", "yes")],
            "neural_network_bhv1",
        ),
        ("FollowCOM", vec![("R_SENSE_VEHICLES", "yes")], "follow_com_bhv1"),
        ("MaxReading", vec![], "max_reading_bhv1"),
    ];
    for (primary, extra, first) in variants {
        let mut macros = vec![("PRIMARY_BEHAVIOR", primary)];
        macros.extend(extra);
        let helm = real_helm(&alpha_learn_bhv_with(&macros));
        assert_eq!(
            helm.behaviors().names(),
            [first, "station-keep", "waypt_return", "opreg"],
            "{primary}"
        );
    }
}

/// The mission with the 8-vehicle hardware team's network: after deploy, the helm's decision
/// is the NN behavior's, i.e. the grid maximum of the coupled objective built from the
/// network output for the sensor reading.
#[test]
fn helm_decision_is_the_network_decision() {
    let file = data_dir()
        .join("moos-ivp-learn/missions/alpha_learn/net-bv/2025_09_09/neural_network_abe1.csv");
    let text = alpha_learn_bhv_with(&[
        ("PRIMARY_BEHAVIOR", "NeuralNetwork"),
        ("NEURAL_NETWORK_CONFIG", &file.display().to_string()),
        ("R_SENSE_VEHICLES", "yes"),
    ]);
    let mut helm = real_helm(&text);
    helm.start(100.0);
    let reading = "0.947368,0,0,0,0.2,0,0,0,0,0,0,0.5,0,0,0,0";
    let heading = 181.0;
    // Inside the op region, away from its edges.
    let m = vec![
        mail("NAV_X", 15.0, 101.0),
        mail("NAV_Y", -60.0, 101.0),
        mail("NAV_HEADING", heading, 101.0),
        mail("NAV_SPEED", 0.0, 101.0),
        mail("SECTOR_SENSOR_READING", reading, 101.0),
        mail("MOOS_MANUAL_OVERRIDE", "false", 101.0),
        mail("DEPLOY", "true", 101.0),
    ];
    let out = tick(&mut helm, m, 101.0);
    assert_eq!(one_str(&out, "IVPHELM_STATE"), Some("DRIVE"));
    let active = one_str(&out, "IVPHELM_BHV_ACTIVE").unwrap_or("");
    assert!(
        active.split(',').any(|b| b == "neural_network_bhv1"),
        "active: {active:?}; {:?}",
        out.iter().map(|p| format!("{}={}", p.var, p.value)).collect::<Vec<_>>()
    );

    // The same decision computed outside the helm.
    let net = Network::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let inputs: Vec<f64> = reading.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
    let y = net.policy(&inputs).unwrap_or_else(|e| panic!("{e}"));
    let course = angle360(y.delta_heading + heading);
    let f = sensor_objective(&domain(), course, y.speed, 100.0).unwrap_or_else(|e| panic!("{e}"));
    let mut best = (f64::NEG_INFINITY, 0, 0);
    for c in 0..360 {
        for s in 0..31 {
            let v = f.eval(&[c, s]);
            if v > best.0 {
                best = (v, c, s);
            }
        }
    }
    // Far from the op region's edges and without contacts the NN is the only objective.
    assert_eq!(active, "neural_network_bhv1");
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(best.1 as f64));
    let spd = last_f64(&out, "DESIRED_SPEED").unwrap_or(f64::NAN);
    assert!((spd - best.2 as f64 * 0.1).abs() < 1e-9, "speed {spd} vs index {}", best.2);
    // A new reading changes the decision with the next iteration.
    let reading2 = "0,0,0,0,0,0,0.9,0,0,0,0,0,0,0,0,0";
    let out = tick(&mut helm, vec![mail("SECTOR_SENSOR_READING", reading2, 101.25)], 101.25);
    let inputs: Vec<f64> = reading2.split(',').map(|v| v.parse().unwrap_or(f64::NAN)).collect();
    let y2 = net.policy(&inputs).unwrap_or_else(|e| panic!("{e}"));
    let course2 = angle360(y2.delta_heading + heading);
    let h = last_f64(&out, "DESIRED_HEADING").unwrap_or(f64::NAN);
    let d = (h - course2).abs();
    assert!(d.min(360.0 - d) <= 0.5 + 1e-9, "heading {h} vs summit {course2}");
    assert!((h - best.1 as f64).abs() > 1.0, "the decision did not change");
}
