//! The receiving ledger and the pMarinePIDV22 app wrapper.

use missions::{ContactLedger, Geodesy, LedgerError, MarinePidApp, MarinePidPost, PidConfig};

#[test]
fn ledger_acceptance_completion_and_extrapolation() {
    let mut l: ContactLedger = ContactLedger::completing(Geodesy::mission());
    let n = l
        .process_report("NAME=ben,X=10,Y=0,SPD=1,HDG=0,TYPE=UUV,DEP=3,TIME=100", 100.2, "")
        .unwrap();
    assert_eq!(n.as_deref(), Some("ben"));
    let e = l.get("ben").unwrap();
    assert_eq!(e.record.vtype, "auv");
    assert_eq!(e.record.length, Some(3.0));
    assert_eq!(e.record.cog, Some(0.0));
    assert!(!e.cog_derived);
    assert_eq!(e.received, 100.2);
    assert!(e.record.lat.is_some() && e.record.lon.is_some());
    // Second report moved east: COG 90, extrapolation along COG (not the heading 0).
    l.process_report("NAME=ben,X=11,Y=0,SPD=1,HDG=0,TYPE=UUV,DEP=3,TIME=101", 101.1, "").unwrap();
    assert!(l.get("ben").unwrap().cog_derived);
    let (x, y) = l.position_at("ben", 106.0).unwrap();
    assert!((x - 16.0).abs() < 1e-9 && y.abs() < 1e-9, "({x},{y})");
    // Younger than 0.1 s: not extrapolated.
    assert_eq!(l.position_at("ben", 101.05).unwrap(), (11.0, 0.0));
    // Acceptance rules.
    assert!(matches!(l.process_report("NAME=a,X=1,Y=2", 1.0, ""), Err(LedgerError::Rejected(_))));
    assert!(matches!(
        l.process_report("NAME=g,X=1,Y=2,TIME=1,TYPE=glider", 1.0, ""),
        Err(LedgerError::Rejected(_))
    ));
    assert!(matches!(l.process_report("NAME=a,,=", 1.0, ""), Err(LedgerError::Parse(_))));
    // LAT/LON only: X/Y filled from the geodesy (round trip through our local grid).
    let geo = Geodesy::mission();
    let (lat, lon) = geo.to_latlon(30.0, -40.0);
    l.process_report(&format!("NAME=cal,LAT={lat},LON={lon},SPD=0,HDG=0,TIME=5"), 5.0, "").unwrap();
    let c = &l.get("cal").unwrap().record;
    assert!((c.x.unwrap() - 30.0).abs() < 1e-6 && (c.y.unwrap() + 40.0).abs() < 1e-6);
    assert_eq!(c.vtype, "");
    // Retirement by report time vs receive time.
    assert_eq!(l.retire_older_than(40.0, 30.0, true), vec!["cal".to_string()]);
    assert_eq!(l.len(), 1);
    assert!(l.retire_older_than(131.0, 30.0, false).is_empty());
    assert_eq!(l.retire_older_than(131.2, 30.0, false), vec!["ben".to_string()]);
    assert!(l.is_empty());
}

#[test]
fn marine_pid_app_posts_and_allstop() {
    let mut app = MarinePidApp::new(PidConfig::mission_m300(), false);
    // Override is on until MOOS_MANUAL_OVERRIDE=false: zeros once, then nothing.
    assert_eq!(app.iterate(1.0), MarinePidPost::AllStop);
    assert_eq!(app.iterate(1.25), MarinePidPost::Nothing);
    assert_eq!(app.engine_mut().set_override(false), Some("true"));
    let e = app.engine_mut();
    e.set_desired_heading(90.0);
    e.set_desired_speed(1.2);
    e.set_current_heading(0.0);
    e.set_current_speed(0.0);
    // NAV_YAW overrides the heading: yaw 0 rad = heading 0 (east-north conversion).
    app.set_nav_yaw(0.0);
    app.set_thrust_cap(50.0);
    // First computation: all stamps are from the previous clock (1.25) -> fresh.
    match app.iterate(1.5) {
        MarinePidPost::Actuate(o) => {
            assert!((o.thrust - 1.2).abs() < 1e-12);
            assert_eq!(o.rudder, 81.0, "0.9 x 90 deg error, starboard");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(app.thrust_cap(), Some(50.0));
    // No new mail for > 2 s: stale -> zeros once (PID_STALE reasons available).
    assert_eq!(app.iterate(4.0), MarinePidPost::AllStop);
    let posts = app.engine().staleness().postings();
    assert_eq!(posts[0], "Stale DesHdg:2.75");
    assert_eq!(app.iterate(4.25), MarinePidPost::Nothing);
}
