//! Golden test of the sector sensor (moos-ivp-learn/golden/sensor_golden.csv):
//! all 54 cases, full-precision values and the published 6-digit strings.

mod core_common;

use behaviors::sensor::{readings_to_string, SectorSensor};
use core_common::read_golden;

#[test]
fn sensor_golden_all_cases() {
    let text = read_golden("moos-ivp-learn/golden/sensor_golden.csv");
    let sensor = SectorSensor::dynamic(100.0, 5.0, 8).expect("config");
    let mut cases = 0;
    let mut failures = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 7, "line {}: expected 7 fields", ln + 1);
        let num = |s: &str| -> f64 { s.parse().unwrap_or_else(|_| panic!("line {}: {s}", ln + 1)) };
        let (x, y, h) = (num(f[1]), num(f[2]), num(f[3]));
        let entities: Vec<(f64, f64)> = f[4]
            .split(';')
            .filter(|e| !e.is_empty())
            .map(|e| {
                let (ex, ey) = e.split_once(':').expect("x:y");
                (num(ex), num(ey))
            })
            .collect();
        let want: Vec<f64> = f[5].split(';').map(num).collect();
        let got = sensor.query(&entities, x, y, h);
        assert_eq!(got.len(), 8);
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            if (g - w).abs() > 1e-15 {
                failures.push(format!("case {} sector {k}: got {g:e} want {w:e}", f[0]));
            }
        }
        let s = readings_to_string(&got).replace(',', ";");
        if s != f[6] {
            failures.push(format!("case {} string: got {s} want {}", f[0], f[6]));
        }
        cases += 1;
    }
    assert_eq!(cases, 54, "expected 54 golden cases");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
