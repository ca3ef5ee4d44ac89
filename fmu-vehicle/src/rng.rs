//! The instance's one noise generator: ChaCha8 seeded from the integer `seed`, with Gaussian
//! samples by Box–Muller written here, so the sequence is fixed across platforms and versions.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seeded Gaussian noise source. Its complete state is `(seed, word_pos)`.
#[derive(Clone, Debug)]
pub struct NoiseRng {
    seed: i32,
    rng: ChaCha8Rng,
}

impl NoiseRng {
    /// The 256-bit ChaCha key is the seed as a little-endian 64-bit integer followed by zeros.
    #[must_use]
    pub fn new(seed: i32) -> Self {
        let mut key = [0u8; 32];
        key[..8].copy_from_slice(&i64::from(seed).to_le_bytes());
        Self {
            seed,
            rng: ChaCha8Rng::from_seed(key),
        }
    }

    /// Rebuilds the generator at a given position of its stream (for FMU state restore).
    #[must_use]
    pub fn at_position(seed: i32, word_pos: u128) -> Self {
        let mut r = Self::new(seed);
        r.rng.set_word_pos(word_pos);
        r
    }

    #[must_use]
    pub fn seed(&self) -> i32 {
        self.seed
    }

    /// Position in the stream, in 32-bit words.
    #[must_use]
    pub fn word_pos(&self) -> u128 {
        self.rng.get_word_pos()
    }

    /// Uniform in (0, 1], 53 random bits.
    #[inline]
    pub fn uniform_open(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal sample (Box–Muller, cosine branch; two uniforms per sample).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform_open();
        let u2 = self.uniform_open();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_different_seed_different() {
        let draw = |seed| {
            let mut r = NoiseRng::new(seed);
            (0..1000).map(|_| r.normal()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7), draw(7));
        assert_ne!(draw(7), draw(8));
        let a = draw(-3);
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let var = a.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / a.len() as f64;
        assert!(
            mean.abs() < 0.1 && (var - 1.0).abs() < 0.1,
            "mean {mean}, variance {var}"
        );
    }

    #[test]
    fn restoring_the_word_position_continues_the_stream() {
        let mut r = NoiseRng::new(42);
        for _ in 0..17 {
            r.normal();
        }
        let mut copy = NoiseRng::at_position(r.seed(), r.word_pos());
        for _ in 0..100 {
            assert_eq!(r.normal().to_bits(), copy.normal().to_bits());
        }
    }

    #[test]
    fn the_stream_is_pinned() {
        // Recorded once from this implementation: a change of generator, seeding or transform
        // (which would change every noisy result of every FMU) shows up here.
        let mut r = NoiseRng::new(1);
        let got: Vec<String> = (0..3).map(|_| format!("{:.12}", r.normal())).collect();
        assert_eq!(got, PINNED_SEED_1);
    }

    const PINNED_SEED_1: [&str; 3] = ["-0.386711286345", "0.580285084098", "0.357866550557"];
}
