//! The controller's one random generator and the two draws it makes from it.
//!
//! ChaCha8 from `rand_chacha`: its output stream is fixed across platforms and crate
//! versions. The draws below are written here (not taken from `rand`'s distributions) so that
//! the mapping from the stream to decisions is fixed too.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub type Rng = ChaCha8Rng;

/// The generator for a seed.
#[must_use]
pub fn seeded(seed: u64) -> Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Uniform integer in `0..n` (`n > 0`), by rejection so that it is exactly uniform.
pub fn below(rng: &mut Rng, n: usize) -> usize {
    debug_assert!(n > 0);
    let n = n as u64;
    let limit = u64::MAX - u64::MAX % n;
    loop {
        let x = rng.next_u64();
        if x < limit {
            return (x % n) as usize;
        }
    }
}

/// Uniform real in `[0, 1)` with 53 random bits.
pub fn unit(rng: &mut Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The generator's full state: seed, stream and word position.
#[must_use]
pub fn save(rng: &Rng) -> ([u8; 32], u64, u128) {
    (rng.get_seed(), rng.get_stream(), rng.get_word_pos())
}

/// The generator of a state made by [`save`].
#[must_use]
pub fn restore(seed: [u8; 32], stream: u64, word_pos: u128) -> Rng {
    let mut rng = ChaCha8Rng::from_seed(seed);
    rng.set_stream(stream);
    rng.set_word_pos(word_pos);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn save_restore_continues_the_stream() {
        let mut a = seeded(7);
        for _ in 0..13 {
            a.next_u32();
        }
        let (seed, stream, pos) = save(&a);
        let mut b = restore(seed, stream, pos);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn below_is_in_range_and_covers_it() {
        let mut rng = seeded(1);
        let mut seen = [0usize; 7];
        for _ in 0..7000 {
            seen[below(&mut rng, 7)] += 1;
        }
        assert!(seen.iter().all(|&c| (800..1200).contains(&c)), "{seen:?}");
        let u = unit(&mut rng);
        assert!((0.0..1.0).contains(&u));
    }
}
