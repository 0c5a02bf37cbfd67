//! Whole missions through the in-process runner: rescues, determinism, policies.

mod common;

use std::sync::Arc;

use behaviors::Network;
use missions::runner::{
    run_mission, run_mission_full, run_missions, Policy, Scenario, TerminationCause,
};

/// train-pav90 cut down to `rescue` vehicles and `adv` disruptive agents, `t` seconds.
fn small(rescue: usize, adv: usize, t: f64) -> Scenario {
    let mut sc = Scenario::builtin("train-pav90").unwrap();
    sc.rescue_vehicles = rescue;
    sc.disruptive_vehicles = adv;
    sc.swimmers = 6;
    sc.time_limit = t;
    if adv > 0 {
        sc.disruptive_bhv = Scenario::builtin("paper-4v-adv1").unwrap().disruptive_bhv;
    }
    sc
}

#[test]
fn short_followcom_mission_rescues_every_swimmer() {
    let mut sc = small(2, 0, 60.0);
    // Two swimmers 15 m and 30 m ahead of each vehicle (start heading 154.6°).
    let h = 154.6f64.to_radians();
    let mut sw = Vec::new();
    for &(x, y, _) in &sc.start_poses() {
        for d in [15.0, 30.0] {
            sw.push((x + d * h.sin(), y + d * h.cos()));
        }
    }
    sc.swimmer_positions = Some(sw);
    let r = run_mission(&sc, &Policy::Baseline, 7).unwrap();
    assert_eq!(r.swimmers.len(), 4);
    assert_eq!(r.rescued, 4, "{:?}", r.rescue_events);
    assert_eq!(r.cause, TerminationCause::AllRescued);
    assert!(r.swimmer_rescued.iter().all(|&b| b));
    let t = r.time_to_rescue_all.unwrap();
    // 30 m at ≤ 1 m/s from rest, minus the 3 m certain-rescue radius.
    assert!(t > 20.0 && t < 60.0, "{t}");
    assert!(r.duration >= t && r.duration < 60.0);
    // Both vehicles take part (which vehicle reaches a shared swimmer first depends on the
    // sensor's pull from the other vehicle's swimmers, not on the runner).
    let finders: Vec<&str> = r.rescue_events.iter().map(|e| e.2.as_str()).collect();
    assert!(finders.contains(&"abe1"), "{finders:?}");
    assert!(finders.contains(&"abe2"), "{finders:?}");
    assert!(finders.iter().all(|f| *f == "abe1" || *f == "abe2"), "{finders:?}");
    // Trajectories at the node-report rate, and the distance they imply.
    assert_eq!(r.trajectories.len(), 2);
    for tr in &r.trajectories {
        assert!(tr.points.len() as f64 >= 3.5 * r.duration, "{}", tr.points.len());
        let d: f64 = tr.points.windows(2).map(|w| (w[1].1 - w[0].1).hypot(w[1].2 - w[0].2)).sum();
        assert!(d > 20.0, "{d}");
    }
    assert!(r.distance > 40.0);
    let scoring = missions::fitness::Scoring { time_bonus: false, max_time: 60.0 };
    assert_eq!(r.fitness(scoring, false).team, 1.0);
    assert_eq!(r.out_of_bounds, 0);
    assert!(r.min_separation > 4.0, "{}", r.min_separation);
}

#[test]
fn same_seed_same_result_for_any_thread_count() {
    let sc = small(2, 1, 15.0);
    let a = run_mission(&sc, &Policy::Baseline, 3).unwrap();
    let b = run_mission(&sc, &Policy::Baseline, 3).unwrap();
    assert_eq!(a, b);
    let c = run_mission(&sc, &Policy::Baseline, 4).unwrap();
    assert_ne!(a.swimmers, c.swimmers);
    let seeds = [3, 4];
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let one: Vec<_> = pool(1)
        .install(|| run_missions(&sc, &Policy::Baseline, &seeds, false))
        .into_iter()
        .map(Result::unwrap)
        .collect();
    let two: Vec<_> = pool(2)
        .install(|| run_missions(&sc, &Policy::Baseline, &seeds, false))
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(one, two);
    assert_eq!(one[0], a);
    assert_eq!(one[1], c);
}

#[test]
fn network_files_and_in_memory_networks_steer_identically() {
    let dir = common::data_dir().join("moos-ivp-learn/missions/alpha_learn/net-bv/2025_09_04");
    let sc = small(2, 0, 15.0);
    let from_files = run_mission(&sc, &Policy::NetworkDir(dir.clone()), 5).unwrap();
    let nets: Vec<Arc<Network>> = (1..=2)
        .map(|k| Arc::new(Network::load(dir.join(format!("neural_network_abe{k}.csv"))).unwrap()))
        .collect();
    let in_memory = run_mission(&sc, &Policy::Networks(nets.clone()), 5).unwrap();
    assert_eq!(from_files, in_memory);
    // The networks do steer: not the baseline's paths.
    let baseline = run_mission(&sc, &Policy::Baseline, 5).unwrap();
    assert_ne!(baseline.trajectories, in_memory.trajectories);
    // A team of the wrong size is refused.
    let e = run_mission(&sc, &Policy::Networks(nets[..1].to_vec()), 5).unwrap_err();
    assert!(e.to_string().contains("1 networks for 2 rescue vehicles"), "{e}");
}

#[test]
fn missing_network_file_is_an_error_not_a_silent_idle_vehicle() {
    let sc = small(1, 0, 5.0);
    let dir = common::data_dir().join("no-such-directory");
    // The authors' behavior only warns (no objective), which left the vehicle idle; the
    // runner refuses the mission, naming the file.
    let e = run_mission(&sc, &Policy::NetworkDir(dir), 1).unwrap_err().to_string();
    assert!(e.contains("no-such-directory/neural_network_abe1.csv"), "{e}");
}

#[test]
fn issue_15_an_in_memory_network_that_does_not_fit_the_sensor_is_an_error() {
    // A trainer's team under sectors that do not add up to its 16 inputs.
    let mut sc = small(1, 0, 5.0);
    sc.swimmer_sectors = 4;
    let team = Scenario::builtin("paper-4v-adv1").unwrap().embedded_team().unwrap().unwrap();
    let e = run_mission(&sc, &Policy::Networks(vec![Arc::new(team[0].clone())]), 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("abe1") && e.contains("16"), "{e}");
}

#[test]
fn disruptive_agent_tours_the_region() {
    let sc = small(1, 1, 40.0);
    let r = run_mission_full(&sc, &Policy::Baseline, 11).unwrap();
    assert_eq!(r.trajectories.len(), 2);
    let adv = &r.trajectories[1];
    assert_eq!(adv.name, "adv1");
    assert!(!adv.rescue);
    assert!(r.vehicles[1].distance > 15.0, "{}", r.vehicles[1].distance);
    // Its distance is not part of the rescue team's total.
    assert!((r.distance - r.vehicles[0].distance).abs() < 1e-9);
    // Without `full`, only rescue vehicles are recorded.
    let short = run_mission(&sc, &Policy::Baseline, 11).unwrap();
    assert_eq!(short.trajectories.len(), 1);
    assert_eq!(short.rescued, r.rescued);
}

#[test]
fn cbf_filter_in_the_loop_runs_and_keeps_vehicles_moving() {
    let mut sc = small(2, 0, 10.0);
    sc.cbf = true;
    let r = run_mission(&sc, &Policy::Baseline, 2).unwrap();
    assert!(r.vehicles.iter().all(|v| v.distance > 2.0), "{:?}", r.vehicles);
    let plain = run_mission(&small(2, 0, 10.0), &Policy::Baseline, 2).unwrap();
    // Same swimmers, different control path.
    assert_eq!(r.swimmers, plain.swimmers);
}

#[test]
fn issue_17_a_broken_behavior_template_keeps_its_type_and_location() {
    let mut sc = small(1, 0, 5.0);
    // A block that never closes: the parser's error, not a string, reaches the caller.
    sc.rescue_bhv.push_str("\nBehavior = BHV_Waypoint\n{\n  pwt = 100\n");
    let e = run_mission(&sc, &Policy::Baseline, 1).unwrap_err();
    match &e {
        missions::runner::RunError::BehaviorFile(pe) => {
            assert!(!pe.diagnostics().is_empty(), "{pe}");
            assert!(pe.to_string().starts_with("rescue.bhv:"), "{pe}");
        }
        other => panic!("expected a typed behavior-file error, got {other:?}"),
    }
    assert!(e.to_string().starts_with("behaviors: rescue.bhv:"), "{e}");
}
