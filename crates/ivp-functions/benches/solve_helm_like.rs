//! `solve_helm_like`: one helm decision on course:0:359:360 x speed:0:3:31 with 13 functions,
//! as a COLREGs-heavy MOOS-IvP helm tick sees them: eleven avoidance functions made by the
//! reflector (uniform 3x3 pieces, 9x6 gels: 1320 pieces each, the BHV_AvoidCollision
//! `build_info`), the coupled NN function (ZAIC_PEAK x ZAIC_PEAK, 20 pieces) and an op-region
//! heading function (1-D ZAIC_PEAK, embedded by the solver).
//!
//! * `solve`: add the 13 prebuilt functions (addOF: normalize, weight) and solve.
//! * `build_and_solve`: build the 13 functions with the builders, then add and solve.
//! * `solve_dfs`, `reference_moos_emulation`: the same decision by the pruned depth-first
//!   search and by the faithful emulation of MOOS-IvP's solver, for comparison.

// `criterion_group!` defines a public function it cannot document.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, BatchSize, Criterion};
use ivp_functions::builders::{couple, AofNative, Reflector, ZaicPeak};
use ivp_functions::{IvPDomain, IvPFunction, IvPProblem};

fn domain() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap()
}

fn peak(dom: &IvPDomain, var: &str, p: [f64; 6], wrap: bool) -> IvPFunction {
    let mut z = ZaicPeak::new(dom, var).unwrap();
    z.set_params(p[0], p[1], p[2], p[3], p[4], p[5], 0).unwrap();
    z.set_value_wrap(wrap);
    z.extract().unwrap()
}

/// Avoidance-like utility for a contact whose collision course is `c0`: low around that
/// heading for fast speeds, 100 elsewhere.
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
    let mut f = r.build(&aof, true).unwrap().with_pwt(150.0);
    f.set_context(format!("7:avoid_{j:02}"));
    f
}

fn functions(dom: &IvPDomain) -> Vec<IvPFunction> {
    // Helm order: behavior names ascending.
    let mut v: Vec<IvPFunction> = (0..11).map(|j| avoid(dom, j)).collect();
    let c = peak(dom, "course", [205.0, 10.0, 10.0, 60.0, 20.0, 100.0], true);
    let s = peak(dom, "speed", [1.5, 0.1, 0.1, 60.0, 20.0, 100.0], false);
    v.push(couple(c, s, 50.0, 50.0).unwrap().with_pwt(100.0));
    let course_only = IvPDomain::from_moos_string("course,0,359,360").unwrap();
    v.push(peak(&course_only, "course", [180.0, 90.0, 90.0, 0.0, 0.0, 100.0], true).with_pwt(50.0));
    v
}

fn bench(c: &mut Criterion) {
    let dom = domain();
    let funcs = functions(&dom);
    let pieces: usize = funcs.iter().map(|f| f.pdmap().len()).sum();
    eprintln!("solve_helm_like: {} functions, {pieces} pieces", funcs.len());
    let mut problem = IvPProblem::with_domain(dom.clone());
    {
        for f in funcs.clone() {
            problem.add_function(f);
        }
        let d = problem.solve().unwrap();
        let mut r = IvPProblem::with_domain(dom.clone());
        for f in funcs.clone() {
            r.add_function(f);
        }
        let rd = r.solve_reference().unwrap();
        assert_eq!(
            (d.point.clone(), d.utility.to_bits()),
            (rd.point.clone(), rd.utility.to_bits())
        );
        eprintln!(
            "decision {:?} utility {} (reference fallback: {})",
            d.values, d.utility, d.used_reference
        );
    }
    c.bench_function("solve_helm_like/solve", |b| {
        b.iter_batched(
            || funcs.clone(),
            |fs| {
                problem.clear();
                for f in fs {
                    problem.add_function(f);
                }
                black_box(problem.solve().unwrap())
            },
            BatchSize::PerIteration,
        )
    });
    c.bench_function("solve_helm_like/build_and_solve", |b| {
        b.iter(|| {
            problem.clear();
            for f in functions(&dom) {
                problem.add_function(f);
            }
            black_box(problem.solve().unwrap())
        })
    });
    c.bench_function("solve_helm_like/solve_dfs", |b| {
        b.iter_batched(
            || funcs.clone(),
            |fs| {
                problem.clear();
                for f in fs {
                    problem.add_function(f);
                }
                black_box(problem.solve_dfs().unwrap())
            },
            BatchSize::PerIteration,
        )
    });
    let mut reference = IvPProblem::with_domain(dom.clone());
    c.bench_function("solve_helm_like/reference_moos_emulation", |b| {
        b.iter_batched(
            || funcs.clone(),
            |fs| {
                reference.clear();
                for f in fs {
                    reference.add_function(f);
                }
                black_box(reference.solve_reference().unwrap())
            },
            BatchSize::PerIteration,
        )
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = bench
}

/// `IVP_PROFILE=<phase>[:<iterations>]` runs one phase a fixed number of times without
/// criterion (for `valgrind --tool=callgrind`, whose instruction counts are repeatable on a
/// loaded machine, or `perf stat -e task-clock`: CPU time, unlike criterion's wall time, is not
/// inflated by other processes). Phases: `build` (the 13 functions), `solve` (a copy of the
/// prebuilt functions added and solved), `clone` (that copy alone), `build_and_solve`, `dfs`.
fn profile(spec: &str) {
    let (phase, n) = match spec.split_once(':') {
        Some((p, n)) => (p, n.parse::<usize>().unwrap_or(10)),
        None => (spec, 10),
    };
    if phase == "replay" {
        replay(n);
        return;
    }
    let dom = domain();
    let funcs = functions(&dom);
    let mut problem = IvPProblem::with_domain(dom.clone());
    let mut acc = 0.0;
    for _ in 0..n {
        match phase {
            "build" => acc += functions(&dom).len() as f64,
            // The per-iteration copy the solve phases make (to subtract).
            "clone" => acc += black_box(funcs.clone()).len() as f64,
            "solve" | "dfs" | "build_and_solve" => {
                let fs = if phase == "build_and_solve" { functions(&dom) } else { funcs.clone() };
                problem.clear();
                for f in fs {
                    problem.add_function(f);
                }
                let d = if phase == "dfs" { problem.solve_dfs() } else { problem.solve() };
                acc += d.unwrap().utility;
            }
            other => panic!("unknown IVP_PROFILE phase '{other}'"),
        }
    }
    println!("{phase} x{n}: {acc}");
}

/// `IVP_PROFILE=replay:<iterations>` with `IVP_REPLAY=<file>`: solve recorded helm problems
/// (lines `<problem-id> <encoded function>`, the functions of one problem on consecutive lines
/// in added order) on the helm domain course:0:359:360 x speed:0:3:31, `iterations` times, then
/// print every decision (point, utility bits, pieces, fallback) so that two builds can be
/// compared for bit-identical results.
fn replay(n: usize) {
    let path = std::env::var("IVP_REPLAY").expect("IVP_REPLAY=<file> for the replay phase");
    let text = std::fs::read_to_string(&path).expect("replay file");
    let mut problems: Vec<(String, Vec<IvPFunction>)> = Vec::new();
    for line in text.lines() {
        let Some((id, enc)) = line.split_once(' ') else { continue };
        let f = ivp_functions::decode(enc).expect("decodable function");
        match problems.last_mut() {
            Some((last, fs)) if last == id => fs.push(f),
            _ => problems.push((id.to_string(), vec![f])),
        }
    }
    let mut problem = IvPProblem::with_helm_domain(domain());
    let mut out = String::new();
    for it in 0..n {
        for (id, fs) in &problems {
            problem.clear();
            for f in fs.iter().cloned() {
                problem.add_function(f);
            }
            let d = problem.solve();
            if it == 0 {
                match d {
                    Ok(d) => out.push_str(&format!(
                        "{id} {:?} {:016x} {:?} {}\n",
                        d.point,
                        d.utility.to_bits(),
                        d.pieces,
                        d.used_reference
                    )),
                    Err(e) => out.push_str(&format!("{id} error {e}\n")),
                }
            }
        }
    }
    print!("{out}");
    eprintln!("replay: {} problems x{n}", problems.len());
}

fn main() {
    if let Ok(spec) = std::env::var("IVP_PROFILE") {
        profile(&spec);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
