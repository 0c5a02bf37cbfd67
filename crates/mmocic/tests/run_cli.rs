//! `mmocic run`: policy selection (a built-in scenario's own embedded team by default,
//! `--policy baseline`, `--nets DIR`) and the cli.md JSON object.

use std::process::Command;

use serde_json::Value;

fn run(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_mmocic")).arg("run").args(args).output().unwrap();
    assert!(out.status.success(), "mmocic run {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn builtin_scenarios_default_to_their_embedded_team_and_baseline_overrides() {
    let common = ["paper-4v-adv1", "--missions", "1", "--time-limit", "8", "--json"];
    let coevolved = run(&common);
    assert_eq!(coevolved["policy"], "coevolved");
    assert_eq!(coevolved["scenario"], "paper-4v-adv1");
    let m = &coevolved["missions"][0];
    assert_eq!(m["seed"], 1);
    assert_eq!(m["swimmers"], 20);
    for key in ["rescued", "distance", "close_encounters", "near_misses", "out_of_bounds"] {
        assert!(m[key].is_number(), "{key}: {m}");
        assert!(coevolved["mean"][key].is_number(), "mean {key}");
    }
    let mut args = common.to_vec();
    args.extend(["--policy", "baseline"]);
    let baseline = run(&args);
    assert_eq!(baseline["policy"], "baseline");
    // Same seed, same swimmers, different steering: the rescue vehicles move differently.
    assert_ne!(baseline["missions"][0]["distance"], m["distance"]);
}

#[test]
fn nets_dir_is_checked_and_named_in_the_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["run", "paper-4v-adv1", "--nets", "/nonexistent/nets", "--missions", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/nets"), "{err}");
}

/// The repository root (scenario files are given relative to it, as the README does).
fn repo_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `mmocic run ARGS --json` from the working directory `cwd`.
fn run_in(cwd: &std::path::Path, args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .current_dir(cwd)
        .arg("run")
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "mmocic run {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn issue_15_a_scenario_file_resolves_its_nets_once_from_any_directory() {
    let root = repo_root();
    let short = ["--missions", "1", "--time-limit", "8", "--json"];
    let builtin = run_in(&root, &[&["paper-4v-adv1"][..], &short].concat());
    let d = builtin["missions"][0]["distance"].as_f64().unwrap();
    assert!(d > 1.0, "the built-in team moves: {builtin}");
    // The file from the repository root (the README's command), from its own folder, and
    // with the same team given by a command-line path relative to the working directory:
    // the same missions as the built-in scenario (same file, same team).
    let from_root = run_in(&root, &[&["missions/paper-4v-adv1.moos"][..], &short].concat());
    let from_dir = run_in(&root.join("missions"), &[&["paper-4v-adv1.moos"][..], &short].concat());
    let by_flag = run_in(
        &root,
        &[
            &["missions/paper-4v-adv1.moos", "--nets", "missions/nets/ablation/colregs-team"][..],
            &short,
        ]
        .concat(),
    );
    for v in [&from_root, &from_dir, &by_flag] {
        assert_eq!(v["missions"], builtin["missions"], "{v}");
    }
}

/// A copy of missions/paper-4v-adv1.moos and its templates in a fresh folder, with `edit`
/// applied to the scenario text and the team copied to `nets/ablation/colregs-team`.
fn scenario_copy(name: &str, edit: &dyn Fn(String) -> String) -> std::path::PathBuf {
    let root = repo_root().join("missions");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("nets/ablation/colregs-team")).unwrap();
    for f in ["rescue.bhv", "disruptive.bhv"] {
        std::fs::copy(root.join(f), dir.join(f)).unwrap();
    }
    for k in 1..=4 {
        let f = format!("nets/ablation/colregs-team/neural_network_abe{k}.csv");
        std::fs::copy(root.join(&f), dir.join(&f)).unwrap();
    }
    let text = std::fs::read_to_string(root.join("paper-4v-adv1.moos")).unwrap();
    std::fs::write(dir.join("s.moos"), edit(text)).unwrap();
    dir
}

fn run_fails(cwd: &std::path::Path, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_mmocic")).current_dir(cwd).args(args).output();
    let out = out.unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "mmocic {args:?} should fail: {err}");
    err
}

#[test]
fn issue_15_a_network_that_does_not_load_is_a_hard_error_naming_the_file() {
    // Sectors that do not add up to the networks' 16 inputs.
    let dir = scenario_copy("issue15-misfit", &|t| {
        t.replace("swimmer_sectors     = 8", "swimmer_sectors     = 4")
    });
    let s = dir.join("s.moos");
    let s = s.to_str().unwrap();
    let tmp = std::env::temp_dir();
    let err = run_fails(&tmp, &["run", s, "--missions", "1", "--time-limit", "5"]);
    assert!(err.contains("neural_network_abe1.csv") && err.contains("16 inputs"), "{err}");
    let err = run_fails(
        &tmp,
        &["sweep", "--scenario", s, "--policy", "coevolved", "--missions", "1", "--times", "2"],
    );
    assert!(err.contains("neural_network_abe1.csv") && err.contains("16 inputs"), "{err}");

    // `mmocic check` of the scenario says so before any mission runs.
    let err = {
        let out = Command::new(env!("CARGO_BIN_EXE_mmocic")).args(["check", s]).output().unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    assert!(err.contains("neural_network_abe1.csv: 16 inputs, but the sensor gives 12"), "{err}");

    // A missing network file of one vehicle.
    let dir = scenario_copy("issue15-missing", &|t| t);
    std::fs::remove_file(dir.join("nets/ablation/colregs-team/neural_network_abe3.csv")).unwrap();
    let s = dir.join("s.moos");
    let err = run_fails(&tmp, &["run", s.to_str().unwrap(), "--missions", "1"]);
    assert!(err.contains("neural_network_abe3.csv"), "{err}");
}

/// `mmocic ARGS` must fail within 60 s (a count that allocates, or starts that many missions,
/// must be refused up front): its stderr.
fn fails_quickly(cwd: &std::path::Path, args: &[&str]) -> String {
    use std::time::{Duration, Instant};
    let mut child = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .current_dir(cwd)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("mmocic {args:?} still running after 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert_eq!(status.code(), Some(1), "mmocic {args:?}: {err}");
    err
}

#[test]
fn issue_18_max_missions_max_threads_max_bench_repeats_are_errors() {
    let tmp = std::env::temp_dir();
    let err = fails_quickly(&tmp, &["run", "paper-8v", "--missions", "1000000000"]);
    assert!(err.contains("--missions 1000000000: at most 1000000"), "{err}");
    let err =
        fails_quickly(&tmp, &["run", "paper-8v", "--missions", "1", "--threads", "1000000000"]);
    assert!(err.contains("--threads 1000000000: at most 1024"), "{err}");
    let err = fails_quickly(&tmp, &["run", "paper-8v", "--bench", "1000000000"]);
    assert!(err.contains("--bench 1000000000: at most"), "{err}");
    let err = fails_quickly(
        &tmp,
        &["sweep", "--scenario", "paper-4v-adv1", "--missions", "1000000000", "--times", "2"],
    );
    assert!(err.contains("--missions 1000000000: at most"), "{err}");
}

#[test]
fn issue_19_swimmer_sectors_must_fit_the_networks_named_with_file_line_col() {
    // 9 swimmer sectors + 8 vehicle sectors = 17 inputs for networks of 16.
    let dir = scenario_copy("issue19-sectors", &|t| {
        t.replace("swimmer_sectors     = 8", "swimmer_sectors     = 9")
    });
    let s = dir.join("s.moos");
    let text = std::fs::read_to_string(&s).unwrap();
    let line = 1 + text.lines().position(|l| l.contains("swimmer_sectors")).unwrap();
    let col = 1 + text.lines().nth(line - 1).unwrap().find("swimmer_sectors").unwrap();
    let s = s.to_str().unwrap();
    let err = fails_quickly(&std::env::temp_dir(), &["run", s, "--missions", "1"]);
    assert!(err.contains(&format!("{s}:{line}:{col}:")), "{err}");
    assert!(
        err.contains(
            "swimmer_sectors = 9 + vehicle_sectors = 8 (sense_vehicles = true) = 17 inputs"
        ),
        "{err}"
    );
    assert!(err.contains("neural_network_abe1.csv expects 16 inputs"), "{err}");
    // The error comes before any mission starts: no mission line on stderr.
    assert!(!err.contains("seed 1:"), "{err}");
}
