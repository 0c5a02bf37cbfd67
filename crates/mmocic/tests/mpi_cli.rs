//! `mpirun -np N mmocic train | sweep` (feature `mpi`, the system's Open MPI): the run
//! directory and the sweep's files are the single-process ones byte for byte for any number
//! of ranks and threads per rank, and a run whose rank dies stops naming the rank and the
//! generation, then resumes with another number of ranks to the same bytes.
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_mmocic");

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("mpi-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `mpirun -np N mmocic ARGS` (oversubscribed: more ranks than the 2 cores of CI; no
/// binding, so a rank's threads may use every core; root allowed, CI runs as root).
fn mpirun(np: usize, args: &[&str]) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--oversubscribe", "--bind-to", "none", "-np", &np.to_string(), BIN])
        .args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

fn plain(args: &[&str]) -> Command {
    let mut c = Command::new(BIN);
    c.args(args).stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    c
}

/// Waits for `child` at most `secs`, killing it after that.
fn finish(mut child: Child, secs: u64) -> Output {
    let deadline = Instant::now() + Duration::from_secs(secs);
    loop {
        match child.try_wait().expect("wait") {
            Some(_) => return child.wait_with_output().expect("output"),
            None if Instant::now() > deadline => {
                let _ = child.kill();
                let o = child.wait_with_output().expect("output");
                panic!("timed out after {secs} s: {}", String::from_utf8_lossy(&o.stderr));
            }
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

fn run_ok(mut c: Command, what: &str) -> String {
    let o = finish(c.spawn().unwrap_or_else(|e| panic!("{what}: {e}")), 300);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{what} failed: {err}");
    err
}

/// Every file under `dir` (relative path, bytes), the trial log with its timings cut
/// (missions/s is wall time) or, without `log`, left out (a resumed run logs its
/// resumption); leftovers of a killed write (`*.tmp`) left out.
fn tree(dir: &Path, log: bool) -> Vec<(String, Vec<u8>)> {
    let mut files = mmocic_tests::dir_files(dir);
    files.retain(|(rel, _)| !rel.ends_with(".tmp") && (log || !rel.ends_with("trial.log")));
    for (rel, bytes) in &mut files {
        if rel.ends_with("trial.log") {
            let text = String::from_utf8_lossy(bytes);
            *bytes = text
                .lines()
                .map(|l| l.split(" missions/s ").next().unwrap_or(l).to_string() + "\n")
                .collect::<String>()
                .into_bytes();
        }
    }
    files
}

fn assert_same_tree(a: &Path, b: &Path, log: bool) {
    let (ta, tb) = (tree(a, log), tree(b, log));
    let names = |t: &[(String, Vec<u8>)]| t.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ta), names(&tb), "{} vs {}", a.display(), b.display());
    for ((name, x), (_, y)) in ta.iter().zip(&tb) {
        assert!(x == y, "{name} differs between {} and {}", a.display(), b.display());
    }
}

const DYNAMIC: &str = r#"
population_size: 6
num_rollouts_per_team: 3
num_generations: GENS
n_team_elites: 1
n_individual_elites: 1
n_tourn_teams: 1
tournament_size: 3
config_seed: 4
rescue_observation_radius: 100
neural_network_structure: [8, 6, 2]
max_db_uptime: UPTIME
rewards: same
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
  - x: 13.0
    y: -20.0
    heading: 181.0
  - x: 15.0
    y: -22.0
    heading: 181.0
"#;

const MISSION: &str = r#"
population_size: 3
num_rollouts_per_team: 2
num_generations: 1
n_team_elites: 1
n_individual_elites: 0
n_tourn_teams: 0
config_seed: 3
sense_vehicles: true
neural_network_structure: [16, 6, 2]
max_db_uptime: 8
rewards.same: difference
rollout_model: mission
swimmer_spawner: random
swimmer_spawner.random.num: 6
swimmer_spawner.random.distribution: circle
swimmer_spawner.random.circle.radius: 20
swimmer_spawner.random.circle.center:
  x: 10
  y: -30
vehicle_spawner.fixed.vehicle_poses:
  - x: 13.0
    y: -20.0
    heading: 181.0
  - x: 15.0
    y: -22.0
    heading: 181.0
"#;

/// The single-process run, then mpirun with 1, 2 and 3 ranks (and 1 or 2 threads each):
/// every run directory equals the first.
fn train_everywhere(name: &str, config: &str) {
    let dir = scratch(name);
    let cfg = dir.join("config.yaml");
    std::fs::write(&cfg, config).expect("config");
    let cfg = cfg.to_str().expect("utf-8 path");
    let out = |tag: &str| dir.join(tag).to_str().expect("utf-8").to_string();
    let single = out("single");
    run_ok(plain(&["train", cfg, "--out", &single, "--threads", "2"]), "single process");
    for (np, threads) in [(1, "2"), (2, "1"), (3, "2")] {
        let o = out(&format!("np{np}"));
        let err = run_ok(mpirun(np, &["train", cfg, "--out", &o, "--threads", threads]), "mpirun");
        assert!(err.contains(&format!("{np} MPI ranks x {threads} threads")), "{err}");
        // Progress on rank 0 only: one line per generation.
        assert_eq!(err.matches("trial 0 gen 1/").count(), 1, "{err}");
        assert_same_tree(Path::new(&single), Path::new(&o), true);
    }
}

#[test]
fn issue_13_dynamic_training_is_byte_identical_on_1_2_and_3_ranks() {
    train_everywhere("dynamic", &DYNAMIC.replace("GENS", "3").replace("UPTIME", "40"));
    // The FollowCOM baseline curve of the run on 3 ranks equals the one-process one.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mpi-dynamic");
    let plot = |run: &Path| -> Vec<String> {
        ["plot", &run.display().to_string(), "--baseline", "--no-trajectories"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    let (one, three) = (dir.join("single"), dir.join("np3"));
    let a = plot(&one);
    run_ok(plain(&a.iter().map(String::as_str).collect::<Vec<_>>()), "plot --baseline");
    let a = plot(&three);
    run_ok(mpirun(3, &a.iter().map(String::as_str).collect::<Vec<_>>()), "mpirun plot");
    let base = |d: &Path| std::fs::read(d.join("trial_0/baseline.csv")).expect("baseline.csv");
    assert!(base(&one) == base(&three), "baseline.csv differs on 3 ranks");
}

#[test]
fn issue_13_mission_training_is_byte_identical_on_1_2_and_3_ranks() {
    train_everywhere("mission", MISSION);
}

#[test]
fn issue_13_sweep_files_are_byte_identical_on_1_2_and_3_ranks() {
    let dir = scratch("sweep");
    let args = |out: &Path, threads: &str| -> Vec<String> {
        ["sweep", "--policy", "both", "--times", "1", "--missions", "1", "--threads", threads]
            .iter()
            .map(|s| s.to_string())
            .chain(["--out".to_string(), out.display().to_string()])
            .collect()
    };
    let single = dir.join("single");
    let a = args(&single, "2");
    run_ok(plain(&a.iter().map(String::as_str).collect::<Vec<_>>()), "single-process sweep");
    for (np, threads) in [(1, "1"), (2, "1"), (3, "2")] {
        let o = dir.join(format!("np{np}"));
        let a = args(&o, threads);
        run_ok(mpirun(np, &a.iter().map(String::as_str).collect::<Vec<_>>()), "mpirun sweep");
        for f in ["sweep.csv", "missions.csv"] {
            let (x, y) = (std::fs::read(single.join(f)), std::fs::read(o.join(f)));
            assert!(x.expect(f) == y.expect(f), "{f} differs on {np} ranks");
        }
    }
}

/// The pid of rank `rank` of the mpirun whose environment has `tag`.
fn rank_pid(tag: &str, rank: usize) -> Option<u32> {
    let want_rank = format!("OMPI_COMM_WORLD_RANK={rank}");
    for e in std::fs::read_dir("/proc").ok()?.flatten() {
        let Some(pid) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(env) = std::fs::read(e.path().join("environ")) else { continue };
        let vars: Vec<&[u8]> = env.split(|&b| b == 0).collect();
        let has = |s: &str| vars.contains(&s.as_bytes());
        if has(tag) && has(&want_rank) {
            return Some(pid);
        }
    }
    None
}

#[test]
fn issue_13_a_dead_rank_stops_the_run_naming_it_and_another_rank_count_resumes_it() {
    let dir = scratch("kill");
    let cfg = dir.join("config.yaml");
    std::fs::write(&cfg, DYNAMIC.replace("GENS", "12").replace("UPTIME", "300")).expect("config");
    let cfg = cfg.to_str().expect("utf-8 path");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let (whole_s, killed_s) = (whole.display().to_string(), killed.display().to_string());
    run_ok(plain(&["train", cfg, "--out", &whole_s, "--threads", "2"]), "uninterrupted run");

    // Three ranks; once generation 2 is checkpointed, rank 1 is killed in generation 3.
    let tag = format!("MMOCIC_MPI_TEST={}", std::process::id());
    let mut c = mpirun(3, &["train", cfg, "--out", &killed_s, "--threads", "1"]);
    c.env("MMOCIC_MPI_TEST", std::process::id().to_string());
    let child = c.spawn().expect("mpirun");
    let deadline = Instant::now() + Duration::from_secs(120);
    while !killed.join("trial_0/checkpoint_2.json").exists() {
        assert!(Instant::now() < deadline, "no checkpoint_2 within 120 s");
        std::thread::sleep(Duration::from_millis(5));
    }
    let pid = rank_pid(&tag, 1).expect("rank 1 is running");
    let k = Command::new("kill").args(["-9", &pid.to_string()]).status().expect("kill");
    assert!(k.success());
    let o = finish(child, 60);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "a run with a dead rank must fail: {err}");
    assert!(err.contains(&format!("rank 1 (pid {pid}) ended")), "names the rank: {err}");
    let gen = err
        .split("during generation ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|g| g.parse::<usize>().ok())
        .unwrap_or_else(|| panic!("names the generation: {err}"));
    assert!(gen >= 3, "killed after checkpoint 2, in generation {gen}: {err}");
    assert!(err.contains("--resume"), "{err}");
    assert!(!killed.join("trial_0/checkpoint_12.json").exists(), "the run stopped early");

    // Two ranks go on from the last checkpoint: the same bytes as the uninterrupted run.
    let err = run_ok(mpirun(2, &["train", cfg, "--out", &killed_s, "--resume"]), "resume");
    assert!(err.contains("2 MPI ranks"), "{err}");
    assert_same_tree(&whole, &killed, false);
}

/// Stopped in the middle of generation 1 on 3 ranks (rank 0 journals every mission as it
/// arrives), resumed on 2: the journal's missions are reused and the run directory is the
/// single-process one byte for byte (issue 14).
#[test]
fn issue_14_a_run_stopped_mid_generation_on_3_ranks_resumes_on_2_to_the_same_bytes() {
    let dir = scratch("journal");
    let cfg = dir.join("config.yaml");
    std::fs::write(&cfg, DYNAMIC.replace("GENS", "3").replace("UPTIME", "40")).expect("config");
    let cfg = cfg.to_str().expect("utf-8 path");
    let (single, stopped) = (dir.join("single"), dir.join("stopped"));
    let (single_s, stopped_s) = (single.display().to_string(), stopped.display().to_string());
    run_ok(plain(&["train", cfg, "--out", &single_s, "--threads", "2"]), "single process");
    let mut c = mpirun(3, &["train", cfg, "--out", &stopped_s, "--stop-after-missions", "25"]);
    let o = finish(c.spawn().expect("mpirun"), 300);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && out.contains("stopped: after 25 missions, in generation 1"),
        "{out}"
    );
    let journal = std::fs::read_to_string(stopped.join("trial_0/journal.csv")).expect("journal");
    assert_eq!(journal.lines().count(), 2 + 7, "{journal}");
    let err = run_ok(mpirun(2, &["train", cfg, "--out", &stopped_s, "--resume"]), "resume");
    assert!(err.contains("gen 1: 7 of 18 missions reused from "), "{err}");
    assert_same_tree(&single, &stopped, false);
}
