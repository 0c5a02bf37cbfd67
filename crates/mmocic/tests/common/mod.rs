//! Helpers shared by the `mmocic launch` tests: temp files, free ports, the launched child
//! and its SIGTERM shutdown.

#![allow(dead_code)] // each test binary uses its own subset

pub(crate) mod experiment;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The binary under test.
pub(crate) const BIN: &str = env!("CARGO_BIN_EXE_mmocic");

/// A fresh directory under the system temp dir, unique per tag and test process.
pub(crate) fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmocic_launch_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A loopback port that was free a moment ago.
pub(crate) fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr").port()
}

/// Write `text` to `dir/name` and return the path.
pub(crate) fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// `mmocic launch FILES...` with stdout discarded and stderr captured.
pub(crate) fn spawn_launch(files: &[&Path]) -> Child {
    Command::new(BIN)
        .arg("launch")
        .args(files)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn launch")
}

/// A two-worker tokio runtime for the test's MOOS clients.
pub(crate) fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime")
}

/// Send SIGTERM to every child, wait up to `wait` for all of them to exit, and return each
/// one's exit status with the stderr of all of them, in order. Whether `kill` itself
/// succeeded is returned too (false if a child was already gone).
pub(crate) fn terminate(children: &mut [Child], wait: Duration) -> (bool, Vec<ExitStatus>, String) {
    let mut killed = true;
    for c in children.iter() {
        let st = Command::new("kill").arg("-TERM").arg(c.id().to_string()).status();
        killed &= st.is_ok_and(|s| s.success());
    }
    let t0 = Instant::now();
    let mut statuses = Vec::new();
    let mut err = String::new();
    for c in children.iter_mut() {
        let status = loop {
            if let Some(s) = c.try_wait().expect("try_wait") {
                break s;
            }
            assert!(t0.elapsed() < wait, "launch did not stop after SIGTERM");
            std::thread::sleep(Duration::from_millis(50));
        };
        statuses.push(status);
        if let Some(mut e) = c.stderr.take() {
            let _ = e.read_to_string(&mut err);
        }
    }
    (killed, statuses, err)
}

fn signal(sig: &str, target: &str) -> bool {
    Command::new("kill")
        .arg(sig)
        .arg("--")
        .arg(target)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Launched `mmocic launch` processes, each the leader of its own session and process group
/// (so its apps are in that group too) with its stderr drained by a thread (a full pipe would
/// block the apps logging through it). A session per community is what a community started
/// from its own terminal gets; with the kernel's autogroup scheduling (on by default) it also
/// keeps a shared, loaded machine from squeezing all communities of a test into the one CPU
/// share of the test's session. [`Launched::stop`] is the orderly end; if the guard is dropped
/// instead (a failed assertion, a panic), every launcher still running gets SIGTERM and, after
/// 20 s, its whole process group SIGKILL, so no app outlives the test.
#[derive(Default)]
pub(crate) struct Launched {
    children: Vec<Child>,
    drains: Vec<JoinHandle<String>>,
}

impl Launched {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// `mmocic launch FILE ARGS...` (stdout discarded).
    pub(crate) fn spawn(&mut self, file: &Path, args: &[String]) {
        // setsid(1) execs (it forks only when called as a group leader, which this child is
        // not), so the child's pid is the launcher's and also its session and group id.
        let mut child = Command::new("setsid")
            .arg(BIN)
            .arg("launch")
            .arg(file)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn setsid mmocic launch");
        let mut err = child.stderr.take().expect("piped stderr");
        self.drains.push(std::thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = err.read_to_end(&mut buf);
            String::from_utf8_lossy(&buf).into_owned()
        }));
        self.children.push(child);
    }

    /// The launchers' process ids, in spawn order.
    pub(crate) fn ids(&self) -> Vec<u32> {
        self.children.iter().map(Child::id).collect()
    }

    /// The launchers that have already exited, with their status.
    pub(crate) fn exited(&mut self) -> Vec<(usize, ExitStatus)> {
        let mut out = Vec::new();
        for (i, c) in self.children.iter_mut().enumerate() {
            if let Ok(Some(st)) = c.try_wait() {
                out.push((i, st));
            }
        }
        out
    }

    /// SIGTERM every launcher, wait up to `wait` for all to exit (the group is SIGKILLed
    /// after that and the test fails), and return every exit status with the stderr of all
    /// of them, in spawn order.
    pub(crate) fn stop(mut self, wait: Duration) -> (Vec<ExitStatus>, String) {
        for c in &self.children {
            signal("-TERM", &c.id().to_string());
        }
        let t0 = Instant::now();
        let mut statuses = Vec::new();
        let mut late = Vec::new();
        for c in self.children.iter_mut() {
            loop {
                if let Some(s) = c.try_wait().expect("try_wait") {
                    statuses.push(s);
                    break;
                }
                if t0.elapsed() > wait {
                    late.push(c.id());
                    signal("-KILL", &format!("-{}", c.id()));
                    statuses.push(c.wait().expect("wait"));
                    break;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        self.children.clear();
        let err: String =
            std::mem::take(&mut self.drains).into_iter().filter_map(|d| d.join().ok()).collect();
        assert!(late.is_empty(), "launch {late:?} did not stop after SIGTERM:\n{err}");
        (statuses, err)
    }
}

impl Drop for Launched {
    fn drop(&mut self) {
        if self.children.is_empty() {
            return;
        }
        for c in &self.children {
            signal("-TERM", &c.id().to_string());
        }
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(20)
            && self.children.iter_mut().any(|c| matches!(c.try_wait(), Ok(None)))
        {
            std::thread::sleep(Duration::from_millis(50));
        }
        for c in self.children.iter_mut() {
            if matches!(c.try_wait(), Ok(None)) {
                // The group, not only the launcher (not reaped yet, so its group id is still
                // its own): apps it could not stop die with it.
                signal("-KILL", &format!("-{}", c.id()));
                let _ = c.wait();
            }
        }
    }
}

/// A MOOS client named `name` at the launched DB on `port` (MOOS time warped by `warp`),
/// connected within `wait` (a failure names the port and the client).
pub(crate) async fn connect(
    port: u16,
    name: &str,
    warp: f64,
    wait: Duration,
) -> (moos_bridge::client::ClientHandle, moos_bridge::client::MailReceiver) {
    let cfg = moos_bridge::client::ClientConfig::new("127.0.0.1", port, name).with_time_warp(warp);
    let (h, mail) = moos_bridge::client::Client::start(cfg).expect("client");
    tokio::time::timeout(wait, h.wait_connected())
        .await
        .unwrap_or_else(|_| panic!("the launched DB on port {port} accepts {name} in time"))
        .expect("connected");
    (h, mail)
}

/// The launch expansions (`*.launch-<id>*`) of the launches `ids` still in `dir`; the launcher
/// removes them at the end, so a finished test expects none.
pub(crate) fn expansions_left(dir: &Path, ids: &[u32]) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("read dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".launch-") && ids.iter().any(|id| n.contains(&id.to_string())))
        .collect()
}
