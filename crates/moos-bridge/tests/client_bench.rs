//! bench-db's engine against our DB: every posted message is delivered to every subscriber.

mod client_support;

use std::time::Duration;

use client_support::*;
use moos_bridge::client::tools::bench::{run, BenchConfig};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bench_counts_every_delivery() {
    let db = OurDb::start(0).await;
    for (rate, window) in [(200.0, 0), (0.0, 200)] {
        let cfg = BenchConfig {
            host: "127.0.0.1".into(),
            port: db.port,
            publishers: 2,
            subscribers: 2,
            seconds: 0.5,
            payload: 64,
            rate,
            window,
            drain: Duration::from_secs(3),
            ..BenchConfig::default()
        };
        let r =
            tokio::time::timeout(WAIT, run(cfg)).await.expect("bench in time").expect("bench ok");
        assert!(r.published > 0);
        assert_eq!(r.expected, r.published * 2);
        assert_eq!(r.lost, 0, "{r:?}");
        assert_eq!(r.delivered, r.expected);
        assert_eq!(r.duplicates, 0);
        assert!(r.latency_p50_us > 0.0 && r.latency_p99_us >= r.latency_p50_us);
        assert!(r.delivered_per_second > 0.0);
    }
}
