//! The behavior set: behaviors in `.bhv` order, templates, the mode set and the initial
//! variables (MOOS-IvP `BehaviorSet` + `Populator_BehaviorSet`, helm.md §8-§9).

use std::path::PathBuf;

use ivp_functions::IvPDomain;
use mission_files::bhv::{BehaviorSpec, BhvFile, PostValue, Templating};
use mission_files::Location;
use thiserror::Error;

use crate::behavior::{
    apply_param, Behavior, BehaviorCore, BehaviorMessage, BehaviorState, ParamError,
};
use crate::helm::modes::{ModeEntry, ModeSet};
use crate::info_buffer::{InfoBuffer, Value};
use crate::registry::Registry;
use crate::util::{split_quoted, tok_value};

/// Why a behavior set could not be built (the helm would go MALCONFIG).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BuildError {
    /// No factory is registered for the behavior type.
    #[error("{location}: unknown behavior type '{kind}'")]
    UnknownKind {
        /// The `.bhv` type name.
        kind: String,
        /// Where the `Behavior = TYPE` line is.
        location: Location,
    },
    /// A parameter was refused.
    #[error("{location}: behavior {behavior} ({kind}): {source}")]
    Param {
        /// Behavior name (or `???` if not yet named).
        behavior: String,
        /// Behavior type.
        kind: String,
        /// Where the parameter line is.
        location: Location,
        /// Why.
        source: Box<ParamError>,
    },
    /// The behavior vetoed its parameter combination.
    #[error("{location}: behavior {behavior} ({kind}): {reason}")]
    Rejected {
        /// Behavior name.
        behavior: String,
        /// Behavior type.
        kind: String,
        /// Where the behavior block starts.
        location: Location,
        /// Why.
        #[source]
        reason: crate::behavior::ConfigError,
    },
    /// Two behaviors share a name.
    #[error("{location}: duplicate behavior name '{name}'")]
    DuplicateName {
        /// The name.
        name: String,
        /// Where the second one is declared.
        location: Location,
    },
    /// A spec-level parameter (`max_spawnings`, `templating`) is malformed.
    #[error("{location}: {message}")]
    Spec {
        /// Where.
        location: Location,
        /// What.
        message: String,
    },
}

/// One `initialize` variable.
#[derive(Debug, Clone, PartialEq)]
pub struct InitVar {
    /// Variable.
    pub var: String,
    /// Value (auto-typed).
    pub value: Value,
    /// `initialize_` (deferred).
    pub deferred: bool,
}

/// A template behavior block (`templating = spawn|clone`).
#[derive(Debug, Clone)]
pub(crate) struct Template {
    pub(crate) spec: BehaviorSpec,
    pub(crate) prefix: String,
    pub(crate) update_var: String,
    pub(crate) max_spawnings: u32,
    pub(crate) spawns_made: u32,
}

/// A life event (spawn, death, abort) reported as IVPHELM_LIFE_EVENT.
#[derive(Debug, Clone, PartialEq)]
pub struct LifeEvent {
    /// Helm iteration.
    pub iteration: u64,
    /// Buffer time of the event.
    pub time: f64,
    /// Behavior name.
    pub bname: String,
    /// Behavior type.
    pub btype: String,
    /// `spawn`, `death` or `abort`.
    pub event: String,
    /// The spawn string (`helm startup` at start).
    pub seed: String,
}

impl LifeEvent {
    /// `iter=N[,time=T], bname=.., btype=.., event=..[, seed=..]` (MOOS-IvP `LifeEvent::getSpec`).
    pub fn spec(&self, time_value: f64) -> String {
        let mut s = format!("iter={}", self.iteration);
        if time_value > 0.0 {
            s.push_str(&format!(",time={:.2}", time_value));
        }
        s.push_str(&format!(", bname={}, btype={}, event={}", self.bname, self.btype, self.event));
        if !self.seed.is_empty() {
            s.push_str(&format!(", seed={}", self.seed));
        }
        s
    }
}

/// A behavior and its helm-side bookkeeping.
pub(crate) struct Entry {
    pub(crate) bhv: Box<dyn Behavior>,
    /// `""`, `idle`, `running`, `active`, `completed`, `disabled`.
    pub(crate) state: BehaviorState,
    pub(crate) state_time_entered: f64,
}

/// The helm's behaviors, templates, modes and initial variables.
pub struct BehaviorSet {
    pub(crate) entries: Vec<Entry>,
    pub(crate) templates: Vec<Template>,
    pub(crate) modes: ModeSet,
    pub(crate) inits: Vec<InitVar>,
    pub(crate) files: Vec<PathBuf>,
    pub(crate) registry: Registry,
    pub(crate) domain: IvPDomain,
    pub(crate) ownship: String,
    pub(crate) total_ever: usize,
    pub(crate) life_events: Vec<LifeEvent>,
    pub(crate) warnings: Vec<String>,
    pub(crate) helm_start_msgs: Vec<BehaviorMessage>,
    /// Spawn-only template builds, kept until the helm starts for their helm-start hook.
    /// Each with the number of live behaviors built before it (to keep the build order).
    pub(crate) start_only: Vec<(usize, Box<dyn Behavior>)>,
}

impl std::fmt::Debug for BehaviorSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BehaviorSet")
            .field("behaviors", &self.names())
            .field(
                "templates",
                &self.templates.iter().map(|t| t.prefix.clone()).collect::<Vec<_>>(),
            )
            .field("modes", &self.modes.descriptor())
            .finish()
    }
}

fn post_value(v: &PostValue) -> Value {
    match v {
        PostValue::Num(d) => Value::Num(*d),
        PostValue::Str(s) => Value::Str(s.clone()),
    }
}

impl BehaviorSet {
    /// Build the set from parsed `.bhv` files (processed in byte-wise ascending path order),
    /// the registry, the helm domain and the ownship name. Every behavior block is built and
    /// every parameter checked; the first failure is returned with its `file:line:col`.
    pub fn build(
        files: &[BhvFile],
        registry: Registry,
        domain: &IvPDomain,
        ownship: &str,
    ) -> Result<BehaviorSet, BuildError> {
        let mut order: Vec<&BhvFile> = files.iter().collect();
        order.sort_by(|a, b| {
            a.path.as_os_str().as_encoded_bytes().cmp(b.path.as_os_str().as_encoded_bytes())
        });
        let mut set = BehaviorSet {
            entries: Vec::new(),
            templates: Vec::new(),
            modes: ModeSet::new(),
            inits: Vec::new(),
            files: order.iter().map(|f| f.path.clone()).collect(),
            registry,
            domain: domain.clone(),
            ownship: ownship.to_string(),
            total_ever: 0,
            life_events: Vec::new(),
            warnings: Vec::new(),
            helm_start_msgs: Vec::new(),
            start_only: Vec::new(),
        };
        let mut names: Vec<String> = Vec::new();
        for file in order {
            for init in &file.initializes {
                set.inits.push(InitVar {
                    var: init.var.clone(),
                    value: post_value(&init.value),
                    deferred: init.deferred,
                });
            }
            for m in &file.modes {
                set.modes.push(ModeEntry::from_spec(m));
            }
            for spec in &file.behaviors {
                let templating = spec.templating();
                let bhv = set.build_from_spec(spec, "")?;
                let name = bhv.core().name().to_string();
                if matches!(templating, Templating::Spawn | Templating::Clone) {
                    let max = match spec.get("max_spawnings") {
                        Some(p) => p.value.trim().parse::<u32>().map_err(|_| BuildError::Spec {
                            location: p.location.clone(),
                            message: format!(
                                "max_spawnings must be an unsigned integer, not '{}'",
                                p.value
                            ),
                        })?,
                        None => 0,
                    };
                    set.templates.push(Template {
                        spec: spec.clone(),
                        prefix: name.clone(),
                        update_var: bhv.core().update_var().to_string(),
                        max_spawnings: max,
                        spawns_made: 0,
                    });
                }
                if templating == Templating::Spawn {
                    // Built only to validate it (and for its helm-start postings).
                    set.start_entries_template(bhv);
                    continue;
                }
                if names.contains(&name) {
                    return Err(BuildError::DuplicateName {
                        name,
                        location: spec.location.clone(),
                    });
                }
                names.push(name.clone());
                set.life_events.push(LifeEvent {
                    iteration: 0,
                    time: 0.0,
                    bname: name,
                    btype: spec.kind.clone(),
                    event: "spawn".to_string(),
                    seed: "helm startup".to_string(),
                });
                set.entries.push(Entry {
                    bhv,
                    state: BehaviorState::Unset,
                    state_time_entered: 0.0,
                });
                set.total_ever += 1;
            }
        }
        Ok(set)
    }

    // Spawn-only templates still run their helm-start hook when the helm starts; they are
    // kept aside until then.
    fn start_entries_template(&mut self, bhv: Box<dyn Behavior>) {
        let pos = self.entries.len();
        self.start_only.push((pos, bhv));
    }

    /// Build one behavior from a spec, then apply `update` (`param=value # ...`, spawning).
    pub(crate) fn build_from_spec(
        &self,
        spec: &BehaviorSpec,
        update: &str,
    ) -> Result<Box<dyn Behavior>, BuildError> {
        let mut core = BehaviorCore::new(&spec.kind, self.domain.clone());
        // Not an input path: "us" always accepts any value.
        let _ = core.set_param("us", &self.ownship);
        let Some(mut bhv) = self.registry.create(&spec.kind, core) else {
            return Err(BuildError::UnknownKind {
                kind: spec.kind.clone(),
                location: spec.location.clone(),
            });
        };
        for p in &spec.params {
            if p.name == "templating" || p.name == "max_spawnings" {
                // Spec-level parameters (handled by the behavior set).
                continue;
            }
            let res = if p.name == "name" || p.name == "descriptor" {
                bhv.core_mut().set_name(&p.value).map(|_| true)
            } else {
                apply_param(bhv.as_mut(), &p.name, &p.value, true)
            };
            match res {
                Ok(true) => {}
                Ok(false) => {
                    return Err(BuildError::Param {
                        behavior: bhv.core().name().to_string(),
                        kind: spec.kind.clone(),
                        location: p.location.clone(),
                        source: Box::new(ParamError::Unknown(p.raw_name.clone())),
                    })
                }
                Err(e) => {
                    return Err(BuildError::Param {
                        behavior: bhv.core().name().to_string(),
                        kind: spec.kind.clone(),
                        location: p.value_location.clone(),
                        source: Box::new(e),
                    })
                }
            }
        }
        if !update.is_empty() {
            for field in split_quoted(update, '#') {
                let (left, right) = crate::util::bite(&field, '=');
                let left = left.to_ascii_lowercase();
                let res = if left == "name" || left == "descriptor" {
                    bhv.core_mut().augment_name(right).map(|_| true)
                } else {
                    apply_param(bhv.as_mut(), &left, right, true)
                };
                match res {
                    Ok(true) => {}
                    Ok(false) => {
                        return Err(BuildError::Param {
                            behavior: bhv.core().name().to_string(),
                            kind: spec.kind.clone(),
                            location: spec.location.clone(),
                            source: Box::new(ParamError::Unknown(left)),
                        })
                    }
                    Err(e) => {
                        return Err(BuildError::Param {
                            behavior: bhv.core().name().to_string(),
                            kind: spec.kind.clone(),
                            location: spec.location.clone(),
                            source: Box::new(e),
                        })
                    }
                }
            }
        }
        if let Err(reason) = bhv.check_config() {
            return Err(BuildError::Rejected {
                behavior: bhv.core().name().to_string(),
                kind: spec.kind.clone(),
                location: spec.location.clone(),
                reason,
            });
        }
        Ok(bhv)
    }

    /// Behavior names in set order.
    pub fn names(&self) -> Vec<String> {
        self.entries.iter().map(|e| e.bhv.core().name().to_string()).collect()
    }

    /// The live behaviors that failed to initialize ([`Behavior::init_error`]), in set order.
    pub fn init_errors(&self) -> Vec<String> {
        self.entries.iter().filter_map(|e| e.bhv.init_error()).collect()
    }

    /// Number of live behaviors.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True without live behaviors.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The live behavior with this name.
    pub fn behavior(&self, name: &str) -> Option<&dyn Behavior> {
        self.entries.iter().find(|e| e.bhv.core().name() == name).map(|e| e.bhv.as_ref())
    }

    /// The activity state of a behavior (`""` before its first iteration).
    pub fn state_of(&self, name: &str) -> Option<BehaviorState> {
        self.entries.iter().find(|e| e.bhv.core().name() == name).map(|e| e.state)
    }

    /// The mode set.
    pub fn modes(&self) -> &ModeSet {
        &self.modes
    }

    /// The initial variables.
    pub fn initial_vars(&self) -> &[InitVar] {
        &self.inits
    }

    /// The `.bhv` files, in processing order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Every variable the behaviors, templates and modes need (for registration).
    pub fn info_vars(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for e in &self.entries {
            for v in e.bhv.core().info_vars() {
                if !out.contains(&v) {
                    out.push(v);
                }
            }
        }
        for v in self.modes.condition_vars() {
            if !out.contains(v) {
                out.push(v.clone());
            }
        }
        for t in &self.templates {
            if !t.update_var.is_empty() && !out.contains(&t.update_var) {
                out.push(t.update_var.clone());
            }
        }
        out
    }

    /// Spawn candidates of one template this iteration (helm.md §9).
    pub(crate) fn spawn_strings(info: &InfoBuffer, t: &Template) -> Vec<String> {
        if t.update_var.is_empty() {
            return Vec::new();
        }
        info.string_deltas(&t.update_var).iter().filter(|s| s.contains("name")).cloned().collect()
    }

    pub(crate) fn name_taken(&self, name: &str) -> bool {
        self.entries.iter().any(|e| e.bhv.core().name() == name)
    }

    pub(crate) fn take_start_only(&mut self) -> Vec<(usize, Box<dyn Behavior>)> {
        std::mem::take(&mut self.start_only)
    }

    pub(crate) fn tok_name(update: &str) -> String {
        tok_value(update, "name")
    }
}
