//! Full 360×31 objective-function goldens of BHV_AvdColregsV22 (behaviors.md §4.5, README of
//! shared/data/moos-ivp): the head-on function at t = 7 s and the crossing (cpa mode) function
//! at t = 10 s, with and without the refinery, reproduced by driving the behavior through the
//! traces that produced them.
//!
//! Motion: the generating harness moved both vehicles by `v·dt·(sin h, cos h)` every 0.25 s
//! (accumulated), not by the closed form `p0 + v·t`. This matters: at t = 10 s the accumulated
//! ownship x is 12.000000000000007, so with ownship stopped the CPA to the contact (passing at
//! x = 22) is 9.99999999999999 < min_util 10 and AOF_CPA gives 0, where the exact position
//! would give 25 (the old t10 failures). The same rounding shapes the reflector fit around it.
//!
//! Tolerances:
//! * `aof_raw`: 2e-6 — the golden prints 6 decimals; our AOFs are the exact utilities on the
//!   exact CPA engine.
//! * `ipf_normalized`, with and without the refinery: 1e-4 — the reflector reproduces
//!   MOOS-IvP's piece layout and regression and the RefineryCPA port its plateau boxes, so the
//!   only differences are floating-point summation order and the 6-decimal print (we measure
//!   5e-7). Without the plateau boxes the refinery golden is missed by up to 23.87 (the spec's
//!   "max 23.9"), so the refinery test can fail.

mod colregs_support;

use behaviors::behavior::Behavior;
use behaviors::bhv::colregs::{AofCpa, AofR14, CrsSpd};
use colregs_support::*;
use ivp_functions::builders::Aof;
use ivp_functions::IvPFunction;

/// Run a constant-velocity scenario up to `t_end` (inclusive) and return the driver and the
/// last function.
fn run(
    params: &[(&str, &str)],
    os0: (f64, f64, f64, f64),
    cn0: (f64, f64, f64, f64),
    t_end: f64,
) -> (Driver, Option<IvPFunction>) {
    let mut d = Driver::new(params);
    let mut last = None;
    let steps = (t_end / 0.25).round() as usize;
    let (mut os, mut cn) = (pose0(os0), pose0(cn0));
    for i in 0..=steps {
        let t = i as f64 * 0.25;
        if i > 0 {
            os = advance(os, 0.25);
            cn = advance(cn, 0.25);
        }
        last = d.step(t, os, cn);
    }
    (d, last)
}

struct Stats {
    max: f64,
    mean: f64,
    worst: (i32, i32),
}

fn compare(f: &IvPFunction, grid: &[(i32, i32, f64, f64)]) -> Stats {
    let mut max = 0.0;
    let mut sum = 0.0;
    let mut worst = (0, 0);
    for &(c, s, ipf, _) in grid {
        let d = (f.eval(&[c, s]) - ipf).abs();
        sum += d;
        if d > max {
            max = d;
            worst = (c, s);
        }
    }
    Stats { max, mean: sum / grid.len() as f64, worst }
}

fn check_raw(aof: &dyn Aof, grid: &[(i32, i32, f64, f64)], what: &str) {
    let mut worst = 0.0;
    let mut bad = 0;
    for &(c, s, _, raw) in grid {
        let v = aof.eval(&[c, s], &[c as f64, s as f64 * 0.1]);
        let d = (v - raw).abs();
        if d > 2e-6 {
            bad += 1;
            if bad < 5 {
                eprintln!("{what}: raw AOF at ({c},{s}) = {v}, golden {raw}");
            }
        }
        if d > worst {
            worst = d;
        }
    }
    eprintln!("{what}: raw AOF max |diff| {worst:e}");
    assert_eq!(bad, 0, "{what}: {bad} raw AOF values differ from the golden");
}

#[test]
fn headon_t7_grid() {
    let params = mission_params(true, true);
    let (d, f) = run(&params, (0.0, 0.0, 0.0, 1.2), (2.0, 30.0, 180.0, 1.2), 7.0);
    assert_eq!(d.bhv.full_mode(), "headon#[none]");
    let f = match f {
        Some(f) => f,
        None => panic!("no head-on function at t=7"),
    };
    assert!((f.pwt() - 232.7271).abs() < 1e-3, "pwt {}", f.pwt());
    let grid = read_grid("colregs_headon_t7.csv");
    let engine = match d.bhv.base.engine.as_ref() {
        Some(e) => e,
        None => panic!("no engine"),
    };
    let vars = CrsSpd { crs: 0, spd: 1 };
    let aof = AofR14::new(engine, d.bhv.base.os.x, d.bhv.base.os.y, 120.0, 10.0, 13.0, vars);
    check_raw(&aof, &grid, "headon");
    let st = compare(&f, &grid);
    eprintln!("headon ipf: max {} at {:?}, mean {}", st.max, st.worst, st.mean);
    assert!(st.max <= 1e-4, "headon ipf max diff {} at {:?}", st.max, st.worst);
    assert_eq!(f.pdmap().len(), 1320);
}

fn crossing(refinery: bool) -> (Driver, IvPFunction) {
    let params = mission_params(true, refinery);
    let (d, f) = run(&params, (0.0, 0.0, 90.0, 1.2), (22.0, -22.0, 0.0, 1.2), 10.0);
    assert_eq!(d.bhv.full_mode(), "cpa#[none]");
    match f {
        Some(f) => {
            assert!((f.pwt() - 205.0253).abs() < 1e-3, "pwt {}", f.pwt());
            (d, f)
        }
        None => panic!("no cpa function at t=10"),
    }
}

fn cpa_aof_check(d: &Driver, grid: &[(i32, i32, f64, f64)]) {
    let engine = match d.bhv.base.engine.as_ref() {
        Some(e) => e,
        None => panic!("no engine"),
    };
    let aof = AofCpa {
        engine,
        tol: 120.0,
        collision: 10.0,
        all_clear: 13.0,
        vars: CrsSpd { crs: 0, spd: 1 },
    };
    check_raw(&aof, grid, "cpa");
}

#[test]
fn cpa_crossing_t10_norefinery_grid() {
    let (d, f) = crossing(false);
    let grid = read_grid("colregs_cpa_crossing_t10_norefinery.csv");
    cpa_aof_check(&d, &grid);
    let st = compare(&f, &grid);
    eprintln!("cpa norefinery ipf: max {} at {:?}, mean {}", st.max, st.worst, st.mean);
    assert!(st.max <= 1e-4, "cpa ipf max diff {} at {:?}", st.max, st.worst);
}

#[test]
fn cpa_crossing_t10_refinery_grid() {
    let (d, f) = crossing(true);
    let grid = read_grid("colregs_cpa_crossing_t10.csv");
    cpa_aof_check(&d, &grid);
    let st = compare(&f, &grid);
    eprintln!("cpa refinery ipf: max {} at {:?}, mean {}", st.max, st.worst, st.mean);
    assert!(st.max <= 1e-4, "cpa refinery ipf max diff {} at {:?}", st.max, st.worst);
}

#[test]
fn norefinery_golden_differs_from_refinery_golden() {
    // The two goldens must really differ (otherwise the refinery test above proves nothing).
    let a = read_grid("colregs_cpa_crossing_t10.csv");
    let b = read_grid("colregs_cpa_crossing_t10_norefinery.csv");
    let max = a.iter().zip(&b).map(|(x, y)| (x.2 - y.2).abs()).fold(0.0, f64::max);
    assert!(max > 20.0 && max < 24.0, "refinery effect {max}");
    // The behavior is registered under its type name.
    let mut reg = behaviors::Registry::new();
    behaviors::bhv::colregs::register(&mut reg);
    assert!(reg.contains("BHV_AvdColregsV22"));
    let d = Driver::new(&mission_params(true, true));
    assert_eq!(d.bhv.core().pwt(), 350.0);
}
