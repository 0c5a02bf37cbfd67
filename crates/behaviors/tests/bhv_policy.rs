//! BHV_Neural_Network, BHV_FollowCOM and BHV_MaxReading at behavior level against the
//! golden vectors of `shared/data/moos-ivp-learn/golden` (mmocic.md §4-§6): the behavior's
//! decision equals the authors' network output and its IvP function equals the MOOS-IvP
//! ZAIC_PEAK + OF_Coupler golden values.

use std::path::{Path, PathBuf};

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext};
use behaviors::bhv::follow_com::FollowComBhv;
use behaviors::bhv::max_reading::MaxReadingBhv;
use behaviors::bhv::nn::{sensor_objective, NeuralNetworkBhv};
use behaviors::geom::angle360;
use behaviors::helm::ContactLedger;
use behaviors::info_buffer::{InfoBuffer, Value};
use behaviors::network::Network;
use ivp_functions::{IvPDomain, IvPFunction};

fn learn() -> PathBuf {
    mmocic_tests::data_path("moos-ivp-learn")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

fn domain() -> IvPDomain {
    let mut d = IvPDomain::new();
    d.add_var("course", 0.0, 359.0, 360).expect("course");
    d.add_var("speed", 0.0, 3.0, 31).expect("speed");
    d
}

fn num(s: &str) -> f64 {
    s.trim().parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

/// Runs one iteration of a behavior with the given buffer contents.
fn run(bhv: &mut dyn Behavior, vars: &[(&str, Value)]) -> Option<IvPFunction> {
    let mut info = InfoBuffer::new();
    info.set_now(10.0);
    for (k, v) in vars {
        info.set_value(k, v, 10.0);
    }
    let dom = domain();
    let ledger = ContactLedger::default();
    let ctx =
        HelmContext { info: &info, iteration: 1, domain: &dom, ownship: "abe", contacts: &ledger };
    bhv.on_run_state(&ctx)
}

fn complete(bhv: &mut dyn Behavior) {
    let info = InfoBuffer::new();
    let dom = domain();
    let ledger = ContactLedger::default();
    let ctx =
        HelmContext { info: &info, iteration: 0, domain: &dom, ownship: "abe", contacts: &ledger };
    bhv.on_set_param_complete(&ctx);
}

fn set(bhv: &mut dyn Behavior, p: &str, v: &str) {
    let ok = if p == "pwt" { bhv.core_mut().set_param(p, v) } else { bhv.set_param(p, v) };
    assert_eq!(ok, Ok(true), "parameter {p}={v}");
}

/// A BHV_Neural_Network for `file` whose layout matches the network's input size.
fn nn_for(file: &Path, pwt: &str) -> NeuralNetworkBhv {
    let net = Network::load(file).unwrap_or_else(|e| panic!("{e}"));
    let mut b = NeuralNetworkBhv::new(BehaviorCore::new("BHV_Neural_Network", domain()), None);
    set(&mut b, "pwt", pwt);
    set(&mut b, "csv_directory", &file.display().to_string());
    set(&mut b, "swimmer_sectors", "8");
    set(&mut b, "vehicle_sectors", "8");
    set(&mut b, "sense_vehicles", if net.input_size() == 16 { "true" } else { "false" });
    complete(&mut b);
    b
}

fn assert_same_function(got: &IvPFunction, want: &IvPFunction, what: &str) {
    assert_eq!(got.pwt(), want.pwt(), "{what}: pwt");
    assert_eq!(got.domain().vars().len(), 2, "{what}: domain");
    for c in 0..360 {
        for s in 0..31 {
            let (g, w) = (got.eval(&[c, s]), want.eval(&[c, s]));
            assert!(g == w, "{what}: value at ({c},{s}) {g} != {w}");
        }
    }
}

#[test]
fn nn_decision_and_function_match_the_network_golden() {
    let text = read(&learn().join("golden/network_golden.csv"));
    let mut rows = 0;
    let mut files = std::collections::BTreeSet::new();
    for (n, line) in text.lines().enumerate() {
        if line.starts_with('#') || line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 3, "line {}", n + 1);
        let file = learn().join(f[0]);
        files.insert(f[0].to_string());
        let inputs: Vec<&str> = f[1].split(';').collect();
        let out: Vec<f64> = f[2].split(';').map(num).collect();
        let mut b = nn_for(&file, "100");
        assert!(b.policy().is_some(), "{}: network not loaded", file.display());
        // The reading as pSectorSense would post it (here at full precision).
        let reading = inputs.join(",");
        let heading = 12.5 + 37.0 * rows as f64;
        let ipf = run(
            &mut b,
            &[("SECTOR_SENSOR_READING", Value::Str(reading)), ("NAV_HEADING", Value::Num(heading))],
        )
        .unwrap_or_else(|| panic!("line {}: no function", n + 1));
        let (speed, dh, course) = b.last_decision().expect("decision");
        assert_eq!((speed, dh), (out[0], out[1]), "line {}: network output", n + 1);
        assert_eq!(course, angle360(out[1] + heading));
        let want = sensor_objective(&domain(), angle360(out[1] + heading), out[0], 100.0)
            .expect("objective");
        assert_same_function(&ipf, &want, &format!("line {}", n + 1));
        rows += 1;
    }
    assert_eq!(rows, 52);
    assert_eq!(files.len(), 4, "{files:?}");
}

#[test]
fn every_network_file_of_the_mission_loads_and_decides() {
    let mut stack = vec![learn().join("missions/alpha_learn")];
    let mut seen = 0;
    let mut structures = std::collections::BTreeSet::new();
    while let Some(dir) = stack.pop() {
        let rd = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for entry in rd {
            let p = entry.expect("dir entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "csv") {
                let mut b = nn_for(&p, "100");
                let pol = b.policy().unwrap_or_else(|| panic!("{}: not loaded", p.display()));
                structures.insert(pol.network().structure().to_vec());
                let n = pol.network().input_size();
                let reading = vec!["0.25"; n].join(",");
                let f = run(
                    &mut b,
                    &[
                        ("SECTOR_SENSOR_READING", Value::Str(reading)),
                        ("NAV_HEADING", Value::Num(181.0)),
                    ],
                );
                assert!(f.is_some(), "{}: no function", p.display());
                let (speed, dh, _) = b.last_decision().expect("decision");
                assert!((0.0..1.0).contains(&speed) && dh > -180.0 && dh < 180.0);
                seen += 1;
            }
        }
    }
    assert_eq!(seen, 26, "network files found");
    let want: std::collections::BTreeSet<Vec<usize>> =
        [vec![8, 10, 2], vec![8, 10, 5, 2], vec![16, 10, 5, 2]].into_iter().collect();
    assert_eq!(structures, want);
}

/// The coupled rows of zaic_golden.csv: (course summit, speed summit) -> (course, speed, value).
type Summit = (f64, f64);
type GridValues = Vec<(i32, i32, f64)>;

fn coupled_golden() -> Vec<(Summit, GridValues)> {
    let text = read(&learn().join("golden/zaic_golden.csv"));
    let mut out: Vec<(Summit, GridValues)> = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split(',').collect();
        if f[0] != "coupled" {
            continue;
        }
        let key = (num(f[1]), num(f[2]));
        let c = (num(f[3]) + 0.5).floor() as i32;
        let s = (num(f[4]) * 10.0 + 0.5).floor() as i32;
        let v = num(f[5]);
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, vals)) => vals.push((c, s, v)),
            None => out.push((key, vec![(c, s, v)])),
        }
    }
    assert_eq!(out.len(), 3, "coupled summits in zaic_golden.csv");
    out
}

/// 12 significant digits as printed in the golden file.
fn close12(got: f64, want: f64) -> bool {
    (got - want).abs() <= 5e-12 * want.abs().max(1.0)
}

#[test]
fn max_reading_function_matches_the_zaic_golden() {
    for ((course, speed), vals) in coupled_golden() {
        let mut b = MaxReadingBhv::new(BehaviorCore::new("BHV_MaxReading", domain()));
        set(&mut b, "speed", &speed.to_string());
        set(&mut b, "pwt", "300");
        // Highest reading dead ahead: the summit is the current heading.
        let f = run(
            &mut b,
            &[
                ("SECTOR_SENSOR_READING", Value::Str("0.9,0,0,0.2,0,0,0.1,0".into())),
                ("NAV_HEADING", Value::Num(course)),
            ],
        )
        .expect("function");
        assert_eq!(f.pwt(), 300.0);
        for (c, s, v) in &vals {
            let got = f.eval(&[*c, *s]);
            assert!(close12(got, *v), "summit ({course},{speed}) at ({c},{s}): {got} vs {v}");
        }
    }
}

#[test]
fn follow_com_function_matches_the_zaic_golden() {
    for ((course, speed), vals) in coupled_golden() {
        let mut b = FollowComBhv::new(BehaviorCore::new("BHV_FollowCOM", domain()));
        set(&mut b, "speed", &speed.to_string());
        set(&mut b, "swimmer_sectors", "8");
        set(&mut b, "vehicle_sectors", "8");
        set(&mut b, "sense_vehicles", "true");
        // Swimmers only dead ahead (vehicle values are ignored): keep the heading.
        let f = run(
            &mut b,
            &[
                ("SECTOR_SENSOR_READING", Value::Str("0.5,0,0,0,0,0,0,0,0,0,1,0,0,0,0,0".into())),
                ("NAV_HEADING", Value::Num(course)),
            ],
        )
        .expect("function");
        assert_eq!(f.pwt(), 100.0);
        for (c, s, v) in &vals {
            let got = f.eval(&[*c, *s]);
            assert!(close12(got, *v), "summit ({course},{speed}) at ({c},{s}): {got} vs {v}");
        }
    }
}

#[test]
fn follow_com_heads_for_the_weighted_sector_sum() {
    let mut b = FollowComBhv::new(BehaviorCore::new("BHV_FollowCOM", domain()));
    set(&mut b, "speed", "1");
    // Equal readings ahead and on the starboard beam: 45 deg to starboard.
    let f = run(
        &mut b,
        &[
            ("SECTOR_SENSOR_READING", Value::Str("0.5,0,0.5,0,0,0,0,0".into())),
            ("NAV_HEADING", Value::Num(350.0)),
        ],
    )
    .expect("function");
    let want = sensor_objective(&domain(), angle360(45.0 + 350.0), 1.0, 100.0).expect("obj");
    for c in 0..360 {
        for s in 0..31 {
            assert!((f.eval(&[c, s]) - want.eval(&[c, s])).abs() < 1e-9, "({c},{s})");
        }
    }
    // Wrong length (8 expected without vehicle sensing): no function.
    let r = run(
        &mut b,
        &[
            ("SECTOR_SENSOR_READING", Value::Str("0.5,0,0.5,0,0,0,0".into())),
            ("NAV_HEADING", Value::Num(0.0)),
        ],
    );
    assert!(r.is_none());
}

fn temp_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bhv_policy_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write temp file");
    p
}

fn nn_with(file: &str, sectors: &str, sense: &str) -> NeuralNetworkBhv {
    let mut b = NeuralNetworkBhv::new(BehaviorCore::new("BHV_Neural_Network", domain()), None);
    set(&mut b, "csv_directory", file);
    set(&mut b, "swimmer_sectors", sectors);
    set(&mut b, "vehicle_sectors", "8");
    set(&mut b, "sense_vehicles", sense);
    complete(&mut b);
    b
}

fn nn_runs(b: &mut NeuralNetworkBhv, reading: &str) -> bool {
    run(
        b,
        &[("SECTOR_SENSOR_READING", Value::Str(reading.into())), ("NAV_HEADING", Value::Num(0.0))],
    )
    .is_some()
}

#[test]
fn nn_refuses_bad_files_and_readings() {
    let good = learn().join("missions/alpha_learn/net-bv/first-run-gen-63-ind-2.csv");
    let good_s = good.display().to_string();
    let eight = "0,0,0.5,0,0,0,0,0";
    // Loaded: runs; a reading of the wrong length, a bad field or a missing heading: nothing.
    let mut b = nn_with(&good_s, "8", "false");
    assert!(nn_runs(&mut b, eight));
    assert!(!nn_runs(&mut b, "0,0,0.5,0,0,0,0"));
    assert!(!nn_runs(&mut b, "0,0,x,0,0,0,0,0"));
    assert!(run(&mut b, &[("SECTOR_SENSOR_READING", Value::Str(eight.into()))]).is_none());
    // The sensor layout does not match the network input size.
    let mut b = nn_with(&good_s, "8", "true");
    assert!(b.policy().is_none());
    assert!(!nn_runs(&mut b, &format!("{eight},{eight}")));
    // Missing file, empty file, too few weights, bad structure line, bounds count.
    let text = read(&good);
    let lines: Vec<&str> = text.lines().collect();
    let short_w = lines[0].rsplit_once(',').map(|(a, _)| a).unwrap_or("");
    let cases = [
        ("missing.csv".to_string(), None),
        ("empty.csv".to_string(), Some(String::new())),
        ("few.csv".to_string(), Some(format!("{short_w}\n{}\n{}\n", lines[1], lines[2]))),
        ("extra.csv".to_string(), Some(format!("{},0.5\n{}\n{}\n", lines[0], lines[1], lines[2]))),
        ("struct.csv".to_string(), Some(format!("{}\n8,ten,2\n{}\n", lines[0], lines[2]))),
        ("bounds.csv".to_string(), Some(format!("{}\n{}\n0,1,-180\n", lines[0], lines[1]))),
        ("short.csv".to_string(), Some(format!("{}\n", lines[0]))),
    ];
    for (name, content) in cases {
        let path = match content {
            Some(c) => temp_file(&name, &c),
            None => std::env::temp_dir().join("bhv_policy_does_not_exist").join(name.clone()),
        };
        let mut b = nn_with(&path.display().to_string(), "8", "false");
        assert!(b.policy().is_none(), "{name}: loaded");
        assert!(!nn_runs(&mut b, eight), "{name}: produced a function");
    }
    // A trailing CR and further lines are accepted (CRLF file with a comment line).
    let crlf = format!("{}\r\n{}\r\n{}\r\n# Source: test\r\n", lines[0], lines[1], lines[2]);
    let p = temp_file("crlf.csv", &crlf);
    let mut b = nn_with(&p.display().to_string(), "8", "false");
    assert!(b.policy().is_some());
    assert!(nn_runs(&mut b, eight));
}

#[test]
fn nn_failure_is_sticky_as_in_the_original() {
    let good = learn().join("missions/alpha_learn/net-bv/first-run-gen-63-ind-2.csv");
    let mut b = nn_with("/nonexistent/net.csv", "8", "false");
    assert!(b.policy().is_none());
    // An update fixing the path reloads the network, but the failure flag stays set.
    set(&mut b, "csv_directory", &good.display().to_string());
    complete(&mut b);
    assert!(b.policy().is_some());
    assert!(!nn_runs(&mut b, "0,0,0.5,0,0,0,0,0"));
}

#[test]
fn nn_params_are_validated() {
    let mut b = NeuralNetworkBhv::new(BehaviorCore::new("BHV_Neural_Network", domain()), None);
    assert!(b.set_param("swimmer_sectors", "eight").is_err());
    assert!(b.set_param("swimmer_sectors", "-1").is_err());
    assert!(b.set_param("sense_vehicles", "maybe").is_err());
    assert_eq!(b.set_param("no_such_param", "1"), Ok(false));
    assert_eq!(b.set_param("swimmer_sectors", "8.0"), Ok(true));
    assert!(b.check_config().is_ok());
    // Without course/speed in the helm domain the behavior refuses to be built.
    let mut d = IvPDomain::new();
    d.add_var("depth", 0.0, 10.0, 11).expect("depth");
    let b = NeuralNetworkBhv::new(BehaviorCore::new("BHV_Neural_Network", d), None);
    assert!(b.check_config().is_err());
}

#[test]
fn sensor_behaviors_need_course_and_speed_in_the_helm_domain() {
    let mut course_only = IvPDomain::new();
    course_only.add_var("course", 0.0, 359.0, 360).expect("course");
    let mut wider = domain();
    wider.add_var("depth", 0.0, 10.0, 11).expect("depth");
    for (dom, ok) in [(course_only, false), (wider, true), (domain(), true)] {
        let behaviors: Vec<Box<dyn Behavior>> = vec![
            Box::new(NeuralNetworkBhv::new(
                BehaviorCore::new("BHV_Neural_Network", dom.clone()),
                None,
            )),
            Box::new(FollowComBhv::new(BehaviorCore::new("BHV_FollowCOM", dom.clone()))),
            Box::new(MaxReadingBhv::new(BehaviorCore::new("BHV_MaxReading", dom.clone()))),
        ];
        for b in behaviors {
            let r = b.check_config();
            assert_eq!(r.is_ok(), ok, "{} on {}: {r:?}", b.core().kind(), dom.to_moos_string());
            if let Err(e) = r {
                assert!(e.to_string().contains("needs a helm domain with course and speed"), "{e}");
            }
        }
    }
}
