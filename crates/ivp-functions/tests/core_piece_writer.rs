//! Issue 19: the encoder's piece writer (per-function cache of interval texts, weights written
//! with packed stores) gives the text of the straightforward encoder it replaced
//! (`encode_reference`: `to_string` of every bound, `format_weight_reference` of every weight)
//! on every golden function and on random functions with repeated and conflicting intervals,
//! tie, zero, tiny and huge weights, 1 to 4 dimensions and domains beyond the cached indices.

mod core_common;

use ivp_functions::encoding::encode_reference;
use ivp_functions::pbox::Bound;
use ivp_functions::{decode, encode, EncodeError, IvPBox, IvPDomain, IvPFunction, PdMap};

/// SplitMix64: the random draws of this test.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn same(f: &IvPFunction) {
    let fast = encode(f);
    let slow = encode_reference(f);
    assert_eq!(fast, slow, "{} pieces", f.pdmap().len());
}

#[test]
fn issue_19_piece_writer_matches_reference_on_the_golden_functions() {
    let maps = core_common::golden_pdmaps();
    assert!(maps.len() > 10, "golden functions");
    for (case, m) in maps {
        let f = IvPFunction::new(m).with_pwt(10.0);
        assert!(encode(&f).is_ok(), "{case}");
        same(&f);
    }
    for r in core_common::read_csv_maps("encoder.csv") {
        let f = decode(&r["string"]).unwrap_or_else(|e| panic!("{}: {e}", r["case"]));
        same(&f);
    }
}

/// A weight of one of the kinds the writer treats apart.
fn weight(r: &mut SplitMix) -> f64 {
    let sign = if r.below(2) == 0 { 1.0 } else { -1.0 };
    sign * match r.below(10) {
        0 => 0.0,
        1 => (r.below(2_000_000) as f64 + 0.5) / 10_000.0,
        2 => r.unit() * 100.0,
        3 => r.unit() * 1e-4,
        4 => r.unit() * 1e4,
        5 => r.unit() * 1e9,
        6 => r.unit() * 1e16,
        7 => [1e19, 9.2233e14, 1.8447e15, 1e300][r.below(4) as usize],
        8 => (r.below(1000) as f64) / 100.0,
        _ => f64::from_bits(r.next() & !(0x7ffu64 << 52) | (r.below(0x7fe) + 1) << 52),
    }
}

fn random_function(r: &mut SplitMix, dom: &IvPDomain, degree: u8, pieces: usize) -> IvPFunction {
    let dim = dom.size();
    // A few intervals per dimension, reused by many pieces (as a grid is), and conflicting
    // ones with the same low index.
    let pool: Vec<Vec<Bound>> = (0..dim)
        .map(|d| {
            let n = i64::from(dom.points(d));
            (0..1 + r.below(12))
                .map(|_| {
                    let lo = r.below(n as u64) as i32;
                    let hi = lo + r.below((n - i64::from(lo)) as u64) as i32;
                    let (mut lo_incl, mut hi_incl) = (r.below(4) != 0, r.below(4) != 0);
                    if hi - lo < 2 {
                        (lo_incl, hi_incl) = (true, true);
                    }
                    Bound { lo, hi, lo_incl, hi_incl }
                })
                .collect()
        })
        .collect();
    // Degree 2 here: each piece degree 0 or 1 (pieces of different shapes in one map).
    let mut boxes = Vec::with_capacity(pieces);
    while boxes.len() < pieces {
        let degree = if degree == 2 { r.below(2) as u8 } else { degree };
        let wtc = usize::from(degree) * dim + 1;
        let bounds: Vec<Bound> = (0..dim)
            .map(|d| {
                let k = r.below(pool[d].len() as u64 + 1) as usize;
                if k < pool[d].len() {
                    pool[d][k]
                } else {
                    let n = dom.points(d) as u64;
                    let lo = r.below(n) as i32;
                    Bound { lo, hi: lo, lo_incl: true, hi_incl: true }
                }
            })
            .collect();
        let w: Vec<f64> = (0..wtc).map(|_| weight(r)).collect();
        if let Ok(b) = IvPBox::new(bounds, degree, w) {
            boxes.push(b);
        }
    }
    let m = PdMap::new(dom.clone(), boxes).expect("pieces in the domain");
    // Integral priority weights (the header's integer path) and fractional ones.
    let pwt = match r.below(3) {
        0 => r.below(1000) as f64,
        1 => r.below(100_000) as f64 / 1000.0,
        _ => r.unit() * 200.0,
    };
    IvPFunction::new(m).with_pwt(pwt)
}

#[test]
fn issue_19_piece_writer_matches_reference_on_random_functions() {
    let mut r = SplitMix(1919);
    let mut doms = Vec::new();
    let mut helm = IvPDomain::new();
    helm.add_var("course", 0.0, 359.0, 360).expect("course");
    helm.add_var("speed", 0.0, 3.0, 31).expect("speed");
    doms.push(helm);
    let mut wide = IvPDomain::new();
    // Beyond the writer's cached indices (1024) and its packed digits.
    wide.add_var("depth", 0.0, 5000.0, 5001).expect("depth");
    wide.add_var("speed", 0.0, 3.0, 31).expect("speed");
    doms.push(wide);
    let mut one = IvPDomain::new();
    one.add_var("x", 0.0, 1023.0, 1024).expect("x");
    doms.push(one);
    let mut four = IvPDomain::new();
    for (v, n) in [("a", 1100), ("b", 31), ("c", 31), ("d", 21)] {
        four.add_var(v, 0.0, 1.0, n).expect(v);
    }
    doms.push(four);
    let mut fractional = IvPDomain::new();
    // Negative, fractional and large domain bounds (the header's float path).
    fractional.add_var("x", -12.5, 37.25, 200).expect("x");
    fractional.add_var("y", -1e6, 1e6, 101).expect("y");
    fractional.add_var("z", 0.000_015, 0.123_456_7, 11).expect("z");
    doms.push(fractional);
    for k in 0..900 {
        let dom = &doms[k % doms.len()];
        let degree = (k / doms.len() % 3) as u8;
        let pieces = 1 + r.below(if k % 7 == 0 { 3000 } else { 200 }) as usize;
        same(&random_function(&mut r, dom, degree, pieces));
    }
}

#[test]
fn issue_19_piece_writer_reports_a_non_finite_weight_as_the_reference_does() {
    let mut dom = IvPDomain::new();
    dom.add_var("course", 0.0, 359.0, 360).expect("course");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let b = |w: f64| {
            IvPBox::new(
                vec![Bound { lo: 3, hi: 9, lo_incl: true, hi_incl: false }],
                1,
                vec![1.5, w],
            )
            .expect("box")
        };
        let m = PdMap::new(dom.clone(), vec![b(2.0), b(bad)]).expect("map");
        let f = IvPFunction::new(m);
        let e = encode(&f).expect_err("not finite");
        assert!(matches!(e, EncodeError::NonFinite { piece: 1, weight: 1, .. }), "{e}");
        // (Compared as text: a NaN is not equal to itself.)
        assert_eq!(format!("{:?}", Err::<String, _>(e)), format!("{:?}", encode_reference(&f)));
    }
}

#[test]
fn issue_19_header_numbers_match_compact_fixed5() {
    let mut r = SplitMix(5);
    let check = |x: f64| {
        let (fast, reference) = ivp_functions::encoding::compact5_pair(x);
        assert_eq!(fast, reference, "{x:e} (bits {:#018x})", x.to_bits());
    };
    for x in [0.0, -0.0, 1.0, -1.0, 359.0, 3.0, 1e15, 9.2e18, 9.3e18, -9.3e18, 1e300, 0.5, 1e-6] {
        check(x);
    }
    for _ in 0..200_000 {
        let k = r.next() >> (r.below(64) as u32);
        let signed = if r.below(2) == 0 { k as f64 } else { -(k as f64) };
        check(signed);
        check(signed / 1000.0);
        check(f64::from_bits(r.next() & !(0x7ffu64 << 52) | (r.below(0x7fe) + 1) << 52));
    }
}

/// The interval texts stay from one encoded function to the next when the domain's layout is
/// the same (the helm's case) and start afresh when it is not: functions of two layouts with
/// the same total slot count (10 x 20 and 20 x 10 points), of a 3-D and a 1-D domain, and of
/// the same layout with conflicting intervals (same low index, other high index or flags),
/// encoded alternately, each gives the reference text.
#[test]
fn issue_19_interval_texts_kept_across_functions_match_reference() {
    let mut r = SplitMix(4242);
    let mk = |vars: &[(&str, u32)]| {
        let mut d = IvPDomain::new();
        for (v, n) in vars {
            d.add_var(v, 0.0, f64::from(*n - 1), *n).expect("var");
        }
        d
    };
    let doms = [
        mk(&[("x", 10), ("y", 20)]),
        mk(&[("x", 20), ("y", 10)]),
        mk(&[("x", 10), ("y", 20), ("z", 3)]),
        mk(&[("x", 200)]),
        mk(&[("course", 360), ("speed", 31)]),
    ];
    for k in 0..600 {
        let dom = &doms[(k * 7 + k / 5) % doms.len()];
        let degree = (k % 2) as u8;
        let pieces = 1 + r.below(60) as usize;
        same(&random_function(&mut r, dom, degree, pieces));
    }
}
