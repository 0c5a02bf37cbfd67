//! The report of `mmocic run` (cli.md "Simulation and learning"): the `--json` object and the
//! human table, built from the missions' results in seed order.
//!
//! Both are cli.md contracts: every key, column and number format is fixed. Non-finite
//! numbers (an infinite minimum separation with one vehicle, a NaN) and a missing time to
//! rescue all are JSON `null`; the table prints `-` for the missing time.

use super::{MissionResult, Policy, Scenario, Summary};
use serde_json::{json, Value};

/// `v` as a JSON number, `null` if it is not finite (JSON has no NaN or infinity).
fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// One mission's entry of the `missions` array.
fn mission_json(r: &MissionResult) -> Value {
    json!({
        "seed": r.seed,
        "rescued": r.rescued,
        "swimmers": r.swimmers.len(),
        "time_to_rescue_all": r.time_to_rescue_all.map_or(Value::Null, num),
        "distance": num(r.distance),
        "close_encounters": r.close_encounters,
        "near_misses": r.near_misses,
        "out_of_bounds": r.out_of_bounds,
        "min_separation": num(r.min_separation),
    })
}

/// The `--json` object: `scenario`, `policy`, one entry per mission in `missions` and their
/// means in `mean` (the seed's mean included).
pub fn json(sc: &Scenario, policy: &Policy, results: &[MissionResult]) -> Value {
    let s = Summary::of(results);
    let n = results.len().max(1) as f64;
    let mean_seed = results.iter().map(|r| r.seed as f64).sum::<f64>() / n;
    json!({
        "scenario": sc.name,
        "policy": policy.label(),
        "missions": results.iter().map(mission_json).collect::<Vec<_>>(),
        "mean": {
            "seed": mean_seed,
            "rescued": s.rescued,
            "swimmers": s.swimmers,
            "time_to_rescue_all": s.time_to_rescue_all.map_or(Value::Null, num),
            "distance": num(s.distance),
            "close_encounters": s.close_encounters,
            "near_misses": s.near_misses,
            "out_of_bounds": s.out_of_bounds,
            "min_separation": num(s.min_separation),
        },
    })
}

/// The `--json` object as the one line `mmocic run --json` prints (without the newline).
pub fn json_line(sc: &Scenario, policy: &Policy, results: &[MissionResult]) -> String {
    json(sc, policy, results).to_string()
}

/// The human table: a header line, the column names, one row per mission, the means and the
/// closing count (each line ends with a newline).
pub fn table(sc: &Scenario, policy: &Policy, results: &[MissionResult]) -> String {
    let mut out = format!(
        "scenario: {}  policy: {}  vehicles: {} rescue + {} disruptive  time limit: {} s\n",
        sc.name,
        policy.label(),
        sc.rescue_vehicles,
        sc.disruptive_vehicles,
        sc.time_limit
    );
    let head = format!(
        "{:>8} {:>12} {:>18} {:>16} {:>16} {:>15} {:>15} {:>11}\n",
        "seed",
        format!("rescued/{}s", sc.time_limit),
        "time_rescue_all_s",
        "total_distance_m",
        "close_enc_<8m",
        "near_miss_<4m",
        "out_of_bounds",
        "min_sep_m"
    );
    out.push_str(&head);
    let fmt_opt = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.1}"));
    for r in results {
        out.push_str(&format!(
            "{:>8} {:>12} {:>18} {:>16.1} {:>16} {:>15} {:>15} {:>11.2}\n",
            r.seed,
            format!("{}/{}", r.rescued, r.swimmers.len()),
            fmt_opt(r.time_to_rescue_all),
            r.distance,
            r.close_encounters,
            r.near_misses,
            r.out_of_bounds,
            r.min_separation
        ));
    }
    let s = Summary::of(results);
    let done = results.iter().filter(|r| r.time_to_rescue_all.is_some()).count();
    out.push_str(&format!(
        "{:>8} {:>12} {:>18} {:>16.1} {:>16.2} {:>15.2} {:>15.2} {:>11.2}\n",
        "mean",
        format!("{:.2}/{:.0}", s.rescued, s.swimmers),
        fmt_opt(s.time_to_rescue_all),
        s.distance,
        s.close_encounters,
        s.near_misses,
        s.out_of_bounds,
        s.min_separation
    ));
    out.push_str(&format!(
        "missions: {}  (time to rescue all averaged over the {done} that rescued everyone)\n",
        results.len()
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::termination::TerminationCause;

    /// A result with the given metrics and no trajectories.
    fn result(
        seed: u64,
        rescued: usize,
        swimmers: usize,
        all: Option<f64>,
        distance: f64,
        min_separation: f64,
    ) -> MissionResult {
        MissionResult {
            seed,
            swimmers: vec![(0.0, 0.0); swimmers],
            swimmer_rescued: vec![false; swimmers],
            swimmer_rescuer: vec![String::new(); swimmers],
            rescued,
            rescue_events: Vec::new(),
            time_to_rescue_all: all,
            duration: 600.0,
            cause: TerminationCause::TimeLimit,
            distance,
            close_encounters: 3,
            near_misses: 1,
            encounters: 7,
            close_encounter_times: Vec::new(),
            near_miss_times: Vec::new(),
            continuous_close_encounters: 0,
            continuous_near_misses: 0,
            out_of_bounds: 2,
            min_separation,
            vehicles: Vec::new(),
            trajectories: Vec::new(),
        }
    }

    /// The report as `crates/mmocic/src/cmd_run.rs` built it before it moved here (frozen copy
    /// of `num`, `mission_json` and `json_report` at 1172606), to compare bytes with.
    fn before_move(sc: &Scenario, policy: &Policy, results: &[MissionResult]) -> String {
        fn num(v: f64) -> Value {
            if v.is_finite() {
                json!(v)
            } else {
                Value::Null
            }
        }
        fn mission_json(r: &MissionResult) -> Value {
            json!({
                "seed": r.seed,
                "rescued": r.rescued,
                "swimmers": r.swimmers.len(),
                "time_to_rescue_all": r.time_to_rescue_all.map_or(Value::Null, num),
                "distance": num(r.distance),
                "close_encounters": r.close_encounters,
                "near_misses": r.near_misses,
                "out_of_bounds": r.out_of_bounds,
                "min_separation": num(r.min_separation),
            })
        }
        let s = Summary::of(results);
        let n = results.len().max(1) as f64;
        let mean_seed = results.iter().map(|r| r.seed as f64).sum::<f64>() / n;
        let v = json!({
            "scenario": sc.name,
            "policy": policy.label(),
            "missions": results.iter().map(mission_json).collect::<Vec<_>>(),
            "mean": {
                "seed": mean_seed,
                "rescued": s.rescued,
                "swimmers": s.swimmers,
                "time_to_rescue_all": s.time_to_rescue_all.map_or(Value::Null, num),
                "distance": num(s.distance),
                "close_encounters": s.close_encounters,
                "near_misses": s.near_misses,
                "out_of_bounds": s.out_of_bounds,
                "min_separation": num(s.min_separation),
            },
        });
        serde_json::to_string(&v).expect("a JSON value serializes")
    }

    #[test]
    fn issue_17_run_report_json_keeps_its_bytes_after_the_move() {
        let sc = Scenario::load("paper-4v-adv1").expect("built-in scenario");
        let cases: Vec<(Policy, Vec<MissionResult>)> = vec![
            // One mission that rescued everyone, finite numbers.
            (Policy::Baseline, vec![result(1, 4, 4, Some(312.25), 1520.5, 6.125)]),
            // None, an infinite separation and a NaN distance: null, and a None mean.
            (
                Policy::Networks(Vec::new()),
                vec![
                    result(7, 2, 4, None, f64::NAN, f64::INFINITY),
                    result(8, 3, 4, None, 880.0, 2.5),
                ],
            ),
            // Mixed: the mean time over the one mission that rescued all.
            (
                Policy::Baseline,
                vec![result(3, 4, 4, Some(100.0), 10.0, 1.0), result(4, 1, 4, None, 20.0, 3.0)],
            ),
            // No results at all.
            (Policy::Baseline, Vec::new()),
        ];
        for (policy, results) in &cases {
            assert_eq!(json_line(&sc, policy, results), before_move(&sc, policy, results));
        }
        // And the bytes themselves, for the non-finite case (cli.md's keys, nulls).
        let (policy, results) = &cases[1];
        assert_eq!(
            json_line(&sc, policy, results),
            "{\"mean\":{\"close_encounters\":3.0,\"distance\":null,\"min_separation\":null,\
             \"near_misses\":1.0,\"out_of_bounds\":2.0,\"rescued\":2.5,\"seed\":7.5,\
             \"swimmers\":4.0,\"time_to_rescue_all\":null},\"missions\":[{\"close_encounters\":3,\
             \"distance\":null,\"min_separation\":null,\"near_misses\":1,\"out_of_bounds\":2,\
             \"rescued\":2,\"seed\":7,\"swimmers\":4,\"time_to_rescue_all\":null},\
             {\"close_encounters\":3,\"distance\":880.0,\"min_separation\":2.5,\"near_misses\":1,\
             \"out_of_bounds\":2,\"rescued\":3,\"seed\":8,\"swimmers\":4,\
             \"time_to_rescue_all\":null}],\"policy\":\"coevolved\",\"scenario\":\"paper-4v-adv1\"}"
        );
    }

    #[test]
    fn issue_17_run_report_table_rows_and_means() {
        let sc = Scenario::load("paper-4v-adv1").expect("built-in scenario");
        let results = vec![
            result(3, 4, 4, Some(100.0), 10.0, 1.0),
            result(4, 1, 4, None, 20.0, f64::INFINITY),
        ];
        let t = table(&sc, &Policy::Baseline, &results);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 6, "{t}");
        assert!(lines[0].starts_with("scenario: paper-4v-adv1  policy: baseline  vehicles: "));
        assert_eq!(
            lines[3],
            format!(
                "{:>8} {:>12} {:>18} {:>16.1} {:>16} {:>15} {:>15} {:>11.2}",
                4,
                "1/4",
                "-",
                20.0,
                3,
                1,
                2,
                f64::INFINITY
            )
        );
        assert!(lines[4].starts_with("    mean       2.50/4              100.0             15.0"));
        assert_eq!(
            lines[5],
            "missions: 2  (time to rescue all averaged over the 1 that rescued everyone)"
        );
    }
}
