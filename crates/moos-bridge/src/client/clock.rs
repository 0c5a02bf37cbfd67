//! MOOS time for one client process (moos-wire.md §10).
//!
//! * MOOS *local* time = Unix wall-clock seconds × time warp.
//! * MOOS time = local time + skew (the skew is estimated from the DB's timing echoes).
//!
//! Timeouts, heartbeats and reconnect delays are real time and never go through this clock;
//! only time stamps and app ticks are warped.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use super::ClientError;

/// Largest time warp a MOOS process accepts (core-moos clamps to this range).
pub const MAX_TIME_WARP: f64 = 400.0;

/// Unix wall-clock time in seconds (microsecond resolution or better).
pub fn unix_now() -> f64 {
    match SystemTime::now().duration_since(UNIX_EPOCH) {
        Ok(d) => d.as_secs_f64(),
        // A clock set before 1970: report a negative time rather than panicking.
        Err(e) => -e.duration().as_secs_f64(),
    }
}

/// A process's MOOS clock: a fixed warp and a skew estimate that the client updates.
#[derive(Debug)]
pub struct MoosClock {
    warp: f64,
    skew_bits: AtomicU64,
}

impl MoosClock {
    /// A clock with the given warp (0 < warp ≤ 400) and zero skew.
    pub fn new(warp: f64) -> Result<Self, ClientError> {
        if !(warp.is_finite() && warp > 0.0 && warp <= MAX_TIME_WARP) {
            return Err(ClientError::BadTimeWarp(warp));
        }
        Ok(MoosClock { warp, skew_bits: AtomicU64::new(0f64.to_bits()) })
    }

    /// The time warp factor.
    pub fn warp(&self) -> f64 {
        self.warp
    }

    /// MOOS local time: Unix time × warp, without skew.
    pub fn local_time(&self) -> f64 {
        unix_now() * self.warp
    }

    /// MOOS time: local time + skew. This is what notifications are stamped with.
    pub fn moos_time(&self) -> f64 {
        self.local_time() + self.skew()
    }

    /// The current skew estimate in (warped) seconds.
    pub fn skew(&self) -> f64 {
        f64::from_bits(self.skew_bits.load(Ordering::Relaxed))
    }

    /// Replace the skew estimate.
    pub fn set_skew(&self, skew: f64) {
        let skew = if skew.is_finite() { skew } else { 0.0 };
        self.skew_bits.store(skew.to_bits(), Ordering::Relaxed);
    }

    /// One skew update from a timing echo, as libMOOS does it (§10): `t_client` is the echo's
    /// `time` (our local stamp when we sent the `'T'`), `t_db` the echo's `dval` (DB time when it
    /// processed it) and `t_rx` our local time when the echo arrived.
    /// measured = ½((t_db − t_rx) + (t_db − t_client)); new = measured if the old skew is 0,
    /// else 0.9·old + 0.1·measured. Returns the new skew.
    pub fn update_skew(&self, t_client: f64, t_db: f64, t_rx: f64) -> f64 {
        let measured = 0.5 * ((t_db - t_rx) + (t_db - t_client));
        if !measured.is_finite() {
            return self.skew();
        }
        let old = self.skew();
        let new = if old == 0.0 { measured } else { 0.9 * old + 0.1 * measured };
        self.set_skew(new);
        new
    }

    /// How long (real time) a pause of `moos_seconds` of MOOS time lasts: divided by the warp,
    /// like libMOOS's `MOOSPause`.
    pub fn real_duration(&self, moos_seconds: f64) -> Duration {
        let s = moos_seconds / self.warp;
        if s.is_finite() && s > 0.0 {
            Duration::from_secs_f64(s.min(1.0e9))
        } else {
            Duration::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warp_is_validated() {
        assert!(MoosClock::new(0.0).is_err());
        assert!(MoosClock::new(-1.0).is_err());
        assert!(MoosClock::new(401.0).is_err());
        assert!(MoosClock::new(f64::NAN).is_err());
        assert!(MoosClock::new(400.0).is_ok());
    }

    #[test]
    fn warped_local_time() {
        let c = MoosClock::new(10.0).unwrap();
        let u = unix_now();
        let l = c.local_time();
        assert!((l / 10.0 - u).abs() < 1.0, "local {l} unix {u}");
        assert_eq!(c.real_duration(1.0), Duration::from_millis(100));
    }

    #[test]
    fn skew_filter_matches_libmoos() {
        let c = MoosClock::new(1.0).unwrap();
        // First measurement is adopted as is.
        let s1 = c.update_skew(100.0, 100.6, 100.2);
        assert!((s1 - 0.5).abs() < 1e-12);
        // Then 0.9 old + 0.1 measured.
        let s2 = c.update_skew(200.0, 200.0, 200.0);
        assert!((s2 - 0.45).abs() < 1e-12);
        assert!((c.moos_time() - c.local_time() - 0.45).abs() < 0.01);
    }
}
