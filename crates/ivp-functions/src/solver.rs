//! The IvP problem and its branch-and-bound solver (ivp.md §7).
//!
//! [`IvPProblem`] reproduces what the helm does each iteration: functions are added in order
//! (`add_function` applies MOOS-IvP's `addOF`: ignore `pwt <= 0`, normalize a function whose
//! range exceeds 100, multiply by `pwt`), aligned to the problem domain and solved.
//!
//! Three solvers give the same decision:
//! * [`IvPProblem::solve`] (use this one): an exact branch and bound in MOOS-IvP's search order
//!   (first function's pieces in array order, deeper functions in grid-query order) with much
//!   stronger pruning: a seed from candidate points, and per-cell suffix bounds (the sum over the
//!   remaining functions of their best value in each cell of a common coarse grid). Such pruning
//!   never removes a leaf that could be strictly better, so it returns the first leaf in the
//!   original DFS order that attains the maximum (the rule of ivp.md §7.3). The original's own
//!   cheaper bound can, in rare last-bit cases, prune that leaf; this is checked along the
//!   winning path and, if it could have happened, the faithful solver is run instead.
//! * [`IvPProblem::solve_reference`]: a line-by-line emulation of MOOS-IvP's `IvPProblem::solve`
//!   (same bounds, same pruning), slower.
//! * [`IvPProblem::solve_brute_force`]: point evaluation of the weighted sum at every grid point
//!   (ivp.md §7.4), for tests.
//!
//! A problem keeps its work buffers between solves: clear it with [`IvPProblem::clear`] and
//! re-add functions to avoid allocation on every helm tick.

use thiserror::Error;

use crate::domain::IvPDomain;
use crate::function::IvPFunction;
use crate::pbox::{Bound, IvPBox};
use crate::pdmap::{gel_ranges, PdMap, PdMapError};

/// Why a problem could not be solved.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolveError {
    /// No function with a positive priority weight was added.
    #[error("no objective function to solve")]
    NoFunctions,
    /// A function uses a variable missing from the helm domain, or disagrees on its range.
    #[error("function {index} ('{context}') cannot be aligned to the problem domain: {source}")]
    Align {
        /// Index of the function in added order.
        index: usize,
        /// Its context string.
        context: String,
        /// Details.
        source: PdMapError,
    },
    /// Some function has a NaN or infinite weight.
    #[error("function {index} ('{context}') has a non-finite weight")]
    NonFinite {
        /// Index of the function in added order.
        index: usize,
        /// Its context string.
        context: String,
    },
    /// The functions share no grid point covered by all of them.
    #[error("no grid point is covered by every function")]
    Infeasible,
    /// The problem domain is too large for brute force.
    #[error("brute force over {0} grid points refused (limit 50,000,000)")]
    TooLarge(f64),
}

/// The solver's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The problem domain the point refers to.
    pub domain: IvPDomain,
    /// Chosen index per problem-domain dimension.
    pub point: Vec<i32>,
    /// Native value per dimension (`low + delta * index`).
    pub values: Vec<f64>,
    /// Total utility: `maxVal` of the winning box (sum of weighted, possibly normalized
    /// functions), exactly as MOOS-IvP reports it.
    pub utility: f64,
    /// Per function (added order): the weighted value its winning piece gives at `point`.
    pub contributions: Vec<f64>,
    /// Per function (added order): index of its winning piece in its (aligned) piece array.
    pub pieces: Vec<usize>,
    /// True if the fast path could not prove equality with MOOS-IvP's pruning and the faithful
    /// emulation was run instead.
    pub used_reference: bool,
}

impl Decision {
    /// Native value of the named variable.
    pub fn value_of(&self, name: &str) -> Option<f64> {
        self.domain.index_of(name).map(|d| self.values[d])
    }
}

/// Result of [`IvPProblem::solve_brute_force`].
#[derive(Debug, Clone, PartialEq)]
pub struct BruteForce {
    /// Maximum over all grid points of the sum of point evaluations.
    pub max: f64,
    /// All points within `1e-9` of the maximum, in odometer order (last dimension fastest).
    pub argmax: Vec<Vec<i32>>,
}

/// An IvP problem: weighted functions over a common domain (MOOS-IvP `IvPProblem`).
#[derive(Debug, Clone, Default)]
pub struct IvPProblem {
    domain: DomainMode,
    /// Per function (added order): context, pwt, and the variables of its own domain.
    meta: Vec<FuncMeta>,
    hints: Vec<Vec<f64>>,
    /// Holds the functions' piece maps (`ws.aligned`), embedded in place when solving.
    ws: Workspace,
}

/// A pending `addOF` transform (ivp.md §7.1 step 2), applied lazily: to piece copies on the
/// fast path, in place (`materialize`) when a path needs the whole function. The operations and
/// their order are those of `normalize(0, 100)` then `applyWeight(pwt)`, so results are
/// bit-identical to applying them eagerly.
#[derive(Debug, Clone, Copy)]
struct Xf {
    /// `(c, k)`: add `c` to the intercept, then scale by `k` (normalization), if applicable.
    norm: Option<(f64, f64)>,
    pwt: f64,
}

impl Xf {
    #[inline]
    fn apply(&self, b: &mut IvPBox) {
        if let Some((c, k)) = self.norm {
            b.add_scalar(c);
            b.scale(k);
        }
        b.scale(self.pwt);
    }
}

/// Piece `i` of function `f` with its pending transform applied.
#[inline]
fn pc(ws: &Workspace, f: usize, i: usize) -> IvPBox {
    let mut b = ws.aligned[f].boxes()[i];
    if let Some(x) = ws.xf[f] {
        x.apply(&mut b);
    }
    b
}

/// Apply every pending transform in place.
fn materialize(ws: &mut Workspace) {
    for (m, x) in ws.aligned.iter_mut().zip(ws.xf.iter_mut()) {
        if let Some(t) = x.take() {
            m.transform(|b| t.apply(b));
        }
    }
}

/// How the problem domain is chosen.
#[derive(Debug, Clone, Default)]
enum DomainMode {
    /// Union of the functions' variables in order of first appearance.
    #[default]
    Union,
    /// Exactly this domain (MOOS-IvP `IvPProblem::setDomain`).
    Exact(IvPDomain),
    /// The helm's rule (ivp.md §7.1 step 3).
    Helm(IvPDomain),
}

#[derive(Debug, Clone, Default)]
struct FuncMeta {
    context: String,
    pwt: f64,
    vars: Vec<(String, f64, f64, u32)>,
    non_finite: bool,
}

/// Reusable buffers.
#[derive(Debug, Clone, Default)]
struct Workspace {
    dom: IvPDomain,
    aligned: Vec<PdMap>,
    /// Pending `addOF` transform per function.
    xf: Vec<Option<Xf>>,
    /// Node boxes per level: bounds `(n+1)*dim`, weights `(n+1)*(dim+1)`.
    nb: Vec<Bound>,
    nw: Vec<f64>,
    /// Child lists per level.
    kids: Vec<Vec<u32>>,
    /// Dedup stamps per function.
    seen: Vec<Vec<u32>>,
    /// True once `seen` is sized and cleared for the current functions.
    seen_ready: bool,
    stamp: u32,
    /// Current path (piece per level) and best path.
    path: Vec<u32>,
    best_path: Vec<u32>,
    best_b: Vec<Bound>,
    best_w: Vec<f64>,
    best_v: f64,
    have_best: bool,
    strict: bool,
    /// Cell grid for the suffix bounds.
    cell_edge: Vec<i32>,
    cell_count: Vec<i32>,
    cell_stride: Vec<usize>,
    ncells: usize,
    /// suffix[k * ncells + c] = sum over functions i >= k of their best value in cell c.
    suffix: Vec<f64>,
    suffix_max: Vec<f64>,
    margin: f64,
    gr: Vec<(i32, i32)>,
    odo: Vec<i32>,
    pt: Vec<i32>,
    /// Rasterized best total per grid point, per-point coverage stamp, scratch.
    raster: Vec<f64>,
    cov: Vec<u32>,
    scratch: Vec<f64>,
    /// Candidate leaves (piece tuples, flattened n per leaf).
    cand: Vec<u32>,
    /// 2-D raster buffers.
    r2: Raster2d,
    /// Per function: the pieces containing the current candidate point.
    lists: Vec<Vec<u32>>,
    /// Candidate tuple order (indices of `cand` chunks).
    tix: Vec<u32>,
    /// After a raster search: every candidate leaf (index of its `cand` chunk, exact value),
    /// the threshold of the near points and the rounding margin (`raster_cands` says whether
    /// they describe the current solve).
    cvals: Vec<(u32, f64)>,
    near_thr: f64,
    near_margin: f64,
    raster_cands: bool,
}

/// Reusable buffers of the 2-D raster search.
#[derive(Debug, Clone, Default)]
struct Raster2d {
    /// Cell of every index, per dimension.
    cx_of: Vec<i32>,
    cy_of: Vec<i32>,
    /// Per cell: upper bound of the total; of the current function (phase A).
    tsum: Vec<f64>,
    fub: Vec<f64>,
    /// Per function and cell (`f * ncells + c`): first entry in `link` of the list of the
    /// function's pieces meeting the cell, [`NO_LINK`] if none.
    head: Vec<u32>,
    /// List entries: (piece index, next entry).
    link: Vec<(u32, u32)>,
    /// Candidate cells in decreasing bound order, the batch being rasterized, and which
    /// cells are rasterized.
    order: Vec<usize>,
    batch: Vec<usize>,
    done: Vec<bool>,
    /// Rasterized points within the margin of the maximum.
    near: Vec<usize>,
}

impl IvPProblem {
    /// An empty problem; the problem domain is the union of the functions' variables in order
    /// of first appearance.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty problem solved over exactly `domain` (MOOS-IvP `IvPProblem::setDomain`):
    /// every function is embedded into it; a variable no function uses resolves to its
    /// highest value.
    pub fn with_domain(domain: IvPDomain) -> Self {
        Self { domain: DomainMode::Exact(domain), ..Self::default() }
    }

    /// An empty problem with the helm's rule (ivp.md §7.1 step 3): the problem domain is the
    /// helm domain itself if every variable is used by some function, else the used variables
    /// in order of first appearance (with the helm's ranges).
    pub fn with_helm_domain(domain: IvPDomain) -> Self {
        Self { domain: DomainMode::Helm(domain), ..Self::default() }
    }

    /// Remove all functions and hints (buffers are kept for reuse).
    pub fn clear(&mut self) {
        self.meta.clear();
        self.ws.aligned.clear();
        self.ws.xf.clear();
        self.hints.clear();
    }

    /// MOOS-IvP `addOF`: returns false (function dropped) if `pwt <= 0`. Otherwise, if
    /// `max_wt - min_wt > 100` the function is normalized to [0, 100]; then every weight is
    /// multiplied by `pwt`. The function is kept in added order (the helm adds them in
    /// behavior-name order). The function is taken by value; see
    /// [`take_functions`](Self::take_functions) to get the mutated functions back.
    pub fn add_function(&mut self, f: IvPFunction) -> bool {
        let pwt = f.pwt();
        if pwt.is_nan() || pwt <= 0.0 {
            return false;
        }
        // Range test now (on the function as given, as the original), transform lazily.
        let (mn, mx) = f.pdmap().min_max();
        let r = mx - mn;
        let norm = if r > 100.0 { Some((0.0 - mn, 100.0 / r)) } else { None };
        let vars = f
            .domain()
            .vars()
            .iter()
            .map(|v| (v.name().to_string(), v.low(), v.high(), v.points()))
            .collect();
        let non_finite = !f.is_finite();
        self.meta.push(FuncMeta { context: f.context().to_string(), pwt, vars, non_finite });
        self.ws.aligned.push(f.into_pdmap());
        self.ws.xf.push(Some(Xf { norm, pwt }));
        true
    }

    /// Remove and return the functions as the solver left them: normalized (if their range
    /// exceeded 100), multiplied by their pwt and, after a solve, embedded into the problem
    /// domain. This is the state MOOS-IvP leaves a function in (its `addOF` and alignment
    /// mutate the caller's object), so a behavior that re-submits its previous function, as the
    /// COLREGs behaviors do, should add this one back (ivp.md §11.8).
    pub fn take_functions(&mut self) -> Vec<IvPFunction> {
        materialize(&mut self.ws);
        self.ws.xf.clear();
        let maps = std::mem::take(&mut self.ws.aligned);
        let out = maps
            .into_iter()
            .zip(self.meta.drain(..))
            .map(|(m, meta)| {
                let mut f = IvPFunction::new(m).with_pwt(meta.pwt);
                f.set_context(meta.context);
                f
            })
            .collect();
        self.hints.clear();
        out
    }

    /// Number of functions kept (added with a positive pwt).
    pub fn len(&self) -> usize {
        self.meta.len()
    }

    /// True when no function was kept.
    pub fn is_empty(&self) -> bool {
        self.meta.is_empty()
    }

    /// Piece map of function `i` as the solver uses it: normalized (if its range exceeded
    /// 100), multiplied by its pwt, and, after a solve, embedded into the problem domain.
    pub fn pdmap(&mut self, i: usize) -> Option<&PdMap> {
        materialize(&mut self.ws);
        self.ws.aligned.get(i)
    }

    /// Context string of function `i`.
    pub fn context(&self, i: usize) -> Option<&str> {
        self.meta.get(i).map(|m| m.context.as_str())
    }

    /// Priority weight of function `i`.
    pub fn pwt(&self, i: usize) -> Option<f64> {
        self.meta.get(i).map(|m| m.pwt)
    }

    /// Native-value points believed to be good (e.g. the previous decision), used only to
    /// speed up [`solve`](Self::solve); they never change the result. Values are given per
    /// problem-domain variable, in problem-domain order.
    pub fn add_hint(&mut self, values: Vec<f64>) {
        self.hints.push(values);
    }

    /// The problem domain (ivp.md §7.1 step 3) for the current functions.
    pub fn problem_domain(&self) -> IvPDomain {
        let mut used = IvPDomain::new();
        for f in &self.meta {
            for (name, low, high, points) in &f.vars {
                if !used.has_var(name) {
                    let _ = used.add_var(name, *low, *high, *points);
                }
            }
        }
        match &self.domain {
            DomainMode::Exact(d) => d.clone(),
            DomainMode::Helm(h) if h.vars().iter().all(|v| used.has_var(v.name())) => h.clone(),
            DomainMode::Helm(h) => {
                // Used variables, in order of first appearance, with the helm's ranges.
                let mut out = IvPDomain::new();
                for v in used.vars() {
                    let hv = h.index_of(v.name()).and_then(|d| h.var(d)).unwrap_or(v);
                    let _ = out.add_var(hv.name(), hv.low(), hv.high(), hv.points());
                }
                out
            }
            DomainMode::Union => used,
        }
    }

    fn prepare(&mut self) -> Result<(), SolveError> {
        if self.meta.is_empty() {
            return Err(SolveError::NoFunctions);
        }
        let dom = self.problem_domain();
        let ws = &mut self.ws;
        for (i, m) in ws.aligned.iter_mut().enumerate() {
            if self.meta[i].non_finite {
                return Err(SolveError::NonFinite {
                    index: i,
                    context: self.meta[i].context.clone(),
                });
            }
            m.embed_in_place(&dom).map_err(|e| SolveError::Align {
                index: i,
                context: self.meta[i].context.clone(),
                source: e,
            })?;
        }
        let n = ws.aligned.len();
        let dim = dom.size();
        ws.nb.clear();
        ws.nb.resize((n + 1) * dim, Bound::incl(0, 0));
        ws.nw.clear();
        ws.nw.resize((n + 1) * (dim + 1), 0.0);
        ws.kids.resize_with(n + 1, Vec::new);
        // Dedup stamps are sized on the first grid query (the raster path makes none).
        ws.seen_ready = false;
        ws.raster_cands = false;
        ws.stamp = 0;
        ws.path.clear();
        ws.path.resize(n, 0);
        ws.best_path.clear();
        ws.best_path.resize(n, 0);
        ws.best_b.clear();
        ws.best_b.resize(dim, Bound::incl(0, 0));
        ws.best_w.clear();
        ws.best_w.resize(dim + 1, 0.0);
        ws.gr.clear();
        ws.gr.resize(dim, (0, 0));
        ws.odo.clear();
        ws.odo.resize(dim, 0);
        ws.pt.clear();
        ws.pt.resize(dim, 0);
        ws.have_best = false;
        ws.strict = true;
        ws.best_v = f64::NEG_INFINITY;
        ws.dom = dom;
        Ok(())
    }

    /// Solve exactly as MOOS-IvP would (same decision, same total), fast.
    pub fn solve(&mut self) -> Result<Decision, SolveError> {
        self.prepare()?;
        let ws = &mut self.ws;
        let n = ws.aligned.len();
        match raster_search(ws) {
            Some(true) => {}
            Some(false) => return Err(SolveError::Infeasible),
            None => {
                materialize(ws);
                self::dfs_search(ws, &self.hints)
            }
        }
        if !ws.have_best {
            return Err(SolveError::Infeasible);
        }
        // Would the original's cheaper bound have kept the winning path? (ivp.md §7.2)
        if !path_survives_cheap_bounds(ws, n) && !raster_winner_unpruned(ws, n) {
            tracing::debug!("IvP solve: winning path is at the edge of the original bound; running the faithful solver");
            materialize(ws);
            reference_search(ws);
            let mut d = decision(ws)?;
            d.used_reference = true;
            return Ok(d);
        }
        decision(ws)
    }

    /// Like [`solve`](Self::solve) but always with the pruned depth-first search (no grid
    /// rasterization). Same result; exposed for tests and benchmarks.
    pub fn solve_dfs(&mut self) -> Result<Decision, SolveError> {
        self.prepare()?;
        let ws = &mut self.ws;
        materialize(ws);
        let n = ws.aligned.len();
        self::dfs_search(ws, &self.hints);
        if !ws.have_best {
            return Err(SolveError::Infeasible);
        }
        if !path_survives_cheap_bounds(ws, n) {
            reference_search(ws);
            let mut d = decision(ws)?;
            d.used_reference = true;
            return Ok(d);
        }
        decision(ws)
    }
}

/// Pruned DFS in the original order (cell suffix bounds, seed).
fn dfs_search(ws: &mut Workspace, hints: &[Vec<f64>]) {
    {
        build_cells(ws);
        let seed = seed_value(ws, hints);
        let found = match seed {
            Some(s) => {
                ws.best_v = s;
                ws.have_best = false;
                ws.strict = false;
                fast_level1(ws);
                ws.have_best
            }
            None => false,
        };
        if !found {
            ws.best_v = f64::NEG_INFINITY;
            ws.have_best = false;
            ws.strict = true;
            fast_level1(ws);
        }
    }
}

impl IvPProblem {
    /// Faithful emulation of MOOS-IvP's branch and bound (ivp.md §7.2).
    pub fn solve_reference(&mut self) -> Result<Decision, SolveError> {
        self.prepare()?;
        materialize(&mut self.ws);
        reference_search(&mut self.ws);
        if !self.ws.have_best {
            return Err(SolveError::Infeasible);
        }
        decision(&self.ws)
    }

    /// Brute force (ivp.md §7.4): the weighted sum of point evaluations at every grid point.
    pub fn solve_brute_force(&mut self) -> Result<BruteForce, SolveError> {
        self.prepare()?;
        materialize(&mut self.ws);
        let ws = &self.ws;
        let dom = &ws.dom;
        let total = dom.total_points();
        if total > 5e7 {
            return Err(SolveError::TooLarge(total));
        }
        let dim = dom.size();
        let total = total as usize;
        let mut p = vec![0i32; dim];
        let mut vals = Vec::with_capacity(total);
        let mut pts = Vec::with_capacity(total);
        for mut idx in 0..total {
            for d in (0..dim).rev() {
                let np = dom.points(d) as usize;
                p[d] = (idx % np) as i32;
                idx /= np;
            }
            let mut s = 0.0;
            for m in &ws.aligned {
                s += m.eval(&p);
            }
            vals.push(s);
            pts.push(p.clone());
        }
        let max = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let argmax = vals
            .iter()
            .zip(pts)
            .filter(|(v, _)| (max - **v).abs() <= 1e-9)
            .map(|(_, p)| p)
            .collect();
        Ok(BruteForce { max, argmax })
    }
}

// ------------------------------------------------------------------------------------------
// Shared helpers

#[inline]
fn box_max_val(b: &[Bound], w: &[f64]) -> f64 {
    let dim = b.len();
    let mut v = w[dim];
    for d in 0..dim {
        let s = w[d];
        v += if s < 0.0 { s * f64::from(b[d].lo) } else { s * f64::from(b[d].hi) };
    }
    v
}

/// Slopes of a piece in degree-1 layout (degree 0 pieces have none).
#[inline]
fn piece_w(p: &IvPBox, d: usize) -> f64 {
    p.slope(d)
}

/// Node `k+1` = node `k` ∩ piece (bounds tightened, weights summed node-first), if they
/// intersect. Mirrors `IvPBox::intersect(gbox, rbox)`.
#[inline]
fn intersect_into(nb: &mut [Bound], nw: &mut [f64], dim: usize, k: usize, q: &IvPBox) -> bool {
    let qb = q.bounds();
    let src = k * dim;
    for d in 0..dim {
        if !nb[src + d].overlaps(&qb[d]) {
            return false;
        }
    }
    let dst = (k + 1) * dim;
    for d in 0..dim {
        nb[dst + d] = nb[src + d].tighten(&qb[d]);
    }
    let ws_ = dim + 1;
    let (a, b) = nw.split_at_mut((k + 1) * ws_);
    let srcw = &a[k * ws_..];
    let dstw = &mut b[..ws_];
    for d in 0..dim {
        dstw[d] = srcw[d] + piece_w(q, d);
    }
    dstw[dim] = srcw[dim] + q.intercept();
    true
}

/// Copy piece `q` into node level 1.
#[inline]
fn load_level1(nb: &mut [Bound], nw: &mut [f64], dim: usize, q: &IvPBox) {
    nb[dim..2 * dim].copy_from_slice(q.bounds());
    let ws_ = dim + 1;
    for d in 0..dim {
        nw[ws_ + d] = piece_w(q, d);
    }
    nw[ws_ + dim] = q.intercept();
}

/// Grid query of function `f` for the node box at `level`: pieces intersecting it, in the
/// original's order (gels from the highest index down, last dimension fastest; registration
/// order inside a gel; first occurrence kept). Result in `ws.kids[level]`.
fn query(ws: &mut Workspace, f: usize, level: usize) {
    let dim = ws.dom.size();
    let m = &ws.aligned[f];
    let g = m.grid();
    let items = m.items();
    let node = &ws.nb[level * dim..(level + 1) * dim];
    gel_ranges(&g.edge, &g.count, node, &mut ws.gr);
    let kids = &mut ws.kids[level];
    kids.clear();
    if !ws.seen_ready {
        ws.seen.resize_with(ws.aligned.len(), Vec::new);
        for (s, m) in ws.seen.iter_mut().zip(&ws.aligned) {
            s.clear();
            s.resize(m.len(), 0);
        }
        ws.seen_ready = true;
    }
    let dedup = g.multi;
    if dedup {
        ws.stamp = ws.stamp.wrapping_add(1);
        if ws.stamp == 0 {
            for s in ws.seen.iter_mut() {
                s.iter_mut().for_each(|x| *x = 0);
            }
            ws.stamp = 1;
        }
    }
    let stamp = ws.stamp;
    let seen = &mut ws.seen[f];
    odometer_start(&mut ws.odo[..dim], &ws.gr[..dim]);
    let boxes = m.boxes();
    loop {
        let mut gi = 0usize;
        for d in 0..dim {
            gi += ws.odo[d] as usize * g.stride[d];
        }
        for &pi in items.gel(gi) {
            let q = &boxes[pi as usize];
            let qb = q.bounds();
            let mut hit = true;
            for d in 0..dim {
                if !node[d].overlaps(&qb[d]) {
                    hit = false;
                    break;
                }
            }
            if hit {
                if dedup {
                    if seen[pi as usize] == stamp {
                        continue;
                    }
                    seen[pi as usize] = stamp;
                }
                kids.push(pi);
            }
        }
        if !odometer_next(&mut ws.odo[..dim], &ws.gr[..dim]) {
            break;
        }
    }
}

/// Puts the gel odometer on the highest gel of the ranges `gr` (per dimension, inclusive).
#[inline(always)]
fn odometer_start(odo: &mut [i32], gr: &[(i32, i32)]) {
    for (o, r) in odo.iter_mut().zip(gr) {
        *o = r.1;
    }
}

/// Moves the gel odometer to the next gel of the ranges `gr`: descending, last dimension
/// fastest (IvPGrid::moveToNextGrid). False once every gel was visited.
#[inline(always)]
fn odometer_next(odo: &mut [i32], gr: &[(i32, i32)]) -> bool {
    let mut d = odo.len();
    while d > 0 {
        d -= 1;
        if odo[d] > gr[d].0 {
            odo[d] -= 1;
            return true;
        } else if d != 0 {
            odo[d] = gr[d].1;
        }
    }
    false
}

/// The original's `getCheapBound` of function `f` over `node` (max of per-gel upper bounds of
/// the gels the box overlaps; -99999 start value and first-gel flag reproduced).
fn cheap_gel_bound(ws: &mut Workspace, f: usize, node: &[Bound]) -> f64 {
    let dim = ws.dom.size();
    let g = ws.aligned[f].grid();
    gel_ranges(&g.edge, &g.count, node, &mut ws.gr);
    odometer_start(&mut ws.odo[..dim], &ws.gr[..dim]);
    let mut result = -99999.0f64;
    let mut first = true;
    loop {
        let mut gi = 0usize;
        for d in 0..dim {
            gi += ws.odo[d] as usize * g.stride[d];
        }
        let empty = g.gel_empty(gi);
        if !empty && (first || g.upper[gi] > result) {
            result = g.upper[gi];
        }
        first = false;
        if !odometer_next(&mut ws.odo[..dim], &ws.gr[..dim]) {
            break;
        }
    }
    result
}

/// The original's `upperCheapBound(level, node)`.
fn cheap_bound(ws: &mut Workspace, level: usize) -> f64 {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    let mut small = [Bound::incl(0, 0); 8];
    let big: Vec<Bound>;
    let node: &[Bound] = if dim <= 8 {
        small[..dim].copy_from_slice(&ws.nb[level * dim..(level + 1) * dim]);
        &small[..dim]
    } else {
        big = ws.nb[level * dim..(level + 1) * dim].to_vec();
        &big
    };
    let mut bound = box_max_val(node, &ws.nw[level * (dim + 1)..(level + 1) * (dim + 1)]);
    for i in level..n {
        bound += cheap_gel_bound(ws, i, node);
    }
    bound
}

fn record_leaf(ws: &mut Workspace, v: f64) {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    ws.best_v = v;
    ws.have_best = true;
    ws.strict = true;
    ws.best_path.copy_from_slice(&ws.path);
    ws.best_b.copy_from_slice(&ws.nb[n * dim..(n + 1) * dim]);
    ws.best_w.copy_from_slice(&ws.nw[n * (dim + 1)..(n + 1) * (dim + 1)]);
}

// ------------------------------------------------------------------------------------------
// Faithful emulation

fn reference_search(ws: &mut Workspace) {
    ws.have_best = false;
    ws.strict = true;
    ws.best_v = f64::NEG_INFINITY;
    let dim = ws.dom.size();
    let n0 = ws.aligned[0].len();
    for i in 0..n0 {
        let q = ws.aligned[0].boxes()[i];
        load_level1(&mut ws.nb, &mut ws.nw, dim, &q);
        ws.path[0] = i as u32;
        if !ws.have_best || cheap_bound(ws, 1) > ws.best_v {
            reference_recurse(ws, 1);
        }
    }
}

fn reference_recurse(ws: &mut Workspace, level: usize) {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    if level == n {
        let v =
            box_max_val(&ws.nb[n * dim..(n + 1) * dim], &ws.nw[n * (dim + 1)..(n + 1) * (dim + 1)]);
        if !ws.have_best || v > ws.best_v {
            record_leaf(ws, v);
        }
        return;
    }
    query(ws, level, level);
    let kids = std::mem::take(&mut ws.kids[level]);
    for &pi in &kids {
        let q = &ws.aligned[level].boxes()[pi as usize];
        // Split borrows: the piece lives in `aligned`, the node boxes in `nb`/`nw`.
        let ok = {
            let (nb, nw) = (&mut ws.nb, &mut ws.nw);
            intersect_into(nb, nw, dim, level, q)
        };
        if ok {
            ws.path[level] = pi;
            if !ws.have_best || cheap_bound(ws, level + 1) > ws.best_v {
                reference_recurse(ws, level + 1);
            }
        }
    }
    ws.kids[level] = kids;
}

// ------------------------------------------------------------------------------------------
// Fast exact search

/// Common coarse cell grid and, per level, the per-cell sum of the remaining functions' best
/// values.
fn build_cells(ws: &mut Workspace) {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    ws.cell_edge.clear();
    ws.cell_count.clear();
    for d in 0..dim {
        let p = ws.dom.points(d) as i32;
        let e = ((p + 15) / 16).max(1);
        ws.cell_edge.push(e);
        ws.cell_count.push((p + e - 1) / e);
    }
    ws.cell_stride.clear();
    ws.cell_stride.resize(dim, 1);
    for d in (0..dim.saturating_sub(1)).rev() {
        ws.cell_stride[d] = ws.cell_stride[d + 1] * ws.cell_count[d + 1] as usize;
    }
    let nc: usize = ws.cell_count.iter().map(|&c| c as usize).product();
    ws.ncells = nc;
    ws.suffix.clear();
    ws.suffix.resize((n + 1) * nc, 0.0);
    let mut cell_ub = vec![f64::NEG_INFINITY; nc];
    let mut scale = 1.0f64;
    let mut cr = vec![(0i32, 0i32); dim];
    let mut cur = vec![0i32; dim];
    for f in (0..n).rev() {
        cell_ub.iter_mut().for_each(|x| *x = f64::NEG_INFINITY);
        let m = &ws.aligned[f];
        scale += m.max_wt().abs().max(m.min_wt().abs());
        for b in m.boxes() {
            let bb = b.bounds();
            for d in 0..dim {
                cr[d] = (bb[d].lo / ws.cell_edge[d], bb[d].hi / ws.cell_edge[d]);
                cur[d] = cr[d].0;
            }
            loop {
                // Max of the piece over its closed range clipped to the cell.
                let mut v = b.intercept();
                let mut ci = 0usize;
                for d in 0..dim {
                    let clo = cur[d] * ws.cell_edge[d];
                    let chi = clo + ws.cell_edge[d] - 1;
                    let s = b.slope(d);
                    v += if s < 0.0 {
                        s * f64::from(bb[d].lo.max(clo))
                    } else {
                        s * f64::from(bb[d].hi.min(chi))
                    };
                    ci += cur[d] as usize * ws.cell_stride[d];
                }
                if v > cell_ub[ci] {
                    cell_ub[ci] = v;
                }
                let mut d = dim;
                let mut more = false;
                while d > 0 {
                    d -= 1;
                    if cur[d] < cr[d].1 {
                        cur[d] += 1;
                        more = true;
                        break;
                    }
                    cur[d] = cr[d].0;
                }
                if !more {
                    break;
                }
            }
        }
        let (lo, hi) = ws.suffix.split_at_mut((f + 1) * nc);
        let dst = &mut lo[f * nc..];
        let src = &hi[..nc];
        for c in 0..nc {
            dst[c] = src[c] + cell_ub[c];
        }
    }
    ws.suffix_max.clear();
    for k in 0..=n {
        let s = &ws.suffix[k * nc..(k + 1) * nc];
        ws.suffix_max.push(s.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    // Rounding allowance: leaf values and bounds are computed with different operation
    // orders; 1e-11 of the total weight scale is far above any accumulated rounding.
    ws.margin = scale * 1e-11;
}

/// True if a subtree whose best leaf is at most `bound` (plus the rounding margin) may hold a
/// leaf that would be accepted.
#[inline]
fn may_improve(ws: &Workspace, bound: f64) -> bool {
    let b = bound + ws.margin;
    if ws.strict {
        b > ws.best_v
    } else {
        b >= ws.best_v
    }
}

/// Cell suffix bound of the node at `level` (next function index = `level`).
fn cell_bound_ok(ws: &mut Workspace, level: usize) -> bool {
    let dim = ws.dom.size();
    let nb = &ws.nb[level * dim..(level + 1) * dim];
    let nw = &ws.nw[level * (dim + 1)..(level + 1) * (dim + 1)];
    let loose = box_max_val(nb, nw) + ws.suffix_max[level];
    if !may_improve(ws, loose) {
        return false;
    }
    let nc = ws.ncells;
    let suf = &ws.suffix[level * nc..(level + 1) * nc];
    let mut cr = [(0i32, 0i32); 8];
    let mut cur = [0i32; 8];
    if dim > 8 {
        return true; // no cell pruning for very high dimensions
    }
    for d in 0..dim {
        cr[d] = (nb[d].lo / ws.cell_edge[d], nb[d].hi / ws.cell_edge[d]);
        cur[d] = cr[d].0;
    }
    loop {
        let mut ci = 0usize;
        for d in 0..dim {
            ci += cur[d] as usize * ws.cell_stride[d];
        }
        let s = suf[ci];
        if s > f64::NEG_INFINITY {
            let mut v = nw[dim];
            for d in 0..dim {
                let clo = cur[d] * ws.cell_edge[d];
                let chi = clo + ws.cell_edge[d] - 1;
                let w = nw[d];
                v += if w < 0.0 {
                    w * f64::from(nb[d].lo.max(clo))
                } else {
                    w * f64::from(nb[d].hi.min(chi))
                };
            }
            if may_improve(ws, v + s) {
                return true;
            }
        }
        let mut d = dim;
        let mut more = false;
        while d > 0 {
            d -= 1;
            if cur[d] < cr[d].1 {
                cur[d] += 1;
                more = true;
                break;
            }
            cur[d] = cr[d].0;
        }
        if !more {
            return false;
        }
    }
}

fn fast_level1(ws: &mut Workspace) {
    let dim = ws.dom.size();
    let n0 = ws.aligned[0].len();
    for i in 0..n0 {
        {
            let q = &ws.aligned[0].boxes()[i];
            let (nb, nw) = (&mut ws.nb, &mut ws.nw);
            load_level1(nb, nw, dim, q);
        }
        ws.path[0] = i as u32;
        if cell_bound_ok(ws, 1) {
            fast_recurse(ws, 1);
        }
    }
}

fn fast_recurse(ws: &mut Workspace, level: usize) {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    if level == n {
        let v =
            box_max_val(&ws.nb[n * dim..(n + 1) * dim], &ws.nw[n * (dim + 1)..(n + 1) * (dim + 1)]);
        let accept = if ws.strict { v > ws.best_v } else { v >= ws.best_v };
        if accept {
            record_leaf(ws, v);
        }
        return;
    }
    query(ws, level, level);
    let kids = std::mem::take(&mut ws.kids[level]);
    for &pi in &kids {
        let ok = {
            let q = &ws.aligned[level].boxes()[pi as usize];
            let (nb, nw) = (&mut ws.nb, &mut ws.nw);
            intersect_into(nb, nw, dim, level, q)
        };
        if ok {
            ws.path[level] = pi;
            if cell_bound_ok(ws, level + 1) {
                fast_recurse(ws, level + 1);
            }
        }
    }
    ws.kids[level] = kids;
}

/// A value no larger than the best leaf value, from candidate points: every function's best
/// point and the hints. None if no candidate is covered by all functions.
fn seed_value(ws: &mut Workspace, hints: &[Vec<f64>]) -> Option<f64> {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    let mut cands: Vec<Vec<i32>> = Vec::with_capacity(n + hints.len());
    for h in hints {
        if h.len() == dim {
            cands.push(
                (0..dim)
                    .map(|d| ws.dom.discrete_index(d, h[d], crate::domain::Snap::Nearest) as i32)
                    .collect(),
            );
        }
    }
    for m in &ws.aligned {
        let mut best: Option<(f64, &IvPBox)> = None;
        for b in m.boxes() {
            let v = b.max_val();
            if best.is_none_or(|(bv, _)| v > bv) {
                best = Some((v, b));
            }
        }
        if let Some((_, b)) = best {
            let mut p = vec![0i32; dim];
            b.max_pt(&mut p);
            cands.push(p);
        }
    }
    let mut seed: Option<f64> = None;
    'cand: for p in &cands {
        let mut total = 0.0;
        let mut mag = 0.0;
        for m in &ws.aligned {
            // Best value at p among pieces containing p (any such tuple is a leaf).
            let mut v: Option<f64> = None;
            for b in m.boxes().iter().filter(|b| b.contains(p)) {
                let x = b.eval(p);
                if v.is_none_or(|y| x > y) {
                    v = Some(x);
                }
            }
            let Some(v) = v else { continue 'cand };
            total += v;
            mag += v.abs();
        }
        let safe = total - (mag + 1.0) * 1e-10;
        if seed.is_none_or(|s| safe > s) {
            seed = Some(safe);
        }
    }
    seed
}

/// Recompute the original's cheap bounds along the winning path; false if any of them falls
/// below the winning value (then the original could have pruned the path).
fn path_survives_cheap_bounds(ws: &mut Workspace, n: usize) -> bool {
    let dim = ws.dom.size();
    let target = ws.best_v;
    let path = ws.best_path.clone();
    // Quick sufficient test without the gel grids: each per-gel bound the original adds is at
    // least the `maxVal` of the path's own piece (that piece is registered in a gel the node
    // overlaps), and floating addition is monotone, so if these smaller sums already reach the
    // winning value the original's bounds do too.
    let mut quick = true;
    {
        let q = pc(ws, 0, path[0] as usize);
        load_level1(&mut ws.nb, &mut ws.nw, dim, &q);
    }
    for k in 1..n {
        let mut b =
            box_max_val(&ws.nb[k * dim..(k + 1) * dim], &ws.nw[k * (dim + 1)..(k + 1) * (dim + 1)]);
        for i in k..n {
            b += pc(ws, i, path[i] as usize).max_val();
        }
        if b < target {
            quick = false;
            break;
        }
        let q = pc(ws, k, path[k] as usize);
        if !intersect_into(&mut ws.nb, &mut ws.nw, dim, k, &q) {
            quick = false;
            break;
        }
    }
    if quick {
        return true;
    }
    // The exact check: the original's bounds, from one pass over each function's pieces.
    exact_path_bounds_reach(ws, n, &path, target)
}

/// The original's cheap bounds along `path` (node at level `L` = pieces `path[..L]`
/// intersected; `upperCheapBound(L)` = the node's `maxVal` plus, for each function `i >= L`,
/// [`cheap_gel_bound`] of the node), all at least `target`? Computed without the gel grids:
/// the per-gel maxima a function's grid would hold, over the gels a node overlaps, are the
/// maxima of its (transformed) pieces registered in those gels, so one pass over the pieces
/// gives every level's bound, with the same values as the grid walk (its `-99999` start value
/// and first-gel rule included).
fn exact_path_bounds_reach(ws: &mut Workspace, n: usize, path: &[u32], target: f64) -> bool {
    let mut bounds = Vec::new();
    exact_path_bounds(ws, n, path, &mut bounds) && bounds.iter().all(|&b| b >= target)
}

/// The original's cheap bounds of levels `1..n` along `path` into `out` (see
/// [`exact_path_bounds_reach`]); false if the path's pieces do not intersect.
fn exact_path_bounds(ws: &mut Workspace, n: usize, path: &[u32], out: &mut Vec<f64>) -> bool {
    out.clear();
    let dim = ws.dom.size();
    {
        let q = pc(ws, 0, path[0] as usize);
        load_level1(&mut ws.nb, &mut ws.nw, dim, &q);
    }
    for k in 1..n {
        let q = pc(ws, k, path[k] as usize);
        if !intersect_into(&mut ws.nb, &mut ws.nw, dim, k, &q) {
            return false;
        }
    }
    if n < 2 {
        return true;
    }
    let levels = n - 1; // levels 1..=n-1 are bounded
                        // cg[(L - 1) * n + i]: cheap gel bound of function i (>= L) over node L.
    let mut cg = vec![0.0f64; levels * n];
    let mut rng = vec![(0i32, 0i32); levels * dim];
    let mut best = vec![f64::NEG_INFINITY; levels];
    let mut first_nonempty = vec![false; levels];
    let mut same: Vec<bool> = Vec::with_capacity(levels);
    let mut pr = vec![(0i32, 0i32); dim];
    for i in 1..n {
        let lmax = i.min(levels);
        let m = &ws.aligned[i];
        let (edge, count) = crate::pdmap::grid_shape(&ws.dom, m.gel_box());
        let (edge, count) = (&edge[..], &count[..]);
        for l in 1..=lmax {
            let node = &ws.nb[l * dim..(l + 1) * dim];
            gel_ranges(edge, count, node, &mut rng[(l - 1) * dim..l * dim]);
        }
        // Deeper nodes lie inside shallower ones, so their gel ranges are usually nested too;
        // then a piece missing level 1's range misses all.
        let nested = (2..=lmax).all(|l| {
            (0..dim).all(|d| {
                let (a, b) = (rng[(l - 1) * dim + d], rng[(l - 2) * dim + d]);
                a.0 >= b.0 && a.1 <= b.1
            })
        });
        // Levels whose range equals the previous level's share its values (a one-gel
        // function, say): only the distinct ranges are scanned.
        same.clear();
        same.push(false);
        same.extend(
            (2..=lmax).map(|l| rng[(l - 1) * dim..l * dim] == rng[(l - 2) * dim..(l - 1) * dim]),
        );
        best[..lmax].fill(f64::NEG_INFINITY);
        first_nonempty[..lmax].fill(false);
        for (pi, b) in m.boxes().iter().enumerate() {
            gel_ranges(edge, count, b.bounds(), &mut pr);
            let mut mv: Option<f64> = None;
            for l in 1..=lmax {
                if same[l - 1] {
                    continue;
                }
                let r = &rng[(l - 1) * dim..l * dim];
                let hit = (0..dim).all(|d| pr[d].0 <= r[d].1 && r[d].0 <= pr[d].1);
                if !hit {
                    if nested {
                        break;
                    }
                    continue;
                }
                let v = *mv.get_or_insert_with(|| pc(ws, i, pi).max_val());
                if v > best[l - 1] {
                    best[l - 1] = v;
                }
                // Registered in the first gel the walk visits (the highest of the range)?
                if v > f64::NEG_INFINITY && (0..dim).all(|d| pr[d].0 <= r[d].1 && r[d].1 <= pr[d].1)
                {
                    first_nonempty[l - 1] = true;
                }
            }
        }
        for l in 2..=lmax {
            if same[l - 1] {
                best[l - 1] = best[l - 2];
                first_nonempty[l - 1] = first_nonempty[l - 2];
            }
        }
        for l in 1..=lmax {
            let u = best[l - 1];
            cg[(l - 1) * n + i] = if first_nonempty[l - 1] || u > -99999.0 { u } else { -99999.0 };
        }
    }
    for l in 1..=levels {
        let mut bound =
            box_max_val(&ws.nb[l * dim..(l + 1) * dim], &ws.nw[l * (dim + 1)..(l + 1) * (dim + 1)]);
        for i in l..n {
            bound += cg[(l - 1) * n + i];
        }
        out.push(bound);
    }
    true
}

fn decision(ws: &Workspace) -> Result<Decision, SolveError> {
    let dim = ws.dom.size();
    // The original's leaf box has the degree of the first function's pieces; a leaf made only
    // of constant pieces picks the integer midpoint.
    let all_const =
        ws.aligned.iter().zip(&ws.best_path).all(|(m, &p)| m.boxes()[p as usize].degree() == 0);
    let n = ws.aligned.len();
    let mut point = vec![0i32; dim];
    for d in 0..dim {
        let b = ws.best_b[d];
        point[d] = if all_const {
            b.lo + (b.hi - b.lo) / 2
        } else if ws.best_w[d] < 0.0 {
            b.lo
        } else {
            b.hi
        };
    }
    let values = (0..dim).map(|d| ws.dom.val(d, point[d].max(0) as u32)).collect();
    let pieces: Vec<usize> = ws.best_path.iter().map(|&p| p as usize).collect();
    let contributions = (0..n).map(|f| pc(ws, f, pieces[f]).eval(&point)).collect();
    Ok(Decision {
        domain: ws.dom.clone(),
        point,
        values,
        utility: ws.best_v,
        contributions,
        pieces,
        used_reference: false,
    })
}

// ------------------------------------------------------------------------------------------
// Exact search by rasterization (used when every bound is inclusive and the grid is small)

/// Largest grid rasterized by [`raster_search`].
const RASTER_MAX_POINTS: f64 = 4.0e6;

/// Exact search through the grid points: rasterize `S(p)` = sum over functions of the best
/// piece value at `p`; every leaf attaining the maximum has its `maxPt` corner among the
/// points within the rounding margin of `max S`; enumerate the leaves through those points,
/// compute their values exactly as the original does, and keep the first one in the
/// original's DFS order among those with the largest value.
///
/// Returns None when not applicable (exclusive bounds, whose `maxVal` corner may lie outside
/// the box; grid too large; too many candidate leaves), Some(false) if no point is covered by
/// every function, Some(true) with the winner recorded in the workspace.
fn raster_search(ws: &mut Workspace) -> Option<bool> {
    let dim = ws.dom.size();
    if dim == 2 {
        return raster_search_2d(ws);
    }
    let total = ws.dom.total_points();
    if dim == 0 || total > RASTER_MAX_POINTS {
        return None;
    }
    let total = total as usize;
    if ws
        .aligned
        .iter()
        .any(|m| m.boxes().iter().any(|b| b.bounds().iter().any(|x| !x.lo_incl || !x.hi_incl)))
    {
        return None;
    }
    let pts: Vec<usize> = (0..dim).map(|d| ws.dom.points(d) as usize).collect();
    let mut stride = vec![1usize; dim];
    for d in (0..dim - 1).rev() {
        stride[d] = stride[d + 1] * pts[d + 1];
    }
    ws.raster.clear();
    ws.raster.resize(total, 0.0);
    ws.cov.clear();
    ws.cov.resize(total, 0);
    let mut scale = 1.0f64;
    for (fi, m) in ws.aligned.iter().enumerate() {
        let xf = ws.xf[fi];
        let (mn, mx) = m.min_max();
        // Magnitude after the pending transform (only used to size the rounding margin).
        scale += match xf {
            Some(Xf { norm: Some((c, k)), pwt }) => {
                ((mn.abs().max(mx.abs()) + c.abs()) * k * pwt).abs()
            }
            Some(Xf { norm: None, pwt }) => mn.abs().max(mx.abs()) * pwt,
            None => mn.abs().max(mx.abs()),
        };
        let area: usize = m
            .boxes()
            .iter()
            .map(|b| b.bounds().iter().map(|x| (x.hi - x.lo + 1) as usize).product::<usize>())
            .sum();
        let stamp = fi as u32 + 1;
        if area == total && dim == 2 {
            // Likely an exact partition: add directly, checking for double coverage.
            let mut overlap = false;
            for b0 in m.boxes() {
                let mut b = *b0;
                if let Some(x) = xf {
                    x.apply(&mut b);
                }
                let bb = b.bounds();
                let (s0, s1, w0) = (b.slope(0), b.slope(1), b.intercept());
                let (y0, y1) = (bb[1].lo as usize, bb[1].hi as usize);
                for x in bb[0].lo..=bb[0].hi {
                    let base = w0 + s0 * f64::from(x);
                    let row = x as usize * stride[0];
                    let rs = &mut ws.raster[row + y0..=row + y1];
                    let cs = &mut ws.cov[row + y0..=row + y1];
                    for (k, (r, c)) in rs.iter_mut().zip(cs.iter_mut()).enumerate() {
                        overlap |= *c == stamp;
                        *c = stamp;
                        *r += base + s1 * f64::from((y0 + k) as i32);
                    }
                }
                if overlap {
                    return None;
                }
            }
        } else if area == total {
            let mut overlap = false;
            for b0 in m.boxes() {
                let mut b = *b0;
                if let Some(x) = xf {
                    x.apply(&mut b);
                }
                fill_box(&b, &stride, |idx, v| {
                    if ws.cov[idx] == stamp {
                        overlap = true;
                    }
                    ws.cov[idx] = stamp;
                    ws.raster[idx] += v;
                });
                if overlap {
                    return None;
                }
            }
        } else {
            // Overlaps and/or gaps: per-point max of this function, uncovered = -inf.
            ws.scratch.clear();
            ws.scratch.resize(total, f64::NEG_INFINITY);
            for b0 in m.boxes() {
                let mut b = *b0;
                if let Some(x) = xf {
                    x.apply(&mut b);
                }
                let sc = &mut ws.scratch;
                fill_box(&b, &stride, |idx, v| {
                    if v > sc[idx] {
                        sc[idx] = v;
                    }
                });
            }
            for (r, v) in ws.raster.iter_mut().zip(&ws.scratch) {
                *r += *v;
            }
        }
    }
    let max = ws.raster.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if max == f64::NEG_INFINITY {
        return Some(false);
    }
    let margin = scale * 1e-11;
    let thr = max - margin;
    let near: Vec<usize> = (0..total).filter(|&i| ws.raster[i] >= thr).collect();
    (ws.near_thr, ws.near_margin) = (thr, margin);
    select_leaf(ws, &near, &stride, None)
}

/// From the grid points whose rasterized total is within the margin of the maximum, enumerate
/// the leaves through them, compute their exact values and record the first (in the original's
/// DFS order) of those with the largest value.
///
/// With `cells` (2-D raster: its buffers and the cell count along dimension 1), the pieces
/// containing a point are looked up in the piece lists of the point's cell.
fn select_leaf(
    ws: &mut Workspace,
    near_pts: &[usize],
    stride: &[usize],
    cells: Option<(&Raster2d, i32)>,
) -> Option<bool> {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    let near = near_pts.len();
    // Candidate leaves: every tuple of pieces containing a near-maximal point. Each list
    // holds exactly the pieces containing the point (in some order; tuples are sorted below).
    ws.cand.clear();
    let mut p = [0i32; crate::pbox::MAX_DIM];
    let p = &mut p[..dim];
    let mut lists = std::mem::take(&mut ws.lists);
    lists.resize_with(n, Vec::new);
    let mut sel = [0usize; 64];
    let mut sel_big: Vec<usize> = Vec::new();
    for &idx in near_pts {
        let mut rem = idx;
        for d in 0..dim {
            p[d] = (rem / stride[d]) as i32;
            rem %= stride[d];
        }
        let mut combos = 1usize;
        for (k, m) in ws.aligned.iter().enumerate() {
            lists[k].clear();
            if let Some((r2, cc1)) = cells {
                let c = (r2.cx_of[p[0] as usize] * cc1 + r2.cy_of[p[1] as usize]) as usize;
                let ncells = r2.done.len();
                let mut e = r2.head[k * ncells + c];
                while e != NO_LINK {
                    let (pi, nx) = r2.link[e as usize];
                    e = nx;
                    if m.boxes()[pi as usize].contains(p) {
                        lists[k].push(pi);
                    }
                }
            } else if near <= 4 {
                // Few points: a scan is cheaper than building the gel lists.
                for (pi, b) in m.boxes().iter().enumerate() {
                    if b.contains(p) {
                        lists[k].push(pi as u32);
                    }
                }
            } else {
                let g = m.grid();
                let mut gi = 0usize;
                for d in 0..dim {
                    gi += (p[d] / g.edge[d]) as usize * g.stride[d];
                }
                for &pi in m.items().gel(gi) {
                    if m.boxes()[pi as usize].contains(p) {
                        lists[k].push(pi);
                    }
                }
            }
            combos = combos.saturating_mul(lists[k].len());
        }
        if combos == 0 {
            continue;
        }
        if combos > 4096 || ws.cand.len() / n > 1 << 16 {
            ws.lists = lists;
            return None;
        }
        let sel: &mut [usize] = if n <= sel.len() {
            sel[..n].fill(0);
            &mut sel[..n]
        } else {
            sel_big.clear();
            sel_big.resize(n, 0);
            &mut sel_big
        };
        loop {
            for k in 0..n {
                ws.cand.push(lists[k][sel[k]]);
            }
            let mut k = n;
            let mut more = false;
            while k > 0 {
                k -= 1;
                if sel[k] + 1 < lists[k].len() {
                    sel[k] += 1;
                    more = true;
                    break;
                }
                sel[k] = 0;
            }
            if !more {
                break;
            }
        }
    }
    ws.lists = lists;
    if ws.cand.is_empty() {
        return None;
    }
    // Deduplicate tuples (lexicographic order).
    let cand = std::mem::take(&mut ws.cand);
    let mut tix = std::mem::take(&mut ws.tix);
    tix.clear();
    tix.extend(0..(cand.len() / n) as u32);
    let tup = |i: u32| &cand[i as usize * n..(i as usize + 1) * n];
    tix.sort_unstable_by(|&a, &b| tup(a).cmp(tup(b)));
    tix.dedup_by(|a, b| tup(*a) == tup(*b));
    // Exact value of each candidate leaf, as the original computes it; the best ones, in
    // tuple order, are moved to the front of `tix`.
    let mut nbest = 0usize;
    let mut best_v = f64::NEG_INFINITY;
    ws.cvals.clear();
    for j in 0..tix.len() {
        let t = tix[j];
        let Some(v) = leaf_value(ws, tup(t)) else { continue };
        ws.cvals.push((t, v));
        if nbest == 0 || v > best_v {
            tix[0] = t;
            nbest = 1;
            best_v = v;
        } else if v == best_v {
            tix[nbest] = t;
            nbest += 1;
        }
    }
    let out = if nbest == 0 {
        None
    } else {
        // First in the original's DFS order.
        let mut winner = tix[0];
        for &t in &tix[1..nbest] {
            if dfs_before(ws, tup(t), tup(winner)) {
                winner = t;
            }
        }
        // Record it like the search does.
        leaf_value(ws, tup(winner)).map(|v| {
            ws.path.copy_from_slice(tup(winner));
            record_leaf(ws, v);
            true
        })
    };
    ws.cand = cand;
    ws.tix = tix;
    ws.raster_cands = out.is_some();
    out
}

/// After a raster search whose winning path failed [`path_survives_cheap_bounds`]: can the
/// original still not have pruned that path? It prunes the node of level `L` on the path only
/// if its cheap bound `B_L` is at most the best leaf value accepted before (in DFS order).
/// Every leaf whose value is at least `thr + margin / 2` is a candidate of the raster (the others
/// have their `maxPt` at a point whose total, hence their value up to rounding far below the
/// margin, is below `thr`), and the candidates' exact values are known. So if
/// `min_L B_L > thr + margin / 2` and no candidate with a value `>= min_L B_L` precedes the
/// winner in DFS order, the original keeps the path and, the winner being the first leaf with
/// the largest value, returns it: the faithful emulation is not needed.
fn raster_winner_unpruned(ws: &mut Workspace, n: usize) -> bool {
    if !ws.raster_cands || !ws.have_best {
        return false;
    }
    let path = ws.best_path.clone();
    let mut bounds = Vec::new();
    if !exact_path_bounds(ws, n, &path, &mut bounds) {
        return false;
    }
    let Some(cb) = bounds.iter().copied().reduce(f64::min) else { return true };
    if cb.is_nan() || cb <= ws.near_thr + 0.5 * ws.near_margin {
        return false;
    }
    let cand = std::mem::take(&mut ws.cand);
    let cvals = std::mem::take(&mut ws.cvals);
    let mut ok = true;
    for &(t, v) in &cvals {
        let tup = &cand[t as usize * n..(t as usize + 1) * n];
        if v >= cb && tup != &path[..] && dfs_before(ws, tup, &path) {
            ok = false;
            break;
        }
    }
    ws.cand = cand;
    ws.cvals = cvals;
    #[cfg(test)]
    if ok {
        tests::SKIPS.with(|c| c.set(c.get() + 1));
    }
    ok
}

/// Rounding-margin scale of function `fi` after its pending transform.
fn fn_scale(ws: &Workspace, fi: usize) -> f64 {
    let (mn, mx) = ws.aligned[fi].min_max();
    let m = mn.abs().max(mx.abs());
    match ws.xf[fi] {
        Some(Xf { norm: Some((c, k)), pwt }) => ((m + c.abs()) * k * pwt).abs(),
        Some(Xf { norm: None, pwt }) => m * pwt,
        None => m,
    }
}

/// Cell edge lengths for [`raster_search_2d`]: from the gel box shared by the most pieces
/// (builders align their pieces with their gels), each edge divided by one of its divisors so
/// that a cell has at most 64 points (pieces aligned with a gel usually tile it in equal steps,
/// so most of them still fall in a single cell while a rasterized cell stays small), if that
/// gives between 64 and 4096 cells of at least 16 points; else cells of about 45 x 8 per
/// domain. The choice only affects speed: the search is exact for any cell size.
fn cell_edges(ws: &Workspace, p0: i32, p1: i32) -> [i32; 2] {
    let default = [((p0 + 44) / 45).max(1), ((p1 + 7) / 8).max(1)];
    let edges = |m: &PdMap| {
        let g = m.gel_box();
        [(g[0].saturating_add(1)).clamp(1, p0), (g[1].saturating_add(1)).clamp(1, p1)]
    };
    let mut best: Option<([i32; 2], usize)> = None;
    for (i, m) in ws.aligned.iter().enumerate() {
        let e = edges(m);
        if ws.aligned[..i].iter().any(|o| edges(o) == e) {
            continue;
        }
        let pieces: usize = ws.aligned[i..].iter().filter(|o| edges(o) == e).map(PdMap::len).sum();
        if best.is_none_or(|(_, p)| pieces > p) {
            best = Some((e, pieces));
        }
    }
    let Some((g, _)) = best else { return default };
    // Largest cell (then the squarest) of at most 64 points dividing the gel.
    let mut e = [0, 0];
    for a in (1..=g[0].min(64)).filter(|a| g[0] % a == 0) {
        for b in (1..=g[1].min(64 / a)).filter(|b| g[1] % b == 0) {
            let better = a * b > e[0] * e[1]
                || (a * b == e[0] * e[1] && (a - b).abs() < (e[0] - e[1]).abs());
            if better {
                e = [a, b];
            }
        }
    }
    let cells = i64::from((p0 + e[0] - 1) / e[0]) * i64::from((p1 + e[1] - 1) / e[1]);
    if e[0] * e[1] >= 16 && (64..=4096).contains(&cells) {
        e
    } else {
        default
    }
}

/// End of a cell's piece list.
const NO_LINK: u32 = u32::MAX;

/// [`raster_search`] for 2-D problems, with cell pruning: a pass over the pieces gives every
/// function's best value per coarse cell (pieces clipped to the cell), hence an upper bound
/// `T(c)` of the total in each cell, and lists the pieces meeting each cell; the cell with the
/// largest bound is rasterized exactly to get a lower bound `LB` of the optimum; then only
/// cells with `T(c) >= LB - margin` are rasterized. Points outside them cannot be within the
/// margin of the maximum.
fn raster_search_2d(ws: &mut Workspace) -> Option<bool> {
    let (p0, p1) = (ws.dom.points(0) as i32, ws.dom.points(1) as i32);
    let total = (p0 as usize) * (p1 as usize);
    if total as f64 > RASTER_MAX_POINTS {
        return None;
    }
    let ce = cell_edges(ws, p0, p1);
    let cc = [(p0 + ce[0] - 1) / ce[0], (p1 + ce[1] - 1) / ce[1]];
    let ncells = (cc[0] * cc[1]) as usize;
    let mut r2 = std::mem::take(&mut ws.r2);
    let out = raster_2d_cells(ws, &mut r2, ce, cc, ncells, total);
    ws.r2 = r2;
    out
}

fn raster_2d_cells(
    ws: &mut Workspace,
    r2: &mut Raster2d,
    ce: [i32; 2],
    cc: [i32; 2],
    ncells: usize,
    total: usize,
) -> Option<bool> {
    let n = ws.aligned.len();
    let (p0, p1) = (ws.dom.points(0) as i32, ws.dom.points(1) as i32);
    let stride = [p1 as usize, 1usize];
    // Cell of every index (lookups, not divisions).
    r2.cx_of.clear();
    r2.cx_of.extend((0..p0).map(|x| x / ce[0]));
    r2.cy_of.clear();
    r2.cy_of.extend((0..p1).map(|y| y / ce[1]));
    r2.tsum.clear();
    r2.tsum.resize(ncells, 0.0);
    r2.head.clear();
    r2.head.resize(n * ncells, NO_LINK);
    r2.link.clear();
    // Phase A: cell upper bounds and per-cell piece lists; exclusive bounds make the path
    // inapplicable. A function's best value per cell is taken on the untransformed pieces
    // (clipped to the cell) and the pending addOF transform, increasing and affine, applied to
    // that maximum: equal to the maximum of the transformed pieces up to rounding, far inside
    // the margin.
    let mut scale = 1.0f64;
    let (cx_of, cy_of) = (&r2.cx_of[..], &r2.cy_of[..]);
    for fi in 0..n {
        scale += fn_scale(ws, fi);
        r2.fub.clear();
        r2.fub.resize(ncells, f64::NEG_INFINITY);
        let fub = &mut r2.fub[..];
        let head = &mut r2.head[fi * ncells..(fi + 1) * ncells];
        let link = &mut r2.link;
        for (pi, b) in ws.aligned[fi].boxes().iter().enumerate() {
            let bb = b.bounds();
            let (bx, by) = (bb[0], bb[1]);
            if !(bx.lo_incl & bx.hi_incl & by.lo_incl & by.hi_incl) {
                return None;
            }
            // Pieces lie inside the domain (PdMap invariant), so the lookups are in range.
            let (cx0, cx1) = (cx_of[bx.lo as usize], cx_of[bx.hi as usize]);
            let (cy0, cy1) = (cy_of[by.lo as usize], cy_of[by.hi as usize]);
            if cx0 == cx1 && cy0 == cy1 {
                let c = (cx0 * cc[1] + cy0) as usize;
                let v = b.max_val();
                if v > fub[c] {
                    fub[c] = v;
                }
                link.push((pi as u32, head[c]));
                head[c] = (link.len() - 1) as u32;
                continue;
            }
            let (s0, s1, w0) = (b.slope(0), b.slope(1), b.intercept());
            for cx in cx0..=cx1 {
                let (xl, xh) = (bx.lo.max(cx * ce[0]), bx.hi.min(cx * ce[0] + ce[0] - 1));
                let vx = w0 + if s0 < 0.0 { s0 * f64::from(xl) } else { s0 * f64::from(xh) };
                for cy in cy0..=cy1 {
                    let (yl, yh) = (by.lo.max(cy * ce[1]), by.hi.min(cy * ce[1] + ce[1] - 1));
                    let v = vx + if s1 < 0.0 { s1 * f64::from(yl) } else { s1 * f64::from(yh) };
                    let c = (cx * cc[1] + cy) as usize;
                    if v > fub[c] {
                        fub[c] = v;
                    }
                    link.push((pi as u32, head[c]));
                    head[c] = (link.len() - 1) as u32;
                }
            }
        }
        let xf = ws.xf[fi];
        for (t, u) in r2.tsum.iter_mut().zip(fub.iter()) {
            let mut v = *u;
            if let Some(x) = xf {
                if v > f64::NEG_INFINITY {
                    if let Some((c, k)) = x.norm {
                        v = (v + c) * k;
                    }
                    v *= x.pwt;
                }
            }
            *t += v;
        }
    }
    let margin = scale * 1e-11;
    // Phase B: exact raster of the most promising cell gives a lower bound.
    let mut top: Option<usize> = None;
    for (c, &t) in r2.tsum.iter().enumerate() {
        if t > f64::NEG_INFINITY && top.is_none_or(|b| t > r2.tsum[b]) {
            top = Some(c);
        }
    }
    let Some(top) = top else { return Some(false) };
    // Only the points of rasterized cells are ever read, and rasterizing a cell resets them.
    if ws.raster.len() != total {
        ws.raster.clear();
        ws.raster.resize(total, f64::NEG_INFINITY);
        ws.scratch.clear();
        ws.scratch.resize(total, f64::NEG_INFINITY);
    }
    r2.done.clear();
    r2.done.resize(ncells, false);
    r2.batch.clear();
    r2.batch.push(top);
    rasterize_cells(ws, r2, ce, cc, stride);
    let cell_max = |ws: &Workspace, c: usize, lb: &mut f64| {
        let (cx, cy) = (c as i32 / cc[1], c as i32 % cc[1]);
        for x in cx * ce[0]..(cx * ce[0] + ce[0]).min(p0) {
            let row = &ws.raster[x as usize * stride[0]..];
            for y in cy * ce[1]..(cy * ce[1] + ce[1]).min(p1) {
                let v = row[y as usize];
                if v > *lb {
                    *lb = v;
                }
            }
        }
    };
    let mut lb = f64::NEG_INFINITY;
    cell_max(ws, top, &mut lb);
    // Every cell still to rasterize has a bound of at least LB - margin, and LB only grows:
    // the candidates, in decreasing bound order, rasterized in batches until the next bound
    // is below the best exact value found (minus the margin).
    r2.order.clear();
    let tsum = &r2.tsum;
    r2.order.extend(
        (0..ncells).filter(|&c| c != top && tsum[c] > f64::NEG_INFINITY && tsum[c] >= lb - margin),
    );
    r2.order.sort_unstable_by(|&a, &b| tsum[b].total_cmp(&tsum[a]));
    let mut next = 0usize;
    while next < r2.order.len() {
        if r2.tsum[r2.order[next]] < lb - margin {
            break;
        }
        r2.batch.clear();
        let done_cells = next + 1;
        let want = (r2.order.len() - next).min(done_cells.max(4));
        while r2.batch.len() < want
            && next < r2.order.len()
            && r2.tsum[r2.order[next]] >= lb - margin
        {
            r2.batch.push(r2.order[next]);
            next += 1;
        }
        rasterize_cells(ws, r2, ce, cc, stride);
        for &c in &r2.batch {
            cell_max(ws, c, &mut lb);
        }
    }
    tracing::trace!(cells = ncells, rasterized = next + 1, "IvP 2-D raster");
    if lb == f64::NEG_INFINITY {
        return Some(false);
    }
    let thr = lb - margin;
    r2.near.clear();
    for c in 0..ncells {
        if !r2.done[c] {
            continue;
        }
        let (cx, cy) = (c as i32 / cc[1], c as i32 % cc[1]);
        for x in cx * ce[0]..(cx * ce[0] + ce[0]).min(p0) {
            for y in cy * ce[1]..(cy * ce[1] + ce[1]).min(p1) {
                let idx = x as usize * stride[0] + y as usize;
                if ws.raster[idx] >= thr {
                    r2.near.push(idx);
                }
            }
        }
    }
    (ws.near_thr, ws.near_margin) = (thr, margin);
    select_leaf(ws, &r2.near, &stride, Some((r2, cc[1])))
}

/// Exact totals (sum over functions of the best covering piece's value, -inf if a function
/// does not cover the point) on the points of the cells of `r2.batch`, from the cells' piece
/// lists.
fn rasterize_cells(
    ws: &mut Workspace,
    r2: &mut Raster2d,
    ce: [i32; 2],
    cc: [i32; 2],
    stride: [usize; 2],
) {
    let n = ws.aligned.len();
    let ncells = r2.done.len();
    let (p0, p1) = (ws.dom.points(0) as i32, ws.dom.points(1) as i32);
    let rect = |c: usize| {
        let (cx, cy) = (c as i32 / cc[1], c as i32 % cc[1]);
        (cx * ce[0], (cx * ce[0] + ce[0]).min(p0) - 1, cy * ce[1], (cy * ce[1] + ce[1]).min(p1) - 1)
    };
    for &c in &r2.batch {
        r2.done[c] = true;
        let (x0, x1, y0, y1) = rect(c);
        for x in x0..=x1 {
            let row = x as usize * stride[0];
            ws.raster[row + y0 as usize..=row + y1 as usize].fill(0.0);
        }
    }
    for fi in 0..n {
        let xf = ws.xf[fi];
        let boxes = ws.aligned[fi].boxes();
        let head = &r2.head[fi * ncells..(fi + 1) * ncells];
        let scratch = &mut ws.scratch;
        for &c in &r2.batch {
            let (x0, x1, y0, y1) = rect(c);
            for x in x0..=x1 {
                let row = x as usize * stride[0];
                scratch[row + y0 as usize..=row + y1 as usize].fill(f64::NEG_INFINITY);
            }
            let mut e = head[c];
            while e != NO_LINK {
                let (pi, nx) = r2.link[e as usize];
                e = nx;
                let mut b = boxes[pi as usize];
                if let Some(x) = xf {
                    x.apply(&mut b);
                }
                let bb = b.bounds();
                let (s0, s1, w0) = (b.slope(0), b.slope(1), b.intercept());
                let (xl, xh) = (bb[0].lo.max(x0), bb[0].hi.min(x1));
                let (yl, yh) = (bb[1].lo.max(y0), bb[1].hi.min(y1));
                for x in xl..=xh {
                    let base = w0 + s0 * f64::from(x);
                    let row = x as usize * stride[0];
                    for y in yl..=yh {
                        let v = base + s1 * f64::from(y);
                        let t = &mut scratch[row + y as usize];
                        if v > *t {
                            *t = v;
                        }
                    }
                }
            }
            for x in x0..=x1 {
                let row = x as usize * stride[0];
                let (r, s) = (
                    &mut ws.raster[row + y0 as usize..=row + y1 as usize],
                    &scratch[row + y0 as usize..=row + y1 as usize],
                );
                for (r, s) in r.iter_mut().zip(s) {
                    *r += *s;
                }
            }
        }
    }
}

/// Visit every grid point of box `b` (inclusive bounds) with its flattened index and the
/// piece's value there.
#[inline]
fn fill_box(b: &IvPBox, stride: &[usize], mut f: impl FnMut(usize, f64)) {
    let bb = b.bounds();
    let dim = bb.len();
    let w0 = b.intercept();
    if dim == 2 {
        let (s0, s1) = (b.slope(0), b.slope(1));
        for x in bb[0].lo..=bb[0].hi {
            let base = w0 + s0 * f64::from(x);
            let row = x as usize * stride[0];
            for y in bb[1].lo..=bb[1].hi {
                f(row + y as usize, base + s1 * f64::from(y));
            }
        }
        return;
    }
    let mut cur = [0i32; crate::pbox::MAX_DIM];
    for d in 0..dim {
        cur[d] = bb[d].lo;
    }
    loop {
        let mut v = w0;
        let mut idx = 0usize;
        for d in 0..dim {
            v += b.slope(d) * f64::from(cur[d]);
            idx += cur[d] as usize * stride[d];
        }
        f(idx, v);
        let mut d = dim;
        let mut more = false;
        while d > 0 {
            d -= 1;
            if cur[d] < bb[d].hi {
                cur[d] += 1;
                more = true;
                break;
            }
            cur[d] = bb[d].lo;
        }
        if !more {
            return;
        }
    }
}

/// Value of the leaf made of the given pieces (one per function), computed as the original:
/// node boxes intersected in function order, weights summed node-first, then `maxVal`.
/// Leaves the leaf box in node level `n`. None if the sequence does not intersect.
fn leaf_value(ws: &mut Workspace, t: &[u32]) -> Option<f64> {
    let dim = ws.dom.size();
    let n = ws.aligned.len();
    {
        let q = pc(ws, 0, t[0] as usize);
        load_level1(&mut ws.nb, &mut ws.nw, dim, &q);
    }
    for k in 1..n {
        let q = pc(ws, k, t[k] as usize);
        if !intersect_into(&mut ws.nb, &mut ws.nw, dim, k, &q) {
            return None;
        }
    }
    Some(box_max_val(&ws.nb[n * dim..(n + 1) * dim], &ws.nw[n * (dim + 1)..(n + 1) * (dim + 1)]))
}

/// True if leaf `a` comes before leaf `b` in the original's DFS order.
fn dfs_before(ws: &mut Workspace, a: &[u32], b: &[u32]) -> bool {
    let Some(k) = (0..a.len()).find(|&k| a[k] != b[k]) else { return false };
    if k == 0 {
        return a[0] < b[0];
    }
    // Same prefix: rebuild node k and compare positions in F_k's query for it.
    let dim = ws.dom.size();
    {
        let q = pc(ws, 0, a[0] as usize);
        load_level1(&mut ws.nb, &mut ws.nw, dim, &q);
    }
    for j in 1..k {
        let q = pc(ws, j, a[j] as usize);
        if !intersect_into(&mut ws.nb, &mut ws.nw, dim, j, &q) {
            return false;
        }
    }
    query(ws, k, k);
    let kids = &ws.kids[k];
    let pa = kids.iter().position(|&x| x == a[k]);
    let pb = kids.iter().position(|&x| x == b[k]);
    match (pa, pb) {
        (Some(x), Some(y)) => x < y,
        (Some(_), None) => true,
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    thread_local! {
        /// Solves of this thread where the faithful emulation was skipped by
        /// `raster_winner_unpruned`.
        pub(super) static SKIPS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    /// Problems built to tie (quantized values, flat pieces): whenever the winning path fails
    /// the quick bound check, the raster candidates either prove that the original keeps the
    /// path (the emulation is skipped) or the emulation runs; either way the decision is the
    /// emulation's, bit for bit. Some skips must happen.
    #[test]
    fn skipped_emulation_gives_the_emulation_result() {
        for seed in 0..300u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(5000 + seed);
            let p0 = rng.gen_range(20..90);
            let p1 = rng.gen_range(4..16);
            let dom = IvPDomain::new()
                .with_var("course", 0.0, f64::from(p0 - 1), p0)
                .unwrap()
                .with_var("speed", 0.0, 3.0, p1)
                .unwrap();
            let mut p = IvPProblem::with_domain(dom.clone());
            for _ in 0..rng.gen_range(2..6) {
                p.add_function(tiled(&mut rng, &dom));
            }
            let fast = p.solve().unwrap();
            let reference = p.solve_reference().unwrap();
            assert_eq!(fast.point, reference.point, "seed {seed}");
            assert_eq!(fast.utility.to_bits(), reference.utility.to_bits(), "seed {seed}");
            assert_eq!(fast.pieces, reference.pieces, "seed {seed}");
        }
        assert!(SKIPS.with(|c| c.get()) > 0, "no emulation was skipped");
    }

    /// A tiling of `dom` (2-D) with random tile sizes, random linear or constant pieces whose
    /// values often exceed the [0, 100] range (so addOF normalizes) and are quantized (ties).
    fn tiled(rng: &mut ChaCha8Rng, dom: &IvPDomain) -> IvPFunction {
        let (p0, p1) = (dom.points(0) as i32, dom.points(1) as i32);
        let (e0, e1) = (rng.gen_range(1..12), rng.gen_range(1..6));
        let amp = [50.0, 100.0, 400.0][rng.gen_range(0..3)];
        let mut boxes = Vec::new();
        let mut x = 0;
        while x < p0 {
            let mut y = 0;
            while y < p1 {
                let r = [(x, (x + e0 - 1).min(p0 - 1)), (y, (y + e1 - 1).min(p1 - 1))];
                let c = (rng.gen_range(0..8) as f64) * amp / 8.0;
                let b = if rng.gen_bool(0.3) {
                    IvPBox::constant(&r, c).unwrap()
                } else {
                    let s = [
                        f64::from(rng.gen_range(-3..4)) * 0.25,
                        f64::from(rng.gen_range(-3..4)) * 0.5,
                    ];
                    IvPBox::linear(&r, &s, c).unwrap()
                };
                boxes.push(b);
                y += e1;
            }
            x += e0;
        }
        if rng.gen_bool(0.5) {
            boxes.reverse();
        }
        let mut m = PdMap::new(dom.clone(), boxes).unwrap();
        m.set_gel_box(vec![rng.gen_range(1..20), rng.gen_range(1..8)]).unwrap();
        IvPFunction::new(m).with_pwt(f64::from(rng.gen_range(1..200)))
    }

    /// The grid-free cheap bounds along a path equal the grid walk's (`cheap_bound`), bit for
    /// bit, on random paths through random points of random problems (several gel sizes, 1-D
    /// functions embedded, normalization).
    #[test]
    fn path_bounds_without_grids_equal_grid_walk() {
        let mut checked = 0;
        for seed in 0..30u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
            let p0 = rng.gen_range(20..120);
            let p1 = rng.gen_range(4..20);
            let dom = IvPDomain::new()
                .with_var("course", 0.0, f64::from(p0 - 1), p0)
                .unwrap()
                .with_var("speed", 0.0, 3.0, p1)
                .unwrap();
            let mut p = IvPProblem::with_domain(dom.clone());
            for _ in 0..rng.gen_range(2..7) {
                let f = tiled(&mut rng, &dom);
                if rng.gen_bool(0.5) {
                    // Gaps (empty gels), values far below zero sometimes (the -99999 rule).
                    let shift = if rng.gen_bool(0.3) { -2.0e5 } else { 0.0 };
                    let gel = f.pdmap().gel_box().to_vec();
                    let boxes: Vec<IvPBox> = f
                        .pdmap()
                        .boxes()
                        .iter()
                        .filter(|_| rng.gen_bool(0.8))
                        .map(|b| {
                            let mut b = *b;
                            b.add_scalar(shift);
                            b
                        })
                        .collect();
                    let mut m = PdMap::new(dom.clone(), boxes).unwrap();
                    m.set_gel_box(gel).unwrap();
                    p.add_function(IvPFunction::new(m).with_pwt(f.pwt()));
                } else {
                    p.add_function(f);
                }
            }
            p.prepare().unwrap();
            materialize(&mut p.ws);
            let ws = &mut p.ws;
            let n = ws.aligned.len();
            let dim = ws.dom.size();
            for _ in 0..20 {
                let pt = [rng.gen_range(0..p0) as i32, rng.gen_range(0..p1) as i32];
                let path: Option<Vec<u32>> = ws
                    .aligned
                    .iter()
                    .map(|m| m.boxes().iter().position(|b| b.contains(&pt[..])).map(|i| i as u32))
                    .collect();
                let Some(path) = path else { continue };
                let mut fast = Vec::new();
                assert!(exact_path_bounds(ws, n, &path, &mut fast));
                // The grid walk, level by level, as the original.
                let q = ws.aligned[0].boxes()[path[0] as usize];
                load_level1(&mut ws.nb, &mut ws.nw, dim, &q);
                let mut slow = vec![cheap_bound(ws, 1)];
                for k in 1..n - 1 {
                    let q = ws.aligned[k].boxes()[path[k] as usize];
                    assert!(intersect_into(&mut ws.nb, &mut ws.nw, dim, k, &q));
                    slow.push(cheap_bound(ws, k + 1));
                }
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast), bits(&slow), "seed {seed} path {path:?}");
                checked += 1;
            }
        }
        assert!(checked > 200, "only {checked} paths checked");
    }

    /// Helm-sized 2-D problems (cells of several points, normalization, embedded 1-D
    /// functions): the raster path returns the faithful emulation's decision, bit for bit.
    #[test]
    fn raster_2d_equals_reference_on_helm_sized_domains() {
        let mut fallbacks = 0;
        for seed in 0..40u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let p0 = rng.gen_range(40..200);
            let p1 = rng.gen_range(8..32);
            let dom = IvPDomain::new()
                .with_var("course", 0.0, f64::from(p0 - 1), p0)
                .unwrap()
                .with_var("speed", 0.0, 3.0, p1)
                .unwrap();
            let mut p = IvPProblem::with_domain(dom.clone());
            for _ in 0..rng.gen_range(1..6) {
                p.add_function(tiled(&mut rng, &dom));
            }
            if rng.gen_bool(0.5) {
                let d1 = IvPDomain::new().with_var("course", 0.0, f64::from(p0 - 1), p0).unwrap();
                let k = rng.gen_range(1..9);
                let mut bs = Vec::new();
                let mut x = 0;
                while x < p0 as i32 {
                    let r = [(x, (x + k - 1).min(p0 as i32 - 1))];
                    bs.push(
                        IvPBox::linear(&r, &[0.5], f64::from(rng.gen_range(0..5)) * 10.0).unwrap(),
                    );
                    x += k;
                }
                let f = IvPFunction::new(PdMap::new(d1, bs).unwrap()).with_pwt(50.0);
                p.add_function(f);
            }
            let fast = p.solve().unwrap();
            let reference = p.solve_reference().unwrap();
            assert_eq!(fast.point, reference.point, "seed {seed}");
            assert_eq!(fast.utility.to_bits(), reference.utility.to_bits(), "seed {seed}");
            assert_eq!(fast.pieces, reference.pieces, "seed {seed}");
            fallbacks += usize::from(fast.used_reference);
        }
        assert!(fallbacks < 10, "the fast path fell back to the reference {fallbacks}/40 times");
    }
}
