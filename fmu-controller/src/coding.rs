//! State coding: equal-width bins over a range, values outside the range in the edge bins.

/// `n` equal-width bins over `[lo, hi]`.
///
/// Bin `i` holds `lo + i·w ≤ v < lo + (i+1)·w` with `w = (hi − lo)/n`; `v = hi` and anything
/// above is bin `n − 1`, anything below `lo` (and NaN) is bin 0. With an odd `n` over a
/// symmetric range the centre bin holds 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bins {
    pub n: usize,
    pub lo: f64,
    pub hi: f64,
}

impl Bins {
    #[must_use]
    pub const fn new(n: usize, lo: f64, hi: f64) -> Self {
        Self { n, lo, hi }
    }

    /// The bin of `v`, saturating at the edges.
    #[must_use]
    pub fn index(&self, v: f64) -> usize {
        let w = (self.hi - self.lo) / self.n as f64;
        let i = ((v - self.lo) / w).floor();
        if i.is_nan() || i < 0.0 {
            0
        } else if i >= self.n as f64 {
            self.n - 1
        } else {
            i as usize
        }
    }

    /// Lower and upper bound of bin `i`.
    #[must_use]
    pub fn bounds(&self, i: usize) -> (f64, f64) {
        let w = (self.hi - self.lo) / self.n as f64;
        (self.lo + i as f64 * w, self.lo + (i + 1) as f64 * w)
    }
}

/// Mixed-radix index of several coded values, the first value most significant.
#[must_use]
pub fn mixed_index(digits: impl IntoIterator<Item = (usize, usize)>) -> usize {
    digits
        .into_iter()
        .fold(0, |acc, (digit, radix)| acc * radix + digit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_and_centre() {
        let b = Bins::new(13, -6.0, 6.0);
        for (v, want) in [
            (-6.0, 0),
            (-100.0, 0),
            (f64::NAN, 0),
            (6.0, 12),
            (6.0001, 12),
            (1e9, 12),
            (0.0, 6),
            (-6.0 + 12.0 / 13.0, 1),
        ] {
            assert_eq!(b.index(v), want, "v = {v}");
        }
        let b = Bins::new(20, 0.0, 20.0);
        for (v, want) in [
            (0.0, 0),
            (-3.0, 0),
            (0.999, 0),
            (1.0, 1),
            (19.5, 19),
            (20.0, 19),
            (35.0, 19),
        ] {
            assert_eq!(b.index(v), want, "v = {v}");
        }
        assert_eq!(b.bounds(3), (3.0, 4.0));
    }

    #[test]
    fn mixed_radix() {
        assert_eq!(mixed_index([(0, 13), (0, 11)]), 0);
        assert_eq!(mixed_index([(12, 13), (10, 11)]), 142);
        assert_eq!(mixed_index([(1, 13), (2, 11)]), 13);
    }
}
