//! Closest-point-of-approach engine with the exact numerics of MOOS-IvP's
//! `lib_geometry/CPAEngine` ("FAST-CPA", behaviors.md §2).
//!
//! The engine is built once from a contact pose `(cnx, cny, cnh, cnv)` and
//! the ownship position `(osx, osy)`; it precomputes every term that does not
//! depend on the candidate ownship course/speed, plus 360-entry per-degree
//! tables. Queries for a candidate `(osh, osv)` are then O(1).
//!
//! **Integer-degree truncation (exact, quirk):** as in the original, every
//! ownship-heading dependent quantity is looked up in a table indexed by
//! `floor(angle360(osh))`, so `eval_cpa(123.7, ..)` uses 123°. The contact
//! heading is never truncated. Degrees → radians inside the engine use
//! π = 3.14159265359 (the original's `MPI` / `degToRadiansX`).
//!
//! Deliberate deviations (never observable for headings in `[0, 360)`):
//! * The original indexes its tables with `(unsigned int)(osh)` without
//!   normalising in several queries (`evalROC`, `bearingRate`, `crossesBow`,
//!   `crossesStern`, `crossesBowOrStern`, `passesPortOrStar`), which is
//!   undefined behaviour for headings outside `[0, 360)`; we always reduce
//!   with `angle360` first (and map a rounded-up 360.0 to index 0).
//! * `r_ε = sqrt(R² − r_γ²)` is clamped at 0 before the square root, so a
//!   rounding-negative radicand cannot yield NaN.

use crate::geom::{angle180, angle360, rel_ang, rel_bearing};
use std::sync::OnceLock;

/// π as written in CPAEngine (`#define MPI 3.14159265359`).
/// Deliberately *not* `std::f64::consts::PI`: the truncated constant is part
/// of the observable numerics.
#[allow(clippy::approx_constant)]
const MPI: f64 = 3.14159265359;

/// Degrees → radians as CPAEngineRoot's `degToRadiansX`.
#[inline]
fn deg_to_rad_x(deg: f64) -> f64 {
    (deg / 180.0) * MPI
}

/// Global per-degree cos/sin tables of the ownship heading (`initTrigCache`).
fn trig_cache() -> &'static ([f64; 360], [f64; 360]) {
    static CACHE: OnceLock<([f64; 360], [f64; 360])> = OnceLock::new();
    CACHE.get_or_init(|| {
        let mut c = [0.0; 360];
        let mut s = [0.0; 360];
        for i in 0..360 {
            let rad = deg_to_rad_x(i as f64);
            c[i] = rad.cos();
            s[i] = rad.sin();
        }
        (c, s)
    })
}

/// Table index of an ownship heading: `floor(angle360(osh))`, in `0..360`.
#[inline]
pub fn heading_index(osh: f64) -> usize {
    let h = if (0.0..360.0).contains(&osh) { osh } else { angle360(osh) };
    // `as i32` truncates toward zero (like the C++ cast) and maps NaN to 0; `h` is in
    // [0, 360] or NaN here, so it is the same index as `as usize`, with a shorter conversion.
    let i = h as i32 as usize;
    if i >= 360 {
        // angle360 of a tiny negative number can round to exactly 360.0;
        // the original would index out of bounds. 360° ≡ 0°.
        0
    } else {
        i
    }
}

/// A truncated ownship heading: its table index `floor(angle360(osh))` in `0..360`
/// ([`heading_index`]). The `*_at` queries take one, so that an objective function asking
/// several questions about one candidate course truncates it once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeadingIx(usize);

impl HeadingIx {
    /// The index of heading `osh` (degrees).
    #[inline]
    pub fn of(osh: f64) -> HeadingIx {
        HeadingIx(heading_index(osh))
    }

    /// The truncated heading of `ix` degrees for a table index `ix < 360` (itself), else None.
    #[inline(always)]
    pub fn from_index(ix: usize) -> Option<HeadingIx> {
        (ix < 360).then_some(HeadingIx(ix))
    }

    /// [`from_index`](Self::from_index) of a signed index (None if negative).
    #[inline(always)]
    pub fn from_index_i32(ix: i32) -> Option<HeadingIx> {
        usize::try_from(ix).ok().and_then(HeadingIx::from_index)
    }

    /// The index, `0..360`.
    #[inline]
    pub fn get(self) -> usize {
        self.0
    }
}

/// Fold a difference of two angles in `[0, 360)` once into `[-180, 180]` and
/// take its absolute value (the single-step folding of the cache builders).
#[inline]
fn fold_abs(mut delta: f64) -> f64 {
    if delta > 180.0 {
        delta -= 360.0;
    } else if delta < -180.0 {
        delta += 360.0;
    }
    if delta < 0.0 {
        -delta
    } else {
        delta
    }
}

/// The CPA evaluation tables (`initK1K2Caches`, `initRateCache`).
#[derive(Clone, Debug)]
struct EvalTabs {
    k1: [f64; 360],
    k2: [f64; 360],
    vthresh: [f64; 360],
}

/// Per-heading tables of one engine.
///
/// The original builds every table eagerly in its constructor. Here a table
/// is built on its first use after [`CpaEngine::use_tables`] (or by a
/// whole-grid query); until then a query computes its one entry directly. Each entry, built or not, is
/// computed by exactly the same expression as in the original's eager caches,
/// so neither the laziness nor the direct computation is observable (an
/// engine used for a handful of queries, as in `ContactState::compute`, saves
/// the ~2,200 cosines the tables would cost).
#[derive(Clone, Debug)]
struct Caches {
    /// Set by [`CpaEngine::use_tables`].
    use_tables: OnceLock<()>,
    eval: OnceLock<Box<EvalTabs>>,
    os_cn_relbng: OnceLock<Box<[f64; 360]>>,
    os_cn_relbng_cos: OnceLock<Box<[f64; 360]>>,
    os_tn_cos: OnceLock<Box<[f64; 360]>>,
    os_gam_cos: OnceLock<Box<[f64; 360]>>,
    os_cnh_cos: OnceLock<Box<[f64; 360]>>,
}

/// Entry `i` of a folded cosine table: cos `|fold(i − theta)|`, exactly 0 at 90°.
#[inline(always)]
fn folded_cos(i: usize, theta: f64) -> f64 {
    let delta = fold_abs(i as f64 - theta);
    if delta != 90.0 {
        deg_to_rad_x(delta).cos()
    } else {
        0.0
    }
}

/// Entry `ix` of a per-heading table: the table's if built; else, once
/// [`CpaEngine::use_tables`] was called, the table is built now from `entry`;
/// else `entry(ix)` alone.
#[inline(always)]
fn lookup(
    tab: &OnceLock<Box<[f64; 360]>>,
    use_tables: &OnceLock<()>,
    ix: usize,
    entry: impl Fn(usize) -> f64,
) -> f64 {
    match tab.get() {
        Some(t) => t[ix],
        None => lookup_unbuilt(tab, use_tables, ix, &entry),
    }
}

/// [`lookup`] of a table not built yet (kept out of line so that the table
/// look-up inlines into the callers' loops).
#[inline(never)]
fn lookup_unbuilt(
    tab: &OnceLock<Box<[f64; 360]>>,
    use_tables: &OnceLock<()>,
    ix: usize,
    entry: &dyn Fn(usize) -> f64,
) -> f64 {
    if use_tables.get().is_none() {
        return entry(ix);
    }
    built(tab, entry)[ix]
}

/// Table `tab`, built from `entry` if it is not yet.
#[inline]
fn built<'a>(tab: &'a OnceLock<Box<[f64; 360]>>, entry: &dyn Fn(usize) -> f64) -> &'a [f64; 360] {
    tab.get_or_init(|| {
        let mut t = Box::new([0.0; 360]);
        for (i, v) in t.iter_mut().enumerate() {
            *v = entry(i);
        }
        t
    })
}

/// Where the heading-dependent queries read the per-heading tables from.
trait Tabs {
    fn gam(&self, ix: usize) -> f64;
    fn tn(&self, ix: usize) -> f64;
    fn cnh(&self, ix: usize) -> f64;
    fn eval(&self, ix: usize) -> (f64, f64, f64);
}

/// The engine's own tables, built on demand (see [`lookup`]).
struct Lazy<'a>(&'a CpaEngine);

impl Tabs for Lazy<'_> {
    #[inline(always)]
    fn gam(&self, ix: usize) -> f64 {
        self.0.gam_cos(ix)
    }
    #[inline(always)]
    fn tn(&self, ix: usize) -> f64 {
        self.0.tn_cos(ix)
    }
    #[inline(always)]
    fn cnh(&self, ix: usize) -> f64 {
        self.0.cnh_cos(ix)
    }
    #[inline(always)]
    fn eval(&self, ix: usize) -> (f64, f64, f64) {
        self.0.eval_terms(ix)
    }
}

/// An engine with its per-heading tables built ([`CpaEngine::tables`]): the queries read the
/// tables directly instead of checking per read whether they are built. Same entries, same
/// expressions, so the same results as the engine's own queries.
#[derive(Clone, Copy, Debug)]
pub struct HeadingTables<'a> {
    e: &'a CpaEngine,
    gam: &'a [f64; 360],
    tn: &'a [f64; 360],
    cnh: &'a [f64; 360],
    ev: &'a EvalTabs,
}

impl Tabs for HeadingTables<'_> {
    #[inline(always)]
    fn gam(&self, ix: usize) -> f64 {
        self.gam[ix]
    }
    #[inline(always)]
    fn tn(&self, ix: usize) -> f64 {
        self.tn[ix]
    }
    #[inline(always)]
    fn cnh(&self, ix: usize) -> f64 {
        self.cnh[ix]
    }
    #[inline(always)]
    fn eval(&self, ix: usize) -> (f64, f64, f64) {
        (self.ev.k1[ix], self.ev.k2[ix], self.ev.vthresh[ix])
    }
}

/// The heading-dependent CPA queries of one engine for a truncated heading, from the
/// engine's lazy tables (`&CpaEngine`) or from its built ones ([`HeadingTables`]); objective
/// functions written once against this trait read whichever they are given.
pub trait CpaQuery {
    /// The engine.
    fn engine(&self) -> &CpaEngine;
    /// [`CpaEngine::eval_cpa`].
    fn eval_cpa(&self, h: HeadingIx, osv: f64, tol: f64) -> f64;
    /// [`CpaEngine::bearing_rate`].
    fn bearing_rate(&self, h: HeadingIx, osv: f64) -> f64;
    /// [`CpaEngine::crosses_bow`].
    fn crosses_bow(&self, h: HeadingIx, osv: f64) -> bool;
    /// [`CpaEngine::crosses_stern`].
    fn crosses_stern(&self, h: HeadingIx, osv: f64) -> bool;
    /// [`CpaEngine::passes_port`].
    fn passes_port(&self, h: HeadingIx, osv: f64) -> bool;
    /// [`CpaEngine::passes_star`].
    fn passes_star(&self, h: HeadingIx, osv: f64) -> bool;
    /// [`CpaEngine::passes_port_dist`].
    fn passes_port_dist(&self, h: HeadingIx, osv: f64) -> f64;
    /// [`CpaEngine::passes_star_dist`].
    fn passes_star_dist(&self, h: HeadingIx, osv: f64) -> f64;
}

impl CpaQuery for &CpaEngine {
    #[inline(always)]
    fn engine(&self) -> &CpaEngine {
        self
    }
    #[inline(always)]
    fn eval_cpa(&self, h: HeadingIx, osv: f64, tol: f64) -> f64 {
        self.eval_cpa_h(h, osv, tol)
    }
    #[inline(always)]
    fn bearing_rate(&self, h: HeadingIx, osv: f64) -> f64 {
        self.bearing_rate_at(h, osv)
    }
    #[inline(always)]
    fn crosses_bow(&self, h: HeadingIx, osv: f64) -> bool {
        self.crosses_bow_at(h, osv)
    }
    #[inline(always)]
    fn crosses_stern(&self, h: HeadingIx, osv: f64) -> bool {
        self.crosses_stern_at(h, osv)
    }
    #[inline(always)]
    fn passes_port(&self, h: HeadingIx, osv: f64) -> bool {
        self.passes_port_at(h, osv)
    }
    #[inline(always)]
    fn passes_star(&self, h: HeadingIx, osv: f64) -> bool {
        self.passes_star_at(h, osv)
    }
    #[inline(always)]
    fn passes_port_dist(&self, h: HeadingIx, osv: f64) -> f64 {
        self.passes_port_dist_at(h, osv)
    }
    #[inline(always)]
    fn passes_star_dist(&self, h: HeadingIx, osv: f64) -> f64 {
        self.passes_star_dist_at(h, osv)
    }
}

impl CpaQuery for HeadingTables<'_> {
    #[inline(always)]
    fn engine(&self) -> &CpaEngine {
        self.e
    }
    #[inline(always)]
    fn eval_cpa(&self, h: HeadingIx, osv: f64, tol: f64) -> f64 {
        self.e.eval_cpa_at_g(self, h.0, osv, tol)
    }
    #[inline(always)]
    fn bearing_rate(&self, h: HeadingIx, osv: f64) -> f64 {
        self.e.bearing_rate_at_g(self, h, osv)
    }
    #[inline(always)]
    fn crosses_bow(&self, h: HeadingIx, osv: f64) -> bool {
        self.e.crosses_bow_at_g(self, h, osv)
    }
    #[inline(always)]
    fn crosses_stern(&self, h: HeadingIx, osv: f64) -> bool {
        self.e.crosses_stern_at_g(self, h, osv)
    }
    #[inline(always)]
    fn passes_port(&self, h: HeadingIx, osv: f64) -> bool {
        self.e.passes_port_at_g(self, h, osv)
    }
    #[inline(always)]
    fn passes_star(&self, h: HeadingIx, osv: f64) -> bool {
        self.e.passes_star_at_g(self, h, osv)
    }
    #[inline(always)]
    fn passes_port_dist(&self, h: HeadingIx, osv: f64) -> f64 {
        self.e.passes_side_dist_at_g(self, h, osv, true)
    }
    #[inline(always)]
    fn passes_star_dist(&self, h: HeadingIx, osv: f64) -> f64 {
        self.e.passes_side_dist_at_g(self, h, osv, false)
    }
}

/// The heading-dependent CPA terms `(k1, k2, vthresh)` of one truncated heading
/// ([`CpaTermsTable::get`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CpaTerms((f64, f64, f64));

/// The CPA terms of every heading index, from the engine's built tables
/// ([`CpaEngine::terms_table`]).
#[derive(Debug, Clone, Copy)]
pub struct CpaTermsTable<'a>(&'a EvalTabs);

impl CpaTermsTable<'_> {
    /// The terms of heading index `ix` (`0..360`, else None).
    #[inline(always)]
    pub fn get(&self, ix: usize) -> Option<CpaTerms> {
        let k1 = *self.0.k1.get(ix)?;
        Some(CpaTerms((k1, self.0.k2[ix], self.0.vthresh[ix])))
    }
}

/// The CPA engine for one (contact, ownship position) pair.
///
/// Positions in metres (x east, y north), headings in degrees (0 = north,
/// clockwise), speeds in m/s. Negative contact speeds are clamped to 0 and
/// the contact heading is reduced with `angle360`, as in `CPAEngineRoot`.
#[derive(Clone, Debug)]
pub struct CpaEngine {
    cnx: f64,
    cny: f64,
    cnh: f64,
    cnv: f64,
    osx: f64,
    osy: f64,

    stat_k2: f64,
    stat_k1: f64,
    stat_k0: f64,
    stat_range: f64,

    rel_bng_cn_os: f64,
    abs_bng_os_cn: f64,
    theta_tn: f64,
    spd_cn_at_tangent: f64,
    tn_constant: f64,
    cos_cnh_x_cnv: f64,
    sin_cnh_x_cnv: f64,

    os_on_contact: bool,
    os_on_bowline: bool,
    os_on_sternline: bool,
    os_on_bowsternline: bool,
    os_on_beam: bool,
    os_fore_of_cn: bool,
    os_aft_of_cn: bool,
    os_port_of_cn: bool,
    os_star_of_cn: bool,
    theta_os_gam: f64,
    theta_os_eps: f64,

    range_gam: f64,
    range_eps: f64,
    cn_to_os_spd: f64,
    cn_to_os_closing: bool,
    /// The bearing the speed thresholds are measured from (contact → ownship
    /// when closing, else ownship → contact).
    vthresh_rel: f64,

    caches: Caches,
}

impl CpaEngine {
    /// Builds the engine for a contact at `(cnx, cny)` with heading `cnh`
    /// and speed `cnv`, and ownship at `(osx, osy)`.
    ///
    /// (The original constructor takes y before x: `CPAEngine(cny, cnx, cnh,
    /// cnv, osy, osx)`; here x comes first.)
    pub fn new(cnx: f64, cny: f64, cnh: f64, cnv: f64, osx: f64, osy: f64) -> Self {
        let mut e = CpaEngine {
            cnx,
            cny,
            cnh: angle360(cnh),
            cnv: if cnv < 0.0 { 0.0 } else { cnv },
            osx,
            osy,
            stat_k2: 0.0,
            stat_k1: 0.0,
            stat_k0: 0.0,
            stat_range: 0.0,
            rel_bng_cn_os: 0.0,
            abs_bng_os_cn: 0.0,
            theta_tn: 0.0,
            spd_cn_at_tangent: 0.0,
            tn_constant: 0.0,
            cos_cnh_x_cnv: 0.0,
            sin_cnh_x_cnv: 0.0,
            os_on_contact: false,
            os_on_bowline: false,
            os_on_sternline: false,
            os_on_bowsternline: false,
            os_on_beam: false,
            os_fore_of_cn: false,
            os_aft_of_cn: false,
            os_port_of_cn: false,
            os_star_of_cn: false,
            theta_os_gam: 0.0,
            theta_os_eps: 0.0,
            range_gam: 0.0,
            range_eps: 0.0,
            cn_to_os_spd: 0.0,
            cn_to_os_closing: false,
            vthresh_rel: 0.0,
            caches: Caches {
                use_tables: OnceLock::new(),
                eval: OnceLock::new(),
                os_cn_relbng: OnceLock::new(),
                os_cn_relbng_cos: OnceLock::new(),
                os_tn_cos: OnceLock::new(),
                os_gam_cos: OnceLock::new(),
                os_cnh_cos: OnceLock::new(),
            },
        };
        e.set_static();
        e.init_rate_cache();
        e.init_gamma_ranges();
        e
    }

    /// True if every CPA distance, bearing rate and pass distance the engine gives for an
    /// ownship speed and a time on leg of magnitude at most `bound` is finite, and so is
    /// every derived engine with the same positions and speed (AOF_R14's reference engine):
    /// the positions and speeds are finite and at most `bound` in magnitude, ownship is not
    /// on the contact, and the range (computed from the expanded squares, which can cancel)
    /// is finite and at least `1 / bound`, so the tangent constant is finite too. With
    /// `bound <= 1e12` no intermediate of the CPA formula can overflow: the squared distance
    /// is below about 1e50.
    pub fn well_conditioned(&self, bound: f64) -> bool {
        let inputs = [self.cnx, self.cny, self.cnh, self.cnv, self.osx, self.osy];
        let derived = [
            self.stat_k0,
            self.stat_k1,
            self.stat_k2,
            self.stat_range,
            self.tn_constant,
            self.spd_cn_at_tangent,
            self.cos_cnh_x_cnv,
            self.sin_cnh_x_cnv,
            self.cn_to_os_spd,
            self.vthresh_rel,
        ];
        bound <= 1e12
            && inputs.iter().all(|v| v.is_finite() && v.abs() <= bound)
            && derived.iter().all(|v| v.is_finite())
            && !self.os_on_contact
            && self.stat_range >= 1.0 / bound
    }

    /// From now on each per-heading table is built on its first use, so that
    /// the queries that follow are table look-ups (call before evaluating
    /// many headings; a few queries are cheaper without). Results are the
    /// same either way.
    pub fn use_tables(&self) {
        let _ = self.caches.use_tables.set(());
    }

    /// The engine with its CPA, bow-stern, tangent and contact-heading tables built (each at
    /// most once per engine), for objective functions that query every course of a domain.
    pub fn tables(&self) -> HeadingTables<'_> {
        let _ = self.caches.use_tables.set(());
        HeadingTables {
            e: self,
            gam: built(&self.caches.os_gam_cos, &|i| folded_cos(i, self.theta_os_gam)),
            tn: built(&self.caches.os_tn_cos, &|i| folded_cos(i, self.theta_tn)),
            cnh: built(&self.caches.os_cnh_cos, &|i| folded_cos(i, self.cnh)),
            ev: self.eval_tabs(),
        }
    }

    fn set_static(&mut self) {
        let (cnx, cny, cnh, cnv, osx, osy) =
            (self.cnx, self.cny, self.cnh, self.cnv, self.osx, self.osy);
        self.rel_bng_cn_os = rel_bearing(cnx, cny, cnh, osx, osy);
        self.abs_bng_os_cn = rel_ang(osx, osy, cnx, cny);
        self.theta_tn = angle360(self.abs_bng_os_cn + 90.0);

        let cn_delta = angle180(cnh - self.theta_tn).abs();
        self.spd_cn_at_tangent = 0.0;
        if cn_delta != 90.0 {
            self.spd_cn_at_tangent = deg_to_rad_x(cn_delta).cos() * cnv;
        }

        let cnh_rad = deg_to_rad_x(cnh);
        let cos_cnh = cnh_rad.cos();
        let sin_cnh = cnh_rad.sin();
        self.cos_cnh_x_cnv = -2.0 * cos_cnh * cnv;
        self.sin_cnh_x_cnv = -2.0 * sin_cnh * cnv;

        self.stat_k2 = cnv * cnv;

        let mut k1 = (-2.0) * osy * cos_cnh * cnv;
        k1 += (-2.0) * osx * sin_cnh * cnv;
        k1 += 2.0 * cny * cos_cnh * cnv;
        k1 += 2.0 * cnx * sin_cnh * cnv;
        self.stat_k1 = k1;

        let mut k0 = osy * osy;
        k0 += osx * osx;
        k0 += (-2.0) * osy * cny;
        k0 += (-2.0) * osx * cnx;
        k0 += cny * cny;
        k0 += cnx * cnx;
        self.stat_k0 = k0;
        self.stat_range = k0.sqrt();

        self.os_on_contact = osx == cnx && osy == cny;
        self.os_on_bowline = false;
        self.os_on_sternline = false;
        let ang_cn_os = rel_ang(cnx, cny, osx, osy);
        if ang_cn_os == angle360(cnh) {
            self.os_on_bowline = true;
        } else if ang_cn_os == angle360(cnh - 180.0) {
            self.os_on_sternline = true;
        }
        self.os_on_bowsternline = self.os_on_contact || self.os_on_sternline || self.os_on_bowline;

        self.tn_constant = 360.0 / (2.0 * self.stat_range * MPI);

        let rb = self.rel_bng_cn_os;
        if self.os_on_contact {
            self.os_fore_of_cn = false;
            self.os_aft_of_cn = false;
            self.os_port_of_cn = false;
            self.os_star_of_cn = false;
        } else {
            self.os_fore_of_cn = !(rb > 90.0 && rb < 270.0);
            self.os_aft_of_cn = (90.0..=270.0).contains(&rb);
            self.os_port_of_cn = rb == 0.0 || (180.0..360.0).contains(&rb);
            self.os_star_of_cn = (0.0..=180.0).contains(&rb);
        }
        self.os_on_beam = self.os_on_contact || (self.os_fore_of_cn && self.os_aft_of_cn);

        self.theta_os_gam =
            if self.os_port_of_cn { angle360(cnh + 90.0) } else { angle360(cnh - 90.0) };
        self.theta_os_eps = if self.os_fore_of_cn { angle360(cnh + 180.0) } else { cnh };
    }

    /// `(k1, k2)` of heading index `i` (`initK1K2Caches`).
    #[inline(always)]
    fn k1_k2_entry(&self, i: usize) -> (f64, f64) {
        let (cos_c, sin_c) = trig_cache();
        let cos_osh = cos_c[i];
        let sin_osh = sin_c[i];
        let mut k1 = 2.0 * cos_osh * self.osy;
        k1 += 2.0 * sin_osh * self.osx;
        k1 += (-2.0) * cos_osh * self.cny;
        k1 += (-2.0) * sin_osh * self.cnx;

        let mut k2 = cos_osh * self.cos_cnh_x_cnv;
        k2 += sin_osh * self.sin_cnh_x_cnv;
        (k1, k2)
    }

    /// Speed threshold of heading index `i` (`initRateCache`): when the
    /// contact closes, ownship headings within 90° of the contact → ownship
    /// bearing run away, and at or above the threshold speed the range never
    /// decreases; otherwise the threshold is measured from ownship → contact.
    #[inline(always)]
    fn vthresh_entry(&self, i: usize) -> f64 {
        let cos_delta = deg_to_rad_x(i as f64 - self.vthresh_rel).cos();
        if cos_delta > 0.0001 {
            if self.cn_to_os_closing {
                self.cn_to_os_spd / cos_delta
            } else {
                -self.cn_to_os_spd / cos_delta
            }
        } else {
            999.0
        }
    }

    fn init_rate_cache(&mut self) {
        let rb = rel_bearing(self.cnx, self.cny, self.cnh, self.osx, self.osy);
        if rb != 90.0 {
            self.cn_to_os_spd = self.cnv * deg_to_rad_x(rb).cos();
        }
        self.cn_to_os_closing = self.cn_to_os_spd > 0.0;
        self.vthresh_rel = if self.cn_to_os_closing {
            rel_ang(self.cnx, self.cny, self.osx, self.osy)
        } else {
            rel_ang(self.osx, self.osy, self.cnx, self.cny)
        };
    }

    /// The k1 / k2 / speed-threshold tables.
    fn eval_tabs(&self) -> &EvalTabs {
        self.caches.eval.get_or_init(|| {
            let mut t = Box::new(EvalTabs { k1: [0.0; 360], k2: [0.0; 360], vthresh: [0.0; 360] });
            for i in 0..360 {
                (t.k1[i], t.k2[i]) = self.k1_k2_entry(i);
                t.vthresh[i] = self.vthresh_entry(i);
            }
            t
        })
    }

    /// `(k1, k2, vthresh)` of heading index `ix < 360`, from the tables if built.
    #[inline(always)]
    fn eval_terms(&self, ix: usize) -> (f64, f64, f64) {
        match self.caches.eval.get() {
            Some(t) => (t.k1[ix], t.k2[ix], t.vthresh[ix]),
            None => self.eval_terms_unbuilt(ix),
        }
    }

    /// [`Self::eval_terms`] before the tables are built (out of line, see [`lookup_unbuilt`]).
    #[inline(never)]
    fn eval_terms_unbuilt(&self, ix: usize) -> (f64, f64, f64) {
        if self.caches.use_tables.get().is_some() {
            let t = self.eval_tabs();
            (t.k1[ix], t.k2[ix], t.vthresh[ix])
        } else {
            let (k1, k2) = self.k1_k2_entry(ix);
            (k1, k2, self.vthresh_entry(ix))
        }
    }

    /// Entry `i` of the relative-bearing table: relAng(os -> cn) − i, as
    /// `initOSCNRelBngCache` computes it.
    #[inline(always)]
    fn relbng_entry(&self, i: usize) -> f64 {
        let mut rb = self.abs_bng_os_cn - i as f64;
        if rb < 0.0 {
            rb += 360.0;
        } else if rb >= 360.0 {
            rb -= 360.0;
        }
        rb
    }

    /// Entry `i` of the relative-bearing cosine table (exactly 0 at 90/270).
    #[inline(always)]
    fn relbng_cos_entry(&self, i: usize) -> f64 {
        let rb =
            lookup(&self.caches.os_cn_relbng, &self.caches.use_tables, i, |i| self.relbng_entry(i));
        if rb != 90.0 && rb != 270.0 {
            deg_to_rad_x(rb).cos()
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn relbng_cos(&self, ix: usize) -> f64 {
        lookup(&self.caches.os_cn_relbng_cos, &self.caches.use_tables, ix, |i| {
            self.relbng_cos_entry(i)
        })
    }

    #[inline(always)]
    fn tn_cos(&self, ix: usize) -> f64 {
        lookup(&self.caches.os_tn_cos, &self.caches.use_tables, ix, |i| {
            folded_cos(i, self.theta_tn)
        })
    }

    #[inline(always)]
    fn gam_cos(&self, ix: usize) -> f64 {
        lookup(&self.caches.os_gam_cos, &self.caches.use_tables, ix, |i| {
            folded_cos(i, self.theta_os_gam)
        })
    }

    #[inline(always)]
    fn cnh_cos(&self, ix: usize) -> f64 {
        lookup(&self.caches.os_cnh_cos, &self.caches.use_tables, ix, |i| folded_cos(i, self.cnh))
    }

    fn init_gamma_ranges(&mut self) {
        let rb180 = fold_abs(self.rel_bng_cn_os);
        if rb180 == 0.0 || rb180 == 180.0 {
            self.range_gam = 0.0;
            self.range_eps = self.stat_range;
            return;
        }
        let theta_b = 90.0 - rb180;
        self.range_gam = self.stat_range * deg_to_rad_x(theta_b).cos();
        let r2 = self.stat_range * self.stat_range;
        let g2 = self.range_gam * self.range_gam;
        // Deviation: clamp a rounding-negative radicand (original: NaN).
        self.range_eps = (r2 - g2).max(0.0).sqrt();
    }

    // ------------------------------------------------------------------
    // Core CPA
    // ------------------------------------------------------------------

    /// CPA distance for ownship on course `osh` at speed `osv` over a leg of
    /// `tol` seconds (`evalCPA`, behaviors.md §2.1). `osh` is truncated to
    /// its integer degree.
    #[inline]
    pub fn eval_cpa(&self, osh: f64, osv: f64, tol: f64) -> f64 {
        self.eval_cpa_at(heading_index(osh), osv, tol)
    }

    /// [`Self::eval_cpa`] for a truncated heading.
    #[inline(always)]
    pub fn eval_cpa_h(&self, h: HeadingIx, osv: f64, tol: f64) -> f64 {
        self.eval_cpa_at(h.0, osv, tol)
    }

    /// [`Self::eval_cpa`] for an already-truncated heading index `0..360`
    /// (the fast path for the helm's integer course domain). An index
    /// ≥ 360 is reduced modulo 360.
    #[inline]
    pub fn eval_cpa_ix(&self, ix: usize, osv: f64, tol: f64) -> f64 {
        let ix = if ix < 360 { ix } else { ix % 360 };
        self.eval_cpa_at(ix, osv, tol)
    }

    /// CPA for a heading index known to be `< 360`.
    #[inline(always)]
    fn eval_cpa_at(&self, ix: usize, osv: f64, tol: f64) -> f64 {
        self.eval_cpa_at_g(&Lazy(self), ix, osv, tol)
    }

    #[inline(always)]
    fn eval_cpa_at_g<T: Tabs>(&self, t: &T, ix: usize, osv: f64, tol: f64) -> f64 {
        self.eval_cpa_terms(t.eval(ix), osv, tol)
    }

    /// The CPA terms of every heading index (the tables built now if they are not yet).
    pub fn terms_table(&self) -> CpaTermsTable<'_> {
        let _ = self.caches.use_tables.set(());
        CpaTermsTable(self.eval_tabs())
    }

    /// [`Self::eval_cpa_h`] from the terms of its heading ([`CpaTermsTable::get`]): the same
    /// value, bit for bit.
    #[inline(always)]
    pub fn eval_cpa_with(&self, terms: CpaTerms, osv: f64, tol: f64) -> f64 {
        self.eval_cpa_terms(terms.0, osv, tol)
    }

    #[inline(always)]
    fn eval_cpa_terms(&self, terms: (f64, f64, f64), osv: f64, tol: f64) -> f64 {
        let (c_k1, c_k2, vthresh) = terms;
        if self.cn_to_os_closing {
            if osv > self.cn_to_os_spd && osv >= vthresh {
                return self.stat_range;
            }
        } else if osv <= vthresh {
            return self.stat_range;
        }
        let k2_val = c_k2 + osv;
        let k2 = self.stat_k2 + k2_val * osv;
        if k2 < 0.0 {
            return self.stat_range;
        }
        let k1 = self.stat_k1 + c_k1 * osv;
        let mut min_t = 0.0;
        if k2 != 0.0 {
            min_t = k1 / (-2.0 * k2);
        }
        if min_t <= 0.0 {
            return self.stat_range;
        }
        if min_t >= tol {
            min_t = tol;
        }
        let d2 = min_t * ((k2 * min_t) + k1) + self.stat_k0;
        if d2 > 0.0 {
            d2.sqrt()
        } else {
            0.0
        }
    }

    /// CPA for every integer course `0..360` × every speed of `speeds`,
    /// written course-major into `out` (`out[c * speeds.len() + s]`), i.e.
    /// the helm's `course:0:359:360` × speed domain. `out` must hold
    /// `360 * speeds.len()` values; shorter buffers are filled as far as
    /// they go.
    pub fn eval_cpa_grid(&self, speeds: &[f64], tol: f64, out: &mut [f64]) {
        let ns = speeds.len();
        if ns == 0 {
            return;
        }
        self.eval_tabs();
        for (i, chunk) in out.chunks_mut(ns).take(360).enumerate() {
            for (o, &v) in chunk.iter_mut().zip(speeds) {
                *o = self.eval_cpa_at(i, v, tol);
            }
        }
    }

    /// Time (s) of the CPA for `(osh, osv)`, clamped below at 0 and **not**
    /// clamped at any time-on-leg (`evalTimeCPA`; the `tol` argument of the
    /// original is unused and therefore omitted).
    pub fn eval_time_cpa(&self, osh: f64, osv: f64) -> f64 {
        let ix = heading_index(osh);
        let (c_k1, c_k2, vthresh) = self.eval_terms(ix);
        if self.cn_to_os_closing {
            if osv >= vthresh {
                return 0.0;
            }
        } else if osv <= vthresh {
            return 0.0;
        }
        let k2_val = c_k2 + osv;
        let k2 = self.stat_k2 + k2_val * osv;
        if k2 < 0.0 {
            return 0.0;
        }
        let k1 = self.stat_k1 + c_k1 * osv;
        let mut min_t = 0.0;
        if k2 != 0.0 {
            min_t = k1 / (-2.0 * k2);
        }
        if min_t <= 0.0 {
            min_t = 0.0;
        }
        min_t
    }

    /// Range (m) after `time` seconds on `(osh, osv)` (`getARange`).
    pub fn range_at(&self, osh: f64, osv: f64, time: f64) -> f64 {
        let ix = heading_index(osh);
        let (c_k1, c_k2, _) = self.eval_terms(ix);
        let k2 = self.stat_k2 + (c_k2 + osv) * osv;
        let k1 = self.stat_k1 + c_k1 * osv;
        ((k2 * time * time) + (k1 * time) + self.stat_k0).sqrt()
    }

    // ------------------------------------------------------------------
    // Rates
    // ------------------------------------------------------------------

    /// Rate of closure (m/s, positive = closing) for `(osh, osv)` (`evalROC`).
    pub fn eval_roc(&self, osh: f64, osv: f64) -> f64 {
        let ix = heading_index(osh);
        self.relbng_cos(ix) * osv + self.cn_to_os_spd
    }

    /// Bearing rate (deg/s, positive = the bearing from ownship to the
    /// contact increases clockwise) for `(osh, osv)` (`bearingRate`).
    pub fn bearing_rate(&self, osh: f64, osv: f64) -> f64 {
        self.bearing_rate_at(HeadingIx::of(osh), osv)
    }

    /// [`Self::bearing_rate`] for a truncated heading.
    #[inline(always)]
    pub fn bearing_rate_at(&self, h: HeadingIx, osv: f64) -> f64 {
        self.bearing_rate_at_g(&Lazy(self), h, osv)
    }

    #[inline(always)]
    fn bearing_rate_at_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64) -> f64 {
        let os_spd_at_tangent = t.tn(h.0) * -osv;
        (os_spd_at_tangent + self.spd_cn_at_tangent) * self.tn_constant
    }

    /// Relative bearing of the contact from ownship on heading `osh`
    /// (truncated), `[0, 360)` (`ownshipContactRelBearing`).
    pub fn ownship_contact_rel_bearing(&self, osh: f64) -> f64 {
        lookup(&self.caches.os_cn_relbng, &self.caches.use_tables, heading_index(osh), |i| {
            self.relbng_entry(i)
        })
    }

    /// Minimum and maximum rate of closure over `heading_clicks` evenly
    /// spaced headings at `speed` (`minMaxROC`): `(max_heading, min, max)`.
    pub fn min_max_roc(&self, speed: f64, heading_clicks: f64) -> (f64, f64, f64) {
        let delta = 360.0 / heading_clicks;
        let mut max_heading = 0.0;
        let mut min_roc = 0.0;
        let mut max_roc = 0.0;
        let mut h = 0.0;
        if delta.is_nan() || delta <= 0.0 {
            // Deviation: the original loops forever for a non-positive step.
            return (0.0, 0.0, 0.0);
        }
        while h < 360.0 {
            let roc = self.eval_roc(h, speed);
            if h == 0.0 || roc > max_roc {
                max_heading = h;
                max_roc = roc;
            }
            if h == 0.0 || roc < min_roc {
                min_roc = roc;
            }
            h += delta;
        }
        (max_heading, min_roc, max_roc)
    }

    // ------------------------------------------------------------------
    // Static relations
    // ------------------------------------------------------------------

    /// Current range between ownship and contact (m).
    pub fn range(&self) -> f64 {
        self.stat_range
    }
    /// Contact x (m).
    pub fn cnx(&self) -> f64 {
        self.cnx
    }
    /// Contact y (m).
    pub fn cny(&self) -> f64 {
        self.cny
    }
    /// Contact heading (degrees, `[0, 360)`).
    pub fn cnh(&self) -> f64 {
        self.cnh
    }
    /// Contact speed (m/s, ≥ 0).
    pub fn cnv(&self) -> f64 {
        self.cnv
    }
    /// Ownship x (m).
    pub fn osx(&self) -> f64 {
        self.osx
    }
    /// Ownship y (m).
    pub fn osy(&self) -> f64 {
        self.osy
    }
    /// α = relBearing(cn, cnh, os): where ownship appears from the contact, `[0, 360)`.
    pub fn cn_os_rel_bearing(&self) -> f64 {
        self.rel_bng_cn_os
    }
    /// Absolute (compass) bearing from ownship to the contact, `[0, 360)`.
    pub fn os_cn_abs_bearing(&self) -> f64 {
        self.abs_bng_os_cn
    }
    /// Ownship is fore of the contact (α ≤ 90 or α ≥ 270; false on the contact).
    pub fn os_fore_of_cn(&self) -> bool {
        self.os_fore_of_cn
    }
    /// Ownship is aft of the contact (90 ≤ α ≤ 270; false on the contact).
    pub fn os_aft_of_cn(&self) -> bool {
        self.os_aft_of_cn
    }
    /// Ownship is port of the contact (α = 0 or 180 ≤ α < 360; false on the contact).
    pub fn os_port_of_cn(&self) -> bool {
        self.os_port_of_cn
    }
    /// Ownship is starboard of the contact (0 ≤ α ≤ 180; false on the contact).
    pub fn os_star_of_cn(&self) -> bool {
        self.os_star_of_cn
    }
    /// Ownship and contact positions coincide.
    pub fn os_on_contact(&self) -> bool {
        self.os_on_contact
    }
    /// Ownship lies exactly on the contact's bow line (ahead on its track).
    pub fn os_on_bowline(&self) -> bool {
        self.os_on_bowline
    }
    /// Ownship lies exactly on the contact's stern line.
    pub fn os_on_sternline(&self) -> bool {
        self.os_on_sternline
    }
    /// On the contact, its bow line or its stern line.
    pub fn os_on_bowsternline(&self) -> bool {
        self.os_on_bowsternline
    }
    /// On the contact's beam (both fore and aft) or on the contact.
    pub fn os_on_beam(&self) -> bool {
        self.os_on_beam
    }
    /// r_γ: distance from ownship to the contact's bow–stern line.
    pub fn range_gamma(&self) -> f64 {
        self.range_gam
    }
    /// r_ε: distance from ownship to the contact's beam line.
    pub fn range_epsilon(&self) -> f64 {
        self.range_eps
    }
    /// θγ: direction from ownship toward the contact's bow–stern line.
    pub fn theta_gamma(&self) -> f64 {
        self.theta_os_gam
    }
    /// θε: direction from ownship toward the contact's beam line.
    pub fn theta_epsilon(&self) -> f64 {
        self.theta_os_eps
    }
    /// `cnSpdToOS`: contact speed in the direction of ownship (cnv·cos α, exactly 0 at α = 90).
    pub fn cn_spd_in_os_pos(&self) -> f64 {
        self.cn_to_os_spd
    }
    /// True if the contact's velocity points toward ownship (`cn_spd_in_os_pos > 0`).
    pub fn cn_closing_os(&self) -> bool {
        self.cn_to_os_closing
    }

    // ------------------------------------------------------------------
    // Crossing / passing predicates
    // ------------------------------------------------------------------

    /// Will ownship on `(osh, osv)` cross the contact's bow–stern line?
    pub fn crosses_bow_or_stern(&self, osh: f64, osv: f64) -> bool {
        if self.os_on_bowsternline {
            return true;
        }
        if osv <= 0.0 {
            return false;
        }
        self.gam_cos(heading_index(osh)) > 0.00001
    }

    /// Will ownship on `(osh, osv)` cross ahead of the contact (`crossesBow`)?
    pub fn crosses_bow(&self, osh: f64, osv: f64) -> bool {
        self.crosses_bow_at(HeadingIx::of(osh), osv)
    }

    /// [`Self::crosses_bow`] for a truncated heading.
    #[inline(always)]
    pub fn crosses_bow_at(&self, h: HeadingIx, osv: f64) -> bool {
        self.crosses_bow_at_g(&Lazy(self), h, osv)
    }

    #[inline(always)]
    fn crosses_bow_at_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64) -> bool {
        if self.os_on_sternline {
            return true;
        }
        if osv <= 0.0 {
            return false;
        }
        if t.gam(h.0) <= 0.0 {
            return false;
        }
        let br = self.bearing_rate_at_g(t, h, osv);
        if self.os_port_of_cn {
            br >= 0.0
        } else {
            br <= 0.0
        }
    }

    /// Will ownship on `(osh, osv)` cross behind the contact (`crossesStern`)?
    pub fn crosses_stern(&self, osh: f64, osv: f64) -> bool {
        self.crosses_stern_at(HeadingIx::of(osh), osv)
    }

    /// [`Self::crosses_stern`] for a truncated heading.
    #[inline(always)]
    pub fn crosses_stern_at(&self, h: HeadingIx, osv: f64) -> bool {
        self.crosses_stern_at_g(&Lazy(self), h, osv)
    }

    #[inline(always)]
    fn crosses_stern_at_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64) -> bool {
        if self.os_on_sternline {
            return true;
        }
        if osv <= 0.0 {
            return false;
        }
        if t.gam(h.0) <= 0.0 {
            return false;
        }
        let br = self.bearing_rate_at_g(t, h, osv);
        if self.os_port_of_cn {
            br <= 0.0
        } else {
            br >= 0.0
        }
    }

    /// Distance ahead of the contact at which ownship crosses its bow–stern
    /// line, or −1 if it does not cross ahead (`crossesBowDist`).
    pub fn crosses_bow_dist(&self, osh: f64, osv: f64) -> f64 {
        if self.os_on_bowline {
            return self.stat_range;
        }
        if self.os_on_sternline || self.os_on_contact {
            return -1.0;
        }
        let ix = heading_index(osh);
        let spd_gam = self.gam_cos(ix) * osv;
        if spd_gam <= 0.0 {
            return -1.0;
        }
        let t = self.range_gam / spd_gam;
        let xcn = t * self.cnv;
        let spd_cnh = self.cnh_cos(ix) * osv;
        let xos = t * spd_cnh;
        let mut xdist = xos - xcn;
        if self.os_fore_of_cn {
            xdist += self.range_eps;
        } else {
            xdist -= self.range_eps;
        }
        if xdist < 0.0 {
            xdist = -1.0;
        }
        xdist
    }

    /// Distance behind the contact at which ownship crosses its bow–stern
    /// line, or −1 if it does not cross behind (`crossesSternDist`).
    pub fn crosses_stern_dist(&self, osh: f64, osv: f64) -> f64 {
        if self.os_on_sternline {
            return self.stat_range;
        }
        if self.os_on_bowline || self.os_on_contact {
            return -1.0;
        }
        let ix = heading_index(osh);
        let spd_gam = self.gam_cos(ix) * osv;
        if spd_gam <= 0.0 {
            return -1.0;
        }
        let t = self.range_gam / spd_gam;
        let xcn = t * self.cnv;
        let spd_cnh = self.cnh_cos(ix) * osv;
        let xos = t * spd_cnh;
        let mut xdist = xcn;
        if self.os_fore_of_cn {
            xdist -= self.range_eps;
        } else {
            xdist += self.range_eps;
        }
        xdist -= xos;
        if xdist < 0.0 {
            xdist = -1.0;
        }
        xdist
    }

    /// Ownship speed component toward the contact's beam line (v_ε).
    #[inline(always)]
    fn v_os_eps_g<T: Tabs>(&self, t: &T, ix: usize, osv: f64) -> f64 {
        let v_os_cnh = t.cnh(ix) * osv;
        if self.os_aft_of_cn {
            v_os_cnh - self.cnv
        } else {
            self.cnv - v_os_cnh
        }
    }

    /// Will ownship on `(osh, osv)` cross the contact's beam line (`passesPortOrStar`)?
    pub fn passes_port_or_star(&self, osh: f64, osv: f64) -> bool {
        self.passes_port_or_star_at(HeadingIx::of(osh), osv)
    }

    #[inline(always)]
    fn passes_port_or_star_at(&self, h: HeadingIx, osv: f64) -> bool {
        self.passes_port_or_star_at_g(&Lazy(self), h, osv)
    }

    #[inline(always)]
    fn passes_port_or_star_at_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64) -> bool {
        if self.os_on_beam {
            return true;
        }
        self.v_os_eps_g(t, h.0, osv) > 0.0
    }

    /// Will ownship pass the contact on the contact's port side (`passesPort`)?
    pub fn passes_port(&self, osh: f64, osv: f64) -> bool {
        self.passes_port_at(HeadingIx::of(osh), osv)
    }

    /// [`Self::passes_port`] for a truncated heading.
    #[inline(always)]
    pub fn passes_port_at(&self, h: HeadingIx, osv: f64) -> bool {
        self.passes_port_at_g(&Lazy(self), h, osv)
    }

    #[inline(always)]
    fn passes_port_at_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64) -> bool {
        if self.os_on_contact {
            return false;
        }
        if !self.passes_port_or_star_at_g(t, h, osv) {
            return false;
        }
        self.passing_side_is_port_g(t, h, osv)
    }

    /// The side test of `passesPort` for a candidate known to cross the beam line.
    #[inline(always)]
    fn passing_side_is_port_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64) -> bool {
        if self.os_aft_of_cn && self.os_fore_of_cn {
            return self.os_port_of_cn;
        }
        if self.os_aft_of_cn {
            return self.bearing_rate_at_g(t, h, osv) > 0.0;
        }
        self.bearing_rate_at_g(t, h, osv) < 0.0
    }

    /// Will ownship pass the contact on the contact's starboard side (`passesStar`)?
    pub fn passes_star(&self, osh: f64, osv: f64) -> bool {
        self.passes_star_at(HeadingIx::of(osh), osv)
    }

    /// [`Self::passes_star`] for a truncated heading.
    #[inline(always)]
    pub fn passes_star_at(&self, h: HeadingIx, osv: f64) -> bool {
        self.passes_star_at_g(&Lazy(self), h, osv)
    }

    #[inline(always)]
    fn passes_star_at_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64) -> bool {
        if self.os_on_contact {
            return false;
        }
        if !self.passes_port_or_star_at_g(t, h, osv) {
            return false;
        }
        // = !passes_port: its own guards were just checked.
        !self.passing_side_is_port_g(t, h, osv)
    }

    /// Shared body of `passesPortDist` / `passesStarDist`; `port` selects the side.
    fn passes_side_dist(&self, osh: f64, osv: f64, port: bool) -> f64 {
        self.passes_side_dist_at(HeadingIx::of(osh), osv, port)
    }

    /// [`Self::passes_port_dist`] for a truncated heading.
    #[inline]
    pub fn passes_port_dist_at(&self, h: HeadingIx, osv: f64) -> f64 {
        self.passes_side_dist_at(h, osv, true)
    }

    /// [`Self::passes_star_dist`] for a truncated heading.
    #[inline]
    pub fn passes_star_dist_at(&self, h: HeadingIx, osv: f64) -> f64 {
        self.passes_side_dist_at(h, osv, false)
    }

    #[inline(always)]
    fn passes_side_dist_at(&self, h: HeadingIx, osv: f64, port: bool) -> f64 {
        self.passes_side_dist_at_g(&Lazy(self), h, osv, port)
    }

    #[inline(always)]
    fn passes_side_dist_at_g<T: Tabs>(&self, t: &T, h: HeadingIx, osv: f64, port: bool) -> f64 {
        let (same_side, other_side) = if port {
            (self.os_port_of_cn, self.os_star_of_cn)
        } else {
            (self.os_star_of_cn, self.os_port_of_cn)
        };
        if self.os_on_contact {
            return -1.0;
        }
        if self.os_on_beam && other_side {
            return -1.0;
        }
        if self.os_on_beam && same_side {
            return self.stat_range;
        }
        let ix = h.0;
        let v_eps = self.v_os_eps_g(t, ix, osv);
        if v_eps <= 0.0 {
            return -1.0;
        }
        let time = self.range_eps / v_eps;
        let spd_gam = t.gam(ix) * osv;
        let gam_dist = time * spd_gam;
        let mut xdist = -1.0;
        if same_side && gam_dist <= self.range_gam {
            xdist = self.range_gam - gam_dist;
        }
        if other_side && gam_dist > self.range_gam {
            xdist = gam_dist - self.range_gam;
        }
        xdist
    }

    /// Passing distance on the contact's port side, or −1 (`passesPortDist`).
    pub fn passes_port_dist(&self, osh: f64, osv: f64) -> f64 {
        self.passes_side_dist(osh, osv, true)
    }

    /// Passing distance on the contact's starboard side, or −1 (`passesStarDist`).
    pub fn passes_star_dist(&self, osh: f64, osv: f64) -> f64 {
        self.passes_side_dist(osh, osv, false)
    }

    /// Ownship speed along the contact heading for course `osh` (truncated).
    pub fn os_speed_in_cn_heading(&self, osh: f64, osv: f64) -> f64 {
        self.cnh_cos(heading_index(osh)) * osv
    }

    /// v_γ: ownship speed toward the contact's bow–stern line.
    pub fn os_speed_gamma(&self, osh: f64, osv: f64) -> f64 {
        self.gam_cos(heading_index(osh)) * osv
    }

    /// v_ε as reported by `getOSSpeedEpsilon` (sign chosen by fore-of-contact).
    pub fn os_speed_epsilon(&self, osh: f64, osv: f64) -> f64 {
        let v = self.cnh_cos(heading_index(osh)) * osv;
        if self.os_fore_of_cn {
            self.cnv - v
        } else {
            v - self.cnv
        }
    }

    /// `turnsRight(present, heading)`: `0 < (heading − present) mod 360 < 180`.
    pub fn turns_right(present: f64, heading: f64) -> bool {
        crate::geom::turns_right(present, heading)
    }

    /// `turnsLeft(present, heading)`: `(heading − present) mod 360 > 180`.
    pub fn turns_left(present: f64, heading: f64) -> bool {
        crate::geom::turns_left(present, heading)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_example() {
        let e = CpaEngine::new(2.0, 18.0, 180.0, 1.2, 0.0, 0.0);
        assert!((e.range() - 18.110770).abs() < 1e-6);
        assert!((e.eval_cpa(0.0, 1.2, 120.0) - 2.0).abs() < 1e-9);
        assert!((e.eval_time_cpa(0.0, 1.2) - 7.5).abs() < 1e-9);
        assert!((e.eval_roc(0.0, 1.2) - 2.385321).abs() < 1e-6);
        assert!((e.bearing_rate(0.0, 1.2) - 0.838475).abs() < 1e-6);
        assert!(e.os_fore_of_cn() && e.os_star_of_cn());
        assert!((e.range_gamma() - 2.0).abs() < 1e-9);
        assert!((e.range_epsilon() - 18.0).abs() < 1e-9);
        // Truncation: 0.9 degrees behaves as 0.
        assert_eq!(e.eval_cpa(0.9, 1.2, 120.0), e.eval_cpa(0.0, 1.2, 120.0));
        assert_eq!(heading_index(-0.5), 359);
        assert_eq!(heading_index(360.0), 0);
        let speeds: Vec<f64> = (0..31).map(|i| i as f64 * 0.1).collect();
        let mut grid = vec![0.0; 360 * 31];
        e.eval_cpa_grid(&speeds, 120.0, &mut grid);
        assert_eq!(grid[90 * 31 + 10], e.eval_cpa(90.0, 1.0, 120.0));
    }
}
