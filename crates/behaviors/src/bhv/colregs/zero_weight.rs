//! Weight 0: the function of an AvdColregsV22 whose priority weight is 0 or less.
//!
//! MOOS-IvP builds it anyway and the helm drops it (`BehaviorSet::produceOF`: first the NaN
//! check, which posts `NaN detected in IvP Function`, then `pwt <= 0` deletes the function, so
//! no BHV_IPF, no `pwt`/`pcs` status, state `running`). The behavior itself keeps
//! `relevance × pwt` as its actual weight (posted in `COLREGS_AVOID_PWT`). So the build is
//! observable only through its failures: an error or warning posted by a failed build (bad
//! reflector or plateau parameters, a non-finite AOF value) and the NaN check. The build is
//! skipped here exactly when none of them can happen:
//!
//! * the mode is a reflector mode (the stand-on ZAIC path is cheap and always built);
//! * the reflector's parameters (with this iteration's plateaus, set and cleared as the build
//!   does) pass every structural check of the path the build takes
//!   ([`Reflector::fails_only_on_values`]);
//! * every AOF value is finite: the AOFs are 0, 100, `cpa_metric` / R13's metric of a CPA
//!   distance between the collision and the all-clear distance (a ratio of at most 1), or
//!   R14's bearing-rate ratio `b / b0` with `b0 < b < 0` (at most 1), so they are finite when
//!   the CPA distances and bearing rates are: [`CpaEngine::well_conditioned`] with every
//!   speed of the domain, the time on leg and the distances finite and bounded;
//! * then every fitted weight is finite (the fit divides only by nonzero constants, and a
//!   slope is at most the sample range over the piece's extent) and so is the normalized
//!   function (its scale maps the value range onto [0, 100]), so the NaN check passes.
//!
//! The test `issue_12_zero_weight_skip_is_unobservable` runs COLREGs-off missions with the
//! skip on and off and compares every posting and the result, bit for bit.

use std::cell::Cell;

use super::refinery::{RefineryCpa, RefineryInput};
use super::{AvdColregsV22, AvoidMode, AvoidSubmode, CrsSpd};
use crate::cpa::CpaEngine;

/// Magnitude bound of the inputs for which the AOFs are shown finite.
const BOUND: f64 = 1e12;

thread_local! {
    static SKIP: Cell<bool> = const { Cell::new(true) };
    static SKIPPED: Cell<u64> = const { Cell::new(0) };
}

/// Turn the weight-0 skip on (the default) or off on this thread: only for the test that
/// shows the skip unobservable by running the same mission both ways.
pub fn set_zero_weight_skip(on: bool) {
    SKIP.with(|s| s.set(on));
}

/// The number of builds skipped at weight 0 on this thread so far (diagnostics, tests).
pub fn zero_weight_skips() -> u64 {
    SKIPPED.with(Cell::get)
}

fn bounded(v: f64) -> bool {
    v.is_finite() && v.abs() <= BOUND
}

impl AvdColregsV22 {
    /// True (and counted) if this iteration's function build may be skipped: the priority
    /// weight is 0 or less, so the helm drops the function, and the build can neither fail
    /// nor yield a non-finite function (see the module docs). Call where the build would be
    /// made, after the velocity filter.
    pub(super) fn skip_zero_weight_build(&mut self) -> bool {
        if self.core.pwt() > 0.0 || !SKIP.with(Cell::get) {
            return false;
        }
        let Some(engine) = self.base.engine.take() else { return false };
        let ok = self.build_is_unobservable(&engine);
        self.base.engine = Some(engine);
        if ok {
            SKIPPED.with(|s| s.set(s.get() + 1));
        }
        ok
    }

    fn build_is_unobservable(&mut self, engine: &CpaEngine) -> bool {
        let Some(vars) = CrsSpd::of(&self.core.domain) else { return false };
        let (mode, sub) = (self.avoid_mode, self.avoid_submode);
        let cpa_like = mode.is_cpa_like();
        let rule = matches!(mode, AvoidMode::HeadOn | AvoidMode::Overtaking | AvoidMode::GiveWay);
        if !(cpa_like || rule) || (mode.is_standon() && sub != AvoidSubmode::InExtremis) {
            return false;
        }
        let dom = &self.core.domain;
        let speeds_bounded = bounded(dom.low(vars.spd)) && bounded(dom.high(vars.spd));
        let tol = self.base.time_on_leg;
        let distances = [self.collision_dist(), self.max_util_cpa_dist, self.min_util_cpa_dist];
        if !speeds_bounded
            || !bounded(tol)
            || !distances.iter().all(|&d| bounded(d))
            || !engine.well_conditioned(BOUND)
        {
            return false;
        }
        // The structural part of the build, as `build_with` makes it.
        let plateaus = if self.use_refinery && cpa_like {
            let cn = self.base.cn;
            let inp = RefineryInput {
                osx: self.base.os.x,
                osy: self.base.os.y,
                cnx: cn.x,
                cny: cn.y,
                cnh: cn.heading,
                cnv: cn.speed,
                tol,
                min_util: self.min_util_cpa_dist,
                max_util: self.max_util_cpa_dist,
            };
            RefineryCpa::new(inp, &self.core.domain, engine).map(|r| r.regions())
        } else {
            None
        };
        let Ok(refl) = self.reflector() else { return false };
        if !cpa_like {
            return refl.fails_only_on_values();
        }
        let p = refl.params_mut();
        p.clear_plateaus_and_basins();
        let mut added = true;
        for b in plateaus.iter().flatten() {
            added &= p.add_plateau(&b.lo, &b.hi).is_ok();
        }
        let ok = added && refl.fails_only_on_values();
        refl.params_mut().clear_plateaus_and_basins();
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::super::{AofCpa, AofR13, AofR14, AofR16, PassingSide};
    use super::*;
    use crate::test_rng::XorShift;
    use ivp_functions::builders::Aof;

    /// The claim the skip rests on: with a well-conditioned engine and bounded speeds, time on
    /// leg and distances, every value of every COLREGs AOF is finite, at geometries of every
    /// magnitude, near-coincident vessels and degenerate distances included.
    #[test]
    fn issue_12_aofs_are_finite_on_well_conditioned_engines() {
        let mut rng = XorShift::new(0x5eed_0012);
        let vars = CrsSpd { crs: 0, spd: 1 };
        let speeds = [0.0, 0.05, 1.0, 3.9, 250.0, 1e6, BOUND];
        let (mut checked, mut refused) = (0u32, 0u32);
        for g in 0..400i32 {
            let scale = 10f64.powi(g % 13);
            fn u(rng: &mut XorShift, s: f64) -> f64 {
                (rng.next_f64() * 2.0 - 1.0) * s
            }
            let (osx, osy) = (u(&mut rng, scale), u(&mut rng, scale));
            // Every fourth geometry puts the contact within a few ulps to a few metres.
            let near = if g % 4 == 0 { 10f64.powi(-(g % 17)) } else { scale };
            let (cnx, cny) = (osx + u(&mut rng, near), osy + u(&mut rng, near));
            let cnh = u(&mut rng, 720.0);
            let cnv = if g % 5 == 0 { 0.0 } else { u(&mut rng, 10f64.powi(g % 7)).abs() };
            let engine = CpaEngine::new(cnx, cny, cnh, cnv, osx, osy);
            if !engine.well_conditioned(BOUND) {
                refused += 1;
                continue;
            }
            checked += 1;
            fn dist(rng: &mut XorShift) -> f64 {
                match rng.next_u64() % 4 {
                    0 => 0.0,
                    1 => 10.0,
                    _ => rng.next_f64() * 10f64.powi((rng.next_u64() % 12) as i32),
                }
            }
            let (c, a, tol) = (dist(&mut rng), dist(&mut rng), dist(&mut rng));
            let osh = u(&mut rng, 360.0);
            let r14 = AofR14::new(&engine, osx, osy, tol, c, a, vars);
            let cpa = AofCpa { engine: &engine, tol, collision: c, all_clear: a, vars };
            let mut aofs: Vec<Box<dyn Aof + '_>> = vec![Box::new(r14), Box::new(cpa)];
            for side in [PassingSide::Port, PassingSide::Starboard, PassingSide::None] {
                aofs.push(Box::new(AofR13 {
                    engine: &engine,
                    tol,
                    collision: c,
                    all_clear: a,
                    side,
                    vars,
                }));
            }
            for (pass_to_stern, port_turns_ok) in
                [(true, true), (true, false), (false, true), (false, false)]
            {
                aofs.push(Box::new(AofR16 {
                    engine: &engine,
                    tol,
                    collision: c,
                    all_clear: a,
                    osh,
                    pass_to_stern,
                    port_turns_ok,
                    vars,
                }));
            }
            for (k, aof) in aofs.iter().enumerate() {
                for crs in 0..360 {
                    for &spd in &speeds {
                        let v = aof.eval(&[crs, 0], &[f64::from(crs), spd]);
                        assert!(
                            v.is_finite(),
                            "aof {k} at ({crs}, {spd}): {v} for os ({osx}, {osy}) cn ({cnx}, {cny}, {cnh}, {cnv}) c {c} a {a} tol {tol}"
                        );
                    }
                }
            }
        }
        assert!(checked > 250 && refused > 10, "checked {checked}, refused {refused}");
    }

    /// The engine refuses what it cannot vouch for.
    #[test]
    fn issue_12_ill_conditioned_engines_are_refused() {
        let on = CpaEngine::new(5.0, 5.0, 10.0, 1.0, 5.0, 5.0);
        assert!(!on.well_conditioned(BOUND), "ownship on the contact");
        let nan = CpaEngine::new(f64::NAN, 5.0, 10.0, 1.0, 0.0, 0.0);
        assert!(!nan.well_conditioned(BOUND));
        let far = CpaEngine::new(1e13, 5.0, 10.0, 1.0, 0.0, 0.0);
        assert!(!far.well_conditioned(BOUND));
        let fast = CpaEngine::new(1.0, 5.0, 10.0, f64::INFINITY, 0.0, 0.0);
        assert!(!fast.well_conditioned(BOUND));
        let ok = CpaEngine::new(10.0, 5.0, 10.0, 1.0, 0.0, 0.0);
        assert!(ok.well_conditioned(BOUND));
    }
}
