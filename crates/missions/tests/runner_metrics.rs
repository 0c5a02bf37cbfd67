//! Mission metrics on hand-made trajectories: G, D_k (mmocic.md §9) and the averages.

use missions::fitness::Scoring;
use missions::runner::{MissionResult, Summary, TerminationCause, Trajectory};

fn traj(name: &str, rescue: bool, pts: &[(f64, f64)]) -> Trajectory {
    Trajectory {
        name: name.into(),
        rescue,
        points: pts.iter().enumerate().map(|(i, &(x, y))| (i as f64 * 0.25, x, y)).collect(),
    }
}

fn result(seed: u64, rescued: usize, t_all: Option<f64>, ce: u32, nm: u32) -> MissionResult {
    MissionResult {
        seed,
        swimmers: vec![(0.0, 0.0); 4],
        swimmer_rescued: vec![false; 4],
        swimmer_rescuer: vec![String::new(); 4],
        rescued,
        rescue_events: Vec::new(),
        time_to_rescue_all: t_all,
        duration: 300.0,
        cause: TerminationCause::TimeLimit,
        distance: 100.0 * seed as f64,
        close_encounters: ce,
        near_misses: nm,
        encounters: ce + nm,
        close_encounter_times: vec![150.0; ce as usize],
        near_miss_times: vec![150.0; nm as usize],
        continuous_close_encounters: 0,
        continuous_near_misses: 0,
        out_of_bounds: seed as usize % 2,
        min_separation: 2.0 * seed as f64,
        vehicles: Vec::new(),
        trajectories: Vec::new(),
    }
}

const NO_BONUS: Scoring = Scoring { time_bonus: false, max_time: 300.0 };

#[test]
fn team_and_difference_fitness() {
    let swimmers = vec![(0.0, 0.0), (20.0, 0.0), (40.0, 0.0), (60.0, 0.0)];
    // Every trajectory ends far away: the spec's fitness drops each vehicle's last sample.
    let far = (500.0, 500.0);
    let trajs = vec![
        // abe1 passes 4.9 m from swimmer 0 and exactly 5 m from swimmer 1 (strict: not found).
        traj("abe1", true, &[(0.0, 4.9), (20.0, 5.0), far]),
        // abe2 finds swimmer 0 too and swimmer 2.
        traj("abe2", true, &[(0.0, 1.0), (40.0, 3.0), far]),
        // A disruptive agent over swimmer 3 does not count.
        traj("adv1", false, &[(60.0, 0.0), far]),
    ];
    let mut r = result(1, 0, None, 0, 0);
    r.swimmers = swimmers.clone();
    r.trajectories = trajs.clone();
    let f = r.fitness(NO_BONUS, true);
    assert_eq!(f.team, 0.5);
    // Without abe1 swimmer 0 is still found by abe2: D_0 = 0; without abe2 swimmer 2 is
    // lost: D_1 = 0.25.
    assert_eq!(f.shaped, vec![0.0, 0.25]);
    assert_eq!(r.fitness(NO_BONUS, false).shaped, vec![0.5, 0.5]);
    // Only in the last sample: not counted.
    r.trajectories = vec![traj("abe1", true, &[far, (0.0, 0.0)])];
    assert_eq!(r.fitness(NO_BONUS, true).team, 0.0);
    r.swimmers.clear();
    assert_eq!(r.fitness(NO_BONUS, true).team, 0.0);
}

#[test]
fn summary_averages_and_time_to_rescue_all_over_the_complete_missions() {
    let rs = vec![
        result(1, 4, Some(100.0), 1, 0),
        result(2, 3, None, 2, 1),
        result(3, 4, Some(200.0), 0, 2),
    ];
    let s = Summary::of(&rs);
    assert_eq!(s.missions, 3);
    assert!((s.rescued - 11.0 / 3.0).abs() < 1e-12);
    assert_eq!(s.swimmers, 4.0);
    assert_eq!(s.time_to_rescue_all, Some(150.0));
    assert_eq!(s.distance, 200.0);
    assert_eq!(s.close_encounters, 1.0);
    assert_eq!(s.near_misses, 1.0);
    assert!((s.out_of_bounds - 2.0 / 3.0).abs() < 1e-12);
    assert_eq!(s.min_separation, 4.0);
    let none = Summary::of(&rs[1..2]);
    assert_eq!(none.time_to_rescue_all, None);
}
