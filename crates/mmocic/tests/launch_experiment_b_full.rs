//! Experiment (b) in full as real MOOS communities over loopback, from the `missions/launch/`
//! files: `mmocic launch shoreside.moos` (MOOSDB, uFldNodeComms, uFldCollisionDetect,
//! uFldRescueMgr with the 20 swimmers of `swim-pav60-20.txt`, pMOOSBridge) and one
//! `mmocic launch vehicle.moos` per vehicle of `paper-4v-adv1.vehicles` (abe1..abe4 with
//! BHV_Neural_Network on the authors' networks `net-bv/2025_09_04`, adv1 disruptive; MOOSDB,
//! uSimMarineV22, pHelmIvP, pNodeReporter, pContactMgrV20, pSectorSense, pMOOSBridge), each
//! community its own MOOSDB on a free 127.0.0.1 port, joined by `mmocic bridge` only.
//!
//! The test plays pAutoPoke (DEPLOY_ALL, MOOS_MANUAL_OVERRIDE_ALL at the shoreside) and each
//! rescue vehicle's uTimerScript (`RESCUE_REQUEST = vname=<v>` every MOOS second). Once every
//! vehicle's node report has reached the shoreside it deploys and runs 60 s of MOOS time, then
//! asserts that the rescue manager posted RESCUED_SWIMMER (and FOUND_SWIMMER) for a rescue by
//! one of abe1..abe4 within those 60 s, that the swimmer alerts of every swimmer reached every
//! rescue vehicle, that every vehicle's node reports kept reaching the shoreside and every
//! vehicle moved, and that every helm kept its AppTick of 4 Hz in MOOS time (IVPHELM_ITER).
//!
//! Time warp 2 (`MMOCIC_TEST_WARP` overrides it, e.g. 10 with `cargo test --release`): the
//! apps are the debug build and a helm tick of a rescue vehicle (the network, an AvdColregsV22
//! spawned per contact, the op region, the solver) costs some 15-30 ms of CPU, so the five helms
//! alone need about 0.1 core per unit of warp. Measured on the 2-core machine at load 15-25
//! (other builds, benches, training): warp 4 held 2.4-3.5 Hz of MOOS time, warp 2 3.7-4.0 Hz,
//! and 60 MOOS s at warp 2 are 30 s of real time. Each community runs in its own session
//! (see `common::Launched`), as from its own terminal.

use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::time::{Duration, Instant};

use moos_bridge::client::{Client, ClientConfig, ClientHandle};
use moos_bridge::codec::Message;

mod common;
use common::experiment::{
    launch_dir, nets_dir, read_experiment, shore_macros, vehicle_macros, Experiment,
};
use common::{free_port, runtime, Launched};

const EXPERIMENT: &str = "paper-4v-adv1";
const NETS: &str = "2025_09_04";
/// MOOS time warp of every community (2 unless `MMOCIC_TEST_WARP` says otherwise).
fn warp() -> f64 {
    match std::env::var("MMOCIC_TEST_WARP") {
        Ok(w) => w.parse().unwrap_or_else(|_| panic!("MMOCIC_TEST_WARP={w}: not a number")),
        Err(_) => 2.0,
    }
}
/// MOOS seconds after deployment within which a rescue must be recorded.
const RUN_MOOS_S: f64 = 60.0;
/// The helms' AppTick (vehicle.moos) and the least rate in MOOS time we accept (a helm that
/// falls behind makes the run a different experiment, not a slower one).
const HELM_HZ: f64 = 4.0;
const HELM_HZ_MIN: f64 = 0.75 * HELM_HZ;
/// shoreside.moos: uFldRescueMgr's rescue_rng_max.
const RESCUE_RNG_MAX: f64 = 5.0;
/// Real time for the communities to come up and every vehicle to report to the shoreside.
const UP_WAIT: Duration = Duration::from_secs(90);

/// (IVPHELM_ITER, MOOS time of the posting).
type Sample = (f64, f64);

/// What the test's clients saw.
#[derive(Debug, Default)]
struct Seen {
    /// Node reports at the shoreside per vehicle before and after deployment.
    reports_before: Vec<u32>,
    reports_after: Vec<u32>,
    /// The vehicle went more than 2 m from its start after deployment.
    moved: Vec<bool>,
    /// Swimmer alerts at each vehicle's DB, and the swimmer ids they named.
    alerts: Vec<u32>,
    alert_ids: Vec<HashSet<String>>,
    /// Each alerted swimmer's position by id.
    swimmer_at: HashMap<String, (f64, f64)>,
    /// First and last (IVPHELM_ITER, MOOS time) at each vehicle's DB after deployment.
    helm: Vec<Option<(Sample, Sample)>>,
    /// (value, MOOS seconds after deployment).
    rescued: Vec<(String, f64)>,
    found: Vec<(String, f64)>,
    /// MOOS seconds run after deployment.
    elapsed: f64,
    /// Why the run ended early, if it did.
    early: Option<String>,
}

impl Seen {
    fn helm_rate(&self, i: usize) -> f64 {
        match self.helm[i] {
            Some(((i0, t0), (i1, t1))) if t1 > t0 => (i1 - i0) / (t1 - t0),
            _ => 0.0,
        }
    }
}

fn field(v: &str, k: &str) -> Option<String> {
    v.split(',')
        .map(str::trim)
        .find_map(|kv| kv.split_once('=').filter(|(a, _)| *a == k))
        .map(|(_, b)| b.to_string())
}

fn sval(m: &Message) -> String {
    String::from_utf8_lossy(&m.sval).into_owned()
}

/// Distinct loopback ports that were free a moment ago.
fn free_ports(n: usize) -> Vec<u16> {
    let mut ports: Vec<u16> = Vec::new();
    while ports.len() < n {
        let p = free_port();
        if !ports.contains(&p) {
            ports.push(p);
        }
    }
    ports
}

async fn observe(
    ex: &Experiment,
    shore: u16,
    ports: &[u16],
    warp: f64,
    launched: &mut Launched,
) -> Seen {
    let n = ex.vehicles.len();
    let mut seen = Seen {
        reports_before: vec![0; n],
        reports_after: vec![0; n],
        moved: vec![false; n],
        alerts: vec![0; n],
        alert_ids: vec![HashSet::new(); n],
        helm: vec![None; n],
        ..Seen::default()
    };
    // Client 0 at the shoreside, client 1 + i at vehicle i's DB; their mail merged.
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<(usize, Message)>();
    let mut handles: Vec<ClientHandle> = Vec::new();
    let targets = std::iter::once((shore, "test_shore".to_string()))
        .chain(ports.iter().zip(&ex.vehicles).map(|(p, v)| (*p, format!("test_{}", v.name))));
    for (k, (port, name)) in targets.enumerate() {
        let cfg = ClientConfig::new("127.0.0.1", port, name).with_time_warp(warp);
        let (h, mut mail) = Client::start(cfg).expect("client");
        let tx = tx.clone();
        tokio::spawn(async move {
            while let Some(m) = mail.recv().await {
                if tx.send((k, m)).is_err() {
                    break;
                }
            }
        });
        handles.push(h);
    }
    for h in &handles {
        tokio::time::timeout(UP_WAIT, h.wait_connected())
            .await
            .expect("the launched DBs accept clients in time")
            .expect("connected");
    }
    let shore_h = &handles[0];
    for var in ["NODE_REPORT", "RESCUED_SWIMMER", "FOUND_SWIMMER"] {
        shore_h.register(var, 0.0).expect("register");
    }
    for h in &handles[1..] {
        for var in ["SWIMMER_ALERT", "IVPHELM_ITER"] {
            h.register(var, 0.0).expect("register");
        }
    }

    let names: Vec<&str> = ex.vehicles.iter().map(|v| v.name.as_str()).collect();
    let starts: Vec<(f64, f64)> = ex
        .vehicles
        .iter()
        .map(|v| (v.x.parse().expect("start x"), v.y.parse().expect("start y")))
        .collect();
    let mut deployed: Option<f64> = None;
    let mut deadline = tokio::time::Instant::now() + UP_WAIT;
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / warp));
    loop {
        tokio::select! {
            _ = tokio::time::sleep_until(deadline) => {
                seen.early = Some(format!(
                    "real-time limit reached (deployed: {}, {:.1} MOOS s)",
                    deployed.is_some(),
                    seen.elapsed
                ));
                break;
            }
            _ = tick.tick() => {
                let gone = launched.exited();
                if !gone.is_empty() {
                    seen.early = Some(format!("launches ended early (index, status): {gone:?}"));
                    break;
                }
                // uTimerScript's part on every rescue vehicle.
                for (v, h) in ex.vehicles.iter().zip(&handles[1..]) {
                    if v.rescue {
                        let _ = h.notify("RESCUE_REQUEST", format!("vname={}", v.name));
                    }
                }
                match deployed {
                    None if seen.reports_before.iter().all(|r| *r > 0) => {
                        deployed = Some(shore_h.moos_time());
                        // 60 MOOS s are 60 / warp real seconds; the rest is slack.
                        deadline = tokio::time::Instant::now()
                            + Duration::from_secs_f64(RUN_MOOS_S / warp + 60.0);
                    }
                    None => {}
                    Some(t0) => {
                        seen.elapsed = shore_h.moos_time() - t0;
                        if seen.elapsed >= RUN_MOOS_S {
                            break;
                        }
                    }
                }
                if deployed.is_some() {
                    // pAutoPoke's part (repeated: a shoreside bridge link that came up late
                    // still gets it).
                    let _ = shore_h.notify("DEPLOY_ALL", "true");
                    let _ = shore_h.notify("MOOS_MANUAL_OVERRIDE_ALL", "false");
                }
            }
            m = rx.recv() => {
                let Some((k, m)) = m else { break };
                let after = |t: f64| deployed.map(|t0| t - t0);
                match (k, m.key.as_ref()) {
                    (0, b"NODE_REPORT") => {
                        let v = sval(&m);
                        let Some(i) = field(&v, "NAME").and_then(|n| names.iter().position(|x| *x == n))
                        else {
                            continue;
                        };
                        if deployed.is_none() {
                            seen.reports_before[i] += 1;
                            continue;
                        }
                        seen.reports_after[i] += 1;
                        let num = |k: &str| field(&v, k).and_then(|s| s.parse::<f64>().ok());
                        if let (Some(x), Some(y)) = (num("X"), num("Y")) {
                            if (x - starts[i].0).hypot(y - starts[i].1) > 2.0 {
                                seen.moved[i] = true;
                            }
                        }
                    }
                    (0, b"RESCUED_SWIMMER") => {
                        seen.rescued.push((sval(&m), after(m.time).unwrap_or(f64::NAN)));
                    }
                    (0, b"FOUND_SWIMMER") => {
                        seen.found.push((sval(&m), after(m.time).unwrap_or(f64::NAN)));
                    }
                    (k, b"SWIMMER_ALERT") if k > 0 => {
                        seen.alerts[k - 1] += 1;
                        let v = sval(&m);
                        let num = |k: &str| field(&v, k).and_then(|s| s.parse::<f64>().ok());
                        if let (Some(id), Some(x), Some(y)) = (field(&v, "id"), num("x"), num("y")) {
                            seen.swimmer_at.insert(id.clone(), (x, y));
                            seen.alert_ids[k - 1].insert(id);
                        }
                    }
                    (k, b"IVPHELM_ITER") if k > 0 && deployed.is_some() => {
                        let s = (m.dval, m.time);
                        let e = &mut seen.helm[k - 1];
                        *e = Some(e.map_or((s, s), |(first, _)| (first, s)));
                    }
                    _ => {}
                }
            }
        }
    }
    for h in &handles {
        h.close(Duration::from_millis(300)).await;
    }
    seen
}

fn swimmers(dir: &Path, ex: &Experiment) -> usize {
    let text = std::fs::read_to_string(dir.join(&ex.swim_file)).expect("swim file");
    text.lines().filter(|l| l.starts_with("swimmer =")).count()
}

#[test]
fn experiment_b_rescue_manager_records_rescues_within_60_moos_seconds() {
    let t_real = Instant::now();
    let dir = launch_dir();
    let ex = read_experiment(EXPERIMENT);
    assert_eq!(ex.vehicles.iter().filter(|v| v.rescue).count(), 4, "experiment (b)");
    assert_eq!(ex.vehicles.iter().filter(|v| !v.rescue).count(), 1, "experiment (b)");
    let nswim = swimmers(&dir, &ex);
    assert_eq!(nswim, 20, "experiment (b)");
    let nets = nets_dir(NETS);
    let warp = warp();
    let warp_s = warp.to_string();
    let all = free_ports(1 + ex.vehicles.len());
    let (shore, ports) = (all[0], &all[1..]);

    let mut launched = Launched::new();
    launched.spawn(&dir.join("shoreside.moos"), &shore_macros(&ex, shore, ports, &warp_s));
    for (v, p) in ex.vehicles.iter().zip(ports) {
        let policy = v.rescue.then_some(nets.as_path());
        launched
            .spawn(&dir.join("vehicle.moos"), &vehicle_macros(&ex, v, *p, shore, &warp_s, policy));
    }
    let ids = launched.ids();
    let seen = runtime().block_on(observe(&ex, shore, ports, warp, &mut launched));
    let (statuses, err) = launched.stop(Duration::from_secs(30));
    let tail: String = err.lines().rev().take(60).collect::<Vec<_>>().join("\n");
    let real = t_real.elapsed().as_secs_f64();

    let names: Vec<&str> = ex.vehicles.iter().map(|v| v.name.as_str()).collect();
    let rates: Vec<f64> = (0..names.len()).map(|i| seen.helm_rate(i)).collect();
    eprintln!(
        "experiment (b) at warp {warp}: {:.1} MOOS s after deployment, {real:.1} s real in all; \
         rescues {:?}; helm Hz (MOOS time) {rates:.2?}; node reports at the shoreside {:?}; \
         swimmer alerts {:?}",
        seen.elapsed, seen.rescued, seen.reports_after, seen.alerts
    );
    assert!(seen.early.is_none(), "{}\n{tail}", seen.early.as_deref().unwrap_or_default());
    assert!(seen.elapsed >= RUN_MOOS_S, "ran {} MOOS s", seen.elapsed);

    // The rescue manager recorded rescues by the rescue vehicles within 60 MOOS s of the
    // deployment. A swimmer within rescue range of a start position (p04 is 4.5 m from abe3's)
    // is rescued without anybody moving: such rescues do not count.
    let starts: Vec<(f64, f64)> = ex
        .vehicles
        .iter()
        .map(|v| (v.x.parse().expect("start x"), v.y.parse().expect("start y")))
        .collect();
    let far = |v: &str| {
        let at = field(v, "id").and_then(|id| seen.swimmer_at.get(&id).copied());
        at.is_some_and(|(x, y)| starts.iter().all(|s| (x - s.0).hypot(y - s.1) > RESCUE_RNG_MAX))
    };
    let (first, t_first) =
        seen.rescued.iter().find(|(v, t)| *t > 0.0 && far(v)).unwrap_or_else(|| {
            panic!(
            "no RESCUED_SWIMMER of a swimmer away from the start positions in {RUN_MOOS_S} MOOS \
             s after deployment: {:?}",
            seen.rescued
        )
        });
    eprintln!("first rescue {t_first:.1} MOOS s after deployment: {first}");
    assert!(*t_first <= RUN_MOOS_S, "rescued at {t_first} MOOS s");
    let rescuers: Vec<&str> =
        ex.vehicles.iter().filter(|v| v.rescue).map(|v| v.name.as_str()).collect();
    let mut ids_rescued = HashSet::new();
    for (v, _) in &seen.rescued {
        let finder = field(v, "finder").unwrap_or_default();
        assert!(rescuers.contains(&finder.as_str()), "rescue by a rescue vehicle: {v}");
        let id = field(v, "id").unwrap_or_else(|| panic!("rescue names the swimmer: {v}"));
        assert!(ids_rescued.insert(id), "each swimmer is rescued once: {:?}", seen.rescued);
    }
    let found: Vec<&String> = seen.found.iter().map(|(v, _)| v).collect();
    for (v, _) in &seen.rescued {
        assert!(found.contains(&v), "FOUND_SWIMMER with each RESCUED_SWIMMER: {found:?}");
    }

    for (i, v) in ex.vehicles.iter().enumerate() {
        // Node reports of every vehicle reached the shoreside, before and after deployment,
        // and every deployed vehicle moved.
        assert!(seen.reports_before[i] > 0 && seen.reports_after[i] > 0, "{}: {seen:?}", v.name);
        assert!(seen.moved[i], "{} did not move after deployment: {seen:?}", v.name);
        // The helm kept its AppTick in MOOS time.
        assert!(
            rates[i] >= HELM_HZ_MIN,
            "{}'s helm ran {:.2} Hz of MOOS time (AppTick {HELM_HZ}): {rates:?}",
            v.name,
            rates[i]
        );
        if v.rescue {
            // Every swimmer's alert reached every rescue vehicle through the bridge.
            assert_eq!(seen.alert_ids[i].len(), nswim, "{}: {:?}", v.name, seen.alert_ids[i]);
        }
    }

    for (id, st) in ids.iter().zip(&statuses) {
        assert!(st.success(), "launch {id}: {st}\n{tail}");
    }
    // The expansions next to the templates are removed at the end.
    let left = common::expansions_left(&dir, &ids);
    assert!(left.is_empty(), "expansions left behind: {left:?}");
}
