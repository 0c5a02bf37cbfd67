//! Builder API behavior: typed errors naming the bad parameter, MOOS-IvP setter semantics,
//! reflector parameter strings, and structural properties (every grid point covered once,
//! pieces reproduce the samples) over random inputs.

use ivp_functions::builders::{
    couple, pieces_from_samples, Aof, AofIndex, AofNative, BuildError, Reflector, ReflectorParams,
    ZaicHdg, ZaicHeq, ZaicLeq, ZaicPeak, ZaicSpd, ZaicVector, SAMPLE_TOLERANCE,
};
use ivp_functions::{IvPDomain, IvPFunction};
use proptest::prelude::*;

fn helm() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap()
}

fn param_of(e: &BuildError) -> Option<(&'static str, &str)> {
    match e {
        BuildError::InvalidParam { builder, param, .. } => Some((builder, param.as_str())),
        _ => None,
    }
}

/// Number of pieces covering every grid point of a function's domain.
fn coverage(f: &IvPFunction) -> Vec<usize> {
    let dom = f.domain();
    let dims: Vec<i32> = (0..dom.size()).map(|d| dom.points(d) as i32).collect();
    let total: usize = dims.iter().map(|&n| n as usize).product();
    let mut out = Vec::with_capacity(total);
    let mut p = vec![0i32; dims.len()];
    for _ in 0..total {
        out.push(f.pdmap().covering_count(&p));
        for d in 0..p.len() {
            p[d] += 1;
            if p[d] < dims[d] {
                break;
            }
            p[d] = 0;
        }
    }
    out
}

#[test]
fn unknown_variable_is_named() {
    let e = ZaicPeak::new(&helm(), "depth").unwrap_err();
    assert_eq!(e, BuildError::UnknownVariable { builder: "ZAIC_PEAK", var: "depth".into() });
    assert!(matches!(ZaicHdg::new(&helm(), "x"), Err(BuildError::UnknownVariable { .. })));
    assert!(matches!(ZaicSpd::new(&helm(), "x"), Err(BuildError::UnknownVariable { .. })));
    assert!(matches!(ZaicLeq::new(&helm(), "x"), Err(BuildError::UnknownVariable { .. })));
    assert!(matches!(ZaicVector::new(&helm(), "x"), Err(BuildError::UnknownVariable { .. })));
}

#[test]
fn peak_min_ge_max_poisons_like_moos() {
    let mut z = ZaicPeak::new(&helm(), "speed").unwrap();
    let e = z.set_min_max_util(50.0, 50.0, 0).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_PEAK", "minutil")));
    // MOOS-IvP: m_state_ok = false, no function afterwards even with good values.
    z.set_min_max_util(0.0, 100.0, 0).unwrap();
    assert!(matches!(z.extract(), Err(BuildError::StateNotOk { builder: "ZAIC_PEAK", .. })));
}

#[test]
fn peak_clamps_and_records_warnings() {
    let mut z = ZaicPeak::new(&helm(), "speed").unwrap();
    z.set_base_width(-1.0, 0).unwrap();
    z.set_peak_width(-1.0, 0).unwrap();
    z.set_min_max_util(10.0, 60.0, 0).unwrap();
    z.set_summit_delta(500.0, 0).unwrap();
    let c = z.component(0).unwrap();
    assert_eq!((c.basewidth, c.peakwidth, c.summitdelta), (0.0, 0.0, 50.0));
    assert_eq!(z.warnings().len(), 3);
    assert!(z.extract().is_ok());
}

#[test]
fn peak_rejects_non_finite_and_bad_index() {
    let mut z = ZaicPeak::new(&helm(), "speed").unwrap();
    let e = z.set_summit(f64::NAN, 0).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_PEAK", "summit")));
    let mut z = ZaicPeak::new(&helm(), "speed").unwrap();
    let e = z.set_summit(1.0, 3).unwrap_err();
    assert_eq!(e, BuildError::ComponentIndex { builder: "ZAIC_PEAK", index: 3, count: 1 });
}

#[test]
fn peak_sum_versus_max() {
    let dom = helm();
    let mut z = ZaicPeak::new(&dom, "course").unwrap();
    z.set_params(45.0, 0.0, 180.0, 50.0, 0.0, 100.0, 0).unwrap();
    let ix = z.add_component();
    z.set_params(90.0, 30.0, 180.0, 5.0, 0.0, 20.0, ix).unwrap();
    z.set_value_wrap(true);
    let sum = z.sample_values(false);
    let max = z.sample_values(true);
    // behaviors.md §8.3 example values of the summed waypoint course function: heading 30,
    // bearing 90 -> course 90 = 112.5 (a different pair than here; check the rule instead).
    assert!(sum.iter().zip(&max).all(|(s, m)| s >= m));
    assert!((sum[45] - (100.0 + z_component_value(90.0, 30.0, 5.0, 20.0, 45.0))).abs() < 1e-9);
}

/// One ZAIC_PEAK component with basewidth 180, minutil 0, evaluated on course (wrap).
fn z_component_value(summit: f64, pw: f64, sd: f64, max: f64, x: f64) -> f64 {
    let d = (summit - x).abs().min(360.0 - (summit - x).abs());
    if d <= pw {
        max - sd / pw * d
    } else {
        let edge = max - sd;
        edge - edge / 180.0 * (d - pw)
    }
}

#[test]
fn waypoint_example_of_behaviors_spec() {
    // behaviors.md §8.3: os heading 30, bearing 90 -> course 90 = 112.5, 60 = 98.3, 270 = 7.5.
    let mut z = ZaicPeak::new(&helm(), "course").unwrap();
    z.set_params(90.0, 0.0, 180.0, 50.0, 0.0, 100.0, 0).unwrap();
    let ix = z.add_component();
    z.set_params(30.0, 30.0, 180.0, 5.0, 0.0, 20.0, ix).unwrap();
    z.set_value_wrap(true);
    let f = z.extract_with(false).unwrap();
    assert!((f.eval(&[90]) - 112.5).abs() < 1e-9);
    assert!((f.eval(&[60]) - 98.3333333333).abs() < 1e-3);
    assert!((f.eval(&[270]) - 7.5).abs() < 1e-9);
}

#[test]
fn hdg_setters() {
    let dom = helm();
    let mut z = ZaicHdg::new(&dom, "course").unwrap();
    z.set_summit(370.0).unwrap(); // taken modulo 360
    let e = z.set_min_max_util(120.0, 0.0, 100.0).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_HDG", "lminutil")));
    let e = z.set_min_max_util(100.0, 100.0, 100.0).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_HDG", "maxutil")));
    // Deviation check: highdelta 180 never yields NaN.
    z.set_params(10.0, 180.0, 180.0, 20.0, 20.0, 0.0, 0.0, 100.0).unwrap();
    let f = z.extract().unwrap();
    assert!(f.is_finite());
    assert_eq!(coverage(&f), vec![1; 360]);
    let small = IvPDomain::from_moos_string("course,0,90,91").unwrap();
    let mut z = ZaicHdg::new(&small, "course").unwrap();
    let e = z.set_summit(200.0).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_HDG", "summit")));
}

#[test]
fn hdg_replaces_bad_domain() {
    let dom = IvPDomain::from_moos_string("course,-180,180,361").unwrap();
    let z = ZaicHdg::new(&dom, "course").unwrap();
    assert!(z.domain_replaced());
    let f = z.extract().unwrap();
    assert_eq!(f.domain().to_moos_string(), "course,0,359,360");
}

#[test]
fn spd_clamps_and_reports_adjustment() {
    let dom = helm();
    let mut z = ZaicSpd::new(&dom, "speed").unwrap();
    let adjusted = z.set_params(9.0, -1.0, 12.0, 500.0, 40.0, 0.0, 0.0, 100.0).unwrap();
    assert!(adjusted);
    let (d, r) = z.control_points();
    assert_eq!(d, vec![0, 30]);
    assert_eq!(r, vec![0.0, 100.0]);
    let e = z.set_med_speed(f64::INFINITY).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_SPD", "med_spd")));
}

#[test]
fn leq_heq_validation() {
    let dom = helm();
    let mut z = ZaicLeq::new(&dom, "speed").unwrap();
    let e = z.set_basewidth(-0.5).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_LEQ", "basewidth")));
    assert!(matches!(z.extract(), Err(BuildError::StateNotOk { .. })));
    let mut z = ZaicHeq::new(&dom, "speed").unwrap();
    let e = z.set_min_max_util(5.0, 1.0).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_HEQ", "minutil")));
}

#[test]
fn heq_top_leaves_last_index_uncovered_as_moos() {
    let mut z = ZaicHeq::new(&helm(), "speed").unwrap();
    z.set_summit(3.0).unwrap();
    z.set_basewidth(1.0).unwrap();
    let f = z.extract().unwrap();
    let cov = coverage(&f);
    assert_eq!(cov[30], 0);
    assert!(cov[..30].iter().all(|&c| c == 1));
}

#[test]
fn leq_summit_at_zero_leaves_index_zero_uncovered_as_moos() {
    // The public ZAIC_LEQ source builds its first piece only if the summit index is > 0.
    let mut z = ZaicLeq::new(&helm(), "speed").unwrap();
    z.set_summit(0.0).unwrap();
    z.set_basewidth(0.5).unwrap();
    let f = z.extract().unwrap();
    let cov = coverage(&f);
    assert_eq!(cov[0], 0);
    assert!(cov[1..].iter().all(|&c| c == 1));
    assert!((f.eval(&[1]) - 80.0).abs() < 1e-9);
}

#[test]
fn vector_validation() {
    let dom = helm();
    let mut z = ZaicVector::new(&dom, "speed").unwrap();
    let e = z.set_domain_vals(&[5.0, 1.0]).unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_Vector", "domain_vals")));
    z.set_domain_vals(&[0.0, 1.0, 2.0]).unwrap();
    z.set_range_vals(&[1.0, 2.0]).unwrap();
    let e = z.extract().unwrap_err();
    assert_eq!(param_of(&e), Some(("ZAIC_Vector", "range_vals")));
    // One distinct index only: no function (the original needs two merged points).
    let one = IvPDomain::from_moos_string("x,0,0,1").unwrap();
    let mut z = ZaicVector::new(&one, "x").unwrap();
    z.set_domain_vals(&[0.0]).unwrap();
    z.set_range_vals(&[3.0]).unwrap();
    assert!(matches!(z.extract(), Err(BuildError::NoFunction { .. })));
}

#[test]
fn coupler_rejects_bad_inputs() {
    let dom = helm();
    let mk = |v: &str| {
        let mut z = ZaicPeak::new(&dom, v).unwrap();
        z.set_params(1.0, 0.5, 0.5, 0.0, 0.0, 100.0, 0).unwrap();
        z.extract().unwrap()
    };
    let e = couple(mk("course"), mk("speed"), 0.0, 50.0).unwrap_err();
    assert_eq!(param_of(&e), Some(("OF_Coupler", "weight1")));
    let e = couple(mk("speed"), mk("speed"), 50.0, 50.0).unwrap_err();
    assert!(matches!(e, BuildError::NoFunction { builder: "OF_Coupler", .. }));
    let f = couple(mk("course"), mk("speed"), 50.0, 50.0).unwrap();
    assert_eq!(f.domain().to_moos_string(), "course,0,359,360:speed,0,3,31");
    assert_eq!(coverage(&f), vec![1; 360 * 31]);
}

fn bump(v: &[f64]) -> f64 {
    let ad = (v[0] - 200.0).abs();
    let dc = ad.min(360.0 - ad);
    let ds = v[1] - 2.5;
    100.0 * (-(dc * dc / 4050.0 + ds * ds / 2.0)).exp()
}

#[test]
fn reflector_param_errors_name_the_parameter() {
    let dom = helm();
    let mut r = Reflector::new(&dom).unwrap();
    let e = r.set_params("uniform_piece = discrete @ course:3,speed:3 # bogus = 1").unwrap_err();
    assert_eq!(e, BuildError::UnknownParam { builder: "OF_Reflector", param: "bogus".into() });
    for (s, p) in [
        ("uniform_amount = 0", "uniform_amount"),
        ("uniform_amount = many", "uniform_amount"),
        ("uniform_piece = discrete @ course:3", "uniform_piece"),
        ("uniform_piece = discrete @ course:0,speed:3", "uniform_piece"),
        ("uniform_piece = native @ course:0.2,speed:3", "uniform_piece"),
        ("uniform_piece = weird @ course:3,speed:3", "uniform_piece"),
        ("refine_region = course:10:20,speed:0:5", "refine_region"),
        ("plateau_region = native @ course:500:600,speed:all", "plateau_region"),
        ("strict_range = maybe", "strict_range"),
        ("smart_thresh = -1", "smart_thresh"),
    ] {
        let mut r = Reflector::new(&dom).unwrap();
        let e = r.set_params(s).unwrap_err();
        assert_eq!(param_of(&e).map(|x| x.1), Some(p), "{s}: {e}");
    }
    // Items that do not split into exactly two parts are skipped; case does not matter.
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params("UNIFORM_PIECE = Discrete @ Course:30,Speed:10 # a=b=c # junk").unwrap();
    assert_eq!(r.params().uniform_piece, Some(vec![30, 10]));
}

#[test]
fn reflector_pairs_and_grid_strings() {
    let dom = helm();
    let p = ReflectorParams::parse(
        &dom,
        "uniform_grid=course:9,speed:6 # uniform_piece=discrete@course:3,speed:3",
    )
    .unwrap();
    // Native 6 m/s is clipped to 3.0 -> 30 points (as MOOS-IvP, not capped at 31).
    assert_eq!(p.uniform_grid, Some(vec![9, 30]));
    let mut r = Reflector::new(&dom).unwrap();
    // As MOOS-IvP: a piece may come before its region, but two pieces in a row are refused.
    r.set_params("refine_piece = discrete @ course:3,speed:3").unwrap();
    let e = r.set_params("refine_piece = discrete @ course:3,speed:3").unwrap_err();
    assert_eq!(param_of(&e).map(|x| x.1), Some("refine_piece"));
    let f = {
        *r.params_mut() = p;
        r.build(&AofNative(bump), true).unwrap()
    };
    assert_eq!(f.pdmap().gel_box(), &[8, 29]);
    assert_eq!(f.pdmap().len(), 120 * 11);
}

#[test]
fn reflector_eval_box_fallback_and_known_max_plateau() {
    struct A;
    impl Aof for A {
        fn eval(&self, index: &[i32], _native: &[f64]) -> f64 {
            if index[0] < 5 {
                0.0
            } else {
                f64::from(index[0])
            }
        }
        fn eval_box(&self, _index: &[i32], _native: &[f64]) -> f64 {
            7.0
        }
        fn known_max(&self) -> Option<f64> {
            Some(50.0)
        }
    }
    let dom = IvPDomain::from_moos_string("x,0,20,21").unwrap();
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params("uniform_piece = discrete @ x:5 # plateau_region = discrete @ x:12:14").unwrap();
    let f = r.build(&A, false).unwrap();
    assert_eq!(coverage(&f), vec![1; 21]);
    // [0,4] is fitted to the evalBox fallback (7 everywhere).
    assert!((f.eval(&[2]) - 7.0).abs() < 1e-12);
    // The plateau piece is last and constant at the known max.
    let last = f.pdmap().boxes().last().unwrap();
    assert_eq!((last.bound(0).lo, last.bound(0).hi), (12, 14));
    assert_eq!(last.weights(), &[0.0, 50.0]);
}

#[test]
fn reflector_smart_is_deterministic_with_full_queue() {
    let dom = helm();
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params("uniform_amount = 100 # smart_amount = 400 # queue_levels = 3").unwrap();
    let a = r.build(&AofNative(bump), true).unwrap();
    let b = r.build(&AofNative(bump), true).unwrap();
    assert_eq!(a.pdmap().boxes(), b.pdmap().boxes());
    assert_eq!(coverage(&a), vec![1; 360 * 31]);
    assert!(a.pdmap().len() > 100);
}

#[test]
fn reflector_auto_peak_isolates_the_maximum() {
    let dom = helm();
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params("uniform_piece = discrete @ course:30,speed:8 # auto_peak = true").unwrap();
    let f = r.build(&AofNative(bump), false).unwrap();
    assert_eq!(coverage(&f), vec![1; 360 * 31]);
    let best = f.pdmap().boxes().iter().max_by(|x, y| x.max_val().total_cmp(&y.max_val())).unwrap();
    assert!(best.is_point(), "best piece {:?}", best.bounds());
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params(
        "uniform_piece = discrete @ course:30,speed:8 # auto_peak = true # auto_peak_max_pcs = 3",
    )
    .unwrap();
    assert_eq!(r.create_count(&AofNative(bump)).unwrap(), 12 * 4 + 3);
}

#[test]
fn reflector_index_closure_and_degree_zero() {
    let dom = IvPDomain::from_moos_string("x,0,9,10:y,0,4,5").unwrap();
    let aof = AofIndex(|p: &[i32]| f64::from(p[0] * 2 + p[1]));
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params("uniform_piece = discrete @ x:10,y:5").unwrap();
    let f = r.build(&aof, false).unwrap();
    // A plane is reproduced exactly by one linear piece.
    assert_eq!(f.pdmap().len(), 1);
    assert!((f.eval(&[7, 3]) - 17.0).abs() < 1e-12);
    r.set_degree(0).unwrap();
    let f = r.build(&aof, false).unwrap();
    assert_eq!(f.pdmap().boxes()[0].degree(), 0);
    assert!(r.set_degree(2).is_err());
}

#[test]
fn reflector_refuses_non_finite_aof() {
    let dom = helm();
    let r = Reflector::new(&dom).unwrap();
    let e = r.build(&AofNative(|_v: &[f64]| f64::NAN), true).unwrap_err();
    assert!(matches!(e, BuildError::NoFunction { builder: "OF_Reflector", .. }));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn peak_pieces_cover_once_and_follow_samples(
        summit in -50.0f64..400.0,
        pw in 0.0f64..60.0,
        bw in 0.0f64..120.0,
        sd in 0.0f64..80.0,
        minu in -20.0f64..50.0,
        span in 1.0f64..200.0,
        wrap: bool,
        insist: bool,
    ) {
        let dom = helm();
        let mut z = ZaicPeak::new(&dom, "course").unwrap();
        z.set_params(summit, pw, bw, sd, minu, minu + span, 0).unwrap();
        z.set_value_wrap(wrap);
        z.set_summit_insist(insist);
        let samples = z.sample_values(true);
        let f = z.extract().unwrap();
        prop_assert_eq!(coverage(&f), vec![1; 360]);
        for (i, v) in samples.iter().enumerate() {
            let got = f.eval(&[i as i32]);
            prop_assert!((got - v).abs() <= 10.0 * SAMPLE_TOLERANCE + 1e-9 * v.abs().max(1.0),
                "ix {} got {} sample {}", i, got, v);
        }
    }

    #[test]
    fn hdg_pieces_cover_once(
        summit in 0.0f64..359.0,
        ld in 0.0f64..179.0,
        hd in 0.0f64..179.0,
        lu in 0.0f64..100.0,
        hu in 0.0f64..100.0,
    ) {
        let dom = helm();
        let mut z = ZaicHdg::new(&dom, "course").unwrap();
        z.set_params(summit, ld, hd, lu, hu, 0.0, 0.0, 100.0).unwrap();
        let f = z.extract().unwrap();
        prop_assert!(f.is_finite());
        prop_assert_eq!(coverage(&f), vec![1; 360]);
    }

    #[test]
    fn sampled_pieces_partition(v in proptest::collection::vec(-100.0f64..100.0, 1..80)) {
        let p = pieces_from_samples(&v, SAMPLE_TOLERANCE);
        let mut cov = vec![0; v.len()];
        for q in &p {
            for i in q.lo..=q.hi {
                cov[i as usize] += 1;
            }
            // End points are interpolated exactly (up to rounding).
            prop_assert!((q.eval(q.lo) - v[q.lo as usize]).abs() <= 1e-9 * v[q.lo as usize].abs().max(1.0));
            prop_assert!((q.eval(q.hi) - v[q.hi as usize]).abs() <= 1e-9 * v[q.hi as usize].abs().max(1.0));
        }
        prop_assert_eq!(cov, vec![1; v.len()]);
    }

}

proptest! {
    // Each case checks all 11160 grid points; keep the count modest.
    #![proptest_config(ProptestConfig::with_cases(16))]

    #[test]
    fn reflector_partitions_the_domain(
        ce in 1i32..200,
        se in 1i32..31,
        rlo in 0i32..300,
        rlen in 0i32..59,
        slo in 0i32..25,
        slen in 0i32..5,
        smart in 0u32..40,
        plateau: bool,
    ) {
        let dom = helm();
        let mut r = Reflector::new(&dom).unwrap();
        let mut s = format!("uniform_piece = discrete @ course:{ce},speed:{se} # smart_amount = {smart}");
        s.push_str(&format!(" # refine_region = discrete @ course:{}:{}, speed:{}:{}", rlo, rlo + rlen, slo, slo + slen));
        s.push_str(" # refine_piece = discrete @ course:1,speed:1");
        if plateau {
            s.push_str(&format!(" # plateau_region = discrete @ course:{}:{}, speed:{}:{}", rlo + 10, rlo + 40, slo, slo + 3));
            s.push_str(" # basin_region = discrete @ course:0:20, speed:all");
        }
        r.set_params(&s).unwrap();
        let f = r.build(&AofNative(bump), true).unwrap();
        prop_assert_eq!(coverage(&f), vec![1; 360 * 31]);
        prop_assert!(f.is_finite());
    }
}

#[test]
fn builders_are_send_and_sync() {
    fn ok<T: Send + Sync>() {}
    ok::<Reflector>();
    ok::<ReflectorParams>();
    ok::<ZaicPeak>();
    ok::<ZaicHdg>();
    ok::<ZaicSpd>();
    ok::<ZaicLeq>();
    ok::<ZaicHeq>();
    ok::<ZaicVector>();
    ok::<BuildError>();
    // One parsed reflector shared by threads, each with its own AOF.
    let dom = helm();
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params("uniform_piece = discrete @ course:10,speed:5").unwrap();
    let counts: Vec<usize> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..3)
            .map(|k| {
                let r = &r;
                s.spawn(move || {
                    let aof = AofNative(move |v: &[f64]| v[0] * f64::from(k) + v[1]);
                    r.build(&aof, true).unwrap().pdmap().len()
                })
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(counts, vec![36 * 7; 3]);
}
