//! Behavior factories by `.bhv` type name (MOOS-IvP `BFactoryStatic`).
//!
//! ```ignore
//! let mut reg = Registry::new();
//! reg.register("BHV_Waypoint", |core| Box::new(Waypoint::new(core)));
//! ```
//! The helm builds the [`BehaviorCore`] (type name, helm domain) and the factory wraps it into
//! the concrete behavior. Parameters are applied afterwards by the behavior set.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use crate::behavior::{Behavior, BehaviorCore};

/// Builds a behavior around a prepared core.
pub type BehaviorFactory = Arc<dyn Fn(BehaviorCore) -> Box<dyn Behavior> + Send + Sync>;

/// Behavior factories keyed by type name (case-sensitive, as in the .bhv file).
#[derive(Clone, Default)]
pub struct Registry {
    factories: BTreeMap<String, BehaviorFactory>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registry").field("kinds", &self.kinds()).finish()
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// Register (or replace) the factory for `kind`.
    pub fn register<F>(&mut self, kind: &str, factory: F) -> &mut Self
    where
        F: Fn(BehaviorCore) -> Box<dyn Behavior> + Send + Sync + 'static,
    {
        self.factories.insert(kind.to_string(), Arc::new(factory));
        self
    }

    /// Whether `kind` is known.
    pub fn contains(&self, kind: &str) -> bool {
        self.factories.contains_key(kind)
    }

    /// The registered type names, sorted.
    pub fn kinds(&self) -> Vec<&str> {
        self.factories.keys().map(String::as_str).collect()
    }

    /// Build a behavior of `kind` around `core`, or `None` for an unknown kind.
    pub fn create(&self, kind: &str, core: BehaviorCore) -> Option<Box<dyn Behavior>> {
        self.factories.get(kind).map(|f| f(core))
    }
}
