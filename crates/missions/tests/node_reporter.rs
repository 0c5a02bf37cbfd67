//! pNodeReporter model: posting rules and the exact report string of the authors' capture.

mod common;

use missions::{NodeReporter, ReporterConfig};

#[test]
fn reproduces_the_first_capture_line() {
    let capture = common::read_data("moos-ivp-learn/resources/test/alog.test");
    let first = capture
        .lines()
        .find(|l| l.contains("NODE_REPORT"))
        .and_then(|l| l.split_whitespace().nth(3))
        .unwrap();
    let mut cfg = ReporterConfig::mission("abe", "yellow");
    cfg.nav_grace_period = -1.0;
    let t_end = 17515653577.7;
    let mut r = NodeReporter::new(cfg, t_end - 2000.0);
    r.set_nav_xy(47.5912, -49.4611);
    r.set_nav_latlon(42.358001381, -71.086855789);
    r.set_nav_speed(1.1213);
    r.set_nav_heading(122.109305);
    r.set_nav_depth(0.0);
    r.set_nav_yaw(-0.56);
    let mut buf = String::new();
    for k in 0..5734 {
        let t = t_end - 1433.5 + k as f64 * 0.25;
        r.set_helm_state("DRIVE", t);
        r.set_helm_summary("iter=1,modes=MODE@ACTIVE:SURVEYING", t);
        r.set_helm_allstop("clear", t);
        assert!(r.iterate_into(t, &mut buf).is_some());
    }
    let posted = r.iterate_into(t_end, &mut buf).unwrap();
    assert!(!posted.first);
    assert_eq!(buf, first);
}

#[test]
fn first_report_mode_and_grace_rules() {
    let mut r = NodeReporter::new(ReporterConfig::mission("abe1", "red"), 10.0);
    // No position yet, inside the grace period: nothing.
    assert!(r.iterate(10.25).is_none());
    // Position but no speed/heading: posted during the grace period.
    r.set_nav_xy(13.0, -20.0);
    let (p, s) = r.iterate(10.5).unwrap();
    assert!(p.first);
    assert_eq!(
        s,
        "NAME=abe1,X=13,Y=-20,TYPE=KAYAK,COLOR=red,MODE=NOHELM-EVER,ALLSTOP=unknown,TIME=10.5,LENGTH=3"
    );
    // Still no helm message (the "last message" time starts at -1): NOHELM-EVER; INDEX
    // counts previous reports.
    let (p, s) = r.iterate(16.0).unwrap();
    assert!(!p.first);
    assert!(s.contains(",MODE=NOHELM-EVER,ALLSTOP=unknown,INDEX=1,TIME=16,"), "{s}");
    r.set_helm_state("PARK", 16.0);
    let (_, s) = r.iterate(16.25).unwrap();
    assert!(s.contains(",MODE=PARK,"), "{s}");
    let (_, s) = r.iterate(23.6).unwrap();
    assert!(s.contains(",MODE=NOHELM-8,"), "{s}");
    r.set_helm_state("DRIVE", 24.0);
    r.set_helm_summary("modes=MODE@ACTIVE:RETURNING", 24.0);
    let (_, s) = r.iterate(24.0).unwrap();
    assert!(s.contains(",MODE=MODE@ACTIVE:RETURNING,"), "{s}");
    // After the grace period an incomplete record is not posted.
    assert!(r.iterate(71.0).is_none());
    r.set_nav_speed(1.2);
    r.set_nav_heading(-90.0);
    let (_, s) = r.iterate(71.25).unwrap();
    assert!(s.starts_with("NAME=abe1,X=13,Y=-20,SPD=1.2,HDG=270,"), "{s}");
    assert_eq!(r.reports_posted(), 6);
    // Paused: nothing posted.
    r.set_paused(true);
    assert!(r.iterate(71.5).is_none());
}

#[test]
fn length_guess_and_cog_option() {
    let cfg = ReporterConfig {
        name: "x".into(),
        platform_type: "mokai".into(),
        report_cog: true,
        ..ReporterConfig::default()
    };
    let mut r = NodeReporter::new(cfg, 0.0);
    r.set_nav_xy(0.0, 0.0);
    r.set_nav_speed(1.0);
    r.set_nav_heading(0.0);
    let (_, s) = r.iterate(1.0).unwrap();
    assert!(s.ends_with(",LENGTH=4"), "{s}");
    r.set_nav_xy(1.0, 0.0);
    let (_, s) = r.iterate(1.25).unwrap();
    assert!(!s.contains("COG"), "COG applies from the next report: {s}");
    let (_, s) = r.iterate(1.5).unwrap();
    assert!(s.contains(",COG=90,"), "{s}");
}
