//! End-to-end trainer runs on the kinematic model: thread-count
//! independence, kill-and-resume, run-directory contents.

use std::path::{Path, PathBuf};
use trainer::{train, KinematicRollouts, RunOptions, TrainConfig};

fn tiny_config(extra: &str) -> TrainConfig {
    let base = r#"
population_size: 6
num_rollouts_per_team: 3
num_generations: 3
n_team_elites: 1
n_individual_elites: 1
n_tourn_teams: 1
tournament_size: 3
config_seed: 4
rescue_observation_radius: 100
neural_network_structure: [8, 6, 2]
max_db_uptime: 40
rewards: same
rewards.same: difference
rollout_model: kinematic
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
    // Later keys override earlier ones in our test helper: drop base keys
    // that `extra` sets.
    let extra_keys: Vec<&str> = extra.lines().filter_map(|l| l.split(':').next()).collect();
    let mut text: String = base
        .lines()
        .filter(|l| !extra_keys.iter().any(|k| !k.is_empty() && l.starts_with(&format!("{k}:"))))
        .map(|l| format!("{l}\n"))
        .collect();
    text.push_str(extra);
    TrainConfig::parse(&text, "tiny.yaml").expect("tiny config parses")
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn run(cfg: &TrainConfig, out: &Path, threads: usize, stop_after: Option<usize>, resume: bool) {
    let opts = RunOptions { out: out.to_path_buf(), resume, stop_after, threads: Some(threads) };
    train(cfg, &KinematicRollouts::default(), &opts, &mut |_| {}).expect("training runs");
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// fitness.csv, seeds, the best networks of every generation, the last checkpoint.
fn outputs(out: &Path, gens: usize) -> Vec<(String, String)> {
    let t = out.join("trial_0");
    let mut files =
        vec!["fitness.csv".to_string(), "seeds.csv".to_string(), format!("checkpoint_{gens}.json")];
    for g in 0..=gens {
        for a in 1..=2 {
            files.push(format!("gen_{g}/neural_network_abe{a}.csv"));
        }
    }
    files.push("best/neural_network_abe1.csv".into());
    files.into_iter().map(|f| (f.clone(), read(&t.join(&f)))).collect()
}

#[test]
fn identical_for_one_and_two_threads() {
    let cfg = tiny_config("");
    let (a, b) = (scratch("threads1"), scratch("threads2"));
    run(&cfg, &a, 1, None, false);
    run(&cfg, &b, 2, None, false);
    let (oa, ob) = (outputs(&a, 3), outputs(&b, 3));
    for ((name, x), (_, y)) in oa.iter().zip(&ob) {
        assert_eq!(x, y, "{name} differs between 1 and 2 threads");
    }
    // Header + generations 0..=3.
    let csv = &oa[0].1;
    assert_eq!(csv.lines().count(), 5);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    // generation + 6 teams x (1 + 2 agents + 3 rollouts x (1 + 2)).
    assert_eq!(header.len(), 1 + 6 * (1 + 2 + 3 * 3));
    assert_eq!(header[1], "team_0_team_fitness");
    // The networks load with the authors' loader rules.
    let net = behaviors::Network::parse_csv(&oa[3].1, "gen_0/abe1").expect("network parses");
    assert_eq!(net.structure(), &[8, 6, 2]);
    assert!(net.comments()[0].starts_with("# Source: trial_0/gen_0/team_"));
}

#[test]
fn kill_and_resume_equals_uninterrupted() {
    let cfg = tiny_config("");
    let (a, b) = (scratch("uninterrupted"), scratch("resumed"));
    run(&cfg, &a, 2, None, false);
    run(&cfg, &b, 2, Some(2), false);
    assert!(!b.join("trial_0/checkpoint_3.json").exists());
    // Simulate a kill in the middle of generation 3: a partial fitness row.
    let f = b.join("trial_0/fitness.csv");
    let mut text = read(&f);
    text.push_str("3,0.5,0.1\n");
    std::fs::write(&f, text).unwrap();
    run(&cfg, &b, 1, None, true);
    for ((name, x), (_, y)) in outputs(&a, 3).iter().zip(&outputs(&b, 3)) {
        assert_eq!(x, y, "{name} differs after resume");
    }
}

#[test]
fn refuses_to_overwrite_or_change_config() {
    let cfg = tiny_config("load_checkpoint: false\nnum_generations: 0\n");
    let out = scratch("refuse");
    run(&cfg, &out, 1, None, false);
    let opts = RunOptions { out: out.clone(), resume: false, stop_after: None, threads: Some(1) };
    let err = train(&cfg, &KinematicRollouts::default(), &opts, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("--resume"), "{err}");
    let other = tiny_config("load_checkpoint: false\nnum_generations: 0\nmut_std: 0.5\n");
    let err = train(&other, &KinematicRollouts::default(), &opts, &mut |_| {}).unwrap_err();
    assert!(err.to_string().contains("different configuration"), "{err}");
}

#[test]
fn global_fitness_option_makes_shaped_equal_team() {
    let cfg = tiny_config("rewards.same: Global\nnum_generations: 0\n");
    let out = scratch("global");
    run(&cfg, &out, 2, None, false);
    let csv = read(&out.join("trial_0/fitness.csv"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    for (i, h) in header.iter().enumerate() {
        if let Some(rest) = h.strip_suffix("_shaped_fitness") {
            let team_col = format!("{}_team_fitness", &rest[..rest.rfind("_agent_").unwrap()]);
            let j = header.iter().position(|c| *c == team_col).unwrap();
            assert_eq!(row[i], row[j], "{h} vs {team_col}");
        }
    }
}

#[test]
fn warm_start_seeds_generation_zero_from_a_team() {
    // A first run's best team seeds a second run: population k starts with vehicle k's
    // network unmutated, then mutated copies of it.
    let first = scratch("warm_first");
    run(&tiny_config(""), &first, 1, Some(0), false);
    let seed_dir = first.join("trial_0/best");
    let out = scratch("warm_second");
    let cfg = tiny_config(&format!("seed_networks: {}\n", seed_dir.display()));
    run(&cfg, &out, 2, Some(0), false);
    let ck: serde_json::Value =
        serde_json::from_str(&read(&out.join("trial_0/checkpoint_0.json"))).unwrap();
    for k in 0..2 {
        let seed =
            behaviors::Network::load(seed_dir.join(format!("neural_network_abe{}.csv", k + 1)))
                .unwrap();
        let pop: Vec<Vec<f64>> = ck["populations"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| {
                g.as_array().unwrap().iter().map(|b| f64::from_bits(b.as_u64().unwrap())).collect()
            })
            .collect();
        assert_eq!(pop.len(), 6);
        assert_eq!(pop[0], seed.genome(), "population {k}: the seed itself");
        for g in &pop[1..] {
            let changed = g.iter().zip(seed.genome()).filter(|(a, b)| a != b).count();
            // p = 0.2 per gene over 8*6+6 + 6*2+2 = 68 genes: some, never all.
            assert!(changed > 0 && changed < g.len(), "population {k}: {changed} genes changed");
        }
    }
    // Same config, same seeds: the warm start is deterministic for any thread count.
    let again = scratch("warm_again");
    run(&cfg, &again, 1, Some(0), false);
    assert_eq!(
        read(&out.join("trial_0/checkpoint_0.json")),
        read(&again.join("trial_0/checkpoint_0.json"))
    );
}

#[test]
fn warm_start_with_a_wrong_structure_names_the_file() {
    let first = scratch("warm_wrong_first");
    run(&tiny_config(""), &first, 1, Some(0), false);
    let seed_dir = first.join("trial_0/best");
    let cfg = tiny_config(&format!(
        "seed_networks: {}\nneural_network_structure: [8, 5, 2]\n",
        seed_dir.display()
    ));
    let out = scratch("warm_wrong_second");
    let opts =
        RunOptions { out: out.clone(), resume: false, stop_after: Some(0), threads: Some(1) };
    let err = train(&cfg, &KinematicRollouts::default(), &opts, &mut |_| {}).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("neural_network_abe1.csv") && msg.contains("structure"), "{msg}");
}
