//! Conformance of the builders against the MOOS-IvP golden vectors in `shared/data`:
//! `ivp-golden/{cases,pieces,zaic_values,values2d}.csv` and
//! `moos-ivp-learn/golden/zaic_golden.csv`. A missing data file fails the test.

use std::collections::BTreeMap;

use ivp_functions::builders::{
    couple, AofNative, Reflector, ZaicHdg, ZaicHeq, ZaicLeq, ZaicPeak, ZaicSpd, ZaicVector,
};
use ivp_functions::{IvPDomain, IvPFunction};

/// The data rows of a golden CSV whose first line is its header.
fn csv(rel: &str) -> Vec<Vec<String>> {
    mmocic_tests::csv::read(rel).1
}

fn f(s: &str) -> f64 {
    s.trim().parse().unwrap_or_else(|_| panic!("not a number: '{s}'"))
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

fn domain(s: &str) -> IvPDomain {
    IvPDomain::from_moos_string(s).unwrap_or_else(|e| panic!("bad domain '{s}': {e}"))
}

fn kv(s: &str) -> BTreeMap<String, String> {
    s.split(';')
        .filter_map(|p| p.split_once('='))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect()
}

fn num(m: &BTreeMap<String, String>, k: &str) -> f64 {
    f(m.get(k).unwrap_or_else(|| panic!("missing parameter {k}")))
}

fn boolean(m: &BTreeMap<String, String>, k: &str) -> bool {
    m.get(k).map(|v| v == "true").unwrap_or(false)
}

fn peak_single(dom: &IvPDomain, var: &str, p: [f64; 6], wrap: bool) -> IvPFunction {
    let mut z = ZaicPeak::new(dom, var).unwrap();
    z.set_params(p[0], p[1], p[2], p[3], p[4], p[5], 0).unwrap();
    z.set_value_wrap(wrap);
    z.extract().unwrap()
}

/// Course function of BHV_Waypoint's "zaic" mode (two summed components).
fn wpt_course(dom: &IvPDomain, rel_ang: f64, heading: f64) -> IvPFunction {
    let mut z = ZaicPeak::new(dom, "course").unwrap();
    z.set_params(rel_ang, 0.0, 180.0, 50.0, 0.0, 100.0, 0).unwrap();
    let ix = z.add_component();
    z.set_params(heading, 30.0, 180.0, 5.0, 0.0, 20.0, ix).unwrap();
    z.set_value_wrap(true);
    z.extract_with(false).unwrap()
}

/// The AOF_Bump of the reflector cases.
fn bump(c0: f64, s0: f64, sc: f64, ss: f64, range: f64) -> impl Fn(&[f64]) -> f64 {
    move |v: &[f64]| {
        let ad = (v[0] - c0).abs();
        let dc = if ad < 360.0 - ad { ad } else { 360.0 - ad };
        let ds = v[1] - s0;
        range * (-((dc * dc) / (2.0 * sc * sc) + (ds * ds) / (2.0 * ss * ss))).exp()
    }
}

/// Build the function of one cases.csv row; Err(reason) if the row cannot be interpreted.
fn build_case(case: &str, builder: &str, dom_s: &str, params: &str) -> Result<IvPFunction, String> {
    let dom = domain(dom_s);
    let var = dom.var_name(0).to_string();
    match builder {
        "ZAIC_PEAK" if params.contains("component0") => {
            let mut z = ZaicPeak::new(&dom, &var).map_err(|e| e.to_string())?;
            let mut maxval = true;
            for (i, part) in params.split('|').enumerate() {
                let part = part.trim();
                if let Some(rest) = part.strip_prefix(&format!("component{i}:")) {
                    let m = kv(rest);
                    let ix = if i == 0 { 0 } else { z.add_component() };
                    z.set_params(
                        num(&m, "summit"),
                        num(&m, "peakwidth"),
                        num(&m, "basewidth"),
                        num(&m, "summitdelta"),
                        num(&m, "minutil"),
                        num(&m, "maxutil"),
                        ix,
                    )
                    .map_err(|e| e.to_string())?;
                } else {
                    let m = kv(part);
                    z.set_value_wrap(boolean(&m, "value_wrap"));
                    maxval = !m.get("extract_maxval").is_some_and(|v| v.starts_with("false"));
                }
            }
            z.extract_with(maxval).map_err(|e| e.to_string())
        }
        "ZAIC_PEAK" => {
            let m = kv(params);
            let mut z = ZaicPeak::new(&dom, &var).map_err(|e| e.to_string())?;
            z.set_summit(num(&m, "summit"), 0).unwrap();
            z.set_peak_width(num(&m, "peakwidth"), 0).unwrap();
            z.set_base_width(num(&m, "basewidth"), 0).unwrap();
            z.set_min_max_util(num(&m, "minutil"), num(&m, "maxutil"), 0).unwrap();
            z.set_summit_delta(num(&m, "summitdelta"), 0).unwrap();
            z.set_value_wrap(boolean(&m, "value_wrap"));
            z.set_summit_insist(boolean(&m, "summit_insist"));
            z.extract().map_err(|e| e.to_string())
        }
        "ZAIC_HDG" => {
            let m = kv(params);
            let mut z = ZaicHdg::new(&dom, &var).map_err(|e| e.to_string())?;
            let r = z.set_params(
                num(&m, "summit"),
                num(&m, "lowdelta"),
                num(&m, "highdelta"),
                num(&m, "lowdelta_util"),
                num(&m, "highdelta_util"),
                num(&m, "lminutil"),
                num(&m, "hminutil"),
                num(&m, "maxutil"),
            );
            let want_ok = num(&m, "setParams_ok") == 1.0;
            if r.is_ok() != want_ok {
                return Err(format!("{case}: setParams ok={} expected {want_ok}", r.is_ok()));
            }
            if case == "hdg_bad_domain" && !z.domain_replaced() {
                return Err("domain was not replaced".into());
            }
            z.extract().map_err(|e| e.to_string())
        }
        "ZAIC_SPD" => {
            let m = kv(params);
            let mut z = ZaicSpd::new(&dom, &var).map_err(|e| e.to_string())?;
            let adj = z
                .set_params(
                    num(&m, "med_spd"),
                    num(&m, "low_spd"),
                    num(&m, "hgh_spd"),
                    num(&m, "low_spd_util"),
                    num(&m, "hgh_spd_util"),
                    num(&m, "min_spd_util"),
                    num(&m, "max_spd_util"),
                    num(&m, "max_util"),
                )
                .map_err(|e| e.to_string())?;
            let want = num(&m, "setParams_return") == 1.0;
            if adj != want {
                return Err(format!("{case}: setParams returned {adj}, MOOS-IvP {want}"));
            }
            z.extract().map_err(|e| e.to_string())
        }
        "ZAIC_LEQ" | "ZAIC_HEQ" => {
            let m = kv(params);
            macro_rules! go {
                ($t:ty) => {{
                    let mut z = <$t>::new(&dom, &var).map_err(|e| e.to_string())?;
                    z.set_summit(num(&m, "summit")).unwrap();
                    z.set_basewidth(num(&m, "basewidth")).unwrap();
                    z.set_summit_delta(num(&m, "summit_delta")).unwrap();
                    z.set_min_max_util(num(&m, "minutil"), num(&m, "maxutil")).unwrap();
                    z.extract().map_err(|e| e.to_string())
                }};
            }
            if builder == "ZAIC_LEQ" {
                go!(ZaicLeq)
            } else {
                go!(ZaicHeq)
            }
        }
        "ZAIC_Vector" => {
            let m = kv(params);
            let list = |k: &str| -> Vec<f64> {
                let v = m.get(k).unwrap();
                let v = v.split_whitespace().next().unwrap_or("");
                v.split(',').map(f).collect()
            };
            let mut z = ZaicVector::new(&dom, &var).map_err(|e| e.to_string())?;
            z.set_domain_vals(&list("domain_vals")).map_err(|e| e.to_string())?;
            z.set_range_vals(&list("range_vals")).map_err(|e| e.to_string())?;
            z.extract().map_err(|e| e.to_string())
        }
        "OF_Coupler" => match case {
            "coupled_nn" => {
                let c = peak_single(&dom, "course", [350.0, 10.0, 10.0, 60.0, 20.0, 100.0], true);
                let s = peak_single(&dom, "speed", [1.5, 0.1, 0.1, 60.0, 20.0, 100.0], false);
                couple(c, s, 50.0, 50.0).map_err(|e| e.to_string())
            }
            "coupled_wpt" => {
                let c = wpt_course(&dom, 45.0, 90.0);
                let s = peak_single(&dom, "speed", [1.2, 0.6, 1.6, 20.0, 0.0, 100.0], false);
                couple(c, s, 50.0, 50.0).map_err(|e| e.to_string())
            }
            _ => Err("unknown coupler case".into()),
        },
        "OF_Reflector" => {
            let inner = params
                .split_once('{')
                .and_then(|(_, r)| r.split_once('}'))
                .map(|(a, _)| a)
                .ok_or("no AOF parameters")?;
            let m = kv(inner);
            let pstr = params
                .split_once("params='")
                .and_then(|(_, r)| r.split_once('\''))
                .map(|(a, _)| a)
                .ok_or("no params string")?;
            let want: usize = params
                .split_once("pieces=")
                .and_then(|(_, r)| r.split_whitespace().next())
                .ok_or("no piece count")?
                .parse()
                .map_err(|_| "bad piece count")?;
            let aof = AofNative(bump(
                num(&m, "c0"),
                num(&m, "s0"),
                num(&m, "sc"),
                num(&m, "ss"),
                num(&m, "range"),
            ));
            let mut r = Reflector::new(&dom).map_err(|e| e.to_string())?;
            r.set_params(pstr).map_err(|e| e.to_string())?;
            let n = r.create_count(&aof).map_err(|e| e.to_string())?;
            if n != want {
                return Err(format!("create() gave {n} pieces, MOOS-IvP {want}"));
            }
            r.build(&aof, true).map_err(|e| e.to_string())
        }
        _ => Err(format!("unknown builder {builder}")),
    }
}

type Built = Vec<(String, Result<IvPFunction, String>)>;

fn all_cases() -> Built {
    let rows = csv("ivp-golden/cases.csv");
    assert!(!rows.is_empty(), "cases.csv has no case");
    let mut out = Vec::new();
    for r in rows {
        assert_eq!(r.len(), 4, "cases.csv row {r:?}");
        let built = build_case(&r[0], &r[1], &r[2], &r[3]);
        out.push((r[0].clone(), built));
    }
    out
}

#[test]
fn every_case_builds() {
    let cases = all_cases();
    let failed: Vec<String> =
        cases.iter().filter_map(|(c, r)| r.as_ref().err().map(|e| format!("{c}: {e}"))).collect();
    assert!(failed.is_empty(), "cases that could not be built:\n{}", failed.join("\n"));
}

#[test]
fn pieces_match_golden() {
    let cases = all_cases();
    let rows = csv("ivp-golden/pieces.csv");
    let mut by_case: BTreeMap<String, Vec<Vec<String>>> = BTreeMap::new();
    for r in rows {
        by_case.entry(r[0].clone()).or_default().push(r);
    }
    let mut problems = Vec::new();
    let mut checked = 0;
    for (case, built) in &cases {
        let Ok(func) = built else {
            problems.push(format!("{case}: not built"));
            continue;
        };
        let Some(want) = by_case.get(case) else {
            problems.push(format!("{case}: no rows in pieces.csv"));
            continue;
        };
        let boxes = func.pdmap().boxes();
        if boxes.len() != want.len() {
            problems.push(format!("{case}: {} pieces, golden {}", boxes.len(), want.len()));
            continue;
        }
        for (i, (b, w)) in boxes.iter().zip(want).enumerate() {
            assert_eq!(f(&w[1]) as usize, i, "{case}: pieces.csv order");
            let dim = b.dim();
            let mut bad = false;
            for d in 0..dim {
                let base = 2 + 4 * d;
                let bd = b.bound(d);
                if bd.lo != f(&w[base]) as i32
                    || bd.hi != f(&w[base + 1]) as i32
                    || bd.lo_incl != (w[base + 2] == "1")
                    || bd.hi_incl != (w[base + 3] == "1")
                {
                    bad = true;
                }
            }
            let gw: Vec<f64> = w[10..].iter().filter(|s| !s.is_empty()).map(|s| f(s)).collect();
            if gw.len() != b.weights().len()
                || gw.iter().zip(b.weights()).any(|(g, m)| !close(*m, *g, 1e-9))
            {
                bad = true;
            }
            if bad {
                problems.push(format!(
                    "{case} piece {i}: got {:?} {:?}, golden {:?}",
                    b.bounds(),
                    b.weights(),
                    &w[2..]
                ));
            }
        }
        checked += 1;
    }
    assert!(problems.is_empty(), "{} mismatches:\n{}", problems.len(), problems.join("\n"));
    assert_eq!(checked, cases.len());
}

#[test]
fn zaic_values_match_golden() {
    let cases = all_cases();
    let funcs: BTreeMap<&str, &IvPFunction> =
        cases.iter().filter_map(|(c, r)| r.as_ref().ok().map(|f| (c.as_str(), f))).collect();
    let rows = csv("ivp-golden/zaic_values.csv");
    assert!(rows.len() > 1000);
    let mut problems = Vec::new();
    for r in &rows {
        let Some(func) = funcs.get(r[0].as_str()) else {
            problems.push(format!("{}: not built", r[0]));
            continue;
        };
        let ix = f(&r[1]) as i32;
        let want = f(&r[3]);
        let cover = f(&r[4]) as usize;
        let got = func.eval(&[ix]);
        let got_cover = func.pdmap().covering_count(&[ix]);
        if !close(got, want, 1e-9) || got_cover != cover {
            problems.push(format!("{} ix {ix}: {got} ({got_cover}) vs {want} ({cover})", r[0]));
        }
    }
    assert!(problems.is_empty(), "{} mismatches:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn values2d_match_golden() {
    let cases = all_cases();
    let funcs: BTreeMap<&str, &IvPFunction> =
        cases.iter().filter_map(|(c, r)| r.as_ref().ok().map(|f| (c.as_str(), f))).collect();
    let rows = csv("ivp-golden/values2d.csv");
    assert!(rows.len() > 1000);
    let mut problems = Vec::new();
    for r in &rows {
        let Some(func) = funcs.get(r[0].as_str()) else {
            problems.push(format!("{}: not built", r[0]));
            continue;
        };
        let p = [f(&r[1]) as i32, f(&r[2]) as i32];
        let want = f(&r[5]);
        let covered = r[6] == "1";
        let got = func.pdmap().eval_covered(&p);
        if got.is_some() != covered || !close(got.unwrap_or(0.0), want, 1e-9) {
            problems.push(format!("{} {:?}: {got:?} vs {want} (covered {covered})", r[0], p));
        }
    }
    assert!(problems.is_empty(), "{} mismatches:\n{}", problems.len(), problems.join("\n"));
}

#[test]
fn nn_behavior_zaics_match_moos_ivp_learn_golden() {
    let rows = mmocic_tests::csv::read_rows("moos-ivp-learn/golden/zaic_golden.csv");
    assert!(rows.len() > 10000);
    let dom = domain("course,0,359,360:speed,0,3,31");
    let mut cache: BTreeMap<(String, String, &str), IvPFunction> = BTreeMap::new();
    let mut problems = Vec::new();
    let mut kinds = BTreeMap::new();
    for r in &rows {
        let (kind, sc, ss) = (r[0].as_str(), r[1].clone(), r[2].clone());
        *kinds.entry(kind.to_string()).or_insert(0) += 1;
        let key_kind = match kind {
            "course1d" => "course1d",
            "speed1d" => "speed1d",
            "coupled" => "coupled",
            other => panic!("unknown kind {other}"),
        };
        let func = cache.entry((sc.clone(), ss.clone(), key_kind)).or_insert_with(|| {
            let c = peak_single(&dom, "course", [f(&sc), 10.0, 10.0, 60.0, 20.0, 100.0], true);
            let s = peak_single(&dom, "speed", [f(&ss), 0.1, 0.1, 60.0, 20.0, 100.0], false);
            match key_kind {
                "course1d" => c,
                "speed1d" => s,
                _ => couple(c, s, 50.0, 50.0).unwrap(),
            }
        });
        let ci = || (f(&r[3]) + 0.5).floor() as i32;
        let si = || (f(&r[4]) * 10.0 + 0.5).floor() as i32;
        let want = f(&r[5]);
        let got = match key_kind {
            "course1d" => func.eval(&[ci()]),
            "speed1d" => func.eval(&[si()]),
            _ => func.eval(&[ci(), si()]),
        };
        // The file carries 12 significant digits (relative error <= 5e-12).
        if !close(got, want, 1e-9) {
            problems.push(format!("{r:?}: got {got}"));
        }
    }
    assert_eq!(kinds.len(), 3, "kinds seen: {kinds:?}");
    assert!(problems.is_empty(), "{} mismatches:\n{}", problems.len(), problems.join("\n"));
}
