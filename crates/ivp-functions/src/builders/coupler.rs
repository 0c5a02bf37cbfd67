//! OF_Coupler: join two functions over disjoint variables into one (ivp.md §6.7).

use super::BuildError;
use crate::function::IvPFunction;
use crate::pbox::{IvPBox, MAX_DIM};
use crate::pdmap::PdMap;

const B: &str = "OF_Coupler";

/// Options of [`couple_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplerOptions {
    /// Normalize the coupled function to `[0, range]` (MOOS-IvP default: yes, 100).
    pub normalize: bool,
    /// Upper end of the final normalization.
    pub range: f64,
}

impl Default for CouplerOptions {
    fn default() -> Self {
        CouplerOptions { normalize: true, range: 100.0 }
    }
}

/// MOOS-IvP `OF_Coupler::couple(f1, f2, w1, w2)` with the default final normalization to
/// `[0, 100]`.
///
/// `f1` is normalized to `[0, w1]` and `f2` to `[0, w2]`; the result's domain is `f1`'s
/// variables followed by `f2`'s, and its pieces are every intersection `p_i ∩ q_j` with `i`
/// outer and `j` inner (weights added). The result has pwt 10 and the default gel box.
///
/// ```
/// use ivp_functions::builders::{couple, ZaicPeak};
/// use ivp_functions::domain::IvPDomain;
/// let dom = IvPDomain::new()
///     .with_var("course", 0.0, 359.0, 360).unwrap()
///     .with_var("speed", 0.0, 3.0, 31).unwrap();
/// let mut c = ZaicPeak::new(&dom, "course").unwrap();
/// c.set_params(350.0, 10.0, 10.0, 60.0, 20.0, 100.0, 0).unwrap();
/// c.set_value_wrap(true);
/// let mut s = ZaicPeak::new(&dom, "speed").unwrap();
/// s.set_params(1.5, 0.1, 0.1, 60.0, 20.0, 100.0, 0).unwrap();
/// let f = couple(c.extract().unwrap(), s.extract().unwrap(), 50.0, 50.0).unwrap();
/// assert_eq!(f.pdmap().len(), 20);
/// ```
pub fn couple(
    f1: IvPFunction,
    f2: IvPFunction,
    w1: f64,
    w2: f64,
) -> Result<IvPFunction, BuildError> {
    couple_with(f1, f2, w1, w2, CouplerOptions::default())
}

/// [`couple`] with explicit options for the final normalization.
pub fn couple_with(
    f1: IvPFunction,
    f2: IvPFunction,
    w1: f64,
    w2: f64,
    opts: CouplerOptions,
) -> Result<IvPFunction, BuildError> {
    if !(w1.is_finite() && w1 > 0.0) {
        return Err(BuildError::invalid(B, "weight1", format!("{w1} must be > 0")));
    }
    if !(w2.is_finite() && w2 > 0.0) {
        return Err(BuildError::invalid(B, "weight2", format!("{w2} must be > 0")));
    }
    if opts.normalize && !(opts.range.is_finite() && opts.range > 0.0) {
        return Err(BuildError::invalid(B, "range", format!("{} must be > 0", opts.range)));
    }
    let mut m1 = f1.into_pdmap();
    let mut m2 = f2.into_pdmap();
    m1.normalize(0.0, w1);
    m2.normalize(0.0, w2);
    if m1.degree() != m2.degree() {
        return Err(BuildError::NoFunction {
            builder: B,
            reason: format!("degrees differ ({} vs {})", m1.degree(), m2.degree()),
        });
    }
    if m1.domain().shares_var_with(m2.domain()) {
        return Err(BuildError::NoFunction {
            builder: B,
            reason: format!("domains {} and {} share a variable", m1.domain(), m2.domain()),
        });
    }
    let domain = m1.domain().union(m2.domain());
    if domain.size() > MAX_DIM {
        return Err(BuildError::NoFunction {
            builder: B,
            reason: format!("{} dimensions (pieces support at most {MAX_DIM})", domain.size()),
        });
    }
    let degree = m1.degree();
    // Product pieces written directly: this is exactly what embedding both maps (ivp.md §3.4)
    // and intersecting every pair (i outer, j inner) yields, including the weight sums
    // (`s + 0.0`, `0.0 + s`, `b1 + b2`), without the intermediate embedded maps. The pieces
    // are valid by construction (valid pieces of the two maps, side by side), and their
    // min/max is recorded on the way (`PdMap::min_max`'s comparisons, in its order).
    let mut boxes: Vec<IvPBox> = Vec::with_capacity(m1.len() * m2.len());
    let (mut mn, mut mx) = (0.0f64, 0.0f64);
    for p in m1.boxes() {
        for q in m2.boxes() {
            let b = IvPBox::product_unchecked(p, q, degree);
            let (lo, hi) = b.val_range();
            if boxes.is_empty() {
                (mn, mx) = (lo, hi);
            } else {
                if lo < mn {
                    mn = lo;
                }
                if hi > mx {
                    mx = hi;
                }
            }
            boxes.push(b);
        }
    }
    let gel_hi = (0..domain.size()).map(|d| domain.points(d) as i32 - 1).collect();
    let mm = (!boxes.is_empty()).then_some((mn, mx));
    let mut map = PdMap::from_valid_parts(domain, boxes, gel_hi, mm);
    if opts.normalize {
        map.normalize(0.0, opts.range);
    }
    Ok(IvPFunction::new(map))
}
