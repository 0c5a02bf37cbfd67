//! The `dynamic` rollout model: the mission's vehicle dynamics steered by the network.

use behaviors::Network;
use trainer::{DynamicRollouts, KinematicRollouts, Pose, RolloutSpec, Rollouts, Trajectories};

/// A network [8, 1, 2] whose outputs ignore the sensor: speed `tanh(bs)` m/s and heading
/// change `180 tanh(bh)` degrees.
fn constant(bs: f64, bh: f64) -> Network {
    let mut w = vec![0.0; 8];
    w.push(0.0); // hidden bias
    w.extend([0.0, bs, 0.0, bh]); // output nodes: weight of the hidden node, bias
    Network::from_genome(&[8, 1, 2], &w).unwrap()
}

fn run(model: &dyn Rollouts, net: Network, swimmers: &[(f64, f64)], t: f64) -> Trajectories {
    let nets = [net];
    let poses = [Pose { x: 0.0, y: 0.0, heading: 0.0 }];
    let spec = RolloutSpec {
        networks: &nets,
        poses: &poses,
        swimmers,
        seed: 1,
        max_time: t,
        colregs: false,
        observation_radius: 100.0,
        sense_vehicles: false,
    };
    model.rollout(&spec).unwrap()
}

fn heading_of(a: &trainer::Sample, b: &trainer::Sample) -> f64 {
    (b.x - a.x).atan2(b.y - a.y).to_degrees().rem_euclid(360.0)
}

#[test]
fn straight_ahead_at_one_metre_per_second_reaches_a_swimmer() {
    // atanh(0.99) ~ 2.6467: 0.99 m/s (the helm grid makes it 1.0), no turn.
    let tr = run(&DynamicRollouts::default(), constant(2.6467, 0.0), &[(0.0, 40.0)], 120.0);
    let path = &tr.vehicles[0];
    // 4 Hz samples from t = 0; the mission ends one sample after the swimmer is within 5 m.
    assert!((path[1].t - 0.25).abs() < 1e-9);
    let capture = &path[path.len() - 2];
    assert!(capture.y > 35.0 && capture.y < 35.5, "captured at the radius: {capture:?}");
    let end = path.last().unwrap();
    assert!((end.t - capture.t - 0.25).abs() < 1e-9, "one more sample: {end:?}");
    assert!(end.x.abs() < 1e-6);
    // The vehicle accelerates as the simulator does: it needs more than 35 s for 35 m.
    assert!(end.t > 36.0 && end.t < 50.0, "arrival time {}", end.t);
}

#[test]
fn a_constant_turn_command_turns_at_the_vehicle_rate_not_instantly() {
    // Heading change +90 deg every decision at ~1 m/s.
    let net = constant(2.6467, 0.5493); // tanh = 0.5 -> 90 deg
    let far = [(1000.0, 1000.0)];
    let dynamic = run(&DynamicRollouts::default(), net.clone(), &far, 60.0);
    let kinematic = run(&KinematicRollouts::default(), net, &far, 60.0);
    let p = &dynamic.vehicles[0];
    // Over 10 s in steady motion the course changes by far less than the 3600 deg the
    // commands would give with instant turns, but it does turn.
    let (a, b) = (&p[160], &p[161]);
    let (c, d) = (&p[200], &p[201]);
    let turned = (heading_of(c, d) - heading_of(a, b)).rem_euclid(360.0);
    assert!(turned > 20.0 && turned < 200.0, "turned {turned} deg in 10 s");
    // The kinematic model spins on the spot-ish: it stays within a few metres.
    let k = kinematic.vehicles[0].last().unwrap();
    assert!(k.x.hypot(k.y) < 2.0, "kinematic end {k:?}");
}

#[test]
fn rollouts_are_deterministic() {
    let net = constant(1.0, 0.3);
    let sw = [(10.0, 30.0), (-20.0, 15.0)];
    let a = run(&DynamicRollouts::default(), net.clone(), &sw, 100.0);
    let b = run(&DynamicRollouts::default(), net, &sw, 100.0);
    assert_eq!(a, b);
}

#[test]
fn the_follow_com_baseline_steers_to_the_swimmers() {
    // One swimmer 40 m east: FollowCOM turns towards it and reaches it.
    let model = DynamicRollouts { baseline: true, ..DynamicRollouts::default() };
    let poses = [Pose { x: 0.0, y: 0.0, heading: 0.0 }];
    let swimmers = [(40.0, 0.0)];
    let spec = RolloutSpec {
        networks: &[],
        poses: &poses,
        swimmers: &swimmers,
        seed: 1,
        max_time: 200.0,
        colregs: false,
        observation_radius: 100.0,
        sense_vehicles: true,
    };
    let tr = model.rollout(&spec).unwrap();
    let end = tr.vehicles[0].last().unwrap();
    assert!((end.x - 40.0).hypot(end.y) < 5.0, "ended at {end:?}");
    assert!(end.t < 200.0);
    // Without the baseline flag the same spec lacks networks.
    assert!(DynamicRollouts::default().rollout(&spec).is_err());
}

/// Issue 14: the simplified models ended on the sample that captured the last swimmer, and the
/// fitness drops each vehicle's last sample (mmocic.md §9 step 2), so a team that rescued
/// everyone scored (N-1)/N and never got the time bonus (the ablation pre-training's best team
/// sat at exactly 0.95 = 19/20 for 60 generations).
#[test]
fn issue_14_a_team_that_rescues_everyone_scores_every_swimmer_and_the_time_bonus() {
    let swimmers = [(0.0, 40.0), (0.0, 20.0)];
    let scoring = trainer::Scoring { time_bonus: true, max_time: 120.0 };
    for model in [&DynamicRollouts::default() as &dyn Rollouts, &KinematicRollouts::default()] {
        let tr = run(model, constant(2.6467, 0.0), &swimmers, 120.0);
        let t_end = tr.vehicles[0].last().unwrap().t;
        assert!(t_end < 60.0, "ended after the last capture: {t_end}");
        let f = trainer::rollout_fitness(&tr, &swimmers, scoring, true);
        assert!(f.team > 1.0 && f.team < 2.0, "G = 1 + bonus, got {}", f.team);
        let bonus = f.team - 1.0;
        assert!((bonus - (120.0 - (t_end - 0.25)) / 120.0).abs() < 0.01, "bonus {bonus}");
        assert_eq!(f.shaped.len(), 1);
        assert!(f.shaped[0] > 1.0, "D of the only vehicle is its G: {:?}", f.shaped);
    }
}

#[test]
fn issue_17_rollout_errors_are_typed() {
    let nets = [constant(1.0, 0.0)];
    let poses = [Pose { x: 0.0, y: 0.0, heading: 0.0 }, Pose { x: 5.0, y: 0.0, heading: 0.0 }];
    let spec = RolloutSpec {
        networks: &nets,
        poses: &poses,
        swimmers: &[(0.0, 40.0)],
        seed: 1,
        max_time: 10.0,
        colregs: false,
        observation_radius: 100.0,
        sense_vehicles: false,
    };
    for model in [&DynamicRollouts::default() as &dyn Rollouts, &KinematicRollouts::default()] {
        let e = model.rollout(&spec).unwrap_err();
        assert!(
            matches!(
                e,
                trainer::RolloutError::Networks { networks: 1, vehicles: 2, what: "poses" }
            ),
            "{e:?}"
        );
        assert_eq!(e.to_string(), "rollout failed: 1 networks for 2 poses");
    }
}
