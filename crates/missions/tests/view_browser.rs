//! `mmocic view` in a real headless Chromium, driven through chromedriver's WebDriver HTTP API
//! (feature `browser-tests`; needs Debian's `chromium` and `chromium-driver`). A short
//! in-process mission streams its shoreside postings into our MOOSDB (127.0.0.1:0) while the
//! page watches; then a replay of the same mission's alogs seeks to a time. Screenshots go to
//! `target/browser-artifacts/`. Every wait has a timeout.
#![cfg(feature = "browser-tests")]

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use missions::runner::record::{AlogRecorder, MissionRecorder, RecValue};
use missions::runner::{run_mission_recorded, Policy, Scenario};
use missions::view::{self, Replay, Source, ViewState};
use moos_bridge::client::{Client, ClientConfig};
use moos_bridge::db::DbConfig;
use serde_json::{json, Value};
use tokio::net::TcpListener;

const WAIT: Duration = Duration::from_secs(40);

fn artifacts() -> PathBuf {
    let d = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/browser-artifacts"));
    std::fs::create_dir_all(&d).expect("artifact dir");
    d
}

/// One HTTP request to chromedriver; the JSON body of the answer.
fn wd(port: u16, method: &str, path: &str, body: Option<&Value>) -> Value {
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("chromedriver connect");
    s.set_read_timeout(Some(WAIT)).unwrap();
    let b = body.map(|b| b.to_string()).unwrap_or_default();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{b}",
        b.len()
    )
    .unwrap();
    // Read the head, then Content-Length bytes (chromedriver may keep the connection open).
    let mut raw = Vec::new();
    let mut buf = [0u8; 65536];
    let (head_end, len) = loop {
        let n = s.read(&mut buf).unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        assert!(n > 0, "{method} {path}: connection closed early");
        raw.extend_from_slice(&buf[..n]);
        if let Some(i) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&raw[..i]).to_ascii_lowercase();
            let len = head
                .lines()
                .find_map(|l| l.strip_prefix("content-length:"))
                .and_then(|v| v.trim().parse::<usize>().ok())
                .unwrap_or(0);
            break (i + 4, len);
        }
    };
    while raw.len() < head_end + len {
        let n = s.read(&mut buf).unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        assert!(n > 0, "{method} {path}: connection closed early");
        raw.extend_from_slice(&buf[..n]);
    }
    let body = String::from_utf8_lossy(&raw[head_end..head_end + len]).into_owned();
    serde_json::from_str(&body).unwrap_or_else(|e| panic!("{method} {path}: {e}: {body}"))
}

struct Driver {
    child: Child,
    port: u16,
    session: String,
}

impl Driver {
    fn start() -> Driver {
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let child = Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver (apt-get install chromium chromium-driver)");
        let deadline = Instant::now() + WAIT;
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(Instant::now() < deadline, "chromedriver did not start");
            std::thread::sleep(Duration::from_millis(100));
        }
        let profile = std::env::temp_dir().join(format!("mmocic_chromium_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&profile);
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {"binary": "/usr/bin/chromium", "args": [
                "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--window-size=1200,800", format!("--user-data-dir={}", profile.display())
            ]}
        }}});
        let r = wd(port, "POST", "/session", Some(&caps));
        let session =
            r["value"]["sessionId"].as_str().unwrap_or_else(|| panic!("session: {r}")).to_string();
        Driver { child, port, session }
    }
    fn go(&self, url: &str) {
        wd(
            self.port,
            "POST",
            &format!("/session/{}/url", self.session),
            Some(&json!({"url": url})),
        );
    }
    fn js(&self, script: &str) -> Value {
        let r = wd(
            self.port,
            "POST",
            &format!("/session/{}/execute/sync", self.session),
            Some(&json!({"script": script, "args": []})),
        );
        r["value"].clone()
    }
    fn js_async(&self, script: &str) -> Value {
        let r = wd(
            self.port,
            "POST",
            &format!("/session/{}/execute/async", self.session),
            Some(&json!({"script": script, "args": []})),
        );
        r["value"].clone()
    }
    fn screenshot(&self, name: &str) -> PathBuf {
        let r = wd(self.port, "GET", &format!("/session/{}/screenshot", self.session), None);
        let png = base64(r["value"].as_str().expect("screenshot"));
        assert!(png.starts_with(b"\x89PNG"), "a PNG");
        let p = artifacts().join(name);
        std::fs::write(&p, png).unwrap();
        p
    }
    /// Polls `script` until `ok` accepts its value.
    fn wait_for(&self, script: &str, what: &str, ok: impl Fn(&Value) -> bool) -> Value {
        let deadline = Instant::now() + WAIT;
        loop {
            let v = self.js(script);
            if ok(&v) {
                return v;
            }
            assert!(Instant::now() < deadline, "timed out waiting for {what}: last {v}");
            std::thread::sleep(Duration::from_millis(150));
        }
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = wd(self.port, "DELETE", &format!("/session/{}", self.session), None);
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn base64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        _ => 63,
    };
    let bytes: Vec<u8> = s.bytes().filter(|c| !matches!(c, b'=' | b'\n' | b'\r')).collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for ch in bytes.chunks(4) {
        let n =
            ch.iter().fold(0u32, |acc, &c| (acc << 6) | u32::from(val(c))) << (6 * (4 - ch.len()));
        let b = n.to_be_bytes();
        out.extend_from_slice(&b[1..ch.len()]);
    }
    out
}

/// The shoreside's postings of a mission, in order.
#[derive(Default)]
struct Shore(Vec<(f64, String, String)>);

impl MissionRecorder for Shore {
    fn post(&mut self, c: Option<usize>, t: f64, var: &str, _src: &str, v: RecValue<'_>) {
        if c.is_none() {
            if let RecValue::Str(s) = v {
                self.0.push((t, var.to_string(), s.to_string()));
            }
        }
    }
}

const VEHICLES_JS: &str = "return Array.from(document.querySelectorAll('g.vehicle')).map(g => \
    [g.dataset.vname, +g.dataset.x, +g.dataset.y, +g.dataset.heading]);";

fn report_field(r: &str, k: &str) -> f64 {
    r.split(',')
        .find_map(|kv| kv.strip_prefix(&format!("{k}=")))
        .and_then(|v| v.parse().ok())
        .unwrap()
}

/// The NAME of a NODE_REPORT (its first field).
fn report_name(r: &str) -> &str {
    r.split(',').next().unwrap().trim_start_matches("NAME=")
}

/// Each vehicle's last NODE_REPORT among `postings` (the shoreside's, in order), by name.
fn last_reports(postings: &[(f64, String, String)]) -> BTreeMap<String, String> {
    let mut last = BTreeMap::new();
    for (_, var, val) in postings {
        if var == "NODE_REPORT" {
            last.insert(report_name(val).to_string(), val.clone());
        }
    }
    last
}

/// Waits until the page draws exactly the vehicles of `last`, each at the position and
/// heading of its last report; returns what is drawn.
fn wait_all_at_last(d: &Driver, last: &BTreeMap<String, String>) -> Value {
    let what = format!("all {} vehicles at their last report", last.len());
    d.wait_for(VEHICLES_JS, &what, |v| {
        let Some(a) = v.as_array() else { return false };
        a.len() == last.len()
            && a.iter().all(|g| {
                last.get(g[0].as_str().unwrap_or("")).is_some_and(|r| {
                    (g[1].as_f64().unwrap() - report_field(r, "X")).abs() < 0.01
                        && (g[2].as_f64().unwrap() - report_field(r, "Y")).abs() < 0.01
                        && (g[3].as_f64().unwrap() - report_field(r, "HDG")).abs() < 0.01
                })
            })
    })
}

/// Our MOOSDB at `warp` and a live `mmocic view` of it, both on 127.0.0.1:0: (DB port, HTTP port).
fn live_stack(rt: &tokio::runtime::Runtime, warp: f64) -> (u16, u16) {
    rt.block_on(async {
        let l = TcpListener::bind(("127.0.0.1", 0)).await.unwrap();
        let db_port = l.local_addr().unwrap().port();
        let cfg = DbConfig { community: "shoreside".into(), time_warp: warp, ..Default::default() };
        tokio::spawn(moos_bridge::db::run(l, cfg, std::future::pending()));
        let state = Arc::new(Mutex::new(ViewState::default()));
        let s2 = state.clone();
        tokio::spawn(async move {
            view::live::run("127.0.0.1", db_port, "mmocic_view", s2, std::future::pending()).await
        });
        let vl = TcpListener::bind(("127.0.0.1", 0)).await.unwrap();
        let view_port = vl.local_addr().unwrap().port();
        tokio::spawn(view::serve(vl, Source::Live(state), std::future::pending()));
        (db_port, view_port)
    })
}

#[test]
fn issue_16_view_live_and_replay_in_headless_chromium() {
    let mut sc = Scenario::builtin("paper-4v-adv1").expect("scenario");
    sc.time_limit = 60.0;
    let policy = Policy::from_scenario(&sc).expect("policy").unwrap_or(Policy::Baseline);
    let mut shore = Shore::default();
    let r = run_mission_recorded(&sc, &policy, 1, true, &mut shore).expect("mission");
    assert!(!r.rescue_events.is_empty(), "a rescue within 60 s");
    let rescued_id = r.rescue_events[0].1.clone();
    let first_rescue = shore.0.iter().position(|e| e.1 == "RESCUED_SWIMMER").unwrap();

    let rt =
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let (db_port, view_port) = live_stack(&rt, 1.0);
    let (h, _mail) = rt.block_on(async {
        let (h, m) = Client::start(ClientConfig::new("127.0.0.1", db_port, "uMission")).unwrap();
        tokio::time::timeout(WAIT, h.wait_connected()).await.expect("in time").expect("connected");
        (h, m)
    });

    let d = Driver::start();
    d.go(&format!("http://127.0.0.1:{view_port}/"));
    let title = d.js("return document.title;");
    assert_eq!(title, "mmocic view");
    d.wait_for(
        "return window.mmocicView && window.mmocicView.ready === true;",
        "page ready",
        |v| v == true,
    );

    // Stream the mission up to (not including) its first rescue, in order, a little at a time.
    let post = |from: usize, to: usize| {
        for (i, (_, var, val)) in shore.0[from..to].iter().enumerate() {
            h.notify(var, val.as_str()).expect("notify");
            if i % 200 == 199 {
                std::thread::sleep(Duration::from_millis(20));
            }
        }
    };
    post(0, first_rescue);
    let last = last_reports(&shore.0[..first_rescue]);
    assert_eq!(last.len(), 5, "five vehicles reported");
    let drawn = wait_all_at_last(&d, &last);
    eprintln!("drawn: {drawn}");
    let swim_js = format!(
        "var c = document.querySelector('circle.swimmer[data-id=\"{rescued_id}\"]'); return c ? c.dataset.state : null;"
    );
    assert_eq!(d.js(&swim_js), "unfound", "swimmer {rescued_id} before its rescue");
    let shot = d.screenshot("view_live_before_rescue.png");
    assert!(std::fs::metadata(&shot).unwrap().len() > 10_000);

    // The rest of the mission: the swimmer turns found, credited to its finder.
    post(first_rescue, shore.0.len());
    d.wait_for(&swim_js, "the rescued swimmer drawn found", |v| v == "found");
    let finder = d.js(&format!(
        "return document.querySelector('circle.swimmer[data-id=\"{rescued_id}\"]').dataset.finder;"
    ));
    assert_eq!(finder, r.rescue_events[0].2.as_str());
    // A click on a vehicle shows its latest report.
    d.js("document.querySelector('g.vehicle[data-vname=\"abe1\"]').dispatchEvent(new MouseEvent('click', {bubbles: true}));");
    d.wait_for("return document.getElementById('panel').textContent;", "the report panel", |v| {
        v.as_str().is_some_and(|s| s.starts_with("abe1") && s.contains("NAME=abe1"))
    });
    d.screenshot("view_live_after.png");

    // Replay: the same mission's alogs, seek to t = 30 s.
    let dir = std::env::temp_dir().join(format!("mmocic_view_browser_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut rec = AlogRecorder::create(&dir, &sc.vehicle_names()).unwrap();
    run_mission_recorded(&sc, &policy, 1, true, &mut rec).unwrap();
    rec.finish().unwrap();
    let replay = Replay::load(std::slice::from_ref(&dir)).unwrap();
    let want = replay.state_at(30.0);
    let rp = rt.block_on(async {
        let l = TcpListener::bind(("127.0.0.1", 0)).await.unwrap();
        let p = l.local_addr().unwrap().port();
        tokio::spawn(view::serve(l, Source::Replay(Arc::new(replay)), std::future::pending()));
        p
    });
    d.go(&format!("http://127.0.0.1:{rp}/"));
    d.wait_for(
        "return window.mmocicView && window.mmocicView.ready === true;",
        "replay ready",
        |v| v == true,
    );
    let t = d.js_async(
        "var done = arguments[arguments.length - 1]; var v = window.mmocicView; v.playing = false; \
         setTimeout(function () { v.seek(30).then(done); }, 300);",
    );
    assert_eq!(t.as_f64(), Some(30.0));
    let clock =
        d.wait_for("return document.getElementById('clock').textContent;", "clock at 30 s", |v| {
            v == "t = 30.00 s"
        });
    assert_eq!(clock, "t = 30.00 s");
    let drawn = d.js(VEHICLES_JS);
    let a = drawn.as_array().unwrap();
    assert_eq!(a.len(), want.vehicles.len());
    for g in a {
        let v = &want.vehicles[g[0].as_str().unwrap()];
        assert!(
            (g[1].as_f64().unwrap() - v.x).abs() < 0.01
                && (g[2].as_f64().unwrap() - v.y).abs() < 0.01,
            "{g}"
        );
    }
    d.screenshot("view_replay_t30.png");
    drop(d);
    rt.block_on(h.close(Duration::from_millis(200)));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The live viewer at the size the issue names: paper-12v's 12 vehicles (4 rescue + 8
/// disruptive), its shoreside postings streamed into the DB paced at warp 10 (100 MOOS seconds
/// in about 10 s of wall time). Every half second the test reads the page: the frames drawn and,
/// per vehicle, how far (in MOOS seconds) the drawn report trails the newest one posted. The
/// figures are printed and saved as `view_12v_warp10.json` beside the screenshots; they are
/// measurements, not assertions (the machine may be loaded). What is asserted: all 12 vehicles
/// are drawn, and once the stream ends each is drawn at its last report.
#[test]
fn issue_16_view_live_paper_12v_at_warp_10() {
    const WARP: f64 = 10.0;
    let mut sc = Scenario::builtin("paper-12v").expect("scenario");
    sc.time_limit = 100.0;
    let policy = Policy::from_scenario(&sc).expect("policy").unwrap_or(Policy::Baseline);
    let mut shore = Shore::default();
    run_mission_recorded(&sc, &policy, 1, true, &mut shore).expect("mission");
    // Each vehicle's reports in order: (MOOS time, x, y), and its last report.
    let mut history: BTreeMap<String, Vec<(f64, f64, f64)>> = BTreeMap::new();
    for (t, var, val) in &shore.0 {
        if var == "NODE_REPORT" {
            let xy = (*t, report_field(val, "X"), report_field(val, "Y"));
            history.entry(report_name(val).to_string()).or_default().push(xy);
        }
    }
    let last = last_reports(&shore.0);
    assert_eq!(last.len(), 12, "paper-12v reports 12 vehicles");

    let rt =
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    // The DB and the feeder run at warp 10, as a launched community would; the viewer is
    // `mmocic view --moos_port` (its own client at warp 1), as a user would start it.
    let (db_port, view_port) = live_stack(&rt, WARP);
    let (h, _mail) = rt.block_on(async {
        let cfg =
            ClientConfig { time_warp: WARP, ..ClientConfig::new("127.0.0.1", db_port, "uMission") };
        let (h, m) = Client::start(cfg).unwrap();
        tokio::time::timeout(WAIT, h.wait_connected()).await.expect("in time").expect("connected");
        (h, m)
    });
    let d = Driver::start();
    d.go(&format!("http://127.0.0.1:{view_port}/"));
    d.wait_for(
        "return window.mmocicView && window.mmocicView.ready === true;",
        "page ready",
        |v| v == true,
    );

    let frames = |d: &Driver| d.js("return window.mmocicView.frames;").as_f64().unwrap_or(0.0);
    let t0 = shore.0[0].0;
    let start = Instant::now();
    let f0 = frames(&d);
    let (mut i, mut next_sample, mut lags, mut drawn_counts) = (0, 0.5, Vec::new(), Vec::new());
    while i < shore.0.len() {
        let now = t0 + WARP * start.elapsed().as_secs_f64();
        while i < shore.0.len() && shore.0[i].0 <= now {
            h.notify(&shore.0[i].1, shore.0[i].2.as_str()).expect("notify");
            i += 1;
        }
        if start.elapsed().as_secs_f64() >= next_sample {
            next_sample += 0.5;
            let posted = shore.0[i - 1].0;
            let drawn = d.js(VEHICLES_JS);
            let a = drawn.as_array().cloned().unwrap_or_default();
            drawn_counts.push(a.len());
            for g in &a {
                let Some(hist) = history.get(g[0].as_str().unwrap_or("")) else { continue };
                let (x, y) = (g[1].as_f64().unwrap_or(f64::NAN), g[2].as_f64().unwrap_or(f64::NAN));
                let newest = hist.iter().rev().find(|r| r.0 <= posted);
                let shown = hist
                    .iter()
                    .rev()
                    .filter(|r| r.0 <= posted)
                    .find(|r| (r.1 - x).abs() < 0.01 && (r.2 - y).abs() < 0.01);
                if let (Some(n), Some(s)) = (newest, shown) {
                    lags.push(n.0 - s.0);
                }
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let wall = start.elapsed().as_secs_f64();
    let fps = (frames(&d) - f0) / wall;
    wait_all_at_last(&d, &last);
    let clock = d.js("return document.getElementById('clock').textContent + ' ' + document.getElementById('warp').textContent;");
    let shot = d.screenshot("view_live_12v_warp10.png");
    assert!(std::fs::metadata(&shot).unwrap().len() > 10_000);
    lags.sort_by(f64::total_cmp);
    let q = |p: f64| lags.get(((lags.len() as f64 - 1.0) * p).round() as usize).copied();
    let figures = json!({
        "vehicles": 12, "warp": WARP, "moos_seconds": sc.time_limit, "postings": shore.0.len(),
        "wall_seconds": wall, "frames_per_second": fps, "samples": drawn_counts.len(),
        "vehicles_drawn_min": drawn_counts.iter().min(), "lag_samples": lags.len(),
        "lag_moos_s_p50": q(0.5), "lag_moos_s_p95": q(0.95), "lag_moos_s_max": lags.last(), "page_clock": clock,
    });
    eprintln!("view at 12 vehicles, warp {WARP}: {figures}");
    std::fs::write(artifacts().join("view_12v_warp10.json"), figures.to_string()).unwrap();
    assert!(drawn_counts.iter().skip(4).all(|&n| n == 12), "12 vehicles drawn: {drawn_counts:?}");
    drop(d);
    rt.block_on(h.close(Duration::from_millis(200)));
}
