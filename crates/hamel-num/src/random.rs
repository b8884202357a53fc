//! A small deterministic pseudo-random generator for reproducible test states, random
//! probes and property checks.
//!
//! [`SplitMix64`] is Steele, Lea & Flood's SplitMix64 ("Fast splittable pseudorandom number
//! generators", OOPSLA 2014), the generator Vigna recommends for seeding xoshiro. It is not
//! cryptographic. The same seed gives the same sequence on every platform.

/// SplitMix64 generator: 64 bits of state, period 2^64.
///
/// `next_f64` takes the top 53 bits of `next_u64`, so its values are multiples of 2^-53 in
/// `[0, 1)`. The sequence is bit-identical to the generator hamel-mech used before
/// (`matrix_util::SplitMix`), so numbers derived from a seed do not change.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// Golden-ratio increment of the Weyl sequence.
    const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

    /// A generator whose first output depends on `seed` only.
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }

    /// The current state (passing it to [`SplitMix64::new`] resumes the sequence here).
    pub fn state(&self) -> u64 {
        self.state
    }

    /// Next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(Self::GAMMA);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Next value uniform in `[0, 1)` (a multiple of 2^-53).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Next value uniform in `[lo, hi)` (for `lo < hi`; `lo + (hi - lo) * next_f64()`).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference outputs of SplitMix64 for seed 1234567, as printed by the C reference
    /// implementation `splitmix64.c` (Vigna, prng.di.unimi.it) and listed in its test vectors.
    #[test]
    fn matches_reference_sequence() {
        let mut g = SplitMix64::new(1_234_567);
        let expected: [u64; 5] = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for e in expected {
            assert_eq!(g.next_u64(), e);
        }
    }

    #[test]
    fn seed_zero_first_output() {
        // splitmix64 with state 0: first output 0xE220A8397B1DCDAF (widely tabulated).
        assert_eq!(SplitMix64::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn f64_range_and_determinism() {
        let mut a = SplitMix64::new(42);
        let mut b = SplitMix64::new(42);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let x = a.next_f64();
            assert_eq!(x.to_bits(), b.next_f64().to_bits());
            assert!((0.0..1.0).contains(&x));
            sum += x;
            let u = a.uniform(-2.0, 3.0);
            b.uniform(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&u));
        }
        // mean of 10 000 uniforms: 0.5 within ~5 standard errors (sigma = 0.2887/100).
        assert!(
            (sum / 10_000.0 - 0.5).abs() < 0.015,
            "mean {}",
            sum / 10_000.0
        );
    }

    /// Same bits as the former hamel-mech `SplitMix` (formula copied here as the reference).
    #[test]
    fn same_sequence_as_former_mech_splitmix() {
        fn old(s: &mut u64) -> f64 {
            *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = *s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
        let mut s = 7u64;
        let mut g = SplitMix64::new(7);
        for _ in 0..1000 {
            assert_eq!(old(&mut s).to_bits(), g.next_f64().to_bits());
        }
        assert_eq!(g.state(), s);
    }
}
