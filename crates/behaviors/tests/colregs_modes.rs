//! BHV_AvdColregsV22 modes the golden traces do not reach, relevance grades and completion,
//! each derived by hand from the rules of behaviors.md §4.3-§4.5 (the numbers in the comments
//! are computed from the scenario geometry, not read back from the implementation).

mod colregs_support;

use behaviors::behavior::Behavior;
use behaviors::bhv::colregs::AvoidMode;
use behaviors::Pose;
use colregs_support::*;
use ivp_functions::IvPFunction;

/// Drive `d` with constant-velocity motion from `os0`/`cn0` up to `t_end` and return the
/// function of the last iteration and the poses at that time.
fn drive(
    d: &mut Driver,
    os0: (f64, f64, f64, f64),
    cn0: (f64, f64, f64, f64),
    t_end: f64,
) -> (Option<IvPFunction>, Pose, Pose) {
    let (mut os, mut cn) = (pose0(os0), pose0(cn0));
    let mut last = None;
    let steps = (t_end / 0.25).round() as usize;
    for i in 0..=steps {
        if i > 0 {
            os = advance(os, 0.25);
            cn = advance(cn, 0.25);
        }
        last = d.step(i as f64 * 0.25, os, cn);
    }
    (last, os, cn)
}

fn with(params: &[(&'static str, &'static str)], extra: &[(&'static str, &'static str)]) -> Driver {
    let mut p: Vec<(&str, &str)> = params.to_vec();
    p.extend_from_slice(extra);
    Driver::new(&p)
}

#[test]
fn being_overtaken_is_standon_ot_with_a_keep_course_and_speed_objective() {
    // Ownship slow (0.5) ahead, the contact fast (1.5) from astern, 1 m to starboard:
    // β ≈ 176° (stern sector), the contact passes ownship, current CPA 1 ≤ 13, R ≈ 15.
    let os0 = (0.0, 0.0, 0.0, 0.5);
    let cn0 = (1.0, -15.0, 0.0, 1.5);
    let mut d = with(&mission_params(false, true), &[]);
    let (f, os, cn) = drive(&mut d, os0, cn0, 0.0);
    assert_eq!(d.bhv.full_mode(), "standon_ot#[starboard]");
    assert_eq!(d.bhv.avoid_mode_ix(), 0, "standon_ot has no status index");
    let r = (os.x - cn.x).hypot(os.y - cn.y);
    assert!((d.bhv.relevance() - (20.0 - r) / 10.0).abs() < 1e-12);
    // Stand-on: keep the remembered heading 0 and speed 0.5 (ZAIC_HDG × ZAIC_SPD peak).
    let f = match f {
        Some(f) => f,
        None => panic!("no stand-on function"),
    };
    assert!((f.pwt() - 350.0 * (20.0 - r) / 10.0).abs() < 1e-9);
    assert_eq!(argmax_tied(&f, 1e-9), (0, 5, argmax(&f).2));
    // 1 s later (R ≈ 14) still stand-on, and the objective keeps the remembered course and
    // speed although ownship now reports another one (the reference is taken at entry).
    let mut d = with(&mission_params(false, true), &[]);
    let _ = drive(&mut d, os0, cn0, 0.75);
    let os = Pose { x: 0.0, y: 0.5, heading: 30.0, speed: 1.0 };
    let cn = Pose { x: 1.0, y: -13.5, heading: 0.0, speed: 1.5 };
    let f = d.step(1.0, os, cn);
    assert_eq!(d.bhv.avoid_mode(), AvoidMode::StandOnOt);
    let f = match f {
        Some(f) => f,
        None => panic!("no stand-on function at t=1"),
    };
    let (c, s, _) = argmax_tied(&f, 1e-9);
    assert_eq!((c, s), (0, 5));
    // Closer than max_util (13) with the current CPA (1) inside min_util (10): in extremis,
    // which uses the CPA function (its maximum is not the stand-on reference).
    let (f, _, _) = drive(&mut d, (0.0, 0.5, 0.0, 0.5), (1.0, -13.5, 0.0, 1.5), 1.5);
    assert_eq!(d.bhv.full_mode(), "standon_ot#[inextremis]");
    assert!(f.is_some());
    // headon_only turns it into cpa.
    let mut d = with(&mission_params(true, true), &[]);
    let _ = drive(&mut d, os0, cn0, 0.0);
    assert_eq!(d.bhv.full_mode(), "cpa#[none]");
    assert_eq!(d.bhv.avoid_mode_ix(), 50);
}

#[test]
fn overtaking_a_contact_on_the_port_bow_passes_it_to_starboard() {
    // Mirror of the golden overtaking trace (contact at x = -1 instead of +1): ownship 1.5
    // behind a 0.6 contact; α ≈ 176° (ownship in the contact's stern sector), ownship passes,
    // the contact is on ownship's port side, so ownship aims to pass it to starboard.
    let mut d = with(&mission_params(false, true), &[]);
    let (f, _, _) = drive(&mut d, (0.0, 0.0, 0.0, 1.5), (-1.0, 19.0, 0.0, 0.6), 0.5);
    assert_eq!(d.bhv.full_mode(), "overtaking#[starboard]");
    assert_eq!(d.bhv.avoid_mode_ix(), 47);
    assert!(f.is_some());
    // The golden's side: contact on the starboard bow -> port.
    let mut d = with(&mission_params(false, true), &[]);
    let _ = drive(&mut d, (0.0, 0.0, 0.0, 1.5), (1.0, 19.0, 0.0, 0.6), 0.5);
    assert_eq!(d.bhv.full_mode(), "overtaking#[port]");
    assert_eq!(d.bhv.avoid_mode_ix(), 43);
}

#[test]
fn giveway_bow_when_already_crossing_well_ahead() {
    // Ownship heading 90 at 1.2, a contact heading 0 at 0.3 to the south-east: α ≥ 247.5 and
    // β ≤ 112.5 (give-way), ownship on course to cross its bow; acceptable distance
    // (2·13 + 10)/3 = 12.
    // * 15 m east, 10 m south: ownship reaches the track line after 12.5 s, the contact is
    //   then 6.25 m short of ownship's track (bow-crossing distance 6.25 < 12) and the turn
    //   gap (radius 0: r_γ = 15) is not below 12: stern.
    // * 8 m east: r_γ = 8 < 12, ownship cannot cut behind: bow.
    let mut d = with(&mission_params(false, true), &[]);
    let _ = drive(&mut d, (0.0, 0.0, 90.0, 1.2), (15.0, -10.0, 0.0, 0.3), 0.0);
    assert_eq!(d.bhv.full_mode(), "giveway#[stern]");
    assert_eq!(d.bhv.avoid_mode_ix(), 20);
    let mut d = with(&mission_params(false, true), &[]);
    let _ = drive(&mut d, (0.0, 0.0, 90.0, 1.2), (8.0, -10.0, 0.0, 0.3), 0.0);
    assert_eq!(d.bhv.full_mode(), "giveway#[bow]");
    assert_eq!(d.bhv.avoid_mode_ix(), 22);
}

#[test]
fn relevance_grades() {
    // Head-on at R = 15 exactly (outer 20, inner 10): d = 0.5.
    for (grade, rel) in [("linear", 0.5), ("quadratic", 0.25), ("quasi", 0.5f64.powf(1.5))] {
        let mut d = with(&mission_params(true, true), &[("pwt_grade", grade)]);
        let (f, _, _) = drive(&mut d, (0.0, 0.0, 0.0, 1.2), (0.0, 15.0, 180.0, 1.2), 0.0);
        assert_eq!(d.bhv.full_mode(), "headon#[none]", "{grade}");
        assert!((d.bhv.relevance() - rel).abs() < 1e-12, "{grade}: {}", d.bhv.relevance());
        let f = match f {
            Some(f) => f,
            None => panic!("{grade}: no function"),
        };
        assert!((f.pwt() - 350.0 * rel).abs() < 1e-9, "{grade}: pwt {}", f.pwt());
    }
    // Inside inner: 1; at/after outer: 0 and no function (but the mode is kept).
    let mut d = with(&mission_params(true, true), &[]);
    let (f, _, _) = drive(&mut d, (0.0, 0.0, 0.0, 1.2), (0.0, 9.0, 180.0, 1.2), 0.0);
    assert_eq!(d.bhv.relevance(), 1.0);
    assert!(f.is_some_and(|f| f.pwt() == 350.0));
    let mut d = with(&mission_params(true, true), &[]);
    let (f, _, _) = drive(&mut d, (0.0, 0.0, 0.0, 1.2), (0.0, 20.0, 180.0, 1.2), 0.0);
    assert_eq!(d.bhv.full_mode(), "headon#[none]");
    assert_eq!(d.bhv.relevance(), 0.0);
    assert!(f.is_none());
}

#[test]
fn completes_at_one_point_one_times_completed_dist() {
    // completed_dist 30: running at 32.99 m, complete at 33 m (≥ 1.1 × 30), then no function
    // and the "complete" status.
    let mut d = with(&mission_params(true, true), &[]);
    let os = Pose { x: 0.0, y: 0.0, heading: 0.0, speed: 1.2 };
    let cn = |r: f64| Pose { x: 0.0, y: -r, heading: 180.0, speed: 1.2 };
    assert!(d.step(0.0, os, cn(32.99)).is_none());
    assert!(!d.bhv.core().is_completed());
    assert!(d.step(0.25, os, cn(33.0)).is_none());
    assert!(d.bhv.core().is_completed());
    assert!(d.step(0.5, os, cn(5.0)).is_none(), "a completed behavior stays quiet");
    assert_eq!(d.bhv.avoid_mode(), AvoidMode::Complete);
    assert_eq!(d.bhv.avoid_mode_ix(), 3);
}

#[test]
fn a_crossing_is_cpa_only_with_headon_only_and_giveway_without() {
    // The golden crossing geometry at t = 7 (R = 19.23).
    let os0 = (0.0, 0.0, 90.0, 1.2);
    let cn0 = (22.0, -22.0, 0.0, 1.2);
    let mut d = with(&mission_params(false, true), &[]);
    let _ = drive(&mut d, os0, cn0, 7.0);
    assert_eq!(d.bhv.full_mode(), "giveway#[stern]");
    let mut d = with(&mission_params(true, true), &[]);
    let _ = drive(&mut d, os0, cn0, 7.0);
    assert_eq!(d.bhv.full_mode(), "cpa#[none]");
    // Beyond the outer distance: none (the crossing rules reset), no function.
    let mut d = with(&mission_params(false, true), &[]);
    let (f, _, _) = drive(&mut d, os0, cn0, 0.0);
    assert_eq!(d.bhv.full_mode(), "none#[none]");
    assert!(f.is_none());
}
