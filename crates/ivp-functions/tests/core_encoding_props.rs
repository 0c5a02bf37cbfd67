//! Property tests of the string encoding (ivp.md §9): decode(encode(f)) evaluates like `f` at
//! every grid point, re-encoding is stable, and the decoder and domain parsers never panic on
//! arbitrary input (fuzz-style).

use ivp_functions::{
    decode, encode, packetize, unpacketize, Bound, IvPBox, IvPDomain, IvPFunction, PdMap,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random 1-D or 2-D function: pieces are a random grid tiling (so bounds may be exclusive
/// on shared edges), weights from `wgen`.
fn random_function(seed: u64, wgen: &dyn Fn(&mut ChaCha8Rng) -> f64) -> IvPFunction {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut dom = IvPDomain::new();
    dom.add_var("course", 0.0, 359.0, rng.gen_range(2..40)).unwrap();
    if rng.gen_bool(0.6) {
        dom.add_var("speed", 0.0, 3.0, rng.gen_range(2..12)).unwrap();
    }
    let dim = dom.size();
    // Cut points per dimension.
    let cuts: Vec<Vec<i32>> = (0..dim)
        .map(|d| {
            let n = dom.points(d) as i32;
            let mut c: Vec<i32> = (1..n).filter(|_| rng.gen_bool(0.3)).collect();
            c.insert(0, 0);
            c.push(n);
            c
        })
        .collect();
    let mut boxes = Vec::new();
    let mut idx = vec![0usize; dim];
    loop {
        let mut bounds = Vec::new();
        for d in 0..dim {
            let (a, b) = (cuts[d][idx[d]], cuts[d][idx[d] + 1] - 1);
            // Optionally express [a, b] as (a-1, b] or [a, b+1) with exclusive ends.
            let mut bd = Bound::incl(a, b);
            if a > 0 && rng.gen_bool(0.2) {
                bd.lo = a - 1;
                bd.lo_incl = false;
            }
            if b + 1 < dom.points(d) as i32 && rng.gen_bool(0.2) {
                bd.hi = b + 1;
                bd.hi_incl = false;
            }
            bounds.push(bd);
        }
        let w: Vec<f64> = (0..=dim).map(|_| wgen(&mut rng)).collect();
        boxes.push(IvPBox::new(bounds, 1, w).unwrap());
        let mut d = dim;
        let mut more = false;
        while d > 0 {
            d -= 1;
            if idx[d] + 2 < cuts[d].len() {
                idx[d] += 1;
                more = true;
                break;
            }
            idx[d] = 0;
        }
        if !more {
            break;
        }
    }
    let mut m = PdMap::new(dom, boxes).unwrap();
    let gel = (0..dim).map(|d| rng.gen_range(0..m.domain().points(d) as i32)).collect();
    m.set_gel_box(gel).unwrap();
    let mut f = IvPFunction::new(m).with_pwt(f64::from(rng.gen_range(0..2000)) * 0.5);
    if rng.gen_bool(0.5) {
        f.set_context(format!("{}:bhv_{}", rng.gen_range(0..1000), rng.gen_range(0..50)));
    }
    f
}

fn all_points(dom: &IvPDomain) -> Vec<Vec<i32>> {
    let mut out = vec![vec![]];
    for d in 0..dom.size() {
        out = out
            .into_iter()
            .flat_map(|p| (0..dom.points(d) as i32).map(move |i| [p.clone(), vec![i]].concat()))
            .collect();
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Halves are exact in the 4-decimal format and in the original's digit-by-digit reader:
    /// values must be identical.
    #[test]
    fn roundtrip_is_exact_for_representable_weights(seed in any::<u64>()) {
        let f = random_function(seed, &|r| f64::from(r.gen_range(-400..400)) * 0.5);
        let s = encode(&f).unwrap();
        let g = decode(&s).unwrap();
        prop_assert_eq!(g.pwt(), f.pwt());
        prop_assert_eq!(g.context(), f.context());
        prop_assert_eq!(g.pdmap().gel_box(), f.pdmap().gel_box());
        for p in all_points(f.domain()) {
            prop_assert_eq!(g.eval(&p).to_bits(), f.eval(&p).to_bits(), "point {:?}", p);
            prop_assert_eq!(g.eval_covered(&p).is_some(), f.eval_covered(&p).is_some());
        }
        prop_assert_eq!(encode(&g).unwrap(), s);
    }

    /// Arbitrary weights: equal up to the 4-decimal rounding, and re-encoding is stable.
    #[test]
    fn roundtrip_within_encoding_precision(seed in any::<u64>()) {
        let f = random_function(seed, &|r| r.gen_range(-1000.0..1000.0));
        let s = encode(&f).unwrap();
        let g = decode(&s).unwrap();
        for p in all_points(f.domain()) {
            let tol = 0.5e-4 * (1.0 + p.iter().map(|&x| f64::from(x)).sum::<f64>()) + 1e-9;
            prop_assert!((g.eval(&p) - f.eval(&p)).abs() <= tol, "point {:?}: {} vs {}", p, g.eval(&p), f.eval(&p));
        }
        let s2 = encode(&g).unwrap();
        prop_assert_eq!(encode(&decode(&s2).unwrap()).unwrap(), s2);
        let id = format!("bhv^{}", seed % 100);
        let pk = packetize(&s, &id, 200).unwrap();
        prop_assert_eq!(unpacketize(&pk).unwrap(), s);
    }

    /// Random bytes never panic the decoder or the domain parsers.
    #[test]
    fn decoder_never_panics_on_random_text(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let s = String::from_utf8_lossy(&bytes);
        let _ = decode(&s);
        let _ = IvPDomain::from_moos_string(&s);
        let _ = IvPDomain::parse_helm_entry(&s);
        let _ = unpacketize(&[s.as_ref()]);
    }

    /// Mutations of a valid encoding (the hard case for a hand-written parser) never panic,
    /// and whatever decodes re-encodes.
    #[test]
    fn decoder_never_panics_on_mutated_encodings(seed in any::<u64>(), muts in proptest::collection::vec((any::<u16>(), 0u8..4, any::<u8>()), 1..6)) {
        let f = random_function(seed, &|r| r.gen_range(-50.0..50.0));
        let mut b = encode(&f).unwrap().into_bytes();
        let alphabet = b"0123456789,.;:-XHDGFP ";
        for (pos, kind, c) in muts {
            if b.is_empty() { break; }
            let i = pos as usize % b.len();
            let ch = alphabet[c as usize % alphabet.len()];
            match kind {
                0 => b[i] = ch,
                1 => b.insert(i, ch),
                2 => { b.remove(i); }
                _ => b.truncate(i),
            }
        }
        let s = String::from_utf8_lossy(&b);
        if let Ok(g) = decode(&s) {
            let _ = encode(&g);
            for p in all_points(g.domain()).iter().take(50) {
                let _ = g.eval(p);
            }
        }
    }

    /// Random domain-like strings never panic, and valid ones round-trip.
    #[test]
    fn domain_strings_never_panic(name in "[a-z]{0,5}", lo in -1000i32..1000, span in -5i32..1000, pts in 0u32..2000, sep in prop::sample::select(vec![',', ':', ';'])) {
        let hi = lo + span;
        let s = format!("{name}{sep}{lo}{sep}{hi}{sep}{pts}");
        let r = IvPDomain::from_moos_string(&s);
        if let Ok(d) = &r {
            prop_assert_eq!(IvPDomain::from_moos_string(&d.to_moos_string()).unwrap(), d.clone());
        }
        let _ = IvPDomain::parse_helm_entry(&s);
        let _ = IvPDomain::parse_helm_entry(&format!("{s}:optional"));
        let _ = IvPDomain::parse_helm_entry(&format!("{name}:{lo}:{hi}:delta={}", f64::from(span) / 7.0));
    }
}
