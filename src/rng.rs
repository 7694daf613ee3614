//! The one source of randomness: a small seedable generator, and the seed derivation that makes
//! results independent of how episodes are spread over threads.

/// SplitMix64: small, fast and seedable. Every world, policy and trainer draws from one of these.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`.
    pub fn below(&mut self, n: u32) -> u32 {
        (((self.next_u64() >> 32) * n as u64) >> 32) as u32
    }

    /// Uniform in the inclusive range `lo..=hi`.
    pub fn between(&mut self, lo: i32, hi: i32) -> i32 {
        lo + self.below((hi - lo + 1) as u32) as i32
    }

    /// The generator's state, to save and restore a run exactly.
    pub fn state(&self) -> u64 {
        self.0
    }

    pub fn from_state(state: u64) -> Rng {
        Rng(state)
    }
}

/// The seed of episode (or stream) `i` of a run seeded `seed`: distinct for each `i`, and the same
/// whatever thread draws it.
pub fn episode_seed(seed: u64, i: usize) -> u64 {
    Rng::new(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ i as u64).next_u64()
}
