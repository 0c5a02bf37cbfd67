//! Conformance of the string encoding and packetizing with the golden vectors
//! (encoder.csv, encoder_packets.csv; ivp.md §9), and of point evaluation with
//! zaic_values.csv / values2d.csv (ivp.md §4.1).

mod core_common;

use core_common::{close, golden_pdmaps, read_csv_maps};
use ivp_functions::{decode, encode, packetize, unpacketize, IvPFunction};

#[test]
fn decode_then_encode_matches_golden_strings() {
    let rows = read_csv_maps("encoder.csv");
    assert!(rows.len() >= 5, "expected the five encoder cases");
    for r in rows {
        let s = &r["string"];
        let f = decode(s).unwrap_or_else(|e| panic!("{}: {e}", r["case"]));
        let again = encode(&f).unwrap();
        if r["roundtrip_equal"] == "1" {
            assert_eq!(&again, s, "{}: re-encoding differs", r["case"]);
        } else {
            assert_ne!(&again, s, "{}: golden says the round trip is not idempotent", r["case"]);
            // Only tiny weights (`0.0000`) may differ, and a second round trip is stable.
            assert!(again.len() < s.len(), "only `0.0000` -> `0` shortenings are expected");
            let f2 = decode(&again).unwrap();
            assert_eq!(encode(&f2).unwrap(), again, "{}", r["case"]);
        }
    }
}

#[test]
fn golden_pieces_encode_exactly() {
    // The functions behind the encoder cases, rebuilt from their exact pieces.
    let maps = golden_pdmaps();
    let get = |c: &str| maps.iter().find(|(n, _)| n == c).unwrap().1.clone();
    let enc: std::collections::HashMap<String, String> = read_csv_maps("encoder.csv")
        .into_iter()
        .map(|r| (r["case"].clone(), r["string"].clone()))
        .collect();
    for (case, src, pwt, ctx) in [
        ("enc_peak_speed", "peak_nn_speed", 10.0, ""),
        ("enc_hdg", "hdg_basic", 10.0, ""),
        ("enc_leq", "leq_basic", 10.0, ""),
        ("enc_coupled_nn_ctx", "coupled_nn", 100.0, "7:bhv_nn"),
    ] {
        let mut f = IvPFunction::new(get(src)).with_pwt(pwt);
        f.set_context(ctx);
        assert_eq!(encode(&f).unwrap(), enc[case], "{case}");
    }
}

#[test]
fn packets_match_golden() {
    let enc = read_csv_maps("encoder.csv");
    let s = &enc.iter().find(|r| r["case"] == "enc_coupled_nn_ctx").unwrap()["string"];
    let rows = read_csv_maps("encoder_packets.csv");
    let want: Vec<String> = rows.iter().map(|r| r["packet"].clone()).collect();
    assert!(!want.is_empty());
    let got = packetize(s, "bhv_nn^7", 2000).unwrap();
    assert_eq!(got, want);
    assert_eq!(&unpacketize(&got).unwrap(), s);
    // A small packet size exercises the multi-packet path and reassembly in any order.
    let mut small = packetize(s, "bhv_nn^7", 120).unwrap();
    assert!(small.len() > 3);
    small.reverse();
    assert_eq!(&unpacketize(&small).unwrap(), s);
}

#[test]
fn decoded_values_match_golden_within_encoding_precision() {
    // enc_peak_speed encodes peak_nn_speed: decoded values equal the golden utilities up to
    // the 4-decimal weight rounding.
    let enc = read_csv_maps("encoder.csv");
    let s = &enc.iter().find(|r| r["case"] == "enc_hdg").unwrap()["string"];
    let f = decode(s).unwrap();
    for r in read_csv_maps("zaic_values.csv").into_iter().filter(|r| r["case"] == "hdg_basic") {
        let ix: i32 = r["ix"].parse().unwrap();
        let u: f64 = r["utility"].parse().unwrap();
        assert!((f.eval(&[ix]) - u).abs() < 0.02, "hdg_basic ix {ix}: {} vs {u}", f.eval(&[ix]));
    }
}

#[test]
fn point_evaluation_matches_zaic_values() {
    let maps = golden_pdmaps();
    let mut n = 0;
    for r in read_csv_maps("zaic_values.csv") {
        let m = &maps
            .iter()
            .find(|(c, _)| *c == r["case"])
            .unwrap_or_else(|| panic!("no pieces for {}", r["case"]))
            .1;
        let ix: i32 = r["ix"].parse().unwrap();
        let u: f64 = r["utility"].parse().unwrap();
        let cov: usize = r["covering_pieces"].parse().unwrap();
        assert_eq!(m.covering_count(&[ix]), cov, "{} ix {ix}", r["case"]);
        assert!(close(m.eval(&[ix]), u, 1e-12), "{} ix {ix}: {} vs {u}", r["case"], m.eval(&[ix]));
        let x: f64 = r["x"].parse().unwrap();
        assert_eq!(m.domain().value_of(0, ix as u32), Some(x), "{} ix {ix}", r["case"]);
        n += 1;
    }
    assert!(n > 500);
}

#[test]
fn point_evaluation_matches_values2d() {
    let maps = golden_pdmaps();
    let mut n = 0;
    for r in read_csv_maps("values2d.csv") {
        let m = &maps.iter().find(|(c, _)| *c == r["case"]).unwrap().1;
        let p = [r["course_ix"].parse::<i32>().unwrap(), r["speed_ix"].parse::<i32>().unwrap()];
        let v: f64 = r["value"].parse().unwrap();
        let covered = r["covered"] == "1";
        assert_eq!(m.eval_covered(&p).is_some(), covered, "{} {p:?}", r["case"]);
        assert!(close(m.eval(&p), v, 1e-12), "{} {p:?}: {} vs {v}", r["case"], m.eval(&p));
        n += 1;
    }
    assert!(n > 7000);
}

#[test]
fn malformed_strings_report_position() {
    let good = "H,0,,1,4,1,10,D,speed;0;3;31,G,30,F,0,13,0.0000,20.,14,15,60.,-800.,16,17,-20.,360.,18,30,0,20.";
    assert!(decode(good).is_ok());
    let bad = good.replace("60.,-800.", "6x.,-800.");
    let e = decode(&bad).unwrap_err().to_string();
    assert!(e.contains("byte 58"), "{e}");
    let e = decode("H,0,,1,4,1,10,D,speed;0;3,G,30,F,0").unwrap_err().to_string();
    assert!(e.contains("domain"), "{e}");
    assert!(decode(&good[..good.len() - 10]).is_err());
    assert!(decode(&format!("{good},1")).is_err());
    assert!(decode("").is_err());
    // piece out of range
    assert!(decode("H,0,,1,1,1,10,D,speed;0;3;31,G,30,F,0,31,0,20.").is_err());
}
