//! `bench-db`: a load generator for any MOOSDB, speaking only the standard protocol.
//!
//! N publishers each post a binary variable of their own (`BENCH_<tag>_P<i>`), M subscribers
//! register for all of them. Every payload starts with the publisher index, a sequence number
//! and the send time (µs since the bench started, one process so one clock), padded to the
//! requested size. Subscribers measure latency, count deliveries and detect gaps.
//!
//! The bench checks that it is not itself the bottleneck and says so when it is:
//! * publishers that cannot keep an offered `rate` although the DB is not pushing back;
//! * a lagging event loop (a 10 ms ticker that fires late);
//! * subscribers whose inbox backs up or overflows (their app side not keeping up).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use bytes::Bytes;
use tokio::time::Instant;

use crate::client::{Client, ClientConfig, ClientError, ClientHandle, MailReceiver};
use crate::codec::DataType;

/// Smallest payload: publisher index (u32), sequence (u64), send time µs (u64).
pub const MIN_PAYLOAD: usize = 20;

/// What to run.
#[derive(Debug, Clone)]
pub struct BenchConfig {
    /// DB host.
    pub host: String,
    /// DB port.
    pub port: u16,
    /// Publisher clients.
    pub publishers: usize,
    /// Subscriber clients.
    pub subscribers: usize,
    /// Publishing time, seconds.
    pub seconds: f64,
    /// Payload bytes per message (at least [`MIN_PAYLOAD`]).
    pub payload: usize,
    /// Offered rate per publisher, messages/s; 0 = as fast as the DB accepts (flood).
    pub rate: f64,
    /// After publishing stops, how long to wait for outstanding deliveries.
    pub drain: Duration,
    /// Time allowed to connect and synchronise all clients.
    pub setup_timeout: Duration,
    /// Outbox bound of each publisher.
    pub publisher_outbox: usize,
    /// Flood mode only: most messages in flight (posted, not yet received by every
    /// subscriber) over all publishers. Keeps the DB's queues short so latencies measure the
    /// DB, not a backlog; 0 = unbounded (pure flood, latency = queueing).
    pub window: u64,
    /// Rate mode only: each publisher posts one message per period `1 / rate` at a phase of
    /// its own (seeded, the same every run), as independent libMOOS apps do, instead of all
    /// publishers posting on a common 2 ms tick (which makes their packets arrive together).
    pub spread: bool,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            host: "127.0.0.1".into(),
            port: 9000,
            publishers: 1,
            subscribers: 1,
            seconds: 5.0,
            payload: 100,
            rate: 0.0,
            drain: Duration::from_secs(3),
            setup_timeout: Duration::from_secs(30),
            publisher_outbox: 256,
            window: 1000,
            spread: false,
        }
    }
}

/// Bench failures (setup problems; measurement problems are reported in [`BenchReport`]).
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Bad parameters.
    #[error("invalid bench parameters: {0}")]
    BadConfig(String),
    /// A client could not connect or post.
    #[error("bench client: {0}")]
    Client(#[from] ClientError),
    /// Clients did not connect / synchronise in time.
    #[error("bench setup timed out: {0}")]
    SetupTimeout(String),
}

/// Results.
#[derive(Debug, Clone, Default)]
pub struct BenchReport {
    /// Messages the publishers should have sent at the offered rate (= `published` in flood mode).
    pub offered: u64,
    /// Messages actually posted.
    pub published: u64,
    /// Deliveries expected: published × subscribers.
    pub expected: u64,
    /// Distinct deliveries received.
    pub delivered: u64,
    /// Deliveries that arrived twice.
    pub duplicates: u64,
    /// Deliveries that arrived after a later sequence number of the same publisher.
    pub out_of_order: u64,
    /// expected − delivered.
    pub lost: u64,
    /// Deliveries per second of publishing window (first post to last delivery).
    pub delivered_per_second: f64,
    /// Latency percentiles, µs.
    pub latency_p50_us: f64,
    /// 99th percentile, µs.
    pub latency_p99_us: f64,
    /// Maximum, µs.
    pub latency_max_us: f64,
    /// Seconds from the first post to the last delivery.
    pub window_seconds: f64,
    /// Time publishers spent blocked on a full outbox (DB back-pressure), summed, seconds.
    pub backpressure_seconds: f64,
    /// Largest lateness of the bench's 10 ms ticker, ms.
    pub loop_lag_max_ms: f64,
    /// Largest subscriber inbox backlog seen.
    pub max_inbox_backlog: usize,
    /// Mail dropped by subscriber inboxes.
    pub inbox_dropped: u64,
    /// Why the bench itself was a bottleneck (empty: it was not).
    pub saturation: Vec<String>,
}

/// Build a payload: publisher index, sequence, send time, zero padding.
pub fn encode_payload(publisher: u32, seq: u64, send_us: u64, size: usize) -> Bytes {
    let mut v = Vec::with_capacity(size.max(MIN_PAYLOAD));
    v.extend_from_slice(&publisher.to_le_bytes());
    v.extend_from_slice(&seq.to_le_bytes());
    v.extend_from_slice(&send_us.to_le_bytes());
    v.resize(size.max(MIN_PAYLOAD), 0);
    Bytes::from(v)
}

/// Read a payload back: `(publisher, seq, send_us)`.
pub fn decode_payload(b: &[u8]) -> Option<(u32, u64, u64)> {
    let p = u32::from_le_bytes(b.get(0..4)?.try_into().ok()?);
    let s = u64::from_le_bytes(b.get(4..12)?.try_into().ok()?);
    let t = u64::from_le_bytes(b.get(12..20)?.try_into().ok()?);
    Some((p, s, t))
}

/// The phase of publisher `i` with `--spread`, a fraction of its period in [0, 1): SplitMix64
/// of its index, so every run (and every DB measured) gets the same phases.
pub fn spread_phase(i: usize) -> f64 {
    let mut z = (i as u64).wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}

/// Percentile (nearest rank) of sorted data.
pub fn percentile(sorted: &[u64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1] as f64
}

/// Growable bit set of received sequence numbers.
#[derive(Default)]
struct SeqSet {
    bits: Vec<u64>,
    count: u64,
    highest: Option<u64>,
}

impl SeqSet {
    /// Insert; returns (new, out_of_order).
    fn insert(&mut self, seq: u64) -> (bool, bool) {
        let (w, b) = ((seq / 64) as usize, seq % 64);
        if w >= self.bits.len() {
            // Sequence numbers are dense from 0; a wild number from a foreign writer is capped.
            if w > (1 << 26) {
                return (false, false);
            }
            self.bits.resize(w + 1, 0);
        }
        let fresh = self.bits[w] & (1 << b) == 0;
        self.bits[w] |= 1 << b;
        let late = self.highest.is_some_and(|h| seq < h);
        if self.highest.is_none_or(|h| seq > h) {
            self.highest = Some(seq);
        }
        if fresh {
            self.count += 1;
        }
        (fresh, late && fresh)
    }
}

struct SubResult {
    latencies: Vec<u64>,
    delivered: u64,
    duplicates: u64,
    out_of_order: u64,
    last_rx_us: u64,
    max_backlog: usize,
    inbox_dropped: u64,
}

struct PubResult {
    published: u64,
    offered: u64,
    blocked: Duration,
    first_us: Option<u64>,
}

fn us_since(origin: Instant) -> u64 {
    origin.elapsed().as_micros() as u64
}

/// Run the bench.
pub async fn run(cfg: BenchConfig) -> Result<BenchReport, BenchError> {
    if cfg.publishers == 0 || cfg.subscribers == 0 {
        return Err(BenchError::BadConfig("need at least one publisher and one subscriber".into()));
    }
    if !(cfg.seconds.is_finite() && cfg.seconds > 0.0) {
        return Err(BenchError::BadConfig("seconds must be > 0".into()));
    }
    if !(cfg.rate.is_finite() && cfg.rate >= 0.0) {
        return Err(BenchError::BadConfig("rate must be >= 0".into()));
    }
    if cfg.payload < MIN_PAYLOAD {
        return Err(BenchError::BadConfig(format!("payload must be at least {MIN_PAYLOAD} bytes")));
    }
    let tag = format!("{}_{}", std::process::id(), us_since_epoch() % 1_000_000);
    let var = |i: usize| format!("BENCH_{tag}_P{i}");
    let sync_var = format!("BENCH_{tag}_SYNC");

    // Connect everybody concurrently.
    let setup_deadline = Instant::now() + cfg.setup_timeout;
    let mk = |name: String, outbox: usize| {
        let mut c = ClientConfig::new(cfg.host.clone(), cfg.port, name);
        c.outbox_capacity = outbox;
        c.reconnect = false;
        c
    };
    let mut connects = Vec::new();
    for i in 0..cfg.subscribers {
        connects.push(tokio::spawn(Client::connect(mk(format!("bench_sub_{tag}_{i}"), 2048))));
    }
    for i in 0..cfg.publishers {
        let c = mk(format!("bench_pub_{tag}_{i}"), cfg.publisher_outbox);
        connects.push(tokio::spawn(Client::connect(c)));
    }
    let mut clients: Vec<(ClientHandle, MailReceiver)> = Vec::new();
    for j in connects {
        let r = tokio::time::timeout_at(setup_deadline, j)
            .await
            .map_err(|_| BenchError::SetupTimeout("connecting clients".into()))?
            .map_err(|e| BenchError::BadConfig(format!("connect task failed: {e}")))?;
        clients.push(r?);
    }
    let pubs: Vec<(ClientHandle, MailReceiver)> = clients.split_off(cfg.subscribers);
    let mut subs = clients;

    for (h, _) in &subs {
        for i in 0..cfg.publishers {
            h.register(&var(i), 0.0)?;
        }
        h.register(&sync_var, 0.0)?;
    }
    for (h, _) in &subs {
        if !h.flush(Duration::from_secs(5)).await {
            return Err(BenchError::SetupTimeout("flushing registrations".into()));
        }
    }
    // Synchronise: publish a probe until every subscriber has seen one, so every registration
    // is known to have been processed before measuring.
    let mut seen = vec![false; subs.len()];
    let mut probe = 0.0;
    while seen.iter().any(|s| !s) {
        if Instant::now() > setup_deadline {
            return Err(BenchError::SetupTimeout("subscribers never saw the sync probe".into()));
        }
        pubs[0].0.notify(&sync_var, probe)?;
        probe += 1.0;
        tokio::time::sleep(Duration::from_millis(100)).await;
        for (k, (_, rx)) in subs.iter_mut().enumerate() {
            for m in rx.drain() {
                if m.key.as_ref() == sync_var.as_bytes() {
                    seen[k] = true;
                }
            }
        }
    }

    let origin = Instant::now();
    let stop = Arc::new(AtomicBool::new(false));
    let published_total = Arc::new(AtomicU64::new(0));
    let publishing_done = Arc::new(AtomicBool::new(false));
    let delivered_total = Arc::new(AtomicU64::new(0));
    let progress = Arc::new(tokio::sync::Notify::new());

    // Event-loop lag monitor.
    let lag_max_us = Arc::new(AtomicU64::new(0));
    let lag_task = {
        let stop = stop.clone();
        let lag = lag_max_us.clone();
        tokio::spawn(async move {
            let period = Duration::from_millis(10);
            let mut next = Instant::now() + period;
            while !stop.load(Ordering::Relaxed) {
                tokio::time::sleep_until(next).await;
                let late = Instant::now().saturating_duration_since(next).as_micros() as u64;
                lag.fetch_max(late, Ordering::Relaxed);
                next += period;
                if next < Instant::now() {
                    next = Instant::now() + period;
                }
            }
        })
    };

    // Subscribers.
    let mut sub_tasks = Vec::new();
    for (h, mut rx) in subs.drain(..) {
        let n_pubs = cfg.publishers;
        let prefix = format!("BENCH_{tag}_P");
        let done = publishing_done.clone();
        let total = published_total.clone();
        let drain = cfg.drain;
        let delivered_total = delivered_total.clone();
        let progress = progress.clone();
        sub_tasks.push(tokio::spawn(async move {
            let mut sets: Vec<SeqSet> = (0..n_pubs).map(|_| SeqSet::default()).collect();
            let mut r = SubResult {
                latencies: Vec::new(),
                delivered: 0,
                duplicates: 0,
                out_of_order: 0,
                last_rx_us: 0,
                max_backlog: 0,
                inbox_dropped: 0,
            };
            let mut drain_deadline: Option<Instant> = None;
            loop {
                if done.load(Ordering::Acquire) {
                    let d = *drain_deadline.get_or_insert_with(|| Instant::now() + drain);
                    if r.delivered >= total.load(Ordering::Acquire) || Instant::now() >= d {
                        break;
                    }
                }
                r.max_backlog = r.max_backlog.max(rx.len());
                let batch =
                    match tokio::time::timeout(Duration::from_millis(50), rx.recv_batch()).await {
                        Ok(Some(b)) => b,
                        Ok(None) => break,
                        Err(_) => continue,
                    };
                let now = us_since(origin);
                for m in batch {
                    if m.data_type != DataType::Binary || !m.key.starts_with(prefix.as_bytes()) {
                        continue;
                    }
                    let Some((p, seq, sent)) = decode_payload(&m.sval) else { continue };
                    let Some(set) = sets.get_mut(p as usize) else { continue };
                    let (fresh, late) = set.insert(seq);
                    if fresh {
                        delivered_total.fetch_add(1, Ordering::AcqRel);
                        r.delivered += 1;
                        r.latencies.push(now.saturating_sub(sent));
                        r.last_rx_us = now;
                    } else {
                        r.duplicates += 1;
                    }
                    if late {
                        r.out_of_order += 1;
                    }
                }
                progress.notify_waiters();
            }
            r.inbox_dropped = h.stats().inbox_dropped;
            h.close(Duration::from_secs(1)).await;
            r
        }));
    }

    // Publishers.
    let mut pub_tasks = Vec::new();
    for (i, (h, _rx)) in pubs.into_iter().enumerate() {
        let name = var(i);
        let stop = stop.clone();
        let total = published_total.clone();
        let rate = cfg.rate;
        let spread = cfg.spread && rate > 0.0;
        let size = cfg.payload;
        let window = if rate > 0.0 { 0 } else { cfg.window };
        let subs_n = cfg.subscribers as u64;
        let delivered_total = delivered_total.clone();
        let progress = progress.clone();
        pub_tasks.push(tokio::spawn(async move {
            let mut r =
                PubResult { published: 0, offered: 0, blocked: Duration::ZERO, first_us: None };
            let start = Instant::now();
            let mut ticker = if spread {
                // One message per period, at this publisher's own phase.
                let period = Duration::from_secs_f64(1.0 / rate);
                let phase = period.mul_f64(spread_phase(i));
                tokio::time::interval_at(start + phase, period)
            } else {
                tokio::time::interval(Duration::from_millis(2))
            };
            ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
            while !stop.load(Ordering::Relaxed) {
                let due = if spread {
                    ticker.tick().await;
                    1
                } else if rate > 0.0 {
                    ticker.tick().await;
                    ((start.elapsed().as_secs_f64() * rate) as u64).saturating_sub(r.published)
                } else {
                    64
                };
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                for _ in 0..due {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    // Flood mode: keep at most `window` messages in flight.
                    while window > 0 && !stop.load(Ordering::Relaxed) {
                        let moved = progress.notified();
                        tokio::pin!(moved);
                        moved.as_mut().enable();
                        let in_flight = total
                            .load(Ordering::Acquire)
                            .saturating_sub(delivered_total.load(Ordering::Acquire) / subs_n);
                        if in_flight < window {
                            break;
                        }
                        let _ = tokio::time::timeout(Duration::from_millis(50), moved).await;
                    }
                    let sent = us_since(origin);
                    r.first_us.get_or_insert(sent);
                    let payload = encode_payload(i as u32, r.published, sent, size);
                    let t0 = Instant::now();
                    if h.notify_wait(&name, payload).await.is_err() {
                        return (r, h);
                    }
                    let waited = t0.elapsed();
                    if waited > Duration::from_micros(500) {
                        r.blocked += waited;
                    }
                    r.published += 1;
                    total.fetch_add(1, Ordering::AcqRel);
                }
                if rate <= 0.0 {
                    tokio::task::yield_now().await;
                }
            }
            r.offered = if rate > 0.0 {
                (start.elapsed().as_secs_f64() * rate) as u64
            } else {
                r.published
            };
            (r, h)
        }));
    }

    tokio::time::sleep(Duration::from_secs_f64(cfg.seconds)).await;
    stop.store(true, Ordering::Relaxed);
    let mut report = BenchReport::default();
    let mut first_us = u64::MAX;
    let mut pub_handles = Vec::new();
    for t in pub_tasks {
        let (r, h) = t.await.map_err(|e| BenchError::BadConfig(format!("publisher task: {e}")))?;
        report.offered += r.offered;
        report.published += r.published;
        report.backpressure_seconds += r.blocked.as_secs_f64();
        if let Some(f) = r.first_us {
            first_us = first_us.min(f);
        }
        pub_handles.push(h);
    }
    for h in &pub_handles {
        // The C++ DB pushes held mail only when someone notifies (§9); our last posts do that.
        let _ = h.flush(Duration::from_secs(2)).await;
    }
    // Each subscriber compares its distinct deliveries with the total published.
    published_total.store(report.published, Ordering::Release);
    publishing_done.store(true, Ordering::Release);

    let mut latencies = Vec::new();
    let mut last_rx = 0u64;
    for t in sub_tasks {
        let r = t.await.map_err(|e| BenchError::BadConfig(format!("subscriber task: {e}")))?;
        report.delivered += r.delivered;
        report.duplicates += r.duplicates;
        report.out_of_order += r.out_of_order;
        report.max_inbox_backlog = report.max_inbox_backlog.max(r.max_backlog);
        report.inbox_dropped += r.inbox_dropped;
        last_rx = last_rx.max(r.last_rx_us);
        latencies.extend(r.latencies);
    }
    for h in pub_handles {
        h.close(Duration::from_secs(1)).await;
    }
    let _ = lag_task.await;

    report.expected = report.published * cfg.subscribers as u64;
    report.lost = report.expected.saturating_sub(report.delivered);
    latencies.sort_unstable();
    report.latency_p50_us = percentile(&latencies, 50.0);
    report.latency_p99_us = percentile(&latencies, 99.0);
    report.latency_max_us = latencies.last().copied().unwrap_or(0) as f64;
    let window = if first_us == u64::MAX || last_rx <= first_us {
        cfg.seconds
    } else {
        (last_rx - first_us) as f64 / 1e6
    };
    report.window_seconds = window;
    report.delivered_per_second = report.delivered as f64 / window.max(1e-6);
    report.loop_lag_max_ms = lag_max_us.load(Ordering::Relaxed) as f64 / 1000.0;

    // Was the bench itself the bottleneck?
    if cfg.rate > 0.0 && (report.published as f64) < 0.95 * report.offered as f64 {
        let pushback = report.backpressure_seconds / cfg.publishers as f64 > 0.05 * cfg.seconds;
        if pushback {
            report.saturation.push(format!(
                "note: offered rate not reached ({} of {} posted) because the DB pushed back \
                 (publishers blocked {:.2} s on full outboxes): the DB is the bottleneck",
                report.published, report.offered, report.backpressure_seconds
            ));
        } else {
            report.saturation.push(format!(
                "publishers could not keep the offered rate ({} of {} posted) without DB \
                 back-pressure: bench-db is CPU-bound",
                report.published, report.offered
            ));
        }
    }
    if report.loop_lag_max_ms > 50.0 {
        report.saturation.push(format!(
            "bench-db's event loop lagged up to {:.1} ms: latencies include bench-side delay",
            report.loop_lag_max_ms
        ));
    }
    if report.inbox_dropped > 0 {
        report.saturation.push(format!(
            "subscribers dropped {} deliveries from full inboxes: part of `lost` is bench-db's",
            report.inbox_dropped
        ));
    } else if report.max_inbox_backlog > 10_000 {
        report.saturation.push(format!(
            "subscriber backlog reached {} messages: bench-db's subscribers lagged",
            report.max_inbox_backlog
        ));
    }
    Ok(report)
}

fn us_since_epoch() -> u64 {
    (crate::client::unix_now() * 1e6) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn payload_round_trip() {
        let p = encode_payload(3, 77, 123456, 100);
        assert_eq!(p.len(), 100);
        assert_eq!(decode_payload(&p), Some((3, 77, 123456)));
        assert_eq!(encode_payload(0, 0, 0, 5).len(), MIN_PAYLOAD);
        assert_eq!(decode_payload(&[1, 2, 3]), None);
    }

    #[test]
    fn spread_phases_are_fixed_fractions_spread_over_the_period() {
        let p: Vec<f64> = (0..32).map(spread_phase).collect();
        assert!(p.iter().all(|&x| (0.0..1.0).contains(&x)));
        assert_eq!(p, (0..32).map(spread_phase).collect::<Vec<_>>());
        // Not all in one 2 ms slot of a 10 ms period: some in each fifth.
        for k in 0..5 {
            let lo = k as f64 / 5.0;
            assert!(p.iter().any(|&x| x >= lo && x < lo + 0.2), "no phase in [{lo}, {})", lo + 0.2);
        }
    }

    #[test]
    fn percentiles() {
        let v: Vec<u64> = (1..=100).collect();
        assert_eq!(percentile(&v, 50.0), 50.0);
        assert_eq!(percentile(&v, 99.0), 99.0);
        assert_eq!(percentile(&v, 100.0), 100.0);
        assert_eq!(percentile(&[], 50.0), 0.0);
        assert_eq!(percentile(&[7], 99.0), 7.0);
    }

    #[test]
    fn seq_set_counts_gaps_and_duplicates() {
        let mut s = SeqSet::default();
        assert_eq!(s.insert(0), (true, false));
        assert_eq!(s.insert(2), (true, false));
        assert_eq!(s.insert(1), (true, true));
        assert_eq!(s.insert(1), (false, false));
        assert_eq!(s.count, 3);
        assert_eq!(s.insert(200), (true, false));
    }
}
