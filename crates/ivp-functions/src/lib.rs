//! Interval-programming (IvP) piecewise-linear objective functions, compatible with MOOS-IvP
//! (specification: `shared/spec/ivp.md`).
//!
//! # Core types and how to construct them
//!
//! * [`IvPDomain`]: ordered, uniformly discretized variables.
//!   `let mut d = IvPDomain::new(); d.add_var("course", 0.0, 359.0, 360)?;` (or the builder form
//!   `IvPDomain::new().with_var(..)?`). Accessors: `size()`, `index_of(name)`, `var_name(d)`,
//!   `low(d)`, `high(d)`, `points(d)`, `delta(d)`, `value_of(d, j)`, `discrete_index(d, v, Snap)`.
//!   Text: `to_moos_string()` / `from_moos_string()` (`course,0,359,360:speed,0,3,31`) and
//!   `add_helm_entry("speed:0:4:41")`.
//! * [`IvPBox`]: one piece. Per dimension a [`Bound`] (`lo`, `hi` index, inclusive flags), degree
//!   0 (weights `[c]`) or 1 (weights `[slope_0, .., slope_{dim-1}, intercept]`, slopes per index
//!   step). `IvPBox::linear(&[(lo, hi), ..], &slopes, intercept)?`,
//!   `IvPBox::constant(&[(lo, hi), ..], c)?`, or `IvPBox::new(bounds, degree, weights)?`.
//!   `eval(&[i32])`, `max_val()`, `min_val()`, `max_pt(&mut [i32])`, `intersect(&other)`,
//!   `embed(map, new_points)`.
//! * [`PdMap`]: domain + `Vec<IvPBox>` (array order matters) + gel box + acceleration grid.
//!   `PdMap::new(domain, boxes)?` (default gel box = whole domain), `set_gel_box(hi_per_dim)`,
//!   `eval(&[i32])` (0 unless exactly one piece covers the point), `normalize(base, range)`,
//!   `apply_weight(k)`, `apply_scalar(c)`, `min_wt()`, `max_wt()`, `embed(&domain)`.
//! * [`IvPFunction`]: `IvPFunction::new(pdmap)` with pwt 10 and empty context;
//!   `set_pwt` / `with_pwt`, `set_context`, `eval`.
//!
//! * Building ([`builders`]): the ZAIC family, the OF_Reflector (pieces fitted to an objective
//!   function, [`builders::Reflector`] with an [`builders::Aof`]) and the OF_Coupler, each with
//!   its MOOS-IvP counterpart's piece layout.
//! * Encoding ([`encoding`]): [`encode`] / [`decode`] MOOS-IvP's function string
//!   (`H,..,D,..,G,..,F,..`, byte-exact), [`packetize`] / [`unpacketize`] the helm's `BHV_IPF`
//!   packets. Decoding errors carry the byte offset.
//! * Solving ([`solver`]): `let mut p = IvPProblem::with_domain(helm_domain);` (or
//!   `with_helm_domain` for the helm's "used variables" rule, or `new()` for the union of the
//!   functions' variables), `p.add_function(f)` in behavior-name order (MOOS-IvP `addOF`:
//!   normalization above range 100, pwt weighting), then `p.solve()?` gives a [`Decision`]:
//!   `point` (indices), `values` (native), `utility` (the original's total), per-function
//!   `contributions` and winning `pieces`. The decision equals MOOS-IvP's, ties included.
//!   `solve_reference()` is a faithful emulation of the original search and
//!   `solve_brute_force()` the grid-point oracle. Reuse one `IvPProblem` per vehicle
//!   (`clear()` between ticks) so its buffers are kept.
//!
//! Pieces are stored inline (at most [`pbox::MAX_DIM`] dimensions), evaluation never
//! allocates. All fallible operations return typed errors ([`DomainError`], [`BoxError`],
//! [`PdMapError`], [`DecodeError`], [`EncodeError`], [`SolveError`]); nothing on an input path
//! panics.

// Index loops mirror the original operation order (bit-exactness); keep them explicit.
#![allow(clippy::needless_range_loop)]

pub mod builders;
pub mod domain;
pub mod encoding;
pub mod function;
pub mod pbox;
pub mod pdmap;
pub mod solver;
#[cfg(test)]
mod test_rng;

pub use domain::{
    DomainError, DomainVar, HelmDomainEntry, IvPDomain, Snap, MAX_DOMAIN_POINTS, MAX_VAR_POINTS,
};
pub use encoding::{decode, encode, packetize, unpacketize, DecodeError, EncodeError};
pub use function::{IvPFunction, DEFAULT_PWT};
pub use pbox::{Bound, BoxError, IvPBox};
pub use pdmap::{PdMap, PdMapError};
pub use solver::{BruteForce, Decision, IvPProblem, SolveError};

/// Any error of this crate's public API, for a caller that `?`s several of them: each variant
/// wraps one of the crate's typed errors unchanged (its text, and its `FILE:LINE:COL` where it
/// has one, pass through).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// See [`BoxError`](crate::pbox::BoxError).
    #[error(transparent)]
    Box(#[from] crate::pbox::BoxError),
    /// See [`PdMapError`](crate::pdmap::PdMapError).
    #[error(transparent)]
    PdMap(#[from] crate::pdmap::PdMapError),
    /// See [`SolveError`](crate::solver::SolveError).
    #[error(transparent)]
    Solve(#[from] crate::solver::SolveError),
    /// See [`EncodeError`](crate::encoding::EncodeError).
    #[error(transparent)]
    Encode(#[from] crate::encoding::EncodeError),
    /// See [`DecodeError`](crate::encoding::DecodeError).
    #[error(transparent)]
    Decode(#[from] crate::encoding::DecodeError),
    /// See [`DomainError`](crate::domain::DomainError).
    #[error(transparent)]
    Domain(#[from] crate::domain::DomainError),
    /// See [`BuildError`](crate::builders::BuildError).
    #[error(transparent)]
    Build(#[from] crate::builders::BuildError),
}

/// The crate's result type: [`Error`] unless a function names its own error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
