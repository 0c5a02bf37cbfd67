//! Per-instance cost of one helm iteration of the real BHV_AvdColregsV22 (onEveryState +
//! onRunState: two platform updates, mode machine, relevance, OF_Reflector build of the
//! mode's 360×31 function with 1,320 uniform pieces, normalization), with the mission
//! parameters at the golden instants: head-on (t = 7 s), crossing in cpa mode (headon_only,
//! t = 10 s), the same crossing as give-way (headon_only = false), and a contact beyond the
//! outer distance (no function). The helm_tick bench runs 11 such instances per tick.
//!
//! `COLREGS_TICK_CPU=<n>` skips criterion and prints the thread CPU time per iteration over
//! `n` iterations per case (from /proc/thread-self/stat), which stays meaningful on a loaded
//! machine where wall-clock samples are not; `COLREGS_TICK_CASE=<name>` limits it to one case.
//! For instruction counts of the measured iterations alone:
//! `COLREGS_TICK_CPU=20 valgrind --tool=callgrind --toggle-collect='colregs_tick::measured*'
//! <bench binary> --bench`.

// `criterion_group!` defines a public function it cannot document.
#![allow(missing_docs)]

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

/// The measured iterations, out of line so that instruction counters can be limited to them
/// (`valgrind --tool=callgrind --toggle-collect='colregs_tick::measured*'`). Returns the
/// pieces summed over the iterations.
#[inline(never)]
fn measured(d: &mut Driver, os: Pose, cn: Pose, t: &mut f64, n: usize) -> usize {
    let mut pieces = 0;
    for _ in 0..n {
        *t += 0.25;
        pieces += d.step(*t, os, cn).map(|f| f.pdmap().len()).unwrap_or(0);
    }
    pieces
}

fn cpu_report(n: usize) {
    // COLREGS_TICK_CASE=<name> runs one case only.
    let only = std::env::var("COLREGS_TICK_CASE").ok();
    for case in CASES.iter().filter(|c| only.as_deref().is_none_or(|o| o == c.0)) {
        let (mut d, os, cn, mut t) = prepare(case);
        let Some(c0) = thread_cpu() else {
            println!("colregs_tick/{}: no /proc/thread-self/stat", case.0);
            return;
        };
        let pieces = measured(&mut d, os, cn, &mut t, n);
        let c1 = thread_cpu().unwrap_or(c0);
        println!(
            "colregs_tick/{}: {:.1} us CPU per iteration ({n} iterations, {} pieces each)",
            case.0,
            (c1 - c0) / n as f64 * 1e6,
            pieces / n
        );
    }
}

/// FNV-1a over the bits of every function a sweep of encounters produces (piece bounds,
/// weights, pwt, gel box), printed per configuration: `COLREGS_TICK_DIGEST=1` before and
/// after an optimization shows whether any bit changed.
fn digest_report() {
    fn mix(h: &mut u64, x: u64) {
        for b in x.to_le_bytes() {
            *h ^= u64::from(b);
            *h = h.wrapping_mul(0x100_0000_01b3);
        }
    }
    for (headon_only, refinery) in [(true, true), (false, true), (true, false), (false, false)] {
        let (mut h, mut fns, mut pieces) = (0xcbf2_9ce4_8422_2325u64, 0usize, 0usize);
        let mut modes: std::collections::BTreeMap<String, usize> = Default::default();
        for k in 0..64 {
            let kf = f64::from(k);
            let (os0, cn0) = if k < 48 {
                // Contacts all around.
                let ang = (kf * 37.0).to_radians();
                let r = 12.0 + (k % 5) as f64 * 5.0;
                let os0 = (0.0, 0.0, (kf * 53.0) % 360.0, 0.8 + (k % 3) as f64 * 0.3);
                (os0, (r * ang.sin(), r * ang.cos(), (kf * 101.0) % 360.0, (k % 4) as f64 * 0.5))
            } else {
                // Nearly head-on.
                let osh = (kf * 29.0) % 360.0;
                let ang = (osh + f64::from(k % 5 - 2) * 3.0).to_radians();
                let cnh = (osh + 180.0 + f64::from(k % 3 - 1) * 4.0) % 360.0;
                ((0.0, 0.0, osh, 1.2), (25.0 * ang.sin(), 25.0 * ang.cos(), cnh, 1.0))
            };
            let mut d = Driver::new(&mission_params(headon_only, refinery));
            let (mut os, mut cn) = (pose0(os0), pose0(cn0));
            for i in 0..40 {
                if i > 0 {
                    os = advance(os, 0.25);
                    cn = advance(cn, 0.25);
                }
                let Some(f) = d.step(f64::from(i) * 0.25, os, cn) else { continue };
                fns += 1;
                *modes.entry(d.bhv.full_mode()).or_default() += 1;
                pieces += f.pdmap().len();
                mix(&mut h, f.pwt().to_bits());
                for b in f.pdmap().boxes() {
                    for bd in b.bounds() {
                        mix(&mut h, (bd.lo as u32 as u64) << 32 | bd.hi as u32 as u64);
                        mix(&mut h, u64::from(bd.lo_incl) | u64::from(bd.hi_incl) << 1);
                    }
                    for w in b.weights() {
                        mix(&mut h, w.to_bits());
                    }
                }
                for &g in f.pdmap().gel_box() {
                    mix(&mut h, g as u32 as u64);
                }
            }
        }
        println!(
            "colregs_tick digest headon_only={headon_only} refinery={refinery}: {h:016x} ({fns} functions, {pieces} pieces; {modes:?})"
        );
    }
}

fn bench(c: &mut Criterion) {
    if std::env::var_os("COLREGS_TICK_DIGEST").is_some() {
        digest_report();
        return;
    }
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
