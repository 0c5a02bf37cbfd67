//! Hand-solved cases of the pCBF quadratic program (mmocic.md §14.3).
//!
//! Unless a test says otherwise the configuration is the "unit" one: γ = 1 m, R = 10 m, δ = 1,
//! gains 1 (thrust = v in m/s, rudder = ω in rad/s), flip_rudder = false (ω = +rudder),
//! box thrust ∈ [0, 100], rudder ∈ [−100, 100], and the other vehicles assumed not to move
//! (ignore_adversarial_agents = true, so w_j = 0) unless the worst case is the point.
//!
//! Ego at the origin heading east (compass 90°) ⇒ θ = 0, e = (1, 0), n = (0, 1), look-ahead
//! point p_i = (γ, 0) = (1, 0). A row is a_jᵀu ≥ b_j with a_j = (c·e, γ c·n), c = 2(p_i − p_j),
//! b_j = −δ h_j + w_j, h_j = ‖p_i − p_j‖² − R².

use mission_files::config::extract;
use mission_files::moos::MoosFile;
use missions::cbf::{
    CbfConfig, CbfError, CbfFilter, ChannelBox, ControlConstraints, ControlInput, EgoState,
    FilterStatus, OtherVehicle,
};

fn unit_cfg() -> CbfConfig {
    CbfConfig {
        safety_radius: 10.0,
        delta: 1.0,
        gamma: 1.0,
        flip_rudder: false,
        ignore_adversarial_agents: true,
        control_constraints: ControlConstraints {
            thrust: ChannelBox { name: "DESIRED_THRUST".into(), min: 0.0, max: 100.0, gain: 1.0 },
            rudder: ChannelBox {
                name: "DESIRED_RUDDER".into(),
                min: -100.0,
                max: 100.0,
                gain: 1.0,
            },
            order: [missions::cbf::Channel::Rudder, missions::cbf::Channel::Thrust],
        },
        ..CbfConfig::default()
    }
}

const EGO: EgoState = EgoState { x: 0.0, y: 0.0, heading: 90.0 };

/// Other vehicle at (13, 0) heading west: θ_j = π, look-ahead p_j = (12, 0).
/// d = p_i − p_j = (−11, 0), h = 121 − 100 = 21, c = (−22, 0).
/// Row: a = (c·e, γ c·n) = (−22, 0), b = −21  ⇒  −22 v ≥ −21  ⇔  v ≤ 21/22.
fn ahead() -> OtherVehicle {
    OtherVehicle::new(13.0, 0.0, 270.0)
}

/// Other vehicle at (1, 11) heading north: θ_j = π/2, look-ahead p_j = (1, 12).
/// d = (0, −12), h = 144 − 100 = 44, c = (0, −24).
/// Row: a = (0, γ·(−24)) = (0, −24), b = −44  ⇒  −24 ω ≥ −44  ⇔  ω ≤ 11/6.
fn to_port() -> OtherVehicle {
    OtherVehicle::new(1.0, 11.0, 0.0)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn speed_row_binds() {
    // min (v − 2)² + (ω − 0.5)² s.t. v ≤ 21/22: the row only bounds v, so v* = 21/22, ω* = 0.5.
    let mut f = CbfFilter::new(unit_cfg()).expect("valid");
    let out = f.filter(&EGO, ControlInput { thrust: 2.0, rudder: 0.5 }, &[ahead()]).expect("ok");
    assert_eq!(out.status, FilterStatus::Filtered { active: 1 });
    assert!(close(out.control.thrust, 21.0 / 22.0, 1e-6), "{out:?}");
    assert!(close(out.control.rudder, 0.5, 1e-6), "{out:?}");
    assert!(close(out.min_barrier, 21.0, 1e-9));
}

#[test]
fn turn_row_binds() {
    // min (v − 1)² + (ω − 3)² s.t. ω ≤ 11/6 ⇒ (1, 11/6).
    let mut f = CbfFilter::new(unit_cfg()).expect("valid");
    let out = f.filter(&EGO, ControlInput { thrust: 1.0, rudder: 3.0 }, &[to_port()]).expect("ok");
    assert_eq!(out.status, FilterStatus::Filtered { active: 1 });
    assert!(close(out.control.thrust, 1.0, 1e-6), "{out:?}");
    assert!(close(out.control.rudder, 11.0 / 6.0, 1e-6), "{out:?}");
}

#[test]
fn two_rows_corner() {
    // Both rows: v ≤ 21/22 and ω ≤ 11/6; nominal (2, 3) violates both; the rows are
    // orthogonal, so the projection is the corner (21/22, 11/6) with both active.
    let mut f = CbfFilter::new(unit_cfg()).expect("valid");
    let out = f
        .filter(&EGO, ControlInput { thrust: 2.0, rudder: 3.0 }, &[ahead(), to_port()])
        .expect("ok");
    assert_eq!(out.status, FilterStatus::Filtered { active: 2 });
    assert!(close(out.control.thrust, 21.0 / 22.0, 1e-6), "{out:?}");
    assert!(close(out.control.rudder, 11.0 / 6.0, 1e-6), "{out:?}");
}

#[test]
fn box_binds_with_a_row() {
    // v ≤ 21/22 from the row, ω ≤ 100 from the box; nominal (2, 150) ⇒ (21/22, 100).
    let mut f = CbfFilter::new(unit_cfg()).expect("valid");
    let out = f.filter(&EGO, ControlInput { thrust: 2.0, rudder: 150.0 }, &[ahead()]).expect("ok");
    assert_eq!(out.status, FilterStatus::Filtered { active: 1 });
    assert!(close(out.control.thrust, 21.0 / 22.0, 1e-6), "{out:?}");
    assert!(close(out.control.rudder, 100.0, 1e-5), "{out:?}");
}

#[test]
fn worst_case_term() {
    // Worst case on, v̄ = 0.5, ω̄ = 1 (γ = 1). For `ahead()`: e_j = (−1, 0), n_j = (0, −1),
    // c = (−22, 0): c·e_j = 22 > 0, c·n_j = 0 ⇒ w = 0.5·22 + 1·1·0 = 11 (j heads straight at us).
    // b = −21 + 11 = −10 ⇒ v ≤ 10/22.
    let cfg = CbfConfig {
        ignore_adversarial_agents: false,
        max_adversary_speed: 0.5,
        max_adversary_yaw_rate: 1.0,
        ..unit_cfg()
    };
    let mut f = CbfFilter::new(cfg.clone()).expect("valid");
    let out = f.filter(&EGO, ControlInput { thrust: 2.0, rudder: 0.0 }, &[ahead()]).expect("ok");
    assert!(close(out.control.thrust, 10.0 / 22.0, 1e-6), "{out:?}");
    assert!(close(out.control.rudder, 0.0, 1e-6), "{out:?}");

    // Same place, j heading north (θ_j = π/2) at (12, −1): look-ahead (12, 0) as before,
    // e_j = (0, 1), n_j = (−1, 0): c·e_j = 0 ⇒ no speed term; |c·n_j| = 22 ⇒ w = 1·1·22 = 22
    // (it can swing its look-ahead point toward us at γω̄ = 1 m/s). b = −21 + 22 = 1 ⇒
    // −22 v ≥ 1 ⇔ v ≤ −1/22 < 0: infeasible with thrust ≥ 0 ⇒ best effort v = 0,
    // remaining violation of the normalised row (−v ≥ 1/22) = 1/22.
    let mut f = CbfFilter::new(cfg).expect("valid");
    let out = f
        .filter(
            &EGO,
            ControlInput { thrust: 2.0, rudder: 0.3 },
            &[OtherVehicle::new(12.0, -1.0, 0.0)],
        )
        .expect("ok");
    match out.status {
        FilterStatus::BestEffort { max_violation } => {
            assert!(close(max_violation, 1.0 / 22.0, 1e-5), "{out:?}")
        }
        s => panic!("expected best effort, got {s:?}"),
    }
    assert!(close(out.control.thrust, 0.0, 1e-5), "{out:?}");
    // The row does not involve ω: the ε pull keeps the nominal 0.3.
    assert!(close(out.control.rudder, 0.3, 1e-4), "{out:?}");
}

#[test]
fn infeasible_falls_back_to_best_effort() {
    // Other at (7, 0) heading west: look-ahead (6, 0); d = (−5, 0), h = 25 − 100 = −75 (already
    // inside), c = (−10, 0), row −10 v ≥ 75 ⇔ v ≤ −7.5; the box says v ≥ 0 ⇒ infeasible.
    // Best effort: minimise (7.5 + v)² over v ∈ [0, 100] ⇒ v = 0, violation 7.5; ω = nominal.
    let mut f = CbfFilter::new(unit_cfg()).expect("valid");
    let out = f
        .filter(
            &EGO,
            ControlInput { thrust: 1.5, rudder: -0.7 },
            &[OtherVehicle::new(7.0, 0.0, 270.0)],
        )
        .expect("ok");
    match out.status {
        FilterStatus::BestEffort { max_violation } => {
            assert!(close(max_violation, 7.5, 1e-4), "{out:?}")
        }
        s => panic!("expected best effort, got {s:?}"),
    }
    assert!(close(out.control.thrust, 0.0, 1e-5), "{out:?}");
    assert!(close(out.control.rudder, -0.7, 1e-3), "{out:?}");
    assert!(close(out.min_barrier, -75.0, 1e-9));
}

#[test]
fn pass_through_is_exact() {
    // v = 0.3 satisfies v ≤ 21/22: returned bit for bit, no QP.
    let mut f = CbfFilter::new(unit_cfg()).expect("valid");
    let nominal = ControlInput { thrust: 0.3, rudder: 1.0 / 3.0 };
    let out = f.filter(&EGO, nominal, &[ahead(), to_port()]).expect("ok");
    assert_eq!(out.status, FilterStatus::PassThrough);
    assert_eq!(out.control.thrust.to_bits(), nominal.thrust.to_bits());
    assert_eq!(out.control.rudder.to_bits(), nominal.rudder.to_bits());
    // No other vehicle: always pass-through, even outside the box.
    let wild = ControlInput { thrust: -5.0, rudder: 250.0 };
    let out = f.filter(&EGO, wild, &[]).expect("ok");
    assert_eq!(out.status, FilterStatus::PassThrough);
    assert_eq!(out.control, wild);
    assert_eq!(out.min_barrier, f64::INFINITY);
}

#[test]
fn deployed_units_and_rudder_flip() {
    // Deployed configuration: γ = 3, R = 13, gains 50 (thrust) and 100 (rudder), flip_rudder.
    let f = CbfFilter::new(CbfConfig::default()).expect("valid");
    let (v, w) = f.velocities(ControlInput { thrust: 100.0, rudder: 100.0 });
    assert_eq!(v, 2.0);
    // Positive rudder = starboard = clockwise = negative math yaw rate.
    assert_eq!(w, -1.0);
    // Look-ahead of a vehicle heading north at the origin: 3 m north.
    let (px, py) = f.lookahead(0.0, 0.0, 0.0);
    assert!(px.abs() < 1e-12 && close(py, 3.0, 1e-12));

    // Hand case in deployed units. Ego at origin heading east (p_i = (3, 0)), other at
    // (22, 0) heading west (p_j = (19, 0)), others assumed still:
    // d = (−16, 0), h = 256 − 169 = 87, c = (−32, 0), a = (−32/50, 0), b = −87
    // ⇒ −0.64 T ≥ −87 ⇔ T ≤ 135.9375: thrust 100 passes, the filter is silent.
    let mut f =
        CbfFilter::new(CbfConfig { ignore_adversarial_agents: true, ..CbfConfig::default() })
            .expect("valid");
    let ego = EgoState { x: 0.0, y: 0.0, heading: 90.0 };
    let o = OtherVehicle::new(22.0, 0.0, 270.0);
    let out = f.filter(&ego, ControlInput { thrust: 100.0, rudder: 0.0 }, &[o]).expect("ok");
    assert_eq!(out.status, FilterStatus::PassThrough);
    // Other at (17, 0) heading west: p_j = (14, 0), d = (−11, 0), h = 121 − 169 = −48 … inside;
    // take (19, 0): p_j = (16, 0), d = (−13, 0), h = 0, c = (−26, 0), a = (−0.52, 0), b = 0
    // ⇒ T ≤ 0: the optimum is T = 0 with the rudder kept.
    let o = OtherVehicle::new(19.0, 0.0, 270.0);
    let out = f.filter(&ego, ControlInput { thrust: 100.0, rudder: 40.0 }, &[o]).expect("ok");
    assert!(matches!(out.status, FilterStatus::Filtered { active: 1 }), "{out:?}");
    assert!(close(out.control.thrust, 0.0, 1e-5), "{out:?}");
    assert!(close(out.control.rudder, 40.0, 1e-5), "{out:?}");
}

#[test]
fn cached_solvers_give_fresh_results() {
    // The same problem, solved by a fresh filter and by one that solved other problems of the
    // same size before (cached clarabel solver + data update), gives bit-identical output.
    let problem = |f: &mut CbfFilter| {
        f.filter(&EGO, ControlInput { thrust: 2.0, rudder: 3.0 }, &[ahead(), to_port()])
            .expect("ok")
    };
    let mut fresh = CbfFilter::new(unit_cfg()).expect("valid");
    let a = problem(&mut fresh);
    let mut used = CbfFilter::new(unit_cfg()).expect("valid");
    for k in 0..5 {
        let e = EgoState { x: 0.3 * k as f64, y: -0.2 * k as f64, heading: 80.0 + 3.0 * k as f64 };
        let _ = used.filter(&e, ControlInput { thrust: 5.0, rudder: -2.0 }, &[ahead(), to_port()]);
    }
    let b = problem(&mut used);
    assert_eq!(a.control.thrust.to_bits(), b.control.thrust.to_bits());
    assert_eq!(a.control.rudder.to_bits(), b.control.rudder.to_bits());
    assert_eq!(a.status, b.status);
}

#[test]
fn bad_input_is_an_error() {
    let mut f = CbfFilter::new(unit_cfg()).expect("valid");
    let e = EgoState { x: f64::NAN, ..EGO };
    assert!(matches!(f.filter(&e, ControlInput::default(), &[]), Err(CbfError::NonFinite(_))));
    let o = OtherVehicle::new(1.0, f64::INFINITY, 0.0);
    assert!(matches!(f.filter(&EGO, ControlInput::default(), &[o]), Err(CbfError::NonFinite(_))));
}

#[test]
fn validation_names_the_field() {
    let bad = CbfConfig { gamma: 0.0, ..CbfConfig::default() };
    match CbfFilter::new(bad) {
        Err(CbfError::Config(e)) => assert_eq!(e.field, "gamma"),
        other => panic!("expected a config error, got {other:?}"),
    }
    let bad = CbfConfig { safety_radius: -1.0, ..CbfConfig::default() };
    assert_eq!(bad.validate().map_err(|e| e.field), Err("safety_radius"));

    for text in [
        "DESIRED_RUDDER=-100:100;100",
        "DESIRED_RUDDER=-100:100;0,DESIRED_THRUST=0:100;50",
        "DESIRED_RUDDER=100:-100;100,DESIRED_THRUST=0:100;50",
        "DESIRED_ELEVATOR=-1:1;1,DESIRED_THRUST=0:100;50",
        "DESIRED_RUDDER=-100:abc;100,DESIRED_THRUST=0:100;50",
    ] {
        let e = ControlConstraints::parse(text).expect_err(text);
        assert_eq!(e.field, "control_constraints", "{text}");
    }
    let cc = ControlConstraints::parse("DESIRED_RUDDER=-INF:INF;100,DESIRED_THRUST=:100;50")
        .expect("INF and empty bounds");
    assert_eq!(cc.rudder.min, f64::NEG_INFINITY);
    assert_eq!(cc.thrust.min, f64::NEG_INFINITY);
    assert_eq!(cc.thrust.max, 100.0);
}

#[test]
fn reads_the_deployed_block() {
    // The authors' block (shared/data moos-ivp-learn meta_vehicle.moos) gives the defaults.
    let rel = "moos-ivp-learn/missions/alpha_learn/meta_vehicle.moos";
    let text = mmocic_tests::read_data(rel);
    let f = MoosFile::parse(&text, &mmocic_tests::data_path(rel)).expect("parses");
    let block = f.process_config("pCBF").expect("pCBF block");
    let cfg = extract::<CbfConfig>(block).expect("valid block");
    assert!(cfg.warnings.is_empty(), "{:?}", cfg.warnings);
    assert_eq!(cfg.value, CbfConfig::default());
    assert_eq!(
        cfg.value.control_constraints.spec(),
        "DESIRED_RUDDER=-100.0:100.0;100.0,DESIRED_THRUST=0.0:100.0;50.0"
    );

    let f = MoosFile::parse(
        "ProcessConfig = pCBF\n{\n  gamma = -2\n  delta = x\n}\n",
        std::path::Path::new("m.moos"),
    )
    .expect("parses");
    let err = extract::<CbfConfig>(f.process_config("pCBF").expect("block")).expect_err("bad");
    let msg = err.to_string();
    assert!(msg.contains("delta"), "{msg}");
}
