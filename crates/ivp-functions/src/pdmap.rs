//! [`PdMap`]: a domain plus an ordered array of pieces, with a gel grid that accelerates point
//! evaluation and the solver's piece queries (ivp.md §4.1, §4.2).

use std::sync::OnceLock;

use thiserror::Error;

use crate::domain::IvPDomain;
use crate::pbox::{Bound, BoxError, IvPBox};

/// Why a piece map could not be built or transformed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PdMapError {
    /// A piece has a different dimension than the domain.
    #[error("piece {piece} has {got} dimensions, the domain has {expected}")]
    PieceDim {
        /// Index of the piece in the array.
        piece: usize,
        /// Its dimension.
        got: usize,
        /// The domain size.
        expected: usize,
    },
    /// A piece reaches outside the domain's index range.
    #[error("piece {piece}, dimension {dim}: interval [{lo}, {hi}] outside [0, {max}]")]
    OutOfDomain {
        /// Index of the piece in the array.
        piece: usize,
        /// Dimension.
        dim: usize,
        /// Low bound.
        lo: i32,
        /// High bound.
        hi: i32,
        /// Highest valid index.
        max: i32,
    },
    /// The gel box has the wrong dimension.
    #[error("gel box has {got} dimensions, the domain has {expected}")]
    GelDim {
        /// Given.
        got: usize,
        /// Domain size.
        expected: usize,
    },
    /// Embedding target misses a variable of the function's domain or disagrees on its range.
    #[error("cannot embed: {0}")]
    Embed(String),
    /// Box-level failure.
    #[error(transparent)]
    Box(#[from] BoxError),
}

/// Acceleration grid layout: the domain cut into gels of `edge[d]` points, with an upper bound
/// of the pieces' `max_val` per gel. The per-gel piece lists ([`GelItems`]) are built
/// separately, on demand.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Grid {
    /// Gel edge length per dimension.
    pub(crate) edge: Vec<i32>,
    /// Number of gels per dimension.
    pub(crate) count: Vec<i32>,
    /// Flattening strides (last dimension fastest).
    pub(crate) stride: Vec<usize>,
    /// Per-gel max of `max_val` over its pieces (NEG_INFINITY for an empty gel).
    pub(crate) upper: Vec<f64>,
    /// Some piece is registered in more than one gel (the original's `dup_flag`).
    pub(crate) multi: bool,
    /// Total registrations (sum over pieces of the gels they overlap).
    regs: usize,
}

/// Per-gel piece lists in registration (piece-array) order, CSR layout.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GelItems {
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    fn build(dom: &IvPDomain, gel_hi: &[i32], boxes: &[IvPBox]) -> Grid {
        let dim = dom.size();
        let (edge, count) = grid_shape(dom, gel_hi);
        let mut stride = vec![1usize; dim];
        for d in (0..dim.saturating_sub(1)).rev() {
            stride[d] = stride[d + 1] * count[d + 1] as usize;
        }
        let ngels: usize = count.iter().map(|&c| c as usize).product();
        let mut ranges = [(0i32, 0i32); crate::pbox::MAX_DIM];
        let ranges = &mut ranges[..dim];
        let mut multi = false;
        let mut regs = 0usize;
        let mut upper = vec![f64::NEG_INFINITY; ngels];
        for b in boxes {
            let mv = b.max_val();
            gel_ranges(&edge, &count, b.bounds(), ranges);
            multi |= ranges.iter().any(|&(a, z)| a != z);
            for_each_gel(ranges, &stride, |g| {
                regs += 1;
                if mv > upper[g] {
                    upper[g] = mv;
                }
            });
        }
        Grid { edge, count, stride, upper, multi, regs }
    }

    fn build_items(&self, boxes: &[IvPBox]) -> GelItems {
        let dim = self.edge.len();
        let ngels = self.upper.len();
        let mut ranges = [(0i32, 0i32); crate::pbox::MAX_DIM];
        let ranges = &mut ranges[..dim];
        let mut offsets = vec![0u32; ngels + 1];
        if !self.multi {
            // One gel per piece: count, prefix-sum, fill.
            let mut gel_of_piece = Vec::with_capacity(boxes.len());
            for b in boxes {
                gel_ranges(&self.edge, &self.count, b.bounds(), ranges);
                let mut g = 0usize;
                for d in 0..dim {
                    g += ranges[d].0 as usize * self.stride[d];
                }
                gel_of_piece.push(g as u32);
                offsets[g + 1] += 1;
            }
            for g in 0..ngels {
                offsets[g + 1] += offsets[g];
            }
            let mut fill = offsets.clone();
            let mut items = vec![0u32; boxes.len()];
            for (i, &g) in gel_of_piece.iter().enumerate() {
                items[fill[g as usize] as usize] = i as u32;
                fill[g as usize] += 1;
            }
            return GelItems { offsets, items };
        }
        for b in boxes {
            gel_ranges(&self.edge, &self.count, b.bounds(), ranges);
            for_each_gel(ranges, &self.stride, |g| offsets[g + 1] += 1);
        }
        for g in 0..ngels {
            offsets[g + 1] += offsets[g];
        }
        let mut fill = offsets.clone();
        let mut items = vec![0u32; self.regs];
        for (i, b) in boxes.iter().enumerate() {
            gel_ranges(&self.edge, &self.count, b.bounds(), ranges);
            for_each_gel(ranges, &self.stride, |g| {
                items[fill[g] as usize] = i as u32;
                fill[g] += 1;
            });
        }
        GelItems { offsets, items }
    }

    /// True if gel `g` holds no piece.
    #[inline]
    pub(crate) fn gel_empty(&self, g: usize) -> bool {
        self.upper[g] == f64::NEG_INFINITY
    }

    #[inline]
    fn gel_of(&self, p: &[i32]) -> Option<usize> {
        let mut g = 0usize;
        for d in 0..self.edge.len() {
            let x = p[d];
            if x < 0 {
                return None;
            }
            let c = x / self.edge[d];
            if c >= self.count[d] {
                return None;
            }
            g += c as usize * self.stride[d];
        }
        Some(g)
    }
}

impl GelItems {
    #[inline]
    pub(crate) fn gel(&self, g: usize) -> &[u32] {
        &self.items[self.offsets[g] as usize..self.offsets[g + 1] as usize]
    }
}

/// Inclusive gel index ranges overlapped by the bounds. As MOOS-IvP `setIXBOX`: an exclusive
/// low bound starts one index later, but the high bound is used as is whatever its
/// inclusivity (this decides gel registration, query order and bounds, so it is kept).
/// Gel edge length and gel count per dimension of the grid of a map with this domain and gel
/// box.
pub(crate) fn grid_shape(dom: &IvPDomain, gel_hi: &[i32]) -> (Vec<i32>, Vec<i32>) {
    let dim = dom.size();
    let mut edge = Vec::with_capacity(dim);
    let mut count = Vec::with_capacity(dim);
    for d in 0..dim {
        let pts = dom.points(d) as i32;
        let l = (gel_hi[d].saturating_add(1)).clamp(2.min(pts), pts.max(1));
        edge.push(l);
        count.push((pts + l - 1) / l);
    }
    (edge, count)
}

#[inline]
pub(crate) fn gel_ranges(edge: &[i32], count: &[i32], bounds: &[Bound], out: &mut [(i32, i32)]) {
    for d in 0..edge.len() {
        let b = bounds[d];
        let lo = if b.lo_incl { b.lo } else { b.lo + 1 };
        let glo = (lo.max(0) / edge[d]).min(count[d] - 1);
        let ghi = (b.hi.clamp(0, edge[d] * count[d] - 1) / edge[d]).min(count[d] - 1);
        out[d] = (glo, ghi.max(glo));
    }
}

/// `(min over pieces of min_val, max over pieces of max_val)`, (0, 0) for no piece; same
/// comparisons and order as MOOS-IvP's `getMinWT` / `getMaxWT`.
fn scan_min_max(boxes: &[IvPBox]) -> (f64, f64) {
    let mut it = boxes.iter();
    let Some(b) = it.next() else { return (0.0, 0.0) };
    let (mut mn, mut mx) = b.val_range();
    for b in it {
        let (lo, hi) = b.val_range();
        if lo < mn {
            mn = lo;
        }
        if hi > mx {
            mx = hi;
        }
    }
    (mn, mx)
}

/// Visit the flattened index of every gel in the ranges (any order; used for registration).
fn for_each_gel(ranges: &[(i32, i32)], stride: &[usize], mut f: impl FnMut(usize)) {
    let dim = ranges.len();
    if dim == 0 {
        f(0);
        return;
    }
    let mut cur = [0i32; crate::pbox::MAX_DIM];
    for d in 0..dim {
        cur[d] = ranges[d].0;
    }
    loop {
        let mut g = 0usize;
        for d in 0..dim {
            g += cur[d] as usize * stride[d];
        }
        f(g);
        let mut d = dim;
        loop {
            if d == 0 {
                return;
            }
            d -= 1;
            if cur[d] < ranges[d].1 {
                cur[d] += 1;
                break;
            }
            cur[d] = ranges[d].0;
        }
    }
}

/// A piecewise-defined function's pieces over a domain (MOOS-IvP `PDMap`).
///
/// The piece array order is significant (solver tie-breaking, string encoding).
#[derive(Debug, Clone, PartialEq)]
pub struct PdMap {
    domain: IvPDomain,
    boxes: Vec<IvPBox>,
    gel_hi: Vec<i32>,
    /// Built on first use (point evaluation, solver); reset by every mutation.
    grid: OnceLock<Grid>,
    items: OnceLock<GelItems>,
    /// `(min_wt, max_wt)` if known: recorded by the passes that rewrite every weight, so a
    /// later range check needs no extra pass. Reset when unknown.
    minmax: Option<(f64, f64)>,
    /// Set with `minmax`: every piece's min/max value was finite.
    finite_vals: bool,
}

impl PdMap {
    /// A piece map with the default gel box (one gel over the whole domain). Every piece must
    /// have the domain's dimension and lie within its index range. The acceleration grid is
    /// built lazily, on first use.
    pub fn new(domain: IvPDomain, boxes: Vec<IvPBox>) -> Result<PdMap, PdMapError> {
        let dim = domain.size();
        if dim > crate::pbox::MAX_DIM {
            return Err(PdMapError::Box(BoxError::TooManyDims(dim)));
        }
        for (i, b) in boxes.iter().enumerate() {
            if b.dim() != dim {
                return Err(PdMapError::PieceDim { piece: i, got: b.dim(), expected: dim });
            }
            for d in 0..dim {
                let bd = b.bound(d);
                let max = domain.points(d) as i32 - 1;
                if bd.lo < 0 || bd.hi > max {
                    return Err(PdMapError::OutOfDomain {
                        piece: i,
                        dim: d,
                        lo: bd.lo,
                        hi: bd.hi,
                        max,
                    });
                }
            }
        }
        let gel_hi = (0..dim).map(|d| domain.points(d) as i32 - 1).collect();
        Ok(PdMap {
            domain,
            boxes,
            gel_hi,
            grid: OnceLock::new(),
            items: OnceLock::new(),
            minmax: None,
            finite_vals: false,
        })
    }

    /// A piece map from pieces known to be valid for `domain` (right dimension, inside the
    /// index range) and a gel box of the domain's dimension, as builders produce them; with
    /// the `(min_wt, max_wt)` the builder computed exactly as [`min_max`](Self::min_max) would.
    pub(crate) fn from_valid_parts(
        domain: IvPDomain,
        boxes: Vec<IvPBox>,
        gel_hi: Vec<i32>,
        minmax: Option<(f64, f64)>,
    ) -> PdMap {
        debug_assert_eq!(gel_hi.len(), domain.size());
        debug_assert!(boxes.iter().all(|b| b.dim() == domain.size()
            && (0..b.dim())
                .all(|d| b.bound(d).lo >= 0 && b.bound(d).hi < domain.points(d) as i32)));
        debug_assert!(minmax.is_none_or(|mm| mm.0.to_bits() == scan_min_max(&boxes).0.to_bits()
            && mm.1.to_bits() == scan_min_max(&boxes).1.to_bits()));
        PdMap {
            domain,
            boxes,
            gel_hi,
            grid: OnceLock::new(),
            items: OnceLock::new(),
            minmax,
            finite_vals: false,
        }
    }

    /// The domain.
    #[inline]
    pub fn domain(&self) -> &IvPDomain {
        &self.domain
    }

    /// The pieces, in array order.
    #[inline]
    pub fn boxes(&self) -> &[IvPBox] {
        &self.boxes
    }

    /// Number of pieces.
    #[inline]
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    /// True when there is no piece.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// Highest degree among the pieces (1 for an empty map).
    pub fn degree(&self) -> u8 {
        self.boxes.iter().map(|b| b.degree()).max().unwrap_or(1)
    }

    /// Gel box high values per dimension (gel edge length minus one).
    #[inline]
    pub fn gel_box(&self) -> &[i32] {
        &self.gel_hi
    }

    /// Set the gel box (edge length minus one per dimension) and rebuild the grid.
    pub fn set_gel_box(&mut self, gel_hi: Vec<i32>) -> Result<(), PdMapError> {
        if gel_hi.len() != self.domain.size() {
            return Err(PdMapError::GelDim { got: gel_hi.len(), expected: self.domain.size() });
        }
        self.gel_hi = gel_hi;
        self.grid = OnceLock::new();
        self.items = OnceLock::new();
        Ok(())
    }

    /// Build the acceleration grid now (it is otherwise built on first use).
    pub fn update_grid(&self) {
        let _ = self.items();
    }

    pub(crate) fn grid(&self) -> &Grid {
        self.grid.get_or_init(|| Grid::build(&self.domain, &self.gel_hi, &self.boxes))
    }

    pub(crate) fn items(&self) -> &GelItems {
        self.items.get_or_init(|| self.grid().build_items(&self.boxes))
    }

    /// Value at an integer grid point if exactly one piece contains it (MOOS-IvP grid-based
    /// `evalPoint`); None if the point is uncovered, covered twice, or outside the domain.
    /// Does not allocate.
    #[inline]
    pub fn eval_covered(&self, p: &[i32]) -> Option<f64> {
        if p.len() != self.domain.size() {
            return None;
        }
        let mut found: Option<usize> = None;
        let mut check = |i: usize| -> bool {
            if self.boxes[i].contains(p) {
                if found.is_some() {
                    return false;
                }
                found = Some(i);
            }
            true
        };
        let gi = self.grid().gel_of(p)?;
        for &i in self.items().gel(gi) {
            if !check(i as usize) {
                return None;
            }
        }
        found.map(|i| self.boxes[i].eval(p))
    }

    /// Point evaluation: the value of the single piece containing `p`, else 0.0 (ivp.md §4.1).
    #[inline]
    pub fn eval(&self, p: &[i32]) -> f64 {
        self.eval_covered(p).unwrap_or(0.0)
    }

    /// Number of pieces containing `p`.
    pub fn covering_count(&self, p: &[i32]) -> usize {
        self.boxes.iter().filter(|b| b.contains(p)).count()
    }

    /// Minimum over pieces of `min_val` (0 for an empty map).
    pub fn min_wt(&self) -> f64 {
        self.min_max().0
    }

    /// Maximum over pieces of `max_val` (0 for an empty map).
    pub fn max_wt(&self) -> f64 {
        self.min_max().1
    }

    /// `(min_wt, max_wt)` in one pass (or from the value recorded by the last transform).
    pub fn min_max(&self) -> (f64, f64) {
        if let Some(mm) = self.minmax {
            return mm;
        }
        scan_min_max(&self.boxes)
    }

    /// Multiply every weight of every piece by `k`.
    pub fn apply_weight(&mut self, k: f64) {
        self.transform(|b| b.scale(k));
    }

    /// Add `c` to every intercept.
    pub fn apply_scalar(&mut self, c: f64) {
        self.transform(|b| b.add_scalar(c));
    }

    /// MOOS-IvP `normalize(base, range)`: with `mn`/`mx` the min/max weights and `r = mx - mn`,
    /// do nothing if `r <= 0`, else `apply_scalar(base - mn)` then `apply_weight(range / r)`
    /// (done in one pass, with the same floating operations per weight).
    pub fn normalize(&mut self, base: f64, range: f64) {
        let (mn, mx) = self.min_max();
        let r = mx - mn;
        if r <= 0.0 {
            return;
        }
        let c = base - mn;
        let k = range / r;
        if c == 0.0 && k == 1.0 && self.unit_shift_scale_is_identity() {
            // Adding +0.0 and multiplying by 1.0 leaves every weight's bits as they are (no
            // intercept is -0.0), so the pieces, their value ranges and the min/max stay; the
            // weights are bounded, so every value range is finite (as the pass would record).
            self.minmax = Some((mn, mx));
            self.finite_vals = true;
            self.refresh_bounds();
            return;
        }
        if self.domain.size() == 2 {
            self.normalize_2d(c, k);
            return;
        }
        self.transform(|b| {
            b.add_scalar(c);
            b.scale(k);
        });
    }

    /// True if `add_scalar(0.0)` then `scale(1.0)` keeps every weight's bits (no intercept is
    /// -0.0, which the addition would turn into +0.0) and every weight is at most 1e290 in
    /// magnitude (so that every piece's value range, a sum of at most `MAX_DIM + 1` products
    /// of a weight and an i32 index, is finite). The normalization of a map already spanning
    /// exactly `[base, base + range]` then changes nothing (the helm's second normalization of
    /// a COLREGs function, and often the first).
    fn unit_shift_scale_is_identity(&self) -> bool {
        const NEG_ZERO: u64 = 0x8000_0000_0000_0000;
        self.boxes.iter().all(|b| {
            let w = b.weights();
            w.last().is_some_and(|i| i.to_bits() != NEG_ZERO) && w.iter().all(|x| x.abs() <= 1e290)
        })
    }

    /// `transform(|b| { b.add_scalar(c); b.scale(k) })` for a 2-D map, with the linear
    /// pieces' arithmetic written out (the same operations in the same order, so the same
    /// bits; the helm's common case, done once or twice per COLREGs function and tick).
    fn normalize_2d(&mut self, c: f64, k: f64) {
        #[inline(always)]
        fn step(b: &mut IvPBox, c: f64, k: f64) -> (f64, f64) {
            if b.degree() == 1 && b.dim() == 2 {
                b.shift_scale_2d(c, k)
            } else {
                b.add_scalar(c);
                b.scale(k);
                b.val_range()
            }
        }
        let mut it = self.boxes.iter_mut();
        let Some(first) = it.next() else { return };
        let (mut mn, mut mx) = step(first, c, k);
        // `x * 0.0` is a zero for a finite x and NaN otherwise, and NaN sticks: the sum is
        // zero exactly when every min and max value is finite.
        let mut nonfinite = mn * 0.0 + mx * 0.0;
        for b in it {
            let (lo, hi) = step(b, c, k);
            nonfinite += lo * 0.0 + hi * 0.0;
            if lo < mn {
                mn = lo;
            }
            if hi > mx {
                mx = hi;
            }
        }
        self.minmax = Some((mn, mx));
        self.finite_vals = nonfinite == 0.0;
        self.refresh_bounds();
    }

    /// MOOS-IvP `IvPProblem::addOF` on this map: if `max_wt - min_wt > 100`,
    /// `normalize(0, 100)`; then `apply_weight(pwt)`. One pass over the pieces (plus one to
    /// find the range if it is not known); every weight sees the same floating operations, in
    /// the same order, as the separate calls would apply.
    pub fn add_of_transform(&mut self, pwt: f64) {
        let (mn, mx) = self.min_max();
        let r = mx - mn;
        if r > 100.0 {
            let c = 0.0 - mn;
            let k = 100.0 / r;
            self.transform(|b| {
                b.add_scalar(c);
                b.scale(k);
                b.scale(pwt);
            });
        } else {
            self.transform(|b| b.scale(pwt));
        }
    }

    /// Rewrite every piece with `f`, recording the new min/max in the same pass.
    pub(crate) fn transform(&mut self, mut f: impl FnMut(&mut IvPBox)) {
        let mut mn = 0.0;
        let mut mx = 0.0;
        let mut finite = true;
        for (i, b) in self.boxes.iter_mut().enumerate() {
            f(b);
            let (lo, hi) = b.val_range();
            finite &= lo.is_finite() && hi.is_finite();
            if i == 0 || lo < mn {
                mn = lo;
            }
            if i == 0 || hi > mx {
                mx = hi;
            }
        }
        self.minmax = Some((mn, mx));
        self.finite_vals = finite;
        self.refresh_bounds();
    }

    fn refresh_bounds(&mut self) {
        self.grid = OnceLock::new();
        self.items = OnceLock::new();
    }

    /// Embed into `target` ("transDomain", ivp.md §3.4): every variable of this map must exist in
    /// `target` with the same range and point count. No-op if the domains are equal. The result
    /// keeps its gel box entries in their new dimensions; new dimensions get the full range.
    pub fn embed(&self, target: &IvPDomain) -> Result<PdMap, PdMapError> {
        let mut out = self.clone();
        out.embed_in_place(target)?;
        Ok(out)
    }

    /// [`embed`](Self::embed) without a copy: the pieces are rewritten in place (the mapping is
    /// checked once, not per piece). On error the map is left unchanged.
    pub fn embed_in_place(&mut self, target: &IvPDomain) -> Result<(), PdMapError> {
        if &self.domain == target {
            return Ok(());
        }
        let mut map = [0usize; crate::pbox::MAX_DIM];
        let sd = self.domain.size();
        if sd > map.len() {
            return Err(PdMapError::Box(BoxError::TooManyDims(sd)));
        }
        for (d, v) in self.domain.vars().iter().enumerate() {
            let Some(e) = target.index_of(v.name()) else {
                return Err(PdMapError::Embed(format!(
                    "variable '{}' is not in {}",
                    v.name(),
                    target
                )));
            };
            let tv = &target.vars()[e];
            if tv.low() != v.low() || tv.high() != v.high() || tv.points() != v.points() {
                return Err(PdMapError::Embed(format!(
                    "variable '{}' differs: {} vs {}",
                    v.name(),
                    self.domain,
                    target
                )));
            }
            map[d] = e;
        }
        let map = &map[..sd];
        let pts: Vec<u32> = (0..target.size()).map(|d| target.points(d)).collect();
        // The per-piece checks of `IvPBox::embed`, once (they depend only on the mapping):
        // distinct variable names map to distinct target dimensions.
        if !self.boxes.is_empty() {
            IvPBox::check_embedding(sd, map, &pts)?;
        }
        let full = IvPBox::full_bounds(&pts);
        for b in &mut self.boxes {
            b.embed_mut(map, &full, pts.len());
        }
        let mut gel_hi: Vec<i32> = pts.iter().map(|&p| p as i32 - 1).collect();
        for (d, &m) in map.iter().enumerate() {
            gel_hi[m] = self.gel_hi[d];
        }
        self.domain = target.clone();
        self.gel_hi = gel_hi;
        self.grid = OnceLock::new();
        self.items = OnceLock::new();
        self.minmax = None;
        self.finite_vals = false;
        Ok(())
    }

    /// True if all weights are finite (a NaN or infinite weight always makes a piece's min or
    /// max value non-finite, which the last transform recorded; otherwise scan).
    pub fn is_finite(&self) -> bool {
        if self.minmax.is_some() && self.finite_vals {
            return true;
        }
        self.boxes.iter().all(|b| b.is_finite())
    }

    /// Consume into the domain and pieces.
    pub fn into_parts(self) -> (IvPDomain, Vec<IvPBox>) {
        (self.domain, self.boxes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The written-out 2-D normalization gives the generic transform's bits.
    /// The generic path `normalize(0, 100)` must equal: shift by the minimum, then scale to
    /// 100 over the range.
    fn normalize_by_transform(m: &mut PdMap) {
        let (mn, mx) = m.min_max();
        let (c, k) = (0.0 - mn, 100.0 / (mx - mn));
        m.transform(|b| {
            b.add_scalar(c);
            b.scale(k);
        });
    }

    #[test]
    fn normalize_2d_matches_generic() {
        let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
        let mut rng = crate::test_rng::Lcg::new(99);
        let mut next = |m: i32| rng.below(m);
        for _ in 0..50 {
            let mut boxes = Vec::new();
            for _ in 0..40 {
                let (a, b) = (next(360), next(360));
                let (c, d) = (next(31), next(31));
                let r = [(a.min(b), a.max(b)), (c.min(d), c.max(d))];
                let v = f64::from(next(1000) - 300) / 7.0;
                boxes.push(if next(4) == 0 {
                    IvPBox::constant(&r, v).unwrap()
                } else {
                    let s = [f64::from(next(9) - 4) / 3.0, f64::from(next(9) - 4) / 11.0];
                    IvPBox::linear(&r, &s, v).unwrap()
                });
            }
            let mut fast = PdMap::new(dom.clone(), boxes).unwrap();
            let mut slow = fast.clone();
            fast.normalize(0.0, 100.0);
            normalize_by_transform(&mut slow);
            for (a, b) in fast.boxes().iter().zip(slow.boxes()) {
                let bits = |x: &IvPBox| x.weights().iter().map(|w| w.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(a), bits(b));
            }
            let (f, s) = (fast.min_max(), slow.min_max());
            assert_eq!((f.0.to_bits(), f.1.to_bits()), (s.0.to_bits(), s.1.to_bits()));
            assert_eq!(fast.finite_vals, slow.finite_vals);
        }
    }

    /// A map already spanning exactly [0, 100] is normalized without a pass over its pieces
    /// when nothing can change; the result (weights, min/max, finiteness record) is the
    /// generic transform's, with and without -0.0 intercepts (which force the pass).
    #[test]
    fn issue_12_unit_normalize_fast_path_keeps_bits() {
        let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
        let mut rng = crate::test_rng::Lcg::new(7);
        let mut next = |m: i32| rng.below(m);
        let bits = |m: &PdMap| -> Vec<u64> {
            m.boxes().iter().flat_map(|b| b.weights().iter().map(|w| w.to_bits())).collect()
        };
        for round in 0..60 {
            let mut boxes = vec![
                IvPBox::constant(&[(0, 359), (0, 0)], 0.0).unwrap(),
                IvPBox::constant(&[(0, 359), (30, 30)], 100.0).unwrap(),
            ];
            for _ in 0..30 {
                let a = next(350);
                let c = next(25) + 1;
                let r = [(a, a + 5), (c, c + 3)];
                let v = if next(5) == 0 { -0.0 } else { f64::from(next(50)) };
                let s = [f64::from(next(3)) / 8.0, f64::from(next(3)) / 16.0];
                boxes.push(IvPBox::linear(&r, &s, v).unwrap());
            }
            if round % 2 == 0 {
                // No -0.0 intercept: the fast path applies.
                for b in &mut boxes {
                    b.add_scalar(0.0);
                }
            }
            let mut fast = PdMap::new(dom.clone(), boxes).unwrap();
            let mut slow = fast.clone();
            fast.normalize(0.0, 100.0);
            normalize_by_transform(&mut slow);
            assert_eq!(bits(&fast), bits(&slow), "round {round}");
            let (f, s) = (fast.min_max(), slow.min_max());
            assert_eq!((f.0.to_bits(), f.1.to_bits()), (s.0.to_bits(), s.1.to_bits()));
            assert_eq!(fast.finite_vals, slow.finite_vals);
        }
    }

    /// The 2-D normalization's finiteness record matches the generic transform's when a
    /// piece's value overflows, and a second normalize(0, 100) keeps the bits.
    #[test]
    fn normalize_2d_overflow_and_repeat() {
        let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
        let boxes = vec![
            IvPBox::linear(&[(0, 9), (0, 30)], &[1.0, -2.0], 5.0).unwrap(),
            IvPBox::linear(&[(10, 359), (0, 30)], &[1e306, 0.5], -0.0).unwrap(),
            IvPBox::constant(&[(0, 359), (0, 0)], 3.0).unwrap(),
        ];
        let mut fast = PdMap::new(dom.clone(), boxes).unwrap();
        let mut slow = fast.clone();
        fast.normalize_2d(-1e306, 2.0);
        slow.transform(|b| {
            b.add_scalar(-1e306);
            b.scale(2.0);
        });
        // A finite-weight map whose values overflow: recorded as not finite by both.
        assert!(!slow.finite_vals && slow.is_finite());
        assert_eq!(fast.finite_vals, slow.finite_vals);
        let bits = |m: &PdMap| -> Vec<u64> {
            m.boxes().iter().flat_map(|b| b.weights().iter().map(|w| w.to_bits())).collect()
        };
        assert_eq!(bits(&fast), bits(&slow));
        // Already in [0, 100] (normalize adds 0.0 and scales by 1.0): the weights keep their
        // bits, except that a -0.0 intercept becomes +0.0; and a map normalized twice.
        for icpt in [0.0, -0.0, 7.5] {
            let lin = |r: &[(i32, i32)], s: &[f64], c: f64| IvPBox::linear(r, s, c).unwrap();
            let maps = [
                vec![
                    lin(&[(0, 9), (0, 30)], &[0.0, 0.0], icpt),
                    lin(&[(10, 359), (0, 30)], &[0.25, 0.5], 1.0),
                ],
                vec![
                    lin(&[(0, 9), (0, 30)], &[0.0, 0.0], icpt),
                    IvPBox::constant(&[(10, 359), (0, 30)], 100.0).unwrap(),
                    lin(&[(10, 359), (0, 30)], &[0.0, 1.0], 70.0),
                ],
            ];
            for boxes in maps {
                let mut m = PdMap::new(dom.clone(), boxes).unwrap();
                for _ in 0..2 {
                    let mut fast = m.clone();
                    fast.normalize(0.0, 100.0);
                    normalize_by_transform(&mut m);
                    assert_eq!(bits(&fast), bits(&m), "intercept {icpt}");
                    let (f, s) = (fast.min_max(), m.min_max());
                    assert_eq!((f.0.to_bits(), f.1.to_bits()), (s.0.to_bits(), s.1.to_bits()));
                }
            }
        }
    }
}
