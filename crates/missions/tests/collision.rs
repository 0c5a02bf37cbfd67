//! uFldCollisionDetect on a scripted encounter set with hand-computed expected counts.
//!
//! Each pair lives 1000 m from every other pair (cross pairs are beyond the 30 m ignore range).
//! Vehicle A of a pair sits still at the pair origin with heading 0; vehicle B lies due east
//! of it at the scripted separation d (heading 260), so the range is exactly d. Separations
//! move in 0.25 m steps per round (exact in binary). Both vehicles report every round.
//!
//! Hand analysis with the mission ranges (collision 4, near miss 8, encounter 20, ignore 30,
//! swing 1):
//! | pair | separation path            | event?                                   | rank      |
//! |------|----------------------------|------------------------------------------|-----------|
//! | a/b  | 10 → 25 → 3.5 → 25         | opening first sets max_running=25 → yes  | collision |
//! | c/d  | 10 → 25 → 6 → 25           | yes, cpa 6                               | near_miss |
//! | e/f  | 10 → 25 → 12 → 25          | yes, cpa 12                              | clear     |
//! | g/h  | 10 → 29 → 22 → 29          | cpa 22 > 20: dropped                     | —         |
//! | i/j  | 25 → 1 → 29                | first approach: max_running=0 → never closing: no event (blind spot) | — |
//! | k/l  | 10 → 25 → 5 → 5.75 → 5.25 → 25 | 0.75 m swing keeps closing; running min overwritten by the later 5.25 | near_miss, cpa 5.25 |
//! | m/n  | 10 → 25 → 4 → 25           | 4 ≤ 4                                    | collision |
//! | o/p  | 10 → 25 → 8 → 25           | 8 ≤ 8                                    | near_miss |
//! | q/r  | 10 → 25 → 20 → 25          | 20 ≤ 20 (report range)                   | clear     |
//! | s/t  | 10 → 40 → 10 → 40          | leaves the ignore range: forgotten, but max_running=30 (set just before) survives → event cpa 10 | clear |
//! Totals: encounters 8 (a/b c/d e/f k/l m/n o/p q/r s/t), collisions 2, near misses 3.

use missions::{CollisionConfig, CollisionDetector, ContinuousCpa, Posting, Rank};

fn path(waypoints: &[f64]) -> Vec<f64> {
    let mut out = vec![waypoints[0]];
    for w in waypoints.windows(2) {
        let (a, b) = ((w[0] * 4.0) as i64, (w[1] * 4.0) as i64);
        let step = if b > a { 1 } else { -1 };
        let mut q = a;
        while q != b {
            q += step;
            out.push(q as f64 / 4.0);
        }
    }
    out
}

fn script() -> Vec<(&'static str, &'static str, Vec<f64>)> {
    vec![
        ("a", "b", path(&[10.0, 25.0, 3.5, 25.0])),
        ("c", "d", path(&[10.0, 25.0, 6.0, 25.0])),
        ("e", "f", path(&[10.0, 25.0, 12.0, 25.0])),
        ("g", "h", path(&[10.0, 29.0, 22.0, 29.0])),
        ("i", "j", path(&[25.0, 1.0, 29.0])),
        ("k", "l", path(&[10.0, 25.0, 5.0, 5.75, 5.25, 25.0])),
        ("m", "n", path(&[10.0, 25.0, 4.0, 25.0])),
        ("o", "p", path(&[10.0, 25.0, 8.0, 25.0])),
        ("q", "r", path(&[10.0, 25.0, 20.0, 25.0])),
        ("s", "t", path(&[10.0, 40.0, 10.0, 40.0])),
    ]
}

fn report(name: &str, x: f64, y: f64, hdg: f64, t: f64) -> String {
    format!("NAME={name},X={x},Y={y},SPD=1,HDG={hdg},TYPE=kayak,TIME={t}")
}

fn run() -> (CollisionDetector, Vec<Posting>, Vec<missions::CpaEvent>) {
    let mut det = CollisionDetector::new(CollisionConfig::mission());
    let pairs = script();
    let rounds = pairs.iter().map(|p| p.2.len()).max().unwrap();
    let mut posts = det.take_postings();
    let mut events = Vec::new();
    for r in 0..rounds {
        let t = r as f64 * 0.25;
        for (k, (a, b, seps)) in pairs.iter().enumerate() {
            let d = seps[r.min(seps.len() - 1)];
            let x0 = 1000.0 * k as f64;
            det.handle_node_report(&report(a, x0, 0.0, 0.0, t)).unwrap();
            det.handle_node_report(&report(b, x0 + d, 0.0, 260.0, t)).unwrap();
        }
        events.extend(det.iterate(true));
        posts.extend(det.take_postings());
    }
    (det, posts, events)
}

#[test]
fn scripted_encounters_hand_counted() {
    let (det, posts, events) = run();
    let t = det.totals();
    assert_eq!((t.encounters, t.collisions, t.near_misses), (8, 2, 3));
    let got: Vec<(String, f64, Rank)> =
        events.iter().map(|e| (format!("{}/{}", e.v1, e.v2), e.cpa, e.rank)).collect();
    let want = vec![
        ("a/b", 3.5, Rank::Collision),
        ("c/d", 6.0, Rank::NearMiss),
        ("e/f", 12.0, Rank::Clear),
        ("k/l", 5.25, Rank::NearMiss),
        ("m/n", 4.0, Rank::Collision),
        ("o/p", 8.0, Rank::NearMiss),
        ("q/r", 20.0, Rank::Clear),
        ("s/t", 10.0, Rank::Clear),
    ];
    let mut got_sorted = got.clone();
    got_sorted.sort_by(|a, b| a.0.cmp(&b.0));
    let want: Vec<(String, f64, Rank)> =
        want.into_iter().map(|(p, c, r)| (p.to_string(), c, r)).collect();
    assert_eq!(got_sorted, want);
    // Per vehicle: each event counts for both vehicles.
    let pv = det.per_vehicle();
    assert_eq!(pv["a"].collisions, 1);
    assert_eq!(pv["b"].collisions, 1);
    assert_eq!(pv["k"].near_misses, 1);
    assert!(!pv.contains_key("i") && !pv.contains_key("g"));
    // Postings: totals, flags and reports.
    let last_total = posts.iter().rfind(|p| p.var == "ENCOUNTER_TOTAL").and_then(|p| p.as_num());
    assert_eq!(last_total, Some(8.0));
    let collisions: Vec<f64> =
        posts.iter().filter(|p| p.var == "COLLISION").filter_map(|p| p.as_num()).collect();
    assert_eq!(collisions.len(), 2);
    let near: Vec<&str> =
        posts.iter().filter(|p| p.var == "NEAR_MISS").filter_map(|p| p.as_str()).collect();
    assert!(near.contains(&"vname1=k,vname2=l,cpa=5.25"), "{near:?}");
    assert!(near.contains(&"vname1=c,vname2=d,cpa=6"), "{near:?}");
    let reports: Vec<&str> =
        posts.iter().filter(|p| p.var == "UCD_REPORT").filter_map(|p| p.as_str()).collect();
    // Clear encounters are not reported (report_all_encounters = false).
    assert_eq!(reports.len(), 5);
    assert!(reports.contains(
        &"cpa=3.5,vname1=a,vname2=b,rank=collision, alpha=10, beta=90, ptype=star:star, xtype=fore:fore"
    ), "{reports:?}");
    assert_eq!(
        posts[0],
        Posting::str(
            "COLLISION_DETECT_PARAMS",
            "collision_range=4, near_miss_range=8, encounter_range=20"
        )
    );
}

#[test]
fn continuous_metric_has_no_blind_spot_and_true_minimum() {
    let pairs = script();
    let rounds = pairs.iter().map(|p| p.2.len()).max().unwrap();
    let mut cont = ContinuousCpa::new(CollisionConfig::mission(), 2 * pairs.len());
    let mut pos = vec![(0.0, 0.0); 2 * pairs.len()];
    for r in 0..rounds {
        for (k, (_, _, seps)) in pairs.iter().enumerate() {
            let d = seps[r.min(seps.len() - 1)];
            let x0 = 1000.0 * k as f64;
            pos[2 * k] = (x0, 0.0);
            pos[2 * k + 1] = (x0 + d, 0.0);
        }
        cont.update(&pos);
    }
    cont.finish();
    let t = cont.totals();
    // Differences from the MOOS monitor: i/j (cpa 1) is a collision; k/l uses the true
    // minimum 5 (still a near miss); g/h (22) is still outside the encounter range.
    assert_eq!((t.encounters, t.collisions, t.near_misses), (9, 3, 3));
    assert_eq!(cont.per_vehicle()[8].collisions, 1, "vehicle i");
    assert_eq!(cont.min_range_ever(), 1.0);
}

#[test]
fn bad_reports_are_typed_errors() {
    let mut det = CollisionDetector::new(CollisionConfig::mission());
    assert!(det.handle_node_report("NAME=a,X=1").is_err());
    assert!(det.handle_node_report("NAME=a,X=1,Y=2,SPD=abc,HDG=0").is_err());
    let e = det.handle_node_report("NAME=a,LAT=42.3,LON=-71.1,SPD=1,HDG=0").unwrap_err();
    assert!(e.to_string().contains("no X/Y"), "{e}");
}
