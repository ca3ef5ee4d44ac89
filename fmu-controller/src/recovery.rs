//! Target recovery: preprogrammed, not learned (paper §6.2).
//!
//! When the tracking board loses the target the behavior spins towards the side where the
//! target was last seen (the sign of its last seen body-frame Y: + is starboard, so a positive
//! yaw rate) and moves vertically towards where it was last seen (the sign of its last seen Z:
//! + is down). Before the target has ever been seen it spins to starboard and holds depth.
//!
//! "Move vertically towards where it was last seen" is read as: cover the last seen vertical
//! offset |Z|, then hold depth. At the heave set-point `heave` the vehicle covers
//! `heave · heave_distance` m per iteration (`heave_distance` is the vertical distance of one
//! iteration at set-point 1: the vehicle's 0.4 m/s over the paper's 1 s iteration), so the
//! behavior heaves for `n = ⌈|Z| / (heave · heave_distance)⌉` iterations after the loss and
//! answers w = 0 after that, while the spin goes on. Heaving for ever would park the vehicle at
//! the surface (or on the bottom) whenever the target was lost above (below) it, far outside
//! the camera's ±22.5° vertical field of view of a target that moves between 2 and 6 m deep.
//!
//! A spin in place finds a target that is within the camera's range and vertical field of view
//! from where the vehicle is. When a whole turn has gone by without a sighting (`turn`
//! iterations; the controller computes it from the spin rate), the target is not there: it is
//! out of range, behind an obstacle, or the spin is being cancelled by a partially active
//! obstacle avoidance that, between 4 m and 6 m from a wall, earns reward 0 whatever it does and
//! may have learned to hold the opposite yaw rate. The behavior then also advances at the surge
//! set-point `advance` while it keeps spinning, and reverses the spin after every whole turn,
//! so the vehicle moves on and searches elsewhere, and an obstacle avoidance that had learned to
//! cancel one spin direction no longer holds it still. This search phase is ours; the paper's
//! recovery only spins and heaves.
//!
//! Its activation is `1 − a_TF` (computed by the controller).

use crate::codec::{Dec, Enc};
use crate::sensors::Sensors;

/// The recovery behavior and its memory of where the target was last seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recovery {
    /// Normalized yaw-rate set-point magnitude of the spin.
    pub yaw_rate: f64,
    /// Normalized heave set-point magnitude.
    pub heave: f64,
    /// Vertical distance (m) covered in one iteration at heave set-point 1.
    pub heave_distance: f64,
    /// Iterations of one whole turn of the spin; after that many without a sighting the
    /// behavior advances. 0: never advance.
    pub turn: u64,
    /// Normalized surge set-point of the search phase.
    pub advance: f64,
    /// Sign (±1) of the last seen Y.
    pub last_side: f64,
    /// Sign (±1, or 0 before any sighting) of the last seen Z.
    pub last_vertical: f64,
    /// Iterations of heaving still to come after the current one.
    pub heave_left: u64,
    /// Whether the current iteration heaves.
    pub heaving: bool,
    /// Iterations since the target was last seen (0 while it is visible).
    pub lost_for: u64,
}

impl Recovery {
    #[must_use]
    pub fn new(yaw_rate: f64, heave: f64, heave_distance: f64, turn: u64, advance: f64) -> Self {
        Self {
            yaw_rate,
            heave,
            heave_distance,
            turn,
            advance,
            last_side: 1.0,
            last_vertical: 0.0,
            heave_left: 0,
            heaving: false,
            lost_for: 0,
        }
    }

    /// Iterations of one whole turn at the normalized yaw rate `yaw_rate` when the vehicle turns
    /// `angle_per_iteration` rad per iteration at yaw-rate set-point 1; 0 if it does not turn.
    #[must_use]
    pub fn turn_iterations(yaw_rate: f64, angle_per_iteration: f64) -> u64 {
        let per_iteration = yaw_rate * angle_per_iteration;
        if per_iteration > 0.0 && per_iteration.is_finite() {
            (std::f64::consts::TAU / per_iteration).ceil() as u64
        } else {
            0
        }
    }

    /// Iterations needed to cover the vertical offset `z` (m) at the heave set-point.
    #[must_use]
    pub fn heave_iterations(&self, z: f64) -> u64 {
        let per_iteration = self.heave * self.heave_distance;
        if per_iteration > 0.0 && z.is_finite() {
            // |Z| is at most a few tens of metres; the cast cannot overflow.
            (z.abs() / per_iteration).ceil() as u64
        } else {
            0
        }
    }

    /// Once per iteration, before the responses are read: remember where the target is while
    /// it is visible; while it is not, count down the heave.
    pub fn observe(&mut self, s: &Sensors) {
        if s.target_visible {
            let [_, y, z] = s.target;
            if y != 0.0 {
                self.last_side = y.signum();
            }
            if z != 0.0 {
                self.last_vertical = z.signum();
            }
            self.heave_left = self.heave_iterations(z);
            self.heaving = false;
            self.lost_for = 0;
        } else {
            self.heaving = self.heave_left > 0;
            self.heave_left = self.heave_left.saturating_sub(1);
            self.lost_for = self.lost_for.saturating_add(1);
        }
    }

    /// Whether the search phase is on: a whole turn has gone by without a sighting.
    #[must_use]
    pub fn searching(&self) -> bool {
        self.turn > 0 && self.lost_for > self.turn
    }

    /// Horizontal response `(u, r)`.
    #[must_use]
    pub fn horizontal(&self) -> [f64; 2] {
        if !self.searching() {
            return [0.0, self.yaw_rate * self.last_side];
        }
        // Turn k ≥ 1 of the search: the spin direction alternates from turn to turn.
        let k = (self.lost_for - 1) / self.turn;
        let side = if k % 2 == 1 {
            -self.last_side
        } else {
            self.last_side
        };
        [self.advance, self.yaw_rate * side]
    }

    /// Vertical response `w`: towards the last seen side while heaving, else hold depth.
    #[must_use]
    pub fn vertical(&self) -> f64 {
        if self.heaving {
            self.heave * self.last_vertical
        } else {
            0.0
        }
    }

    /// The memory (not the configuration) for the FMU state.
    pub fn encode(&self, e: &mut Enc) {
        e.f64(self.last_side);
        e.f64(self.last_vertical);
        e.u64(self.heave_left);
        e.bool(self.heaving);
        e.u64(self.lost_for);
    }

    /// Restore the memory written by [`Recovery::encode`].
    pub fn decode_into(&mut self, d: &mut Dec<'_>) -> Result<(), String> {
        self.last_side = d.f64()?;
        self.last_vertical = d.f64()?;
        self.heave_left = d.u64()?;
        self.heaving = d.bool()?;
        self.lost_for = d.u64()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(y: f64, z: f64) -> Sensors {
        Sensors {
            target_visible: true,
            target: [5.0, y, z],
            ..Sensors::default()
        }
    }

    #[test]
    fn turns_towards_where_it_was_last_seen() {
        let mut rec = Recovery::new(0.5, 0.4, 0.4, 0, 0.5);
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, 0.5], 0.0));
        rec.observe(&seen(-1.0, 2.0));
        // Visible: the memory is updated, the heave has not started.
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, -0.5], 0.0));
        rec.observe(&Sensors::default());
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, -0.5], 0.4));
        rec.observe(&seen(3.0, -0.1));
        rec.observe(&Sensors::default());
        assert_eq!((rec.horizontal(), rec.vertical()), ([0.0, 0.5], -0.4));
    }

    #[test]
    fn heaves_only_as_long_as_the_last_seen_offset_needs_then_holds_depth() {
        // 0.5 × 0.4 m = 0.2 m per iteration: Z = 1.9 m below needs ⌈9.5⌉ = 10 iterations.
        let mut rec = Recovery::new(1.0, 0.5, 0.4, 0, 0.5);
        assert_eq!(rec.heave_iterations(1.9), 10);
        assert_eq!(rec.heave_iterations(-0.2), 1);
        assert_eq!(rec.heave_iterations(0.0), 0);
        rec.observe(&seen(1.0, -3.0));
        rec.observe(&seen(1.0, 1.9));
        let w: Vec<f64> = (0..14)
            .map(|_| {
                rec.observe(&Sensors::default());
                rec.vertical()
            })
            .collect();
        assert_eq!(&w[..10], &[0.5; 10]);
        assert_eq!(&w[10..], &[0.0; 4]);
        // The spin goes on after the heave has ended.
        assert_eq!(rec.horizontal(), [0.0, 1.0]);
        // A new sighting above and a new loss: heave up for ⌈1.0 / 0.2⌉ = 5 iterations.
        rec.observe(&seen(-2.0, -1.0));
        let w: Vec<f64> = (0..7)
            .map(|_| {
                rec.observe(&Sensors::default());
                rec.vertical()
            })
            .collect();
        assert_eq!(w, [-0.5, -0.5, -0.5, -0.5, -0.5, 0.0, 0.0]);
        assert_eq!(rec.horizontal(), [0.0, -1.0]);
    }

    #[test]
    fn advances_after_a_whole_turn_without_a_sighting() {
        // 0.5 rad per iteration at set-point 1, spin at 1: ⌈2π / 0.5⌉ = 13 iterations a turn.
        let turn = Recovery::turn_iterations(1.0, 0.5);
        assert_eq!(turn, 13);
        assert_eq!(Recovery::turn_iterations(0.0, 0.5), 0);
        let mut rec = Recovery::new(1.0, 0.5, 0.4, turn, 0.5);
        rec.observe(&seen(-1.0, 0.0));
        let u: Vec<f64> = (0..16)
            .map(|_| {
                rec.observe(&Sensors::default());
                rec.horizontal()[0]
            })
            .collect();
        assert_eq!(&u[..13], &[0.0; 13]);
        assert_eq!(&u[13..], &[0.5; 3]);
        // The first search turn (iterations 14..=26 of the loss) spins the other way, the next
        // one (27..=39) the first way again.
        assert_eq!(rec.horizontal(), [0.5, 1.0]);
        (17..=26).for_each(|_| rec.observe(&Sensors::default()));
        assert_eq!(rec.horizontal(), [0.5, 1.0]);
        rec.observe(&Sensors::default());
        assert_eq!(rec.horizontal(), [0.5, -1.0]);
        // A sighting ends the search; the next loss starts with a spin in place again.
        rec.observe(&seen(2.0, 0.0));
        rec.observe(&Sensors::default());
        assert_eq!(rec.horizontal(), [0.0, 1.0]);
        // turn = 0: never advance.
        let mut rec = Recovery::new(1.0, 0.5, 0.4, 0, 0.5);
        (0..100).for_each(|_| rec.observe(&Sensors::default()));
        assert_eq!(rec.horizontal(), [0.0, 1.0]);
    }

    #[test]
    fn no_heave_without_speed_and_memory_round_trips() {
        let mut rec = Recovery::new(1.0, 0.0, 0.4, 0, 0.5);
        rec.observe(&seen(1.0, 4.0));
        rec.observe(&Sensors::default());
        assert_eq!(rec.vertical(), 0.0);
        let mut rec = Recovery::new(1.0, 0.5, 0.4, 0, 0.5);
        rec.observe(&seen(-1.0, 2.0));
        rec.observe(&Sensors::default());
        let mut e = Enc::default();
        rec.encode(&mut e);
        let mut back = Recovery::new(1.0, 0.5, 0.4, 0, 0.5);
        back.decode_into(&mut Dec::new(&e.bytes)).unwrap();
        assert_eq!(back, rec);
    }
}
