//! The tests' random inputs: one 64-bit LCG (Knuth's MMIX constants), so that every test
//! module draws the same way and a seed names its inputs.

/// A seeded generator of small non-negative integers.
pub(crate) struct Lcg(u64);

impl Lcg {
    pub(crate) fn new(seed: u64) -> Self {
        Lcg(seed)
    }

    /// The next draw in `0..m` (`m` > 0), from the state's high bits.
    pub(crate) fn below(&mut self, m: i32) -> i32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 33) % m as u64) as i32
    }
}
