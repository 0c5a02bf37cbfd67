//! Issue 15: `missions/launch/launch.sh` for real, on a short mission: one rescue vehicle and
//! two swimmers a few metres ahead of it, as real `mmocic launch` communities (shoreside +
//! vehicle) on free loopback ports. `--until-finished` stops every community once the rescue
//! manager posts UFRM_FINISHED, and the summary line counts the rescues and the MOOS time.
//! The short experiment is written into a copy of `missions/` (launch.sh reads
//! `EXPERIMENT.vehicles` beside itself); every wait has a timeout.

mod common;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A base port with `n` consecutive free loopback ports (launch.sh's --port-base).
fn free_port_run(n: u16) -> u16 {
    let seed = u64::from(std::process::id()) * 7919;
    for k in 0..200u64 {
        let base = 20000 + ((seed + k * 977) % 40000) as u16;
        if (0..n).all(|i| std::net::TcpListener::bind(("127.0.0.1", base + i)).is_ok()) {
            return base;
        }
    }
    panic!("no {n} consecutive free ports");
}

/// A copy of `missions/` with the short experiment `short` in `launch/`.
fn short_experiment(top: &Path) -> PathBuf {
    let repo = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let st = Command::new("cp").arg("-r").arg(repo.join("missions")).arg(top).status().unwrap();
    assert!(st.success());
    let launch = top.join("missions/launch");
    // abe1 as in experiment (b) (heading 154.64: 0.43 east, 0.90 south per metre); the two
    // swimmers 6 and 10 m ahead of it.
    std::fs::write(
        launch.join("short.vehicles"),
        "REGION pts={60,10:-30.3602,-32.8374:-4.6578,-87.0535:85.7024,-44.2161}\n\
         SWIM_FILE swim-short.txt\n\
         VEHICLE abe1 rescue 9001 31.42 -9.08 154.64\n",
    )
    .unwrap();
    std::fs::write(
        launch.join("swim-short.txt"),
        "poly = pts={60,10:-30.3602,-32.8374:-4.6578,-87.0535:85.7024,-44.2161}\n\
         swimmer = name=p01, x=34.0, y=-14.5\n\
         swimmer = name=p02, x=35.7, y=-18.1\n",
    )
    .unwrap();
    launch.join("launch.sh")
}

/// True if a process of group `pgid` is still alive.
fn group_alive(pgid: u32) -> bool {
    Command::new("kill")
        .args(["-0", "--", &format!("-{pgid}")])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn issue_15_launch_script_until_finished_stops_everything_and_prints_the_summary() {
    let top = common::temp_dir("launch_script");
    let script = short_experiment(&top);
    let base = free_port_run(2);
    // Its own session (setsid execs: the pid is the script's, and its group's id), so that
    // every app it started can be found, and killed if the test fails.
    let mut child = Command::new("setsid")
        .arg("bash")
        .arg(&script)
        .args(["short", "--policy", "baseline", "--warp", "10", "--until-finished"])
        .args(["--port-base", &base.to_string()])
        .env("MMOCIC", common::BIN)
        .env_remove("RUST_LOG")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn launch.sh");
    let pid = child.id();
    let mut err = child.stderr.take().unwrap();
    let drain = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t0.elapsed() > Duration::from_secs(150) {
            break None;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let Some(status) = status else {
        let _ = Command::new("kill").args(["-KILL", "--", &format!("-{pid}")]).status();
        let _ = child.wait();
        panic!("launch.sh --until-finished still running after 150 s:\n{}", drain.join().unwrap());
    };
    // The script waits for its communities; give stragglers a moment, then none may be left.
    let t1 = Instant::now();
    while group_alive(pid) && t1.elapsed() < Duration::from_secs(15) {
        std::thread::sleep(Duration::from_millis(100));
    }
    let left = group_alive(pid);
    if left {
        let _ = Command::new("kill").args(["-KILL", "--", &format!("-{pid}")]).status();
    }
    let log = drain.join().unwrap();
    assert!(status.success(), "launch.sh: {status}\n{log}");
    assert!(!left, "processes of launch.sh still running after it exited:\n{log}");
    let summary = log
        .lines()
        .find(|l| l.starts_with("launch.sh summary:"))
        .unwrap_or_else(|| panic!("no summary line:\n{log}"));
    assert!(summary.contains("rescued 2,"), "{summary}");
    assert!(summary.ends_with("finished yes"), "{summary}");
    let moos_time: f64 = summary
        .split("MOOS time ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{summary}"));
    // Two rescues 6 and 10 m ahead at about 1 m/s: well within a couple of MOOS minutes, and
    // MOOS time, not wall time (warp 10).
    assert!(moos_time > 1.0 && moos_time < 300.0, "{summary}");
    let _ = std::fs::remove_dir_all(&top);
}
