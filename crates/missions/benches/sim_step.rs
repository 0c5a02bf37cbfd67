//! Criterion bench: 300 s of one vehicle (uSimMarineV22 + embedded PID) at the mission's
//! 10 Hz sim rate (sim.md §1), with the helm's desired heading/speed changing every 0.25 s.

// `criterion_group!` defines a public function it cannot document.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use missions::{SimApp, SimMail, StartPose};

fn run_300s() -> f64 {
    let start = StartPose { x: 13.0, y: -20.0, heading: 181.0, ..StartPose::default() };
    let mut app = SimApp::mission(start, 0.0);
    let mut acc = 0.0;
    for k in 1..=3000u32 {
        let now = f64::from(k) * 0.1;
        // A helm-like desired course that keeps the vehicle turning.
        let des_hdg = (f64::from(k / 3) * 7.0) % 360.0;
        let mail = SimMail {
            desired_heading: Some(des_hdg),
            desired_speed: Some(1.2),
            ..SimMail::default()
        };
        let out = app.iterate(now, &mail);
        if let Some(nav) = out.nav {
            acc += nav.x;
        }
    }
    acc + app.vehicle().state().y
}

fn bench(c: &mut Criterion) {
    c.bench_function("sim_step/300s_one_vehicle_10hz", |b| b.iter(|| black_box(run_300s())));
}

criterion_group!(benches, bench);
criterion_main!(benches);
