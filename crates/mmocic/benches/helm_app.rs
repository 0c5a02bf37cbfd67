//! `mmocic helm` as a vehicle runs it (issue 19): the app's CPU per helm iteration.
//!
//! Our MOOSDB (in this process, 127.0.0.1 port 0), the `mmocic helm` binary as its own process
//! on the authors' rescue-vehicle configuration, and a feeder client. The helm block is the
//! authors' `meta_vehicle.moos` pHelmIvP block (ok_skew any, app_logging, goals_mandatory,
//! hold_on_app pContactMgrV20, course:0:359:360 x speed:0:3:31) at 10 Hz, on their
//! `meta_vehicle.bhv` expanded with their launch macros for a rescue vehicle with the 8-vehicle
//! hardware team's network: BHV_Neural_Network, 11 BHV_AvdColregsV22 spawned from
//! CONTACT_INFO (one per contact) and BHV_OpRegionV24 with ownship between the save and halt
//! polygons (the helm_tick bench's workload, 13 functions). BHV_IPF is posted, as pHelmIvP
//! does by default.
//!
//! The feeder connects as `pContactMgrV20` (so the helm's hold_on_app is released) and every
//! 0.5 s posts NAV_X/Y/HEADING/SPEED, a SECTOR_SENSOR_READING (alternating between two) and
//! 11 NODE_REPORTs. The helm's CPU (utime + stime of /proc/PID/stat, and the threads' run time
//! from /proc/PID/task/*/schedstat) is read at the start and end of a window; iterations are
//! the difference of the helm's IVPHELM_ITER over the same window.
//!
//! `cargo bench -p mmocic --bench helm_app` (release). `HELM_APP_SECS` sets the window
//! (default 20 s), `HELM_APP_WINDOWS` the number of windows (default 3), `HELM_APP_TICK` the
//! AppTick (default 10), `HELM_APP_BIN` another `mmocic` binary (a before/after comparison).
//! Prints figures; asserts only the workload (13 functions, BHV_IPF
//! posted), never a time.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use moos_bridge::client::{Client, ClientConfig, ClientHandle, MailReceiver};
use moos_bridge::codec::DataType;
use tokio::net::TcpListener;
use tokio::time::timeout;

const BIN: &str = env!("CARGO_BIN_EXE_mmocic");
const WAIT: Duration = Duration::from_secs(60);

/// Ownship between the op region's save and halt polygons (5 m outside its first edge,
/// heading out): the helm_tick bench's `OWN`.
const OWN: (f64, f64, f64) = (-9.91, -17.61, 334.6);
/// Where ownship starts (inside the region, so the op region arms its save-polygon logic).
const OWN_IN: (f64, f64) = (-2.6, -33.0);
const CONTACTS: usize = 11;

const READINGS: [&str; 2] = [
    "0.947368,0,0,0,0.2,0,0,0,0.0909091,0.0909091,0.0909091,0,0,0,0.0909091,0.0909091",
    "0,0.5,0,0,0,0,0.3,0,0.0909091,0,0.0909091,0.0909091,0,0.0909091,0,0.0909091",
];

fn contact_report(k: usize, t: f64) -> String {
    // As helm_tick (contacts ahead, roughly head-on), but within 12..18.6 m instead of
    // 12..19.5 m: at 19.5 m a contact is a few cm from the COLREGs behaviors' pwt_outer_dist
    // (20 m) once its reported position is rounded, and in real time (reports and NAV_* at
    // slightly different times) it drops in and out of the workload.
    let bearing = OWN.2 - 50.0 + 10.0 * k as f64;
    let range = 12.0 + (k % 4) as f64 * 2.2;
    let (x, y) =
        (OWN.0 + range * bearing.to_radians().sin(), OWN.1 + range * bearing.to_radians().cos());
    let hdg = (bearing + 180.0 + (k as f64 - 5.0) * 2.0).rem_euclid(360.0);
    format!("NAME=c{k:02},X={x:.1},Y={y:.1},SPD=1.2,HDG={hdg:.0},TYPE=kayak,LENGTH=3,TIME={t:.3}")
}

fn learn_dir() -> PathBuf {
    mmocic_tests::data_path("moos-ivp-learn/missions/alpha_learn")
}

fn mission_text(port: u16, tick: u32) -> String {
    let bhv = learn_dir().join("meta_vehicle.bhv");
    format!(
        "ServerHost = 127.0.0.1\nServerPort = {port}\nCommunity = abe\nMOOSTimeWarp = 1\n\
         LatOrigin = 43.825300\nLongOrigin = -70.330400\n\n\
         ProcessConfig = pHelmIvP\n{{\n  AppTick = {tick}\n  CommsTick = {tick}\n\n  \
         ok_skew = any\n\n  app_logging = true\n  behaviors = {}\n  verbose = false\n  \
         domain = course:0:359:360\n  domain = speed:0:3:31\n  hold_on_app = pContactMgrV20\n\n  \
         goals_mandatory = true\n}}\n",
        bhv.display()
    )
}

fn macros() -> Vec<String> {
    let net = learn_dir().join("net-bv/2025_09_09/neural_network_abe1.csv");
    vec![
        "VNAME=abe".into(),
        "VROLE=rescue".into(),
        "PRIMARY_BEHAVIOR=NeuralNetwork".into(),
        "PRIMARY_BEHAVIOR_WEIGHT=100".into(),
        "COLREGS_WEIGHT=350".into(),
        format!("NEURAL_NETWORK_CONFIG={}", net.display()),
        "SWIMMER_SECTORS=8".into(),
        "VEHICLE_SECTORS=8".into(),
        "R_SENSE_VEHICLES=yes".into(),
        "START_POS=13,-20".into(),
    ]
}

/// CPU of a process: (utime + stime in clock ticks, run time of its live threads in ns).
fn cpu_of(pid: u32) -> (u64, u64) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Fields after the command name's closing parenthesis: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or_default();
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = f.get(11).and_then(|s| s.parse::<u64>().ok()).unwrap_or(0)
        + f.get(12).and_then(|s| s.parse::<u64>().ok()).unwrap_or(0);
    let mut ns = 0u64;
    if let Ok(dir) = std::fs::read_dir(format!("/proc/{pid}/task")) {
        for t in dir.flatten() {
            let s = std::fs::read_to_string(t.path().join("schedstat")).unwrap_or_default();
            ns += s.split_whitespace().next().and_then(|v| v.parse::<u64>().ok()).unwrap_or(0);
        }
    }
    (ticks, ns)
}

fn clock_ticks_per_second() -> f64 {
    Command::new("getconf")
        .arg("CLK_TCK")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.trim().parse::<f64>().ok())
        .unwrap_or(100.0)
}

/// What the feeder saw of the helm's postings.
#[derive(Default)]
struct Seen {
    iter: AtomicU64,
    ipf_cnt: AtomicU64,
    pcs: AtomicU64,
    ipf_packets: AtomicU64,
    ipf_bytes: AtomicU64,
    heading: AtomicU64,
    /// IVPHELM_IPF_CNT postings with 13 functions, and with another count.
    ipf13: AtomicU64,
    ipf_other: AtomicU64,
    /// The last IVPHELM_BHV_ACTIVE.
    active: std::sync::Mutex<String>,
}

async fn watch(mut rx: MailReceiver, seen: Arc<Seen>) {
    while let Some(m) = rx.recv().await {
        let key = String::from_utf8_lossy(&m.key);
        let d = m.dval;
        match (key.as_ref(), m.data_type) {
            ("IVPHELM_ITER", DataType::Double) => seen.iter.store(d as u64, Ordering::Relaxed),
            ("IVPHELM_IPF_CNT", DataType::Double) => {
                seen.ipf_cnt.store(d as u64, Ordering::Relaxed);
                let n = if d == 13.0 { &seen.ipf13 } else { &seen.ipf_other };
                n.fetch_add(1, Ordering::Relaxed);
            }
            ("IVPHELM_BHV_ACTIVE", _) => {
                if let Ok(mut a) = seen.active.lock() {
                    *a = String::from_utf8_lossy(&m.sval).into_owned();
                }
            }
            ("IVPHELM_TOTAL_PCS_FORMED", DataType::Double) => {
                seen.pcs.store(d as u64, Ordering::Relaxed)
            }
            ("DESIRED_HEADING", DataType::Double) => {
                seen.heading.store(d.to_bits(), Ordering::Relaxed)
            }
            ("BHV_IPF", _) => {
                seen.ipf_packets.fetch_add(1, Ordering::Relaxed);
                seen.ipf_bytes.fetch_add(m.sval.len() as u64, Ordering::Relaxed);
            }
            _ => {}
        }
    }
}

fn post_nav(c: &ClientHandle, pos: (f64, f64), k: usize) {
    let _ = c.notify("NAV_X", pos.0);
    let _ = c.notify("NAV_Y", pos.1);
    let _ = c.notify("NAV_HEADING", OWN.2 + (k % 2) as f64);
    let _ = c.notify("NAV_SPEED", 1.0);
    let _ = c.notify("SECTOR_SENSOR_READING", READINGS[k % 2]);
}

/// The 0.5 s inputs: NAV_*, a sensor reading and the 11 contacts' NODE_REPORTs.
fn feed(c: &ClientHandle, k: usize) {
    post_nav(c, (OWN.0, OWN.1), k);
    let t = c.moos_time();
    for n in 0..CONTACTS {
        let _ = c.notify("NODE_REPORT", contact_report(n, t));
    }
}

/// [`feed`] every 0.5 s for `secs` seconds.
async fn feed_for(c: &ClientHandle, k: &mut usize, secs: f64) {
    let t0 = Instant::now();
    let mut next = Instant::now();
    while t0.elapsed().as_secs_f64() < secs {
        if Instant::now() >= next {
            feed(c, *k);
            *k += 1;
            next += Duration::from_millis(500);
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

struct Helm(Child);

impl Drop for Helm {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn spawn_helm(dir: &Path, mission: &Path) -> Helm {
    let log = std::fs::File::create(dir.join("helm.stderr")).expect("helm stderr file");
    let bin = std::env::var("HELM_APP_BIN").unwrap_or_else(|_| BIN.to_string());
    let child = Command::new(bin)
        .arg("helm")
        .arg(mission)
        .args(macros())
        .stdout(Stdio::null())
        .stderr(Stdio::from(log))
        .spawn()
        .expect("spawn mmocic helm");
    Helm(child)
}

async fn wait_until(what: &str, mut ok: impl FnMut() -> bool, tick: impl Fn(usize)) {
    let t0 = Instant::now();
    let mut k = 0usize;
    while !ok() {
        assert!(t0.elapsed() < WAIT, "timed out waiting for {what}");
        tick(k);
        k += 1;
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
}

async fn bench() {
    let secs: f64 =
        std::env::var("HELM_APP_SECS").ok().and_then(|s| s.parse().ok()).unwrap_or(20.0);
    let windows: usize =
        std::env::var("HELM_APP_WINDOWS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    let tick: u32 = std::env::var("HELM_APP_TICK").ok().and_then(|s| s.parse().ok()).unwrap_or(10);
    let dir = std::env::temp_dir().join(format!("mmocic_helm_app_bench_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");

    let listener = TcpListener::bind(("127.0.0.1", 0)).await.expect("bind 127.0.0.1:0");
    let port = listener.local_addr().expect("local addr").port();
    let cfg = moos_bridge::db::DbConfig { community: "abe".into(), ..Default::default() };
    let (stop_db, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let db = tokio::spawn(moos_bridge::db::run(listener, cfg, async move {
        let _ = stop_rx.await;
    }));

    let mission = dir.join("abe.moos");
    std::fs::write(&mission, mission_text(port, tick)).expect("write mission");
    let helm = spawn_helm(&dir, &mission);
    let pid = helm.0.id();

    let ccfg = ClientConfig::new("127.0.0.1", port, "pContactMgrV20");
    let (c, rx) =
        timeout(WAIT, Client::connect(ccfg)).await.expect("connect in time").expect("connect");
    for v in [
        "IVPHELM_ITER",
        "IVPHELM_IPF_CNT",
        "IVPHELM_TOTAL_PCS_FORMED",
        "DESIRED_HEADING",
        "BHV_IPF",
        "IVPHELM_BHV_ACTIVE",
    ] {
        c.register(v, 0.0).expect("register");
    }
    let seen = Arc::new(Seen::default());
    let watcher = tokio::spawn(watch(rx, seen.clone()));

    // Deploy inside the region until the helm iterates, then out with the contacts.
    let _ = c.notify("MOOS_MANUAL_OVERRIDE", "false");
    let _ = c.notify("DEPLOY", "true");
    wait_until(
        "the helm's first iterations",
        || seen.iter.load(Ordering::Relaxed) > 5,
        |k| post_nav(&c, OWN_IN, k),
    )
    .await;
    for k in 0..CONTACTS {
        let _ = c.notify("CONTACT_INFO", format!("name=c{k:02} # contact=c{k:02}"));
    }
    wait_until("13 functions", || seen.ipf_cnt.load(Ordering::Relaxed) == 13, |k| feed(&c, k))
        .await;
    // Warm up a little more (spawning done, buffers grown).
    let mut k = 0usize;
    feed_for(&c, &mut k, 3.0).await;

    let hz = clock_ticks_per_second();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "helm_app: mmocic helm pid {pid}, AppTick {tick}, {windows} windows of {secs} s, \
         loadavg {}",
        load.trim()
    );
    let mut per_iter = Vec::new();
    for w in 0..windows {
        let (t0, ns0) = cpu_of(pid);
        let i0 = seen.iter.load(Ordering::Relaxed);
        let (p0, b0) =
            (seen.ipf_packets.load(Ordering::Relaxed), seen.ipf_bytes.load(Ordering::Relaxed));
        let (f13_0, fo_0) =
            (seen.ipf13.load(Ordering::Relaxed), seen.ipf_other.load(Ordering::Relaxed));
        let wall = Instant::now();
        feed_for(&c, &mut k, secs).await;
        let (t1, ns1) = cpu_of(pid);
        let i1 = seen.iter.load(Ordering::Relaxed);
        let (p1, b1) =
            (seen.ipf_packets.load(Ordering::Relaxed), seen.ipf_bytes.load(Ordering::Relaxed));
        let iters = i1.saturating_sub(i0).max(1);
        let cpu_ms = (t1 - t0) as f64 / hz * 1000.0;
        let run_ms = (ns1.saturating_sub(ns0)) as f64 / 1e6;
        let fns = seen.ipf_cnt.load(Ordering::Relaxed);
        let pcs = seen.pcs.load(Ordering::Relaxed);
        let f13 = seen.ipf13.load(Ordering::Relaxed) - f13_0;
        let fo = seen.ipf_other.load(Ordering::Relaxed) - fo_0;
        let active = seen.active.lock().map(|a| a.clone()).unwrap_or_default();
        println!(
            "  window {w}: IVPHELM_IPF_CNT 13 in {f13} postings, other in {fo}; last {fns} \
             functions, active {active}"
        );
        assert!(fo * 10 <= f13, "the workload changed: {fns} functions ({active})");
        assert!(p1 > p0, "BHV_IPF is posted");
        println!(
            "  window {w}: {iters} iterations in {:.1} s wall; CPU {:.3} ms/iteration (stat), \
             {:.3} ms/iteration (schedstat); {pcs} pieces; BHV_IPF {:.1} \
             packets, {:.0} bytes per iteration",
            wall.elapsed().as_secs_f64(),
            cpu_ms / iters as f64,
            run_ms / iters as f64,
            (p1 - p0) as f64 / iters as f64,
            (b1 - b0) as f64 / iters as f64,
        );
        per_iter.push(run_ms / iters as f64);
    }
    per_iter.sort_by(f64::total_cmp);
    println!(
        "helm_app: median {:.3} ms CPU per iteration (schedstat), min {:.3}, max {:.3}",
        per_iter[per_iter.len() / 2],
        per_iter[0],
        per_iter[per_iter.len() - 1]
    );
    drop(helm);
    c.close(Duration::from_secs(2)).await;
    watcher.abort();
    let _ = stop_db.send(());
    let _ = timeout(WAIT, db).await;
    let _ = std::fs::remove_dir_all(&dir);
}

fn main() {
    // `cargo test --benches` runs bench targets with `--bench` absent: do nothing then.
    if !std::env::args().any(|a| a == "--bench") {
        println!("helm_app: run with `cargo bench -p mmocic --bench helm_app`");
        return;
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(bench());
}
