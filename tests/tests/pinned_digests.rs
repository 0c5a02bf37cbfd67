//! Pinned digests of whole runs (rapier's style): a short mission of each experiment and a
//! short `train --bench`-like run in the `mission` rollout model, each reduced to the byte size
//! and FNV-1a 64 of a canonical text of everything it produced, and asserted. Any changed bit
//! in a decision, a posting, an encoded function, a trajectory or a training result fails here.
//!
//! The canonical text of a mission is every helm iteration's postings of every vehicle in
//! order (`vehicle time var aux value`, numbers in Rust's shortest round-trip form, which is
//! exact) followed by the `Debug` text of the [`MissionResult`] (metrics, rescue events and the
//! rescue vehicles' 4 Hz trajectories). The runs take a few seconds each in a debug build.
//!
//! When a change is MEANT to change results (a fidelity fix), update the pins in the same
//! commit and say why in its message; a speed-up never changes them.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use behaviors::helm::Posting;
use behaviors::info_buffer::Value;
use missions::runner::{run_mission, run_mission_observed, MissionResult, Policy, Scenario};
use trainer::{train, MissionRollouts, RunOptions, TrainConfig};

/// FNV-1a 64 of `bytes`.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `(byte size, FNV-1a 64)` of a canonical text.
fn digest(text: &str) -> (usize, u64) {
    (text.len(), fnv1a64(text.as_bytes()))
}

fn push_posting(out: &mut String, vehicle: usize, t: f64, p: &Posting) {
    let _ = write!(out, "{vehicle} {t:?} {} {} ", p.var, p.aux);
    match &p.value {
        Value::Num(d) => {
            let _ = writeln!(out, "D{d:?}");
        }
        Value::Str(s) => {
            let _ = writeln!(out, "S{s}");
        }
    }
}

/// Postings (all, and the BHV_IPF ones alone) and the result of one short mission.
struct MissionRun {
    postings: String,
    ipfs: String,
    result: MissionResult,
}

fn short(name: &str, time_limit: f64, cbf: bool) -> (Scenario, Policy) {
    let mut sc = Scenario::builtin(name).expect("built-in scenario");
    sc.time_limit = time_limit;
    sc.cbf = cbf;
    // The pins were taken with team4 on every 4-vehicle scenario. paper-4v-adv1's default is
    // the ablation team since session 8; the pins keep team4 (embedded too), so they pin the
    // pipeline, not the choice of default team.
    if sc.rescue_vehicles == 4 {
        sc.nets = Some(PathBuf::from("nets/team4"));
    }
    let policy = Policy::from_scenario(&sc).expect("policy").expect("the scenario names its nets");
    (sc, policy)
}

fn observed(sc: &Scenario, policy: &Policy, seed: u64, post_ipfs: bool) -> MissionRun {
    let mut postings = String::new();
    let mut ipfs = String::new();
    let result = run_mission_observed(sc, policy, seed, post_ipfs, &mut |v, t, out| {
        for p in out {
            push_posting(&mut postings, v, t, p);
            if p.var == "BHV_IPF" {
                push_posting(&mut ipfs, v, t, p);
            }
        }
    })
    .expect("mission runs");
    MissionRun { postings, ipfs, result }
}

fn mission_text(run: &MissionRun) -> String {
    format!("{}{:?}\n", run.postings, run.result)
}

/// One pinned mission: the digests of the full text and, printed for diagnosis, of its parts.
fn check_mission(label: &str, run: &MissionRun, want: (usize, u64)) {
    let got = digest(&mission_text(run));
    eprintln!(
        "{label}: full {got:?}, postings {:?}, result {:?}, bhv_ipf {:?}, rescued {}, duration {}",
        digest(&run.postings),
        digest(&format!("{:?}", run.result)),
        digest(&run.ipfs),
        run.result.rescued,
        run.result.duration
    );
    assert_eq!(got, want, "{label}: pinned digest changed (see the module docs)");
}

#[test]
fn pinned_digest_paper_8v() {
    let (sc, policy) = short("paper-8v", 12.0, false);
    check_mission(
        "paper-8v 12 s",
        &observed(&sc, &policy, 1, false),
        (386978, 3093898623863736647),
    );
}

#[test]
fn pinned_digest_paper_4v_adv1() {
    let (sc, policy) = short("paper-4v-adv1", 20.0, false);
    check_mission(
        "paper-4v-adv1 20 s",
        &observed(&sc, &policy, 1, false),
        (353816, 17490569788325148277),
    );
}

#[test]
fn pinned_digest_paper_4v_adv1_cbf() {
    let (sc, policy) = short("paper-4v-adv1", 12.0, true);
    check_mission(
        "paper-4v-adv1 12 s cbf",
        &observed(&sc, &policy, 2, false),
        (190298, 1519535483387214697),
    );
}

#[test]
fn pinned_digest_paper_12v() {
    let (sc, policy) = short("paper-12v", 12.0, false);
    check_mission(
        "paper-12v 12 s",
        &observed(&sc, &policy, 1, false),
        (607431, 119124323055984549),
    );
}

#[test]
fn pinned_digest_train_pav90() {
    let (sc, policy) = short("train-pav90", 20.0, false);
    check_mission(
        "train-pav90 20 s",
        &observed(&sc, &policy, 3, false),
        (259714, 13914685173193275056),
    );
}

/// COLREGs off as the trainer's `colregs: false` sets it (the scenario's COLREGs weight 0, so
/// every AvdColregsV22 of every vehicle runs at priority weight 0), in a mission whose vehicles
/// meet: the ablation training's full missions.
fn colregs_off(name: &str, time_limit: f64) -> (Scenario, Policy) {
    let (mut sc, policy) = short(name, time_limit, false);
    sc.colregs_weight = 0.0;
    (sc, policy)
}

#[test]
fn pinned_digest_paper_4v_adv1_colregs_off() {
    let (sc, policy) = colregs_off("paper-4v-adv1", 20.0);
    check_mission(
        "paper-4v-adv1 20 s colregs off",
        &observed(&sc, &policy, 1, false),
        (209809, 1154353004050429737),
    );
}

#[test]
fn pinned_digest_train_pav90_colregs_off() {
    let (sc, policy) = colregs_off("train-pav90", 20.0);
    check_mission(
        "train-pav90 20 s colregs off",
        &observed(&sc, &policy, 3, false),
        (152798, 10238604354769875597),
    );
}

/// At priority weight 0 the COLREGs behaviors skip building functions the helm would drop
/// (behaviors' `colregs/zero_weight.rs`): the same COLREGs-off missions with the skip off (every
/// function built, as MOOS-IvP does) and on give the same postings and result, bit for bit,
/// and the skip is taken.
#[test]
fn issue_12_zero_weight_skip_is_unobservable() {
    use behaviors::bhv::colregs::{set_zero_weight_skip, zero_weight_skips};
    for (name, seed) in [("paper-4v-adv1", 1), ("train-pav90", 3)] {
        let (sc, policy) = colregs_off(name, 20.0);
        set_zero_weight_skip(false);
        let before = zero_weight_skips();
        let built = mission_text(&observed(&sc, &policy, seed, false));
        assert_eq!(zero_weight_skips(), before, "{name}: the skip was off");
        set_zero_weight_skip(true);
        let skipped = mission_text(&observed(&sc, &policy, seed, false));
        let n = zero_weight_skips() - before;
        eprintln!("{name}: {n} builds skipped at weight 0");
        assert!(n > 0, "{name}: COLREGs behaviors were relevant at weight 0");
        assert!(built == skipped, "{name}: the weight-0 skip changed the mission");
    }
}

/// BHV_IPF on: the encoder's output over a mission is pinned too, and turning it on changes
/// nothing else (the same result, the same postings once the BHV_IPF lines are left out).
#[test]
fn pinned_digest_paper_4v_adv1_bhv_ipf() {
    let (sc, policy) = short("paper-4v-adv1", 8.0, false);
    let on = observed(&sc, &policy, 1, true);
    let off = observed(&sc, &policy, 1, false);
    assert_eq!(on.result, off.result, "BHV_IPF postings changed the mission");
    let without: String =
        on.postings.lines().filter(|l| !l.contains(" BHV_IPF ")).fold(String::new(), |mut s, l| {
            s.push_str(l);
            s.push('\n');
            s
        });
    assert_eq!(without, off.postings, "BHV_IPF postings changed the other postings");
    assert_eq!(on.result, run_mission(&sc, &policy, 1).expect("mission runs"));
    let got = digest(&on.ipfs);
    eprintln!("bhv_ipf 8 s: {got:?}, {} packets", on.ipfs.lines().count());
    assert!(on.ipfs.lines().count() > 100, "the mission posts BHV_IPF packets");
    assert_eq!(
        got,
        (8283479, 17864474618228757633),
        "pinned BHV_IPF digest changed (see the module docs)"
    );
}

/// team4's training config reduced as `train --bench` reduces it, with short missions and the
/// swimmers near the start so that the fitness (and so the selection) is not all zeros.
const TRAIN: &str = r#"
num_processes: 2
num_generations: 1
config_seed: 0
increment_seed_every_trial: false
rescue_observation_radius: 100
neural_network_structure: [16, 10, 5, 2]
sense_vehicles: true
num_vehicle_sectors: 8
neural_network_action_bounds: [[0.0, 1.0], [-180.0, 180.0]]
population_size: 3
num_rollouts_per_team: 2
n_team_elites: 2
n_individual_elites: 1
n_tourn_teams: 0
tournament_size: 3
mut_indpb: 0.2
mut_std: 1.0
rewards.same: difference
swimmer_spawner: random
swimmer_spawner.random.num: 12
swimmer_spawner.random.distribution: circle
swimmer_spawner.random.circle.radius: 25
swimmer_spawner.random.circle.center:
  x: 12
  y: -35
vehicle_spawner: fixed
vehicle_spawner.fixed.vehicle_poses:
  - {x: 13.0, y: -20.0, heading: 181.0}
  - {x: 15.0, y: -22.0, heading: 181.0}
  - {x: 11.0, y: -18.0, heading: 181.0}
  - {x: 17.0, y: -24.0, heading: 181.0}
max_db_uptime: 15
rollout_model: mission
"#;

/// Every file under `dir` as `path\n<len>\n<bytes>\n`, paths sorted; the only measured
/// figure (trial.log's `missions/s X`, a speed) is cut from each line.
fn tree_text(dir: &Path) -> String {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        let mut es: Vec<PathBuf> =
            std::fs::read_dir(d).expect("read run dir").map(|e| e.expect("entry").path()).collect();
        es.sort();
        for p in es {
            if p.is_dir() {
                walk(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, &mut files);
    let mut s = String::new();
    for f in files {
        let rel = f.strip_prefix(dir).expect("under the run dir").to_string_lossy().to_string();
        let mut body = std::fs::read_to_string(&f).expect("text file");
        if rel.ends_with("trial.log") {
            body = body.lines().map(|l| l.find(" missions/s ").map_or(l, |i| &l[..i])).fold(
                String::new(),
                |mut s, l| {
                    s.push_str(l);
                    s.push('\n');
                    s
                },
            );
        }
        let _ = write!(s, "{rel}\n{}\n{body}\n", body.len());
    }
    s
}

/// The digest of a short training run of `yaml` in the `mission` model, in `dir`.
fn train_digest(yaml: &str, dir: &str) -> (usize, u64) {
    let cfg = TrainConfig::parse(yaml, "train.yaml").expect("config parses");
    let r = MissionRollouts::new(Scenario::builtin(&cfg.scenario).expect("built-in"));
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(dir);
    let _ = std::fs::remove_dir_all(&out);
    let opts = RunOptions {
        out: out.clone(),
        resume: false,
        stop_after: None,
        threads: Some(2),
        stop_after_missions: None,
    };
    train(&cfg, &r, &opts, &mut |_| {}).expect("trains");
    let text = tree_text(&out);
    let got = digest(&text);
    eprintln!("train mission model: {got:?}");
    assert!(text.contains("fitness.csv"), "the run wrote its fitness.csv");
    let fitness = std::fs::read_to_string(out.join("trial_0/fitness.csv")).expect("fitness.csv");
    let nonzero = fitness.lines().skip(1).flat_map(|l| l.split(',').skip(1)).any(|v| v != "0.0");
    assert!(nonzero, "some team found a swimmer, so selection depends on the missions");
    got
}

#[test]
fn pinned_digest_train_bench_mission_model() {
    assert_eq!(
        train_digest(TRAIN, "pinned_digest_train"),
        (143932, 10123916423615918888),
        "pinned training digest changed (see the module docs)"
    );
}

/// The same run with `colregs: false` (the ablation team's training: COLREGs at weight 0).
#[test]
fn pinned_digest_train_bench_mission_model_colregs_off() {
    let yaml = format!("{TRAIN}colregs: false\n");
    assert_eq!(
        train_digest(&yaml, "pinned_digest_train_colregs_off"),
        (143739, 12697340214848193638),
        "pinned training digest changed (see the module docs)"
    );
}
