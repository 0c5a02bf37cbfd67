//! Shared helpers of the `core_*` tests: golden-data location and a small CSV reader.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use ivp_functions::{Bound, IvPBox, IvPDomain, PdMap};

/// Directory of the IvP golden vectors; fails the test if it is missing.
pub(crate) fn golden_dir() -> PathBuf {
    mmocic_tests::data_path("ivp-golden")
}

/// Read a golden CSV of `ivp-golden` into header + rows.
pub(crate) fn read_csv(name: &str) -> (Vec<String>, Vec<Vec<String>>) {
    mmocic_tests::csv::read(Path::new("ivp-golden").join(name))
}

/// Rows as maps column -> value.
pub(crate) fn read_csv_maps(name: &str) -> Vec<HashMap<String, String>> {
    mmocic_tests::csv::read_maps(Path::new("ivp-golden").join(name))
}

/// Domain of every case in cases.csv (with the documented replacement for `hdg_bad_domain`).
pub(crate) fn case_domains() -> HashMap<String, IvPDomain> {
    let mut m = HashMap::new();
    for r in read_csv_maps("cases.csv") {
        let case = r["case"].clone();
        let dom = if case == "hdg_bad_domain" {
            "course,0,359,360".to_string()
        } else {
            r["domain"].clone()
        };
        let d = IvPDomain::from_moos_string(&dom).unwrap_or_else(|e| panic!("case {case}: {e}"));
        m.insert(case, d);
    }
    m
}

/// Exact pieces of every case from pieces.csv, as piece maps on the case domains (default gel).
pub(crate) fn golden_pdmaps() -> Vec<(String, PdMap)> {
    let doms = case_domains();
    let mut order: Vec<String> = Vec::new();
    let mut pieces: HashMap<String, Vec<IvPBox>> = HashMap::new();
    for r in read_csv_maps("pieces.csv") {
        let case = r["case"].clone();
        let mut bounds = vec![];
        for d in ["d0", "d1"] {
            if r[&format!("{d}_lo")].is_empty() {
                continue;
            }
            let g = |k: &str| r[&format!("{d}_{k}")].parse::<i32>().unwrap();
            bounds.push(Bound {
                lo: g("lo"),
                hi: g("hi"),
                lo_incl: g("lo_incl") == 1,
                hi_incl: g("hi_incl") == 1,
            });
        }
        let n = bounds.len() + 1;
        let w: Vec<f64> =
            ["w0", "w1", "w2"][..n].iter().map(|k| r[*k].parse::<f64>().unwrap()).collect();
        if !pieces.contains_key(&case) {
            order.push(case.clone());
        }
        pieces.entry(case).or_default().push(IvPBox::new(bounds, 1, w).unwrap());
    }
    order
        .into_iter()
        .map(|c| {
            let d = doms[&c].clone();
            let m = PdMap::new(d, pieces.remove(&c).unwrap()).unwrap();
            (c, m)
        })
        .collect()
}

/// `|a - b| <= tol * max(1, |a|, |b|)`.
pub(crate) fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1f64.max(a.abs()).max(b.abs())
}
