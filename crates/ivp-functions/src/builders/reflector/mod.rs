//! OF_Reflector: approximate an analytic function by IvP pieces (ivp.md §6.8).

mod apart;
mod autopeak;
mod cxx_sort;
mod parse;
mod pqueue;
mod regress;

use super::BuildError;
use crate::domain::IvPDomain;
use crate::function::IvPFunction;
use crate::pbox::{IvPBox, MAX_DIM};
use crate::pdmap::PdMap;

pub use parse::ReflectorParams;
use pqueue::PQueue;
use regress::Regressor;

const B: &str = "OF_Reflector";

/// Most pieces a reflector build may produce in its uniform stage.
pub(crate) const MAX_PIECES: u64 = 4_000_000;

/// An analytic objective function ("AOF") the [`Reflector`] samples.
///
/// The reflector calls [`eval`](Aof::eval) at grid points, handing both the grid indices and
/// the native values (`low + delta * index`, domain order) from reusable buffers: no allocation
/// per sample. Implementations typically precompute per-tick state (e.g. a COLREGs behavior's
/// CPA geometry) in the struct and keep `eval` cheap.
///
/// Closures can be used through [`AofNative`] (native values) and [`AofIndex`] (indices).
pub trait Aof {
    /// Utility at one grid point.
    fn eval(&self, index: &[i32], native: &[f64]) -> f64;

    /// MOOS-IvP `evalBox` on a point box, consulted only when [`eval`](Aof::eval) returned
    /// exactly `0.0` (the original's fallback). Default: 0.
    fn eval_box(&self, _index: &[i32], _native: &[f64]) -> f64 {
        0.0
    }

    /// [`eval`](Aof::eval) at the point `[i0, i1]` with native values `[n0, n1]` of a
    /// two-variable domain (the reflector's course x speed fast path). The default calls
    /// `eval`; an override must return the same value, bit for bit (it exists so that an AOF
    /// can be evaluated inline, without building the index and native slices).
    #[inline]
    fn eval2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        self.eval(&[i0, i1], &[n0, n1])
    }

    /// [`eval_box`](Aof::eval_box) at the point `[i0, i1]`, as [`eval2`](Aof::eval2) is to
    /// `eval`: the same value, bit for bit.
    #[inline]
    fn eval_box2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        self.eval_box(&[i0, i1], &[n0, n1])
    }

    /// Known maximum of the function, used for `plateau_region` pieces (constant value).
    fn known_max(&self) -> Option<f64> {
        None
    }

    /// Known minimum of the function, used for `basin_region` pieces (constant value).
    fn known_min(&self) -> Option<f64> {
        None
    }
}

impl<T: Aof + ?Sized> Aof for &T {
    fn eval(&self, index: &[i32], native: &[f64]) -> f64 {
        (**self).eval(index, native)
    }
    fn eval_box(&self, index: &[i32], native: &[f64]) -> f64 {
        (**self).eval_box(index, native)
    }
    #[inline]
    fn eval2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        (**self).eval2(i0, i1, n0, n1)
    }
    #[inline]
    fn eval_box2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        (**self).eval_box2(i0, i1, n0, n1)
    }
    fn known_max(&self) -> Option<f64> {
        (**self).known_max()
    }
    fn known_min(&self) -> Option<f64> {
        (**self).known_min()
    }
}

/// An [`Aof`] from a closure over native values (domain order).
///
/// ```
/// use ivp_functions::builders::{AofNative, Reflector};
/// use ivp_functions::domain::IvPDomain;
/// let dom = IvPDomain::new().with_var("x", 0.0, 10.0, 11).unwrap();
/// let aof = AofNative(|v: &[f64]| 10.0 - (v[0] - 4.0).abs());
/// let mut r = Reflector::new(&dom).unwrap();
/// r.set_params("uniform_piece = discrete @ x:2").unwrap();
/// let f = r.build(&aof, true).unwrap();
/// assert_eq!(f.pdmap().len(), 6);
/// ```
pub struct AofNative<F: Fn(&[f64]) -> f64>(pub F);

impl<F: Fn(&[f64]) -> f64> Aof for AofNative<F> {
    #[inline]
    fn eval(&self, _index: &[i32], native: &[f64]) -> f64 {
        (self.0)(native)
    }
}

/// An [`Aof`] from a closure over grid indices (domain order).
pub struct AofIndex<F: Fn(&[i32]) -> f64>(pub F);

impl<F: Fn(&[i32]) -> f64> Aof for AofIndex<F> {
    #[inline]
    fn eval(&self, index: &[i32], _native: &[f64]) -> f64 {
        (self.0)(index)
    }
}

/// An inclusive index box `[lo[d], hi[d]]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct IBox {
    pub lo: Vec<i32>,
    pub hi: Vec<i32>,
}

impl IBox {
    fn intersects(&self, o: &IBox) -> bool {
        (0..self.lo.len()).all(|d| self.lo[d] <= o.hi[d] && o.lo[d] <= self.hi[d])
    }
    fn is_point(&self) -> bool {
        (0..self.lo.len()).all(|d| self.lo[d] == self.hi[d])
    }
}

/// Pieces under construction, flat (no allocation per piece).
struct Pieces {
    dim: usize,
    wtc: usize,
    lo: Vec<i32>,
    hi: Vec<i32>,
    wts: Vec<f64>,
    /// +1 plateau, -1 basin, 0 normal.
    plat: Vec<i8>,
}

impl Pieces {
    fn new(dim: usize, degree: u8, cap: usize) -> Self {
        let wtc = if degree == 0 { 1 } else { dim + 1 };
        Pieces {
            dim,
            wtc,
            lo: Vec::with_capacity(cap * dim),
            hi: Vec::with_capacity(cap * dim),
            wts: Vec::with_capacity(cap * wtc),
            plat: Vec::with_capacity(cap),
        }
    }
    fn len(&self) -> usize {
        self.plat.len()
    }
    fn push(&mut self, lo: &[i32], hi: &[i32], plat: i8) {
        self.lo.extend_from_slice(lo);
        self.hi.extend_from_slice(hi);
        self.wts.extend(std::iter::repeat_n(0.0, self.wtc));
        self.plat.push(plat);
    }
    fn lo(&self, i: usize) -> &[i32] {
        &self.lo[i * self.dim..(i + 1) * self.dim]
    }
    fn hi(&self, i: usize) -> &[i32] {
        &self.hi[i * self.dim..(i + 1) * self.dim]
    }
    fn ibox(&self, i: usize) -> IBox {
        IBox { lo: self.lo(i).to_vec(), hi: self.hi(i).to_vec() }
    }
    fn touches(&self, i: usize, r: &IBox) -> bool {
        let (lo, hi) = (self.lo(i), self.hi(i));
        (0..self.dim).all(|d| lo[d] <= r.hi[d] && r.lo[d] <= hi[d])
    }
}

/// Append the tiles of `region` with edge lengths `edge`, in MOOS-IvP's (reversed) order:
/// generated with dimension 0 fastest, listed from the last generated to the first.
fn push_tiles(out: &mut Pieces, region: &IBox, edge: &[i32], plat: i8) {
    let dim = region.lo.len();
    let counts: Vec<i32> = (0..dim)
        .map(|d| {
            let len = region.hi[d] - region.lo[d] + 1;
            (len + edge[d] - 1) / edge[d]
        })
        .collect();
    let total: i64 = counts.iter().map(|&c| i64::from(c)).product();
    let mut lo = vec![0; dim];
    let mut hi = vec![0; dim];
    // Walk the generation order backwards: the last generated tile has every tile index at its
    // maximum, and dimension 0 changes fastest.
    let mut t = vec![0i32; dim];
    for d in 0..dim {
        t[d] = counts[d] - 1;
    }
    for _ in 0..total {
        for d in 0..dim {
            lo[d] = region.lo[d] + t[d] * edge[d];
            hi[d] = (lo[d] + edge[d] - 1).min(region.hi[d]);
        }
        out.push(&lo, &hi, plat);
        for d in 0..dim {
            if t[d] > 0 {
                t[d] -= 1;
                break;
            }
            t[d] = counts[d] - 1;
        }
    }
}

/// The parts of `p` outside `r` (which it must intersect), in MOOS-IvP's order: generated per
/// dimension from 0 up, the part above then the part below (trimming `p` to `r`'s span before
/// the next dimension), listed in reverse generation order.
fn remainder(p: &IBox, r: &IBox, out: &mut Vec<IBox>) {
    let dim = p.lo.len();
    let mut cur = p.clone();
    let start = out.len();
    for d in 0..dim {
        if cur.hi[d] > r.hi[d] {
            let mut part = cur.clone();
            part.lo[d] = r.hi[d] + 1;
            out.push(part);
        }
        if cur.lo[d] < r.lo[d] {
            let mut part = cur.clone();
            part.hi[d] = r.lo[d] - 1;
            out.push(part);
        }
        cur.lo[d] = cur.lo[d].max(r.lo[d]);
        cur.hi[d] = cur.hi[d].min(r.hi[d]);
    }
    out[start..].reverse();
}

/// An inclusive index box of at most [`MAX_DIM`] dimensions, by value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct FBox {
    lo: [i32; MAX_DIM],
    hi: [i32; MAX_DIM],
}

impl FBox {
    fn new(lo: &[i32], hi: &[i32]) -> Self {
        let mut b = FBox { lo: [0; MAX_DIM], hi: [0; MAX_DIM] };
        b.lo[..lo.len()].copy_from_slice(lo);
        b.hi[..hi.len()].copy_from_slice(hi);
        b
    }

    #[inline]
    fn intersects(&self, o: &FBox, dim: usize) -> bool {
        (0..dim).all(|d| self.lo[d] <= o.hi[d] && o.lo[d] <= self.hi[d])
    }

    /// [`remainder`] on fixed-size boxes (same parts, same order).
    fn remainder(&self, r: &FBox, dim: usize, out: &mut Vec<FBox>) {
        let mut cur = *self;
        let start = out.len();
        for d in 0..dim {
            if cur.hi[d] > r.hi[d] {
                let mut part = cur;
                part.lo[d] = r.hi[d] + 1;
                out.push(part);
            }
            if cur.lo[d] < r.lo[d] {
                let mut part = cur;
                part.hi[d] = r.lo[d] - 1;
                out.push(part);
            }
            cur.lo[d] = cur.lo[d].max(r.lo[d]);
            cur.hi[d] = cur.hi[d].min(r.hi[d]);
        }
        out[start..].reverse();
    }
}

/// Split `b` along dimension `d` at `lo + (len + 1) / 2`: `b` keeps the lower part, the upper
/// part is returned. None if that edge has a single point.
fn cut(lo: &mut [i32], hi: &mut [i32], d: usize) -> Option<(Vec<i32>, Vec<i32>)> {
    let len = hi[d] - lo[d] + 1;
    if len < 2 {
        return None;
    }
    let split = lo[d] + (len + 1) / 2;
    let mut nlo = lo.to_vec();
    let nhi = hi.to_vec();
    nlo[d] = split;
    hi[d] = split - 1;
    Some((nlo, nhi))
}

/// MOOS-IvP `OF_Reflector`: builds the pieces of an IvP function approximating an [`Aof`].
///
/// Stages (ivp.md §6.8): uniform tiling (from `uniform_piece` or `uniform_amount`), plateau and
/// basin regions, directed refinement (`refine_region` / `refine_piece` pairs), linear
/// regression of every piece, and error-driven smart refinement (`smart_amount`,
/// `smart_percent`, `smart_thresh`). Parameters are given as MOOS-IvP's parameter string
/// ([`set_params`](Self::set_params)) or through [`ReflectorParams`]; parse them once and reuse
/// the reflector every helm iteration with a new AOF.
///
/// Deviations: smart refinement is deterministic when its queue is full (see the queue notes);
/// auto peak keeps both halves of its uneven split non-empty.
#[derive(Debug, Clone)]
pub struct Reflector {
    domain: IvPDomain,
    params: ReflectorParams,
    degree: u8,
}

impl Reflector {
    /// A reflector over `domain` (degree 1, MOOS-IvP default parameters).
    pub fn new(domain: &IvPDomain) -> Result<Self, BuildError> {
        if domain.is_empty() {
            return Err(BuildError::Domain { builder: B, reason: "empty domain".into() });
        }
        if domain.size() > MAX_DIM {
            return Err(BuildError::Domain {
                builder: B,
                reason: format!("{} dimensions (pieces support at most {MAX_DIM})", domain.size()),
            });
        }
        Ok(Reflector { domain: domain.clone(), params: ReflectorParams::default(), degree: 1 })
    }

    /// Piecewise constant (0) or piecewise linear (1, default) interior functions.
    pub fn set_degree(&mut self, degree: u8) -> Result<(), BuildError> {
        if degree > 1 {
            return Err(BuildError::invalid(B, "degree", format!("{degree} (only 0 or 1)")));
        }
        self.degree = degree;
        Ok(())
    }

    /// The domain.
    pub fn domain(&self) -> &IvPDomain {
        &self.domain
    }

    /// Current parameters.
    pub fn params(&self) -> &ReflectorParams {
        &self.params
    }

    /// Mutable parameters (typed setters).
    pub fn params_mut(&mut self) -> &mut ReflectorParams {
        &mut self.params
    }

    /// Apply a MOOS-IvP parameter string, `"p1 = v1 # p2 = v2"` (ivp.md §6.8.2). The first
    /// unknown name or invalid value is returned as an error (MOOS-IvP: `create` returns 0).
    pub fn set_params(&mut self, text: &str) -> Result<(), BuildError> {
        self.params.apply_str(&self.domain, text)
    }

    /// Apply one named parameter (string value), as MOOS-IvP `setParam(name, value)`.
    pub fn set_param(&mut self, name: &str, value: &str) -> Result<(), BuildError> {
        self.params.apply(&self.domain, name, value)
    }

    /// True if a build may sample the AOF more than once at one grid point: only smart
    /// refinement and auto peak re-fit the parts of split pieces. The other stages fit
    /// disjoint pieces once each, and a piece's samples (corners, centre) are distinct points
    /// (coincident corners of a flat edge are copied, not re-sampled), so memoizing the AOF
    /// pays off only when this is true.
    pub fn samples_may_repeat(&self) -> bool {
        let p = &self.params;
        p.smart_amount > 0 || p.smart_percent > 0 || p.auto_peak
    }

    /// True if [`build`](Self::build) with these parameters can fail only through the AOF's
    /// values (a non-finite sample): the parameters take the uniform or the plateau path
    /// ([`uniform_only`](Self::uniform_only), [`plateaus_only`](Self::plateaus_only)) and pass
    /// every structural check that path makes, without sampling. False for the general path
    /// (refine pairs, smart refinement, auto peak), whose checks depend on the pieces built.
    pub fn fails_only_on_values(&self) -> bool {
        if self.uniform_only() {
            return self.uniform_layout().is_ok();
        }
        if self.plateaus_only() {
            return self.uniform_layout().is_ok() && self.disjoint_regions().is_ok();
        }
        false
    }

    /// Build the function: MOOS-IvP `create()` followed by `extractIvPFunction(normalize)`
    /// (normalization to `[0, 100]`). The result has pwt 10 and the gel box of the uniform
    /// grid (or the default one after directed refinement).
    pub fn build<A: Aof + ?Sized>(
        &self,
        aof: &A,
        normalize: bool,
    ) -> Result<IvPFunction, BuildError> {
        let core =
            |e: crate::pdmap::PdMapError| BuildError::Core { builder: B, reason: e.to_string() };
        let mut map = if self.uniform_only() {
            self.create_uniform(aof)?
        } else if self.plateaus_only() {
            self.create_plateaus(aof)?
        } else {
            let (pieces, gel_hi) = self.create(aof)?;
            self.pieces_to_map(pieces, gel_hi).map_err(core)?
        };
        if normalize {
            map.normalize(0.0, 100.0);
        }
        if !map.is_finite() {
            // Deviation: MOOS-IvP would hand NaN/inf weights to the solver.
            return Err(BuildError::NoFunction {
                builder: B,
                reason: "the AOF produced non-finite values".into(),
            });
        }
        Ok(IvPFunction::new(map))
    }

    /// Pieces of the general path into a map with the given gel box. The pieces are valid by
    /// construction (tiles, remainders and splits of tiles, validated regions), so they go in
    /// unchecked, with the map's min/max recorded on the way.
    fn pieces_to_map(
        &self,
        pieces: Pieces,
        gel_hi: Vec<i32>,
    ) -> Result<PdMap, crate::pdmap::PdMapError> {
        let dim = self.domain.size();
        if gel_hi.len() != dim {
            return Err(crate::pdmap::PdMapError::GelDim { got: gel_hi.len(), expected: dim });
        }
        let mut boxes = Vec::with_capacity(pieces.len());
        let (mut mn, mut mx) = (0.0f64, 0.0f64);
        for i in 0..pieces.len() {
            let w = &pieces.wts[i * pieces.wtc..(i + 1) * pieces.wtc];
            let b = IvPBox::incl_unchecked(pieces.lo(i), pieces.hi(i), self.degree, w);
            // PdMap::min_max's comparisons, in its order.
            let (bl, bh) = (b.min_val(), b.max_val());
            if i == 0 {
                (mn, mx) = (bl, bh);
            } else {
                if bl < mn {
                    mn = bl;
                }
                if bh > mx {
                    mx = bh;
                }
            }
            boxes.push(b);
        }
        let mm = (!boxes.is_empty()).then_some((mn, mx));
        Ok(PdMap::from_valid_parts(self.domain.clone(), boxes, gel_hi, mm))
    }

    /// True if only the uniform stage applies (no plateau / basin, no refine pair, no smart
    /// refinement, no auto peak): the common behavior case, built by
    /// [`create_uniform`](Self::create_uniform).
    fn uniform_only(&self) -> bool {
        let p = &self.params;
        p.plateaus.is_empty()
            && p.basins.is_empty()
            && p.refine_regions.len().min(p.refine_pieces.len()) == 0
            && p.smart_amount == 0
            && p.smart_percent == 0
            && !p.auto_peak
    }

    /// Stage 1 layout: point counts, tile edge lengths (capped at the point counts), gel box
    /// and tile count.
    fn uniform_layout(&self) -> Result<Layout, BuildError> {
        let p = &self.params;
        let dom = &self.domain;
        let dim = dom.size();
        let points: Vec<i32> = (0..dim).map(|d| dom.points(d) as i32).collect();
        validate(p, &points)?;
        let edge_raw = match &p.uniform_piece {
            Some(e) => e.clone(),
            None => gen_unif_box(&points, p.uniform_amount),
        };
        let gel = p.uniform_grid.clone().unwrap_or_else(|| edge_raw.clone());
        // Native lengths may exceed the point count; tiling with the capped length is identical.
        let edge: Vec<i32> = edge_raw.iter().zip(&points).map(|(&e, &n)| e.min(n)).collect();
        let gel_hi: Vec<i32> = gel.iter().map(|&g| g - 1).collect();
        // Deviation guard: MOOS-IvP would try to allocate any number of pieces; we refuse more
        // than MAX_PIECES instead of aborting on allocation failure.
        let tiles: u64 = (0..dim)
            .map(|d| ((points[d] + edge[d] - 1) / edge[d]) as u64)
            .fold(1u64, |a, x| a.saturating_mul(x));
        if tiles > MAX_PIECES {
            return Err(BuildError::NoFunction {
                builder: B,
                reason: format!("{tiles} uniform pieces requested (limit {MAX_PIECES})"),
            });
        }
        Ok(Layout { points, edge, gel_hi, tiles })
    }

    /// [`create`](Self::create) for [`uniform_only`](Self::uniform_only) parameters, straight
    /// into the piece map: the same tiles in the same order, fitted in that order with the
    /// same samples and arithmetic (so the same AOF calls and the same bits), without the
    /// intermediate piece list, and with the map's min/max recorded on the way.
    fn create_uniform<A: Aof + ?Sized>(&self, aof: &A) -> Result<PdMap, BuildError> {
        let Layout { points, edge, gel_hi, tiles } = self.uniform_layout()?;
        let dom = &self.domain;
        let dim = dom.size();
        let total = tiles as usize;
        let tables = value_tables(dom);
        let mut reg = Regressor::new(aof, tables, self.degree, self.params.strict_range);
        let mut boxes = Vec::with_capacity(total);
        let (e, n) = (&edge[..], &points[..]);
        let mm = match dim {
            1 => uniform_tiles::<1, A>(&mut reg, n, e, self.degree, &mut boxes),
            2 => uniform_tiles::<2, A>(&mut reg, n, e, self.degree, &mut boxes),
            3 => uniform_tiles::<3, A>(&mut reg, n, e, self.degree, &mut boxes),
            _ => uniform_tiles::<MAX_DIM, A>(&mut reg, n, e, self.degree, &mut boxes),
        };
        tracing::trace!(target: "ivp_functions::builders", pieces = total, evals = reg.evals, "OF_Reflector built (uniform)");
        Ok(PdMap::from_valid_parts(dom.clone(), boxes, gel_hi, mm))
    }

    /// True if the parameters add only plateau / basin regions to the uniform stage (no refine
    /// pair, no smart refinement, no auto peak): the COLREGs cpa-mode case, built by
    /// [`create_plateaus`](Self::create_plateaus).
    fn plateaus_only(&self) -> bool {
        let p = &self.params;
        (!p.plateaus.is_empty() || !p.basins.is_empty())
            && p.refine_regions.len().min(p.refine_pieces.len()) == 0
            && p.smart_amount == 0
            && p.smart_percent == 0
            && !p.auto_peak
    }

    /// [`create`](Self::create) for [`plateaus_only`](Self::plateaus_only) parameters,
    /// straight into the piece map: the same tiles, the same subtraction of the regions, the
    /// same pieces in the same order, fitted in that order with the same samples and
    /// arithmetic, on fixed-size boxes and without the intermediate piece list.
    fn create_plateaus<A: Aof + ?Sized>(&self, aof: &A) -> Result<PdMap, BuildError> {
        let Layout { points, edge, gel_hi, tiles } = self.uniform_layout()?;
        let order = self.disjoint_regions()?;
        let dom = &self.domain;
        let dim = dom.size();
        let tables = value_tables(dom);
        let mut reg = Regressor::new(aof, tables, self.degree, self.params.strict_range);
        let (e, n, t) = (&edge[..], &points[..], tiles as usize);
        let (boxes, mm) = match dim {
            1 => plateau_pieces::<1, A>(&mut reg, aof, n, e, t, &order, self.degree),
            2 => plateau_pieces::<2, A>(&mut reg, aof, n, e, t, &order, self.degree),
            3 => plateau_pieces::<3, A>(&mut reg, aof, n, e, t, &order, self.degree),
            _ => plateau_pieces::<MAX_DIM, A>(&mut reg, aof, n, e, t, &order, self.degree),
        };
        tracing::trace!(target: "ivp_functions::builders", pieces = boxes.len(), evals = reg.evals, "OF_Reflector built (plateaus)");
        Ok(PdMap::from_valid_parts(dom.clone(), boxes, gel_hi, mm))
    }

    /// The number of pieces [`build`](Self::build) would produce (MOOS-IvP `create()`'s
    /// return value).
    pub fn create_count<A: Aof + ?Sized>(&self, aof: &A) -> Result<usize, BuildError> {
        Ok(self.create(aof)?.0.len())
    }

    fn create<A: Aof + ?Sized>(&self, aof: &A) -> Result<(Pieces, Vec<i32>), BuildError> {
        let p = &self.params;
        let dom = &self.domain;
        let dim = dom.size();
        // Stage 1: uniform pieces.
        let Layout { points, edge, mut gel_hi, .. } = self.uniform_layout()?;
        let universe = IBox { lo: vec![0; dim], hi: points.iter().map(|&n| n - 1).collect() };
        let est: usize =
            (0..dim).map(|d| ((points[d] + edge[d] - 1) / edge[d]) as usize).product::<usize>()
                + (p.smart_amount as usize).min(1 << 16);
        let mut pcs = Pieces::new(dim, self.degree, est);
        push_tiles(&mut pcs, &universe, &edge, 0);

        if !p.plateaus.is_empty() || !p.basins.is_empty() {
            pcs = self.apply_plateaus(pcs, &edge)?;
        }

        // Stage 2: directed refinement.
        let pairs = p.refine_regions.len().min(p.refine_pieces.len());
        for k in 0..pairs {
            let region = &p.refine_regions[k];
            let rpiece = &p.refine_pieces[k];
            let ok = region.lo.len() == dim
                && rpiece.len() == dim
                && region.intersects(&universe)
                && (0..dim).all(|d| rpiece[d] <= region.hi[d] - region.lo[d] + 1);
            if !ok {
                tracing::warn!(
                    target: "ivp_functions::builders",
                    "OF_Reflector: refine pair {k} ignored (piece larger than region or region outside domain)"
                );
                continue;
            }
            let mut next = Pieces::new(dim, self.degree, pcs.len() + 64);
            let mut touching = Vec::new();
            for i in 0..pcs.len() {
                if pcs.touches(i, region) {
                    touching.push(i);
                } else {
                    next.push(pcs.lo(i), pcs.hi(i), pcs.plat[i]);
                }
            }
            let mut rem = Vec::new();
            for &i in &touching {
                rem.clear();
                remainder(&pcs.ibox(i), region, &mut rem);
                for r in &rem {
                    next.push(&r.lo, &r.hi, pcs.plat[i]);
                }
            }
            let rpiece: Vec<i32> =
                (0..dim).map(|d| rpiece[d].min(region.hi[d] - region.lo[d] + 1)).collect();
            let rtiles: u64 = (0..dim)
                .map(|d| ((region.hi[d] - region.lo[d] + rpiece[d]) / rpiece[d]) as u64)
                .fold(1u64, |a, x| a.saturating_mul(x));
            if rtiles.saturating_add(next.len() as u64) > MAX_PIECES {
                return Err(BuildError::NoFunction {
                    builder: B,
                    reason: format!(
                        "refine pair {k} asks for {rtiles} pieces (limit {MAX_PIECES})"
                    ),
                });
            }
            push_tiles(&mut next, region, &rpiece, 0);
            pcs = next;
            gel_hi = points.iter().map(|&n| n - 1).collect();
        }

        // Stage 3: regression of every piece (errors into the queue if smart refinement).
        let smart = p.smart_amount > 0 || p.smart_percent > 0;
        let mut pq = PQueue::new(if smart { p.queue_levels } else { 0 });
        let tables = value_tables(dom);
        let mut reg = Regressor::new(aof, tables, self.degree, p.strict_range);
        let wtc = pcs.wtc;
        for i in 0..pcs.len() {
            let err = fit_piece(&mut reg, &mut pcs, i, aof, wtc, smart);
            pq.insert(i as i64, err);
        }

        // Stage 4: smart refinement.
        if smart && !pq.is_null() {
            let psize = pcs.len() as i64;
            let pct_amt = (psize * i64::from(p.smart_percent)) / 100;
            let mut amt = i64::from(p.smart_amount).max(pct_amt);
            let mut worst_err = pq.best_val();
            let mut worst = pq.remove_best();
            while amt > 0 && worst != -1 && worst_err > p.smart_thresh {
                let wi = worst as usize;
                if wi < pcs.len() {
                    let (mut lo, mut hi) = (pcs.lo(wi).to_vec(), pcs.hi(wi).to_vec());
                    let mut sd = 0;
                    let mut sz = hi[0] - lo[0] + 1;
                    for d in 1..dim {
                        let s = hi[d] - lo[d] + 1;
                        if s > sz {
                            sz = s;
                            sd = d;
                        }
                    }
                    if let Some((nlo, nhi)) = cut(&mut lo, &mut hi, sd) {
                        pcs.lo[wi * dim..(wi + 1) * dim].copy_from_slice(&lo);
                        pcs.hi[wi * dim..(wi + 1) * dim].copy_from_slice(&hi);
                        let plat = pcs.plat[wi];
                        pcs.push(&nlo, &nhi, plat);
                        let ni = pcs.len() - 1;
                        let err1 = fit_piece(&mut reg, &mut pcs, wi, aof, wtc, true);
                        let err2 = fit_piece(&mut reg, &mut pcs, ni, aof, wtc, true);
                        if !pcs.ibox(wi).is_point() {
                            pq.insert(worst, err1);
                        }
                        if !pcs.ibox(ni).is_point() {
                            pq.insert(ni as i64, err2);
                        }
                        amt -= 1;
                    }
                }
                worst_err = pq.best_val();
                worst = pq.remove_best();
            }
        }
        // Stage 5: auto peak.
        if p.auto_peak {
            autopeak::auto_peak(&mut reg, &mut pcs, aof, p.auto_peak_max_pcs, self.degree);
        }
        tracing::trace!(target: "ivp_functions::builders", pieces = pcs.len(), evals = reg.evals, "OF_Reflector built");
        Ok((pcs, gel_hi))
    }

    /// The plateau / basin regions made disjoint (ivp.md §6.8.3) as RT_UniformX does
    /// ([`apart::disjoint_regions`]): plateaus first, then basins, in the order they are
    /// subtracted, with +1 for a plateau, -1 for a basin.
    fn disjoint_regions(&self) -> Result<Vec<(IBox, i8)>, BuildError> {
        apart::disjoint_regions(&self.params.plateaus, &self.params.basins)
    }

    /// Plateau / basin regions (ivp.md §6.8.3): made disjoint, tiles touching them replaced by
    /// their remainders (appended after the untouched tiles), then one piece per region.
    fn apply_plateaus(&self, pcs: Pieces, _edge: &[i32]) -> Result<Pieces, BuildError> {
        let order = self.disjoint_regions()?;
        // As RT_UniformX: subtract every plateau, then every basin, from the whole piece list
        // in turn; pieces touching the region are removed and their remainders outside it are
        // appended at the end of the list; then one piece per plateau, one per basin.
        let dim = pcs.dim;
        // Fixed-size boxes: no allocation per piece.
        let mut list: Vec<FBox> = (0..pcs.len()).map(|i| FBox::new(pcs.lo(i), pcs.hi(i))).collect();
        let mut keep: Vec<FBox> = Vec::with_capacity(list.len() + 64);
        let mut rem: Vec<FBox> = Vec::new();
        for (r, _) in &order {
            let r = FBox::new(&r.lo, &r.hi);
            keep.clear();
            rem.clear();
            for b in &list {
                if b.intersects(&r, dim) {
                    b.remainder(&r, dim, &mut rem);
                } else {
                    keep.push(*b);
                }
            }
            keep.extend_from_slice(&rem);
            std::mem::swap(&mut list, &mut keep);
        }
        let mut out = Pieces::new(dim, self.degree, list.len() + order.len());
        for b in &list {
            out.push(&b.lo[..dim], &b.hi[..dim], 0);
        }
        for (r, plat) in &order {
            out.push(&r.lo, &r.hi, *plat);
        }
        Ok(out)
    }
}

/// The tiles of the whole domain (`D` dimensions) in push_tiles order, each fitted as it is
/// made and appended to `boxes`; returns `(min_wt, max_wt)` computed as `PdMap::min_max`.
fn uniform_tiles<const D: usize, A: Aof + ?Sized>(
    reg: &mut Regressor<'_, A>,
    points: &[i32],
    edge: &[i32],
    degree: u8,
    boxes: &mut Vec<IvPBox>,
) -> Option<(f64, f64)> {
    let wtc = if degree == 0 { 1 } else { D + 1 };
    let mut counts = [0i32; D];
    let mut t = [0i32; D];
    let mut total = 1usize;
    for d in 0..D {
        counts[d] = (points[d] + edge[d] - 1) / edge[d];
        t[d] = counts[d] - 1;
        total *= counts[d] as usize;
    }
    if D == 2 && degree == 1 {
        if let Some(lin) = reg.lin2() {
            let tiles = TileWalk::<D>::new(points, edge, counts, t, total);
            let (mm, evals) = lin2_pieces(lin, tiles.map(|b| (b, None)), boxes);
            reg.evals += evals;
            return mm;
        }
    }
    let (mut lo, mut hi) = ([0i32; D], [0i32; D]);
    let mut w = [0.0f64; MAX_DIM + 1];
    let (mut mn, mut mx) = (0.0f64, 0.0f64);
    // As push_tiles: walk the generation order (dimension 0 fastest) backwards.
    for i in 0..total {
        for d in 0..D {
            lo[d] = t[d] * edge[d];
            hi[d] = (lo[d] + edge[d] - 1).min(points[d] - 1);
        }
        reg.fit(&lo, &hi, &mut w[..wtc], false);
        // IvPBox::min_val / max_val, then PdMap::min_max's comparisons in its order.
        let (bl, bh) = box_min_max::<D>(&lo, &hi, degree, &w);
        if i == 0 {
            (mn, mx) = (bl, bh);
        } else {
            if bl < mn {
                mn = bl;
            }
            if bh > mx {
                mx = bh;
            }
        }
        boxes.push(piece_box(&lo, &hi, degree, &w));
        for d in 0..D {
            if t[d] > 0 {
                t[d] -= 1;
                break;
            }
            t[d] = counts[d] - 1;
        }
    }
    (total > 0).then_some((mn, mx))
}

/// The tiles of a `D`-dimensional domain in push_tiles order (the generation order, dimension
/// 0 fastest, walked backwards), as [`uniform_tiles`] makes them.
struct TileWalk<'p, const D: usize> {
    points: &'p [i32],
    edge: &'p [i32],
    counts: [i32; D],
    t: [i32; D],
    left: usize,
}

impl<'p, const D: usize> TileWalk<'p, D> {
    fn new(points: &'p [i32], edge: &'p [i32], counts: [i32; D], t: [i32; D], n: usize) -> Self {
        TileWalk { points, edge, counts, t, left: n }
    }
}

impl<const D: usize> Iterator for TileWalk<'_, D> {
    type Item = DBox<D>;
    #[inline(always)]
    fn next(&mut self) -> Option<DBox<D>> {
        if self.left == 0 {
            return None;
        }
        self.left -= 1;
        let (mut lo, mut hi) = ([0i32; D], [0i32; D]);
        for d in 0..D {
            lo[d] = self.t[d] * self.edge[d];
            hi[d] = (lo[d] + self.edge[d] - 1).min(self.points[d] - 1);
        }
        for d in 0..D {
            if self.t[d] > 0 {
                self.t[d] -= 1;
                break;
            }
            self.t[d] = self.counts[d] - 1;
        }
        Some((lo, hi))
    }
}

/// The piece loop of [`uniform_tiles`] and [`plateau_pieces`] on a 2-D domain of degree 1
/// ([`Lin2Sink`] fed with `pieces` in order); returns the map's min/max and the number of AOF
/// evaluations.
#[inline(always)]
fn lin2_pieces<const D: usize, A: Aof + ?Sized>(
    lin: regress::Lin2<'_, A>,
    pieces: impl Iterator<Item = (DBox<D>, Option<f64>)>,
    boxes: &mut Vec<IvPBox>,
) -> (Option<(f64, f64)>, u64) {
    let mut sink = Lin2Sink::new(lin, boxes);
    for (b, known) in pieces {
        sink.piece(b, known);
    }
    sink.finish()
}

/// The pieces of a 2-D domain of degree 1, handed over one by one in the map's order: each
/// (`D == 2`) fitted by `lin` without feedback, or given its known constant (`Some(c)`:
/// weights `[0, 0, c]`, as [`fit_piece`]), appended to `boxes`, and the map's min/max kept
/// as `PdMap::min_max` computes it (the same comparisons in its order). The same pieces,
/// weights and bits as the general loops.
struct Lin2Sink<'b, 'r, A: Aof + ?Sized> {
    lin: regress::Lin2<'r, A>,
    boxes: &'b mut Vec<IvPBox>,
    evals: u64,
    mn: f64,
    mx: f64,
    first: bool,
}

impl<'b, 'r, A: Aof + ?Sized> Lin2Sink<'b, 'r, A> {
    fn new(lin: regress::Lin2<'r, A>, boxes: &'b mut Vec<IvPBox>) -> Self {
        Lin2Sink { lin, boxes, evals: 0, mn: 0.0, mx: 0.0, first: true }
    }

    #[inline(always)]
    fn piece<const D: usize>(&mut self, (lo, hi): DBox<D>, known: Option<f64>) {
        debug_assert_eq!(D, 2);
        let (lo, hi) = (&lo[..], &hi[..]);
        let (l0, l1, h0, h1) = (lo[0], lo[1], hi[0], hi[1]);
        let w = match known {
            Some(c) => [0.0, 0.0, c],
            None => {
                let (w, _, n) = self.lin.fit(l0, l1, h0, h1, false);
                self.evals += n;
                w
            }
        };
        // IvPBox::min_val / max_val (box_min_max's operations for D = 2, degree 1).
        let (mut bl, mut bh) = (w[2], w[2]);
        let s = w[0];
        bl += if s < 0.0 { s * f64::from(h0) } else { s * f64::from(l0) };
        bh += if s < 0.0 { s * f64::from(l0) } else { s * f64::from(h0) };
        let s = w[1];
        bl += if s < 0.0 { s * f64::from(h1) } else { s * f64::from(l1) };
        bh += if s < 0.0 { s * f64::from(l1) } else { s * f64::from(h1) };
        if self.first {
            (self.mn, self.mx) = (bl, bh);
            self.first = false;
        } else {
            if bl < self.mn {
                self.mn = bl;
            }
            if bh > self.mx {
                self.mx = bh;
            }
        }
        self.boxes.push(IvPBox::lin2_unchecked(l0, l1, h0, h1, w));
    }

    /// The map's min/max (None without pieces) and the number of AOF evaluations.
    fn finish(self) -> (Option<(f64, f64)>, u64) {
        ((!self.first).then_some((self.mn, self.mx)), self.evals)
    }
}

/// `IvPBox::min_val` and `max_val` of the piece `[lo, hi]` with weights `w` (the same
/// operations in the same order), without building the box first.
#[inline(always)]
fn box_min_max<const D: usize>(
    lo: &[i32; D],
    hi: &[i32; D],
    degree: u8,
    w: &[f64; MAX_DIM + 1],
) -> (f64, f64) {
    if degree == 0 {
        return (w[0], w[0]);
    }
    let (mut bl, mut bh) = (w[D], w[D]);
    for d in 0..D {
        let s = w[d];
        bl += if s < 0.0 { s * f64::from(hi[d]) } else { s * f64::from(lo[d]) };
        bh += if s < 0.0 { s * f64::from(lo[d]) } else { s * f64::from(hi[d]) };
    }
    (bl, bh)
}

/// `IvPBox::incl_unchecked(lo, hi, degree, &w[..wtc])` with the weight count a constant of
/// each branch (1 for degree 0, else `D + 1`), so that the weights are copied by moves rather
/// than a `memcpy` call of run-time length.
#[inline(always)]
fn piece_box<const D: usize>(
    lo: &[i32; D],
    hi: &[i32; D],
    degree: u8,
    w: &[f64; MAX_DIM + 1],
) -> IvPBox {
    if degree == 0 {
        IvPBox::incl_unchecked(lo, hi, 0, &w[..1])
    } else {
        IvPBox::incl_unchecked(lo, hi, degree, &w[..D + 1])
    }
}

/// An inclusive index box of `D` dimensions, by value.
type DBox<const D: usize> = ([i32; D], [i32; D]);

/// [`remainder`] on `D`-dimensional boxes (same parts, same order), written straight in the
/// final (reversed) order: the parts of dimension `d` are `p` trimmed to `r` in the
/// dimensions before `d`, listed from the last dimension down, the part below before the
/// part above.
fn remainder_d<const D: usize>(p: &DBox<D>, r: &DBox<D>, out: &mut Vec<DBox<D>>) {
    for d in (0..D).rev() {
        let below = p.0[d] < r.0[d];
        let above = p.1[d] > r.1[d];
        if !(below || above) {
            continue;
        }
        let mut base = *p;
        for e in 0..d {
            base.0[e] = base.0[e].max(r.0[e]);
            base.1[e] = base.1[e].min(r.1[e]);
        }
        if below {
            let mut part = base;
            part.1[d] = r.0[d] - 1;
            out.push(part);
        }
        if above {
            let mut part = base;
            part.0[d] = r.1[d] + 1;
            out.push(part);
        }
    }
}

/// The uniform tiles (push_tiles order) with every region of `regions` subtracted in turn as
/// [`Reflector::apply_plateaus`] does (for each region, the pieces it touches are removed,
/// the others keep their order, and their [`remainder_d`] parts are appended at the end),
/// handed to `keep` in the order of the resulting list.
///
/// Done without rescanning the list per region: a piece made before region `k` is
/// subtracted (a tile, or a part made by an earlier region) survives until the first later
/// region it touches, and the list always holds the survivors in the order they were made.
/// So each piece is queued under that first region (found for the tiles through the tile
/// grid, for the parts by a scan of the later regions); region `k` then splits its queue in
/// order, and the pieces no region touches are the result, in the order they were made:
/// the same pieces in the same order as the rescans.
fn subtract_regions<const D: usize>(
    points: &[i32],
    edge: &[i32],
    counts: [i32; D],
    t: [i32; D],
    total: usize,
    regions: &[DBox<D>],
    mut keep: impl FnMut(DBox<D>),
) {
    let nr = regions.len();
    let meets = |b: &DBox<D>, r: &DBox<D>| (0..D).all(|d| b.0[d] <= r.1[d] && r.0[d] <= b.1[d]);
    // The first region touching each tile (nr: none), tile (t_0, .., t_D-1) at sum t_d s_d.
    let mut stride = [0usize; D];
    let mut s = 1usize;
    for d in 0..D {
        stride[d] = s;
        s *= counts[d] as usize;
    }
    let mut first = vec![nr as u32; total];
    for (k, r) in regions.iter().enumerate().rev() {
        // Tiles of dimension d meeting [r.0[d], r.1[d]] (tile j spans j*e ..= j*e + e - 1,
        // cut at the last point).
        let (mut tlo, mut thi) = ([0i32; D], [0i32; D]);
        let mut empty = false;
        for d in 0..D {
            let (a, b) = (r.0[d].max(0), r.1[d].min(points[d] - 1));
            empty |= a > b;
            (tlo[d], thi[d]) = (a / edge[d], b / edge[d]);
        }
        if empty {
            continue;
        }
        let mut j = tlo;
        loop {
            let ix: usize = (0..D).map(|d| j[d] as usize * stride[d]).sum();
            first[ix] = k as u32;
            let mut d = 0;
            while d < D {
                if j[d] < thi[d] {
                    j[d] += 1;
                    break;
                }
                j[d] = tlo[d];
                d += 1;
            }
            if d == D {
                break;
            }
        }
    }
    let mut queues: Vec<Vec<DBox<D>>> = vec![Vec::new(); nr];
    // The walk visits the tiles from grid index total - 1 down to 0 (dimension 0 fastest).
    for (i, b) in TileWalk::<D>::new(points, edge, counts, t, total).enumerate() {
        let k = first[total - 1 - i] as usize;
        debug_assert_eq!(k, regions.iter().position(|r| meets(&b, r)).unwrap_or(nr));
        if k == nr {
            keep(b);
        } else {
            queues[k].push(b);
        }
    }
    let mut rem: Vec<DBox<D>> = Vec::new();
    for k in 0..nr {
        let queue = std::mem::take(&mut queues[k]);
        for b in &queue {
            rem.clear();
            remainder_d(b, &regions[k], &mut rem);
            for part in &rem {
                match (k + 1..nr).find(|&j| meets(part, &regions[j])) {
                    Some(j) => queues[j].push(*part),
                    None => keep(*part),
                }
            }
        }
    }
}

/// The pieces of [`Reflector::create_plateaus`]: the uniform tiles in push_tiles order, every
/// region of `order` subtracted in turn as [`Reflector::apply_plateaus`] does (untouched
/// pieces kept in order, remainders appended), then one piece per region; each fitted as
/// [`fit_piece`] does (without feedback) and appended to the result with `PdMap::min_max`'s
/// comparisons in its order.
fn plateau_pieces<const D: usize, A: Aof + ?Sized>(
    reg: &mut Regressor<'_, A>,
    aof: &A,
    points: &[i32],
    edge: &[i32],
    total: usize,
    order: &[(IBox, i8)],
    degree: u8,
) -> (Vec<IvPBox>, Option<(f64, f64)>) {
    let mut counts = [0i32; D];
    let mut t = [0i32; D];
    for d in 0..D {
        counts[d] = (points[d] + edge[d] - 1) / edge[d];
        t[d] = counts[d] - 1;
    }
    let dbox = |r: &IBox| {
        let mut b = ([0i32; D], [0i32; D]);
        b.0.copy_from_slice(&r.lo[..D]);
        b.1.copy_from_slice(&r.hi[..D]);
        b
    };
    let regions: Vec<DBox<D>> = order.iter().map(|(r, _)| dbox(r)).collect();
    let mut boxes = Vec::with_capacity(total + 64 + order.len());
    if D == 2 && degree == 1 {
        if let Some(lin) = reg.lin2() {
            // The pieces left of the tiles are fitted as they come, then the regions; a
            // region piece with a known value is that constant (as fit_piece).
            let (kmax, kmin) = (aof.known_max(), aof.known_min());
            let known = |plat: i8| match plat {
                1 => kmax,
                -1 => kmin,
                _ => None,
            };
            let mut sink = Lin2Sink::new(lin, &mut boxes);
            subtract_regions::<D>(points, edge, counts, t, total, &regions, |b| {
                sink.piece(b, None)
            });
            for (r, plat) in order {
                sink.piece(dbox(r), known(*plat));
            }
            let (mm, evals) = sink.finish();
            reg.evals += evals;
            return (boxes, mm);
        }
    }
    let mut list: Vec<DBox<D>> = Vec::with_capacity(total + 64);
    subtract_regions::<D>(points, edge, counts, t, total, &regions, |b| list.push(b));
    let wtc = if degree == 0 { 1 } else { D + 1 };
    let mut w = [0.0f64; MAX_DIM + 1];
    let mut mm: Option<(f64, f64)> = None;
    // One loop over the pieces then the regions, so that the fit is inlined once into it.
    let pieces = list.iter().map(|b| (*b, 0i8));
    let regions = order.iter().map(|(r, plat)| (dbox(r), *plat));
    let mut fit = |lo: &[i32; D], hi: &[i32; D], plat: i8| {
        let known = match plat {
            1 => aof.known_max(),
            -1 => aof.known_min(),
            _ => None,
        };
        if let Some(c) = known {
            w[..wtc].iter_mut().for_each(|x| *x = 0.0);
            w[wtc - 1] = c;
        } else {
            reg.fit(lo, hi, &mut w[..wtc], false);
        }
        let (bl, bh) = box_min_max::<D>(lo, hi, degree, &w);
        let b = piece_box(lo, hi, degree, &w);
        mm = Some(match mm {
            None => (bl, bh),
            Some((mut mn, mut mx)) => {
                if bl < mn {
                    mn = bl;
                }
                if bh > mx {
                    mx = bh;
                }
                (mn, mx)
            }
        });
        boxes.push(b);
    };
    for (b, plat) in pieces.chain(regions) {
        fit(&b.0, &b.1, plat);
    }
    (boxes, mm)
}

/// Native value of every index, per dimension: `low + delta * j`, as
/// [`IvPDomain::val`] computes it (same operations, so the same bits), without a checked
/// look-up per index.
fn value_tables(dom: &IvPDomain) -> Vec<Vec<f64>> {
    dom.vars()
        .iter()
        .map(|v| {
            let (low, delta) = (v.low(), v.delta());
            (0..v.points()).map(|j| low + delta * f64::from(j)).collect()
        })
        .collect()
}

/// Stage 1 layout (see [`Reflector::uniform_layout`]).
struct Layout {
    points: Vec<i32>,
    edge: Vec<i32>,
    gel_hi: Vec<i32>,
    tiles: u64,
}

/// Check typed parameters against the domain before any indexing.
fn validate(p: &ReflectorParams, points: &[i32]) -> Result<(), BuildError> {
    let dim = points.len();
    let edges = |name: &str, e: &Option<Vec<i32>>| -> Result<(), BuildError> {
        if let Some(e) = e {
            if e.len() != dim || e.iter().any(|&l| l < 1) {
                return Err(BuildError::invalid(
                    B,
                    name,
                    format!("edge lengths {e:?} invalid for {dim} dimensions"),
                ));
            }
        }
        Ok(())
    };
    edges("uniform_piece", &p.uniform_piece)?;
    edges("uniform_grid", &p.uniform_grid)?;
    for r in p.refine_pieces.iter() {
        edges("refine_piece", &Some(r.clone()))?;
    }
    let boxes = [
        ("refine_region", &p.refine_regions),
        ("plateau_region", &p.plateaus),
        ("basin_region", &p.basins),
    ];
    for (name, list) in boxes {
        for b in list.iter() {
            let ok = b.lo.len() == dim
                && b.hi.len() == dim
                && (0..dim).all(|d| b.lo[d] >= 0 && b.lo[d] <= b.hi[d] && b.hi[d] < points[d]);
            if !ok {
                return Err(BuildError::invalid(
                    B,
                    name,
                    format!("box {:?}..{:?} outside the domain", b.lo, b.hi),
                ));
            }
        }
    }
    if p.uniform_amount < 1 {
        return Err(BuildError::invalid(B, "uniform_amount", "value must be >= 1"));
    }
    Ok(())
}

/// Fit piece `i` (a plateau / basin piece with a known max / min gets that constant).
fn fit_piece<A: Aof + ?Sized>(
    reg: &mut Regressor<'_, A>,
    pcs: &mut Pieces,
    i: usize,
    aof: &A,
    wtc: usize,
    feedback: bool,
) -> f64 {
    let dim = pcs.dim;
    let known = match pcs.plat[i] {
        1 => aof.known_max(),
        -1 => aof.known_min(),
        _ => None,
    };
    let w = &mut pcs.wts[i * wtc..(i + 1) * wtc];
    if let Some(c) = known {
        w.iter_mut().for_each(|x| *x = 0.0);
        w[wtc - 1] = c;
        return 0.0;
    }
    let lo = &pcs.lo[i * dim..(i + 1) * dim];
    let hi = &pcs.hi[i * dim..(i + 1) * dim];
    reg.fit(lo, hi, w, feedback)
}

/// MOOS-IvP `genUnifBox`: edge lengths giving about `amount` uniform pieces (ivp.md §6.8.3).
fn gen_unif_box(points: &[i32], amount: u32) -> Vec<i32> {
    let dim = points.len();
    let mut splits = vec![1i64; dim];
    let mut maxed = vec![false; dim];
    loop {
        let mut pick: Option<usize> = None;
        let mut best = 0.0;
        for d in 0..dim {
            if maxed[d] {
                continue;
            }
            let r = f64::from(points[d]) / splits[d] as f64;
            if pick.is_none() || r > best {
                best = r;
                pick = Some(d);
            }
        }
        let Some(d) = pick else { break };
        splits[d] += 1;
        let prod: i64 = splits.iter().fold(1i64, |a, &x| a.saturating_mul(x));
        if prod > i64::from(amount) {
            splits[d] -= 1;
            maxed[d] = true;
        } else if splits[d] >= i64::from(points[d]) {
            maxed[d] = true;
        }
    }
    (0..dim)
        .map(|d| {
            let p = i64::from(points[d]);
            ((p + splits[d] - 1) / splits[d]) as i32
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The direct uniform path gives the general path's pieces, bit for bit, and the same
    /// AOF calls in the same order.
    #[test]
    fn uniform_fast_path_matches_general() {
        use std::cell::RefCell;
        let doms = [
            "x,0,10,11",
            "course,0,359,360:speed,0,3,31",
            "course,0,359,360:speed,0,4,41",
            "a,-5,5,21:b,0,1,3:c,0,2,5",
        ];
        let params = [
            "uniform_piece = discrete @ course:3,speed:3 # uniform_grid = discrete @ course:9,speed:6",
            "uniform_amount = 60",
            "uniform_amount = 1",
            "uniform_amount = 7 # strict_range = false",
            "uniform_amount = 1000",
        ];
        for ds in doms {
            let dom = IvPDomain::from_moos_string(ds).unwrap();
            let log = RefCell::new(Vec::new());
            let aof = AofIndex(|p: &[i32]| {
                log.borrow_mut().extend_from_slice(p);
                let mut v = 3.0;
                for (d, &x) in p.iter().enumerate() {
                    v += ((f64::from(x) * 0.71 + d as f64).sin() * 17.0).round() * 0.37;
                }
                if v.abs() < 1.0 {
                    0.0
                } else {
                    v
                }
            });
            for ps in params {
                let mut r = Reflector::new(&dom).unwrap();
                if ds.starts_with("course") || !ps.contains("course") {
                    r.set_params(ps).unwrap();
                }
                for degree in [1u8, 0] {
                    r.set_degree(degree).unwrap();
                    assert!(r.uniform_only());
                    log.borrow_mut().clear();
                    let fast = r.create_uniform(&aof).unwrap();
                    let calls_fast = std::mem::take(&mut *log.borrow_mut());
                    let (pcs, gel) = r.create(&aof).unwrap();
                    let calls_gen = std::mem::take(&mut *log.borrow_mut());
                    let general = r.pieces_to_map(pcs, gel).unwrap();
                    assert_eq!(calls_fast, calls_gen, "{ds} {ps} degree {degree}");
                    assert_same_map(&fast, &general, &format!("{ds} {ps} degree {degree}"));
                }
            }
        }
    }

    /// `fast` and `general` hold the same pieces (bounds and weight bits), gel box and
    /// min/max bits.
    fn assert_same_map(fast: &PdMap, general: &PdMap, what: &str) {
        assert_eq!(fast.gel_box(), general.gel_box(), "{what}");
        assert_eq!(fast.len(), general.len(), "{what}");
        let bits = |x: &IvPBox| x.weights().iter().map(|w| w.to_bits()).collect::<Vec<_>>();
        for (a, b) in fast.boxes().iter().zip(general.boxes()) {
            assert_eq!(a.bounds(), b.bounds(), "{what}");
            assert_eq!(bits(a), bits(b), "{what}");
        }
        let (m1, m2) = (fast.min_max(), general.min_max());
        assert_eq!((m1.0.to_bits(), m1.1.to_bits()), (m2.0.to_bits(), m2.1.to_bits()), "{what}");
    }

    /// The direct plateau path gives the general path's pieces, bit for bit, with the same
    /// AOF calls in the same order, for random overlapping plateau and basin regions.
    #[test]
    fn plateau_fast_path_matches_general() {
        use std::cell::RefCell;
        /// Known extremes, for the constant plateau / basin pieces.
        struct Known<A>(A);
        impl<A: Aof> Aof for Known<A> {
            fn eval(&self, index: &[i32], native: &[f64]) -> f64 {
                self.0.eval(index, native)
            }
            fn known_max(&self) -> Option<f64> {
                Some(40.0)
            }
            fn known_min(&self) -> Option<f64> {
                Some(-2.5)
            }
        }
        let mut rng = crate::test_rng::Lcg::new(99);
        let mut next = move |m: i32| rng.below(m);
        let doms = [
            "x,0,10,11",
            "course,0,359,360:speed,0,3,31",
            "a,-5,5,21:b,0,1,3:c,0,2,5",
            "a,0,9,10:b,0,4,5:c,0,2,3:d,0,3,4",
        ];
        for ds in doms {
            let dom = IvPDomain::from_moos_string(ds).unwrap();
            let dim = dom.size();
            let log = RefCell::new(Vec::new());
            let aof = AofIndex(|p: &[i32]| {
                log.borrow_mut().extend_from_slice(p);
                let mut v = 3.0;
                for (d, &x) in p.iter().enumerate() {
                    v += ((f64::from(x) * 0.71 + d as f64).sin() * 17.0).round() * 0.37;
                }
                if v.abs() < 1.0 {
                    0.0
                } else {
                    v
                }
            });
            for round in 0..40 {
                let mut r = Reflector::new(&dom).unwrap();
                let ps = ["uniform_amount = 60", "uniform_amount = 7 # strict_range = false"];
                r.set_params(ps[round % 2]).unwrap();
                let regions = 1 + next(6);
                for k in 0..regions {
                    let (mut lo, mut hi) = (vec![0; dim], vec![0; dim]);
                    for d in 0..dim {
                        let n = dom.points(d) as i32;
                        let (a, b) = (next(n), next(n));
                        (lo[d], hi[d]) = (a.min(b), a.max(b));
                    }
                    if k % 3 == 2 {
                        r.params_mut().add_basin(&lo, &hi).unwrap();
                    } else {
                        r.params_mut().add_plateau(&lo, &hi).unwrap();
                    }
                }
                for degree in [1u8, 0] {
                    r.set_degree(degree).unwrap();
                    assert!(r.plateaus_only() && !r.uniform_only());
                    let known = Known(&aof);
                    let aof: &dyn Aof = if round % 4 < 2 { &aof } else { &known };
                    log.borrow_mut().clear();
                    let fast = r.create_plateaus(aof).unwrap();
                    let calls_fast = std::mem::take(&mut *log.borrow_mut());
                    let (pcs, gel) = r.create(aof).unwrap();
                    let calls_gen = std::mem::take(&mut *log.borrow_mut());
                    let general = r.pieces_to_map(pcs, gel).unwrap();
                    assert_eq!(calls_fast, calls_gen, "{ds} round {round} degree {degree}");
                    assert_same_map(
                        &fast,
                        &general,
                        &format!("{ds} round {round} degree {degree}"),
                    );
                }
            }
        }
    }

    /// Without smart refinement or auto peak no grid point is sampled twice (what lets a
    /// caller skip memoizing its AOF); with smart refinement points do repeat.
    #[test]
    fn samples_repeat_only_with_refitting_stages() {
        use std::cell::RefCell;
        let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
        let log = RefCell::new(Vec::new());
        let aof = AofIndex(|p: &[i32]| {
            log.borrow_mut().push((p[0], p[1]));
            f64::from(p[0] % 17) * 0.5 + f64::from(p[1] * p[1] % 7)
        });
        type Setup = fn(&mut Reflector);
        let cases: [(&str, bool, Setup); 6] = [
            ("uniform_piece = discrete @ course:3,speed:3", false, |_| {}),
            ("uniform_amount = 100", false, |_| {}),
            ("uniform_piece = discrete @ course:3,speed:3", false, |r| {
                let p = r.params_mut();
                p.add_plateau(&[10, 2], &[40, 20]).unwrap();
                p.add_plateau(&[30, 0], &[90, 5]).unwrap();
                p.add_basin(&[200, 10], &[260, 30]).unwrap();
            }),
            ("uniform_piece = discrete @ course:10,speed:5", false, |r| {
                r.params_mut().add_refine(&[100, 0], &[150, 30], &[2, 2]).unwrap();
            }),
            ("uniform_amount = 40 # smart_amount = 200", true, |_| {}),
            ("uniform_amount = 40 # auto_peak = true", true, |_| {}),
        ];
        for (ps, repeats, setup) in cases {
            let mut r = Reflector::new(&dom).unwrap();
            r.set_params(ps).unwrap();
            setup(&mut r);
            assert_eq!(r.samples_may_repeat(), repeats, "{ps}");
            log.borrow_mut().clear();
            r.build(&aof, true).unwrap();
            let mut seen = log.borrow().clone();
            let n = seen.len();
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len() < n, repeats, "{ps}: {n} samples, {} distinct", seen.len());
        }
    }

    #[test]
    fn unif_box_example() {
        assert_eq!(gen_unif_box(&[360, 31], 60), vec![12, 16]);
    }

    #[test]
    fn fixed_remainder_matches() {
        let mut rng = crate::test_rng::Lcg::new(7);
        let mut next = |m: i32| rng.below(m);
        for _ in 0..2000 {
            let dim = 1 + next(3) as usize;
            let mk = |next: &mut dyn FnMut(i32) -> i32| {
                let mut b = IBox { lo: vec![0; dim], hi: vec![0; dim] };
                for d in 0..dim {
                    let (a, z) = (next(20), next(20));
                    (b.lo[d], b.hi[d]) = (a.min(z), a.max(z));
                }
                b
            };
            let (p, r) = (mk(&mut next), mk(&mut next));
            if !p.intersects(&r) {
                continue;
            }
            let mut a = Vec::new();
            remainder(&p, &r, &mut a);
            let mut b = Vec::new();
            FBox::new(&p.lo, &p.hi).remainder(&FBox::new(&r.lo, &r.hi), dim, &mut b);
            let b: Vec<IBox> = b
                .iter()
                .map(|f| IBox { lo: f.lo[..dim].to_vec(), hi: f.hi[..dim].to_vec() })
                .collect();
            assert_eq!(a, b);
        }
    }

    #[test]
    fn remainder_order() {
        let p = IBox { lo: vec![120, 0], hi: vec![179, 30] };
        let r = IBox { lo: vec![60, 10], hi: vec![120, 20] };
        let mut out = Vec::new();
        remainder(&p, &r, &mut out);
        assert_eq!(
            out,
            vec![
                IBox { lo: vec![120, 0], hi: vec![120, 9] },
                IBox { lo: vec![120, 21], hi: vec![120, 30] },
                IBox { lo: vec![121, 0], hi: vec![179, 30] },
            ]
        );
    }
}
