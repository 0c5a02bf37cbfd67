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
    pub(crate) fn fit(&mut self, lo: &[i32], hi: &[i32], w: &mut [f64], feedback: bool) -> f64 {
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
        let mut high_val = self.corner_val[0];
        let mut low_val = self.corner_val[0];
        for i in 1..corners {
            let v = self.corner_val[i];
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
