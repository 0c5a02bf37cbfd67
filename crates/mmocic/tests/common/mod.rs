//! Helpers shared by the `mmocic launch` tests: temp files, free ports, the launched child
//! and its SIGTERM shutdown.

#![allow(dead_code)] // each test binary uses its own subset

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_mmocic");

/// A fresh directory under the system temp dir, unique per tag and test process.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmocic_launch_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A loopback port that was free a moment ago.
pub fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    l.local_addr().expect("addr").port()
}

/// Write `text` to `dir/name` and return the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// `mmocic launch FILES...` with stdout discarded and stderr captured.
pub fn spawn_launch(files: &[&Path]) -> Child {
    Command::new(BIN)
        .arg("launch")
        .args(files)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn launch")
}

/// A two-worker tokio runtime for the test's MOOS clients.
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime")
}

/// Send SIGTERM to every child, wait up to `wait` for all of them to exit, and return each
/// one's exit status with the stderr of all of them, in order. Whether `kill` itself
/// succeeded is returned too (false if a child was already gone).
pub fn terminate(children: &mut [Child], wait: Duration) -> (bool, Vec<ExitStatus>, String) {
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
