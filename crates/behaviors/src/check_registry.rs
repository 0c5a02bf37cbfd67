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
//! again here. The parameters-complete hook is run too, as the helm runs it at start, so a
//! behavior that cannot initialize (BHV_Neural_Network's network file missing or of the wrong
//! input size; relative names resolved against [`CheckRegistry::in_mission`]'s folder) is
//! reported with the behavior's own message, and a BHV_Neural_Network whose sectors differ
//! from the mission's pSectorSense ([`SensorSectors`]) is reported at the parameter.

use ivp_functions::IvPDomain;
use mission_files::bhv::{is_common_name, BehaviorSpec, Param};
use mission_files::check::{BehaviorRegistry, ParamRejection};
use mission_files::Diagnostic;

use crate::behavior::apply_param;
use crate::behavior::{Behavior, BehaviorCore, ParamError};
use crate::registry::Registry;

/// The helm's behavior types as a `mission_files` check registry.
#[derive(Debug, Clone)]
pub struct CheckRegistry {
    registry: Registry,
    domain: IvPDomain,
    sensor: Option<SensorSectors>,
}

/// The sectors the mission's pSectorSense reports (what a BHV_Neural_Network's
/// `swimmer_sectors`, `vehicle_sectors` and `sense_vehicles` must match).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSectors {
    /// `num_swimmer_sectors`.
    pub swimmer_sectors: usize,
    /// `num_vehicle_sectors`.
    pub vehicle_sectors: usize,
    /// `sense_vehicles`.
    pub sense_vehicles: bool,
    /// Where the pSectorSense block is (`FILE:LINE:COL`), for the message.
    pub block: String,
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
        CheckRegistry { registry, domain, sensor: None }
    }

    /// Every standard behavior over `domain`, for the `.bhv` files of a mission: relative
    /// network files resolve against `base_dir` (the mission file's folder) and networks are
    /// compared with the mission's pSectorSense `sensor`, if it has one.
    pub fn in_mission(
        base_dir: Option<std::path::PathBuf>,
        domain: IvPDomain,
        sensor: Option<SensorSectors>,
    ) -> Self {
        let mut reg = Registry::new();
        crate::bhv::register_standard_in(&mut reg, base_dir);
        CheckRegistry { registry: reg, domain, sensor }
    }

    /// Every standard behavior ([`crate::bhv::register_standard`]) over [`default_domain`].
    pub fn standard() -> Self {
        Self::new(crate::bhv::standard_registry(), default_domain())
    }

    /// The same registry over another helm domain (e.g. a pHelmIvP block's `domain`).
    pub fn with_domain(&self, domain: IvPDomain) -> Self {
        CheckRegistry { registry: self.registry.clone(), domain, sensor: self.sensor.clone() }
    }

    /// BHV_Neural_Network's sectors against the mission's sensor.
    fn sensor_mismatch(&self, spec: &BehaviorSpec) -> Vec<Diagnostic> {
        let Some(sensor) = &self.sensor else { return Vec::new() };
        if spec.kind != crate::bhv::nn::KIND {
            return Vec::new();
        }
        let count = |key: &str| {
            spec.get(key).and_then(|p| p.value.trim().parse::<f64>().ok().map(|v| v.trunc()))
        };
        let mut out = Vec::new();
        for (key, want) in [
            ("swimmer_sectors", sensor.swimmer_sectors),
            ("vehicle_sectors", sensor.vehicle_sectors),
        ] {
            // The behavior's default is 0 sectors.
            let have = count(key).unwrap_or(0.0);
            if have != want as f64 {
                let at = spec.get(key).map_or(spec.location.clone(), |p| p.value_location.clone());
                out.push(Diagnostic::error(
                    at,
                    format!(
                        "{key} = {have} but pSectorSense ({}) reports {want}: the network reads the sensor's sectors",
                        sensor.block
                    ),
                ));
            }
        }
        let sense = spec
            .get("sense_vehicles")
            .map(|p| mission_files::config::parse_bool(&p.value).unwrap_or(false))
            .unwrap_or(false);
        if sense != sensor.sense_vehicles {
            let at = spec
                .get("sense_vehicles")
                .map_or(spec.location.clone(), |p| p.value_location.clone());
            out.push(Diagnostic::error(
                at,
                format!(
                    "sense_vehicles = {sense} but pSectorSense ({}) has sense_vehicles = {}",
                    sensor.block, sensor.sense_vehicles
                ),
            ));
        }
        out
    }

    /// The registry.
    pub fn registry(&self) -> &Registry {
        &self.registry
    }

    fn fresh(&self, kind: &str) -> Option<Box<dyn Behavior>> {
        self.registry.create(kind, BehaviorCore::new(kind, self.domain.clone()))
    }

    /// The one-parameter check's verdict (`None` = accepted).
    fn isolated(&self, kind: &str, p: &Param) -> Option<ParamRejection> {
        let mut bhv = self.fresh(kind)?;
        match apply_param(bhv.as_mut(), &p.name, &p.value, true) {
            Ok(true) => None,
            Ok(false) | Err(ParamError::Unknown(_)) => {
                Some(ParamRejection::Unknown { kind: kind.to_string() })
            }
            Err(ParamError::BadValue { value, reason, .. }) => {
                Some(ParamRejection::BadValue { value, reason })
            }
        }
    }
}

impl BehaviorRegistry for CheckRegistry {
    fn knows_kind(&self, kind: &str) -> bool {
        self.registry.contains(kind)
    }

    fn kinds(&self) -> Vec<String> {
        self.registry.kinds().into_iter().map(str::to_string).collect()
    }

    fn check_param(&self, kind: &str, param: &Param) -> Result<(), ParamRejection> {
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
            } else if !spec.params.iter().any(|p| p.value.contains("$(")) {
                // The helm-start hook, as the helm runs it (an empty info buffer); not with a
                // macro left unexpanded (a template checked without its macros).
                let info = crate::info_buffer::InfoBuffer::new();
                let ledger = crate::contact_ledger::ContactLedger::default();
                let ctx = crate::behavior::HelmContext {
                    info: &info,
                    iteration: 0,
                    domain: &self.domain,
                    ownship: "",
                    contacts: &ledger,
                };
                bhv.on_set_param_complete(&ctx);
                if let Some(e) = bhv.init_error() {
                    out.push(Diagnostic::error(spec.location.clone(), e));
                }
            }
        }
        out.extend(self.sensor_mismatch(spec));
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
        assert!(matches!(&e, ParamRejection::BadValue { value, .. } if value == "fast"), "{e}");
        assert!(e.to_string().starts_with("bad value 'fast'"), "{e}");
        let e = reg.check_param(&s.kind, specific[1]).expect_err("unknown");
        assert_eq!(e, ParamRejection::Unknown { kind: "BHV_MaxReading".into() });
        assert_eq!(e.to_string(), "unknown parameter for behavior type BHV_MaxReading");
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
