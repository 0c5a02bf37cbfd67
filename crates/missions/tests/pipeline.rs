//! The models wired together the way the mission chains them (sim.md §5): simulator →
//! pNodeReporter → shoreside (uFldNodeComms, uFldCollisionDetect, uFldRescueMgr) →
//! vehicles' pContactMgrV20. A smoke test that the strings each model emits are accepted by
//! the next one, on a head-on scenario with one swimmer.

use missions::{
    CollisionConfig, CollisionDetector, CommsConfig, ContactMgr, ContactMgrConfig, Geodesy,
    NodeComms, NodeReporter, ReporterConfig, RescueConfig, RescueMgr, SimApp, SimMail, StartPose,
    SwimFile,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn two_vehicles_head_on_with_one_swimmer() {
    let names = ["abe1", "abe2"];
    let starts = [
        StartPose { x: 0.0, y: 0.0, heading: 90.0, ..StartPose::default() },
        StartPose { x: 60.0, y: 2.0, heading: 270.0, ..StartPose::default() },
    ];
    let desired = [(90.0, 1.2), (270.0, 1.2)];
    let mut sims: Vec<SimApp> = starts.iter().map(|s| SimApp::mission(*s, 0.0)).collect();
    let mut reporters: Vec<NodeReporter> = names
        .iter()
        .map(|n| NodeReporter::new(ReporterConfig::mission(n, "yellow"), 0.0))
        .collect();
    let mut cms: Vec<ContactMgr> =
        names.iter().map(|n| ContactMgr::new(ContactMgrConfig::mission(n))).collect();
    for cm in &mut cms {
        cm.handle_alert_request(
            "id=avdcol_,var=CONTACT_INFO,val=\"name=$[VNAME] # contact=$[VNAME]\",alert_range=20,cpa_range=30",
        )
        .unwrap();
        cm.set_helm_state("DRIVE");
    }
    let swim = SwimFile::parse(
        "poly = pts={-10,10:70,10:70,-10:-10,-10}\nswimmer = name=p01, x=20, y=0.5",
        "inline",
    )
    .unwrap();
    let mut rescue =
        RescueMgr::new(RescueConfig::mission(), Some(&swim), 0.0, ChaCha8Rng::seed_from_u64(9));
    rescue.deploy_all(0.1);
    let mut comms =
        NodeComms::new(CommsConfig::mission(), Geodesy::mission(), ChaCha8Rng::seed_from_u64(1));
    let mut ucd = CollisionDetector::new(CollisionConfig::mission());
    let mut buf = String::new();
    let mut contact_info = [Vec::new(), Vec::new()];
    let mut rescued = Vec::new();
    let mut min_range = f64::INFINITY;
    for k in 1..=600u32 {
        let t = f64::from(k) * 0.1;
        for (i, sim) in sims.iter_mut().enumerate() {
            let mail = SimMail {
                desired_heading: Some(desired[i].0),
                desired_speed: Some(desired[i].1),
                ..SimMail::default()
            };
            if let Some(nav) = sim.iterate(t, &mail).nav {
                reporters[i].set_nav(&nav);
                cms[i].set_ownship(nav.x, nav.y, nav.heading, nav.speed);
            }
        }
        let (a, b) = (sims[0].vehicle().state(), sims[1].vehicle().state());
        min_range = min_range.min((a.x - b.x).hypot(a.y - b.y));
        if k % 5 == 0 || k % 5 == 2 {
            // 4 Hz: reporters, rescue requests (1 Hz in the mission, here every tick),
            // collision detector and rescue manager.
            for (i, r) in reporters.iter_mut().enumerate() {
                r.set_helm_state("DRIVE", t);
                r.set_helm_summary("modes=MODE@ACTIVE:SURVEYING", t);
                if r.iterate_into(t, &mut buf).is_some() {
                    comms.handle_node_report(&buf, t).unwrap();
                    ucd.handle_node_report(&buf).unwrap();
                    rescue.handle_node_report(&buf).unwrap();
                    rescue.handle_rescue_request(&format!("vname={}", names[i]), t).unwrap();
                }
            }
            ucd.iterate(true);
            rescue.iterate(t);
            for p in rescue.take_postings() {
                if p.var == "RESCUED_SWIMMER" {
                    rescued.push((t, p.as_str().unwrap().to_string()));
                }
            }
        }
        if k % 5 == 0 {
            // 2 Hz: comms relay and contact managers.
            for p in comms.iterate(t) {
                let dest = p.var.trim_start_matches("NODE_REPORT_").to_ascii_lowercase();
                let i = names.iter().position(|n| *n == dest).unwrap();
                cms[i].handle_node_report(p.as_str().unwrap()).unwrap();
            }
            for (i, cm) in cms.iter_mut().enumerate() {
                cm.iterate(t);
                for p in cm.take_postings() {
                    if p.var == "CONTACT_INFO" {
                        contact_info[i].push((t, p.as_str().unwrap().to_string()));
                    }
                }
            }
        }
    }
    // They pass each other about 2 m apart.
    assert!(min_range < 3.0, "{min_range}");
    // Each contact manager alerted on the other exactly once, at a range ≤ 30 m.
    assert_eq!(contact_info[0].len(), 1, "{:?}", contact_info[0]);
    assert_eq!(contact_info[0][0].1, "name=abe2 # contact=abe2");
    assert_eq!(contact_info[1][0].1, "name=abe1 # contact=abe1");
    // The swimmer on abe1's track is rescued by abe1 (it passes within 3 m first).
    assert_eq!(rescued.len(), 1);
    assert!(rescued[0].1.ends_with("finder=abe1"), "{rescued:?}");
    assert!(rescue.finished());
    // The first (monotonic) approach is the monitor's blind spot: no event.
    assert_eq!(ucd.totals().encounters, 0);
}
