//! Manual timing breakdown of a helm-like solve (run with
//! `cargo test --release --test core_timing -- --ignored --nocapture`). Not a speed assertion:
//! the checked figure is the criterion bench `solve_helm_like`.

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

#[test]
#[ignore]
fn timing_breakdown() {
    let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
    let t = Instant::now();
    let mut funcs: Vec<IvPFunction> = (0..11).map(|j| avoid(&dom, j)).collect();
    let c = peak(&dom, "course", [205.0, 10.0, 10.0, 60.0, 20.0, 100.0], true);
    let s = peak(&dom, "speed", [1.5, 0.1, 0.1, 60.0, 20.0, 100.0], false);
    funcs.push(couple(c, s, 50.0, 50.0).unwrap().with_pwt(100.0));
    let co = IvPDomain::from_moos_string("course,0,359,360").unwrap();
    funcs.push(peak(&co, "course", [180.0, 90.0, 90.0, 0.0, 0.0, 100.0], true).with_pwt(50.0));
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
        eprintln!("round {round}: add {:?}, total {:?}, {:?}", t_add, t.elapsed(), d.values);
    }
}
