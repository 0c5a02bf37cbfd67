//! The experiments as real MOOS communities (`missions/launch/`): for every experiment's
//! vehicle list (`EXPERIMENT.vehicles`), the shoreside and every vehicle community expand
//! and pass `mmocic launch --dry-run` and `mmocic check` (baseline and coevolved policies),
//! `launch.sh EXPERIMENT --dry-run` prints every community's command lines, and a real launch
//! of experiment (b) at time warp 10 brings every vehicle's node report to the shoreside
//! through the bridges and the deployed helms move the vehicles.

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

mod common;
use common::experiment::{launch_dir, nets_dir, read_experiment, shore_macros, vehicle_macros};
use common::{free_port, Launched};

const BIN: &str = env!("CARGO_BIN_EXE_mmocic");
const EXPERIMENTS: &[(&str, usize, usize, usize, &str)] = &[
    // (name, rescue vehicles, disruptive agents, swimmers, authors' network directory)
    ("paper-8v", 8, 0, 40, "2025_09_09"),
    ("paper-4v-adv1", 4, 1, 20, "2025_09_04"),
    ("paper-12v", 4, 8, 20, "2025_09_04"),
    ("train-pav90", 4, 0, 20, "2025_09_04"),
];

fn mmocic(args: &[String]) -> Output {
    Command::new(BIN).args(args).output().expect("run mmocic")
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// `mmocic launch --dry-run` and `mmocic check` of one community; the dry-run's lines.
fn dry_run_and_check(file: &Path, macros: &[String], extra_check: &[String]) -> Vec<String> {
    let mut args = vec!["launch".to_string(), file.display().to_string()];
    args.extend(macros.iter().cloned());
    args.push("--dry-run".to_string());
    let o = mmocic(&args);
    assert!(o.status.success(), "launch --dry-run {macros:?}: {}", text(&o));
    let lines: Vec<String> =
        String::from_utf8_lossy(&o.stdout).lines().map(str::to_string).collect();
    let mut args = vec!["check".to_string(), file.display().to_string()];
    args.extend(macros.iter().cloned());
    args.extend(extra_check.iter().cloned());
    let o = mmocic(&args);
    assert!(o.status.success(), "check {macros:?}: {}", text(&o));
    assert!(!text(&o).contains("error"), "check {macros:?}: {}", text(&o));
    lines
}

#[test]
fn every_experiment_expands_and_passes_dry_run_and_check() {
    let dir = launch_dir();
    for &(name, nres, nadv, nswim, nets) in EXPERIMENTS {
        let ex = read_experiment(name);
        assert_eq!(ex.vehicles.iter().filter(|v| v.rescue).count(), nres, "{name}");
        assert_eq!(ex.vehicles.iter().filter(|v| !v.rescue).count(), nadv, "{name}");
        let swim = std::fs::read_to_string(dir.join(&ex.swim_file)).expect("swim file");
        assert_eq!(swim.lines().filter(|l| l.starts_with("swimmer =")).count(), nswim, "{name}");
        assert!(swim.contains(&format!("poly = {}", ex.region)), "{name}: swim file region");

        let ports: Vec<u16> = ex.vehicles.iter().map(|v| v.port).collect();
        let shore = dry_run_and_check(
            &dir.join("shoreside.moos"),
            &shore_macros(&ex, 9000, &ports, "10"),
            &[],
        );
        assert_eq!(shore.len(), 5, "{name}: {shore:?}");
        assert!(shore[0].contains(" db ") && shore[4].contains(" bridge "), "{shore:?}");

        let nets = nets_dir(nets);
        for v in &ex.vehicles {
            for policy in [None, Some(nets.as_path())] {
                if policy.is_some() && !v.rescue {
                    continue;
                }
                let m = vehicle_macros(&ex, v, v.port, 9000, "10", policy);
                // `check` expands the .bhv template with the command-line macros; the helm
                // gets START_POS on its Run line.
                let start = format!("START_POS={},{}", v.x, v.y);
                let lines =
                    dry_run_and_check(&dir.join("vehicle.moos"), &m, std::slice::from_ref(&start));
                assert_eq!(lines.len(), if v.rescue { 7 } else { 6 }, "{}: {lines:?}", v.name);
                let helm = lines.iter().find(|l| l.contains(" helm ")).expect("a helm line");
                assert!(helm.contains(&format!("VNAME={}", v.name)), "{helm}");
                if v.rescue {
                    assert!(helm.contains(&start), "{helm}");
                    assert!(lines.iter().any(|l| l.contains(" sense ")), "{lines:?}");
                } else {
                    assert!(helm.contains(&format!("WAYPOINTS={}", v.waypoints)), "{helm}");
                }
            }
        }
    }
}

#[test]
fn launch_script_dry_run_prints_every_community() {
    let script = launch_dir().join("launch.sh");
    for &(name, nres, nadv, _, nets) in EXPERIMENTS {
        for policy in [vec!["--policy", "baseline"], vec!["--policy", "coevolved", "--nets"]] {
            let mut cmd = Command::new("bash");
            cmd.arg(&script).arg(name).args(&policy).env("MMOCIC", BIN);
            if policy.len() == 3 {
                cmd.arg(nets_dir(nets));
            }
            let o = cmd.arg("--port-base").arg("9100").arg("--dry-run").output().expect("bash");
            assert!(o.status.success(), "{name} {policy:?}: {}", text(&o));
            let out = String::from_utf8_lossy(&o.stdout);
            assert_eq!(out.lines().count(), 5 + 7 * nres + 6 * nadv, "{name}:\n{out}");
            assert_eq!(out.lines().filter(|l| l.contains(" db ")).count(), 1 + nres + nadv);
            let nn = out.matches("PRIMARY_BEHAVIOR=NeuralNetwork").count();
            assert_eq!(nn, if policy.len() == 3 { nres } else { 0 }, "{name}:\n{out}");
        }
    }
    let o = Command::new("bash").arg(&script).arg("no-such-experiment").output().expect("bash");
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn issue_15_launch_script_defaults_to_runs_team_and_has_a_clean_help() {
    let script = launch_dir().join("launch.sh");
    // Without --policy: `mmocic run`'s default, the scenario's own team.
    for (name, team) in [("paper-4v-adv1", "ablation/colregs-team"), ("paper-8v", "team8")] {
        let o = Command::new("bash")
            .arg(&script)
            .arg(name)
            .args(["--port-base", "9100", "--dry-run"])
            .env("MMOCIC", BIN)
            .output()
            .expect("bash");
        assert!(o.status.success(), "{name}: {}", text(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("PRIMARY_BEHAVIOR=NeuralNetwork"), "{out}");
        assert!(out.contains(&format!("nets/{team}/neural_network_abe1.csv")), "{out}");
    }
    let o = Command::new("bash").arg(&script).arg("--help").output().expect("bash");
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.starts_with("launch.sh EXPERIMENT [options]"), "{help}");
    assert!(help.lines().all(|l| !l.starts_with('#') && !l.contains("set -e")), "{help}");
    assert!(help.contains("--until-finished") && help.contains("summary"), "{help}");
    // The RESCUE_REQUEST loop connects under its own name.
    let body = std::fs::read_to_string(&script).unwrap();
    assert!(body.contains("--moos_name \"launch_sh_rescue_request_$name\""), "{body}");
}

/// Experiment (b) at warp 10 (baseline policy): every node report reaches the shoreside and
/// every deployed vehicle moves.
#[test]
fn experiment_b_node_reports_reach_the_shoreside() {
    const WARP: f64 = 10.0;
    let dir = launch_dir();
    let ex = read_experiment("paper-4v-adv1");
    let shore = free_port();
    let ports: Vec<u16> = ex.vehicles.iter().map(|_| free_port()).collect();
    let mut launched = Launched::new();
    launched.spawn(&dir.join("shoreside.moos"), &shore_macros(&ex, shore, &ports, "10"));
    for (v, p) in ex.vehicles.iter().zip(&ports) {
        launched.spawn(&dir.join("vehicle.moos"), &vehicle_macros(&ex, v, *p, shore, "10", None));
    }
    let ids = launched.ids();

    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let names: Vec<String> = ex.vehicles.iter().map(|v| v.name.clone()).collect();
    let wait = Duration::from_secs(90);
    let (reports, moved, elapsed) = rt.block_on(async {
        let (h, mut mail) = common::connect(shore, "test_shore", WARP, wait).await;
        h.register("NODE_REPORT", 0.0).expect("register");
        // MOOS time counts from the moment every vehicle has reported (the communities start one
        // by one); on a loaded machine the warped apps fall behind, so the vehicles get up to
        // 120 MOOS s (and `wait` of real time) to move 2 m.
        let mut t0: Option<f64> = None;
        let mut reports = vec![0u32; names.len()];
        let mut moved = vec![false; names.len()];
        let deadline = tokio::time::Instant::now() + wait;
        let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / WARP));
        let mut elapsed = 0.0;
        loop {
            tokio::select! {
                _ = tokio::time::sleep_until(deadline) => break,
                _ = tick.tick() => {
                    if let Some(t0) = t0 {
                        elapsed = h.moos_time() - t0;
                        if elapsed > 120.0 {
                            break;
                        }
                    }
                    // pAutoPoke's part (as launch.sh does it).
                    let _ = h.notify("DEPLOY_ALL", "true");
                    let _ = h.notify("MOOS_MANUAL_OVERRIDE_ALL", "false");
                }
                m = mail.recv() => {
                    let Some(m) = m else { break };
                    let v = String::from_utf8_lossy(&m.sval).into_owned();
                    let field = |k: &str| {
                        v.split(',').find_map(|kv| kv.split_once('=').filter(|(a, _)| *a == k))
                            .map(|(_, b)| b.to_string())
                    };
                    let Some(n) = field("NAME") else { continue };
                    let Some(i) = names.iter().position(|x| *x == n) else { continue };
                    reports[i] += 1;
                    if reports.iter().all(|r| *r > 0) {
                        t0.get_or_insert(m.time);
                    }
                    let veh = &ex.vehicles[i];
                    let num = |s: Option<String>| s.and_then(|s| s.parse::<f64>().ok());
                    if let (Some(x), Some(y), Ok(x0), Ok(y0)) =
                        (num(field("X")), num(field("Y")), veh.x.parse::<f64>(), veh.y.parse::<f64>())
                    {
                        if (x - x0).hypot(y - y0) > 2.0 {
                            moved[i] = true;
                        }
                    }
                }
            }
            if reports.iter().all(|r| *r > 0) && moved.iter().all(|m| *m) {
                break;
            }
        }
        h.close(Duration::from_millis(300)).await;
        (reports, moved, elapsed)
    });
    let (_, err) = launched.stop(Duration::from_secs(30));
    let tail: String = err.lines().rev().take(40).collect::<Vec<_>>().join("\n");
    for (i, n) in names.iter().enumerate() {
        assert!(reports[i] > 0, "no NODE_REPORT of {n} at the shoreside: {reports:?}\n{tail}");
    }
    assert!(
        moved.iter().all(|m| *m),
        "not every vehicle moved after DEPLOY in {elapsed} MOOS s: {moved:?} {reports:?}\n{tail}"
    );
    // The expansions next to the templates are removed at the end.
    let left = common::expansions_left(&dir, &ids);
    assert!(left.is_empty(), "expansions left behind: {left:?}");
}
