//! uSimMarineV22 + embedded PID reproduce `moos-ivp/golden/sim_pid_trace.csv` step by step.

mod common;

use missions::{SimApp, SimMail, StartPose};

struct Row {
    t: f64,
    des_hdg: f64,
    des_spd: f64,
    vals: [f64; 8],
}

fn rows() -> Vec<Row> {
    let text = common::read_data("moos-ivp/golden/sim_pid_trace.csv");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,des_hdg,des_spd,thrust,rudder,x,y,hdg,spd,spd_og,hdg_og"));
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|s| s.parse().unwrap()).collect();
            assert_eq!(v.len(), 11, "bad row {l}");
            Row {
                t: v[0],
                des_hdg: v[1],
                des_spd: v[2],
                vals: [v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10]],
            }
        })
        .collect()
}

#[test]
fn sim_pid_trace_matches_golden() {
    let rows = rows();
    assert_eq!(rows.len(), 1000);
    let start = StartPose { x: 13.0, y: -20.0, heading: 181.0, speed: 0.0, depth: 0.0 };
    let mut app = SimApp::mission(start, 0.0);
    let names = ["thrust", "rudder", "x", "y", "hdg", "spd", "spd_og", "hdg_og"];
    let mut max_err = [0.0f64; 8];
    for (k, row) in rows.iter().enumerate() {
        let now = (k as f64 + 1.0) * 0.1;
        assert!((now - row.t).abs() < 1e-9);
        let mail = SimMail {
            desired_heading: Some(row.des_hdg),
            desired_speed: Some(row.des_spd),
            ..SimMail::default()
        };
        let out = app.iterate(now, &mail);
        let st = app.vehicle().state();
        let got = [
            out.pid.thrust,
            out.pid.rudder,
            st.x,
            st.y,
            st.heading,
            st.speed,
            st.speed_og,
            st.heading_og,
        ];
        for i in 0..8 {
            let err = (got[i] - row.vals[i]).abs();
            // The CSV prints 9 decimals (print rounding 5e-10); state within 1e-9.
            assert!(
                err <= 1e-9,
                "t={} {}: got {:.12} want {:.9} (err {err:e})",
                row.t,
                names[i],
                got[i],
                row.vals[i]
            );
            max_err[i] = max_err[i].max(err);
        }
    }
    eprintln!("max abs errors: {names:?} = {max_err:?}");
}

#[test]
fn worked_example_step_two() {
    // sim.md §2.6: step 2 (t = 0.2) thrust 1.2, rudder -100, heading 180.99857, speed 0.015.
    let start = StartPose { x: 13.0, y: -20.0, heading: 181.0, ..StartPose::default() };
    let mut app = SimApp::mission(start, 0.0);
    let mail =
        SimMail { desired_heading: Some(90.0), desired_speed: Some(1.2), ..SimMail::default() };
    let first = app.iterate(0.1, &mail);
    assert_eq!(first.pid.thrust, 0.0);
    assert!(first.nav.is_none(), "NAV_* only on even iterations");
    assert_eq!(app.vehicle().state().x, 13.0);
    let second = app.iterate(0.2, &mail);
    assert!((second.pid.thrust - 1.2).abs() < 1e-12);
    assert_eq!(second.pid.rudder, -100.0);
    let nav = second.nav.expect("NAV_* on iteration 2");
    assert_eq!(nav.speed, 0.02, "NAV_SPEED snapped to 0.01");
    assert!((app.vehicle().state().speed - 0.015).abs() < 1e-12);
}
