//! Policy network golden tests: every network CSV of moos-ivp-learn loads,
//! `golden/network_golden.csv` is reproduced bit-exactly, files re-write
//! byte-identically, malformed files give line-precise errors.

mod core_common;

use behaviors::network::{Network, NetworkFileError, WeightFormat};
use core_common::{data_root, read_golden};
use std::path::{Path, PathBuf};

fn all_csvs(dir: &Path, out: &mut Vec<PathBuf>) {
    let rd =
        std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    for e in rd {
        let p = e.expect("dir entry").path();
        if p.is_dir() {
            all_csvs(&p, out);
        } else if p.extension().is_some_and(|x| x == "csv") {
            out.push(p);
        }
    }
}

#[test]
fn every_network_file_loads_with_expected_structure() {
    let root = data_root().join("moos-ivp-learn/missions");
    let mut files = Vec::new();
    all_csvs(&root, &mut files);
    assert!(files.len() >= 25, "expected the network CSVs under {}", root.display());
    let mut seen = std::collections::BTreeSet::new();
    for f in &files {
        let net = Network::load(f).unwrap_or_else(|e| panic!("{e}"));
        let name = f.to_string_lossy();
        let expected: &[usize] = if name.contains("first-run") {
            &[8, 10, 2]
        } else if name.contains("2025_09") || name.contains("mike") || name.contains("16sectors") {
            &[16, 10, 5, 2]
        } else {
            &[8, 10, 5, 2]
        };
        assert_eq!(net.structure(), expected, "{name}");
        assert_eq!(net.bounds(), &[[0.0, 1.0], [-180.0, 180.0]], "{name}");
        seen.insert(net.structure().to_vec());
        // genome <-> weights mapping
        let again = Network::from_genome(net.structure(), net.genome()).expect("genome");
        assert_eq!(again.genome(), net.genome());
    }
    assert_eq!(seen.len(), 3, "structures 8-10-2, 8-10-5-2, 16-10-5-2");
}

#[test]
fn network_golden_bit_exact() {
    let text = read_golden("moos-ivp-learn/golden/network_golden.csv");
    let mut rows = 0;
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 3, "{line}");
        let path = data_root().join("moos-ivp-learn").join(f[0]);
        let net = Network::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let inputs: Vec<f64> = f[1].split(';').map(|v| v.parse().expect("input")).collect();
        let want: Vec<f64> = f[2].split(';').map(|v| v.parse().expect("output")).collect();
        let got = net.forward(&inputs).expect("forward");
        assert_eq!(got.len(), 2);
        for (g, w) in got.iter().zip(&want) {
            assert!(
                g.to_bits() == w.to_bits() || (*g == 0.0 && *w == 0.0),
                "{}: got {g:?} want {w:?}",
                f[0]
            );
        }
        let p = net.policy(&inputs).expect("policy");
        assert_eq!((p.speed, p.delta_heading), (got[0], got[1]));
        rows += 1;
    }
    assert_eq!(rows, 52, "13 inputs x 4 files");
}

#[test]
fn trainer_files_rewrite_byte_identically() {
    let root = data_root().join("moos-ivp-learn/missions/alpha_learn/net-bv");
    let mut files = Vec::new();
    all_csvs(&root, &mut files);
    let mut checked = 0;
    for f in &files {
        let orig = std::fs::read_to_string(f).expect("read");
        let net = Network::load(f).expect("load");
        let out = net.to_csv_string(WeightFormat::Fixed3);
        let norm = |s: &str| s.replace("\r\n", "\n");
        assert_eq!(norm(&out).trim_end(), norm(&orig).trim_end(), "{}", f.display());
        checked += 1;
    }
    assert!(checked >= 20);
    // Full-precision files round-trip by value.
    let p = data_root().join("moos-ivp-learn/missions/alpha_learn/neural_network_config.csv");
    let net = Network::load(&p).expect("load");
    let back = Network::parse_csv(&net.to_csv_string(WeightFormat::Full), "mem").expect("reparse");
    assert_eq!(back, net);
    let orig = std::fs::read_to_string(&p).expect("read");
    assert_eq!(
        net.to_csv_string(WeightFormat::Full).trim_end(),
        orig.replace("\r\n", "\n").trim_end()
    );
}

#[test]
fn write_and_load_file() {
    let g: Vec<f64> = (0..237).map(|i| ((i * 7919) % 1000) as f64 / 250.0 - 2.0).collect();
    let net = Network::from_genome(&[16, 10, 5, 2], &g).expect("net");
    let dir = std::env::temp_dir().join(format!("behaviors_core_network_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let p = dir.join("neural_network_abe1.csv");
    net.write(&p, WeightFormat::Fixed3).expect("write");
    let back = Network::load(&p).expect("load");
    for (a, b) in back.genome().iter().zip(net.genome()) {
        assert!((a - b).abs() <= 0.0005 + 1e-12);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn err_of(text: &str) -> String {
    match Network::parse_csv(text, "bad.csv") {
        Ok(_) => panic!("expected an error for {text:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn malformed_files_report_line_and_reason() {
    let w112 = vec!["0.1"; 112].join(",");
    let ok = format!("{w112}\n8,10,2\n0,1,-180,180\n");
    assert!(Network::parse_csv(&ok, "ok.csv").is_ok());

    let e = err_of("");
    assert!(e.starts_with("bad.csv:1:") && e.contains("empty"), "{e}");
    let e = err_of(&format!("{w112}\n8,10,2\n"));
    assert!(e.starts_with("bad.csv:3:") && e.contains("bounds"), "{e}");
    let e = err_of(&format!("{},x\n8,10,2\n0,1,-180,180\n", vec!["0.1"; 111].join(",")));
    assert!(e.starts_with("bad.csv:1:") && e.contains("field 112"), "{e}");
    let e = err_of(&format!("{w112},0.2\n8,10,2\n0,1,-180,180\n"));
    assert!(e.starts_with("bad.csv:1:") && e.contains("112") && e.contains("113"), "{e}");
    let e = err_of(&format!("{w112}\n8,ten,2\n0,1,-180,180\n"));
    assert!(e.starts_with("bad.csv:2:") && e.contains("field 2"), "{e}");
    let e = err_of(&format!("{w112}\n8,112\n0,1,-180,180\n"));
    assert!(e.starts_with("bad.csv:2:") && e.contains("at least"), "{e}");
    let e = err_of(&format!("{w112}\n8,10,2\n0,1,-180\n"));
    assert!(e.starts_with("bad.csv:3:") && e.contains("bounds size"), "{e}");
    let e = err_of(&format!("{w112}\n8,10,2\n0,1,-180,inf\n"));
    assert!(e.starts_with("bad.csv:3:") && e.contains("not finite"), "{e}");
    match Network::load("/nonexistent/neural_network_abe9.csv") {
        Err(NetworkFileError::Io { file, .. }) => assert!(file.contains("abe9")),
        other => panic!("expected Io error, got {other:?}"),
    }
}

#[test]
fn issue_18_max_layer_width_a_huge_structure_in_a_file_is_an_error_not_an_overflow() {
    // 1e9-wide and 2^62-wide layers: the weight count saturates instead of overflowing, and
    // the file's three weights do not match it.
    for structure in ["16,1000000000,2", "16,4611686018427387904,4611686018427387904,2"] {
        let text = format!("0.1,0.2,0.3\n{structure}\n0,1,-180,180\n");
        let e = Network::parse_csv(&text, "wide.csv").expect_err("must fail").to_string();
        assert!(e.contains("wide.csv"), "{e}");
    }
}
