//! The CPA engine over the helm's full 360 x 31 grid, checked through the
//! raw AOF_CPA values of moos-ivp/golden/colregs_cpa_crossing_t10.csv
//! (BHV_AvdColregsV22 in cpa mode: os (12,0) hdg 90 spd 1.2, cn (22,-10)
//! hdg 0 spd 1.2, collision distance 10, all-clear 13, tol 120).
//! aof_raw = metric(CPA) with metric(d) = 0 if d < c, 100 if d > a, else
//! 25 + 75 (d - c)/(a - c) (behaviors.md §4.5).

mod core_common;

use behaviors::cpa::CpaEngine;
use core_common::{close_printed, read_golden};

fn metric(d: f64, c: f64, a: f64) -> f64 {
    if d < c {
        0.0
    } else if d > a {
        100.0
    } else {
        25.0 + 75.0 * (d - c) / (a - c)
    }
}

#[test]
fn aof_cpa_raw_grid_golden() {
    for file in [
        "moos-ivp/golden/colregs_cpa_crossing_t10.csv",
        "moos-ivp/golden/colregs_cpa_crossing_t10_norefinery.csv",
    ] {
        let text = read_golden(file);
        // The dump happened at t = 10 s of an ideal-kinematics run from os
        // (0,0) and cn (22,-22) (colregs_trace.txt): 40 steps of 0.25 s, i.e.
        // positions accumulated as 40 additions of 0.3 m. The printed
        // (12, 0) / (22, -10) are those values rounded; the exact sums
        // matter where the CPA is exactly the 10 m collision distance.
        let (mut osx, mut cny) = (0.0f64, -22.0f64);
        for _ in 0..40 {
            osx += 1.2 * 0.25;
            cny += 1.2 * 0.25;
        }
        let e = CpaEngine::new(22.0, cny, 0.0, 1.2, osx, 0.0);
        let speeds: Vec<f64> = (0..31).map(|i| i as f64 * 0.1).collect();
        let mut grid = vec![0.0; 360 * 31];
        e.eval_cpa_grid(&speeds, 120.0, &mut grid);
        let mut rows = 0;
        let mut bad = Vec::new();
        for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
            let f: Vec<&str> = line.split(',').collect();
            let crs: usize = f[0].parse().expect("course");
            let spd: f64 = f[1].parse().expect("speed");
            let si = (spd * 10.0).round() as usize;
            let got = metric(grid[crs * 31 + si], 10.0, 13.0);
            let want: f64 = f[3].parse().expect("aof_raw");
            if !close_printed(got, want, 6) {
                bad.push(format!("{crs},{spd}: got {got} want {want}"));
            }
            rows += 1;
        }
        assert_eq!(rows, 11160, "{file}");
        assert!(bad.is_empty(), "{file}: {} mismatches\n{}", bad.len(), bad.join("\n"));
    }
}

/// AOF_R14 (head-on) raw value from the CPA engine (behaviors.md §4.5).
fn r14(e: &CpaEngine, b0: f64, crs: f64, spd: f64) -> f64 {
    if e.os_on_contact() {
        return 0.0;
    }
    if e.os_port_of_cn() && e.crosses_bow(crs, spd) {
        return 0.0;
    }
    if e.passes_star(crs, spd) {
        return 0.0;
    }
    let m = metric(e.eval_cpa(crs, spd, 120.0), 10.0, 13.0);
    let m3 = if b0 >= 0.0 {
        0.0
    } else {
        let b = e.bearing_rate(crs, spd);
        if b >= 0.0 {
            0.0
        } else if b <= b0 {
            100.0
        } else {
            -b / -b0 * 100.0
        }
    };
    m + m3
}

/// Full-grid check of the crossing/passing predicates and bearing rate via
/// the raw AOF_R14 values of colregs_headon_t7.csv (os (0,8.4) hdg 0 spd
/// 1.2, cn (2,21.6) hdg 180 spd 1.2, accumulated over 28 steps of 0.25 s).
#[test]
fn aof_r14_raw_grid_golden() {
    let text = read_golden("moos-ivp/golden/colregs_headon_t7.csv");
    let (mut osy, mut cny) = (0.0f64, 30.0f64);
    for _ in 0..28 {
        osy += 1.2 * 0.25;
        cny -= 1.2 * 0.25;
    }
    let (osx, cnx, cnv) = (0.0, 2.0, 1.2);
    let e = CpaEngine::new(cnx, cny, 180.0, cnv, osx, osy);
    // b0: both vessels turn 90 deg right of the line of sight, ownship at
    // the contact's speed (AOF_R14::calculateInitialMaxBngRate).
    let os_rt = behaviors::geom::angle360(behaviors::geom::rel_ang(osx, osy, cnx, cny) + 90.0);
    let cn_rt = behaviors::geom::angle360(behaviors::geom::rel_ang(cnx, cny, osx, osy) + 90.0);
    let b0 = CpaEngine::new(cnx, cny, cn_rt, cnv, osx, osy).bearing_rate(os_rt, cnv);
    let mut rows = 0;
    let mut bad = Vec::new();
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        let crs: f64 = f[0].parse().expect("course");
        let spd: f64 = f[1].parse().expect("speed");
        let got = r14(&e, b0, crs, spd);
        let want: f64 = f[3].parse().expect("aof_raw");
        if !close_printed(got, want, 6) {
            bad.push(format!("{crs},{spd}: got {got} want {want}"));
        }
        rows += 1;
    }
    assert_eq!(rows, 11160);
    assert!(bad.is_empty(), "{} mismatches\n{}", bad.len(), bad.join("\n"));
}
