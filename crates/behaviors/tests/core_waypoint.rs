//! Waypoint engine against moos-ivp/golden/waypoint_trace.txt (adversary
//! diamond, speed 1, capture 8, slip 16, repeat 10, ideal vehicle following
//! the argmax of BHV_Waypoint's objective, 4 Hz helm).
//!
//! The test drives the engine with a tiny stand-in for the objective's argmax
//! (behaviors.md §8.3: course = integer maximising the sum of the two course
//! ZAIC components, lowest course on ties; speed = cruise speed). Every row
//! of the trace (time, position, heading, argmax course, WPT_INDEX changes)
//! must be reproduced.

mod core_common;

use behaviors::geom::{angle_diff, project_point, rel_ang};
use behaviors::waypoint_engine::{WaypointEngine, WaypointStatus};
use core_common::{close_printed, read_golden};

/// Sum of the two course components of BHV_Waypoint's ZAIC at course `c`.
fn course_util(c: f64, bearing: f64, heading: f64) -> f64 {
    let d1 = angle_diff(c, bearing);
    let u1 = 100.0 - 100.0 * d1 / 180.0;
    let d2 = angle_diff(c, heading);
    let u2 = if d2 <= 30.0 {
        20.0 - 5.0 * d2 / 30.0
    } else {
        (15.0 - 15.0 * (d2 - 30.0) / 180.0).max(0.0)
    };
    u1 + u2
}

fn argmax_course(bearing: f64, heading: f64) -> f64 {
    let mut best = 0.0;
    let mut bu = f64::MIN;
    for c in 0..360 {
        let u = course_util(c as f64, bearing, heading);
        if u > bu {
            bu = u;
            best = c as f64;
        }
    }
    best
}

struct Row {
    t: f64,
    x: String,
    y: String,
    hdg: f64,
    crs: f64,
    index: Option<usize>,
}

fn parse_rows(text: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    for l in text.lines().filter(|l| l.trim_start().starts_with("t=")) {
        let get = |k: &str| -> &str {
            let i = l.find(k).unwrap_or_else(|| panic!("{k} in {l}")) + k.len();
            let r = l[i..].trim_start();
            let e = r.find(|c: char| c.is_whitespace() || c == ')' || c == ',').unwrap_or(r.len());
            &r[..e]
        };
        let pos = &l[l.find("pos=(").expect("pos") + 5..];
        let pos = &pos[..pos.find(')').expect(")")];
        let (x, y) = pos.split_once(',').expect("x,y");
        let am = &l[l.find("argmax=(").expect("argmax") + 8..];
        let crs: f64 = am.split(',').next().expect("crs").parse().expect("crs");
        rows.push(Row {
            t: get("t=").parse().expect("t"),
            x: x.to_string(),
            y: y.to_string(),
            hdg: get("hdg=").parse().expect("hdg"),
            crs,
            index: l.find("WPT_INDEX=").map(|_| get("WPT_INDEX=").parse().expect("idx")),
        });
    }
    rows
}

#[test]
fn waypoint_trace_golden() {
    let text = read_golden("moos-ivp/golden/waypoint_trace.txt");
    let rows = parse_rows(&text);
    assert!(rows.len() >= 25, "trace rows");
    let mut e = WaypointEngine::new();
    e.set_points(&[(14.82, -11.42), (-17.51, -59.95), (40.52, -65.63), (72.85, -17.11)]);
    e.set_capture_radius(8.0);
    e.set_slip_radius(16.0);
    e.set_repeats(10);

    let (mut x, mut y, mut hdg) = (13.0, -20.0, 181.0);
    let mut last_ix: Option<usize> = None;
    let mut ri = 0;
    let mut index_changes = 0;
    let t_end = rows.last().expect("rows").t;
    for k in 0..=((t_end * 4.0).round() as usize) {
        let t = k as f64 * 0.25;
        let st = e.set_next_waypoint(x, y);
        assert_ne!(st, WaypointStatus::Completed, "t={t}");
        let ix = e.curr_index();
        let changed = last_ix != Some(ix);
        last_ix = Some(ix);
        let (px, py) = e.curr_point().expect("point");
        let crs = argmax_course(rel_ang(x, y, px, py), hdg);
        if ri < rows.len() && (rows[ri].t - t).abs() < 1e-9 {
            let r = &rows[ri];
            assert!(close_printed(x, r.x.parse().expect("x"), 2), "t={t}: x {x} vs {}", r.x);
            assert!(close_printed(y, r.y.parse().expect("y"), 2), "t={t}: y {y} vs {}", r.y);
            assert_eq!(hdg.round(), r.hdg, "t={t}: heading");
            assert_eq!(crs, r.crs, "t={t}: argmax course");
            assert_eq!(r.index.is_some(), changed, "t={t}: WPT_INDEX change");
            if let Some(i) = r.index {
                assert_eq!(i, ix, "t={t}: WPT_INDEX");
                index_changes += 1;
            }
            ri += 1;
        } else {
            assert!(!changed, "t={t}: unexpected WPT_INDEX change to {ix}");
        }
        // ideal kinematics: 0.25 s at the argmax course, 1.0 m/s
        let (nx, ny) = project_point(crs, 0.25, x, y);
        x = nx;
        y = ny;
        hdg = crs;
    }
    assert_eq!(
        ri,
        rows.len(),
        "all trace rows visited; next row t={:?}",
        rows.get(ri).map(|r| r.t)
    );
    assert_eq!(index_changes, 6);
    assert_eq!(e.cycle_count(), 1);
}
