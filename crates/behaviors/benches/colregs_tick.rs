//! Per-instance cost of one helm iteration of the real BHV_AvdColregsV22 (onEveryState +
//! onRunState: two platform updates, mode machine, relevance, OF_Reflector build of the
//! mode's 360×31 function with 1,320 uniform pieces, normalization), with the mission
//! parameters at the golden instants: head-on (t = 7 s), crossing in cpa mode (headon_only,
//! t = 10 s), the same crossing as give-way (headon_only = false), and a contact beyond the
//! outer distance (no function). The helm_tick bench runs 11 such instances per tick.

#[path = "../tests/colregs_support/mod.rs"]
mod colregs_support;

use colregs_support::{advance, mission_params, pose0, Driver};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("colregs_tick");
    let cases = [
        ("headon_t7", true, (0.0, 0.0, 0.0, 1.2), (2.0, 30.0, 180.0, 1.2), 7.0),
        ("cpa_crossing_t10", true, (0.0, 0.0, 90.0, 1.2), (22.0, -22.0, 0.0, 1.2), 10.0),
        ("giveway_crossing_t10", false, (0.0, 0.0, 90.0, 1.2), (22.0, -22.0, 0.0, 1.2), 10.0),
        ("out_of_range", true, (0.0, 0.0, 0.0, 1.2), (2.0, 30.0, 180.0, 1.2), 0.0),
    ];
    for (label, headon_only, os0, cn0, t_end) in cases {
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
        // Same geometry every iteration, the clock moves on (the 5 s histories stay short).
        let mut t = t_end;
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
