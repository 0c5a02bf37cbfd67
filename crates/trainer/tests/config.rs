//! Config parsing: the authors' example files and key/value errors.

use trainer::{Shaping, SwimmerSpawner, TrainConfig};

fn data(rel: &str) -> std::path::PathBuf {
    mmocic_tests::data_path(rel)
}

#[test]
fn authors_ccea_example_parses() {
    let c = TrainConfig::load(data("evo-mariners/examples/ccea-config.yaml")).expect("parses");
    assert_eq!(c.population_size, 50);
    assert_eq!(c.rollouts_per_team, 5);
    assert_eq!(c.num_generations, 10);
    assert_eq!(
        (c.n_team_elites, c.n_individual_elites, c.n_tourn_teams, c.tournament_size),
        (3, 3, 10, 3)
    );
    assert_eq!((c.mut_indpb, c.mut_std), (0.2, 1.0));
    assert_eq!(c.structure, vec![8, 10, 5, 2]);
    assert_eq!(c.team_size(), 3);
    assert_eq!(c.vehicle_poses[1].x, 15.0);
    assert_eq!(c.max_db_uptime, 120.0);
    assert_eq!(c.threads, 20);
    assert!(!c.increment_seed_every_trial);
    assert_eq!(c.shaping, Shaping::Global);
    assert!(matches!(c.swimmers, SwimmerSpawner::Uniform { num: 1, .. }));
    assert_eq!(c.genome_len(), 157);
}

#[test]
fn authors_single_agent_example_parses() {
    let c = TrainConfig::load(data("evo-mariners/examples/24core-config.yaml")).expect("parses");
    assert_eq!(c.rollouts_per_team, 100);
    assert_eq!(c.n_individual_elites, 5);
    assert_eq!((c.n_team_elites, c.n_tourn_teams), (0, 0));
    assert_eq!(c.team_size(), 1);
    assert_eq!(c.swimmers, SwimmerSpawner::Circle { num: 1, center: (41.0, -38.0), radius: 30.0 });
}

fn err(text: &str) -> String {
    TrainConfig::parse(text, "t.yaml").expect_err("must fail").to_string()
}

#[test]
fn errors_name_the_key() {
    assert!(err("populaton_size: 5\n").contains("unknown config key 'populaton_size'"));
    assert!(err("population_size: -3\n").contains("'population_size'"));
    assert!(err("population_size: many\n").contains("'population_size'"));
    assert!(err("mut_indpb: 1.5\n").contains("'mut_indpb'"));
    assert!(err("rewards.same: shaped\n").contains("'rewards.same'"));
    assert!(err("neural_network_structure: [16, 10, 2]\n").contains("'neural_network_structure'"));
    assert!(err("config_seed: null\n").contains("'config_seed'"));
    assert!(err("swimmer_spawner: random\nswimmer_spawner.random.distribution: blob\n")
        .contains("'swimmer_spawner.random.distribution'"));
    assert!(err("vehicle_spawner.fixed.vehicle_poses:\n  - x: 1\n    y: 2\n")
        .contains("'vehicle_spawner.fixed.vehicle_poses'"));
    assert!(err("launch_timeout: soon\n").contains("'launch_timeout'"));
    assert!(err("- a\n- b\n").contains("mapping"));
}

#[test]
fn our_keys_and_auto_structure() {
    let c = TrainConfig::parse(
        "sense_vehicles: true\nneural_network_structure: [auto, 10, 5, 2]\nrewards.same: difference\nablation: true\n",
        "t.yaml",
    )
    .expect("parses");
    assert_eq!(c.structure, vec![16, 10, 5, 2]);
    assert_eq!(c.shaping, Shaping::Difference);
    assert!(!c.colregs && c.time_bonus);
    let c = TrainConfig::parse("use_multiprocessing: false\nnum_processes: 8\n", "t.yaml").unwrap();
    assert_eq!(c.threads, 1);
}

#[test]
fn our_committed_teams_configs_load_and_fit_their_networks() {
    // missions/nets/team<N>/train.yaml produced missions/nets/team<N>/neural_network_abe<k>.csv.
    let root = format!("{}/../../missions/nets", env!("CARGO_MANIFEST_DIR"));
    for (team, n, swimmers) in [("team4", 4usize, 20usize), ("team8", 8, 40)] {
        let c = TrainConfig::load(format!("{root}/{team}/train.yaml")).expect("parses");
        assert_eq!(c.team_size(), n, "{team}");
        assert_eq!((c.population_size, c.rollouts_per_team), (50, 20), "{team}");
        assert_eq!(c.shaping, Shaping::Difference, "{team}");
        assert_eq!(c.rollout_model, "dynamic", "{team}");
        assert!(
            matches!(c.swimmers, SwimmerSpawner::Uniform { num, .. } if num == swimmers),
            "{team}: {:?}",
            c.swimmers
        );
        for k in 1..=n {
            let net = behaviors::Network::load(format!("{root}/{team}/neural_network_abe{k}.csv"))
                .expect("loads");
            assert_eq!(net.structure(), c.structure.as_slice(), "{team} abe{k}");
            assert_eq!(net.genome().len(), c.genome_len(), "{team} abe{k}");
        }
    }
}

#[test]
fn seed_networks_resolve_against_the_config_directory() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("seed_networks_cfg");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("warm.yaml");
    std::fs::write(&file, "seed_networks: nets/team4\n").unwrap();
    let c = TrainConfig::load(&file).unwrap();
    assert_eq!(c.seed_networks, Some(dir.join("nets/team4").display().to_string()));
    std::fs::write(&file, "seed_networks: /abs/team\n").unwrap();
    assert_eq!(TrainConfig::load(&file).unwrap().seed_networks.as_deref(), Some("/abs/team"));
    let e = TrainConfig::parse("seed_networks: [1, 2]\n", "x.yaml").unwrap_err().to_string();
    assert!(e.contains("seed_networks"), "{e}");
}

/// `err` with the location: the message starts with `t.yaml:LINE:1:`.
fn err_at(text: &str, line: usize) -> String {
    let e = err(text);
    assert!(e.starts_with(&format!("t.yaml:{line}:1:")), "{e}");
    e
}

#[test]
fn issue_18_max_population_size_is_an_error_before_allocating() {
    let e = err_at("num_trials: 1\npopulation_size: 1000000000\n", 2);
    assert!(e.contains("'population_size'") && e.contains("at most 100000"), "{e}");
    // Within the per-key cap, the product with the team and the genome is capped too.
    let e = err_at(
        "population_size: 100000\nneural_network_structure: [8, 10000, 2]\nnum_trials: 1\n",
        1,
    );
    assert!(e.contains("weights: at most"), "{e}");
}

#[test]
fn issue_18_max_layer_width_is_an_error_before_allocating() {
    let e = err_at("neural_network_structure: [8, 1000000000, 2]\n", 1);
    assert!(e.contains("'neural_network_structure'") && e.contains("at most 100000"), "{e}");
    // A wide-but-allowed layer whose genome is still too long.
    let e = err("neural_network_structure: [8, 100000, 100000, 2]\n");
    assert!(e.contains("weights per network: at most"), "{e}");
}

#[test]
fn issue_18_max_rollouts_and_generation_cells_are_errors() {
    let e = err_at("num_rollouts_per_team: 1000000000\n", 1);
    assert!(e.contains("at most 100000"), "{e}");
    let e = err("population_size: 100000\nnum_rollouts_per_team: 100000\n");
    assert!(e.contains("fitness values per generation: at most"), "{e}");
}

#[test]
fn issue_18_max_sectors_threads_trials_swimmers_are_errors() {
    let e = err_at("num_swimmer_sectors: 1000000000\n", 1);
    assert!(e.contains("'num_swimmer_sectors'") && e.contains("at most 360"), "{e}");
    let e = err_at("num_processes: 1000000000\n", 1);
    assert!(e.contains("at most 1024"), "{e}");
    let e = err_at("num_trials: 1000000000\n", 1);
    assert!(e.contains("at most 1000000"), "{e}");
    let e = err("swimmer_spawner: random\nswimmer_spawner.random.num: 1000000000\n");
    assert!(e.contains("'swimmer_spawner.random.num'") && e.contains("at most 100000"), "{e}");
}

#[test]
fn issue_19_reversed_action_bounds_are_an_error() {
    let e = err_at("neural_network_action_bounds: [[1.0, 0.0], [-180, 180]]\n", 1);
    assert!(e.contains("'neural_network_action_bounds'") && e.contains("reversed"), "{e}");
    // Equal bounds (a constant output) stay allowed.
    TrainConfig::parse("neural_network_action_bounds: [[0.5, 0.5], [-180, 180]]\n", "t.yaml")
        .expect("equal bounds parse");
}

#[test]
fn issue_19_empty_config_is_an_error() {
    for text in ["", "\n\n", "# only a comment\n"] {
        let e = err(text);
        assert!(e.contains("t.yaml") && e.contains("empty"), "{text:?}: {e}");
    }
}
