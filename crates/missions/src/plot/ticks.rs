//! "Nice" axis ranges, tick positions (1, 2, 2.5, 5 x 10^k steps) and tick labels.

/// A step from {1, 2, 2.5, 5} x 10^k close to `raw` (> 0).
pub(super) fn nice_step(raw: f64) -> f64 {
    let exp = raw.log10().floor();
    let base = 10f64.powf(exp);
    let f = raw / base;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * base
}

/// Tick positions within `[lo, hi]` (about `target` of them), with the step used: the
/// {1, 2, 2.5, 5} x 10^k step whose tick count is closest to `target`.
pub(super) fn ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 1.0);
    }
    let target = target.max(1) as f64;
    let base = nice_step(span / target);
    let mut step = base;
    let mut best = f64::INFINITY;
    for cand in [base / 2.5, base / 2.0, base, base * 2.0, base * 2.5] {
        let c = nice_step(cand);
        let n = (hi / c).floor() - (lo / c).ceil() + 1.0;
        let quarter = ((c / 10f64.powf(c.log10().floor())) - 2.5).abs() < 1e-9;
        // 2.5 steps only where clearly closer; fewer than two ticks never.
        let score = (n - target).abs()
            + if quarter { 1.01 } else { 0.0 }
            + if n < 2.0 { 10.0 } else { 0.0 };
        if score < best - 1e-9 {
            best = score;
            step = c;
        }
    }
    let first = (lo / step - 1e-9).ceil();
    let last = (hi / step + 1e-9).floor();
    let n = (last - first) as i64;
    let ticks = (0..=n.clamp(0, 1000))
        .map(|k| {
            let v = (first + k as f64) * step;
            // Snap float noise (0.30000000000000004) and negative zero.
            let v = (v / step).round() * step;
            if v == 0.0 {
                0.0
            } else {
                v
            }
        })
        .collect();
    (ticks, step)
}

/// Number of decimals needed to tell ticks `step` apart.
pub(super) fn decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 0;
    }
    let mut d = 0usize;
    let mut s = step;
    while d < 12 && (s - s.round()).abs() > 1e-6 * s.max(1.0) {
        s *= 10.0;
        d += 1;
    }
    d
}

/// A tick label: fixed notation with `decimals(step)` decimals, or exponent notation for
/// very large or very small magnitudes.
pub(super) fn format_tick(v: f64, step: f64) -> String {
    let mag = v.abs().max(step.abs());
    if mag >= 1e6 || (step < 1e-4 && v != 0.0) {
        let s = format!("{v:.2e}");
        return s;
    }
    let s = format!("{:.*}", decimals(step), v);
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Expands a data range to a plotting range: degenerate ranges get a width, and a small
/// margin (`pad` as a fraction of the span) is added on both sides.
pub(super) fn padded_range(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()).max(1.0) {
        let w = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - w, hi + w);
    }
    let m = (hi - lo) * pad;
    (lo - m, hi + m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice() {
        let (t, s) = ticks(0.0, 100.0, 5);
        assert_eq!(s, 20.0);
        assert_eq!(t, vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]);
        let (t, s) = ticks(-0.13, 0.42, 5);
        assert_eq!(s, 0.1);
        assert_eq!(t.len(), 6);
        assert_eq!(format_tick(t[0], s), "-0.1");
        assert_eq!(format_tick(0.30000000000000004, 0.1), "0.3");
        assert_eq!(format_tick(-0.0, 1.0), "0");
        assert_eq!(format_tick(2.5, 2.5), "2.5");
        assert_eq!(format_tick(1.0e7, 2.0e6), "1.00e7");
        let (_, s) = ticks(0.0, 1.0, 5);
        assert_eq!(s, 0.2);
        let s = 0.25;
        let (t, _) = ticks(-1.56, 40.56, 4);
        assert_eq!(t, vec![0.0, 10.0, 20.0, 30.0, 40.0]);
        assert_eq!(format_tick(0.75, s), "0.75");
    }

    #[test]
    fn degenerate_ranges_get_a_width() {
        assert_eq!(padded_range(3.0, 3.0, 0.05), (2.7, 3.3));
        assert_eq!(padded_range(0.0, 0.0, 0.05), (-1.0, 1.0));
        assert_eq!(padded_range(f64::NAN, 1.0, 0.05), (0.0, 1.0));
    }
}
