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
