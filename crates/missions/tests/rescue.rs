//! uFldRescueMgr model: worked example, message strings, finish/winner rules, and the
//! range-dependent probability checked statistically with a fixed seed.

mod common;

use missions::{Posting, RescueConfig, RescueMailError, RescueMgr, SwimFile};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn mit_00() -> SwimFile {
    let rel = "moos-ivp-learn/missions/alpha_learn/mit_00.txt";
    SwimFile::parse(&common::read_data(rel), rel).unwrap()
}

fn report(name: &str, x: f64, y: f64) -> String {
    format!("NAME={name},X={x},Y={y},SPD=1,HDG=90,TYPE=KAYAK,GROUP=grp,TIME=1")
}

fn values<'a>(posts: &'a [Posting], var: &str) -> Vec<&'a str> {
    posts.iter().filter(|p| p.var == var).filter_map(|p| p.as_str()).collect()
}

#[test]
fn probability_curve_has_the_quirk() {
    let c = RescueConfig::mission();
    assert_eq!(c.probability(0.0), 1.0);
    assert_eq!(c.probability(2.999), 1.0);
    assert_eq!(c.probability(3.0), 0.0);
    assert_eq!(c.probability(4.0), 0.5);
    assert!((c.probability(4.9) - 0.95).abs() < 1e-12);
    assert_eq!(c.probability(5.0), 0.0);
    assert_eq!(c.probability(7.0), 0.0);
    let d = RescueConfig::default();
    assert_eq!((d.rescue_rng_min(), d.rescue_rng_max(), d.rescue_rng_pd()), (25.0, 40.0, 0.5));
    let mut e = RescueConfig::default();
    e.set_rescue_rng_min(50.0);
    assert_eq!(e.rescue_rng_max(), 51.0);
    e.set_rescue_rng_max(10.0);
    assert_eq!(e.rescue_rng_min(), 9.0);
    e.set_rescue_rng_pd(3.0);
    assert_eq!(e.rescue_rng_pd(), 1.0);
}

/// 10,000 rolls per range bin with seed 2680. Tolerance: 4 binomial standard deviations,
/// 4·sqrt(p(1−p)/n) (≤ 0.02); p ∈ {0, 1} must be exact.
#[test]
fn rescue_rolls_match_probability_statistically() {
    let cfg = RescueConfig::mission();
    let mut rng = ChaCha8Rng::seed_from_u64(2680);
    let n = 10_000;
    for &r in &[0.5, 2.0, 2.99, 3.0, 3.25, 3.5, 4.0, 4.5, 4.9, 4.99, 5.0, 6.0, 40.0] {
        let p = cfg.probability(r);
        let hits = (0..n).filter(|_| cfg.roll(&mut rng, r)).count();
        let phat = hits as f64 / n as f64;
        if p == 0.0 || p == 1.0 {
            assert_eq!(phat, p, "r={r}");
        } else {
            let tol = 4.0 * (p * (1.0 - p) / n as f64).sqrt();
            assert!((phat - p).abs() <= tol, "r={r}: p={p} phat={phat} tol={tol}");
        }
    }
}

#[test]
fn worked_example_mit_00() {
    let sf = mit_00();
    let mut m =
        RescueMgr::new(RescueConfig::mission(), Some(&sf), 0.0, ChaCha8Rng::seed_from_u64(1));
    let start = m.take_postings();
    assert_eq!(values(&start, "RESCUE_REGION"), ["pts={60,10:-75.5,-54.3:-37,-135.6:98.6,-71.3},edge_color=gray90,vertex_color=dodger_blue,vertex_size=5"]);
    m.deploy_all(1.0);
    // First report of the first vehicle: the broadcast happens before it is known.
    m.handle_node_report(&report("abe1", 63.0, -38.0)).unwrap();
    assert!(m.take_postings().is_empty());
    // A second vehicle's first report broadcasts to abe1 only.
    m.handle_node_report(&report("ben1", -200.0, -200.0)).unwrap();
    let p = m.take_postings();
    let alerts = values(&p, "SWIMMER_ALERT_ABE1");
    assert_eq!(alerts.len(), 5);
    let p01_id = m.swimmers()["p01"].id.clone();
    assert_eq!(alerts[0], format!("x=64.7, y=-39.7, id={p01_id}"));
    assert!(values(&p, "SWIMMER_ALERT_BEN1").is_empty());
    // No request yet: no try.
    m.iterate(1.25);
    assert!(m.take_postings().is_empty());
    m.handle_rescue_request("vname=abe1", 1.3).unwrap();
    m.iterate(1.5);
    let p = m.take_postings();
    let msg = format!("id={p01_id}, finder=abe1");
    assert_eq!(values(&p, "RESCUED_SWIMMER"), [msg.as_str()]);
    assert_eq!(values(&p, "FOUND_SWIMMER"), [msg.as_str()]);
    assert_eq!(values(&p, "UFRM_WINNER"), ["pending"]);
    assert_eq!(values(&p, "UFRM_LEADER"), ["abe1"]);
    assert_eq!(m.swimmers()["p01"].savior, "abe1");
    assert_eq!(m.swimmers()["p01"].rescue_tries, 1);
    // Tries are at most 1 Hz: an iteration 0.5 s later does not roll.
    m.handle_node_report(&report("abe1", 4.7, -99.4)).unwrap();
    m.iterate(2.0);
    assert!(values(&m.take_postings(), "RESCUED_SWIMMER").is_empty());
    // A stale request (> 5 s) disables rescues.
    m.iterate(7.0);
    assert!(values(&m.take_postings(), "RESCUED_SWIMMER").is_empty());
    // Visit the remaining swimmers.
    let rest = [(4.7, -99.4), (27.3, -58.6), (50.1, -91.0), (41.2, -24.0)];
    let mut t = 10.0;
    let mut all = Vec::new();
    for (x, y) in rest {
        m.handle_node_report(&report("abe1", x + 1.0, y)).unwrap();
        m.handle_rescue_request("vname=abe1", t).unwrap();
        m.iterate(t);
        all.extend(m.take_postings());
        t += 2.0;
    }
    assert!(m.finished());
    assert_eq!(values(&all, "RESCUED_SWIMMER").len(), 4);
    assert_eq!(values(&all, "UFRM_FINISHED"), ["true"]);
    assert_eq!(values(&all, "RETURN_ALL"), ["true"]);
    // Each rescue posts "pending" before the finish check decides the winner.
    assert_eq!(values(&all, "UFRM_WINNER"), ["pending", "pending", "pending", "pending", "abe1"]);
    assert_eq!(values(&all, "UFRM_LOSER"), ["unknown"]);
    assert_eq!(values(&all, "UFRM_WINNER_GROUP"), ["grp"]);
    let score = all.iter().find(|p| p.var == "UFRM_WINNER_SCORE").unwrap();
    assert_eq!(score.as_num(), Some(5.0));
    let dur = all.iter().find(|p| p.var == "UFRM_DUR").unwrap();
    assert_eq!(dur.as_num(), Some(15.0));
    // The finish postings come before the last RESCUED_SWIMMER (original order).
    let i_fin = all.iter().position(|p| p.var == "UFRM_FINISHED").unwrap();
    let i_last = all.iter().rposition(|p| p.var == "RESCUED_SWIMMER").unwrap();
    assert!(i_fin < i_last);
    // Finished: no more tries.
    m.handle_rescue_request("vname=abe1", t).unwrap();
    m.iterate(t);
    assert!(values(&m.take_postings(), "RESCUED_SWIMMER").is_empty());
}

#[test]
fn broadcast_every_15_s_and_ids_are_two_digits() {
    let sf = mit_00();
    let mut m =
        RescueMgr::new(RescueConfig::mission(), Some(&sf), 0.0, ChaCha8Rng::seed_from_u64(7));
    m.take_postings();
    m.handle_node_report(&report("abe1", 0.0, 0.0)).unwrap();
    m.iterate(10.0);
    assert!(m.take_postings().is_empty());
    m.iterate(15.25);
    let p = m.take_postings();
    assert_eq!(values(&p, "SWIMMER_ALERT_ABE1").len(), 5);
    m.iterate(30.0);
    assert!(m.take_postings().is_empty());
    m.iterate(30.5);
    assert_eq!(values(&m.take_postings(), "SWIMMER_ALERT_ABE1").len(), 5);
    let ids: std::collections::BTreeSet<_> = m.swimmers().values().map(|s| s.id.clone()).collect();
    assert_eq!(ids.len(), 5);
    assert!(ids.iter().all(|i| i.len() == 2 && i.bytes().all(|b| b.is_ascii_digit())));
    // Same seed, same ids.
    let m2 = RescueMgr::new(RescueConfig::mission(), Some(&sf), 0.0, ChaCha8Rng::seed_from_u64(7));
    let ids2: std::collections::BTreeSet<_> =
        m2.swimmers().values().map(|s| s.id.clone()).collect();
    assert_eq!(ids, ids2);
}

#[test]
fn time_limit_tie_break_and_nature() {
    let sf = mit_00();
    let mut cfg = RescueConfig::mission();
    cfg.max_game_duration = 20.0;
    let mut m = RescueMgr::new(cfg, Some(&sf), 0.0, ChaCha8Rng::seed_from_u64(3));
    m.deploy_all(1.0);
    m.handle_node_report(&report("abe1", 64.7, -39.7)).unwrap();
    m.handle_node_report(&report("ben1", 4.7, -99.4)).unwrap();
    m.handle_rescue_request("vname=abe1", 2.0).unwrap();
    m.handle_rescue_request("vname=ben1", 2.0).unwrap();
    m.iterate(2.0);
    let p = m.take_postings();
    assert_eq!(values(&p, "RESCUED_SWIMMER").len(), 2);
    // Tie: UFRM_LEADER abe1 then tie.
    assert_eq!(values(&p, "UFRM_LEADER"), ["abe1", "tie"]);
    assert_eq!(values(&p, "UFRM_GAME_STATUS"), ["grp=1, grp=1"]);
    m.handle_xfound_swimmer("x=27, y=-58", 3.0).unwrap();
    assert_eq!(m.swimmers()["p03"].savior, "nature");
    m.take_postings();
    m.iterate(21.0);
    assert!(!m.finished(), "duration 20.0 is not > 20");
    m.iterate(21.2);
    assert!(m.finished());
    let p = m.take_postings();
    assert_eq!(values(&p, "UFRM_FINISHED"), ["true"]);
    // Equal counts (abe1, ben1, nature = 1 each): the first in name order wins the tie
    // because all rescues happened at the same time except nature's later one.
    assert_eq!(values(&p, "UFRM_WINNER"), ["abe1"]);
    assert_eq!(values(&p, "UFRM_LOSER"), ["nature"]);
}

#[test]
fn bad_mail_is_rejected_with_typed_errors() {
    let mut m = RescueMgr::new(RescueConfig::mission(), None, 0.0, ChaCha8Rng::seed_from_u64(0));
    assert!(matches!(
        m.handle_node_report("NAME=abe1,X=1"),
        Err(RescueMailError::InvalidNodeReport(_))
    ));
    assert!(matches!(m.handle_node_report("garbage"), Err(RescueMailError::InvalidNodeReport(_))));
    assert!(matches!(
        m.handle_rescue_request("vehicle=abe1", 1.0),
        Err(RescueMailError::NoVname { .. })
    ));
    m.handle_scout_request("vname=cal,tmate=abe", 1.0).unwrap();
    assert!(matches!(
        m.handle_rescue_request("vname=cal", 1.0),
        Err(RescueMailError::DoubleAgent { .. })
    ));
    assert!(matches!(
        m.handle_scout_request("vname=cal,tmate=ben", 1.0),
        Err(RescueMailError::DisloyalScout(_))
    ));
    assert!(matches!(
        m.handle_xswimmer_alert("type=boat, x=1, y=2", 1.0),
        Err(RescueMailError::BadSwimmerAlert { .. })
    ));
    assert!(matches!(
        m.handle_xswimmer_alert("type=reg, x=1", 1.0),
        Err(RescueMailError::BadSwimmerAlert { .. })
    ));
    m.handle_xswimmer_alert("type=reg, x=1, y=2", 1.0).unwrap();
    assert!(m.swimmers().contains_key("p01"));
    assert!(matches!(
        m.handle_xfound_swimmer("x=1", 1.0),
        Err(RescueMailError::BadFoundSwimmer(_))
    ));
}
