//! uSimMarineV22 pieces the golden trace does not exercise: thrust maps, turn-speed map,
//! acceleration limit, rudder slew, drift, reverse and differential thrust, pose parsing,
//! ScalarPID details. Expected values are computed by hand from sim.md §2–§3.

use missions::pid::{PidGains, ScalarPid};
use missions::sim::{snap_to_step, PoseUpdate};
use missions::{Actuation, SimConfig, StartPose, ThrustMap, TurnSpeedMap, VehicleSim};

#[test]
fn thrust_map_interpolation_saturation_and_reflect() {
    let mut m = ThrustMap::default();
    assert_eq!(m.speed(30.0), 1.5, "factor 20");
    assert_eq!(m.speed(-30.0), 0.0, "no negative map, no reflect");
    assert_eq!(m.speed(0.0), 0.0);
    m.parse_spec("20:1, 50:2.5, 80:4").unwrap();
    assert!(!m.using_thrust_factor());
    assert_eq!(m.speed(10.0), 0.5, "from (0,0) to (20,1)");
    assert_eq!(m.speed(35.0), 1.75);
    assert_eq!(m.speed(90.0), 4.0, "flat after the last pair");
    assert_eq!(m.speed(150.0), 4.0, "saturates at 100");
    assert_eq!(m.speed(-50.0), 0.0);
    m.set_reflect(true);
    assert_eq!(m.speed(-35.0), -1.75);
    m.parse_spec("-100:-2, -50:-1").unwrap();
    assert_eq!(m.speed(-75.0), -1.5, "negative pairs override reflect");
    assert_eq!(m.speed(-25.0), -0.5);
    assert!(m.add_pair(60.0, 1.0).is_err(), "non-ascending rejected");
    assert!(m.add_pair(120.0, 5.0).is_err());
    assert!(m.add_pair(10.0, -1.0).is_err());
    assert!(m.parse_spec("10;2").is_err());
}

#[test]
fn turn_speed_map_rules() {
    let mut t = TurnSpeedMap::default();
    assert!(t.set_full_speed(5.0));
    assert!(t.set_full_rate(99.0));
    assert!((t.turn_rate(0.03) - 99.0 * 0.03 / 5.0).abs() < 1e-15);
    assert_eq!(t.turn_rate(7.0), 99.0);
    assert_eq!(t.turn_rate(0.0), 0.0);
    assert!(!t.set_full_rate(0.0), "a zero rate is rejected: the previous 99 stays");
    assert_eq!(t.turn_rate(7.0), 99.0);
    assert!(t.set_null_speed(1.0));
    assert!(t.set_null_rate(10.0));
    assert_eq!(t.turn_rate(0.5), 10.0);
    assert!((t.turn_rate(3.0) - (10.0 + 0.5 * 89.0)).abs() < 1e-12);
}

fn sim(cfg: SimConfig) -> VehicleSim {
    VehicleSim::new(cfg)
}

#[test]
fn acceleration_limit_and_averaged_speed() {
    let mut cfg = SimConfig::mission(StartPose::default());
    cfg.max_acceleration = 0.5;
    let mut v = sim(cfg);
    // Target 2 m/s (thrust 40), limited to 0 + 0.5·0.1 = 0.05; stored speed (0.05+0)/2.
    let st = v.step(0.1, Actuation { thrust: 40.0, rudder: 0.0, elevator: 0.0 });
    assert!((st.speed - 0.025).abs() < 1e-15);
    assert!((st.y - 0.0025).abs() < 1e-15, "north at heading 0");
    assert_eq!(st.heading, 0.0);
}

#[test]
fn rudder_change_is_capped_at_100_per_command_and_slew_limited() {
    let mut v = sim(SimConfig::mission(StartPose::default()));
    v.set_rudder(-100.0, 0.1);
    assert_eq!(v.rudder(), -100.0);
    v.set_rudder(100.0, 0.2);
    assert_eq!(v.rudder(), 0.0, "-100 → +100 takes two commands");
    v.set_rudder(100.0, 0.3);
    assert_eq!(v.rudder(), 100.0);
    let mut cfg = SimConfig::mission(StartPose::default());
    cfg.max_rudder_degs_per_sec = 50.0;
    let mut v = sim(cfg);
    v.set_rudder(100.0, 0.5);
    assert_eq!(v.rudder(), 25.0, "50 deg/s × 0.5 s");
    v.set_rudder(-100.0, 0.6);
    assert_eq!(v.rudder(), 20.0);
}

#[test]
fn turning_is_proportional_to_thrust_and_drift_moves_the_vehicle() {
    let start = StartPose { speed: 1.0, ..StartPose::default() };
    let mut cfg = SimConfig::mission(start);
    cfg.max_deceleration = 0.0;
    let mut v = sim(cfg.clone());
    // Thrust 20 → target 1 m/s × (1 − 0.5·0.5) = 0.75 with rudder 50.
    // Turn rate 99·0.75/5 = 14.85; Δh = 50·0.1485·0.1·(20/50) = 0.297°.
    let st = *v.step(0.1, Actuation { thrust: 20.0, rudder: 50.0, elevator: 0.0 });
    assert!((st.heading - 0.297).abs() < 1e-12, "{}", st.heading);
    assert!((st.speed - 0.875).abs() < 1e-12);
    cfg.drift_x = 1.0;
    let mut v = sim(cfg);
    let st = v.step(1.0, Actuation::default());
    // Thrust 0: target 0, no decel limit → stored 0.5; x = drift 1 m, y = 0.5 m.
    assert!((st.x - 1.0).abs() < 1e-12 && (st.y - 0.5).abs() < 1e-12);
    assert!((st.speed_og - (1.0f64).hypot(0.5)).abs() < 1e-12);
}

#[test]
fn reverse_and_differential_modes() {
    let mut cfg = SimConfig::mission(StartPose::default());
    cfg.thrust_mode_reverse = true;
    cfg.thrust_map.set_reflect(true);
    let mut v = sim(cfg);
    let st = *v.step(1.0, Actuation { thrust: 20.0, rudder: 0.0, elevator: 0.0 });
    // Reverse: thrust −20 → −1 m/s (reflected), decel-limited to −0.5; heading reported
    // +180; stored speed (−0.5 + 0)/2. The circular mean of the old (0) and the flipped new
    // (180) heading is 90°, so this first step moves sideways (original's arithmetic).
    assert_eq!(st.heading, 180.0);
    assert!((st.speed + 0.25).abs() < 1e-12, "{}", st.speed);
    assert!((st.x + 0.25).abs() < 1e-12 && st.y.abs() < 1e-9, "({}, {})", st.x, st.y);
    let mut cfg = SimConfig::mission(StartPose { speed: 0.0, ..StartPose::default() });
    cfg.thrust_mode_differential = true;
    let mut v = sim(cfg);
    v.set_thrust_lr(60.0, 20.0);
    v.propagate(1.0);
    // Heading rate 36·(60−20)/200 = 7.2 deg/s, independent of turn rate and speed.
    assert!((v.state().heading - 7.2).abs() < 1e-12);
}

#[test]
fn pose_parsing_and_snapping() {
    let p = PoseUpdate::parse("x=20, y=-35, speed=2.2, heading=180, depth=20").unwrap();
    assert_eq!(
        (p.x, p.y, p.speed, p.heading, p.depth),
        (Some(20.0), Some(-35.0), Some(2.2), Some(180.0), Some(20.0))
    );
    let s = StartPose::parse("5,10,180,2.0,0").unwrap();
    assert_eq!((s.x, s.y, s.heading, s.speed), (5.0, 10.0, 180.0, 2.0));
    let s = StartPose::parse("x=13.0,y=-20.0,heading=181.0").unwrap();
    assert_eq!((s.x, s.y, s.heading), (13.0, -20.0, 181.0));
    assert!(PoseUpdate::parse("x=1,q=2").is_err());
    assert!(PoseUpdate::parse("x=abc").is_err());
    assert!(PoseUpdate::parse("1,2,3,4,5,6").is_err());
    assert_eq!(snap_to_step(1.234, 0.01), 1.23);
    assert_eq!(snap_to_step(0.016, 0.01), 0.02);
    assert_eq!(snap_to_step(-0.016, 0.01), -0.02);
    // 0.015 / 0.01 rounds to exactly 1.5 in binary, so it snaps up (as in C).
    assert_eq!(snap_to_step(0.015, 0.01), 0.02);
}

#[test]
fn scalar_pid_details() {
    let g = PidGains { kp: 1.0, kd: 1.0, ki: 1.0, integral_limit: 0.5 };
    let mut p = ScalarPid::new(g, 10.0);
    // First call: no derivative, dt 0 → no integral.
    assert_eq!(p.run(2.0, 1.0), Some(2.0));
    // dt = 1: D = (3−2)/1 = 1; I = 1·3·1 = 3 → clamped 0.5; out = 3 + 1 + 0.5.
    assert_eq!(p.run(3.0, 2.0), Some(4.5));
    // dt = 0: previous output.
    assert_eq!(p.run(100.0, 2.0), Some(4.5));
    // dt < 0: failure.
    assert_eq!(p.run(1.0, 1.5), None);
    // Output clamp ±10 and the max_sat flag.
    assert_eq!(p.run(50.0, 3.0), Some(10.0));
    assert!(p.max_sat());
    // Derivative = mean of the last ≤ 9 differences.
    let mut q = ScalarPid::new(PidGains { kp: 0.0, kd: 1.0, ki: 0.0, integral_limit: 0.0 }, 1e9);
    q.run(0.0, 0.0);
    for k in 1..=12 {
        q.run(f64::from(k * k), f64::from(k));
    }
    // Differences k² − (k−1)² = 2k − 1 for k = 4..12 → mean of 7..23 step 2 = 15.
    assert_eq!(q.run(144.0, 12.0), Some(15.0), "dt = 0 returns the previous output");
}
