//! `mmocic launch` end to end with the real binary: launch order and argv (dry run), template
//! expansion, a clear error for a missing program, and a tiny two-app mission (MOOSDB,
//! uSimMarineV22, pNodeReporter) that runs until SIGTERM stops every child.

use std::process::Command;
use std::time::Duration;

mod common;
use common::{free_port, runtime, spawn_launch, temp_dir, terminate, write, BIN};

const WAIT: Duration = Duration::from_secs(30);

fn vehicle(port: u16, extra_antler: &str) -> String {
    format!(
        "ServerHost = 127.0.0.1\nServerPort = {port}\nCommunity = abe1\nMOOSTimeWarp = 4\n\
         LatOrigin = 42.358436\nLongOrigin = -71.087448\n\n\
         ProcessConfig = ANTLER\n{{\n  MSBetweenLaunches = 100\n\n  \
         Run = uSimMarineV22 @ NewConsole = false\n  \
         Run = MOOSDB        @ NewConsole = false\n  \
         Run = pNodeReporter @ NewConsole = false ~ pNodeReporter_abe1\n{extra_antler}}}\n\n\
         ProcessConfig = uSimMarineV22\n{{\n  AppTick = 10\n  start_pos = x=13, y=-20, heading=181\n  \
         prefix = NAV\n}}\n\n\
         ProcessConfig = pNodeReporter_abe1\n{{\n  AppTick = 4\n  platform_type = KAYAK\n}}\n"
    )
}

#[test]
fn dry_run_starts_the_db_first_with_pantler_argv() {
    let dir = temp_dir("dry");
    let m = write(&dir, "abe1.moos", &vehicle(9911, ""));
    let out = Command::new(BIN).args(["launch", "--dry-run"]).arg(&m).output().expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    let canon = std::fs::canonicalize(&m).expect("canon");
    let exe = std::fs::canonicalize(BIN).expect("canon bin");
    let want =
        |sub: &str, name: &str| format!("{} {sub} {} {name}", exe.display(), canon.display());
    assert_eq!(lines[0], want("db", "MOOSDB"), "MOOSDB first");
    assert_eq!(lines[1], want("sim", "uSimMarineV22"));
    assert_eq!(lines[2], want("report", "pNodeReporter_abe1"), "the alias is the MOOS name");
}

#[test]
fn templates_are_expanded_and_missing_programs_refused() {
    let dir = temp_dir("tmpl");
    let text = vehicle(9912, "").replace("ServerPort = 9912", "ServerPort = $(PORT)");
    let m = write(&dir, "tmpl.moos", &text);
    let out = Command::new(BIN)
        .args(["launch", "--dry-run"])
        .arg(&m)
        .arg("PORT=9913")
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let first = stdout.lines().next().expect("a line");
    assert!(first.contains(".tmpl.launch-"), "children read the expansion: {first}");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".launch-"))
        .collect();
    assert!(leftovers.is_empty(), "the expansion is removed at the end");

    // An undefined macro is an error naming it.
    let out = Command::new(BIN).args(["launch", "--dry-run"]).arg(&m).output().expect("run");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("PORT"), "{err}");

    // A program neither provided nor on PATH: error before anything starts.
    let text = vehicle(9914, "  Run = pNoSuchApp_mmocic @ NewConsole = false\n");
    let m = write(&dir, "missing.moos", &text);
    let out = Command::new(BIN).arg("launch").arg(&m).output().expect("run");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("pNoSuchApp_mmocic") && err.contains("missing.moos:"), "{err}");
    assert!(!err.contains("started"), "nothing was started: {err}");
}

#[test]
fn launch_runs_a_two_app_mission_until_sigterm() {
    let dir = temp_dir("run");
    let port = free_port();
    let m = write(&dir, "abe1.moos", &vehicle(port, ""));
    let mut child = spawn_launch(&[&m]);

    let rt = runtime();
    let report = rt.block_on(async {
        let (h, mut mail) = common::connect(port, "test_watch", 4.0, WAIT).await;
        h.register("NODE_REPORT_LOCAL", 0.0).expect("register");
        let deadline = tokio::time::Instant::now() + WAIT;
        let report = loop {
            let m = tokio::time::timeout_at(deadline, mail.recv())
                .await
                .expect("a node report in time")
                .expect("mail");
            if m.key.as_ref() == b"NODE_REPORT_LOCAL" {
                break String::from_utf8_lossy(&m.sval).into_owned();
            }
        };
        h.close(Duration::from_millis(300)).await;
        report
    });
    assert!(report.starts_with("NAME=abe1,X=13,Y=-20"), "sim → reporter chain: {report}");

    let (killed, statuses, err) = terminate(std::slice::from_mut(&mut child), WAIT);
    assert!(killed);
    let status = statuses[0];
    assert!(status.success(), "{status}: {err}");
    assert_eq!(err.matches("mmocic launch: started").count(), 3, "{err}");
    assert!(!err.contains("ignored SIGTERM"), "every child stopped on SIGTERM: {err}");
    // The DB is gone with it.
    assert!(std::net::TcpStream::connect(("127.0.0.1", port)).is_err(), "DB still listening");
}
