//! Golden test of `LinearExtrapolator` (moos-ivp/golden/node_record_and_extrapolation.txt,
//! the extrapolation part) and the ledger helper.

mod core_common;

use behaviors::extrapolation::{
    course_over_ground, extrapolate_fix, ContactFix, ExtrapolationError, LedgerExtrapolation,
    LinearExtrapolator,
};
use core_common::{close_printed, read_golden};

fn num_after<'a>(s: &'a str, key: &str) -> &'a str {
    let i = s.find(key).unwrap_or_else(|| panic!("{key} missing in {s}")) + key.len();
    let rest = &s[i..];
    let end =
        rest.find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-')).unwrap_or(rest.len());
    &rest[..end]
}

#[test]
fn linear_extrapolator_golden() {
    let text = read_golden("moos-ivp/golden/node_record_and_extrapolation.txt");
    let mut ex: Option<LinearExtrapolator> = None;
    let mut checked = 0;
    for line in text.lines() {
        if line.starts_with("## LinearExtrapolator") {
            let decay = num_after(line, "decay ");
            let rest = &line[line.find("decay ").expect("decay") + 6 + decay.len() + 1..];
            let end: f64 = num_after(rest, "").parse().expect("decay end");
            let beg: f64 = decay.parse().expect("decay beg");
            let spd: f64 = num_after(line, "spd=").parse().expect("spd");
            let hdg: f64 = num_after(line, "hdg=").parse().expect("hdg");
            let from = &line[line.find("from (").expect("from") + 6..];
            let (fx, fy) = from.trim_end_matches(')').split_once(',').expect("x,y");
            let mut e = LinearExtrapolator::new();
            e.set_decay(beg, end).expect("valid decay");
            e.set_position(fx.parse().expect("x"), fy.parse().expect("y"), spd, hdg, 100.0);
            ex = Some(e);
        } else if line.trim_start().starts_with("dt=") {
            let e = ex.as_mut().expect("dt rows follow a header");
            let dt: f64 = num_after(line, "dt=").parse().expect("dt");
            let wx = num_after(line, "x=");
            let wy = num_after(line, "y=");
            let (x, y) = e.position(100.0 + dt).expect("extrapolation ok");
            assert!(close_printed(x, wx.parse().expect("x"), 4), "dt={dt}: x {x} vs {wx}");
            assert!(close_printed(y, wy.parse().expect("y"), 4), "dt={dt}: y {y} vs {wy}");
            checked += 1;
        }
    }
    assert!(checked >= 6, "only {checked} rows checked");
}

#[test]
fn extrapolator_errors_and_ledger() {
    let mut e = LinearExtrapolator::new();
    assert_eq!(e.position(1.0), Err(ExtrapolationError::UnknownPosition));
    assert!(e.set_decay(30.0, 15.0).is_err());
    e.set_position(0.0, 0.0, 1.0, 0.0, 10.0);
    assert!(matches!(e.position(9.0), Err(ExtrapolationError::NegativeDeltaTime(_))));
    // no decay by default: straight line
    let (x, y) = e.position(20.0).expect("ok");
    assert!(x.abs() < 1e-12 && (y - 10.0).abs() < 1e-12);

    assert_eq!(course_over_ground(1.0, 1.0, 1.0, 1.0), 0.0);
    let fix = ContactFix { x: 0.0, y: 0.0, heading: 90.0, speed: 1.2, time: 0.0 };
    let cfg = LedgerExtrapolation::default();
    // too young: reported position
    assert_eq!(extrapolate_fix(&fix, None, 0.05, &cfg), (0.0, 0.0));
    // cog north overrides heading 90
    let (x, y) = extrapolate_fix(&fix, Some(0.0), 20.0, &cfg);
    assert!(x.abs() < 1e-12 && (y - 23.0).abs() < 1e-9);
    let (x, _) = extrapolate_fix(&fix, None, 45.0, &cfg);
    assert!((x - 27.0).abs() < 1e-9);
}
