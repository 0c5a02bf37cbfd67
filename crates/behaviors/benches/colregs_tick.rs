//! Per-instance cost of one helm iteration of the real BHV_AvdColregsV22 (onEveryState +
//! onRunState: two platform updates, mode machine, relevance, OF_Reflector build of the
//! mode's 360×31 function with 1,320 uniform pieces, normalization), with the mission
//! parameters at the golden instants: head-on (t = 7 s), crossing in cpa mode (headon_only,
//! t = 10 s), the same crossing as give-way (headon_only = false), and a contact beyond the
//! outer distance (no function). The helm_tick bench runs 11 such instances per tick.
//!
//! `COLREGS_TICK_CPU=<n>` skips criterion and prints the thread CPU time per iteration over
//! `n` iterations per case (from /proc/thread-self/stat), which stays meaningful on a loaded
//! machine where wall-clock samples are not.

#[path = "../tests/colregs_support/mod.rs"]
mod colregs_support;

use behaviors::Pose;
use colregs_support::{advance, mission_params, pose0, Driver};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

type Case = (&'static str, bool, (f64, f64, f64, f64), (f64, f64, f64, f64), f64);

const CASES: [Case; 4] = [
    ("headon_t7", true, (0.0, 0.0, 0.0, 1.2), (2.0, 30.0, 180.0, 1.2), 7.0),
    ("cpa_crossing_t10", true, (0.0, 0.0, 90.0, 1.2), (22.0, -22.0, 0.0, 1.2), 10.0),
    ("giveway_crossing_t10", false, (0.0, 0.0, 90.0, 1.2), (22.0, -22.0, 0.0, 1.2), 10.0),
    ("out_of_range", true, (0.0, 0.0, 0.0, 1.2), (2.0, 30.0, 180.0, 1.2), 0.0),
];

/// A driver advanced to the case's instant, with the poses there.
fn prepare(case: &Case) -> (Driver, Pose, Pose, f64) {
    let (_, headon_only, os0, cn0, t_end) = *case;
    let mut d = Driver::new(&mission_params(headon_only, true));
    let (mut os, mut cn) = (pose0(os0), pose0(cn0));
    let steps = (t_end / 0.25_f64).round() as usize;
    for i in 0..=steps {
        if i > 0 {
            os = advance(os, 0.25);
            cn = advance(cn, 0.25);
        }
        black_box(d.step(i as f64 * 0.25, os, cn));
    }
    (d, os, cn, t_end)
}

/// utime + stime of this thread in seconds (clock ticks of 10 ms).
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn cpu_report(n: usize) {
    for case in &CASES {
        let (mut d, os, cn, mut t) = prepare(case);
        let (Some(c0), mut pieces) = (thread_cpu(), 0usize) else {
            println!("colregs_tick/{}: no /proc/thread-self/stat", case.0);
            return;
        };
        for _ in 0..n {
            t += 0.25;
            pieces += d.step(t, os, cn).map(|f| f.pdmap().len()).unwrap_or(0);
        }
        let c1 = thread_cpu().unwrap_or(c0);
        println!(
            "colregs_tick/{}: {:.1} us CPU per iteration ({n} iterations, {} pieces each)",
            case.0,
            (c1 - c0) / n as f64 * 1e6,
            pieces / n
        );
    }
}

fn bench(c: &mut Criterion) {
    if let Some(n) = std::env::var("COLREGS_TICK_CPU").ok().and_then(|v| v.parse().ok()) {
        cpu_report(n);
        return;
    }
    let mut g = c.benchmark_group("colregs_tick");
    for case in &CASES {
        let label = case.0;
        let (mut d, os, cn, mut t) = prepare(case);
        // Same geometry every iteration, the clock moves on (the 5 s histories stay short).
        g.bench_function(label, |b| {
            b.iter(|| {
                t += 0.25;
                black_box(d.step(t, os, cn).map(|f| f.pdmap().len()))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
