//! Hierarchical mode declarations (`set MODE = VALUE { conditions } ELSE`, helm.md §11).

use std::collections::BTreeMap;

use std::sync::Arc;

use mission_files::logic::VarLookup;

use crate::behavior::ConditionRef;
use crate::info_buffer::InfoBuffer;

/// One `set VAR = VALUE { ... } ELSE` entry.
#[derive(Debug, Clone)]
pub struct ModeEntry {
    var: String,
    value: String,
    else_value: String,
    conditions: Vec<ConditionRef>,
    /// Per condition: is it the mode-variable (prefix) condition?
    modevar: Vec<bool>,
    prefix: String,
}

impl ModeEntry {
    /// Build the runtime entry from a parsed `.bhv` mode entry (conditions already parsed
    /// without `==`, prefix condition identified by the parser).
    pub fn from_spec(spec: &mission_files::bhv::ModeEntry) -> ModeEntry {
        ModeEntry {
            var: spec.var.clone(),
            value: spec.value.clone(),
            else_value: spec.else_value.clone().unwrap_or_default(),
            conditions: spec.conditions.iter().map(|c| Arc::new(c.condition.clone())).collect(),
            modevar: spec.conditions.iter().map(|c| c.is_mode_var).collect(),
            prefix: spec.prefix.clone().unwrap_or_default(),
        }
    }

    /// The mode variable.
    pub fn var(&self) -> &str {
        &self.var
    }
    /// The value when all conditions hold.
    pub fn value(&self) -> &str {
        &self.value
    }
    /// The else value (empty if none).
    pub fn else_value(&self) -> &str {
        &self.else_value
    }
    /// The parent value (from a `VAR = X` condition), empty if none.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    fn condition_vars(&self, out: &mut Vec<String>) {
        for c in &self.conditions {
            for v in c.var_names() {
                if !out.contains(&v) {
                    out.push(v);
                }
            }
        }
    }
}

/// The mode set: entries in file order plus the private condition-value store that mirrors
/// the persistent variable values of MOOS-IvP's LogicCondition nodes.
#[derive(Debug, Clone, Default)]
pub struct ModeSet {
    entries: Vec<ModeEntry>,
    vars: Vec<String>,
    scratch: InfoBuffer,
    /// Results of the last evaluation, sorted by variable name.
    results: Vec<(String, String)>,
}

impl ModeSet {
    /// An empty mode set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append an entry (file order).
    pub fn push(&mut self, entry: ModeEntry) {
        entry.condition_vars(&mut self.vars);
        self.entries.push(entry);
    }

    /// The entries.
    pub fn entries(&self) -> &[ModeEntry] {
        &self.entries
    }

    /// True without entries.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Every variable read by a mode condition.
    pub fn condition_vars(&self) -> &[String] {
        &self.vars
    }

    /// Evaluate all entries (helm.md §11.2) and write the results into `info` (string values,
    /// in variable-name order). Returns the results.
    pub fn evaluate(&mut self, info: &mut InfoBuffer) -> &[(String, String)] {
        self.results.clear();
        if self.entries.is_empty() {
            return &self.results;
        }
        // consultFromInfoBuffer: known values replace what the conditions held; unknown
        // variables keep their previous (possibly propagated) values.
        self.scratch.set_now(info.now());
        for v in &self.vars {
            if let Some(s) = info.string(v) {
                self.scratch.set_string(v, s, 0.0);
            }
            if let Some(d) = info.double(v) {
                self.scratch.set_double(v, d, 0.0);
            }
        }
        let mut map: BTreeMap<String, String> = BTreeMap::new();
        for e in &self.entries {
            let all = e.conditions.iter().all(|c| c.eval(&self.scratch as &dyn VarLookup));
            let mut val = String::new();
            if all {
                val = e.value.clone();
            } else {
                let modevar_ok = e
                    .conditions
                    .iter()
                    .zip(&e.modevar)
                    .filter(|(_, m)| **m)
                    .all(|(c, _)| c.eval(&self.scratch as &dyn VarLookup));
                if modevar_ok {
                    val = e.else_value.clone();
                }
            }
            if !val.is_empty() {
                if !e.prefix.is_empty() {
                    val = format!("{}:{}", e.prefix, val);
                }
                self.scratch.set_string(&e.var, &val, 0.0);
                map.insert(e.var.clone(), val);
            }
        }
        self.scratch.clear_deltas();
        let now = info.now();
        for (k, v) in map {
            info.set_string(&k, &v, now);
            self.results.push((k, v));
        }
        &self.results
    }

    /// Results of the last evaluation (`(var, value)` sorted by variable).
    pub fn results(&self) -> &[(String, String)] {
        &self.results
    }

    /// The report form: `VAR@VALUE` joined by `#`, or `none`.
    pub fn summary(&self) -> String {
        if self.results.is_empty() {
            return "none".to_string();
        }
        self.results.iter().map(|(k, v)| format!("{k}@{v}")).collect::<Vec<_>>().join("#")
    }

    /// The IVPHELM_MODESET string (helm.md §11.4).
    pub fn descriptor(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        let mut seen: Vec<&str> = Vec::new();
        for e in &self.entries {
            if !seen.contains(&e.var.as_str()) {
                seen.push(&e.var);
                parts.push(e.var.clone());
            }
            let parent = if e.prefix.is_empty() { "---" } else { e.prefix.as_str() };
            parts.push(format!("{parent},{}", e.value));
            if !e.else_value.is_empty() {
                parts.push(format!("{parent},{}", e.else_value));
            }
        }
        parts.join("#")
    }
}
