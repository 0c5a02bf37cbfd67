//! `mmocic sweep`: the mission journal (missions.csv) and `--resume`. A sweep that goes on
//! from a shorter one's journal runs only the missions it lacks and writes the sweep.csv an
//! uninterrupted sweep writes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Runs a short baseline sweep of paper-12v; returns stderr.
fn sweep(out: &Path, missions: &str, extra: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["sweep", "--policy", "baseline", "--times", "1,2", "--threads", "2"])
        .args(["--missions", missions, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "mmocic sweep: {err}");
    err
}

fn read(p: PathBuf) -> String {
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_resumed_sweep_runs_only_the_missing_missions() {
    let (whole, part) = (scratch("sweep-whole"), scratch("sweep-part"));
    sweep(&whole, "2", &[]);
    let journal = read(whole.join("missions.csv"));
    assert!(journal.starts_with("# mmocic sweep of scenario paper-12v"), "{journal}");
    // Header, column names, 11 settings x 2 seeds.
    assert_eq!(journal.lines().count(), 2 + 22, "{journal}");

    sweep(&part, "1", &[]);
    let err = sweep(&part, "2", &["--resume"]);
    assert!(err.contains("22/22 missions (11 from missions.csv)"), "{err}");
    assert_eq!(read(part.join("sweep.csv")), read(whole.join("sweep.csv")));
    assert_eq!(read(part.join("missions.csv")).lines().count(), 2 + 22);
    // The Pareto plot names the front's settings by their COLREGs share.
    let svg = read(part.join("pareto.svg"));
    assert!(svg.contains("baseline Pareto front") && svg.contains("100%"), "{svg}");

    // Another sweep's journal is refused, naming the file.
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["sweep", "--policy", "baseline", "--times", "1,3", "--missions", "1"])
        .arg("--out")
        .arg(&part)
        .arg("--resume")
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("missions.csv") && err.contains("another sweep"), "{err}");
}

#[test]
fn bad_settings_are_refused_before_any_mission() {
    let out = scratch("sweep-bad");
    for (args, want) in [
        (&["--total", "nan"][..], "--total must be a positive weight"),
        (&["--missions", "0"][..], "--missions must be at least 1"),
        (&["--times", "100,x"][..], "--times: \"x\" is not a number"),
        (&["--policy", "greedy"][..], "--policy must be coevolved, baseline or both"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
            .arg("sweep")
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
        assert!(!out.join("missions.csv").exists(), "{args:?} wrote a journal");
    }
}
