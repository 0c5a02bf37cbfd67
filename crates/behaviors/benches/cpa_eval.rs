//! CPA evaluation over the helm's 360 x 31 course/speed grid (COLREGs
//! behaviors evaluate this per contact per tick).

// `criterion_group!` defines a public function it cannot document.
#![allow(missing_docs)]

use behaviors::cpa::CpaEngine;
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn bench_cpa(c: &mut Criterion) {
    let speeds: Vec<f64> = (0..31).map(|i| i as f64 * 0.1).collect();
    let mut out = vec![0.0; 360 * 31];

    c.bench_function("cpa_eval grid 360x31 (engine prebuilt)", |b| {
        let e = CpaEngine::new(22.0, -10.0, 0.0, 1.2, 12.0, 0.0);
        b.iter(|| {
            e.eval_cpa_grid(black_box(&speeds), black_box(120.0), &mut out);
            black_box(&out);
        })
    });

    c.bench_function("cpa_eval grid 360x31 (incl. engine build)", |b| {
        b.iter(|| {
            let e = CpaEngine::new(
                black_box(22.0),
                black_box(-10.0),
                black_box(0.0),
                black_box(1.2),
                black_box(12.0),
                black_box(0.0),
            );
            e.eval_cpa_grid(&speeds, 120.0, &mut out);
            black_box(&out);
        })
    });

    c.bench_function("cpa_eval per-call eval_cpa(f64 course) 360x31", |b| {
        let e = CpaEngine::new(2.0, 18.0, 180.0, 1.2, 0.0, 0.0);
        b.iter(|| {
            let mut acc = 0.0;
            for crs in 0..360 {
                for &v in &speeds {
                    acc += e.eval_cpa(black_box(crs as f64), v, 120.0);
                }
            }
            black_box(acc)
        })
    });

    c.bench_function("cpa engine build", |b| {
        b.iter(|| black_box(CpaEngine::new(black_box(2.0), 18.0, 180.0, 1.2, 0.0, 0.0)))
    });
}

criterion_group!(benches, bench_cpa);
criterion_main!(benches);
