//! The world apps through the harness core (no sockets): each app, fed scripted mail at
//! scripted MOOS times, publishes exactly what its model computes for the same inputs.

mod common;

use std::path::Path;

use missions::apps::collisions::CollisionsApp;
use missions::apps::comms::CommsApp;
use missions::apps::contacts::ContactsApp;
use missions::apps::pid::PidApp;
use missions::apps::report::ReportApp;
use missions::apps::rescue::RescueApp;
use missions::apps::sim::SimMoosApp;
use missions::apps::MissionContext;
use missions::{
    CollisionConfig, CollisionDetector, ContactMgr, ContactMgrConfig, MarinePidApp, NodeReporter,
    PidConfig, ReporterConfig, SimApp, SimConfig, SimMail, StartPose,
};
use moos_bridge::app::{AppCore, AppSettings, MoosApp, MoosFile, Posting, Subscription};
use moos_bridge::client::Value;
use moos_bridge::codec::Message;

fn mission(text: &str) -> MoosFile {
    MoosFile::parse(text, Path::new("/tmp/apps_core_test.moos")).expect("mission parses")
}

fn core<A: MoosApp>(app: A, file: &MoosFile, name: &str, t0: f64) -> AppCore<A> {
    let block = file.process_config(name).expect("block").clone();
    let mut c = AppCore::new(app, AppSettings::new(name));
    c.startup(&block, t0).expect("startup");
    c
}

fn d(var: &str, v: f64, t: f64) -> Message {
    Message::notify_double("test", var, v, t)
}

fn s(var: &str, v: &str, t: f64) -> Message {
    Message::notify_string("test", var, v, t)
}

/// The app's notifications, without the harness status.
fn notes(p: Vec<Posting>) -> Vec<(String, Value)> {
    p.into_iter()
        .filter_map(|p| match p {
            Posting::Notify { var, value, .. } if !var.ends_with("_STATUS") => Some((var, value)),
            _ => None,
        })
        .collect()
}

fn num_of(n: &[(String, Value)], var: &str) -> Option<f64> {
    n.iter().rev().find(|(v, _)| v == var).and_then(|(_, x)| match x {
        Value::Double(d) => Some(*d),
        _ => None,
    })
}

fn str_of<'a>(n: &'a [(String, Value)], var: &str) -> Option<&'a str> {
    n.iter().rev().find(|(v, _)| v == var).and_then(|(_, x)| match x {
        Value::String(s) => Some(s.as_str()),
        _ => None,
    })
}

const SIM_BLOCK: &str = "ProcessConfig = uSimMarineV22\n{\n  AppTick = 10\n  \
    start_pos = x=13, y=-20, heading=181, speed=0\n  prefix = NAV\n  turn_rate = 99\n  \
    turn_spd_loss = 0.5\n  yaw_pid_kp = 1.5\n  yaw_pid_kd = 0.3\n  yaw_pid_ki = 0.5\n  \
    yaw_pid_integral_limit = 0.3\n  speed_pid_kp = 1.0\n  speed_pid_kd = 0.0\n  \
    speed_pid_ki = 0.0\n  speed_pid_integral_limit = 0.07\n  maxrudder = 100\n  \
    maxthrust = 100\n  depth_control = false\n}\n";

#[test]
fn sim_app_reads_the_mission_block_and_publishes_the_model() {
    let f = mission(&format!("LatOrigin = 42.358436\nLongOrigin = -71.087448\n{SIM_BLOCK}"));
    let ctx = MissionContext::from_file(Some(&f)).expect("ctx");
    let t0 = 1000.0;
    let mut c = core(SimMoosApp::new(ctx), &f, "uSimMarineV22", t0);
    let cfg = c.app().config().expect("configured").clone();
    let start = StartPose { x: 13.0, y: -20.0, heading: 181.0, speed: 0.0, depth: 0.0 };
    assert_eq!(cfg.sim, SimConfig::mission(start), "block = the mission simulator");
    assert_eq!(cfg.pid, Some(PidConfig::mission_sim()), "yaw keys embed the mission PID");
    assert_eq!(cfg.prefix, "NAV");

    let mut reference = SimApp::mission(start, t0);
    let geo = missions::Geodesy::mission();
    c.connected(t0);
    let mut navs = 0;
    for k in 1..=300 {
        let t = t0 + 0.1 * k as f64;
        // The helm posts its decision at 4 Hz: here on every other iteration.
        let mut mail = SimMail::default();
        if k % 2 == 1 {
            let hdg = if k < 150 { 90.0 } else { 270.0 };
            c.mail(
                vec![d("DESIRED_HEADING", hdg, t - 0.05), d("DESIRED_SPEED", 1.2, t - 0.05)],
                t - 0.05,
            );
            mail = SimMail { desired_heading: Some(hdg), desired_speed: Some(1.2), ..mail };
        }
        let got = notes(c.tick(t, None));
        let want = reference.iterate(t, &mail);
        match want.nav {
            Some(nav) => {
                navs += 1;
                assert_eq!(num_of(&got, "NAV_X"), Some(nav.x), "t={t}");
                assert_eq!(num_of(&got, "NAV_Y"), Some(nav.y), "t={t}");
                assert_eq!(num_of(&got, "NAV_HEADING"), Some(nav.heading), "t={t}");
                assert_eq!(num_of(&got, "NAV_SPEED"), Some(nav.speed), "t={t}");
                assert_eq!(num_of(&got, "NAV_SPEED_OVER_GROUND"), Some(nav.speed_og));
                assert_eq!(num_of(&got, "NAV_HEADING_OVER_GROUND"), Some(nav.heading_og));
                let (lat, lon) = geo.to_latlon(nav.x, nav.y);
                assert_eq!(num_of(&got, "NAV_LAT"), Some(lat));
                assert_eq!(num_of(&got, "NAV_LONG"), Some(lon));
                assert!(num_of(&got, "NAV_YAW").is_none(), "no depth control: no NAV_YAW");
            }
            None => assert!(got.is_empty(), "NAV_* only every second iteration: {got:?}"),
        }
        if k == 140 {
            let st = reference.vehicle().state();
            assert!(st.speed > 1.1 && st.speed < 1.3, "reached the desired speed: {}", st.speed);
            assert!((st.heading - 90.0).abs() < 10.0, "turned to 90: {}", st.heading);
        }
    }
    assert_eq!(navs, 150);

    // USM_RESET re-positions.
    c.mail(vec![s("USM_RESET", "x=5, y=6, heading=45", t0 + 31.0)], t0 + 31.0);
    let mut n = notes(c.tick(t0 + 31.1, None));
    n.extend(notes(c.tick(t0 + 31.2, None)));
    assert_eq!(num_of(&n, "NAV_X").map(|x| (x - 5.0).abs() < 1.5), Some(true), "{n:?}");
    assert_eq!(num_of(&n, "NAV_Y").map(|y| (y - 6.0).abs() < 1.5), Some(true), "{n:?}");
    assert_eq!(c.app().problems().count, 0);
    c.mail(vec![d("USM_RESET", 3.0, t0 + 32.0)], t0 + 32.0);
    assert_eq!(c.app().problems().count, 1, "a double USM_RESET is refused, not fatal");
}

#[test]
fn sim_without_pid_takes_thrust_and_rudder() {
    let f = mission(
        "ProcessConfig = uSimMarineV22\n{\n  start_pos = 0,0,0,0\n  thrust_map = 0:0, 50:1, 100:2\n}\n",
    );
    let mut c = core(SimMoosApp::new(MissionContext::default()), &f, "uSimMarineV22", 0.0);
    let cfg = c.app().config().expect("configured").clone();
    assert!(cfg.pid.is_none());
    assert_eq!(cfg.prefix, "USM", "default prefix");
    let mut reference = SimApp::new(cfg.sim.clone(), None, 0.0);
    c.mail(vec![d("DESIRED_THRUST", 50.0, 0.0), d("DESIRED_RUDDER", 20.0, 0.0)], 0.0);
    let mail =
        SimMail { desired_thrust: Some(50.0), desired_rudder: Some(20.0), ..Default::default() };
    for k in 1..=40 {
        let t = 0.1 * k as f64;
        let got = notes(c.tick(t, None));
        let none = SimMail::default();
        let want = reference.iterate(t, if k == 1 { &mail } else { &none });
        if let Some(nav) = want.nav {
            assert_eq!(num_of(&got, "USM_X"), Some(nav.x));
            assert_eq!(num_of(&got, "USM_HEADING"), Some(nav.heading));
        }
    }
    assert!(reference.vehicle().state().heading > 0.5, "turned to starboard");
}

#[test]
fn bad_sim_block_is_a_located_error() {
    let f = mission("ProcessConfig = uSimMarineV22\n{\n  turn_rate = fast\n}\n");
    let block = f.process_config("uSimMarineV22").expect("block").clone();
    let mut c = AppCore::new(SimMoosApp::new(MissionContext::default()), AppSettings::new("x"));
    let e = c.startup(&block, 0.0).unwrap_err().to_string();
    assert!(e.contains("apps_core_test.moos:3:") && e.contains("turn_rate"), "{e}");
    let f = mission("ProcessConfig = uSimMarineV22\n{\n  thrust_map = 0:0, 50:2, 100:1\n}\n");
    let block = f.process_config("uSimMarineV22").expect("block").clone();
    let mut c = AppCore::new(SimMoosApp::new(MissionContext::default()), AppSettings::new("x"));
    assert!(c.startup(&block, 0.0).is_err(), "non-ascending thrust map refused");
}

#[test]
fn pid_app_posts_the_engine_output_and_all_stop() {
    let f = mission(
        "ProcessConfig = pMarinePIDV22\n{\n  yaw_pid_kp = 0.9\n  yaw_pid_kd = 0.3\n  \
         yaw_pid_ki = 0.3\n  yaw_pid_integral_limit = 0.3\n  speed_pid_kp = 1.0\n  \
         speed_pid_integral_limit = 0.07\n  maxrudder = 100\n  maxthrust = 100\n  \
         depth_control = false\n  simulation = true\n  active_start = true\n}\n",
    );
    let mut c = core(PidApp::new(), &f, "pMarinePIDV22", 0.0);
    let mut cfg = PidConfig::mission_m300();
    cfg.simulation = true;
    let mut reference = MarinePidApp::new(cfg, false);
    reference.engine_mut().set_override(false);
    assert_eq!(*c.app().model().expect("model").engine().config(), cfg);
    let mut t = 0.0;
    for k in 0..20 {
        t += 0.25;
        let hdg = 10.0 + k as f64;
        let mail = vec![
            d("NAV_HEADING", hdg, t - 0.1),
            d("NAV_SPEED", 0.1 * k as f64, t - 0.1),
            d("DESIRED_HEADING", 90.0, t - 0.1),
            d("DESIRED_SPEED", 1.2, t - 0.1),
        ];
        c.mail(mail, t);
        let e = reference.engine_mut();
        e.set_current_heading(hdg);
        e.set_current_speed(0.1 * k as f64);
        e.set_desired_heading(90.0);
        e.set_desired_speed(1.2);
        let got = notes(c.tick(t, None));
        match reference.iterate(t) {
            missions::MarinePidPost::Actuate(o) => {
                assert_eq!(num_of(&got, "DESIRED_RUDDER"), Some(o.rudder), "t={t}");
                assert_eq!(num_of(&got, "DESIRED_THRUST"), Some(o.thrust), "t={t}");
            }
            other => panic!("expected control at t={t}: {other:?}"),
        }
        assert!(num_of(&got, "DESIRED_ELEVATOR").is_none());
    }
    // Manual override: zeros once, then nothing.
    c.mail(vec![s("MOOS_MANUAL_OVERRIDE", "true", t)], t);
    let got = notes(c.tick(t + 0.25, None));
    assert_eq!(num_of(&got, "DESIRED_RUDDER"), Some(0.0));
    assert_eq!(num_of(&got, "DESIRED_THRUST"), Some(0.0));
    assert!(notes(c.tick(t + 0.5, None)).is_empty());
}

const VEHICLE: &str = "Community = abe1\nLatOrigin = 42.358436\nLongOrigin = -71.087448\n";

#[test]
fn report_app_posts_node_report_local() {
    let f = mission(&format!(
        "{VEHICLE}ProcessConfig = pNodeReporter\n{{\n  AppTick = 4\n  platform_type = KAYAK\n  \
         platform_length = 3\n  platform_color = yellow\n  platform_group = grp\n}}\n"
    ));
    let ctx = MissionContext::from_file(Some(&f)).expect("ctx");
    let t0 = 5000.0;
    let mut c = core(ReportApp::new(ctx), &f, "pNodeReporter", t0);
    let mut rc = ReporterConfig::mission("abe1", "yellow");
    rc.platform_group = "grp".into();
    let mut reference = NodeReporter::new(rc, t0);
    let mail = vec![
        d("NAV_X", 47.594, t0 + 0.1),
        d("NAV_Y", -49.46, t0 + 0.1),
        d("NAV_SPEED", 1.12, t0 + 0.1),
        d("NAV_HEADING", 122.11, t0 + 0.1),
        d("NAV_DEPTH", 0.0, t0 + 0.1),
        s("IVPHELM_STATE", "DRIVE", t0 + 0.1),
        s("IVPHELM_SUMMARY", "iter=3,modes=MODE@ACTIVE:SURVEYING", t0 + 0.1),
        s("IVPHELM_ALLSTOP", "clear", t0 + 0.1),
    ];
    c.mail(mail, t0 + 0.2);
    reference.set_nav_xy(47.594, -49.46);
    reference.set_nav_speed(1.12);
    reference.set_nav_heading(122.11);
    reference.set_nav_depth(0.0);
    reference.set_helm_state("DRIVE", t0 + 0.2);
    reference.set_helm_summary("iter=3,modes=MODE@ACTIVE:SURVEYING", t0 + 0.2);
    reference.set_helm_allstop("clear", t0 + 0.2);
    let got = notes(c.tick(t0 + 0.25, None));
    let (first, want) = reference.iterate(t0 + 0.25).expect("a report is due");
    assert!(first.first);
    assert_eq!(str_of(&got, "NODE_REPORT_LOCAL"), Some(want.as_str()));
    assert_eq!(str_of(&got, "NODE_REPORT_LOCAL_FIRST"), Some(want.as_str()));
    assert!(want.starts_with("NAME=abe1,X=47.59,Y=-49.46,SPD=1.12,HDG=122.11"), "{want}");
    assert!(want.contains("MODE=MODE@ACTIVE:SURVEYING,ALLSTOP=clear"), "{want}");
    let got = notes(c.tick(t0 + 0.5, None));
    let (_, want) = reference.iterate(t0 + 0.5).expect("due");
    assert_eq!(str_of(&got, "NODE_REPORT_LOCAL"), Some(want.as_str()));
    assert!(str_of(&got, "NODE_REPORT_LOCAL_FIRST").is_none());

    // Without a Community the app refuses to start (the name is what receivers key on).
    let f = mission("ProcessConfig = pNodeReporter\n{\n}\n");
    let block = f.process_config("pNodeReporter").expect("block").clone();
    let mut c = AppCore::new(ReportApp::new(MissionContext::default()), AppSettings::new("x"));
    assert!(c.startup(&block, 0.0).is_err());
}

#[test]
fn contacts_app_alerts_as_the_model() {
    let f = mission(&format!(
        "{VEHICLE}ProcessConfig = pContactMgrV20\n{{\n  decay = 30,60\n  contact_max_age = 35\n  \
         alert_verbose = true\n  post_all_ranges = true\n  hold_alerts_for_helm = true\n}}\n"
    ));
    let ctx = MissionContext::from_file(Some(&f)).expect("ctx");
    let mut c = core(ContactsApp::new(ctx), &f, "pContactMgrV20", 100.0);
    assert_eq!(c.app().model().expect("model").config(), &ContactMgrConfig::mission("abe1"));
    let mut reference = ContactMgr::new(ContactMgrConfig::mission("abe1"));
    let req = "id=avd, var=CONTACT_INFO, val=\"name=$[VNAME] # contact=$[VNAME]\", \
               alert_range=20, cpa_range=30";
    let rpt = "NAME=ben,X=25,Y=0,SPD=1.2,HDG=270,TYPE=KAYAK,TIME=100.9";
    let own = "NAME=abe1,X=0,Y=0,SPD=1.2,HDG=90,TYPE=KAYAK,TIME=100.9";
    let mut got = notes(c.mail(
        vec![
            s("BCM_ALERT_REQUEST", req, 100.5),
            s("IVPHELM_STATE", "DRIVE", 100.5),
            d("NAV_X", 0.0, 100.5),
            d("NAV_Y", 0.0, 100.5),
            d("NAV_HEADING", 90.0, 100.5),
            d("NAV_SPEED", 1.2, 100.5),
            s("NODE_REPORT", rpt, 100.9),
            s("NODE_REPORT", own, 100.9),
        ],
        101.0,
    ));
    reference.handle_alert_request(req).expect("request");
    reference.set_helm_state("DRIVE");
    reference.set_ownship(0.0, 0.0, 90.0, 1.2);
    reference.handle_node_report(rpt).expect("report");
    reference.handle_node_report(own).expect("own report is ignored");
    let mut want = reference.take_postings();
    got.extend(notes(c.tick(101.0, None)));
    reference.iterate(101.0);
    want.extend(reference.take_postings());
    let want: Vec<(String, Value)> = want
        .into_iter()
        .map(|p| {
            let v = match p.value {
                missions::PostValue::Str(s) => Value::String(s),
                missions::PostValue::Num(x) => Value::Double(x),
            };
            (p.var, v)
        })
        .collect();
    assert_eq!(got, want);
    assert_eq!(str_of(&got, "CONTACT_INFO"), Some("name=ben # contact=ben"), "{got:?}");
    assert_eq!(c.app().problems().count, 0);
    c.mail(vec![s("BCM_ALERT_REQUEST", "id=x, bogus=1", 101.1)], 101.1);
    assert_eq!(c.app().problems().count, 1, "a bad request is reported, not fatal");
}

const SHORE: &str = "Community = shoreside\nLatOrigin = 42.358436\nLongOrigin = -71.087448\n";

#[test]
fn comms_app_relays_reports() {
    let f = mission(&format!(
        "{SHORE}ProcessConfig = uFldNodeComms\n{{\n  comms_range = 500\n  critical_range = 40\n  \
         min_msg_interval = 0\n}}\n"
    ));
    let ctx = MissionContext::from_file(Some(&f)).expect("ctx");
    let mut c = core(CommsApp::new(ctx), &f, "uFldNodeComms", 10.0);
    assert_eq!(c.app().model().expect("relay").config(), &missions::CommsConfig::mission());
    let a = "NAME=abe1,X=0,Y=0,SPD=1,HDG=90,TYPE=KAYAK,TIME=10.1";
    let b = "NAME=abe2,X=100,Y=0,SPD=1,HDG=270,TYPE=KAYAK,TIME=10.1";
    c.mail(vec![s("NODE_REPORT", a, 10.1), s("NODE_REPORT", b, 10.1)], 10.2);
    let got = notes(c.tick(10.5, None));
    let to2 = str_of(&got, "NODE_REPORT_ABE2").expect("abe1's report to abe2");
    let to1 = str_of(&got, "NODE_REPORT_ABE1").expect("abe2's report to abe1");
    assert!(to2.starts_with("NAME=abe1,X=0,Y=0"), "{to2}");
    assert!(to1.starts_with("NAME=abe2,X=100,Y=0"), "{to1}");
    assert!(to1.contains("LAT=") && to1.contains("LENGTH=3"), "ledger-completed: {to1}");
    assert!(notes(c.tick(11.0, None)).is_empty(), "no new reports, nothing relayed");
    let msg = "src_node=abe1,dest_node=abe2,var_name=HELLO,string_val=hi";
    c.mail(vec![s("NODE_MESSAGE", msg, 11.1)], 11.2);
    let got = notes(c.tick(11.5, None));
    let m = str_of(&got, "NODE_MESSAGE_ABE2").expect("message relayed");
    assert!(m.contains("var_name=HELLO") && m.contains("string_val=hi"), "{m}");
}

#[test]
fn rescue_app_loads_the_swim_file_and_rescues() {
    let swim = common::data_dir().join("moos-ivp-learn/missions/alpha_learn/mit_00.txt");
    assert!(swim.exists(), "{} missing", swim.display());
    let f = mission(&format!(
        "{SHORE}ProcessConfig = uFldRescueMgr\n{{\n  swim_file = {}\n  rescue_rng_min = 3\n  \
         rescue_rng_max = 5\n  rescue_rng_pd = 1.0\n  finish_flag = RETURN_ALL = true\n  \
         finish_upon_win = true\n}}\n",
        swim.display()
    ));
    let ctx = MissionContext::from_file(Some(&f)).expect("ctx");
    let mut c = core(RescueApp::new(ctx), &f, "uFldRescueMgr", 50.0);
    let got = notes(c.tick(50.25, None));
    assert!(str_of(&got, "RESCUE_REGION").is_some(), "region posted at start: {got:?}");
    let mgr = c.app().model().expect("created");
    assert_eq!(mgr.config(), &missions::RescueConfig::mission());
    assert_eq!(mgr.swimmers().len(), 5);
    // abe1 next to p01 (64.7, -39.7): certain rescue at the next try.
    let rpt = "NAME=abe1,X=63,Y=-38,SPD=1,HDG=90,TYPE=KAYAK,TIME=50.4";
    let mut got = notes(
        c.mail(vec![s("NODE_REPORT", rpt, 50.4), s("RESCUE_REQUEST", "vname=abe1", 50.4)], 50.45),
    );
    got.extend(notes(c.tick(50.5, None)));
    let rescued = str_of(&got, "RESCUED_SWIMMER").expect("rescued");
    assert!(rescued.starts_with("id=") && rescued.ends_with(", finder=abe1"), "{rescued}");
    assert_eq!(str_of(&got, "FOUND_SWIMMER"), Some(rescued));
    assert_eq!(str_of(&got, "UFRM_LEADER"), Some("abe1"));
    // As the original: a first report triggers a broadcast *before* the vehicle is recorded,
    // so abe1 gets its alerts with the next 15 s broadcast.
    assert!(!got.iter().any(|(v, _)| v == "SWIMMER_ALERT_ABE1"), "{got:?}");
    let later = notes(c.tick(65.5, None));
    let alerts: Vec<_> = later.iter().filter(|(v, _)| v == "SWIMMER_ALERT_ABE1").collect();
    assert_eq!(alerts.len(), 5, "every registered swimmer, rescued or not: {later:?}");
    assert_eq!(c.app().model().expect("m").rescues().get("abe1"), Some(&1));

    // A missing swim file is a start-up error naming the file.
    let f = mission("ProcessConfig = uFldRescueMgr\n{\n  swim_file = /nonexistent/swim.txt\n}\n");
    let block = f.process_config("uFldRescueMgr").expect("block").clone();
    let mut c = AppCore::new(RescueApp::new(MissionContext::default()), AppSettings::new("x"));
    let e = c.startup(&block, 0.0).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/swim.txt"), "{e}");
}

#[test]
fn collisions_app_counts_as_the_detector() {
    let f = mission(
        "ProcessConfig = uFldCollisionDetect\n{\n  collision_range = 4\n  near_miss_range = 8\n  \
         encounter_range = 20\n  collision_flag = COLLISION = $CPA\n  \
         near_miss_flag = NEAR_MISS = vname1=$V1,vname2=$V2,cpa=$CPA\n  \
         encounter_flag = ENCOUNTER = $CPA\n  condition = DEPLOY_ALL = true\n}\n",
    );
    let mut c = core(CollisionsApp::new(), &f, "uFldCollisionDetect", 0.0);
    let subs = c.app().registrations();
    assert!(subs.contains(&Subscription::var("DEPLOY_ALL", 0.0)), "condition vars: {subs:?}");
    let mut reference = CollisionDetector::new(CollisionConfig::mission());
    let mut all = Vec::new();
    let mut want_all = Vec::new();
    for k in 0..80 {
        let t = 0.25 * k as f64;
        // Two vehicles start 25 m apart, separate to 28 m, then pass 2 m abeam.
        let x = if k < 10 { 25.0 + 0.3 * k as f64 } else { 28.0 - 0.8 * (k - 10) as f64 };
        let a = format!("NAME=abe1,X=0,Y=0,SPD=0,HDG=0,TIME={t}");
        let b = format!("NAME=abe2,X={x:.2},Y=2,SPD=1,HDG=270,TIME={t}");
        let mut mail = vec![s("NODE_REPORT", &a, t), s("NODE_REPORT", &b, t)];
        if k == 1 {
            mail.push(s("DEPLOY_ALL", "true", t));
        }
        c.mail(mail, t);
        reference.handle_node_report(&a).expect("a");
        reference.handle_node_report(&b).expect("b");
        all.extend(notes(c.tick(t, None)));
        reference.iterate(k >= 1);
        want_all.extend(reference.take_postings());
    }
    let totals = c.app().model().expect("det").totals();
    assert_eq!(totals, reference.totals());
    assert_eq!(totals.collisions, 1, "one 2 m pass: {totals:?}");
    assert_eq!(num_of(&all, "COLLISION_TOTAL"), Some(1.0));
    assert_eq!(all.len(), want_all.len());
    assert!(all.iter().any(|(v, _)| v == "UCD_REPORT"));
}

/// Every `--example` block is a valid configuration of its app: it parses, has no unknown
/// keys, and the app starts with it.
#[test]
fn example_blocks_configure_their_apps() {
    use mission_files::config::extract_strict;
    use missions::apps::{bridge, collisions, comms, contacts, pid, report, rescue, sim};
    let swim = common::data_dir().join("moos-ivp-learn/missions/alpha_learn/mit_00.txt");
    let check = |name: &str, text: String| -> MoosFile {
        let text =
            text.replace("swim_file = mit_00.txt", &format!("swim_file = {}", swim.display()));
        let f = mission(&format!("{VEHICLE}{text}"));
        assert!(f.process_config(name).is_some(), "{name}: {text}");
        f
    };
    let f = check("uSimMarineV22", sim::example_block());
    let b = f.process_config("uSimMarineV22").expect("block");
    extract_strict::<sim::SimAppConfig>(b).expect("sim example strict");
    let f = check("pMarinePIDV22", pid::example_block());
    extract_strict::<pid::PidAppConfig>(f.process_config("pMarinePIDV22").expect("b"))
        .expect("pid example strict");
    let f = check("pNodeReporter", report::example_block());
    extract_strict::<ReporterConfig>(f.process_config("pNodeReporter").expect("b"))
        .expect("report example strict");
    let f = check("pContactMgrV20", contacts::example_block());
    extract_strict::<contacts::ContactsConfig>(f.process_config("pContactMgrV20").expect("b"))
        .expect("contacts example strict");
    let f = check("uFldNodeComms", comms::example_block());
    extract_strict::<comms::CommsAppConfig>(f.process_config("uFldNodeComms").expect("b"))
        .expect("comms example strict");
    let f = check("uFldRescueMgr", rescue::example_block());
    extract_strict::<rescue::RescueAppConfig>(f.process_config("uFldRescueMgr").expect("b"))
        .expect("rescue example strict");
    let mut c = core(
        RescueApp::new(MissionContext::from_file(Some(&f)).expect("ctx")),
        &f,
        "uFldRescueMgr",
        0.0,
    );
    assert!(notes(c.tick(0.25, None)).iter().any(|(v, _)| v == "RESCUE_REGION"));
    let f = check("uFldCollisionDetect", collisions::example_block());
    extract_strict::<collisions::CollisionsAppConfig>(
        f.process_config("uFldCollisionDetect").expect("b"),
    )
    .expect("collisions example strict");
    // (Run in a vehicle community on its own port: the short form leaves this mission's DB.)
    let f = check("pMOOSBridge", format!("ServerPort = 9001\n{}", bridge::example_block()));
    let cfg =
        bridge::BridgeConfig::from_mission(Some(&f), f.process_config("pMOOSBridge").expect("b"))
            .expect("bridge example");
    assert_eq!(cfg.routes.len(), 3, "{:?}", cfg.routes);
    // And each app starts with its example.
    core(
        SimMoosApp::new(MissionContext::default()),
        &check("uSimMarineV22", sim::example_block()),
        "uSimMarineV22",
        0.0,
    );
    core(PidApp::new(), &check("pMarinePIDV22", pid::example_block()), "pMarinePIDV22", 0.0);
    let f = check("pContactMgrV20", contacts::example_block());
    core(
        ContactsApp::new(MissionContext::from_file(Some(&f)).expect("ctx")),
        &f,
        "pContactMgrV20",
        0.0,
    );
    let f = check("uFldNodeComms", comms::example_block());
    core(
        CommsApp::new(MissionContext::from_file(Some(&f)).expect("ctx")),
        &f,
        "uFldNodeComms",
        0.0,
    );
    core(
        CollisionsApp::new(),
        &check("uFldCollisionDetect", collisions::example_block()),
        "uFldCollisionDetect",
        0.0,
    );
}
