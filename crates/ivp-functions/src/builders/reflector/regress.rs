//! Fitting a piece's interior function to the AOF (MOOS-IvP `Regressor`, ivp.md §6.8.5).

use super::Aof;

/// Reusable scratch state: one per build, so fitting a piece allocates nothing.
pub(crate) struct Regressor<'a, A: Aof + ?Sized> {
    aof: &'a A,
    dim: usize,
    degree: u8,
    strict_range: bool,
    /// Native value of every index, all dimensions concatenated (`low + delta * j`).
    table: Vec<f64>,
    /// Start of each dimension in `table`.
    offset: Vec<usize>,
    corners: usize,
    corner_pt: Vec<i32>,
    corner_val: Vec<f64>,
    center_pt: Vec<i32>,
    idx: Vec<i32>,
    nat: Vec<f64>,
    slopes: Vec<f64>,
    /// Number of AOF evaluations so far (diagnostics).
    pub(crate) evals: u64,
}

impl<'a, A: Aof + ?Sized> Regressor<'a, A> {
    pub(crate) fn new(aof: &'a A, tables: Vec<Vec<f64>>, degree: u8, strict_range: bool) -> Self {
        let dim = tables.len();
        let corners = 1usize << dim;
        let mut offset = Vec::with_capacity(dim);
        let mut table = Vec::with_capacity(tables.iter().map(Vec::len).sum());
        for t in &tables {
            offset.push(table.len());
            table.extend_from_slice(t);
        }
        Regressor {
            aof,
            dim,
            degree,
            strict_range,
            table,
            offset,
            corners,
            corner_pt: vec![0; corners * dim],
            corner_val: vec![0.0; corners],
            center_pt: vec![0; dim],
            idx: vec![0; dim],
            nat: vec![0.0; dim],
            slopes: vec![0.0; dim],
            evals: 0,
        }
    }

    /// AOF value at a grid point, with MOOS-IvP's "exactly 0.0 means ask evalBox" fallback.
    #[inline]
    fn eval_idx(&mut self) -> f64 {
        for d in 0..self.dim {
            self.nat[d] = self.table[self.offset[d] + self.idx[d] as usize];
        }
        self.evals += 1;
        let v = self.aof.eval(&self.idx, &self.nat);
        if v == 0.0 {
            return self.aof.eval_box(&self.idx, &self.nat);
        }
        v
    }

    /// Sample the corners (copying coincident ones, as the original) of `[lo, hi]`.
    fn set_corners(&mut self, lo: &[i32], hi: &[i32]) {
        let dim = self.dim;
        for i in 0..self.corners {
            for d in 0..dim {
                self.corner_pt[i * dim + d] = if i & (1 << d) != 0 { hi[d] } else { lo[d] };
            }
        }
        let mut emask = 0usize;
        for d in 0..dim {
            if hi[d] == lo[d] {
                emask += 1 << d;
            }
        }
        self.idx.copy_from_slice(&self.corner_pt[0..dim]);
        self.corner_val[0] = self.eval_idx();
        for i in 1..self.corners {
            if emask & i != 0 {
                let lender = (emask & i) ^ i;
                self.corner_val[i] = self.corner_val[lender];
            } else {
                let (a, b) = (i * dim, i * dim + dim);
                for d in 0..dim {
                    self.idx[d] = self.corner_pt[a + d];
                }
                debug_assert_eq!(b - a, dim);
                self.corner_val[i] = self.eval_idx();
            }
        }
    }

    /// Center sample point; true if some edge spans more than 2 points.
    fn center(&mut self, lo: &[i32], hi: &[i32]) -> bool {
        let mut valid = false;
        for d in 0..self.dim {
            let diff = hi[d] - lo[d];
            if diff > 1 {
                valid = true;
            }
            self.center_pt[d] = lo[d] + diff / 2;
        }
        valid
    }

    /// Fit the piece `[lo, hi]`, write its weights (`dim + 1` for degree 1, one for degree 0)
    /// into `w`, and return the fit error if `feedback` (else 0, as MOOS-IvP).
    #[inline(always)]
    pub(crate) fn fit(&mut self, lo: &[i32], hi: &[i32], w: &mut [f64], feedback: bool) -> f64 {
        if self.dim == 2 && self.degree == 1 {
            return self.fit2(lo, hi, w, feedback);
        }
        self.fit_general(lo, hi, w, feedback)
    }

    /// [`fit_general`](Self::fit_general) unrolled for two dimensions, degree 1 (the helm's
    /// course x speed case): [`Lin2::fit`] with this regressor's AOF, tables and
    /// strict_range. Same samples in the same order, same operations in the same order, so
    /// the same bits (checked against the general code by a unit test).
    #[inline(always)]
    fn fit2(&mut self, lo: &[i32], hi: &[i32], w: &mut [f64], feedback: bool) -> f64 {
        let (t0, t1) = self.table.split_at(self.offset[1]);
        let lin = Lin2 { aof: self.aof, t0, t1, strict_range: self.strict_range };
        let (wts, err, evals) = lin.fit(lo[0], lo[1], hi[0], hi[1], feedback);
        self.evals += evals;
        w[..3].copy_from_slice(&wts);
        err
    }

    /// The 2-D, degree-1 fitter of this regressor ([`Lin2`]), for a piece loop that fits
    /// many pieces without feedback; None unless the domain has two dimensions and the
    /// degree is 1. The caller adds the evaluations [`Lin2::fit`] reports to `evals`.
    pub(crate) fn lin2(&self) -> Option<Lin2<'_, A>> {
        if self.dim != 2 || self.degree != 1 {
            return None;
        }
        let (t0, t1) = self.table.split_at(self.offset[1]);
        Some(Lin2 { aof: self.aof, t0, t1, strict_range: self.strict_range })
    }

    /// The general-dimension fit (MOOS-IvP `setWeight1` / `setWeight0`).
    fn fit_general(&mut self, lo: &[i32], hi: &[i32], w: &mut [f64], feedback: bool) -> f64 {
        self.set_corners(lo, hi);
        let center_flag = self.center(lo, hi);
        let mut center_val = 0.0;
        if center_flag {
            self.idx.copy_from_slice(&self.center_pt);
            center_val = self.eval_idx();
        }
        if self.degree == 0 {
            return self.fit0(center_flag, center_val, w, feedback);
        }
        let dim = self.dim;
        let corners = self.corners;
        let (high_val, low_val) =
            sample_range(&self.corner_val[..corners], center_flag, center_val);
        for d in 0..dim {
            let diff = 1usize << d;
            let run = f64::from(hi[d] - lo[d]);
            if run == 0.0 {
                self.slopes[d] = 0.0;
                continue;
            }
            let mut jump_cnt = diff;
            let mut rise = 0.0;
            let mut i = diff;
            while i < corners {
                rise += self.corner_val[i] - self.corner_val[i - diff];
                jump_cnt -= 1;
                if jump_cnt == 0 {
                    i += diff;
                    jump_cnt = diff;
                }
                i += 1;
            }
            rise /= corners as f64 / 2.0;
            self.slopes[d] = rise / run;
        }
        let mut max_icpt = 0.0;
        let mut min_icpt = 0.0;
        let mut total = 0.0;
        for i in 0..corners {
            let mut plane = 0.0;
            for d in 0..dim {
                plane += self.slopes[d] * f64::from(self.corner_pt[i * dim + d]);
            }
            total += self.corner_val[i] - plane;
            if self.strict_range {
                let imax = high_val - plane;
                let imin = low_val - plane;
                if i == 0 || imax < max_icpt {
                    max_icpt = imax;
                }
                if i == 0 || imin > min_icpt {
                    min_icpt = imin;
                }
            }
        }
        if center_flag {
            let mut plane = 0.0;
            for d in 0..dim {
                plane += self.slopes[d] * f64::from(self.center_pt[d]);
            }
            total += center_val - plane;
            if self.strict_range {
                let cmax = high_val - plane;
                let cmin = low_val - plane;
                if cmax < max_icpt {
                    max_icpt = cmax;
                }
                if cmin > min_icpt {
                    min_icpt = cmin;
                }
            }
        }
        let count = if center_flag { corners + 1 } else { corners };
        let mut avg = total / count as f64;
        if self.strict_range {
            if avg > max_icpt {
                avg = max_icpt;
            }
            if avg < min_icpt {
                avg = min_icpt;
            }
        }
        w[..dim].copy_from_slice(&self.slopes);
        w[dim] = avg;
        if !feedback {
            return 0.0;
        }
        let mut err = 0.0;
        for i in 0..corners {
            let mut lin = avg;
            for d in 0..dim {
                lin += self.slopes[d] * f64::from(self.corner_pt[i * dim + d]);
            }
            let delta = lin - self.corner_val[i];
            err += delta * delta;
        }
        if center_flag {
            let mut lin = avg;
            for d in 0..dim {
                lin += self.slopes[d] * f64::from(self.center_pt[d]);
            }
            let delta = lin - center_val;
            err += delta * delta;
        }
        err.sqrt() / count as f64
    }

    fn fit0(&mut self, center_flag: bool, center_val: f64, w: &mut [f64], feedback: bool) -> f64 {
        let mut val = 0.0;
        for i in 0..self.corners {
            val += self.corner_val[i];
        }
        let mut denom = self.corners as f64;
        if center_flag {
            val += center_val;
            denom += 1.0;
        }
        val /= denom;
        w[0] = val;
        if !feedback {
            return 0.0;
        }
        let mut err = 0.0;
        for i in 0..self.corners {
            let d = self.corner_val[i] - val;
            err += d * d;
        }
        err.sqrt()
    }
}

/// The highest and lowest of a piece's corner samples (and its center sample, when taken), in
/// the original's comparison order (`>` then `<`, first corner first), which the fit's error
/// bounds are measured from. Shared by the general fit and the 2-D fast path.
#[inline(always)]
fn sample_range(corners: &[f64], center_flag: bool, center_val: f64) -> (f64, f64) {
    let mut high_val = corners[0];
    let mut low_val = corners[0];
    for &v in &corners[1..] {
        if v > high_val {
            high_val = v;
        }
        if v < low_val {
            low_val = v;
        }
    }
    if center_flag {
        if center_val > high_val {
            high_val = center_val;
        }
        if center_val < low_val {
            low_val = center_val;
        }
    }
    (high_val, low_val)
}

/// The 2-D, degree-1 fit of [`Regressor`] (MOOS-IvP `setWeight1` on a course x speed piece)
/// over borrowed state: the AOF, each dimension's native values and strict_range. Copy, so
/// that a piece loop keeps it in registers.
pub(crate) struct Lin2<'r, A: Aof + ?Sized> {
    aof: &'r A,
    t0: &'r [f64],
    t1: &'r [f64],
    strict_range: bool,
}

impl<A: Aof + ?Sized> Clone for Lin2<'_, A> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<A: Aof + ?Sized> Copy for Lin2<'_, A> {}

impl<A: Aof + ?Sized> Lin2<'_, A> {
    /// Fit the piece `[l0, h0] x [l1, h1]`: its weights (slope 0, slope 1, intercept), the
    /// fit error if `feedback` (else 0, as MOOS-IvP) and the number of AOF evaluations.
    /// The same samples, in the same order, and the same operations, in the same order, as
    /// [`Regressor::fit_general`], so the same bits.
    #[inline(always)]
    pub(crate) fn fit(
        &self,
        l0: i32,
        l1: i32,
        h0: i32,
        h1: i32,
        feedback: bool,
    ) -> ([f64; 3], f64, u64) {
        let aof = self.aof;
        let (t0, t1) = (self.t0, self.t1);
        // AOF value at a grid point with its native values (MOOS-IvP's "exactly 0.0 means
        // ask evalBox" fallback).
        let sample = |i0: i32, i1: i32, n0: f64, n1: f64| -> f64 {
            let v = aof.eval2(i0, i1, n0, n1);
            if v == 0.0 {
                return aof.eval_box2(i0, i1, n0, n1);
            }
            v
        };
        let px = [l0, h0, l0, h0];
        let py = [l1, l1, h1, h1];
        // The native values of the corners, looked up once per piece (the same table values
        // the samples read one by one before).
        let (nl0, nh0, nl1, nh1) =
            (t0[l0 as usize], t0[h0 as usize], t1[l1 as usize], t1[h1 as usize]);
        // The corners in set_corners' order, a corner on a flat edge copied from its lender
        // (corner `i` with flat-edge mask `m` copies corner `(m & i) ^ i`).
        let (flat0, flat1) = (h0 == l0, h1 == l1);
        let v0 = sample(l0, l1, nl0, nl1);
        let v1 = if flat0 { v0 } else { sample(h0, l1, nh0, nl1) };
        let v2 = if flat1 { v0 } else { sample(l0, h1, nl0, nh1) };
        let v3 = if flat0 {
            v2
        } else if flat1 {
            v1
        } else {
            sample(h0, h1, nh0, nh1)
        };
        let cv = [v0, v1, v2, v3];
        let mut evals = 1 + u64::from(!flat0) + u64::from(!flat1) + u64::from(!(flat0 || flat1));
        let (d0, d1) = (h0 - l0, h1 - l1);
        let center_flag = d0 > 1 || d1 > 1;
        let (c0, c1) = (l0 + d0 / 2, l1 + d1 / 2);
        let center_val = if center_flag {
            evals += 1;
            sample(c0, c1, t0[c0 as usize], t1[c1 as usize])
        } else {
            0.0
        };
        // A constant piece: every sample the same finite value `v` (bit for bit). Then the
        // general code below gives slopes +0.0 (each rise is a sum of `v - v = +0.0` over a
        // positive run), every plane value +0.0 (at indices >= 0), `cv[i] - pl = v`, and
        // with strict_range both intercept bounds `v`; only the average is left to compute,
        // with the same additions and division in the same order.
        let b = v0.to_bits();
        if !feedback
            && v0.is_finite()
            && v1.to_bits() == b
            && v2.to_bits() == b
            && v3.to_bits() == b
            && (!center_flag || center_val.to_bits() == b)
        {
            let mut total = 0.0;
            total += v0;
            total += v0;
            total += v0;
            total += v0;
            let count = if center_flag {
                total += v0;
                5.0
            } else {
                4.0
            };
            let mut avg = total / count;
            if self.strict_range {
                if avg > v0 {
                    avg = v0;
                }
                if avg < v0 {
                    avg = v0;
                }
            }
            return ([0.0, 0.0, avg], 0.0, evals);
        }
        let (high_val, low_val) = sample_range(&cv, center_flag, center_val);
        let s0 = if d0 == 0 {
            0.0
        } else {
            let mut rise = 0.0;
            rise += cv[1] - cv[0];
            rise += cv[3] - cv[2];
            rise /= 4.0 / 2.0;
            rise / f64::from(d0)
        };
        let s1 = if d1 == 0 {
            0.0
        } else {
            let mut rise = 0.0;
            rise += cv[2] - cv[0];
            rise += cv[3] - cv[1];
            rise /= 4.0 / 2.0;
            rise / f64::from(d1)
        };
        let plane = |x: i32, y: i32| {
            let mut p = 0.0;
            p += s0 * f64::from(x);
            p += s1 * f64::from(y);
            p
        };
        let mut max_icpt = 0.0;
        let mut min_icpt = 0.0;
        let mut total = 0.0;
        for i in 0..4 {
            let pl = plane(px[i], py[i]);
            total += cv[i] - pl;
            if self.strict_range {
                let imax = high_val - pl;
                let imin = low_val - pl;
                if i == 0 || imax < max_icpt {
                    max_icpt = imax;
                }
                if i == 0 || imin > min_icpt {
                    min_icpt = imin;
                }
            }
        }
        if center_flag {
            let pl = plane(c0, c1);
            total += center_val - pl;
            if self.strict_range {
                let cmax = high_val - pl;
                let cmin = low_val - pl;
                if cmax < max_icpt {
                    max_icpt = cmax;
                }
                if cmin > min_icpt {
                    min_icpt = cmin;
                }
            }
        }
        let count = if center_flag { 5.0 } else { 4.0 };
        let mut avg = total / count;
        if self.strict_range {
            if avg > max_icpt {
                avg = max_icpt;
            }
            if avg < min_icpt {
                avg = min_icpt;
            }
        }
        let w = [s0, s1, avg];
        if !feedback {
            return (w, 0.0, evals);
        }
        let lin = |x: i32, y: i32| {
            let mut l = avg;
            l += s0 * f64::from(x);
            l += s1 * f64::from(y);
            l
        };
        let mut err = 0.0;
        for i in 0..4 {
            let delta = lin(px[i], py[i]) - cv[i];
            err += delta * delta;
        }
        if center_flag {
            let delta = lin(c0, c1) - center_val;
            err += delta * delta;
        }
        (w, err.sqrt() / count, evals)
    }
}

#[cfg(test)]
mod tests {
    use super::Regressor;
    use crate::builders::reflector::AofNative;

    /// The unrolled 2-D fit must give the same bits as the general one.
    #[test]
    fn fit2_matches_general_bit_for_bit() {
        let f = AofNative(|v: &[f64]| {
            let a = (v[0] * 0.37).sin() * 40.0 + v[1] * v[1] * 3.0;
            if a.abs() < 5.0 {
                0.0
            } else {
                a
            }
        });
        let tables =
            vec![(0..360).map(f64::from).collect(), (0..31).map(|j| 0.1 * f64::from(j)).collect()];
        for strict in [true, false] {
            let mut r = Regressor::new(&f, tables.clone(), 1, strict);
            let mut seed = 12345u64;
            let mut next = |m: i32| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((seed >> 33) % m as u64) as i32
            };
            for _ in 0..5000 {
                let (a, b) = (next(360), next(360));
                let (c, d) = (next(31), next(31));
                let lo = [a.min(b), c.min(d)];
                let hi = [a.max(b), c.max(d)];
                let (mut w1, mut w2) = ([0.0; 3], [0.0; 3]);
                let e1 = r.fit2(&lo, &hi, &mut w1, true);
                let e2 = r.fit_general(&lo, &hi, &mut w2, true);
                assert_eq!(w1.map(f64::to_bits), w2.map(f64::to_bits), "{lo:?} {hi:?}");
                assert_eq!(e1.to_bits(), e2.to_bits());
            }
        }
    }

    /// A piecewise-constant AOF (blocks of 7 x 5 grid points) whose values include both zeros,
    /// tiny, huge, infinite and NaN values; its box fallback gives -0.0 on even courses.
    struct Blocks;

    const BLOCK_VALUES: [f64; 11] = [
        0.0,
        100.0,
        1.0 / 3.0,
        25.0,
        1e308,
        -1e308,
        5e-324,
        f64::INFINITY,
        f64::NAN,
        -7.25,
        f64::MAX,
    ];

    impl crate::builders::reflector::Aof for Blocks {
        fn eval(&self, index: &[i32], _native: &[f64]) -> f64 {
            let k = (index[0] / 7 + 3 * (index[1] / 5)) as usize;
            BLOCK_VALUES[k % BLOCK_VALUES.len()]
        }
        fn eval_box(&self, index: &[i32], _native: &[f64]) -> f64 {
            if index[0] % 2 == 0 {
                -0.0
            } else {
                0.0
            }
        }
    }

    /// The constant-piece fast path of the 2-D fit (taken without feedback) must give the
    /// general fit's bits, constant or not.
    #[test]
    fn issue_12_constant_piece_fast_path_keeps_bits() {
        let tables =
            vec![(0..360).map(f64::from).collect(), (0..31).map(|j| 0.1 * f64::from(j)).collect()];
        let mut constant = 0;
        for strict in [true, false] {
            let mut r = Regressor::new(&Blocks, tables.clone(), 1, strict);
            let mut seed = 987u64;
            let mut next = |m: i32| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                ((seed >> 33) % m as u64) as i32
            };
            for _ in 0..20000 {
                let (a, c) = (next(360), next(31));
                let (b, d) = ((a + next(9)).min(359), (c + next(6)).min(30));
                let (lo, hi) = ([a, c], [b, d]);
                let (mut w1, mut w2) = ([0.0; 3], [0.0; 3]);
                r.fit2(&lo, &hi, &mut w1, false);
                r.fit_general(&lo, &hi, &mut w2, false);
                // Bits compared, except that any NaN is one NaN: both fits give NaN weights on
                // the NaN / infinity blocks, and which NaN (the sign of x86's default NaN for
                // inf - inf, or an operand's) follows the operand order the optimizer picks;
                // the helm refuses a function with a NaN before it is used or encoded.
                let bits = |w: [f64; 3]| w.map(|x| if x.is_nan() { u64::MAX } else { x.to_bits() });
                assert_eq!(bits(w1), bits(w2), "{lo:?} {hi:?} {strict}");
                if w1[0].to_bits() == 0 && w1[1].to_bits() == 0 {
                    constant += 1;
                }
            }
        }
        assert!(constant > 5000, "too few constant pieces exercised: {constant}");
    }
}
