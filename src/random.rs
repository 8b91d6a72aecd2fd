//! SplitMix64 (Steele, Lea and Flood, OOPSLA 2014): the one pseudo-random generator of illume, a
//! few lines whose stream depends on nothing but its seed, so that seeded camera poses and the
//! lab's bootstrap intervals are the same on every platform, build and run.

/// The generator's state; [`SplitMix64::new`] seeds it.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator whose first output is SplitMix64's first output from state `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits of the next output.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi): `lo + (hi − lo) × unit`.
    pub fn range(&mut self, [lo, hi]: [f64; 2]) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in 0..n (multiply-shift; its bias, n/2⁶⁴, is nil for sample counts).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_first_output_from_state_zero_is_the_published_one() {
        assert_eq!(super::SplitMix64::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
    }
}
