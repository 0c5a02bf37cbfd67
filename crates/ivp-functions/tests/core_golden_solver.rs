//! Solver conformance with the golden decisions (solver.csv; ivp.md §7): identical decision in
//! every case including the tie cases, total utility within 1e-9 (relative), brute-force max
//! and maximizer count, and the raw utilities of every function at the decision. The functions
//! are built with the crate's builders exactly as solver.csv's README describes.

mod core_common;

use core_common::{close, read_csv_maps};
use ivp_functions::builders::{couple, AofNative, Reflector, ZaicHdg, ZaicPeak, ZaicSpd};
use ivp_functions::{IvPDomain, IvPFunction, IvPProblem};

fn peak(dom: &IvPDomain, var: &str, p: [f64; 6], wrap: bool) -> IvPFunction {
    let mut z = ZaicPeak::new(dom, var).unwrap();
    z.set_params(p[0], p[1], p[2], p[3], p[4], p[5], 0).unwrap();
    z.set_value_wrap(wrap);
    z.extract().unwrap()
}

/// Coupled NN function (moos-ivp-learn BHV_Neural_Network) for course `c`, speed `s`.
fn nn(dom: &IvPDomain, c: f64, s: f64) -> IvPFunction {
    let cf = peak(dom, "course", [c, 10.0, 10.0, 60.0, 20.0, 100.0], true);
    let sf = peak(dom, "speed", [s, 0.1, 0.1, 60.0, 20.0, 100.0], false);
    couple(cf, sf, 50.0, 50.0).unwrap()
}

/// Coupled BHV_Waypoint "zaic" function.
fn wpt(dom: &IvPDomain, rel: f64, heading: f64, cruise: f64) -> IvPFunction {
    let mut z = ZaicPeak::new(dom, "course").unwrap();
    z.set_params(rel, 0.0, 180.0, 50.0, 0.0, 100.0, 0).unwrap();
    let ix = z.add_component();
    z.set_params(heading, 30.0, 180.0, 5.0, 0.0, 20.0, ix).unwrap();
    z.set_value_wrap(true);
    let cf = z.extract_with(false).unwrap();
    let sf = peak(dom, "speed", [cruise, cruise / 2.0, 1.6, 20.0, 0.0, 100.0], false);
    couple(cf, sf, 50.0, 50.0).unwrap()
}

fn bump_refl(dom: &IvPDomain, c0: f64, s0: f64, params: &str) -> IvPFunction {
    let aof = AofNative(move |v: &[f64]| {
        let ad = (v[0] - c0).abs();
        let dc = if ad < 360.0 - ad { ad } else { 360.0 - ad };
        let ds = v[1] - s0;
        100.0 * (-((dc * dc) / (2.0 * 45.0 * 45.0) + (ds * ds) / (2.0 * 1.0 * 1.0))).exp()
    });
    let mut r = Reflector::new(dom).unwrap();
    r.set_params(params).unwrap();
    r.build(&aof, true).unwrap()
}

/// The named function of a solver case, unweighted.
fn function(case: &str, name: &str, dom: &IvPDomain) -> IvPFunction {
    match (case, name) {
        ("solve_nn_vs_wpt", "nn") => nn(dom, 350.0, 1.5),
        ("solve_nn_vs_wpt", "wpt") => wpt(dom, 45.0, 0.0, 1.2),
        ("solve_three_mixed", "crs_only") => {
            peak(dom, "course", [120.0, 20.0, 60.0, 30.0, 0.0, 100.0], true)
        }
        ("solve_three_mixed", "spd_only") => {
            let mut z = ZaicSpd::new(dom, "speed").unwrap();
            z.set_params(2.0, 1.0, 2.5, 50.0, 60.0, 0.0, 10.0, 100.0).unwrap();
            z.extract().unwrap()
        }
        ("solve_three_mixed", "nn") => nn(dom, 100.0, 1.0),
        ("solve_four_with_reflector", "avoid_refl") => {
            bump_refl(dom, 200.0, 2.5, "uniform_piece=discrete@course:30,speed:10")
        }
        ("solve_four_with_reflector", "nn") => nn(dom, 170.0, 1.8),
        ("solve_four_with_reflector", "wpt") => wpt(dom, 150.0, 160.0, 2.0),
        ("solve_four_with_reflector", "hdg") => {
            let mut z = ZaicHdg::new(dom, "course").unwrap();
            z.set_params(180.0, 30.0, 30.0, 60.0, 60.0, 0.0, 0.0, 100.0).unwrap();
            z.extract().unwrap()
        }
        (_, "a") => peak(dom, "course", [90.0, 20.0, 20.0, 0.0, 0.0, 100.0], true),
        (_, "b") => peak(dom, "speed", [1.5, 0.5, 0.5, 0.0, 0.0, 100.0], false),
        ("solve_single_range400", "big") => {
            peak(dom, "course", [30.0, 10.0, 20.0, 0.0, 0.0, 400.0], true)
        }
        ("solve_spd21_nn_wpt", "nn") => nn(dom, 10.0, 2.0),
        ("solve_spd21_nn_wpt", "wpt") => wpt(dom, 300.0, 320.0, 1.4),
        _ => panic!("solver.csv case {case}: unknown function {name} (test needs updating)"),
    }
}

#[test]
fn decisions_match_golden_in_every_case() {
    let rows = read_csv_maps("solver.csv");
    assert_eq!(rows.len(), 7, "expected the seven solver cases");
    for r in rows {
        let case = r["case"].as_str();
        let dom_s = if case == "solve_spd21_nn_wpt" {
            "course,0,359,360:speed,0,4,21"
        } else {
            "course,0,359,360:speed,0,3,31"
        };
        let dom = IvPDomain::from_moos_string(dom_s).unwrap();
        let mut p = IvPProblem::with_domain(dom.clone());
        let mut raw = Vec::new();
        for spec in r["functions_in_order"].split('|') {
            let mut it = spec.split(':');
            let name = it.next().unwrap();
            let pwt: f64 = it.next().unwrap().strip_prefix("pwt=").unwrap().parse().unwrap();
            let f = function(case, name, &dom).with_pwt(pwt);
            raw.push((name.to_string(), f.clone()));
            assert!(p.add_function(f));
        }
        let want_c: f64 = r["course"].parse().unwrap();
        let want_s: f64 = r["speed"].parse().unwrap();
        let want_u: f64 = r["total_utility"].parse().unwrap();
        for (label, d) in
            [("fast", p.solve().unwrap()), ("reference", p.solve_reference().unwrap())]
        {
            assert_eq!(d.value_of("course"), Some(want_c), "{case} ({label}): course");
            assert_eq!(d.value_of("speed"), Some(want_s), "{case} ({label}): speed");
            assert!(
                close(d.utility, want_u, 1e-9),
                "{case} ({label}): utility {} vs {want_u}",
                d.utility
            );
            // Raw (unweighted, un-normalized) utilities of each function at the decision.
            for kv in r["raw_utils_at_decision"].split(';') {
                let (name, v) = kv.split_once('=').unwrap();
                let v: f64 = v.parse().unwrap();
                let f = &raw.iter().find(|(n, _)| n == name).unwrap().1;
                let pt: Vec<i32> = f
                    .domain()
                    .vars()
                    .iter()
                    .map(|var| d.point[d.domain.index_of(var.name()).unwrap()])
                    .collect();
                assert!(
                    close(f.eval(&pt), v, 1e-8),
                    "{case}: raw utility of {name}: {} vs {v}",
                    f.eval(&pt)
                );
            }
        }
        let bf = p.solve_brute_force().unwrap();
        let want_bf: f64 = r["bruteforce_max"].parse().unwrap();
        assert!(close(bf.max, want_bf, 1e-9), "{case}: brute force {} vs {want_bf}", bf.max);
        assert_eq!(
            bf.argmax.len(),
            r["bruteforce_argmax_count"].parse::<usize>().unwrap(),
            "{case}: maximizer count"
        );
        // Golden lists the first 20 maximizers (course/speed, short form), "..." if more.
        let want: Vec<&str> = r["bruteforce_argmax"].split(';').filter(|x| *x != "...").collect();
        assert_eq!(want.len(), bf.argmax.len().min(20), "{case}: listed maximizers");
        for (w, q) in want.iter().zip(&bf.argmax) {
            let (c, s) = w.split_once('/').unwrap();
            let (c, s): (f64, f64) = (c.parse().unwrap(), s.parse().unwrap());
            assert!(
                close(dom.val(0, q[0] as u32), c, 1e-9) && close(dom.val(1, q[1] as u32), s, 1e-9),
                "{case}: maximizer {w} vs {q:?}"
            );
        }
    }
}
