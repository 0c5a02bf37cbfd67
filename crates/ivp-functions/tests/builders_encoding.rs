//! End to end: functions made by the builders, encoded with the core encoder, must equal the
//! MOOS-IvP strings of `shared/data/ivp-golden/encoder.csv` byte for byte. This also checks the
//! reflector's gel box (the `G` field).

use std::collections::BTreeMap;

use ivp_functions::builders::{couple, AofNative, Reflector, ZaicHdg, ZaicLeq, ZaicPeak};
use ivp_functions::{encode, IvPDomain, IvPFunction};

fn golden_strings() -> BTreeMap<String, String> {
    let text = mmocic_tests::read_data("ivp-golden/encoder.csv");
    let mut out = BTreeMap::new();
    for line in text.lines().skip(1) {
        let (case, rest) = line.split_once(',').expect("case column");
        let (_rt, s) = rest.split_once(',').expect("roundtrip column");
        out.insert(case.to_string(), s.trim_matches('"').to_string());
    }
    out
}

fn helm() -> IvPDomain {
    IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap()
}

fn peak(dom: &IvPDomain, var: &str, p: [f64; 6], wrap: bool) -> IvPFunction {
    let mut z = ZaicPeak::new(dom, var).unwrap();
    z.set_params(p[0], p[1], p[2], p[3], p[4], p[5], 0).unwrap();
    z.set_value_wrap(wrap);
    z.extract().unwrap()
}

fn built() -> BTreeMap<&'static str, IvPFunction> {
    let dom = helm();
    let mut m = BTreeMap::new();
    m.insert("enc_peak_speed", peak(&dom, "speed", [1.5, 0.1, 0.1, 60.0, 20.0, 100.0], false));

    let mut h = ZaicHdg::new(&dom, "course").unwrap();
    h.set_params(90.0, 30.0, 60.0, 50.0, 70.0, 0.0, 10.0, 100.0).unwrap();
    m.insert("enc_hdg", h.extract().unwrap());

    let mut l = ZaicLeq::new(&dom, "speed").unwrap();
    l.set_summit(1.5).unwrap();
    l.set_basewidth(0.5).unwrap();
    l.set_summit_delta(0.0).unwrap();
    l.set_min_max_util(0.0, 100.0).unwrap();
    m.insert("enc_leq", l.extract().unwrap());

    let c = peak(&dom, "course", [350.0, 10.0, 10.0, 60.0, 20.0, 100.0], true);
    let s = peak(&dom, "speed", [1.5, 0.1, 0.1, 60.0, 20.0, 100.0], false);
    let mut nn = couple(c, s, 50.0, 50.0).unwrap();
    nn.set_pwt(100.0);
    nn.set_context("7:bhv_nn");
    m.insert("enc_coupled_nn_ctx", nn);

    let aof = AofNative(|v: &[f64]| {
        let ad = (v[0] - 90.0).abs();
        let dc = if ad < 360.0 - ad { ad } else { 360.0 - ad };
        let ds = v[1] - 2.0;
        100.0 * (-((dc * dc) / (2.0 * 45.0 * 45.0) + (ds * ds) / (2.0 * 1.0 * 1.0))).exp()
    });
    let mut r = Reflector::new(&dom).unwrap();
    r.set_params("uniform_piece=discrete@course:90,speed:16").unwrap();
    let mut f = r.build(&aof, true).unwrap();
    f.set_pwt(37.5);
    f.set_context("12:avoid_x");
    m.insert("enc_refl", f);
    m
}

#[test]
fn builder_output_encodes_like_moos_ivp() {
    let want = golden_strings();
    let got = built();
    assert_eq!(want.len(), got.len(), "encoder.csv cases: {:?}", want.keys());
    let mut problems = Vec::new();
    for (case, f) in &got {
        let w = want.get(*case).unwrap_or_else(|| panic!("{case} not in encoder.csv"));
        let s = encode(f).unwrap();
        if &s != w {
            problems.push(format!("{case}:\n  got    {s}\n  golden {w}"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
