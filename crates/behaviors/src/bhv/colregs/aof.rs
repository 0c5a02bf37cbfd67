//! The COLREGs analytic objective functions (behaviors.md §4.5): AOF_CPA, AOF_R14 (head-on),
//! AOF_R13 (overtaking) and AOF_R16 (give-way), their evaluation on the engine's built
//! tables ([`CpaOnGrid`], [`Tabled`]), the grid memo and the reflector build over them.

use std::cell::Cell;

use ivp_functions::builders::{Aof, BuildError, Reflector};
use ivp_functions::{IvPDomain, IvPFunction};

use crate::cpa::{CpaEngine, CpaQuery, CpaTerms, CpaTermsTable, HeadingIx, HeadingTables};
use crate::geom::{angle360, rel_ang};
// ------------------------------------------------------------------------------------------
// Analytic objective functions
// ------------------------------------------------------------------------------------------

/// The CPA utility metric shared by AOF_CPA, AOF_R14 and AOF_R16: 0 below the collision
/// distance `c`, 100 above the all-clear distance `a`, else `25 + 75 (d − c)/(a − c)`.
#[inline]
pub fn cpa_metric(d: f64, c: f64, a: f64) -> f64 {
    if d < c {
        return 0.0;
    }
    if d > a {
        return 100.0;
    }
    let range = a - c;
    // Deviation: the original divides by zero here (NaN) when a == c.
    if range <= 0.0 {
        return 0.0;
    }
    25.0 + 75.0 * (d - c) / range
}

/// Where the course and speed are in the behavior's domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CrsSpd {
    /// Index of `course`.
    pub crs: usize,
    /// Index of `speed`.
    pub spd: usize,
}

impl CrsSpd {
    /// Look up `course` and `speed` in `domain`.
    pub fn of(domain: &IvPDomain) -> Option<CrsSpd> {
        Some(CrsSpd { crs: domain.index_of("course")?, spd: domain.index_of("speed")? })
    }
}

/// AOF_CPA (cpa mode): `cpa_metric(CPA(crs, spd, tol))`.
#[derive(Debug, Clone, Copy)]
pub struct AofCpa<'a> {
    /// Forward engine (contact = cn, ownship = os).
    pub engine: &'a CpaEngine,
    /// Time on leg (s).
    pub tol: f64,
    /// Collision distance.
    pub collision: f64,
    /// All-clear distance.
    pub all_clear: f64,
    /// Variable positions.
    pub vars: CrsSpd,
}

impl Aof for AofCpa<'_> {
    #[inline]
    fn eval(&self, _index: &[i32], native: &[f64]) -> f64 {
        let h = HeadingIx::of(native[self.vars.crs]);
        let d = self.engine.eval_cpa_h(h, native[self.vars.spd], self.tol);
        cpa_metric(d, self.collision, self.all_clear)
    }
}

/// [`AofCpa`] sampled by the reflector over an integer-degree course grid (`low` 0, `delta`
/// 1, at most 360 points: course index `j` is native `j`, whose truncated heading is `j`).
/// The reflector hands `native[crs] = dom.val(crs, index[crs])`, so the CPA terms are read by
/// the course index, without truncating the course per sample: `AofCpa::eval`'s values, bit
/// for bit. Indices outside `0..360` go to the AOF.
pub(super) struct CpaOnGrid<'a> {
    pub(super) aof: AofCpa<'a>,
    pub(super) table: CpaTermsTable<'a>,
}

impl CpaOnGrid<'_> {
    /// True if course index `j` of `dom` is native `j` for every `j`.
    pub(super) fn fits(dom: &IvPDomain, crs: usize) -> bool {
        dom.low(crs) == 0.0 && dom.delta(crs) == 1.0 && dom.points(crs) <= 360
    }

    #[inline(always)]
    fn terms(&self, index: &[i32]) -> Option<CpaTerms> {
        let j = usize::try_from(*index.get(self.aof.vars.crs)?).ok()?;
        self.table.get(j)
    }

    #[inline(always)]
    fn value(&self, t: CpaTerms, spd: f64) -> f64 {
        let a = &self.aof;
        cpa_metric(a.engine.eval_cpa_with(t, spd, a.tol), a.collision, a.all_clear)
    }
}

impl Aof for CpaOnGrid<'_> {
    #[inline]
    fn eval(&self, index: &[i32], native: &[f64]) -> f64 {
        match self.terms(index) {
            Some(t) => self.value(t, native[self.aof.vars.spd]),
            None => self.aof.eval(index, native),
        }
    }

    /// `eval(&[i0, i1], &[n0, n1])`, inlined into the reflector's fit (the variables picked
    /// without indexing, so that the point stays in registers).
    #[inline(always)]
    fn eval2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        let v = self.aof.vars;
        let j = match v.crs {
            0 => Some(i0),
            1 => Some(i1),
            _ => None,
        };
        let t = j.and_then(|j| usize::try_from(j).ok()).and_then(|j| self.table.get(j));
        match t {
            Some(t) => self.value(t, pick2(v.spd, n0, n1)),
            None => self.aof.eval(&[i0, i1], &[n0, n1]),
        }
    }
}

/// AOF_R14 (head-on): zero for candidates that cross the contact's bow from its port side or
/// pass starboard-to-starboard; otherwise the CPA metric plus a bearing-rate reward for a
/// port-to-port pass (raw range 0..200).
#[derive(Debug, Clone, Copy)]
pub struct AofR14<'a> {
    /// Forward engine.
    pub engine: &'a CpaEngine,
    /// Time on leg (s).
    pub tol: f64,
    /// Collision distance.
    pub collision: f64,
    /// All-clear distance.
    pub all_clear: f64,
    /// Ownship is port of the contact.
    pub os_port_of_cn: bool,
    /// Ownship and contact coincide.
    pub on_contact: bool,
    /// The reference ("initial maximum") bearing rate b0.
    pub initial_bng_rate: f64,
    /// Variable positions.
    pub vars: CrsSpd,
}

impl<'a> AofR14<'a> {
    /// The head-on AOF for ownship at (osx, osy) and the contact pose of `engine`.
    pub fn new(
        engine: &'a CpaEngine,
        osx: f64,
        osy: f64,
        tol: f64,
        collision: f64,
        all_clear: f64,
        vars: CrsSpd,
    ) -> Self {
        let (cnx, cny, cnv) = (engine.cnx(), engine.cny(), engine.cnv());
        // b0: both vessels turn 90° right of the line of sight, ownship at the contact's
        // speed (AOF_R14 calculateInitialMaxBngRate).
        let os_right = angle360(rel_ang(osx, osy, cnx, cny) + 90.0);
        let cn_right = angle360(rel_ang(cnx, cny, osx, osy) + 90.0);
        let e0 = CpaEngine::new(cnx, cny, cn_right, cnv, osx, osy);
        AofR14 {
            engine,
            tol,
            collision,
            all_clear,
            os_port_of_cn: engine.os_port_of_cn(),
            on_contact: osx == cnx && osy == cny,
            initial_bng_rate: e0.bearing_rate(os_right, cnv),
            vars,
        }
    }

    #[inline(always)]
    fn metric3<Q: CpaQuery>(&self, q: &Q, h: HeadingIx, spd: f64) -> f64 {
        if self.initial_bng_rate >= 0.0 {
            return 0.0;
        }
        let b = q.bearing_rate(h, spd);
        if b >= 0.0 {
            return 0.0;
        }
        if b <= self.initial_bng_rate {
            return 100.0;
        }
        100.0 * (-b / -self.initial_bng_rate)
    }
}

impl QueryAof for AofR14<'_> {
    #[inline(always)]
    fn vars(&self) -> CrsSpd {
        self.vars
    }

    #[inline(always)]
    fn eval_q<Q: CpaQuery>(&self, q: &Q, h: HeadingIx, _crs: f64, spd: f64) -> f64 {
        if self.on_contact {
            return 0.0;
        }
        if self.os_port_of_cn && q.crosses_bow(h, spd) {
            return 0.0;
        }
        if q.passes_star(h, spd) {
            return 0.0;
        }
        let d = q.eval_cpa(h, spd, self.tol);
        cpa_metric(d, self.collision, self.all_clear) + self.metric3(q, h, spd)
    }
}

/// The side an overtaking vessel wants to pass the contact on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PassingSide {
    /// Pass on the contact's port side.
    Port,
    /// Pass on the contact's starboard side.
    Starboard,
    /// Not set.
    None,
}

/// AOF_R13 (overtaking): `15 + 85 (CPA − c)/(a − c)` between the distances, and 0 for
/// candidates passing on the wrong side too closely.
#[derive(Debug, Clone, Copy)]
pub struct AofR13<'a> {
    /// Forward engine.
    pub engine: &'a CpaEngine,
    /// Time on leg (s).
    pub tol: f64,
    /// Collision distance.
    pub collision: f64,
    /// All-clear distance.
    pub all_clear: f64,
    /// Wanted passing side.
    pub side: PassingSide,
    /// Variable positions.
    pub vars: CrsSpd,
}

impl QueryAof for AofR13<'_> {
    #[inline(always)]
    fn vars(&self) -> CrsSpd {
        self.vars
    }

    #[inline(always)]
    fn eval_q<Q: CpaQuery>(&self, q: &Q, h: HeadingIx, _crs: f64, spd: f64) -> f64 {
        let d = q.eval_cpa(h, spd, self.tol);
        let (c, a) = (self.collision, self.all_clear);
        if d < c {
            return 0.0;
        }
        let mut u = if d > a {
            100.0
        } else if a - c > 0.0 {
            15.0 + 85.0 * (d - c) / (a - c)
        } else {
            // As AOF_R13::metricCPA: 0 when the distances coincide.
            0.0
        };
        if spd > 0.0 {
            match self.side {
                PassingSide::Port => {
                    if q.passes_star(h, spd) && q.passes_port_dist(h, spd) < c {
                        u = 0.0;
                    }
                }
                PassingSide::Starboard => {
                    if q.passes_port(h, spd) && q.passes_star_dist(h, spd) < c {
                        u = 0.0;
                    }
                }
                PassingSide::None => {}
            }
        }
        u
    }
}

/// AOF_R16 (give-way): maneuver restrictions for the stern or bow submode, then the CPA
/// metric.
#[derive(Debug, Clone, Copy)]
pub struct AofR16<'a> {
    /// Forward engine.
    pub engine: &'a CpaEngine,
    /// Time on leg (s).
    pub tol: f64,
    /// Collision distance.
    pub collision: f64,
    /// All-clear distance.
    pub all_clear: f64,
    /// Current ownship heading.
    pub osh: f64,
    /// Pass to the contact's stern (else to its bow).
    pub pass_to_stern: bool,
    /// `pts_port_turns_ok`.
    pub port_turns_ok: bool,
    /// Variable positions.
    pub vars: CrsSpd,
}

impl QueryAof for AofR16<'_> {
    #[inline(always)]
    fn vars(&self) -> CrsSpd {
        self.vars
    }

    #[inline(always)]
    fn eval_q<Q: CpaQuery>(&self, q: &Q, h: HeadingIx, crs: f64, spd: f64) -> f64 {
        if self.pass_to_stern {
            if q.crosses_bow(h, spd) {
                return 0.0;
            }
            if self.port_turns_ok {
                if !CpaEngine::turns_right(self.osh, crs) && !q.crosses_stern(h, spd) {
                    return 0.0;
                }
            } else if !q.crosses_stern(h, spd) || CpaEngine::turns_left(self.osh, crs) {
                return 0.0;
            }
        } else if CpaEngine::turns_right(self.osh, crs) && !q.crosses_bow(h, spd) {
            return 0.0;
        }
        cpa_metric(q.eval_cpa(h, spd, self.tol), self.collision, self.all_clear)
    }
}

/// An AOF written against [`CpaQuery`], so that it can read its engine's lazy tables (its
/// [`Aof`] implementation) or the built ones ([`Tabled`]).
pub(super) trait QueryAof {
    /// The value at course `crs` (truncated: `h`) and speed `spd`.
    fn eval_q<Q: CpaQuery>(&self, q: &Q, h: HeadingIx, crs: f64, spd: f64) -> f64;
    /// Where the course and speed are in the domain.
    fn vars(&self) -> CrsSpd;
}

/// The plain [`Aof`] of each [`QueryAof`]: its engine queried lazily at the course's
/// truncated heading.
macro_rules! aof_on_own_engine {
    ($($t:ident),*) => {$(
        impl Aof for $t<'_> {
            #[inline]
            fn eval(&self, _index: &[i32], native: &[f64]) -> f64 {
                let crs = native[self.vars.crs];
                self.eval_q(&self.engine, HeadingIx::of(crs), crs, native[self.vars.spd])
            }
        }
    )*};
}
aof_on_own_engine!(AofR14, AofR13, AofR16);

/// A [`QueryAof`] evaluated on the built tables of its engine ([`CpaEngine::tables`]): the
/// same values as the AOF itself, without checking per read whether a table is built.
///
/// With `on_grid` (an integer-degree course grid, [`CpaOnGrid::fits`]) the truncated course is
/// the course index itself (the reflector hands `native[crs] = dom.val(crs, index[crs])`).
pub(super) struct Tabled<'a, T> {
    pub(super) aof: &'a T,
    pub(super) tabs: HeadingTables<'a>,
    pub(super) on_grid: bool,
}

impl<T> Tabled<'_, T> {
    #[inline(always)]
    fn heading(&self, index: &[i32], crs: usize, native_crs: f64) -> HeadingIx {
        if self.on_grid {
            let j = index.get(crs).and_then(|&j| usize::try_from(j).ok());
            if let Some(h) = j.and_then(HeadingIx::from_index) {
                return h;
            }
        }
        HeadingIx::of(native_crs)
    }
}

impl<T: QueryAof> Aof for Tabled<'_, T> {
    #[inline]
    fn eval(&self, index: &[i32], native: &[f64]) -> f64 {
        let v = self.aof.vars();
        let crs = native[v.crs];
        self.aof.eval_q(&self.tabs, self.heading(index, v.crs, crs), crs, native[v.spd])
    }

    /// `eval(&[i0, i1], &[n0, n1])`, inlined into the reflector's fit (the variables picked
    /// without indexing, so that the point stays in registers).
    #[inline(always)]
    fn eval2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        let v = self.aof.vars();
        let crs = pick2(v.crs, n0, n1);
        let h = match (self.on_grid, v.crs) {
            (true, 0) => HeadingIx::from_index_i32(i0),
            (true, 1) => HeadingIx::from_index_i32(i1),
            _ => None,
        };
        let h = h.unwrap_or_else(|| HeadingIx::of(crs));
        self.aof.eval_q(&self.tabs, h, crs, pick2(v.spd, n0, n1))
    }
}

/// `[a, b][k]` without building the array (out-of-range `k` panics, as the indexing).
#[inline(always)]
fn pick2(k: usize, a: f64, b: f64) -> f64 {
    match k {
        0 => a,
        1 => b,
        _ => [a, b][k],
    }
}

/// Memoizes an AOF on the integer grid of a two-variable domain (`points1` points in the
/// second variable). The reflector samples each piece's four corners and its centre; pieces
/// are disjoint, so points repeat only when smart refinement or auto peak re-fit the parts of
/// a split piece ([`Reflector::samples_may_repeat`]; [`build_memo`] uses the memo only
/// then). The values are the inner AOF's own (same function, same bits). Points outside the grid, other
/// dimensions and NaN results go straight to the inner AOF.
pub struct GridMemo<'a, A: Aof + ?Sized> {
    inner: &'a A,
    points1: usize,
    vals: &'a [Cell<f64>],
}

impl<'a, A: Aof + ?Sized> GridMemo<'a, A> {
    /// Wrap `inner`; `vals` (one cell per grid point, row-major in the first variable) must
    /// hold NaN for "not yet evaluated".
    pub fn new(inner: &'a A, points1: usize, vals: &'a [Cell<f64>]) -> Self {
        GridMemo { inner, points1, vals }
    }

    #[inline]
    fn slot(&self, index: &[i32]) -> Option<&Cell<f64>> {
        if index.len() != 2 || index[0] < 0 || index[1] < 0 || index[1] as usize >= self.points1 {
            return None;
        }
        self.vals.get(index[0] as usize * self.points1 + index[1] as usize)
    }
}

impl<A: Aof + ?Sized> Aof for GridMemo<'_, A> {
    #[inline]
    fn eval(&self, index: &[i32], native: &[f64]) -> f64 {
        let Some(c) = self.slot(index) else { return self.inner.eval(index, native) };
        let v = c.get();
        if !v.is_nan() {
            return v;
        }
        let v = self.inner.eval(index, native);
        c.set(v);
        v
    }
    fn eval_box(&self, index: &[i32], native: &[f64]) -> f64 {
        self.inner.eval_box(index, native)
    }
    #[inline]
    fn eval2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        let idx = [i0, i1];
        let Some(c) = self.slot(&idx) else { return self.inner.eval2(i0, i1, n0, n1) };
        let v = c.get();
        if !v.is_nan() {
            return v;
        }
        let v = self.inner.eval2(i0, i1, n0, n1);
        c.set(v);
        v
    }
    #[inline]
    fn eval_box2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        self.inner.eval_box2(i0, i1, n0, n1)
    }
    fn known_max(&self) -> Option<f64> {
        self.inner.known_max()
    }
    fn known_min(&self) -> Option<f64> {
        self.inner.known_min()
    }
}

/// Build `aof`'s function (normalized), through a [`GridMemo`] over `cells` grid points only
/// if the reflector may sample a point twice (smart refinement, auto peak): the uniform,
/// plateau and refinement stages fit disjoint pieces once each, so a memo would never hit.
///
/// Without the memo, an AOF on a (course, speed) domain is built through its
/// [`CourseSpeed`] form (the same values, with the variable order fixed at compile time).
pub(super) fn build_memo<A: CourseSpeed>(
    refl: &Reflector,
    aof: &A,
    points1: usize,
    cells: usize,
    memo: &mut Vec<Cell<f64>>,
) -> Result<IvPFunction, BuildError> {
    if cells == 0 || !refl.samples_may_repeat() {
        if let Some(fixed) = aof.course_speed() {
            return refl.build(&fixed, true);
        }
        return refl.build(aof, true);
    }
    memo.clear();
    memo.resize(cells, Cell::new(f64::NAN));
    refl.build(&GridMemo::new(aof, points1, memo), true)
}

/// An AOF that has a form specialised to a two-variable domain whose variable 0 is the
/// course and variable 1 the speed (the helm's `course x speed`): the same values, bit for
/// bit, with the variables picked at compile time instead of per sample.
pub(super) trait CourseSpeed: Aof {
    /// The specialised form.
    type Fixed<'b>: Aof
    where
        Self: 'b;
    /// The specialised form, if this AOF's variables are (course, speed) in that order.
    fn course_speed(&self) -> Option<Self::Fixed<'_>>;
}

impl CourseSpeed for AofCpa<'_> {
    type Fixed<'b>
        = &'b Self
    where
        Self: 'b;
    fn course_speed(&self) -> Option<&Self> {
        None
    }
}

/// True if `vars` are (course, speed) = (0, 1).
fn is_course_speed(vars: CrsSpd) -> bool {
    vars.crs == 0 && vars.spd == 1
}

/// [`CpaOnGrid`] with course = variable 0, speed = variable 1 ([`CourseSpeed`]).
pub(super) struct CsGrid<'b, 'a>(&'b CpaOnGrid<'a>);

impl CourseSpeed for CpaOnGrid<'_> {
    type Fixed<'b>
        = CsGrid<'b, 'b>
    where
        Self: 'b;
    fn course_speed(&self) -> Option<CsGrid<'_, '_>> {
        is_course_speed(self.aof.vars).then_some(CsGrid(self))
    }
}

impl Aof for CsGrid<'_, '_> {
    #[inline]
    fn eval(&self, index: &[i32], native: &[f64]) -> f64 {
        self.0.eval(index, native)
    }
    fn eval_box(&self, index: &[i32], native: &[f64]) -> f64 {
        self.0.eval_box(index, native)
    }
    /// [`CpaOnGrid::eval2`] with `vars.crs == 0`, `vars.spd == 1`.
    #[inline(always)]
    fn eval2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        let g = self.0;
        match usize::try_from(i0).ok().and_then(|j| g.table.get(j)) {
            Some(t) => g.value(t, n1),
            None => g.aof.eval(&[i0, i1], &[n0, n1]),
        }
    }
    #[inline(always)]
    fn eval_box2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        self.0.eval_box2(i0, i1, n0, n1)
    }
    fn known_max(&self) -> Option<f64> {
        self.0.known_max()
    }
    fn known_min(&self) -> Option<f64> {
        self.0.known_min()
    }
}

/// [`Tabled`] with course = variable 0, speed = variable 1 ([`CourseSpeed`]).
pub(super) struct CsTabled<'b, 'a, T>(&'b Tabled<'a, T>);

impl<T: QueryAof> CourseSpeed for Tabled<'_, T> {
    type Fixed<'b>
        = CsTabled<'b, 'b, T>
    where
        Self: 'b;
    fn course_speed(&self) -> Option<CsTabled<'_, '_, T>> {
        is_course_speed(self.aof.vars()).then_some(CsTabled(self))
    }
}

impl<T: QueryAof> Aof for CsTabled<'_, '_, T> {
    #[inline]
    fn eval(&self, index: &[i32], native: &[f64]) -> f64 {
        self.0.eval(index, native)
    }
    fn eval_box(&self, index: &[i32], native: &[f64]) -> f64 {
        self.0.eval_box(index, native)
    }
    /// [`Tabled::eval2`] with `vars.crs == 0`, `vars.spd == 1`.
    #[inline(always)]
    fn eval2(&self, i0: i32, _i1: i32, n0: f64, n1: f64) -> f64 {
        let t = self.0;
        let h = if t.on_grid { HeadingIx::from_index_i32(i0) } else { None };
        let h = h.unwrap_or_else(|| HeadingIx::of(n0));
        t.aof.eval_q(&t.tabs, h, n0, n1)
    }
    #[inline(always)]
    fn eval_box2(&self, i0: i32, i1: i32, n0: f64, n1: f64) -> f64 {
        self.0.eval_box2(i0, i1, n0, n1)
    }
    fn known_max(&self) -> Option<f64> {
        self.0.known_max()
    }
    fn known_min(&self) -> Option<f64> {
        self.0.known_min()
    }
}
