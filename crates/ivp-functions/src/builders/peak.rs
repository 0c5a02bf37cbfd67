//! ZAIC_PEAK: one or more symmetric peaks over one variable (ivp.md §6.1).

use super::convert::function_1d;
use super::sampled::{pieces_from_samples, LinearPiece, SAMPLE_TOLERANCE};
use super::{check_samples, finite, Axis, BuildError};
use crate::domain::IvPDomain;
use crate::function::IvPFunction;

const B: &str = "ZAIC_PEAK";

/// Parameters of one ZAIC_PEAK component (native units of the variable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakComponent {
    /// Peak location.
    pub summit: f64,
    /// Half-width of the top region.
    pub peakwidth: f64,
    /// Width of each sloped flank beyond the top region.
    pub basewidth: f64,
    /// Utility drop across the top region (0 when `peakwidth` is 0).
    pub summitdelta: f64,
    /// Floor utility.
    pub minutil: f64,
    /// Utility at the summit.
    pub maxutil: f64,
}

impl Default for PeakComponent {
    /// MOOS-IvP defaults: everything 0 except `maxutil = 100`.
    fn default() -> Self {
        PeakComponent {
            summit: 0.0,
            peakwidth: 0.0,
            basewidth: 0.0,
            summitdelta: 0.0,
            minutil: 0.0,
            maxutil: 100.0,
        }
    }
}

/// Per-component constants of the evaluation (computed once instead of per point; the same
/// operands give the same bits).
struct Prepared {
    loc_summit_delta: f64,
    peak_slope: f64,
    edge: f64,
    flank_slope: f64,
}

impl Prepared {
    fn new(c: &PeakComponent) -> Self {
        let loc_summit_delta = if c.peakwidth <= 0.0 { 0.0 } else { c.summitdelta };
        let edge = c.maxutil - loc_summit_delta;
        Prepared {
            loc_summit_delta,
            peak_slope: loc_summit_delta / c.peakwidth,
            edge,
            flank_slope: (edge - c.minutil) / c.basewidth,
        }
    }
}

/// MOOS-IvP `ZAIC_PEAK`: a piecewise-linear "peak" utility over one variable, with optional
/// value wrap (headings) and several components combined by max or sum.
///
/// Setter semantics follow the original: negative widths and deltas are clamped to 0 (a warning
/// is recorded), a summit delta larger than the utility range is clipped, `minutil >= maxutil`
/// is refused **and poisons the builder** (MOOS-IvP's `m_state_ok = false`: no function can be
/// extracted afterwards). Non-finite values are refused too (deviation: MOOS-IvP accepts them).
///
/// ```
/// use ivp_functions::builders::ZaicPeak;
/// use ivp_functions::domain::IvPDomain;
/// let dom = IvPDomain::new().with_var("speed", 0.0, 3.0, 31).unwrap();
/// let mut z = ZaicPeak::new(&dom, "speed").unwrap();
/// z.set_params(1.5, 0.1, 0.1, 60.0, 20.0, 100.0, 0).unwrap();
/// let f = z.extract().unwrap();
/// assert_eq!(f.pdmap().len(), 4);
/// ```
#[derive(Debug, Clone)]
pub struct ZaicPeak {
    axis: Axis,
    comps: Vec<PeakComponent>,
    value_wrap: bool,
    summit_insist: bool,
    warnings: Vec<String>,
    poisoned: Option<String>,
}

impl ZaicPeak {
    /// A ZAIC_PEAK over variable `var` of `domain`, with one default component.
    pub fn new(domain: &IvPDomain, var: &str) -> Result<Self, BuildError> {
        let axis = Axis::lookup(B, domain, var)?;
        Ok(ZaicPeak {
            axis,
            comps: vec![PeakComponent::default()],
            value_wrap: false,
            summit_insist: true,
            warnings: Vec::new(),
            poisoned: None,
        })
    }

    /// Append a component with default parameters; returns its index (MOOS `addComponent`).
    pub fn add_component(&mut self) -> usize {
        self.comps.push(PeakComponent::default());
        self.comps.len() - 1
    }

    /// Number of components.
    pub fn component_count(&self) -> usize {
        self.comps.len()
    }

    /// The parameters of component `ix` as currently stored (after clamping).
    pub fn component(&self, ix: usize) -> Option<&PeakComponent> {
        self.comps.get(ix)
    }

    /// Warnings recorded by clamping setters (MOOS-IvP's warning string, one entry each).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    fn comp_mut(&mut self, ix: usize, setter: &str) -> Result<&mut PeakComponent, BuildError> {
        let count = self.comps.len();
        if ix >= count {
            // MOOS-IvP: "index out of range" also sets m_state_ok = false.
            self.poisoned.get_or_insert_with(|| format!("{setter}: index {ix} out of range"));
            return Err(BuildError::ComponentIndex { builder: B, index: ix, count });
        }
        Ok(&mut self.comps[ix])
    }

    fn check(&mut self, param: &str, v: f64) -> Result<f64, BuildError> {
        finite(B, param, v).inspect_err(|e| {
            self.poisoned.get_or_insert_with(|| e.to_string());
        })
    }

    /// Set the summit of component `ix` (native units, any value).
    pub fn set_summit(&mut self, v: f64, ix: usize) -> Result<(), BuildError> {
        let v = self.check("summit", v)?;
        self.comp_mut(ix, "setSummit")?.summit = v;
        Ok(())
    }

    /// Set the peak width of component `ix`; a negative value becomes 0 (with a warning).
    pub fn set_peak_width(&mut self, v: f64, ix: usize) -> Result<(), BuildError> {
        let mut v = self.check("peakwidth", v)?;
        self.comp_mut(ix, "setPeakWidth")?;
        if v < 0.0 {
            v = 0.0;
            self.warn("setPeakWidth:value less than zero");
        }
        self.comps[ix].peakwidth = v;
        Ok(())
    }

    /// Set the base width of component `ix`; a negative value becomes 0 (with a warning).
    pub fn set_base_width(&mut self, v: f64, ix: usize) -> Result<(), BuildError> {
        let mut v = self.check("basewidth", v)?;
        self.comp_mut(ix, "setBaseWidth")?;
        if v < 0.0 {
            v = 0.0;
            self.warn("setBaseWidth:value less than zero");
        }
        self.comps[ix].basewidth = v;
        Ok(())
    }

    /// Set the summit delta of component `ix`; negative becomes 0, more than
    /// `maxutil - minutil` is clipped to it (each with a warning).
    pub fn set_summit_delta(&mut self, v: f64, ix: usize) -> Result<(), BuildError> {
        let mut v = self.check("summitdelta", v)?;
        self.comp_mut(ix, "setSummitDelta")?;
        if v < 0.0 {
            v = 0.0;
            self.warn("setSummitDelta:value less than zero");
        }
        let range = self.comps[ix].maxutil - self.comps[ix].minutil;
        if v > range {
            v = range;
            self.warn("setSummitDelta:delta greater than util range");
        }
        self.comps[ix].summitdelta = v;
        Ok(())
    }

    /// Set min and max utility of component `ix`. `min >= max` is refused and poisons the
    /// builder (as MOOS-IvP). The summit delta is re-clipped to the new range.
    pub fn set_min_max_util(&mut self, min: f64, max: f64, ix: usize) -> Result<(), BuildError> {
        let min = self.check("minutil", min)?;
        let max = self.check("maxutil", max)?;
        self.comp_mut(ix, "setMinMaxUtil")?;
        if min >= max {
            let e = BuildError::invalid(
                B,
                "minutil",
                format!("minutil {min} must be below maxutil {max}"),
            );
            self.poisoned.get_or_insert_with(|| e.to_string());
            return Err(e);
        }
        let c = &mut self.comps[ix];
        c.minutil = min;
        c.maxutil = max;
        let range = max - min;
        if c.summitdelta > range {
            c.summitdelta = range;
        }
        Ok(())
    }

    /// MOOS `setParams(summit, pwidth, bwidth, delta, minutil, maxutil, index)`: applies summit,
    /// base width, peak width, min/max util, then summit delta (so the delta is clipped against
    /// the new range). Stops at the first refused value.
    #[allow(clippy::too_many_arguments)]
    pub fn set_params(
        &mut self,
        summit: f64,
        peakwidth: f64,
        basewidth: f64,
        summitdelta: f64,
        minutil: f64,
        maxutil: f64,
        ix: usize,
    ) -> Result<(), BuildError> {
        self.set_summit(summit, ix)?;
        self.set_base_width(basewidth, ix)?;
        self.set_peak_width(peakwidth, ix)?;
        self.set_min_max_util(minutil, maxutil, ix)?;
        self.set_summit_delta(summitdelta, ix)?;
        self.state_ok()
    }

    /// Treat the variable as circular (headings): the step from `high` to `low` is one delta.
    pub fn set_value_wrap(&mut self, wrap: bool) {
        self.value_wrap = wrap;
    }

    /// When every sampled value equals a component's floor, force that component's summit
    /// index to `maxutil` (default true).
    pub fn set_summit_insist(&mut self, insist: bool) {
        self.summit_insist = insist;
    }

    fn warn(&mut self, w: &str) {
        tracing::debug!(target: "ivp_functions::builders", builder = B, "{w}");
        self.warnings.push(w.to_string());
    }

    fn state_ok(&self) -> Result<(), BuildError> {
        match &self.poisoned {
            Some(cause) => Err(BuildError::StateNotOk { builder: B, cause: cause.clone() }),
            None => Ok(()),
        }
    }

    /// Utility of component `c` at index `ix` (MOOS `evalPoint(sx, ix)`), with the per-component
    /// constants of [`Prepared`] (the same divisions MOOS-IvP performs per point, hoisted).
    #[inline]
    fn eval_component(&self, c: &PeakComponent, k: &Prepared, ix: u32) -> f64 {
        let a = &self.axis;
        let dval = a.val(ix);
        let dist = if !self.value_wrap {
            if c.summit >= dval {
                c.summit - dval
            } else {
                dval - c.summit
            }
        } else {
            let to_top = a.high - c.summit;
            let to_bot = c.summit - a.low;
            let (left, right) = if c.summit > dval {
                (((dval - a.low) + to_top) + a.delta, c.summit - dval)
            } else {
                (dval - c.summit, ((a.high - dval) + to_bot) + a.delta)
            };
            if left < right {
                left
            } else {
                right
            }
        };
        let mut r = if dist <= c.peakwidth {
            if k.loc_summit_delta <= 0.0 {
                c.maxutil
            } else {
                c.maxutil - k.peak_slope * dist
            }
        } else if dist <= c.peakwidth + c.basewidth {
            k.edge - k.flank_slope * (dist - c.peakwidth)
        } else {
            c.minutil
        };
        if r > c.maxutil {
            r = c.maxutil;
        }
        r
    }

    /// The utility at every index after combining components (max if `maxval`, else sum) and
    /// applying summit insist: the samples the pieces are built from.
    pub fn sample_values(&self, maxval: bool) -> Vec<f64> {
        let n = self.axis.points;
        let mut v = Vec::with_capacity(n as usize);
        let prep: Vec<Prepared> = self.comps.iter().map(Prepared::new).collect();
        if self.comps.len() == 1 {
            let (c, k) = (&self.comps[0], &prep[0]);
            for ix in 0..n {
                let d = self.eval_component(c, k, ix);
                // One component: its value is both the maximum and the sum (0.0 + d == d
                // except for the sign of a zero, which the sum keeps as MOOS-IvP does).
                v.push(if maxval { d } else { 0.0 + d });
            }
        } else {
            for ix in 0..n {
                let mut maximum = 0.0;
                let mut total = 0.0;
                for (sx, (c, k)) in self.comps.iter().zip(&prep).enumerate() {
                    let d = self.eval_component(c, k, ix);
                    if sx == 0 || d > maximum {
                        maximum = d;
                    }
                    total += d;
                }
                v.push(if maxval { maximum } else { total });
            }
        }
        if self.summit_insist {
            for c in &self.comps {
                self.insist_summit(c, &mut v);
            }
        }
        v
    }

    fn insist_summit(&self, c: &PeakComponent, v: &mut [f64]) {
        if v.iter().any(|&x| x != c.minutil) {
            return;
        }
        let a = &self.axis;
        if v.is_empty() {
            return;
        }
        if c.summit < a.low {
            v[0] = c.maxutil;
            return;
        }
        if c.summit > a.high {
            let last = v.len() - 1;
            v[last] = c.maxutil;
            return;
        }
        let mut min_delta = 0.0;
        let mut min_ix = 0usize;
        for i in 0..a.points {
            let delta = (a.val(i) - c.summit).abs();
            if i == 0 || delta < min_delta {
                min_delta = delta;
                min_ix = i as usize;
            }
        }
        v[min_ix] = c.maxutil;
    }

    /// The pieces (ivp.md §5) of the function `extract_with(maxval)` would produce.
    pub fn pieces(&self, maxval: bool) -> Result<Vec<LinearPiece>, BuildError> {
        self.state_ok()?;
        check_samples(B, &self.axis)?;
        Ok(pieces_from_samples(&self.sample_values(maxval), SAMPLE_TOLERANCE))
    }

    /// MOOS `extractIvPFunction()`: components combined by maximum.
    pub fn extract(&self) -> Result<IvPFunction, BuildError> {
        self.extract_with(true)
    }

    /// MOOS `extractIvPFunction(maxval)`: components combined by maximum (`true`) or summed
    /// (`false`, as BHV_Waypoint does for its course function).
    pub fn extract_with(&self, maxval: bool) -> Result<IvPFunction, BuildError> {
        let pieces = self.pieces(maxval)?;
        function_1d(B, &self.axis, &pieces)
    }
}
