//! uFldNodeComms relay criteria (sim.md §5) on hand-built scenarios.

use behaviors::node_record::NodeRecord;
use missions::{CommsConfig, CommsError, CommsMode, Geodesy, NodeComms, Posting};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn rpt(name: &str, x: f64, y: f64, hdg: f64, t: f64) -> String {
    format!("NAME={name},X={x},Y={y},SPD=1,HDG={hdg},TYPE=KAYAK,COLOR=yellow,TIME={t}")
}

fn relay(cfg: CommsConfig) -> NodeComms<ChaCha8Rng> {
    NodeComms::new(cfg, Geodesy::mission(), ChaCha8Rng::seed_from_u64(5))
}

fn to(posts: &[Posting], receiver: &str) -> Vec<NodeRecord> {
    posts
        .iter()
        .filter(|p| p.var == format!("NODE_REPORT_{receiver}"))
        .map(|p| NodeRecord::parse(p.as_str().unwrap()).unwrap())
        .collect()
}

#[test]
fn range_critical_staleness_and_latest_only() {
    let mut c = relay(CommsConfig::mission());
    c.handle_node_report(&rpt("abe", 0.0, 0.0, 90.0, 1.0), 1.0).unwrap();
    c.handle_node_report(&rpt("ben", 100.0, 0.0, 270.0, 1.0), 1.0).unwrap();
    c.handle_node_report(&rpt("cal", 600.0, 0.0, 0.0, 1.0), 1.0).unwrap();
    let p = c.iterate(1.0);
    // abe↔ben within 500 m; cal is 500 and 600 m away: ben→cal (500) sent, abe→cal not.
    assert_eq!(to(&p, "BEN").iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["abe", "cal"]);
    assert_eq!(to(&p, "ABE").iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["ben"]);
    assert_eq!(to(&p, "CAL").iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["ben"]);
    // Nothing new: nothing relayed.
    assert!(c.iterate(1.5).is_empty());
    // Two reports from abe before the next iteration: only the latest goes out.
    c.handle_node_report(&rpt("abe", 1.0, 0.0, 90.0, 1.6), 1.6).unwrap();
    c.handle_node_report(&rpt("abe", 2.0, 0.0, 90.0, 1.8), 1.8).unwrap();
    let p = c.iterate(2.0);
    let got = to(&p, "BEN");
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].x, Some(2.0));
    assert_eq!(got[0].cog, Some(90.0), "COG from the previous record");
    // ben silent for > 5 s: stale receiver, unless within the 40 m critical range.
    c.handle_node_report(&rpt("abe", 3.0, 0.0, 90.0, 7.5), 7.5).unwrap();
    assert!(to(&c.iterate(7.5), "BEN").is_empty());
    c.handle_node_report(&rpt("abe", 70.0, 0.0, 90.0, 8.0), 8.0).unwrap();
    let got = to(&c.iterate(8.0), "BEN");
    assert_eq!(got.len(), 1, "critical range beats staleness");
    // Forgotten after 20 × 5 s of silence.
    c.handle_node_report(&rpt("abe", 70.0, 0.0, 90.0, 101.5), 101.5).unwrap();
    let p = c.iterate(101.5);
    assert!(p.is_empty(), "{p:?}");
    assert_eq!(c.vehicles().collect::<Vec<_>>(), ["ABE"]);
}

#[test]
fn relayed_spec_is_ledger_completed() {
    let mut c = relay(CommsConfig::mission());
    c.handle_node_report(&rpt("abe", 10.0, -20.0, 181.0, 1.0), 1.0).unwrap();
    c.handle_node_report(&rpt("ben", 12.0, -22.0, 181.0, 1.0), 1.0).unwrap();
    let p = c.iterate(1.0);
    let s = p.iter().find(|p| p.var == "NODE_REPORT_BEN").unwrap().as_str().unwrap();
    // First record: COG = heading; LAT/LON filled; LENGTH 3 for a kayak.
    assert!(s.starts_with("NAME=abe,X=10,Y=-20,SPD=1,HDG=181,COG=181,LAT=42.35"), "{s}");
    assert!(s.ends_with(",TYPE=KAYAK,COLOR=yellow,TIME=1,LENGTH=3"), "{s}");
    // Same position again: COG 0 (quirk).
    c.handle_node_report(&rpt("abe", 10.0, -20.0, 181.0, 1.25), 1.25).unwrap();
    c.handle_node_report(&rpt("ben", 12.0, -22.0, 181.0, 1.25), 1.25).unwrap();
    let got = to(&c.iterate(1.5), "BEN");
    assert_eq!(got[0].cog, Some(0.0));
}

#[test]
fn stealth_earange_groups_ideal_and_errors() {
    let mut cfg = CommsConfig::mission();
    cfg.comms_range = Some(100.0);
    cfg.critical_range = 10.0;
    let mut c = relay(cfg.clone());
    c.handle_node_report(&rpt("abe", 0.0, 0.0, 0.0, 1.0), 1.0).unwrap();
    c.handle_node_report(&rpt("ben", 80.0, 0.0, 0.0, 1.0), 1.0).unwrap();
    c.handle_stealth("vname=abe,stealth=0.5").unwrap();
    let p = c.iterate(1.0);
    assert!(to(&p, "BEN").is_empty(), "80 > 100 × 0.5");
    assert_eq!(to(&p, "ABE").len(), 1);
    c.handle_earange("vname=ben,earange=2").unwrap();
    c.handle_node_report(&rpt("abe", 0.0, 0.0, 0.0, 2.0), 2.0).unwrap();
    c.handle_node_report(&rpt("ben", 80.0, 0.0, 0.0, 2.0), 2.0).unwrap();
    assert_eq!(to(&c.iterate(2.0), "BEN").len(), 1, "80 <= 100 × 0.5 × 2");
    assert!(matches!(c.handle_stealth("vname=abe"), Err(CommsError::BadSetting { .. })));
    assert!(matches!(c.handle_earange("earange=2"), Err(CommsError::BadSetting { .. })));

    let mut g = cfg.clone();
    g.groups = true;
    let mut c = relay(g);
    c.handle_node_report(&(rpt("abe", 0.0, 0.0, 0.0, 1.0) + ",GROUP=red"), 1.0).unwrap();
    c.handle_node_report(&(rpt("ben", 50.0, 0.0, 0.0, 1.0) + ",GROUP=blue"), 1.0).unwrap();
    c.handle_node_report(&(rpt("cal", 58.0, 0.0, 0.0, 1.0) + ",GROUP=RED"), 1.0).unwrap();
    let p = c.iterate(1.0);
    // Groups compare case-insensitively; ben (blue) only hears cal, which is within the
    // critical 10 m (8 m away), and vice versa.
    assert_eq!(to(&p, "CAL").iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["abe", "ben"]);
    assert_eq!(to(&p, "BEN").iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["cal"]);
    assert_eq!(to(&p, "ABE").iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["cal"]);

    let mut i = cfg;
    i.mode = CommsMode::Ideal;
    i.comms_range = Some(0.0);
    let mut c = relay(i);
    c.handle_node_report(&rpt("abe", 0.0, 0.0, 0.0, 1.0), 1.0).unwrap();
    c.handle_node_report(&rpt("ben", 5000.0, 0.0, 0.0, 1.0), 1.0).unwrap();
    assert_eq!(c.iterate(1.0).len(), 2);

    assert!(matches!(c.handle_node_report("NAME=abe,X=1,Y=2", 1.0), Err(CommsError::Rejected(_))));
    assert!(matches!(c.handle_node_report("X", 1.0), Err(CommsError::Parse(_))));
    assert!(matches!(
        c.handle_node_report("NAME=sub,X=1,Y=2,TIME=3,TYPE=uuv", 1.0),
        Err(CommsError::Rejected(_))
    ));
}

/// drop_percentage 30 over 4000 relays with a fixed seed: within 4 binomial σ (±0.029).
#[test]
fn drop_percentage_statistics() {
    let mut cfg = CommsConfig::mission();
    cfg.drop_percentage = 30.0;
    cfg.critical_range = 0.0;
    let mut c = relay(cfg);
    let n = 4000;
    let mut sent = 0;
    for k in 0..n {
        let t = 1.0 + k as f64 * 0.5;
        c.handle_node_report(&rpt("abe", 0.0, 0.0, 0.0, t), t).unwrap();
        c.handle_node_report(&rpt("ben", 50.0, 0.0, 0.0, t), t).unwrap();
        sent += to(&c.iterate(t), "BEN").len();
    }
    let frac = sent as f64 / n as f64;
    let tol = 4.0 * (0.7f64 * 0.3 / n as f64).sqrt();
    assert!((frac - 0.7).abs() <= tol, "delivered {frac}");
}

#[test]
fn node_messages_relay_rules() {
    use missions::{MessageConfig, MessageQueue, NodeMessage, NodeMessageError};
    let mut c = relay(CommsConfig::mission());
    let mut q = MessageQueue::new(MessageConfig { min_msg_interval: 0.0, max_msg_length: 1000 });
    c.handle_node_report(&(rpt("abe", 0.0, 0.0, 0.0, 1.0) + ",GROUP=red"), 1.0).unwrap();
    c.handle_node_report(&(rpt("ben", 100.0, 0.0, 0.0, 1.0) + ",GROUP=red"), 1.0).unwrap();
    c.handle_node_report(&(rpt("cal", 900.0, 0.0, 0.0, 1.0) + ",GROUP=red"), 1.0).unwrap();
    q.handle_node_message("src_node=abe,dest_node=ben,var_name=FOO,string_val=bar").unwrap();
    q.handle_node_message("src_node=abe,dest_group=red,var_name=N,double_val=3.25").unwrap();
    q.handle_node_message("src_node=abe,dest_node=all,var_name=S,string_val=\"a,b\"").unwrap();
    let mut out = Vec::new();
    c.relay_messages(1.0, &mut q, &mut out);
    let got: Vec<(String, String)> =
        out.iter().map(|p| (p.var.clone(), p.as_str().unwrap().to_string())).collect();
    assert_eq!(
        got,
        vec![
            (
                "NODE_MESSAGE_BEN".into(),
                "src_node=abe,dest_node=ben,var_name=FOO,string_val=bar".into()
            ),
            (
                "NODE_MESSAGE_BEN".into(),
                "src_node=abe,dest_group=red,var_name=N,double_val=3.25".into()
            ),
            (
                "NODE_MESSAGE_BEN".into(),
                "src_node=abe,dest_node=all,var_name=S,string_val=\"a,b\"".into()
            ),
        ]
    );
    // cal is 900 m away (> 500, no critical override for messages): blocked, counted.
    assert_eq!(q.blocks().too_far, 2);
    // What ben's message handler posts.
    let m = NodeMessage::parse(&got[1].1).unwrap();
    assert_eq!(m.posting().as_num(), Some(3.25));
    let m = NodeMessage::parse(&got[2].1).unwrap();
    assert_eq!(m.posting().as_str(), Some("a,b"));
    // Min interval (default 30 s): a second message 10 s later is blocked.
    let mut q = MessageQueue::new(MessageConfig::default());
    q.handle_node_message("src_node=abe,dest_node=ben,var_name=FOO,string_val=1").unwrap();
    let mut out = Vec::new();
    c.relay_messages(1.0, &mut q, &mut out);
    q.handle_node_message("src_node=abe,dest_node=ben,var_name=FOO,string_val=2").unwrap();
    c.relay_messages(2.0, &mut q, &mut out);
    assert_eq!(out.len(), 1);
    assert_eq!(q.blocks().too_quick, 1);
    // Stale receiver.
    q.handle_node_message("src_node=abe,dest_node=ben,var_name=FOO,string_val=3").unwrap();
    c.relay_messages(40.0, &mut q, &mut out);
    assert_eq!(q.blocks().stale, 1);
    // Malformed messages.
    assert!(matches!(
        NodeMessage::parse("src_node=abe,var_name=FOO,string_val=1"),
        Err(NodeMessageError::Invalid(_))
    ));
    assert!(matches!(
        NodeMessage::parse("src_node=abe,dest_node=ben,var_name=X,double_val=x"),
        Err(NodeMessageError::Malformed { .. })
    ));
    assert!(matches!(
        NodeMessage::parse("src_node=abe,dest_node=ben,var_name=X,string_val=a,double_val=1"),
        Err(NodeMessageError::Invalid(_))
    ));
}
