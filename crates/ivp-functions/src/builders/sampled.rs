//! Piece building from sampled point values (ivp.md §5), shared by ZAIC_PEAK and ZAIC_HDG.

/// Tolerance MOOS-IvP's ZAIC_PEAK / ZAIC_HDG use when merging samples into one linear run.
pub const SAMPLE_TOLERANCE: f64 = 0.001;

/// A linear piece over the inclusive index interval `[lo, hi]` of a 1-D domain:
/// value at index `i` is `intercept + slope * i` (slope per index step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearPiece {
    /// First index covered (inclusive).
    pub lo: i32,
    /// Last index covered (inclusive).
    pub hi: i32,
    /// Slope per index step.
    pub slope: f64,
    /// Value at index 0 of the line.
    pub intercept: f64,
}

impl LinearPiece {
    /// Value of the line at index `i` (intercept first, then the slope term, as MOOS-IvP).
    #[inline]
    pub fn eval(&self, i: i32) -> f64 {
        self.intercept + self.slope * f64::from(i)
    }
}

/// Turn the utilities `v[i]` sampled at every index `i` of a 1-D domain into linear pieces,
/// exactly as MOOS-IvP's `ZAIC_PEAK::setPDMap` / `ZAIC_HDG::setPDMap` do (ivp.md §5).
///
/// Runs of samples that stay within `tol` of the line through the run's first two points are
/// merged; a change of sign of the local slope always ends a run, so peaks and valleys sit on
/// piece boundaries. Pieces interpolate the run's end points. When the very last sample breaks
/// its run, its single-point piece is emitted **before** the piece ending one index earlier
/// (array order as in MOOS-IvP).
///
/// Deviation: for a single sample MOOS-IvP builds a function with zero pieces (nothing covers
/// the point); we return the single constant piece `[0, 0]` so the value is not lost.
///
/// ```
/// use ivp_functions::builders::{pieces_from_samples, SAMPLE_TOLERANCE};
/// let v = [0.0, 1.0, 2.0, 1.0, 0.0];
/// let p = pieces_from_samples(&v, SAMPLE_TOLERANCE);
/// assert_eq!(p.len(), 2);
/// assert_eq!((p[0].lo, p[0].hi, p[0].slope), (0, 2, 1.0));
/// assert_eq!((p[1].lo, p[1].hi, p[1].slope), (3, 4, -1.0));
/// ```
pub fn pieces_from_samples(v: &[f64], tol: f64) -> Vec<LinearPiece> {
    let mut out = Vec::with_capacity(8);
    pieces_from_samples_into(v, tol, &mut out);
    out
}

/// [`pieces_from_samples`] appending into a caller-provided vector (no allocation if it has
/// capacity).
pub fn pieces_from_samples_into(v: &[f64], tol: f64, out: &mut Vec<LinearPiece>) {
    let n = v.len();
    if n == 0 {
        return;
    }
    if n == 1 {
        // Deviation (see pieces_from_samples): keep the lone sample.
        out.push(LinearPiece { lo: 0, hi: 0, slope: 0.0, intercept: v[0] });
        return;
    }
    let mut first: usize = 0;
    let mut first_val = v[0];
    let mut trend = false;
    let mut s_m = 0.0_f64;
    let mut s_b = 0.0_f64;
    for i in 1..n {
        let fi = i as f64;
        if !trend {
            trend = true;
            s_m = (v[i] - first_val) / ((i - first) as f64);
            s_b = v[i] - (s_m * fi);
        }
        let ext_val = (s_m * fi) + s_b;
        let mut lbreak = (ext_val - v[i]).abs() > tol;
        let loc_m = v[i] - v[i - 1];
        if (loc_m < 0.0 && s_m > 0.0) || (loc_m > 0.0 && s_m < 0.0) {
            lbreak = true;
        }
        if i == n - 1 {
            if lbreak {
                out.push(LinearPiece { lo: i as i32, hi: i as i32, slope: 0.0, intercept: v[i] });
            } else {
                let rise = v[i] - first_val;
                let run = (i - first) as f64;
                let slope = rise / run;
                let intercept = first_val - (slope * first as f64);
                out.push(LinearPiece { lo: first as i32, hi: i as i32, slope, intercept });
            }
        }
        if lbreak {
            let rise = v[i - 1] - first_val;
            let run = ((i - 1) - first) as f64;
            // A break right after a run start cannot happen for finite samples of sane
            // magnitude; guard the 0/0 anyway instead of emitting NaN weights.
            let slope = if run > 0.0 { rise / run } else { 0.0 };
            let intercept = first_val - (slope * first as f64);
            out.push(LinearPiece { lo: first as i32, hi: (i - 1) as i32, slope, intercept });
            trend = false;
            first = i;
            first_val = v[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_point_break_is_emitted_first() {
        let v = [0.0, 0.0, 0.0, 5.0];
        let p = pieces_from_samples(&v, SAMPLE_TOLERANCE);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].lo, p[0].hi, p[0].intercept), (3, 3, 5.0));
        assert_eq!((p[1].lo, p[1].hi), (0, 2));
    }

    #[test]
    fn flat_is_one_piece() {
        let v = [3.0; 10];
        let p = pieces_from_samples(&v, SAMPLE_TOLERANCE);
        assert_eq!(p, vec![LinearPiece { lo: 0, hi: 9, slope: 0.0, intercept: 3.0 }]);
    }
}
