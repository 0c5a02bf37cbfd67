//! poke and scope against our MOOSDB (issue 15): the MOOS flags the apps take, unknown flags
//! refused, unique default client names, one line per notification when a name and a
//! wildcard overlap, n/a for a variable nobody wrote; `-v`/`-V` everywhere.

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_mmocic");

fn mmocic(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().expect("mmocic")
}

/// A DB on a free port; waits (bounded) until it accepts connections.
fn start_db() -> (std::process::Child, u16) {
    start_db_with(&[])
}

/// [`start_db`] with extra `mmocic db` arguments.
fn start_db_with(extra: &[&str]) -> (std::process::Child, u16) {
    let port = common::free_port();
    let child = Command::new(BIN)
        .args(["db", &format!("--moos_port={port}")])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("db");
    let t0 = Instant::now();
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(t0.elapsed() < Duration::from_secs(10), "db did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
    (child, port)
}

#[test]
fn issue_15_poke_and_scope_take_the_moos_flags() {
    let (mut db, port) = start_db();
    let p = port.to_string();
    // --moos_port=N, --serverport N, --serverhost, --moos_name.
    let o = mmocic(&["poke", &format!("--moos_port={p}"), "NAV_X=3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    // The default name is unique (uPokeDB_<pid>), so two pokes at once never collide.
    assert!(out.contains("uPokeDB_"), "{out}");
    let o = mmocic(&[
        "poke",
        "--serverhost",
        "127.0.0.1",
        "--serverport",
        &p,
        "--moos_name",
        "me",
        "NAV_Y=4",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains(" me "), "{o:?}");
    // An unknown flag is an error, not a variable named after it.
    let o = mmocic(&["poke", "--port", &p, "--bogus=1", "X=1"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown option \"--bogus=1\""), "{o:?}");
    let o = mmocic(&["scope", "--port", &p, "--bogus", "X"]);
    assert!(!o.status.success(), "{o:?}");

    // A name and an overlapping wildcard: one line; a variable nobody wrote: n/a.
    let o = mmocic(&[
        "scope",
        &format!("--moos_port={p}"),
        "--duration",
        "1.5",
        "NAV_X",
        "NAV_*",
        "NEVER_SET",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(out.lines().filter(|l| l.contains(" NAV_X ")).count(), 1, "{out}");
    assert_eq!(out.lines().filter(|l| l.contains(" NAV_Y ")).count(), 1, "{out}");
    assert!(out.lines().any(|l| l.contains("NEVER_SET") && l.trim_end().ends_with("n/a")), "{out}");
    let _ = db.kill();
    let _ = db.wait();
}

#[test]
fn issue_15_version_flags_mean_the_same_everywhere() {
    for cmd in ["poke", "scope", "run", "check", "sim", "helm", "nsplug"] {
        for flag in ["-v", "-V", "--version"] {
            let o = mmocic(&[cmd, flag]);
            assert!(o.status.success(), "{cmd} {flag}: {o:?}");
            // (nsplug prints it on stderr, as the original does.)
            let text = [o.stdout.as_slice(), o.stderr.as_slice()].concat();
            assert!(
                String::from_utf8_lossy(&text).contains(env!("CARGO_PKG_VERSION")),
                "{cmd} {flag}: {o:?}"
            );
        }
    }
}

#[test]
fn issue_15_scope_time_follows_the_dbs_clock_without_warp() {
    // A DB at warp 10; scope with its own warp 1 (no --warp, no mission). The TIME column is
    // MOOS seconds since the DB started (DB_TIME - DB_UPTIME), not this client's epoch
    // seconds (before: about 1.6e10 for the DB's own postings).
    let (mut db, port) = start_db_with(&["--moos_time_warp=10"]);
    let o = mmocic(&["scope", "--port", &port.to_string(), "--duration", "2.5", "DB_CLIENTS"]);
    let _ = db.kill();
    let _ = db.wait();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let times: Vec<f64> = out
        .lines()
        .filter(|l| l.contains(" DB_CLIENTS "))
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    assert!(!times.is_empty(), "{out}");
    // The DB ran for at most ~15 wall seconds here: at warp 10 that is < 200 MOOS seconds.
    assert!(times.iter().all(|&t| (0.0..200.0).contains(&t)), "{out}");
}
