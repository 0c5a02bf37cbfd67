//! Criterion bench: one 300 s mission of experiment (b) (`paper-4v-adv1`: 4 FollowCOM rescue
//! vehicles + 1 disruptive agent, 20 swimmers) run in-process by the mission runner, every
//! app of all five communities and the shoreside at their mission rates. Run on one core
//! (`taskset -c 0 cargo bench -p missions --bench mission`) for the single-core figure.

// `criterion_group!` defines a public function it cannot document.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use missions::runner::{run_mission, Policy, Scenario};

fn bench(c: &mut Criterion) {
    let sc = match Scenario::builtin("paper-4v-adv1") {
        Ok(s) => s,
        Err(e) => panic!("built-in scenario: {e}"),
    };
    let mut g = c.benchmark_group("mission");
    g.sample_size(10);
    g.bench_function("paper-4v-adv1/300s_baseline", |b| {
        b.iter(|| match run_mission(&sc, &Policy::Baseline, black_box(1)) {
            Ok(r) => r.rescued,
            Err(e) => panic!("mission: {e}"),
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
