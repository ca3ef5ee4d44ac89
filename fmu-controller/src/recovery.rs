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

use crate::codec::{Reader, StateError, Writer};
use crate::sensors::Sensors;

/// The directed search (`recovery_search` = 1): the sweep is measured by the yaw-rate set-point
/// the vehicle was actually given, and the search heads for where the target was last seen.
///
/// The controller has no compass, but it knows the yaw-rate set-point it output in every
/// iteration, and the vehicle turns `r · r_angle` rad in an iteration at set-point r. Summed
/// since the loss this is the heading change `turned`, and the bearing of the last sighting
/// from the current heading is `bearing − turned`.
///
/// 1. **Sweep.** Spin towards the side where the target was last seen until the heading has
///    covered a whole turn (the span of `turned` over the sweep reaches 2π plus one iteration
///    of spin, for the lag of the yaw rate), however many iterations that takes. When the yaw
///    set-point the vehicle was given turned the other way (obstacle avoidance, above recovery in
///    the hierarchy, turned it away from an obstacle), the spin changes direction, so that the two
///    no longer cancel each other out. After `2 · turn` iterations the sweep ends anyway.
/// 2. **Go.** Turn towards the bearing of the last sighting and advance towards it while facing
///    it within ±45°, for `turn` iterations; then sweep again from there.
///
/// With the count-based search (`recovery_search` = 0) a spin cancelled by obstacle avoidance
/// counted as a turn, the search phase reversed its spin before the heading had covered a whole
/// turn, and its circles drifted in no particular direction, into the walls and corners, while the
/// target was further away than the camera's 20 m range.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Directed {
    /// Yaw angle (rad) the vehicle turns in one iteration at yaw-rate set-point 1.
    pub r_angle: f64,
    /// Body bearing (rad) of the target at its last sighting.
    pub bearing: f64,
    /// Heading change (rad) since the last sighting, from the applied yaw-rate set-points.
    pub turned: f64,
    /// The span of `turned` over the current sweep.
    pub sweep_lo: f64,
    pub sweep_hi: f64,
    /// Direction of the spin (±1).
    pub spin: f64,
    /// Whether the search is going towards the last sighting (else sweeping).
    pub going: bool,
    /// Iterations in the current phase.
    pub phase_for: u64,
    /// Pursuit ([`Pursuit`]), when on.
    pub pursuit: Option<Pursuit>,
}

/// The pursuit before the sweep (`recovery_pursue` > 0): after a loss the vehicle first goes to
/// where the target was last seen, dead-reckoned from the set-points it was given.
///
/// At the moment of the last sighting the line of sight to the target was clear, so the way to
/// the last seen point is clear too: a target that went behind a pillar is found again by
/// going round the pillar's side where it was last seen, and one that left the image at its
/// edge by turning after it. In the frame of the last sighting (vehicle at the origin, heading
/// 0) the target was at `target`; each iteration moves the vehicle's dead-reckoned `position`
/// by `u · u_step` m along its heading (`turned` of [`Directed`]). The pursuit steers to the
/// bearing of `target`, advances with `u = clamp((range − 1)/2, 0, 1)` while that bearing is
/// within ±45°, and ends when the range is below 1.5 m or after `iterations`: then the sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pursuit {
    /// Iterations of pursuit at most (the configuration).
    pub iterations: u64,
    /// Distance (m) the vehicle goes ahead in one iteration at surge set-point 1.
    pub u_step: f64,
    /// The last sighting in its own frame (m).
    pub target: [f64; 2],
    /// The vehicle's dead-reckoned position in that frame (m).
    pub position: [f64; 2],
    /// Whether the pursuit is on (it is from the loss until it ends).
    pub on: bool,
}

impl Pursuit {
    /// The last sighting's bearing from the current heading, in (−π, π], and its range.
    fn bearing_range(&self, turned: f64) -> (f64, f64) {
        let (dx, dy) = (
            self.target[0] - self.position[0],
            self.target[1] - self.position[1],
        );
        let b = (dy.atan2(dx) - turned + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        (b, dx.hypot(dy))
    }
}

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
    /// The directed search, when on.
    pub directed: Option<Directed>,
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
            directed: None,
        }
    }

    /// The same behavior with the directed search ([`Directed`]); `r_angle` is the yaw angle
    /// (rad) of one iteration at yaw-rate set-point 1.
    #[must_use]
    pub fn with_directed_search(mut self, r_angle: f64) -> Self {
        self.directed = Some(Directed {
            r_angle,
            spin: self.last_side,
            ..Directed::default()
        });
        self
    }

    /// The directed search with a pursuit of at most `iterations` iterations before each sweep
    /// ([`Pursuit`]); `u_step` is the distance of one iteration at surge set-point 1. No effect
    /// without the directed search or with `iterations` = 0.
    #[must_use]
    pub fn with_pursuit(mut self, iterations: u64, u_step: f64) -> Self {
        if let Some(d) = &mut self.directed {
            if iterations > 0 {
                d.pursuit = Some(Pursuit {
                    iterations,
                    u_step,
                    ..Pursuit::default()
                });
            }
        }
        self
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
        self.observe_applied(s, [0.0, 0.0], 1.0);
    }

    /// [`Recovery::observe`], told the surge and yaw-rate set-points `[applied_u, applied_r]`
    /// the vehicle was given over the iteration that just ended (the directed search integrates
    /// them; the count-based one does not use them). `authority` is the share of `r_angle` the
    /// vehicle turned at that surge ([`crate::controller::Config::yaw_authority`]; 1: all).
    pub fn observe_applied(
        &mut self,
        s: &Sensors,
        [applied_u, applied_r]: [f64; 2],
        authority: f64,
    ) {
        if let Some(d) = &mut self.directed {
            if s.target_visible {
                let [x, y, _] = s.target;
                *d = Directed {
                    r_angle: d.r_angle,
                    bearing: y.atan2(x),
                    spin: if y != 0.0 { y.signum() } else { d.spin },
                    pursuit: d.pursuit.map(|p| Pursuit {
                        iterations: p.iterations,
                        u_step: p.u_step,
                        target: [x, y],
                        position: [0.0, 0.0],
                        on: true,
                    }),
                    ..Directed::default()
                };
            } else {
                // The set-point of the iteration that just ended turned the vehicle after the
                // last sample, also when that was the last sighting.
                let was_lost = self.lost_for > 0;
                let turn = applied_r * d.r_angle * authority;
                let mid = d.turned + 0.5 * turn;
                d.turned += turn;
                d.sweep_lo = d.sweep_lo.min(d.turned);
                d.sweep_hi = d.sweep_hi.max(d.turned);
                d.phase_for += 1;
                let pursuing = match &mut d.pursuit {
                    Some(p) if p.on => {
                        let step = applied_u * p.u_step;
                        p.position[0] += step * mid.cos();
                        p.position[1] += step * mid.sin();
                        if d.phase_for > p.iterations || p.bearing_range(d.turned).1 < 1.5 {
                            p.on = false;
                            // the sweep starts here, towards the side of the last sighting
                            d.phase_for = 0;
                            (d.sweep_lo, d.sweep_hi) = (d.turned, d.turned);
                        }
                        p.on
                    }
                    _ => false,
                };
                if pursuing {
                } else if d.going {
                    if d.phase_for >= self.turn {
                        d.going = false;
                        d.phase_for = 0;
                        (d.sweep_lo, d.sweep_hi) = (d.turned, d.turned);
                    }
                } else {
                    if was_lost && applied_r * d.spin < 0.0 {
                        d.spin = -d.spin;
                    }
                    let whole = std::f64::consts::TAU + self.yaw_rate * d.r_angle;
                    if d.sweep_hi - d.sweep_lo >= whole || d.phase_for >= 2 * self.turn {
                        d.going = true;
                        d.phase_for = 0;
                    }
                }
            }
        }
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
        if let Some(d) = &self.directed {
            if let Some(p) = d.pursuit.filter(|p| p.on && self.lost_for > 0) {
                let (b, range) = p.bearing_range(d.turned);
                let r = if d.r_angle > 0.0 {
                    (b / d.r_angle).clamp(-self.yaw_rate, self.yaw_rate)
                } else {
                    0.0
                };
                let u = if b.abs() < std::f64::consts::FRAC_PI_4 {
                    (0.5 * (range - 1.0)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                return [u, r];
            }
            if !d.going {
                return [0.0, self.yaw_rate * d.spin];
            }
            // The bearing of the last sighting from the current heading, in (−π, π].
            let b = (d.bearing - d.turned + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            let r = if d.r_angle > 0.0 {
                (b / d.r_angle).clamp(-self.yaw_rate, self.yaw_rate)
            } else {
                0.0
            };
            let u = if b.abs() < std::f64::consts::FRAC_PI_4 {
                self.advance
            } else {
                0.0
            };
            return [u, r];
        }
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
    pub fn encode(&self, e: &mut Writer) {
        e.f64(self.last_side);
        e.f64(self.last_vertical);
        e.u64(self.heave_left);
        e.bool(self.heaving);
        e.u64(self.lost_for);
        if let Some(d) = &self.directed {
            for v in [d.bearing, d.turned, d.sweep_lo, d.sweep_hi, d.spin] {
                e.f64(v);
            }
            e.bool(d.going);
            e.u64(d.phase_for);
            if let Some(p) = &d.pursuit {
                for v in [p.target[0], p.target[1], p.position[0], p.position[1]] {
                    e.f64(v);
                }
                e.bool(p.on);
            }
        }
    }

    /// Restore the memory written by [`Recovery::encode`].
    pub fn decode_into(&mut self, d: &mut Reader<'_>) -> Result<(), StateError> {
        self.last_side = d.f64()?;
        self.last_vertical = d.f64()?;
        self.heave_left = d.u64()?;
        self.heaving = d.bool()?;
        self.lost_for = d.u64()?;
        if let Some(g) = &mut self.directed {
            g.bearing = d.f64()?;
            g.turned = d.f64()?;
            g.sweep_lo = d.f64()?;
            g.sweep_hi = d.f64()?;
            g.spin = d.f64()?;
            g.going = d.bool()?;
            g.phase_for = d.u64()?;
            if let Some(p) = &mut g.pursuit {
                p.target = [d.f64()?, d.f64()?];
                p.position = [d.f64()?, d.f64()?];
                p.on = d.bool()?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::reader;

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
        let mut e = Writer::default();
        rec.encode(&mut e);
        let mut back = Recovery::new(1.0, 0.5, 0.4, 0, 0.5);
        back.decode_into(&mut reader(&e.bytes)).unwrap();
        assert_eq!(back, rec);
    }

    #[test]
    fn pursuit_goes_to_the_dead_reckoned_last_sighting_then_sweeps() {
        let turn = Recovery::turn_iterations(1.0, 0.5);
        let mut rec = Recovery::new(1.0, 0.5, 0.4, turn, 0.5)
            .with_directed_search(0.5)
            .with_pursuit(20, 0.4);
        rec.observe_applied(&seen(0.0, 0.0), [0.0, 0.0], 1.0); // dead ahead at 5 m
        let lost = Sensors::default();
        rec.observe_applied(&lost, [0.0, 0.0], 1.0);
        // straight at it, at u = (5 - 1)/2 clamped to 1
        assert_eq!(rec.horizontal(), [1.0, 0.0]);
        let mut steps = 0;
        while rec.directed.unwrap().pursuit.unwrap().on {
            rec.observe_applied(&lost, rec.horizontal(), 1.0);
            steps += 1;
            assert!(steps < 30);
        }
        // 0.4 m an iteration at u = 1, slower from 3 m on (u = (range - 1)/2): within 1.5 m of
        // the point after 12 iterations; then the sweep
        assert_eq!(steps, 12);
        assert_eq!(rec.horizontal(), [0.0, 1.0]);
        // a turn is dead-reckoned: last seen 2 m to starboard at 4 m is 26.6° off the prow
        let mut rec = Recovery::new(1.0, 0.5, 0.4, turn, 0.5)
            .with_directed_search(0.5)
            .with_pursuit(20, 0.4);
        rec.observe_applied(
            &Sensors {
                target_visible: true,
                target: [4.0, 2.0, 0.0],
                ..Sensors::default()
            },
            [0.0, 0.0],
            1.0,
        );
        rec.observe_applied(&lost, [0.0, 0.0], 1.0);
        let [_, r] = rec.horizontal();
        assert!((r - 2f64.atan2(4.0) / 0.5).abs() < 1e-12);
        // without the directed search there is no pursuit
        let plain = Recovery::new(1.0, 0.5, 0.4, turn, 0.5).with_pursuit(20, 0.4);
        assert!(plain.directed.is_none());
    }

    #[test]
    fn directed_search_sweeps_a_whole_turn_then_heads_for_the_last_sighting() {
        let turn = Recovery::turn_iterations(1.0, 0.5);
        let mut rec = Recovery::new(1.0, 0.5, 0.4, turn, 0.5).with_directed_search(0.5);
        // Last seen 45° to starboard.
        rec.observe_applied(&seen(5.0, 0.0), [0.0, 0.0], 1.0);
        let lost = Sensors::default();
        // The spin goes on, to starboard, until the applied set-points have covered 2π plus one
        // iteration (0.5 rad): 14 iterations at set-point 1 after the one that ended the
        // sighting (its set-point, 0 here, counts too).
        let mut applied = 0.0;
        let mut spins = 0;
        loop {
            rec.observe_applied(&lost, [0.0, applied], 1.0);
            let [u, r] = rec.horizontal();
            if u != 0.0 || r != 1.0 {
                break;
            }
            spins += 1;
            applied = r;
            assert!(spins < 100);
        }
        assert_eq!(spins, 14);
        // Then it turns towards the bearing of the last sighting, 45° − 14 · 0.5 rad from the
        // current heading (wrapped), and advances while facing it within ±45°.
        let d = rec.directed.unwrap();
        assert!(d.going);
        let b = 45f64.to_radians() - 7.0 + std::f64::consts::TAU;
        let [u, r] = rec.horizontal();
        assert!((r - b / 0.5).abs() < 1e-12, "{r} {b}");
        assert_eq!(u, 0.5);
        // After `turn` iterations of going it sweeps again.
        for _ in 0..turn {
            rec.observe_applied(&lost, [0.0, 0.0], 1.0);
        }
        assert!(!rec.directed.unwrap().going);
        // A spin that the applied yaw rate opposes changes direction.
        assert_eq!(rec.horizontal(), [0.0, 1.0]);
        rec.observe_applied(&lost, [0.0, -1.0], 1.0);
        assert_eq!(rec.horizontal(), [0.0, -1.0]);
        // A sighting resets the search; the memory round-trips through the state bytes.
        rec.observe_applied(&seen(-2.0, 0.0), [0.0, 0.0], 1.0);
        assert_eq!(rec.horizontal(), [0.0, -1.0]);
        let mut e = Writer::default();
        rec.encode(&mut e);
        let mut back = Recovery::new(1.0, 0.5, 0.4, turn, 0.5).with_directed_search(0.5);
        back.decode_into(&mut reader(&e.bytes)).unwrap();
        assert_eq!(back, rec);
    }
}
