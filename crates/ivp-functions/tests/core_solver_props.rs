//! Property tests of the solver: the fast branch and bound equals the faithful emulation of
//! MOOS-IvP's (decision, total, winning pieces), and both agree with brute force
//! (ivp.md §7.3, §7.4). Random functions are exact partitions of the grid into boxes, with
//! small integer weights so that ties are frequent.

use ivp_functions::{IvPBox, IvPDomain, IvPFunction, IvPProblem, PdMap};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Recursively split `[lo, hi]` ranges into boxes.
fn partition(
    rng: &mut ChaCha8Rng,
    ranges: Vec<(i32, i32)>,
    depth: u32,
    out: &mut Vec<Vec<(i32, i32)>>,
) {
    let splittable: Vec<usize> = (0..ranges.len()).filter(|&d| ranges[d].1 > ranges[d].0).collect();
    if depth == 0 || splittable.is_empty() || rng.gen_bool(0.25) {
        out.push(ranges);
        return;
    }
    let d = splittable[rng.gen_range(0..splittable.len())];
    let (lo, hi) = ranges[d];
    let cut = rng.gen_range(lo..hi);
    let mut a = ranges.clone();
    a[d] = (lo, cut);
    let mut b = ranges;
    b[d] = (cut + 1, hi);
    partition(rng, a, depth - 1, out);
    partition(rng, b, depth - 1, out);
}

fn random_function(rng: &mut ChaCha8Rng, dom: &IvPDomain, vars: &[usize]) -> IvPFunction {
    random_function_ext(rng, dom, vars, false)
}

/// With `defects`, pieces may be dropped (uncovered points), duplicated with other weights
/// (doubly covered points) or written with exclusive bounds.
fn random_function_ext(
    rng: &mut ChaCha8Rng,
    dom: &IvPDomain,
    vars: &[usize],
    defects: bool,
) -> IvPFunction {
    let sub = dom.sub_domain(&vars.iter().map(|&d| dom.var_name(d)).collect::<Vec<_>>()).unwrap();
    let ranges: Vec<(i32, i32)> = (0..sub.size()).map(|d| (0, sub.points(d) as i32 - 1)).collect();
    let mut parts = Vec::new();
    partition(rng, ranges, 6, &mut parts);
    // Shuffle piece order (array order matters for ties).
    for i in (1..parts.len()).rev() {
        let j = rng.gen_range(0..=i);
        parts.swap(i, j);
    }
    let mut boxes: Vec<IvPBox> = parts
        .iter()
        .map(|r| {
            let slopes: Vec<f64> =
                r.iter().map(|_| f64::from(rng.gen_range(-2..=2)) * 0.5).collect();
            IvPBox::linear(r, &slopes, f64::from(rng.gen_range(0..6))).unwrap()
        })
        .collect();
    if defects {
        if boxes.len() > 1 && rng.gen_bool(0.3) {
            let i = rng.gen_range(0..boxes.len());
            boxes.remove(i);
        }
        if rng.gen_bool(0.3) {
            let i = rng.gen_range(0..boxes.len());
            let mut b = boxes[i];
            b.weights_mut().iter_mut().for_each(|w| *w += f64::from(rng.gen_range(-2..=2)));
            let j = rng.gen_range(0..=boxes.len());
            boxes.insert(j, b);
        }
        if rng.gen_bool(0.3) {
            let i = rng.gen_range(0..boxes.len());
            let mut bd = boxes[i].bound(0);
            if bd.lo > 0 {
                bd.lo -= 1;
                bd.lo_incl = false;
                boxes[i].set_bound(0, bd).unwrap();
            }
        }
    }
    let mut m = PdMap::new(sub, boxes).unwrap();
    if rng.gen_bool(0.5) {
        let gel =
            (0..m.domain().size()).map(|d| rng.gen_range(0..m.domain().points(d) as i32)).collect();
        m.set_gel_box(gel).unwrap();
    }
    IvPFunction::new(m).with_pwt(f64::from(rng.gen_range(1..4)))
}

fn check(seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut dom = IvPDomain::new();
    dom.add_var("a", 0.0, 10.0, rng.gen_range(2..14)).unwrap();
    dom.add_var("b", -1.0, 1.0, rng.gen_range(2..9)).unwrap();
    let nf = rng.gen_range(1..6);
    let mut p = IvPProblem::with_domain(dom.clone());
    for _ in 0..nf {
        let vars: Vec<usize> = match rng.gen_range(0..4) {
            0 => vec![0],
            1 => vec![1],
            2 => vec![1, 0],
            _ => vec![0, 1],
        };
        p.add_function(random_function(&mut rng, &dom, &vars));
    }
    let fast = p.solve().unwrap();
    let dfs = p.solve_dfs().unwrap();
    assert_eq!(fast.point, dfs.point, "seed {seed}: raster vs dfs");
    assert_eq!(fast.utility.to_bits(), dfs.utility.to_bits(), "seed {seed}: raster vs dfs");
    assert_eq!(fast.pieces, dfs.pieces, "seed {seed}: raster vs dfs");
    let reference = p.solve_reference().unwrap();
    assert_eq!(fast.point, reference.point, "seed {seed}");
    assert_eq!(fast.utility.to_bits(), reference.utility.to_bits(), "seed {seed}");
    assert_eq!(fast.pieces, reference.pieces, "seed {seed}");
    let bf = p.solve_brute_force().unwrap();
    assert!((bf.max - fast.utility).abs() <= 1e-9, "seed {seed}: {} vs {}", bf.max, fast.utility);
    assert!(bf.argmax.contains(&fast.point), "seed {seed}: decision not a maximizer");
}

/// Functions with uncovered / doubly covered points and exclusive bounds: the three solvers
/// still agree (brute force does not apply: point evaluation gives 0 where coverage is not
/// unique, while the solver sees every piece).
fn check_defects(seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut dom = IvPDomain::new();
    dom.add_var("a", 0.0, 10.0, rng.gen_range(2..14)).unwrap();
    dom.add_var("b", -1.0, 1.0, rng.gen_range(2..9)).unwrap();
    let mut p = IvPProblem::with_domain(dom.clone());
    for _ in 0..rng.gen_range(1..6) {
        let vars: Vec<usize> = match rng.gen_range(0..3) {
            0 => vec![0],
            1 => vec![1, 0],
            _ => vec![0, 1],
        };
        p.add_function(random_function_ext(&mut rng, &dom, &vars, true));
    }
    let (fast, dfs, reference) = match (p.solve(), p.solve_dfs(), p.solve_reference()) {
        (Ok(a), Ok(b), Ok(c)) => (a, b, c),
        (Err(_), Err(_), Err(_)) => return,
        (a, b, c) => panic!("seed {seed}: solvers disagree on feasibility: {a:?} {b:?} {c:?}"),
    };
    for d in [&fast, &dfs] {
        assert_eq!(d.point, reference.point, "seed {seed}");
        assert_eq!(d.utility.to_bits(), reference.utility.to_bits(), "seed {seed}");
        assert_eq!(d.pieces, reference.pieces, "seed {seed}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn solvers_agree_with_coverage_defects(seed in any::<u64>()) {
        check_defects(seed);
    }

    #[test]
    fn fast_equals_reference_equals_brute_force(seed in any::<u64>()) {
        check(seed);
    }
}

#[test]
fn fast_path_rarely_needs_the_reference() {
    let mut used = 0;
    for seed in 0..300u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut dom = IvPDomain::new();
        dom.add_var("a", 0.0, 10.0, rng.gen_range(2..14)).unwrap();
        dom.add_var("b", -1.0, 1.0, rng.gen_range(2..9)).unwrap();
        let mut p = IvPProblem::with_domain(dom.clone());
        for _ in 0..rng.gen_range(1..6) {
            p.add_function(random_function(&mut rng, &dom, &[0, 1]));
        }
        if p.solve().unwrap().used_reference || p.solve_dfs().unwrap().used_reference {
            used += 1;
        }
    }
    eprintln!("reference used in {used}/300");
    assert!(used < 30, "reference used in {used}/300 cases");
}
