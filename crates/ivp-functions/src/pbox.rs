//! [`IvPBox`]: one piece of a piecewise function (ivp.md §3).

use thiserror::Error;

/// Why a box could not be built or combined.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum BoxError {
    /// Only degree 0 (constant) and degree 1 (linear) are supported.
    #[error("unsupported box degree {0} (only 0 and 1 are supported)")]
    UnsupportedDegree(u8),
    /// The weight vector has the wrong length for the degree and dimension.
    #[error("box of dim {dim} degree {degree} needs {expected} weights, got {got}")]
    WeightCount {
        /// Dimensions.
        dim: usize,
        /// Degree.
        degree: u8,
        /// Expected weight count `degree * dim + 1`.
        expected: usize,
        /// Given weight count.
        got: usize,
    },
    /// An interval that is empty (`lo > hi`, or `lo == hi` with an exclusive end).
    #[error("dimension {dim}: interval [{lo}, {hi}] is empty")]
    EmptyInterval {
        /// Dimension.
        dim: usize,
        /// Low bound.
        lo: i32,
        /// High bound.
        hi: i32,
    },
    /// Two boxes of different dimension.
    #[error("dimension mismatch: {0} vs {1}")]
    DimMismatch(usize, usize),
    /// An embedding map that does not fit.
    #[error("invalid dimension mapping: {0}")]
    BadMapping(String),
    /// More dimensions than [`MAX_DIM`].
    #[error("{0} dimensions exceed the supported maximum of {MAX_DIM}")]
    TooManyDims(usize),
}

/// Most dimensions a box (and so a solvable domain) may have. Pieces are stored inline (no
/// heap allocation per piece), which is what makes building and solving fast. MOOS-IvP has
/// no fixed limit; helm domains use 2 or 3 variables (deliberate deviation).
pub const MAX_DIM: usize = 4;

/// Integer interval of one dimension, in index units, with inclusivity flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Bound {
    /// Low index.
    pub lo: i32,
    /// High index.
    pub hi: i32,
    /// True if `lo` itself belongs to the interval.
    pub lo_incl: bool,
    /// True if `hi` itself belongs to the interval.
    pub hi_incl: bool,
}

impl Bound {
    /// The inclusive interval `[lo, hi]`.
    pub const fn incl(lo: i32, hi: i32) -> Self {
        Self { lo, hi, lo_incl: true, hi_incl: true }
    }

    /// True if the interval is empty as a real interval (`lo > hi`, or `lo == hi` with an
    /// exclusive end). Such intervals are rejected when building boxes: MOOS-IvP accepts them
    /// but its pairwise intersection test then treats them inconsistently (deliberate
    /// deviation: a typed error instead).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.lo > self.hi || (self.lo == self.hi && !(self.lo_incl && self.hi_incl))
    }

    /// True if index `p` lies in the interval.
    #[inline]
    pub fn contains(&self, p: i32) -> bool {
        (if self.lo_incl { p >= self.lo } else { p > self.lo })
            && (if self.hi_incl { p <= self.hi } else { p < self.hi })
    }

    /// Overlap test used by MOOS-IvP: an equal boundary overlaps only if both touching ends are
    /// inclusive.
    #[inline]
    pub fn overlaps(&self, o: &Bound) -> bool {
        // self.hi vs o.lo
        let a = self.hi > o.lo || (self.hi == o.lo && self.hi_incl && o.lo_incl);
        // o.hi vs self.lo
        let b = o.hi > self.lo || (o.hi == self.lo && o.hi_incl && self.lo_incl);
        a && b
    }

    /// The tighter interval of the two (stricter inclusivity on equal bounds).
    #[inline]
    pub fn tighten(&self, o: &Bound) -> Bound {
        let (lo, lo_incl) = if o.lo > self.lo {
            (o.lo, o.lo_incl)
        } else if o.lo < self.lo {
            (self.lo, self.lo_incl)
        } else {
            (self.lo, self.lo_incl && o.lo_incl)
        };
        let (hi, hi_incl) = if o.hi < self.hi {
            (o.hi, o.hi_incl)
        } else if o.hi > self.hi {
            (self.hi, self.hi_incl)
        } else {
            (self.hi, self.hi_incl && o.hi_incl)
        };
        Bound { lo, hi, lo_incl, hi_incl }
    }
}

/// One axis-aligned piece with a constant (degree 0) or linear (degree 1) interior function in
/// **index space** (MOOS-IvP `IvPBox`).
///
/// Weights: degree 1 = `[slope_0, ..., slope_{dim-1}, intercept]` (slopes per index step);
/// degree 0 = `[constant]`.
#[derive(Debug, Clone, Copy)]
pub struct IvPBox {
    dim: u8,
    degree: u8,
    bnd: [Bound; MAX_DIM],
    w: [f64; MAX_DIM + 1],
}

impl PartialEq for IvPBox {
    fn eq(&self, o: &Self) -> bool {
        self.degree == o.degree && self.bounds() == o.bounds() && self.weights() == o.weights()
    }
}

const ZERO_BOUND: Bound = Bound { lo: 0, hi: 0, lo_incl: true, hi_incl: true };

impl IvPBox {
    /// A box with the given bounds, degree and weights (`degree * dim + 1` of them).
    pub fn new(bounds: Vec<Bound>, degree: u8, wts: Vec<f64>) -> Result<Self, BoxError> {
        Self::from_slices(&bounds, degree, &wts)
    }

    /// [`new`](Self::new) from slices (no allocation).
    pub fn from_slices(bounds: &[Bound], degree: u8, wts: &[f64]) -> Result<Self, BoxError> {
        if degree > 1 {
            return Err(BoxError::UnsupportedDegree(degree));
        }
        let dim = bounds.len();
        let expected = usize::from(degree) * dim + 1;
        if wts.len() != expected {
            return Err(BoxError::WeightCount { dim, degree, expected, got: wts.len() });
        }
        if dim > MAX_DIM {
            return Err(BoxError::TooManyDims(dim));
        }
        for (d, b) in bounds.iter().enumerate() {
            if b.is_empty() {
                return Err(BoxError::EmptyInterval { dim: d, lo: b.lo, hi: b.hi });
            }
        }
        let mut bnd = [ZERO_BOUND; MAX_DIM];
        bnd[..dim].copy_from_slice(bounds);
        let mut w = [0.0; MAX_DIM + 1];
        w[..wts.len()].copy_from_slice(wts);
        Ok(Self { dim: dim as u8, degree, bnd, w })
    }

    /// An inclusive box `[lo[d], hi[d]]` with the given weights, for builders whose boxes are
    /// valid by construction (`lo[d] <= hi[d]`, `lo.len() == hi.len() <= MAX_DIM`, degree 0
    /// or 1, `degree * dim + 1` weights); checked only in debug builds.
    #[inline]
    pub(crate) fn incl_unchecked(lo: &[i32], hi: &[i32], degree: u8, wts: &[f64]) -> Self {
        let dim = lo.len();
        debug_assert!(dim <= MAX_DIM && hi.len() == dim && degree <= 1);
        debug_assert_eq!(wts.len(), usize::from(degree) * dim + 1);
        debug_assert!((0..dim).all(|d| lo[d] <= hi[d]));
        let mut bnd = [ZERO_BOUND; MAX_DIM];
        for d in 0..dim {
            bnd[d] = Bound::incl(lo[d], hi[d]);
        }
        let mut w = [0.0; MAX_DIM + 1];
        w[..wts.len()].copy_from_slice(wts);
        Self { dim: dim as u8, degree, bnd, w }
    }

    /// `incl_unchecked(&[l0, l1], &[h0, h1], 1, &w)`: a linear piece of a 2-D domain, with
    /// its fields written directly (the same box).
    #[inline(always)]
    pub(crate) fn lin2_unchecked(l0: i32, l1: i32, h0: i32, h1: i32, w: [f64; 3]) -> Self {
        debug_assert!(l0 <= h0 && l1 <= h1);
        let mut bnd = [ZERO_BOUND; MAX_DIM];
        bnd[0] = Bound::incl(l0, h0);
        bnd[1] = Bound::incl(l1, h1);
        let mut wts = [0.0; MAX_DIM + 1];
        wts[..3].copy_from_slice(&w);
        Self { dim: 2, degree: 1, bnd, w: wts }
    }

    /// The coupler's product piece of `p` (dimensions first) and `q` (dimensions after), of
    /// `degree` (the maps' common degree): `p`'s bounds then `q`'s; degree 1: `p`'s slopes
    /// `+ 0.0`, `0.0 +` `q`'s slopes, intercept `p + q` (a constant piece counts as zero
    /// slopes); degree 0: the sum of the constants. This is what embedding both pieces and
    /// intersecting them yields. `p.dim() + q.dim() <= MAX_DIM` (checked in debug builds).
    #[inline]
    pub(crate) fn product_unchecked(p: &IvPBox, q: &IvPBox, degree: u8) -> IvPBox {
        let (d1, d2) = (p.dim(), q.dim());
        debug_assert!(d1 + d2 <= MAX_DIM && degree <= 1);
        let mut bnd = [ZERO_BOUND; MAX_DIM];
        bnd[..d1].copy_from_slice(p.bounds());
        bnd[d1..d1 + d2].copy_from_slice(q.bounds());
        let mut w = [0.0; MAX_DIM + 1];
        if degree == 0 {
            w[0] = p.w[0] + q.w[0];
        } else {
            for d in 0..d1 {
                w[d] = p.slope(d) + 0.0;
            }
            for d in 0..d2 {
                w[d1 + d] = 0.0 + q.slope(d);
            }
            w[d1 + d2] = p.intercept() + q.intercept();
        }
        IvPBox { dim: (d1 + d2) as u8, degree, bnd, w }
    }

    /// The whole-domain box with zero weights (MOOS-IvP `domainToBox`), degree 1.
    pub fn universe(domain: &crate::domain::IvPDomain) -> Result<Self, BoxError> {
        let dim = domain.size();
        if dim > MAX_DIM {
            return Err(BoxError::TooManyDims(dim));
        }
        let mut b = [ZERO_BOUND; MAX_DIM];
        for d in 0..dim {
            b[d] = Bound::incl(0, domain.points(d) as i32 - 1);
        }
        Self::from_slices(&b[..dim], 1, &[0.0; MAX_DIM + 1][..dim + 1])
    }

    /// A linear piece `intercept + sum_d slopes[d] * p[d]` on the inclusive intervals
    /// `ranges[d] = (lo, hi)`.
    pub fn linear(ranges: &[(i32, i32)], slopes: &[f64], intercept: f64) -> Result<Self, BoxError> {
        if ranges.len() > MAX_DIM || slopes.len() > MAX_DIM {
            return Err(BoxError::TooManyDims(ranges.len().max(slopes.len())));
        }
        let mut b = [ZERO_BOUND; MAX_DIM];
        for (d, &(lo, hi)) in ranges.iter().enumerate() {
            b[d] = Bound::incl(lo, hi);
        }
        let mut w = [0.0; MAX_DIM + 1];
        w[..slopes.len()].copy_from_slice(slopes);
        w[slopes.len()] = intercept;
        Self::from_slices(&b[..ranges.len()], 1, &w[..slopes.len() + 1])
    }

    /// A constant piece on the inclusive intervals `ranges[d] = (lo, hi)`.
    pub fn constant(ranges: &[(i32, i32)], value: f64) -> Result<Self, BoxError> {
        if ranges.len() > MAX_DIM {
            return Err(BoxError::TooManyDims(ranges.len()));
        }
        let mut b = [ZERO_BOUND; MAX_DIM];
        for (d, &(lo, hi)) in ranges.iter().enumerate() {
            b[d] = Bound::incl(lo, hi);
        }
        Self::from_slices(&b[..ranges.len()], 0, &[value])
    }

    /// Number of dimensions.
    #[inline]
    pub fn dim(&self) -> usize {
        usize::from(self.dim)
    }

    /// 0 = constant, 1 = linear.
    #[inline]
    pub fn degree(&self) -> u8 {
        self.degree
    }

    /// All per-dimension intervals.
    #[inline]
    pub fn bounds(&self) -> &[Bound] {
        &self.bnd[..usize::from(self.dim)]
    }

    /// Interval of dimension `d`.
    #[inline]
    pub fn bound(&self, d: usize) -> Bound {
        self.bounds()[d]
    }

    /// Replace the interval of dimension `d`.
    pub fn set_bound(&mut self, d: usize, b: Bound) -> Result<(), BoxError> {
        if d >= self.dim() {
            return Err(BoxError::DimMismatch(d, self.dim()));
        }
        if b.is_empty() {
            return Err(BoxError::EmptyInterval { dim: d, lo: b.lo, hi: b.hi });
        }
        self.bnd[d] = b;
        Ok(())
    }

    /// Weights (see the type docs for the layout).
    #[inline]
    pub fn weights(&self) -> &[f64] {
        &self.w[..self.wtc()]
    }

    /// Weight count `degree * dim + 1`.
    #[inline]
    pub fn wtc(&self) -> usize {
        usize::from(self.degree) * usize::from(self.dim) + 1
    }

    /// Mutable weights (the layout cannot change).
    #[inline]
    pub fn weights_mut(&mut self) -> &mut [f64] {
        let n = self.wtc();
        &mut self.w[..n]
    }

    /// The intercept (degree 1) or constant (degree 0).
    #[inline]
    pub fn intercept(&self) -> f64 {
        self.w[self.wtc() - 1]
    }

    /// Slope of dimension `d` (0 for a constant box).
    #[inline]
    pub fn slope(&self, d: usize) -> f64 {
        if self.degree == 1 {
            self.w[d]
        } else {
            0.0
        }
    }

    /// True if the integer point lies in the box (`p.len()` must be `dim`).
    #[inline]
    pub fn contains(&self, p: &[i32]) -> bool {
        p.len() == self.dim() && self.bounds().iter().zip(p).all(|(b, &x)| b.contains(x))
    }

    /// Value of the interior function at integer point `p`, regardless of containment:
    /// intercept first, then dimensions 0..dim-1 in order (bit-exact with MOOS-IvP).
    #[inline]
    pub fn eval(&self, p: &[i32]) -> f64 {
        if self.degree == 0 {
            return self.w[0];
        }
        let dim = self.dim();
        let mut v = self.w[dim];
        for d in 0..dim {
            v += self.w[d] * f64::from(p[d]);
        }
        v
    }

    /// Maximum of the interior function over the box (inclusivity ignored, as MOOS-IvP).
    #[inline]
    pub fn max_val(&self) -> f64 {
        if self.degree == 0 {
            return self.w[0];
        }
        let dim = self.dim();
        if dim == 2 {
            // The helm's case, unrolled (same operations, same order).
            let (w0, w1) = (self.w[0], self.w[1]);
            let mut v = self.w[2];
            v += if w0 < 0.0 {
                w0 * f64::from(self.bnd[0].lo)
            } else {
                w0 * f64::from(self.bnd[0].hi)
            };
            v += if w1 < 0.0 {
                w1 * f64::from(self.bnd[1].lo)
            } else {
                w1 * f64::from(self.bnd[1].hi)
            };
            return v;
        }
        let mut v = self.w[dim];
        for d in 0..dim {
            let w = self.w[d];
            v +=
                if w < 0.0 { w * f64::from(self.bnd[d].lo) } else { w * f64::from(self.bnd[d].hi) };
        }
        v
    }

    /// Minimum of the interior function over the box (inclusivity ignored).
    #[inline]
    pub fn min_val(&self) -> f64 {
        if self.degree == 0 {
            return self.w[0];
        }
        let dim = self.dim();
        if dim == 2 {
            let (w0, w1) = (self.w[0], self.w[1]);
            let mut v = self.w[2];
            v += if w0 < 0.0 {
                w0 * f64::from(self.bnd[0].hi)
            } else {
                w0 * f64::from(self.bnd[0].lo)
            };
            v += if w1 < 0.0 {
                w1 * f64::from(self.bnd[1].hi)
            } else {
                w1 * f64::from(self.bnd[1].lo)
            };
            return v;
        }
        let mut v = self.w[dim];
        for d in 0..dim {
            let w = self.w[d];
            v +=
                if w < 0.0 { w * f64::from(self.bnd[d].hi) } else { w * f64::from(self.bnd[d].lo) };
        }
        v
    }

    /// The point where [`max_val`](Self::max_val) is reached, written into `out` (length `dim`):
    /// per dimension `lo` if the slope is negative, else `hi` (a zero slope picks the high end);
    /// a constant box gives the integer midpoint `lo + (hi - lo) / 2`.
    pub fn max_pt(&self, out: &mut [i32]) {
        for (d, b) in self.bounds().iter().enumerate() {
            out[d] = if self.degree == 0 {
                b.lo + (b.hi - b.lo) / 2
            } else if self.w[d] < 0.0 {
                b.lo
            } else {
                b.hi
            };
        }
    }

    /// MOOS-IvP `isPtBox`: every dimension is `[x, x]` (both inclusive) or `(x-1, x)` (both
    /// exclusive).
    pub fn is_point(&self) -> bool {
        self.dim > 0
            && self.bounds().iter().all(|b| {
                (b.lo == b.hi && b.lo_incl && b.hi_incl)
                    || (b.hi == b.lo + 1 && !b.lo_incl && !b.hi_incl)
            })
    }

    /// True if the two boxes overlap in every dimension (equal boundaries overlap only if both
    /// touching ends are inclusive).
    pub fn intersects(&self, o: &IvPBox) -> bool {
        self.dim == o.dim && self.bounds().iter().zip(o.bounds()).all(|(a, b)| a.overlaps(b))
    }

    /// The intersection box (tighter bounds) carrying the **sum** of both weight vectors; None if
    /// the boxes do not intersect or differ in dimension. A constant box added to a linear one
    /// contributes to the intercept.
    pub fn intersect(&self, o: &IvPBox) -> Option<IvPBox> {
        if !self.intersects(o) {
            return None;
        }
        let mut r = *self;
        for d in 0..self.dim() {
            r.bnd[d] = self.bnd[d].tighten(&o.bnd[d]);
        }
        if self.degree == o.degree {
            for i in 0..self.wtc() {
                r.w[i] = self.w[i] + o.w[i];
            }
        } else {
            let (lin, con) = if self.degree == 1 { (self, o) } else { (o, self) };
            r.degree = 1;
            r.w = lin.w;
            let n = lin.wtc();
            r.w[n - 1] += con.w[0];
        }
        Some(r)
    }

    /// Multiply every weight by `k`.
    #[inline]
    pub fn scale(&mut self, k: f64) {
        if self.wtc() == 3 {
            self.w[0] *= k;
            self.w[1] *= k;
            self.w[2] *= k;
            return;
        }
        for w in self.weights_mut() {
            *w *= k;
        }
    }

    /// `add_scalar(c)` then `scale(k)` on a 2-D linear box, returning its new
    /// `(min_val, max_val)`: the same operations in the same order (so the same bits), on the
    /// fixed-size fields (the helm's normalization of course x speed pieces).
    #[inline(always)]
    pub(crate) fn shift_scale_2d(&mut self, c: f64, k: f64) -> (f64, f64) {
        debug_assert!(self.dim == 2 && self.degree == 1);
        let w = &mut self.w;
        w[2] += c;
        w[0] *= k;
        w[1] *= k;
        w[2] *= k;
        self.val_range_2d()
    }

    /// `(min_val, max_val)` of a 2-D linear box: per dimension the bound each one uses is
    /// chosen once (low end for the minimum unless the slope is negative), then the same
    /// products and sums in the same order as [`min_val`](Self::min_val) and
    /// [`max_val`](Self::max_val), so the same bits.
    #[inline(always)]
    fn val_range_2d(&self) -> (f64, f64) {
        let w = &self.w;
        let (mut lo, mut hi) = (w[2], w[2]);
        for d in 0..2 {
            let b = self.bnd[d];
            let (a, z) = if w[d] < 0.0 { (b.hi, b.lo) } else { (b.lo, b.hi) };
            lo += w[d] * f64::from(a);
            hi += w[d] * f64::from(z);
        }
        (lo, hi)
    }

    /// `(min_val(), max_val())` in one pass (the same bits as the two calls).
    #[inline]
    pub fn val_range(&self) -> (f64, f64) {
        if self.degree == 0 {
            return (self.w[0], self.w[0]);
        }
        if self.dim == 2 {
            return self.val_range_2d();
        }
        let dim = self.dim();
        let (mut lo, mut hi) = (self.w[dim], self.w[dim]);
        for d in 0..dim {
            let (w, b) = (self.w[d], self.bnd[d]);
            let (a, z) = if w < 0.0 { (b.hi, b.lo) } else { (b.lo, b.hi) };
            lo += w * f64::from(a);
            hi += w * f64::from(z);
        }
        (lo, hi)
    }

    /// Add `c` to the intercept / constant.
    #[inline]
    pub fn add_scalar(&mut self, c: f64) {
        let n = self.wtc();
        self.w[n - 1] += c;
    }

    /// Embed into a larger domain ("transDomain", ivp.md §3.4): `map[d]` is the new position of
    /// old dimension `d`; `new_points[e]` is the point count of new dimension `e`. New dimensions
    /// get the full inclusive range and zero slope; the intercept is kept.
    pub fn embed(&self, map: &[usize], new_points: &[u32]) -> Result<IvPBox, BoxError> {
        Self::check_embedding(self.dim(), map, new_points)?;
        Ok(self.embed_unchecked(map, &Self::full_bounds(new_points), new_points.len()))
    }

    /// The checks of [`embed`](Self::embed) for a `dim`-D box.
    pub(crate) fn check_embedding(
        dim: usize,
        map: &[usize],
        new_points: &[u32],
    ) -> Result<(), BoxError> {
        let nd = new_points.len();
        if nd > MAX_DIM {
            return Err(BoxError::TooManyDims(nd));
        }
        if map.len() != dim {
            return Err(BoxError::BadMapping(format!("{} entries for a {}-D box", map.len(), dim)));
        }
        let mut used = [false; MAX_DIM];
        for &m in map {
            if m >= nd || used[m] {
                return Err(BoxError::BadMapping(format!(
                    "target dimension {m} out of range or repeated"
                )));
            }
            used[m] = true;
        }
        Ok(())
    }

    /// Full inclusive range of every new dimension (unused entries as in a fresh box).
    pub(crate) fn full_bounds(new_points: &[u32]) -> [Bound; MAX_DIM] {
        let mut bnd = [ZERO_BOUND; MAX_DIM];
        for (e, &p) in new_points.iter().enumerate().take(MAX_DIM) {
            bnd[e] = Bound::incl(0, i32::try_from(p).unwrap_or(i32::MAX).saturating_sub(1));
        }
        bnd
    }

    /// [`embed`](Self::embed) for a mapping that passed [`check_embedding`](Self::check_embedding),
    /// with `full = full_bounds(new_points)` and `nd = new_points.len()`.
    #[inline]
    pub(crate) fn embed_unchecked(
        &self,
        map: &[usize],
        full: &[Bound; MAX_DIM],
        nd: usize,
    ) -> IvPBox {
        let mut r =
            IvPBox { dim: nd as u8, degree: self.degree, bnd: *full, w: [0.0; MAX_DIM + 1] };
        for (d, &m) in map.iter().enumerate() {
            r.bnd[m] = self.bnd[d];
        }
        if self.degree == 0 {
            r.w[0] = self.w[0];
        } else {
            for (d, &m) in map.iter().enumerate() {
                r.w[m] = self.w[d];
            }
            r.w[nd] = self.w[self.dim()];
        }
        r
    }

    /// [`embed_unchecked`](Self::embed_unchecked) in place (the same box, without building a
    /// copy), with short paths for a 1-D box (a course-only or speed-only function in a
    /// course x speed problem) and for two swapped variables. The entries beyond the old dimension and weight count are zero
    /// (every constructor leaves them so), as `embed_unchecked` writes them.
    #[inline]
    pub(crate) fn embed_mut(&mut self, map: &[usize], full: &[Bound; MAX_DIM], nd: usize) {
        if let [m] = *map {
            let (b0, w0, w1) = (self.bnd[0], self.w[0], self.w[1]);
            self.bnd = *full;
            self.bnd[m] = b0;
            if self.degree == 1 {
                self.w = [0.0; MAX_DIM + 1];
                self.w[m] = w0;
                self.w[nd] = w1;
            }
            self.dim = nd as u8;
            return;
        }
        if let ([1, 0], 2, 2) = (map, nd, self.dim) {
            // The two variables swapped (a course x speed function in pHelmIvP's speed x
            // course problem): the same moves as embed_unchecked, the weights beyond the
            // intercept staying zero.
            let b = self.bnd;
            self.bnd = *full;
            (self.bnd[0], self.bnd[1]) = (b[1], b[0]);
            if self.degree == 1 {
                self.w.swap(0, 1);
            }
            return;
        }
        *self = self.embed_unchecked(map, full, nd);
    }

    /// True if all weights are finite.
    pub fn is_finite(&self) -> bool {
        self.weights().iter().all(|w| w.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every stored entry (used or not) of a box, as bits.
    fn raw(b: &IvPBox) -> (u8, u8, [Bound; MAX_DIM], [u64; MAX_DIM + 1]) {
        (b.dim, b.degree, b.bnd, b.w.map(f64::to_bits))
    }

    /// In-place embedding writes exactly the box `embed_unchecked` builds, for prefix maps
    /// (the fast path) and permutations, constant and linear boxes.
    #[test]
    fn embed_mut_equals_embed_unchecked() {
        let mut rng = crate::test_rng::Lcg::new(7);
        let mut next = |m: i32| rng.below(m);
        let maps: [(&[usize], &[u32]); 6] = [
            (&[0], &[360, 31]),
            (&[1], &[31, 360]),
            (&[0, 1], &[360, 31, 5]),
            (&[1, 0], &[31, 360]),
            (&[0], &[360, 31, 5, 2]),
            (&[2, 0], &[360, 4, 31]),
        ];
        for (map, pts) in maps {
            let full = IvPBox::full_bounds(pts);
            for _ in 0..200 {
                let ranges: Vec<(i32, i32)> = map
                    .iter()
                    .map(|&m| {
                        let n = pts[m] as i32;
                        let (a, b) = (next(n), next(n));
                        (a.min(b), a.max(b))
                    })
                    .collect();
                let v = f64::from(next(2000) - 1000) / 8.0;
                let b = if next(3) == 0 {
                    IvPBox::constant(&ranges, v).unwrap()
                } else {
                    let s: Vec<f64> = map.iter().map(|_| f64::from(next(9) - 4) / 3.0).collect();
                    IvPBox::linear(&ranges, &s, if next(5) == 0 { -0.0 } else { v }).unwrap()
                };
                let want = b.embed_unchecked(map, &full, pts.len());
                let mut got = b;
                got.embed_mut(map, &full, pts.len());
                assert_eq!(raw(&got), raw(&want), "{map:?} {b:?}");
            }
        }
    }

    /// `val_range` gives the bits of `min_val` and `max_val`, any dimension and degree.
    #[test]
    fn val_range_equals_min_and_max_val() {
        let mut rng = crate::test_rng::Lcg::new(11);
        let mut next = |m: i32| rng.below(m);
        for _ in 0..4000 {
            let dim = 1 + next(4) as usize;
            let ranges: Vec<(i32, i32)> = (0..dim)
                .map(|_| {
                    let (a, b) = (next(400), next(400));
                    (a.min(b), a.max(b))
                })
                .collect();
            let mut vals = [0.0; MAX_DIM + 1];
            for v in vals.iter_mut() {
                *v = match next(6) {
                    0 => -0.0,
                    1 => 0.0,
                    _ => f64::from(next(2001) - 1000) / 7.0,
                };
            }
            let b = if next(4) == 0 {
                IvPBox::constant(&ranges, vals[0]).unwrap()
            } else {
                IvPBox::linear(&ranges, &vals[..dim], vals[dim]).unwrap()
            };
            let (lo, hi) = b.val_range();
            assert_eq!(
                (lo.to_bits(), hi.to_bits()),
                (b.min_val().to_bits(), b.max_val().to_bits())
            );
        }
    }

    /// The coupler's product piece equals embedding both pieces and intersecting them.
    #[test]
    fn product_equals_embedded_intersection() {
        let p = IvPBox::linear(&[(3, 40)], &[0.5], -2.25).unwrap();
        let q = IvPBox::linear(&[(0, 9)], &[-1.5], 7.0).unwrap();
        let pts = [360u32, 31];
        let pe = p.embed(&[0], &pts).unwrap();
        let qe = q.embed(&[1], &pts).unwrap();
        let want = pe.intersect(&qe).unwrap();
        let got = IvPBox::product_unchecked(&p, &q, 1);
        assert_eq!(raw(&got), raw(&want));
        let (pc, qc) =
            (IvPBox::constant(&[(3, 40)], 4.0).unwrap(), IvPBox::constant(&[(0, 9)], 0.5).unwrap());
        let want = pc.embed(&[0], &pts).unwrap().intersect(&qc.embed(&[1], &pts).unwrap()).unwrap();
        assert_eq!(raw(&IvPBox::product_unchecked(&pc, &qc, 0)), raw(&want));
    }
}
