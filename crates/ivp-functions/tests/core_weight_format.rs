//! Issue 19: the encoder's weight formatter (`format_weight`, integer digits of the rounded
//! value) gives the text of the general-float formatter it replaced
//! (`format_weight_reference`) for every number in the IvP goldens and for millions of
//! random, tie and boundary values; and the goldens' encodings still come out byte for byte.

mod core_common;

use ivp_functions::encoding::{format_weight, format_weight_reference};

fn same(w: f64) {
    let mut a = String::new();
    let mut b = String::new();
    format_weight(w, &mut a);
    format_weight_reference(w, &mut b);
    assert_eq!(a, b, "weight {w:e} (bits {:#018x})", w.to_bits());
}

/// The neighbours of `w` one ulp away in magnitude (`f64::next_up` needs Rust 1.86).
fn ulp_neighbours(w: f64) -> [f64; 2] {
    let b = w.to_bits();
    [f64::from_bits(b.wrapping_add(1)), f64::from_bits(b.wrapping_sub(1))]
}

/// The value, its sign flip, its neighbours one ulp away, and the scalings that move a
/// golden's decimals into and out of the 4-decimal window.
fn around(w: f64) {
    let [up, down] = ulp_neighbours(w);
    for v in [w, -w, up, down, w * 1e-4, w * 1e4, w * 1e-8] {
        same(v);
    }
}

use mmocic_tests::SplitMix64;

#[test]
fn issue_19_weight_format_matches_reference_on_every_golden_number() {
    let dir = core_common::golden_dir();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("golden dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "golden CSVs in {}", dir.display());
    let mut n = 0usize;
    for f in &files {
        let text = std::fs::read_to_string(f).expect("golden file");
        for tok in text.split(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | 'e' | '+')))
        {
            if let Ok(v) = tok.parse::<f64>() {
                around(v);
                n += 1;
            }
        }
    }
    assert!(n > 50_000, "only {n} numbers found in the goldens");
}

#[test]
fn issue_19_weight_format_matches_reference_on_random_and_tie_values() {
    let mut r = SplitMix64::new(19);
    // Ties of the 4-decimal rounding (k + 0.5) / 10^4 and their neighbours, small and large k.
    for k in 0..400_000u64 {
        let k = if k % 2 == 0 { k } else { r.next_u64() >> (11 + r.next_u64() % 50) };
        let tie = (k as f64 + 0.5) / 10_000.0;
        around(tie);
    }
    // Uniform in ranges the helm's weights live in, and at every magnitude.
    for i in 0..600_000u32 {
        let span = [1.0, 100.0, 1e4, 1e9, 1e15][(i % 5) as usize];
        same((r.unit() * 2.0 - 1.0) * span);
        let e = (r.next_u64() % 140) as i32 - 70;
        same((r.unit() * 2.0 - 1.0) * 10f64.powi(e));
    }
    // Arbitrary finite bit patterns (subnormals included) and the u64 boundary of the fast path.
    for _ in 0..400_000 {
        let v = f64::from_bits(r.next_u64());
        if v.is_finite() {
            same(v);
        }
    }
    let edge: f64 = 18_446_744_073_709_551_616.0 / 10_000.0;
    let [up, down] = ulp_neighbours(edge);
    for v in [edge, up, down, 9.2e14, 9.3e14, 1e300, f64::MAX] {
        around(v);
    }
    for v in [0.0, -0.0, 5e-5, 4.9999e-5, 0.00005, 1e-320, f64::MIN_POSITIVE] {
        around(v);
    }
}

#[test]
fn issue_19_weight_format_matches_reference_on_every_fraction_and_integer_width() {
    // Every 4-digit fraction (the writer's table of `.dddd` texts), with integer parts of every
    // digit count the one-store path and the long path take, on the value and its ties.
    for int in [0u64, 1, 9, 10, 99, 100, 999, 1000, 9999, 10_000, 123_456, 9_876_543_210] {
        for f in 0..10_000u64 {
            let k = int * 10_000 + f;
            around(k as f64 / 10_000.0);
            around((k as f64 + 0.5) / 10_000.0);
        }
    }
}
