//! Golden tests of the CPA engine against MOOS-IvP outputs
//! (`moos-ivp/golden/cpa_engine_cases.csv`, `cpa_scenarios.txt`).

mod core_common;

use behaviors::cpa::CpaEngine;
use core_common::{close_printed, read_golden};

fn decimals(s: &str) -> i32 {
    s.split('.').nth(1).map(|f| f.len() as i32).unwrap_or(0)
}

#[test]
fn cpa_engine_cases_all_rows_all_columns() {
    let text = read_golden("moos-ivp/golden/cpa_engine_cases.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("column {name} missing"))
    };
    let names = [
        "cpa",
        "tcpa",
        "roc",
        "bng_rate",
        "os_fore",
        "os_aft",
        "os_port",
        "os_star",
        "crosses_bow",
        "crosses_stern",
        "crosses_bow_dist",
        "crosses_stern_dist",
        "passes",
        "passes_port",
        "passes_star",
        "passes_port_dist",
        "passes_star_dist",
        "range_gamma",
        "range_epsilon",
        "cn_spd_in_os_pos",
    ];
    let mut rows = 0;
    let mut failures = Vec::new();
    for (ln, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), header.len(), "line {}", ln + 2);
        let v = |name: &str| -> f64 { f[col(name)].parse().expect("number") };
        let e = CpaEngine::new(v("cnx"), v("cny"), v("cnh"), v("cnv"), v("osx"), v("osy"));
        let (h, mut s, tol) = (v("eval_crs"), v("eval_spd"), v("tol"));
        // Rows that evaluate the *current* ownship heading (eval_crs == osh,
        // one in three, non-integer) were evaluated at the current speed
        // osv; the eval_spd column prints it rounded to one decimal only.
        if h == v("osh") {
            assert!((s - v("osv")).abs() <= 0.05 + 1e-9, "case {}: eval_spd vs osv", f[0]);
            s = v("osv");
        }
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        let got = [
            e.eval_cpa(h, s, tol),
            e.eval_time_cpa(h, s),
            e.eval_roc(h, s),
            e.bearing_rate(h, s),
            b(e.os_fore_of_cn()),
            b(e.os_aft_of_cn()),
            b(e.os_port_of_cn()),
            b(e.os_star_of_cn()),
            b(e.crosses_bow(h, s)),
            b(e.crosses_stern(h, s)),
            e.crosses_bow_dist(h, s),
            e.crosses_stern_dist(h, s),
            b(e.passes_port_or_star(h, s)),
            b(e.passes_port(h, s)),
            b(e.passes_star(h, s)),
            e.passes_port_dist(h, s),
            e.passes_star_dist(h, s),
            e.range_gamma(),
            e.range_epsilon(),
            e.cn_spd_in_os_pos(),
        ];
        for (name, g) in names.iter().zip(got) {
            let raw = f[col(name)];
            let want: f64 = raw.parse().expect("number");
            if !close_printed(g, want, decimals(raw)) {
                failures.push(format!("case {} {name}: got {g:.12} want {raw}", f[0]));
            }
        }
        rows += 1;
    }
    assert_eq!(rows, 400, "expected 400 golden rows");
    assert!(failures.is_empty(), "{} mismatches:\n{}", failures.len(), failures.join("\n"));
}

/// Parses `key=value` tokens of a scenario line.
fn kv(line: &str) -> Vec<(String, String)> {
    line.split_whitespace()
        .filter_map(|t| t.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn cpa_scenarios_all_quantities() {
    let text = read_golden("moos-ivp/golden/cpa_scenarios.txt");
    let mut blocks: Vec<Vec<&str>> = Vec::new();
    for line in text.lines() {
        if line.starts_with("## ") {
            blocks.push(vec![line]);
        } else if let Some(b) = blocks.last_mut() {
            b.push(line);
        }
    }
    assert_eq!(blocks.len(), 3, "three scenarios expected");
    let mut checked = 0;
    for b in &blocks {
        // "## CPA scenario NAME: os=(x,y) h=H v=V  cn=(x,y) h=H v=V"
        let head = b[0];
        let nums: Vec<f64> = head
            .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
            .filter(|t| !t.is_empty() && *t != "-" && *t != ".")
            .filter_map(|t| t.parse().ok())
            .collect();
        let (osx, osy, osh, osv, cnx, cny, cnh, cnv) =
            (nums[0], nums[1], nums[2], nums[3], nums[4], nums[5], nums[6], nums[7]);
        let e = CpaEngine::new(cnx, cny, cnh, cnv, osx, osy);
        let r = CpaEngine::new(osx, osy, osh, osv, cnx, cny);
        let mut check = |name: &str, got: f64, raw: &str| {
            let want: f64 = raw.parse().expect("number");
            assert!(close_printed(got, want, decimals(raw)), "{head}: {name} got {got} want {raw}");
            checked += 1;
        };
        let b01 = |x: bool| if x { 1.0 } else { 0.0 };
        let mut table_speeds: Option<Vec<f64>> = None;
        for line in &b[1..] {
            let t = line.trim_start();
            if let Some(rest) = t.strip_prefix("crs=") {
                let (crs, vals) = rest.split_once(':').expect("row");
                let crs: f64 = crs.trim().parse().expect("crs");
                let vals: Vec<&str> = vals.split_whitespace().collect();
                // The table's speed columns are 0, 0.5, 1, 1.5, 2, 3 m/s (found by
                // inversion; behaviors.md §2 calls the crs=90 column-2 value
                // "(90°, 1.2)", but it is (90°, 1.0)).
                let speeds = table_speeds.get_or_insert_with(|| vec![0.0, 0.5, 1.0, 1.5, 2.0, 3.0]);
                for (s, raw) in speeds.iter().zip(vals) {
                    check("cpa table", e.eval_cpa(crs, *s, 120.0), raw);
                }
                continue;
            }
            for (k, v) in kv(line) {
                let got = match k.as_str() {
                    "range" => e.range(),
                    "os_cn_rel_bng" => e.ownship_contact_rel_bearing(osh),
                    "cn_os_rel_bng" => e.cn_os_rel_bearing(),
                    "os_cn_abs_bng" => e.os_cn_abs_bearing(),
                    "cpa(tol" => continue,
                    "timeCPA" => e.eval_time_cpa(osh, osv),
                    "roc" => e.eval_roc(osh, osv),
                    "bearingRate" => e.bearing_rate(osh, osv),
                    "contactRate" => r.bearing_rate(cnh, cnv),
                    "os_fore_of_cn" => b01(e.os_fore_of_cn()),
                    "os_aft_of_cn" => b01(e.os_aft_of_cn()),
                    "os_port_of_cn" => b01(e.os_port_of_cn()),
                    "os_star_of_cn" => b01(e.os_star_of_cn()),
                    "cn_fore_of_os" => b01(r.os_fore_of_cn()),
                    "cn_aft_of_os" => b01(r.os_aft_of_cn()),
                    "cn_port_of_os" => b01(r.os_port_of_cn()),
                    "cn_star_of_os" => b01(r.os_star_of_cn()),
                    "range_gamma" => e.range_gamma(),
                    "range_epsilon" => e.range_epsilon(),
                    "cn_spd_in_os_pos" => e.cn_spd_in_os_pos(),
                    _ => continue,
                };
                check(&k, got, &v);
            }
            if t.starts_with("cpa(tol=120") {
                let v =
                    t.split("hdg/spd)=").nth(1).expect("cpa").split_whitespace().next().expect("v");
                check("cpa current", e.eval_cpa(osh, osv, 120.0), v);
            }
            if t.starts_with("os_crosses_cn_bow=") || t.starts_with("cn_crosses_os_bow=") {
                let eng = if t.starts_with("os_") { (&e, osh, osv) } else { (&r, cnh, cnv) };
                let (en, h, s) = eng;
                let toks: Vec<&str> = t.split_whitespace().collect();
                let val = |i: usize| toks[i].split('=').nth(1).expect("kv");
                check("crosses_bow", b01(en.crosses_bow(h, s)), val(0));
                check("crosses_stern", b01(en.crosses_stern(h, s)), val(1));
                check("bow_dist", en.crosses_bow_dist(h, s), val(2));
                check("passes", b01(en.passes_port_or_star(h, s)), val(3));
                check("passes_port", b01(en.passes_port(h, s)), val(4));
                check("passes_star", b01(en.passes_star(h, s)), val(5));
            }
            if t.starts_with("absRelBearing") {
                let toks: Vec<&str> = t.split_whitespace().collect();
                let a = toks[1].split('=').nth(1).expect("kv");
                let c = toks[2].split('=').nth(1).expect("kv");
                check(
                    "absRel os->cn",
                    behaviors::geom::abs_rel_bearing(osx, osy, osh, cnx, cny),
                    a,
                );
                check(
                    "absRel cn->os",
                    behaviors::geom::abs_rel_bearing(cnx, cny, cnh, osx, osy),
                    c,
                );
            }
        }
    }
    assert!(checked > 150, "only {checked} values checked");
}
