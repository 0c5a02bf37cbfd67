//! Training on the real in-process mission runner: identical for 1 and 2
//! threads, and the team / difference fitness agree with the runner's own G.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use trainer::{
    rollout_fitness, spawn_swimmers, train, MissionRollouts, RolloutSpec, Rollouts, RunOptions,
    Scoring, TrainConfig,
};

const CONFIG: &str = r#"
population_size: 2
num_rollouts_per_team: 2
num_generations: 1
n_team_elites: 1
n_individual_elites: 0
n_tourn_teams: 0
config_seed: 3
sense_vehicles: true
neural_network_structure: [16, 6, 2]
max_db_uptime: 25
rewards.same: difference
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

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn rollouts(cfg: &TrainConfig) -> MissionRollouts {
    MissionRollouts::new(missions::runner::Scenario::builtin(&cfg.scenario).expect("built-in"))
}

#[test]
fn mission_training_is_thread_independent() {
    let cfg = TrainConfig::parse(CONFIG, "mission.yaml").expect("parses");
    let r = rollouts(&cfg);
    let mut csv = Vec::new();
    for threads in [1, 2] {
        let out = scratch(&format!("mission_threads{threads}"));
        let opts = RunOptions {
            out: out.clone(),
            resume: false,
            stop_after: None,
            threads: Some(threads),
            stop_after_missions: None,
        };
        train(&cfg, &r, &opts, &mut |_| {}).expect("trains");
        let f = std::fs::read_to_string(out.join("trial_0/fitness.csv")).expect("fitness.csv");
        let n =
            std::fs::read_to_string(out.join("trial_0/best/neural_network_abe2.csv")).expect("net");
        csv.push((f, n));
    }
    assert_eq!(csv[0], csv[1]);
    assert_eq!(csv[0].0.lines().count(), 3);
}

/// Full missions, stopped after 3 of generation 0's 4 and resumed on another thread count:
/// the same outputs as an uninterrupted run (issue 14: a run of full missions survives the
/// end of a session in the middle of a generation).
#[test]
fn issue_14_mission_training_stopped_mid_generation_resumes_to_the_same_bytes() {
    let cfg = TrainConfig::parse(CONFIG, "mission.yaml").expect("parses");
    let r = rollouts(&cfg);
    let opts = |out: &Path, threads, stop, resume| RunOptions {
        out: out.to_path_buf(),
        resume,
        stop_after: None,
        stop_after_missions: stop,
        threads: Some(threads),
    };
    let whole = scratch("mission_journal_whole");
    train(&cfg, &r, &opts(&whole, 2, None, false), &mut |_| {}).expect("trains");
    let out = scratch("mission_journal_stopped");
    let s = train(&cfg, &r, &opts(&out, 1, Some(3), false), &mut |_| {}).expect("trains");
    assert_eq!(s.stopped_in_generation, Some(0));
    let s = train(&cfg, &r, &opts(&out, 2, None, true), &mut |_| {}).expect("resumes");
    assert_eq!((s.reused, s.missions), (3, 5));
    for f in [
        "fitness.csv",
        "seeds.csv",
        "checkpoint_1.json",
        "gen_0/neural_network_abe1.csv",
        "best/neural_network_abe2.csv",
    ] {
        let read = |d: &Path| std::fs::read(d.join("trial_0").join(f)).expect(f);
        assert!(read(&whole) == read(&out), "{f} differs after the resume");
    }
    assert!(!out.join("trial_0/journal.csv").exists());
}

#[test]
fn trajectories_score_like_the_runner() {
    let cfg = TrainConfig::parse(CONFIG, "mission.yaml").expect("parses");
    let r = rollouts(&cfg);
    // A network that drives straight at full speed (bias of the speed output high).
    let mut w = vec![0.0; cfg.genome_len()];
    let n = w.len();
    w[n - 2 * 7 + 6] = 3.0; // speed node bias (last layer: 2 nodes x (6 + 1))
    let net = behaviors::Network::new(&cfg.structure, w, cfg.action_bounds.clone()).unwrap();
    let nets = vec![net.clone(), net];
    let swimmers = spawn_swimmers(&cfg.swimmers, 0, 11).unwrap();
    let spec = RolloutSpec {
        networks: &nets,
        poses: &cfg.vehicle_poses,
        swimmers: &swimmers,
        seed: 11,
        max_time: cfg.max_db_uptime,
        colregs: true,
        observation_radius: cfg.observation_radius,
        sense_vehicles: true,
    };
    let t1 = r.rollout(&spec).expect("mission runs");
    let t2 = r.rollout(&spec).expect("mission runs");
    assert_eq!(t1, t2, "a rollout is a function of its spec");
    assert_eq!(t1.vehicles.len(), 2);
    assert!(t1.vehicles.iter().all(|v| v.len() > 10));
    // The vehicles moved.
    let v0 = &t1.vehicles[0];
    let moved = (v0[v0.len() - 1].x - v0[0].x).hypot(v0[v0.len() - 1].y - v0[0].y);
    assert!(moved > 5.0, "moved {moved} m");
    let scoring = Scoring { time_bonus: false, max_time: 25.0 };
    let f = rollout_fitness(&t1, &swimmers, scoring, true);
    assert!((0.0..=1.0).contains(&f.team));
    assert!(f.shaped.iter().all(|d| (0.0..=f.team).contains(d)));

    // issue 17: the runner scores the same mission with the same numbers.
    let sc = r.scenario_for(&spec);
    let policy = missions::runner::Policy::Networks(nets.iter().cloned().map(Arc::new).collect());
    let run = missions::runner::run_mission(&sc, &policy, 11).expect("mission runs");
    assert_eq!(run.fitness(scoring, true), f, "runner and trainer disagree");
    // And both are the spec's G (mmocic.md §9), counted here independently: a swimmer counts
    // when some rescue vehicle's logged position before its last one is strictly within 5 m.
    let captured = swimmers
        .iter()
        .filter(|&&(sx, sy)| {
            t1.vehicles.iter().any(|v| {
                v[..v.len() - 1]
                    .iter()
                    .any(|p| ((p.x - sx).powi(2) + (p.y - sy).powi(2)).sqrt() < 5.0)
            })
        })
        .count();
    assert_eq!(f.team, captured as f64 / swimmers.len() as f64);
}
