//! Behavior validation for `mmocic check` (the `mission_files::check::BehaviorRegistry`
//! extension point), backed by the helm's [`Registry`].
//!
//! Every check builds the real behavior around a fresh [`BehaviorCore`] (type name and a
//! decision domain) and applies parameters exactly as the helm does when it builds its
//! behavior set, so `check` accepts what the helm accepts and refuses what it refuses:
//! * [`check_param`](BehaviorRegistry::check_param): one behavior-specific parameter on a fresh
//!   behavior: unknown names and values the behavior refuses.
//! * [`check_behavior`](BehaviorRegistry::check_behavior): the whole block in file order,
//!   reporting only what the one-parameter check cannot see (a value refused because of an
//!   earlier parameter), then the behavior's veto of the combination (`check_config`).
//!
//! Common parameters (helm.md §7) are validated by `mission-files` itself and not reported
//! again here. Hooks that read files or the info buffer (`on_set_param_complete`, e.g. the
//! network file of BHV_Neural_Network) are not run: their problems are runtime warnings in
//! the original too.

use ivp_functions::IvPDomain;
use mission_files::bhv::{is_common_name, BehaviorSpec, Param};
use mission_files::check::BehaviorRegistry;
use mission_files::Diagnostic;

use crate::behavior::apply_param;
use crate::behavior::{Behavior, BehaviorCore, ParamError};
use crate::registry::Registry;

/// The helm's behavior types as a `mission_files` check registry.
#[derive(Debug, Clone)]
pub struct CheckRegistry {
    registry: Registry,
    domain: IvPDomain,
}

/// The helm domain the checks assume when no pHelmIvP block names one: the mission's
/// `course:0:359:360, speed:0:3:31`.
pub fn default_domain() -> IvPDomain {
    let mut d = IvPDomain::new();
    // Constant, valid arguments: these cannot fail; an empty domain would only make
    // behaviors that need course/speed report it.
    let _ = d.add_var("course", 0.0, 359.0, 360);
    let _ = d.add_var("speed", 0.0, 3.0, 31);
    d
}

impl CheckRegistry {
    /// Checks against `registry` with behaviors built over `domain` (the helm domain).
    pub fn new(registry: Registry, domain: IvPDomain) -> Self {
        CheckRegistry { registry, domain }
    }

    /// Every standard behavior ([`crate::bhv::register_standard`]) over [`default_domain`].
    pub fn standard() -> Self {
        Self::new(crate::bhv::standard_registry(), default_domain())
    }

    /// The same registry over another helm domain (e.g. a pHelmIvP block's `domain`).
    pub fn with_domain(&self, domain: IvPDomain) -> Self {
        Self::new(self.registry.clone(), domain)
    }

    /// The registry.
    pub fn registry(&self) -> &Registry {
        &self.registry
    }

    fn fresh(&self, kind: &str) -> Option<Box<dyn Behavior>> {
        self.registry.create(kind, BehaviorCore::new(kind, self.domain.clone()))
    }

    /// The one-parameter check's verdict (`None` = accepted).
    fn isolated(&self, kind: &str, p: &Param) -> Option<String> {
        let mut bhv = self.fresh(kind)?;
        match apply_param(bhv.as_mut(), &p.name, &p.value, true) {
            Ok(true) => None,
            Ok(false) | Err(ParamError::Unknown(_)) => {
                Some(format!("unknown parameter for behavior type {kind}"))
            }
            Err(ParamError::BadValue { value, reason, .. }) => {
                Some(format!("bad value '{value}': {reason}"))
            }
        }
    }
}

impl BehaviorRegistry for CheckRegistry {
    fn knows_kind(&self, kind: &str) -> bool {
        self.registry.contains(kind)
    }

    fn check_param(&self, kind: &str, param: &Param) -> Result<(), String> {
        match self.isolated(kind, param) {
            None => Ok(()),
            Some(m) => Err(m),
        }
    }

    fn check_behavior(&self, spec: &BehaviorSpec) -> Vec<Diagnostic> {
        let Some(mut bhv) = self.fresh(&spec.kind) else {
            // Unknown kinds are reported by mission-files.
            return Vec::new();
        };
        let mut out = Vec::new();
        let mut refused = false;
        for p in &spec.params {
            if p.name == "templating" || p.name == "max_spawnings" {
                continue;
            }
            let res = if p.name == "name" || p.name == "descriptor" {
                bhv.core_mut().set_name(&p.value).map(|_| true)
            } else {
                apply_param(bhv.as_mut(), &p.name, &p.value, true)
            };
            let failed = !matches!(res, Ok(true));
            refused |= failed;
            if !failed || is_common_name(&p.name) || self.isolated(&spec.kind, p).is_some() {
                // Accepted, a common parameter (mission-files reports those), or already
                // reported by the one-parameter check.
                continue;
            }
            let why = match res {
                Err(ParamError::BadValue { value, reason, .. }) => {
                    format!("bad value '{value}' after the earlier parameters: {reason}")
                }
                _ => format!("not accepted after the earlier parameters by {}", spec.kind),
            };
            out.push(Diagnostic::error(p.location.clone(), format!("{}: {why}", p.raw_name)));
        }
        if !refused {
            if let Err(reason) = bhv.check_config() {
                out.push(Diagnostic::error(
                    spec.location.clone(),
                    format!("behavior {} ({}): {reason}", bhv.core().name(), spec.kind),
                ));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mission_files::bhv::BhvFile;
    use std::path::Path;

    fn spec(text: &str) -> BehaviorSpec {
        match BhvFile::parse(text, Path::new("t.bhv")) {
            Ok(f) => f.behaviors[0].clone(),
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn params_are_checked_by_the_behaviors() {
        let reg = CheckRegistry::standard();
        assert!(reg.knows_kind("BHV_Neural_Network"));
        assert!(!reg.knows_kind("BHV_NoSuchThing"));
        let s = spec(
            "Behavior = BHV_MaxReading\n{\n name = m\n speed = fast\n colour = red\n pwt = 10\n}\n",
        );
        let specific: Vec<&Param> = s.specific_params().collect();
        assert_eq!(specific.len(), 2);
        let e = reg.check_param(&s.kind, specific[0]).expect_err("bad speed");
        assert!(e.starts_with("bad value 'fast'"), "{e}");
        let e = reg.check_param(&s.kind, specific[1]).expect_err("unknown");
        assert_eq!(e, "unknown parameter for behavior type BHV_MaxReading");
        // Nothing more to report for the whole block (no duplicates of the above).
        assert!(reg.check_behavior(&s).is_empty());
    }

    #[test]
    fn the_combination_veto_is_reported_at_the_block() {
        let mut d = IvPDomain::new();
        d.add_var("depth", 0.0, 10.0, 11).expect("depth");
        let reg = CheckRegistry::standard().with_domain(d);
        let s = spec("Behavior = BHV_FollowCOM\n{\n name = f\n speed = 1\n}\n");
        let ds = reg.check_behavior(&s);
        assert_eq!(ds.len(), 1, "{ds:?}");
        assert_eq!(ds[0].location.line, 1);
        assert!(ds[0].message.contains("course and speed"), "{}", ds[0].message);
    }
}
