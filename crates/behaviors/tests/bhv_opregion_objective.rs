//! BHV_OpRegionV24 recovery objective against moos-ivp/golden/opregion_geometry_example.txt:
//! pav90 core (2 decimals), save 2 m, ownship at (70,10) heading 0 after having been inside,
//! helm iteration with `iter % 5 == 2` (50/50 coupling). The coupled, normalized function
//! must reproduce the printed grid (course 180..260 x speed 0, 0.4, 0.8, 1.2), and the range
//! cache the printed extremes and first/last hitting headings.

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext};
use behaviors::bhv::opregion::{OpRegionV24, KIND};
use behaviors::helm::ContactLedger;
use behaviors::info_buffer::InfoBuffer;
use behaviors::polygon::TurnCommitment;
use ivp_functions::IvPDomain;

use mmocic_tests::read_data as read_golden;

fn domain() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").expect("domain")
}

fn nav(info: &mut InfoBuffer, t: f64, x: f64, y: f64, h: f64) {
    info.set_now(t);
    info.set_double("NAV_X", x, t);
    info.set_double("NAV_Y", y, t);
    info.set_double("NAV_HEADING", h, t);
    info.set_double("NAV_SPEED", 1.2, t);
}

#[test]
fn recovery_objective_matches_golden_grid() {
    let text = read_golden("moos-ivp/golden/opregion_geometry_example.txt");
    let dom = domain();
    let mut b = OpRegionV24::new(BehaviorCore::new(KIND, dom.clone()));
    b.core_mut().set_param("pwt", "300").expect("pwt");
    for (p, v) in [
        ("core_poly", "pts={60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}"),
        ("save_dist", "2"),
        ("halt_dist", "15"),
    ] {
        assert_eq!(b.set_param(p, v), Ok(true), "{p}");
    }
    let ledger = ContactLedger::default();
    let mut info = InfoBuffer::new();
    nav(&mut info, 1.0, 50.0, 0.0, 45.0);
    let ctx =
        HelmContext { info: &info, iteration: 1, domain: &dom, ownship: "abe", contacts: &ledger };
    b.on_set_param_complete(&ctx);
    assert!(b.on_run_state(&ctx).is_none(), "inside: no function");
    assert!(b.save_poly_entry_made());

    // The golden does not print the heading (only that its ray misses the save polygon); any
    // heading whose turn mask keeps the hitting courses 160..281 gives the printed grid. 0 deg:
    // the closest hitting course is 281, a port turn, so starboard turns (1..179) are masked.
    nav(&mut info, 1.25, 70.0, 10.0, 0.0);
    let ctx =
        HelmContext { info: &info, iteration: 7, domain: &dom, ownship: "abe", contacts: &ledger };
    let f = b.on_run_state(&ctx).expect("recovery function");
    assert_eq!(f.pwt(), 300.0);
    let rec = b.last_recovery().expect("recovery info");
    assert_eq!(rec.weights, (50.0, 50.0));
    assert_eq!(rec.commitment, TurnCommitment::Left, "closest hitting heading 281 is to port");

    // Range cache extremes and the hitting headings.
    let line = text.lines().find(|l| l.starts_with("closest=")).expect("closest line");
    let num = |k: &str| -> f64 {
        let i = line.find(k).expect(k) + k.len();
        line[i..].split_whitespace().next().expect("v").trim_end_matches(';').parse().expect("f")
    };
    assert!((rec.cache.min_dist - num("closest=")).abs() < 6e-4, "{}", rec.cache.min_dist);
    assert!((rec.cache.max_dist - num("farthest=")).abs() < 6e-4, "{}", rec.cache.max_dist);
    let hits: Vec<usize> = rec.cache.hitting().collect();
    assert_eq!(hits.first().copied(), Some(num("first=") as usize));
    assert_eq!(hits.last().copied(), Some(num("last=") as usize));

    // The coupled function on the printed grid.
    let mut rows = 0;
    let speeds = [0, 4, 8, 12];
    for l in text.lines().skip_while(|l| !l.starts_with("recovery OF")).skip(1) {
        let l = l.trim();
        let Some(rest) = l.strip_prefix("crs=") else { break };
        let (crs, vals) = rest.split_once(':').expect("crs:");
        let crs: i32 = crs.trim().parse().expect("crs");
        let vals: Vec<f64> = vals.split_whitespace().map(|v| v.parse().expect("val")).collect();
        assert_eq!(vals.len(), speeds.len());
        for (j, want) in speeds.iter().zip(&vals) {
            let got = f.eval(&[crs, *j]);
            assert!((got - want).abs() < 6e-3, "crs={crs} spd_ix={j}: {got} vs {want}");
        }
        rows += 1;
    }
    assert!(rows >= 5, "grid rows read: {rows}");
}

#[test]
fn coupling_weights_cycle_with_the_helm_iteration() {
    let dom = domain();
    let mut b = OpRegionV24::new(BehaviorCore::new(KIND, dom.clone()));
    b.set_param("core_poly", "pts={0,0:100,0:100,100:0,100}").expect("core");
    b.set_param("save_dist", "0").expect("save");
    let ledger = ContactLedger::default();
    let mut info = InfoBuffer::new();
    nav(&mut info, 1.0, 50.0, 50.0, 90.0);
    let ctx =
        HelmContext { info: &info, iteration: 1, domain: &dom, ownship: "abe", contacts: &ledger };
    b.on_set_param_complete(&ctx);
    assert!(b.on_run_state(&ctx).is_none());
    let want = [(95.0, 5.0), (80.0, 20.0), (50.0, 50.0), (20.0, 80.0), (5.0, 95.0)];
    for it in 10..20u64 {
        let t = it as f64;
        // Outside to the east, heading away (east): a commitment is needed.
        nav(&mut info, t, 110.0, 50.0, 90.0);
        let ctx = HelmContext {
            info: &info,
            iteration: it,
            domain: &dom,
            ownship: "abe",
            contacts: &ledger,
        };
        let f = b.on_run_state(&ctx).expect("function");
        let rec = b.last_recovery().expect("rec");
        assert_eq!(rec.weights, want[(it % 5) as usize], "iteration {it}");
        assert_ne!(rec.commitment, TurnCommitment::None, "heading away needs a commitment");
        // The best course points back west.
        let best = (0..360)
            .max_by(|a, b| f.eval(&[*a, 8]).partial_cmp(&f.eval(&[*b, 8])).expect("finite"));
        let best = best.expect("best");
        assert!((225..=315).contains(&best), "best course {best}");
    }
}

/// Issue 12/19: an iteration at the position of the last recovery iteration reuses its range
/// cache (a pure function of the save polygon, ownship's x and y and the course values). Two
/// behaviors through the same iterations, one forgetting the cache before each, give the same
/// functions (encoded bytes) and the same recovery records (range cache, commitment, weights),
/// while ownship
/// holds its position for several iterations (turning) and then moves.
#[test]
fn range_cache_reuse_changes_nothing() {
    let dom = domain();
    let mk = || {
        let mut b = OpRegionV24::new(BehaviorCore::new(KIND, dom.clone()));
        b.set_param("core_poly", "pts={60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}")
            .expect("core");
        b.set_param("save_dist", "2").expect("save");
        b.set_param("halt_dist", "15").expect("halt");
        b
    };
    let (mut a, mut b) = (mk(), mk());
    let ledger = ContactLedger::default();
    let mut info = InfoBuffer::new();
    nav(&mut info, 1.0, 50.0, 0.0, 45.0);
    let ctx =
        HelmContext { info: &info, iteration: 1, domain: &dom, ownship: "abe", contacts: &ledger };
    a.on_set_param_complete(&ctx);
    b.on_set_param_complete(&ctx);
    assert!(a.on_run_state(&ctx).is_none() && b.on_run_state(&ctx).is_none(), "inside");
    let mut built = 0;
    for it in 2..40u64 {
        let t = 1.0 + it as f64 * 0.1;
        // Five iterations per position (NAV_X/Y at 2 Hz, the helm at 10 Hz), the heading
        // changing every iteration; -0.0 and 0.0 as a position too.
        let k = (it / 5) as f64;
        let (x, y) = if it / 5 == 3 {
            (70.0, if it % 2 == 0 { 0.0 } else { -0.0 })
        } else {
            (70.0 + k, 10.0 - k)
        };
        nav(&mut info, t, x, y, (it as f64 * 37.0) % 360.0);
        let ctx = HelmContext {
            info: &info,
            iteration: it,
            domain: &dom,
            ownship: "abe",
            contacts: &ledger,
        };
        b.forget_range_cache();
        let fa = a.on_run_state(&ctx);
        let fb = b.on_run_state(&ctx);
        let enc = |f: &Option<ivp_functions::IvPFunction>| {
            f.as_ref().map(|f| ivp_functions::encode(f).expect("encodes"))
        };
        assert_eq!(enc(&fa), enc(&fb), "iteration {it}: function");
        assert_eq!(a.last_recovery(), b.last_recovery(), "iteration {it}: recovery");
        built += usize::from(fa.is_some());
    }
    assert!(built >= 30, "recovery functions built: {built}");
}
