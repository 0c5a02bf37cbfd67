//! The helm's private copy of MOOS variables (helm.md §1, MOOS-IvP `InfoBuffer`).
//!
//! Per variable the buffer keeps the last string value and/or the last double value (both can
//! exist when a variable changed type), the buffer time of the last write, the message time of
//! the last write, and the *delta lists*: every string and every double written since the last
//! [`InfoBuffer::clear_deltas`] (the helm clears them at the end of every iteration).
//!
//! Time is never read from a clock: the owner sets it with [`InfoBuffer::set_now`].

use std::collections::HashMap;

/// A MOOS value: a string or a double. The mission-side crates' one value
/// ([`mission_files::Value`]), as the info buffer stores and the helm posts it.
pub use mission_files::Value;

/// A borrowed view of the value a condition sees for a variable (string preferred).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ValueRef<'a> {
    /// The variable's string value.
    String(&'a str),
    /// The variable's double value.
    Double(f64),
}

#[derive(Debug, Clone, Default)]
struct Slot {
    sval: Option<String>,
    dval: Option<f64>,
    /// Buffer time of the last write.
    time: f64,
    /// Message time of the last write.
    msg_time: f64,
    sdeltas: Vec<String>,
    ddeltas: Vec<f64>,
}

/// The helm's variable store (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct InfoBuffer {
    slots: HashMap<String, Slot>,
    /// Variables whose delta lists are non-empty (cleared cheaply).
    dirty: Vec<String>,
    now: f64,
    start: f64,
}

impl InfoBuffer {
    /// An empty buffer with time 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// Set the buffer's current time (seconds, typically UTC).
    pub fn set_now(&mut self, now: f64) {
        self.now = now;
    }

    /// The buffer's current time.
    pub fn now(&self) -> f64 {
        self.now
    }

    /// Set the reference start time used by [`local_time`](Self::local_time).
    pub fn set_start_time(&mut self, t: f64) {
        self.start = t;
    }

    /// Seconds since the start time (MOOS-IvP `getLocalTime`).
    pub fn local_time(&self) -> f64 {
        self.now - self.start
    }

    fn slot_mut(&mut self, var: &str) -> &mut Slot {
        self.slots.entry(var.to_string()).or_default()
    }

    /// Write a string value (buffer time = now, with the given message time).
    pub fn set_string(&mut self, var: &str, val: &str, msg_time: f64) {
        let now = self.now;
        let slot = self.slot_mut(var);
        slot.sval = Some(val.to_string());
        slot.time = now;
        slot.msg_time = msg_time;
        let first = slot.sdeltas.is_empty() && slot.ddeltas.is_empty();
        slot.sdeltas.push(val.to_string());
        if first {
            self.dirty.push(var.to_string());
        }
    }

    /// Write a double value (buffer time = now, with the given message time).
    pub fn set_double(&mut self, var: &str, val: f64, msg_time: f64) {
        let now = self.now;
        let slot = self.slot_mut(var);
        slot.dval = Some(val);
        slot.time = now;
        slot.msg_time = msg_time;
        let first = slot.sdeltas.is_empty() && slot.ddeltas.is_empty();
        slot.ddeltas.push(val);
        if first {
            self.dirty.push(var.to_string());
        }
    }

    /// Write a value of either type.
    pub fn set_value(&mut self, var: &str, val: &Value, msg_time: f64) {
        match val {
            Value::Num(d) => self.set_double(var, *d, msg_time),
            Value::Str(s) => self.set_string(var, s, msg_time),
        }
    }

    /// Last string value written to `var`.
    pub fn string(&self, var: &str) -> Option<&str> {
        self.slots.get(var).and_then(|s| s.sval.as_deref())
    }

    /// Last double value written to `var`. A query for `FOO_DELTA` that is not itself known
    /// returns `now - FOO` when `FOO` holds a number (a time stamp).
    pub fn double(&self, var: &str) -> Option<f64> {
        if let Some(d) = self.slots.get(var).and_then(|s| s.dval) {
            return Some(d);
        }
        let base = var.strip_suffix("_DELTA")?;
        if base.is_empty() {
            return None;
        }
        self.slots.get(base).and_then(|s| s.dval).map(|t| self.now - t)
    }

    /// The value a logic condition sees: the string value if one exists, else the double.
    pub fn value(&self, var: &str) -> Option<ValueRef<'_>> {
        if let Some(s) = self.string(var) {
            return Some(ValueRef::String(s));
        }
        self.double(var).map(ValueRef::Double)
    }

    /// Whether `var` was ever written.
    pub fn is_known(&self, var: &str) -> bool {
        self.slots.contains_key(var)
    }

    /// Seconds since `var` was last written, `-1` if never written (MOOS-IvP `tQuery`).
    pub fn time_since(&self, var: &str) -> f64 {
        match self.slots.get(var) {
            Some(s) => self.now - s.time,
            None => -1.0,
        }
    }

    /// Absolute buffer time of the last write to `var`.
    pub fn update_time(&self, var: &str) -> Option<f64> {
        self.slots.get(var).map(|s| s.time)
    }

    /// Message time of the last write to `var`.
    pub fn msg_time(&self, var: &str) -> Option<f64> {
        self.slots.get(var).map(|s| s.msg_time)
    }

    /// Every string written to `var` since the deltas were last cleared, in order.
    pub fn string_deltas(&self, var: &str) -> &[String] {
        self.slots.get(var).map(|s| s.sdeltas.as_slice()).unwrap_or(&[])
    }

    /// Every double written to `var` since the deltas were last cleared, in order.
    pub fn double_deltas(&self, var: &str) -> &[f64] {
        self.slots.get(var).map(|s| s.ddeltas.as_slice()).unwrap_or(&[])
    }

    /// Forget all delta lists (end of a helm iteration).
    pub fn clear_deltas(&mut self) {
        for var in self.dirty.drain(..) {
            if let Some(s) = self.slots.get_mut(&var) {
                s.sdeltas.clear();
                s.ddeltas.clear();
            }
        }
    }

    /// Number of known variables.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// True if no variable is known.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Remove everything (values, times, deltas); the clock is kept.
    pub fn clear(&mut self) {
        self.slots.clear();
        self.dirty.clear();
    }
}

impl mission_files::logic::VarLookup for InfoBuffer {
    /// The string value if one exists, else the double (helm.md §12).
    fn value(&self, name: &str) -> Option<mission_files::logic::Value> {
        use mission_files::logic::Value as V;
        if let Some(s) = self.string(name) {
            return Some(V::Str(s.to_string()));
        }
        self.double(name).map(V::Num)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_times_and_deltas() {
        let mut b = InfoBuffer::new();
        b.set_now(10.0);
        assert_eq!(b.time_since("X"), -1.0);
        b.set_string("X", "a", 9.0);
        b.set_string("X", "b", 9.5);
        b.set_double("X", 3.0, 9.6);
        assert_eq!(b.string("X"), Some("b"));
        assert_eq!(b.double("X"), Some(3.0));
        assert_eq!(b.value("X"), Some(ValueRef::String("b")));
        assert_eq!(b.string_deltas("X"), ["a".to_string(), "b".to_string()]);
        assert_eq!(b.double_deltas("X"), [3.0]);
        b.set_now(12.0);
        assert_eq!(b.time_since("X"), 2.0);
        assert_eq!(b.msg_time("X"), Some(9.6));
        b.clear_deltas();
        assert!(b.string_deltas("X").is_empty());
        assert_eq!(b.string("X"), Some("b"));
    }

    #[test]
    fn delta_suffix_query() {
        let mut b = InfoBuffer::new();
        b.set_now(100.0);
        b.set_double("STAMP", 90.0, 0.0);
        assert_eq!(b.double("STAMP_DELTA"), Some(10.0));
        b.set_double("STAMP_DELTA", 1.0, 0.0);
        assert_eq!(b.double("STAMP_DELTA"), Some(1.0));
        assert_eq!(b.double("NONE_DELTA"), None);
        assert_eq!(b.double("_DELTA"), None);
    }
}
