//! Per-iteration mode traces of BHV_AvdColregsV22 (`colregs_trace.txt`, behaviors.md §4.2-§4.5):
//! every trace of the golden is re-run with the mission parameters (pwt 350, outer 20, inner 10,
//! completed 30, min/max util 10/13, linear grade) and compared row by row: positions, range,
//! `mode#[submode]`, relevance, priority weight, argmax of the behavior's own function and the
//! behavior state. The golden prints a row every 1 s and on every mode change, so the set of
//! off-second rows must equal the set of off-second instants where our mode changed.
//!
//! Tolerances are the golden's print precision (2 decimals for positions/range/pwt, 3 for the
//! relevance), plus a little float slack. The argmax is compared exactly (ties within 1e-9 go
//! to the lowest course, then speed, as the harness resolved exact ties); with the refinery on
//! (all traces but `*_norefinery`) it depends on the RefineryCPA plateau pieces, e.g. (0°, 1.2)
//! instead of (0°, 1.4) in `crossing_headon_only` at t = 9..18.

mod colregs_support;

use behaviors::behavior::Behavior;
use behaviors::Pose;
use colregs_support::*;
use ivp_functions::IvPFunction;

/// Our recorded row for one iteration.
#[derive(Debug, Clone)]
struct Row {
    t: f64,
    os: Pose,
    cn: Pose,
    mode: String,
    rel: f64,
    pwt: f64,
    argmax: (i32, f64),
    state: String,
}

/// Speed from two printed positions (2 decimals), rounded to the 0.01 m/s the traces use.
fn speed_between(a: (f64, f64, f64), b: (f64, f64, f64), dt: f64) -> f64 {
    ((b.0 - a.0).hypot(b.1 - a.1) / dt * 100.0).round() / 100.0
}

/// Run one trace with our behavior and return a row for every 0.25 s iteration.
fn run_trace(tr: &Trace) -> Vec<Row> {
    let refinery = !tr.name.contains("norefinery");
    let params = mission_params(tr.headon_only, refinery);
    let mut d = Driver::new(&params);
    let (r0, r1) = (&tr.rows[0], &tr.rows[1]);
    let dt01 = r1.t - r0.t;
    let mut os = pose0((r0.os.0, r0.os.1, r0.os.2, speed_between(r0.os, r1.os, dt01)));
    let mut cn = pose0((r0.cn.0, r0.cn.1, r0.cn.2, speed_between(r0.cn, r1.cn, dt01)));
    let t_end = tr.rows.last().map(|r| r.t).unwrap_or(0.0);
    let steps = (t_end / 0.25).round() as usize;
    let mut out = Vec::new();
    for i in 0..=steps {
        let t = i as f64 * 0.25;
        let f: Option<IvPFunction> = d.step(t, os, cn);
        let state = if d.bhv.core().is_completed() { "completed" } else { "running" };
        let row = tr.rows.iter().find(|r| (r.t - t).abs() < 1e-9);
        // The argmax is expensive on a debug build: only where it is compared or followed.
        let (mut argmax, mut pwt) = ((-1, -1.0), 0.0);
        if let Some(f) = &f {
            pwt = f.pwt();
            if row.is_some() || tr.follow {
                let (c, s, _) = argmax_tied(f, 1e-9);
                argmax = (c, s as f64 / 10.0);
            }
        }
        let r = Row {
            t,
            os,
            cn,
            mode: d.bhv.full_mode(),
            rel: d.bhv.relevance(),
            pwt,
            argmax,
            state: state.to_string(),
        };
        if tr.follow && f.is_some() {
            os.heading = argmax.0 as f64;
            os.speed = argmax.1;
        }
        out.push(r);
        os = advance(os, 0.25);
        cn = advance(cn, 0.25);
    }
    out
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn check_trace(tr: &Trace) {
    let ours = run_trace(tr);
    for g in &tr.rows {
        let Some(o) = ours.iter().find(|o| (o.t - g.t).abs() < 1e-9) else {
            panic!("{}: no iteration at t={}", tr.name, g.t);
        };
        let ctx = format!("{} t={:.2}: ours {:?}\n golden {:?}", tr.name, g.t, o, g);
        assert!(close(o.os.x, g.os.0, 0.0051) && close(o.os.y, g.os.1, 0.0051), "os pos {ctx}");
        assert!(close(o.os.heading, g.os.2, 0.051), "os heading {ctx}");
        assert!(close(o.cn.x, g.cn.0, 0.0051) && close(o.cn.y, g.cn.1, 0.0051), "cn pos {ctx}");
        let range = (o.os.x - o.cn.x).hypot(o.os.y - o.cn.y);
        assert!(close(range, g.range, 0.0051), "range {ctx}");
        assert_eq!(o.mode, g.mode, "mode {ctx}");
        assert!(close(o.rel, g.rel, 0.00051), "relevance {ctx}");
        assert!(close(o.pwt, g.pwt, 0.0051), "pwt {ctx}");
        assert_eq!(o.state, g.state, "state {ctx}");
        assert_eq!(o.argmax, g.argmax, "argmax {ctx}");
    }
    // Mode changes at off-second instants are exactly the golden's off-second rows.
    let off = |t: f64| (t - t.round()).abs() > 1e-9;
    let golden_off: Vec<f64> = tr.rows.iter().map(|r| r.t).filter(|&t| off(t)).collect();
    let ours_off: Vec<f64> = ours
        .windows(2)
        .filter(|w| w[0].mode != w[1].mode)
        .map(|w| w[1].t)
        .filter(|&t| off(t))
        .collect();
    assert_eq!(ours_off, golden_off, "{}: off-second mode changes", tr.name);
}

fn trace(name: &str) -> Trace {
    match read_traces().into_iter().find(|t| t.name == name) {
        Some(t) => t,
        None => panic!("trace {name} not in colregs_trace.txt"),
    }
}

#[test]
fn every_trace_in_the_golden_is_covered() {
    let names: Vec<String> = read_traces().into_iter().map(|t| t.name).collect();
    assert_eq!(
        names,
        [
            "headon",
            "headon_follow",
            "crossing_giveway_full",
            "crossing_headon_only",
            "crossing_headon_only_follow",
            "overtaking_full",
            "standon_full",
            "headon_norefinery",
            "crossing_norefinery",
        ]
    );
}

#[test]
fn headon_trace() {
    check_trace(&trace("headon"));
}

#[test]
fn headon_follow_trace() {
    check_trace(&trace("headon_follow"));
}

#[test]
fn headon_norefinery_trace() {
    check_trace(&trace("headon_norefinery"));
}

#[test]
fn crossing_giveway_full_trace() {
    check_trace(&trace("crossing_giveway_full"));
}

#[test]
fn crossing_headon_only_trace() {
    check_trace(&trace("crossing_headon_only"));
}

#[test]
fn crossing_headon_only_follow_trace() {
    check_trace(&trace("crossing_headon_only_follow"));
}

#[test]
fn crossing_norefinery_trace() {
    check_trace(&trace("crossing_norefinery"));
}

#[test]
fn overtaking_full_trace() {
    check_trace(&trace("overtaking_full"));
}

#[test]
fn standon_full_trace() {
    check_trace(&trace("standon_full"));
}
