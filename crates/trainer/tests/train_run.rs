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
    let opts = RunOptions {
        out: out.to_path_buf(),
        resume,
        stop_after,
        threads: Some(threads),
        stop_after_missions: None,
    };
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
    let opts = RunOptions {
        out: out.clone(),
        resume: false,
        stop_after: None,
        threads: Some(1),
        stop_after_missions: None,
    };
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
    let opts = RunOptions {
        out: out.clone(),
        resume: false,
        stop_after: Some(0),
        threads: Some(1),
        stop_after_missions: None,
    };
    let err = train(&cfg, &KinematicRollouts::default(), &opts, &mut |_| {}).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("neural_network_abe1.csv") && msg.contains("structure"), "{msg}");
}

// ---- The mid-generation journal (issue 14 item 5: long runs survive a hard stop). ----

fn run_with(
    cfg: &TrainConfig,
    model: &dyn trainer::Rollouts,
    out: &Path,
    threads: usize,
    stop_after_missions: Option<usize>,
    resume: bool,
) -> trainer::RunSummary {
    let opts = RunOptions {
        out: out.to_path_buf(),
        resume,
        stop_after: None,
        stop_after_missions,
        threads: Some(threads),
    };
    train(cfg, model, &opts, &mut |_| {}).expect("training runs")
}

/// Every file of the run directory but the trial log (a resumed run logs its resumption),
/// as (relative path, bytes).
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = mmocic_tests::dir_files(dir);
    files.retain(|(rel, _)| !rel.ends_with("trial.log"));
    files
}

fn assert_same_tree(a: &Path, b: &Path) {
    let (ta, tb) = (tree(a), tree(b));
    let names = |t: &[(String, Vec<u8>)]| t.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&ta), names(&tb), "{} vs {}", a.display(), b.display());
    for ((name, x), (_, y)) in ta.iter().zip(&tb) {
        assert!(x == y, "{name} differs between {} and {}", a.display(), b.display());
    }
}

/// The journal's result lines.
fn journal_rows(out: &Path) -> Vec<String> {
    read(&out.join("trial_0/journal.csv")).lines().skip(2).map(String::from).collect()
}

/// Stopped after 7, then 25 more missions (in generations 0 and 1 of 18 missions each),
/// resumed on another thread count each time: every output equals the uninterrupted run's,
/// for the kinematic and the dynamic model.
#[test]
fn issue_14_a_run_stopped_mid_generation_resumes_to_the_same_bytes() {
    for (model_name, model) in [
        ("kinematic", &KinematicRollouts::default() as &dyn trainer::Rollouts),
        ("dynamic", &trainer::DynamicRollouts::default()),
    ] {
        let cfg = tiny_config(&format!("rollout_model: {model_name}\n"));
        let whole = scratch(&format!("journal_whole_{model_name}"));
        run_with(&cfg, model, &whole, 2, None, false);
        assert!(!whole.join("trial_0/journal.csv").exists(), "deleted after its checkpoint");
        for (first, second) in [(1, 2), (2, 1)] {
            let out = scratch(&format!("journal_stopped_{model_name}_{first}"));
            let s = run_with(&cfg, model, &out, first, Some(7), false);
            assert!(s.stopped && s.stopped_in_generation == Some(0), "{s:?}");
            assert!(!out.join("trial_0/checkpoint_0.json").exists());
            let rows = journal_rows(&out);
            assert_eq!(rows.len(), 7, "{rows:?}");
            // Generation 0 reuses the 7, runs 11; generation 1 is stopped after 14 of its 18.
            let s = run_with(&cfg, model, &out, second, Some(25), true);
            assert_eq!((s.reused, s.stopped_in_generation), (7, Some(1)), "{s:?}");
            assert!(out.join("trial_0/checkpoint_0.json").exists());
            assert_eq!(journal_rows(&out).len(), 14);
            let s = run_with(&cfg, model, &out, first, None, true);
            assert_eq!((s.reused, s.missions, s.stopped), (14, 4 + 2 * 18, false), "{s:?}");
            assert!(read(&out.join("trial_0/trial.log")).contains("14 of 18 missions reused"));
            assert_same_tree(&whole, &out);
        }
    }
}

#[test]
fn issue_14_a_torn_last_journal_line_is_ignored() {
    let cfg = tiny_config("");
    let whole = scratch("journal_torn_whole");
    run(&cfg, &whole, 2, None, false);
    let out = scratch("journal_torn");
    run_with(&cfg, &KinematicRollouts::default(), &out, 2, Some(23), false);
    // Killed while writing the next line: half of it is on disk.
    let path = out.join("trial_0/journal.csv");
    let rows = journal_rows(&out);
    assert_eq!(rows.len(), 5);
    let mut text = read(&path);
    let half = &rows[0][..rows[0].len() / 2];
    text.push_str(&half.replacen(&format!("1,{}", &rows[0][2..3]), "1,17", 1));
    std::fs::write(&path, text).unwrap();
    let s = run_with(&cfg, &KinematicRollouts::default(), &out, 1, None, true);
    assert_eq!(s.reused, 5);
    let log = read(&out.join("trial_0/trial.log"));
    assert!(log.contains("journal.csv:8: ignored a torn last line"), "{log}");
    assert_same_tree(&whole, &out);
}

#[test]
fn issue_14_a_stale_journal_is_refused_and_an_old_one_discarded() {
    let cfg = tiny_config("");
    let whole = scratch("journal_stale_whole");
    run(&cfg, &whole, 2, None, false);
    let out = scratch("journal_stale");
    let model = KinematicRollouts::default();
    run_with(&cfg, &model, &out, 2, Some(22), false);
    let path = out.join("trial_0/journal.csv");
    let journal_1 = read(&path);
    assert!(journal_1.starts_with("# mmocic train journal: trial 0, generation 1, context "));

    // Another generation's results under this generation's number: refused, nothing run.
    let context = journal_1.split("context ").nth(1).unwrap()[..16].to_string();
    let other = journal_1.replace(&context, "0123456789abcdef");
    std::fs::write(&path, &other).unwrap();
    let opts =
        RunOptions { out: out.clone(), resume: true, threads: Some(1), ..Default::default() };
    let err = train(&cfg, &model, &opts, &mut |_| {}).unwrap_err().to_string();
    assert!(
        err.contains(
            "journal.csv: it is the journal of trial 0, generation 1 (context 0123456789abcdef"
        ),
        "{err}"
    );
    assert!(err.contains("Delete it to rerun the generation"), "{err}");
    assert_eq!(read(&path), other, "a refused journal is left as it is");

    // Without --resume, a journal is not silently replaced either.
    std::fs::write(&path, &journal_1).unwrap();
    let fresh = scratch("journal_stale_fresh");
    std::fs::create_dir_all(fresh.join("trial_0")).unwrap();
    std::fs::copy(&path, fresh.join("trial_0/journal.csv")).unwrap();
    let opts = RunOptions { out: fresh.clone(), threads: Some(1), ..Default::default() };
    let no_resume = tiny_config("load_checkpoint: false\n");
    let err = train(&no_resume, &model, &opts, &mut |_| {}).unwrap_err().to_string();
    assert!(err.contains("holds the journal of an interrupted generation; pass --resume"), "{err}");

    // Killed after generation 1's checkpoint, before its journal was deleted: the journal
    // of an older generation is discarded with a message.
    let opts = RunOptions {
        out: out.clone(),
        resume: true,
        stop_after: Some(1),
        threads: Some(2),
        ..Default::default()
    };
    train(&cfg, &model, &opts, &mut |_| {}).expect("generation 1");
    assert!(!path.exists());
    std::fs::write(&path, &journal_1).unwrap();
    let mut notes = Vec::new();
    let opts =
        RunOptions { out: out.clone(), resume: true, threads: Some(1), ..Default::default() };
    let s = train(&cfg, &model, &opts, &mut |e| {
        if let trainer::TrainEvent::Started { notes: n, .. } = e {
            notes.extend(n.iter().cloned());
        }
    })
    .expect("resumes");
    assert_eq!(s.reused, 0);
    assert!(notes.iter().any(|n| n.contains("discarded the journal of generation 1")), "{notes:?}");
    assert_same_tree(&whole, &out);
}
