//! The world apps' command lines: `--help`, `--example`, `--interface`, and clean errors.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_mmocic");

const APPS: &[(&str, &str)] = &[
    ("sim", "uSimMarineV22"),
    ("pid", "pMarinePIDV22"),
    ("report", "pNodeReporter"),
    ("contacts", "pContactMgrV20"),
    ("comms", "uFldNodeComms"),
    ("rescue", "uFldRescueMgr"),
    ("collisions", "uFldCollisionDetect"),
    ("cbf", "pCBF"),
    ("bridge", "pMOOSBridge"),
    ("log", "pLogger"),
];

fn run(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(BIN).args(args).output().expect("run mmocic");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn help_example_interface() {
    for (cmd, name) in APPS {
        let (ok, out, err) = run(&[cmd, "--help"]);
        assert!(ok, "{cmd} --help: {err}");
        assert!(out.contains(name) && out.contains("--example"), "{cmd}: {out}");
        let (ok, out, _) = run(&[cmd, "--example"]);
        assert!(ok);
        assert!(out.starts_with(&format!("ProcessConfig = {name}\n{{")), "{cmd}: {out}");
        assert!(out.trim_end().ends_with('}'), "{cmd}: {out}");
        let (ok, out, _) = run(&[cmd, "--interface"]);
        assert!(ok);
        assert!(out.contains("SUBSCRIPTIONS") && out.contains("PUBLICATIONS"), "{cmd}: {out}");
        let (ok, out, _) = run(&[cmd, "-v"]);
        assert!(ok && out.contains(name), "{cmd}: {out}");
    }
    let (ok, out, _) = run(&["--help"]);
    assert!(ok);
    for (cmd, _) in APPS {
        assert!(out.contains(&format!("  {cmd} ")), "{cmd} listed: {out}");
    }
    assert!(out.contains("  launch "), "{out}");
}

#[test]
fn bad_command_lines_and_missions_are_clean_errors() {
    let dir = std::env::temp_dir().join(format!("mmocic_apps_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    for (cmd, _) in APPS {
        let (ok, _, err) = run(&[cmd]);
        assert!(!ok && err.contains("mission file is required"), "{cmd}: {err}");
        let (ok, _, err) = run(&[cmd, "/nonexistent/m.moos"]);
        assert!(!ok && err.contains("/nonexistent/m.moos"), "{cmd}: {err}");
        let (ok, _, err) = run(&[cmd, "m.moos", "alias", "surplus"]);
        assert!(!ok && err.contains("surplus"), "{cmd}: {err}");
    }
    let m = dir.join("bad.moos");
    std::fs::write(
        &m,
        "ServerPort = 9\nProcessConfig = uSimMarineV22\n{\n  turn_rate = fast\n}\n\n\
         ProcessConfig = pMOOSBridge\n{\n  SHARE = [A] -> nowhere\n}\n\n\
         ProcessConfig = uFldRescueMgr\n{\n  swim_file = no_such_swim.txt\n}\n",
    )
    .expect("write");
    let path = m.display().to_string();
    let (ok, _, err) = run(&["sim", &path]);
    assert!(!ok && err.contains("bad.moos:4:") && err.contains("turn_rate"), "{err}");
    let (ok, _, err) = run(&["bridge", &path]);
    assert!(!ok && err.contains("bad.moos:9:") && err.contains("COMMUNITY@HOST:PORT"), "{err}");
    let (ok, _, err) = run(&["rescue", &path]);
    assert!(!ok && err.contains("no_such_swim.txt"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
