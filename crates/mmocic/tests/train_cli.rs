//! `mmocic train` messages (issue 15): a resumed or finished run says what it does, a grown
//! `num_generations` without `--resume` is refused, a changed config names its keys, config
//! errors carry their line; the documented small recipe (missions/train-small.yaml) works.

use std::path::{Path, PathBuf};
use std::process::Command;

fn train(cfg: &Path, out: &Path, extra: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .arg("train")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout);
    (o.status.success(), text)
}

#[test]
fn issue_15_train_says_what_it_does_and_refuses_silent_changes() {
    let recipe = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../missions/train-small.yaml");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue15-train");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("small.yaml");
    let text = std::fs::read_to_string(&recipe).unwrap();
    std::fs::write(&cfg, &text).unwrap();
    let out = dir.join("small.run");
    let (ok, t) = train(&cfg, &out, &[]);
    assert!(ok && t.contains("generations: 2"), "{t}");

    // More generations without --resume: refused, not silently extended.
    std::fs::write(&cfg, text.replace("num_generations: 1", "num_generations: 2")).unwrap();
    let (ok, t) = train(&cfg, &out, &[]);
    assert!(!ok && t.contains("num_generations grew from 1 to 2; pass --resume"), "{t}");
    let (ok, t) = train(&cfg, &out, &["--resume"]);
    assert!(ok && t.contains("resuming from generation 2"), "{t}");
    let (ok, t) = train(&cfg, &out, &["--resume"]);
    assert!(ok && t.contains("is already complete (generations 0..=2 done"), "{t}");

    // A changed config names the changed keys.
    std::fs::write(
        &cfg,
        text.replace("num_generations: 1", "num_generations: 2")
            .replace("population_size: 4", "population_size: 6"),
    )
    .unwrap();
    let (ok, t) = train(&cfg, &out, &["--resume"]);
    assert!(!ok && t.contains("(changed: population_size)"), "{t}");

    // A bad value carries its line.
    std::fs::write(&cfg, text.replace("population_size: 4", "population_size: abc")).unwrap();
    let (ok, t) = train(&cfg, &dir.join("bad.run"), &[]);
    let line = text.lines().position(|l| l.starts_with("population_size")).unwrap() + 1;
    assert!(
        !ok && t.contains(&format!("{}:{line}:1: config key 'population_size'", cfg.display())),
        "{t}"
    );
}

#[test]
fn issue_15_sweep_and_plot_refuse_clearly() {
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["sweep", "--policy", "baseline", "--missions", "1", "--times", "100,400"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("--times 400: beyond the scenario's time limit of 300 s"),
        "{o:?}"
    );
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmocic")).args(["plot", "/no/such/run"]).output().unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("/no/such/run: no such directory"),
        "{o:?}"
    );
    // One mission per setting: the standard errors are n/a.
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue15-sweep1");
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["sweep", "--policy", "baseline", "--missions", "1", "--times", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.lines().nth(1).is_some_and(|l| l.matches("(  n/a)").count() == 2), "{table}");
}

/// Every file of a run directory but the trial log, as (relative path, bytes).
fn run_tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = mmocic_tests::dir_files(dir);
    files.retain(|(rel, _)| !rel.ends_with("trial.log") && !rel.ends_with(".tmp"));
    files
}

const DYNAMIC: &str = r#"
population_size: 10
num_rollouts_per_team: 4
num_generations: 6
n_team_elites: 1
n_individual_elites: 1
n_tourn_teams: 0
config_seed: 4
neural_network_structure: [8, 6, 2]
max_db_uptime: 300
rewards.same: difference
rollout_model: dynamic
swimmer_spawner: random
swimmer_spawner.random.num: 4
swimmer_spawner.random.distribution: circle
swimmer_spawner.random.circle.radius: 25
swimmer_spawner.random.circle.center:
  x: 13
  y: -40
vehicle_spawner.fixed.vehicle_poses:
  - {x: 13.0, y: -20.0, heading: 181.0}
  - {x: 15.0, y: -22.0, heading: 181.0}
"#;

/// A real SIGKILL of `mmocic train` in the middle of a generation: `--resume` reuses every
/// mission in the journal (and says so) and the run directory ends byte for byte as an
/// uninterrupted run's, on another thread count.
#[test]
fn issue_14_train_killed_mid_generation_resumes_from_its_journal() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue14-kill");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("dynamic.yaml");
    std::fs::write(&cfg, DYNAMIC).unwrap();
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let (ok, t) = train(&cfg, &whole, &["--threads", "2"]);
    assert!(ok, "{t}");

    let mut child = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .arg("train")
        .arg(&cfg)
        .arg("--out")
        .arg(&killed)
        .args(["--threads", "2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed once generation 1 or later has journaled a mission.
    let journal = killed.join("trial_0/journal.csv");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    loop {
        let text = std::fs::read_to_string(&journal).unwrap_or_default();
        if text.lines().count() > 2 && !text.contains("generation 0,") {
            break;
        }
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it was killed");
        assert!(std::time::Instant::now() < deadline, "no journal within 120 s");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    // What the kill left: whole lines are reused, a torn one is not.
    let text = std::fs::read_to_string(&journal).unwrap();
    let rows = text.split_inclusive('\n').skip(2).filter(|l| l.ends_with('\n')).count();
    assert!(rows > 0, "{text}");
    let (ok, t) = train(&cfg, &killed, &["--resume", "--threads", "1"]);
    assert!(ok, "{t}");
    assert!(t.contains(&format!(": {rows} of 40 missions reused from ")), "{rows} rows: {t}");
    assert!(t.contains(&format!("reused_missions: {rows}")), "{t}");
    let (a, b) = (run_tree(&whole), run_tree(&killed));
    let names = |t: &[(String, Vec<u8>)]| t.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b));
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after the kill and resume");
    }
}

/// `--stop-after-missions N` stops as a kill would; the resume reuses the N missions.
#[test]
fn issue_14_stop_after_missions_leaves_a_journal_to_resume() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue14-stop");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("dynamic.yaml");
    std::fs::write(&cfg, DYNAMIC.replace("num_generations: 6", "num_generations: 2")).unwrap();
    let (whole, stopped) = (dir.join("whole"), dir.join("stopped"));
    let (ok, t) = train(&cfg, &whole, &[]);
    assert!(ok, "{t}");
    let (ok, t) = train(&cfg, &stopped, &["--stop-after-missions", "50"]);
    assert!(ok && t.contains("stopped: after 50 missions, in generation 1"), "{t}");
    // The curve of the run in progress: generation 0 only.
    let (ok, t) = train(&cfg, &stopped, &["--curve"]);
    assert!(ok && t.contains("curve_csv: "), "{t}");
    let curve = |d: &Path| std::fs::read_to_string(d.join("training_curve.csv")).unwrap();
    assert_eq!(curve(&stopped).lines().count(), 2, "{}", curve(&stopped));
    // `--stop-after-missions 0`: says what the journal gives the next generation, runs nothing.
    let journal = std::fs::read(stopped.join("trial_0/journal.csv")).unwrap();
    let (ok, t) = train(&cfg, &stopped, &["--resume", "--stop-after-missions", "0"]);
    assert!(ok && t.contains("trial 0 gen 1: 10 of 40 missions reused from "), "{t}");
    assert!(
        t.contains("missions: 0\n") && t.contains("stopped: after 0 missions, in generation 1"),
        "{t}"
    );
    assert!(std::fs::read(stopped.join("trial_0/journal.csv")).unwrap() == journal);
    let (ok, t) = train(&cfg, &stopped, &["--resume"]);
    assert!(ok && t.contains("trial 0 gen 1: 10 of 40 missions reused from "), "{t}");
    assert!(t.contains("(10 reused from the journal)"), "{t}");

    // The resumed run's curve (its baseline extended by the new generations) is the
    // uninterrupted run's, with the columns of missions/nets/team4/training/curve.csv.
    let (ok, t) = train(&cfg, &stopped, &["--curve"]);
    assert!(ok && t.contains("baseline gen 2: G "), "only the new generations run: {t}");
    assert!(!t.contains("baseline gen 0: G "), "{t}");
    let (ok, t) = train(&cfg, &whole, &["--curve"]);
    assert!(ok, "{t}");
    // Every file, the training run's and the curve's, equals the uninterrupted run's.
    assert!(run_tree(&whole) == run_tree(&stopped), "the run directories differ");
    let text = curve(&whole);
    let team4 = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../missions/nets/team4/training/curve.csv");
    let want_header = std::fs::read_to_string(team4).unwrap().lines().next().unwrap().to_string();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(want_header.as_str()));
    // Each row: the best team's G is the largest team_<i>_team_fitness of fitness.csv.
    let fitness = std::fs::read_to_string(whole.join("trial_0/fitness.csv")).unwrap();
    let header: Vec<&str> = fitness.lines().next().unwrap().split(',').collect();
    for (row, fit) in lines.zip(fitness.lines().skip(1)) {
        let c: Vec<&str> = row.split(',').collect();
        let f: Vec<&str> = fit.split(',').collect();
        let best = header
            .iter()
            .zip(&f)
            .filter(|(h, _)| h.ends_with("_team_fitness") && !h.contains("rollout"))
            .map(|(_, v)| v.parse::<f64>().unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(c.len(), 7, "{row}");
        assert_eq!(c[0], f[0], "{row}");
        assert_eq!(c[1], ((c[0].parse::<usize>().unwrap() + 1) * 40).to_string(), "{row}");
        assert_eq!(c[2], format!("{best:.4}"), "{row}");
        let base: f64 = c[5].parse().unwrap_or_else(|_| panic!("a FollowCOM column: {row}"));
        assert!((0.0..=1.0).contains(&base), "{row}");
    }
    for f in ["training_curve.svg", "training_curve.png", "trial_0/baseline.csv"] {
        assert!(whole.join(f).exists(), "{f}");
    }
}
