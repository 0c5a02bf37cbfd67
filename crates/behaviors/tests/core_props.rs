//! Property tests of the numeric foundations (CPA against a direct
//! computation, angle ranges, network CSV round trip, sensor bounds).

use behaviors::cpa::CpaEngine;
use behaviors::geom::{angle180, angle360, project_point, rel_ang};
use behaviors::network::{weight_count, Network, WeightFormat};
use behaviors::sensor::SectorSensor;
use proptest::prelude::*;

/// CPA over [0, tol] computed directly from the relative motion.
#[allow(clippy::too_many_arguments)]
fn direct_cpa(
    osx: f64,
    osy: f64,
    osh: f64,
    osv: f64,
    cnx: f64,
    cny: f64,
    cnh: f64,
    cnv: f64,
    tol: f64,
) -> f64 {
    let (px, py) = (osx - cnx, osy - cny);
    let (ox, oy) = (osv * osh.to_radians().sin(), osv * osh.to_radians().cos());
    let (cx, cy) = (cnv * cnh.to_radians().sin(), cnv * cnh.to_radians().cos());
    let (wx, wy) = (ox - cx, oy - cy);
    let k2 = wx * wx + wy * wy;
    let k1 = 2.0 * (px * wx + py * wy);
    let k0 = px * px + py * py;
    if k1 >= 0.0 || k2 == 0.0 {
        return k0.sqrt();
    }
    let t = (-k1 / (2.0 * k2)).min(tol);
    (k0 + k1 * t + k2 * t * t).max(0.0).sqrt()
}

proptest! {
    #[test]
    fn angles_in_range(a in -1e5f64..1e5) {
        let b = angle360(a);
        prop_assert!((0.0..360.0).contains(&b));
        let c = angle180(a);
        prop_assert!(c > -180.0 && c <= 180.0);
    }

    #[test]
    fn rel_ang_inverts_project_point(h in 0.0f64..360.0, d in 0.5f64..500.0, x in -100.0f64..100.0, y in -100.0f64..100.0) {
        let (px, py) = project_point(h, d, x, y);
        let back = rel_ang(x, y, px, py);
        let diff = angle180(back - h).abs();
        prop_assert!(diff < 1e-6, "h {} back {}", h, back);
    }

    #[test]
    fn cpa_matches_direct_computation(
        osx in -100.0f64..100.0, osy in -100.0f64..100.0,
        cnx in -100.0f64..100.0, cny in -100.0f64..100.0,
        cnh in 0.0f64..360.0, cnv in 0.0f64..3.0,
        crs in 0usize..360, spd in 0usize..31, tol in 1.0f64..200.0,
    ) {
        let v = spd as f64 * 0.1;
        let e = CpaEngine::new(cnx, cny, cnh, cnv, osx, osy);
        let got = e.eval_cpa_ix(crs, v, tol);
        let want = direct_cpa(osx, osy, crs as f64, v, cnx, cny, cnh, cnv, tol);
        // The engine's pi (3.14159265359) and its speed-threshold shortcut
        // change results only at the 1e-9 level / exactly at the threshold.
        prop_assert!((got - want).abs() <= 1e-6 * (1.0 + want), "got {} want {}", got, want);
        prop_assert!(got <= e.range() + 1e-9);
        prop_assert!(e.eval_time_cpa(crs as f64, v) >= 0.0);
        prop_assert_eq!(got, e.eval_cpa(crs as f64 + 0.999, v, tol));
    }

    #[test]
    fn network_csv_round_trip(seed in 0u64..1000, full in any::<bool>()) {
        let structure = [8usize, 10, 5, 2];
        let n = weight_count(&structure);
        let g: Vec<f64> = (0..n).map(|i| (((i as u64 + 1) * (seed + 7) * 2654435761) % 20001) as f64 / 1000.0 - 10.0).collect();
        let net = Network::from_genome(&structure, &g).expect("net");
        let fmt = if full { WeightFormat::Full } else { WeightFormat::Fixed3 };
        let back = Network::parse_csv(&net.to_csv_string(fmt), "prop.csv").expect("parse");
        for (a, b) in back.genome().iter().zip(net.genome()) {
            if full { prop_assert_eq!(a, b); } else { prop_assert!((a - b).abs() <= 0.0005 + 1e-12); }
        }
        let y = net.forward(&[0.3; 8]).expect("forward");
        prop_assert!(y[0] >= 0.0 && y[0] <= 1.0 && y[1] >= -180.0 && y[1] <= 180.0);
    }

    #[test]
    fn sensor_readings_bounded(pts in proptest::collection::vec((-150.0f64..150.0, -150.0f64..150.0), 0..20), h in 0.0f64..360.0) {
        let s = SectorSensor::dynamic(100.0, 5.0, 8).expect("sensor");
        let r = s.query(&pts, 0.0, 0.0, h);
        prop_assert_eq!(r.len(), 8);
        let sum: f64 = r.iter().sum();
        prop_assert!(sum <= 1.0 + 1e-12);
        prop_assert!(r.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}
