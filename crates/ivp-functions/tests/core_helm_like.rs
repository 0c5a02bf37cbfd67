//! The helm-like problem of the `solve_helm_like` bench (eleven reflector avoidance functions
//! of 1320 pieces, the coupled NN function, a 1-D op-region function): all solvers agree and
//! the decision is a brute-force maximizer. An ignored test prints a timing breakdown
//! (`cargo test --release --test core_helm_like -- --ignored --nocapture`); speed itself is
//! checked by the criterion bench, never here.

use std::time::Instant;

use ivp_functions::builders::{couple, AofNative, Reflector, ZaicPeak};
use ivp_functions::{IvPDomain, IvPFunction, IvPProblem};

fn peak(dom: &IvPDomain, var: &str, p: [f64; 6], wrap: bool) -> IvPFunction {
    let mut z = ZaicPeak::new(dom, var).unwrap();
    z.set_params(p[0], p[1], p[2], p[3], p[4], p[5], 0).unwrap();
    z.set_value_wrap(wrap);
    z.extract().unwrap()
}

fn avoid(dom: &IvPDomain, j: usize) -> IvPFunction {
    let c0 = 17.0 + 31.0 * j as f64;
    let aof = AofNative(move |v: &[f64]| {
        let ad = (v[0] - c0).abs();
        let dc = if ad < 360.0 - ad { ad } else { 360.0 - ad };
        let danger = (-(dc * dc) / (2.0 * 25.0 * 25.0)).exp() * (v[1] / 1.5).min(1.0);
        100.0 * (1.0 - danger)
    });
    let mut r = Reflector::new(dom).unwrap();
    r.set_params(
        "uniform_piece = discrete @ course:3,speed:3 # uniform_grid = discrete @ course:9,speed:6",
    )
    .unwrap();
    r.build(&aof, true).unwrap().with_pwt(150.0)
}

fn functions(dom: &IvPDomain) -> Vec<IvPFunction> {
    let mut funcs: Vec<IvPFunction> = (0..11).map(|j| avoid(dom, j)).collect();
    let c = peak(dom, "course", [205.0, 10.0, 10.0, 60.0, 20.0, 100.0], true);
    let s = peak(dom, "speed", [1.5, 0.1, 0.1, 60.0, 20.0, 100.0], false);
    funcs.push(couple(c, s, 50.0, 50.0).unwrap().with_pwt(100.0));
    let co = IvPDomain::from_moos_string("course,0,359,360").unwrap();
    funcs.push(peak(&co, "course", [180.0, 90.0, 90.0, 0.0, 0.0, 100.0], true).with_pwt(50.0));
    funcs
}

#[test]
fn all_solvers_agree_on_the_helm_like_problem() {
    let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
    let funcs = functions(&dom);
    let mut p = IvPProblem::with_domain(dom.clone());
    for f in funcs {
        assert!(p.add_function(f));
    }
    let fast = p.solve().unwrap();
    let dfs = p.solve_dfs().unwrap();
    let reference = p.solve_reference().unwrap();
    for d in [&fast, &dfs] {
        assert_eq!(d.point, reference.point);
        assert_eq!(d.utility.to_bits(), reference.utility.to_bits());
        assert_eq!(d.pieces, reference.pieces);
    }
    let bf = p.solve_brute_force().unwrap();
    assert!((bf.max - fast.utility).abs() <= 1e-9 * bf.max.abs());
    assert!(bf.argmax.contains(&fast.point));
    // Contributions are the weighted values of the winning pieces at the decision.
    let sum: f64 = fast.contributions.iter().sum();
    assert!((sum - fast.utility).abs() <= 1e-9 * fast.utility.abs());
}

#[test]
#[ignore]
fn timing_breakdown() {
    let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
    let t = Instant::now();
    let funcs = functions(&dom);
    eprintln!("build: {:?}", t.elapsed());
    let mut p = IvPProblem::with_domain(dom.clone());
    for round in 0..30 {
        let fs = funcs.clone();
        let t = Instant::now();
        p.clear();
        for f in fs {
            p.add_function(f);
        }
        let t_add = t.elapsed();
        let d = p.solve().unwrap();
        eprintln!(
            "round {round}: add_us {} total_us {} {:?}",
            t_add.as_micros(),
            t.elapsed().as_micros(),
            d.values
        );
    }
}
