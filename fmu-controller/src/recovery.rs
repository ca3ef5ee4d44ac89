//! Target recovery: preprogrammed, not learned (paper §6.2).
//!
//! When the tracking board loses the target the behavior spins towards the side where the
//! target was last seen (the sign of its last seen body-frame Y: + is starboard, so a positive
//! yaw rate) and moves vertically towards where it was last seen (the sign of its last seen Z:
//! + is down). Before the target has ever been seen it spins to starboard and holds depth.
//!
//! Its activation is `1 − a_TF` (computed by the controller).

use crate::sensors::Sensors;

/// The recovery behavior and its memory of where the target was last seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recovery {
    /// Normalized yaw-rate set-point magnitude of the spin.
    pub yaw_rate: f64,
    /// Normalized heave set-point magnitude.
    pub heave: f64,
    /// Sign (±1) of the last seen Y.
    pub last_side: f64,
    /// Sign (±1, or 0 before any sighting) of the last seen Z.
    pub last_vertical: f64,
}

impl Recovery {
    #[must_use]
    pub fn new(yaw_rate: f64, heave: f64) -> Self {
        Self {
            yaw_rate,
            heave,
            last_side: 1.0,
            last_vertical: 0.0,
        }
    }

    /// Remember where the target is while it is visible.
    pub fn observe(&mut self, s: &Sensors) {
        if s.target_visible {
            let [_, y, z] = s.target;
            if y != 0.0 {
                self.last_side = y.signum();
            }
            if z != 0.0 {
                self.last_vertical = z.signum();
            }
        }
    }

    /// Horizontal response `(u, r)`.
    #[must_use]
    pub fn horizontal(&self) -> [f64; 2] {
        [0.0, self.yaw_rate * self.last_side]
    }

    /// Vertical response `w`.
    #[must_use]
    pub fn vertical(&self) -> f64 {
        self.heave * self.last_vertical
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_towards_where_it_was_last_seen() {
        let mut rec = Recovery::new(0.5, 0.4);
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, 0.5], 0.0));
        let seen = |y, z| Sensors {
            target_visible: true,
            target: [5.0, y, z],
            ..Sensors::default()
        };
        rec.observe(&seen(-1.0, 2.0));
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, -0.5], 0.4));
        // Not visible: the memory is kept even though the outputs read 0.
        rec.observe(&Sensors::default());
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, -0.5], 0.4));
        rec.observe(&seen(3.0, -0.1));
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, 0.5], -0.4));
    }
}
