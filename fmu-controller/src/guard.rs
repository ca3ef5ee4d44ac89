//! The safety reflex: a preprogrammed behavior above obstacle avoidance (not in the paper).
//!
//! Obstacle avoidance is learned online with Q initialized to 0 and rewards ≤ 0, so in a state
//! it has seldom visited its greedy action is an *untried* one, and within its nearest critic
//! band every action earns the same −3 for the one or two iterations it takes the vehicle to
//! stop: next to an obstacle it cannot yet tell "reverse" from "ahead", and late in an episode
//! it still explores there (measured: with the obstacle 0.7 m dead ahead and full control it
//! chose full ahead). The reflex is the shield of safe reinforcement learning: a fixed rule that
//! overrides the learner only where a collision is imminent, so that learning may explore
//! everywhere else.
//!
//! - **Horizontal plane, ahead and astern.** The prow sonar's echo `d_0` and the stern sonar's
//!   `d_180` each give `clamp((range − d)/span, 0, 1)` with the responses `(u, r) = (−1, 0)`
//!   (full astern) and `(1, 0)` (full ahead). The ±40° beams are not used for this: a wall
//!   alongside meets them at `lateral / sin 40°`, and a reflex triggered by it backed the vehicle
//!   along the wall for good (measured: target in view 0 % in one episode of four).
//! - **Horizontal plane, the sides.** The nearest echo to port (−40°, −90°) and to starboard
//!   (+40°, +90°) each give `clamp((side_range − d)/side_span, 0, 1)` with the response "stop
//!   and turn away", `(0, +1)` for port and `(0, −1)` for starboard: sway is not actuated, so a
//!   turn in place does not move the hull towards the obstacle, while any surge with a turn
//!   drifts it outwards. (Measured over 80 episodes: late collisions in 2 episodes with this
//!   rule at 0.6 m against 11 without; "straight ahead at half speed" instead drove the vehicle
//!   along the walls into the corners, 32 of 80. Acting from 0.8 m, full at 0.5 m, cut the
//!   collisions of whole episodes by a further 19–27 % on four sets of seeds, but met both mission
//!   goals in 150 of 208 episodes against 159 from 0.6 m, so the `mission` preset keeps 0.6 m.)
//!
//!   **Backing off** (`guard_side_astern` > 0). Sway is not actuated, but a turn with surge makes
//!   it: the Coriolis term gives the sway an acceleration −u·r (the sphere's surge and sway
//!   added masses are equal), so a vehicle that still goes ahead while it turns away from an
//!   obstacle to port (r > 0) drifts to port, towards it, and a sway already built up by the
//!   turns of target following decays only slowly (measured: most late collisions left on four
//!   sets of seeds were such "creeping" contacts, at clearance 0.000–0.003 m on a quarter, with
//!   the side rule in full control and a sway of 0.02–0.11 m/s towards the obstacle). Backing
//!   while turning away (u < 0, r > 0) reverses that acceleration and carries the hull away. So
//!   while the lane astern is clear — the stern sonar, and every remembered echo in the lane
//!   when the memory is on, farther than `guard_side_clear` — the response is
//!   `(−guard_side_astern, ±1)`; otherwise it stays "stop and turn away".
//!
//!   The largest of the four activations wins (ties: ahead first).
//! - **Vertical plane.** The down sonar `Z` gives `clamp((down_range − Z)/down_span, 0, 1)` and
//!   the response `w = −1` (full up).
//!
//! - **Astern, from memory** (`guard_memory` > 0). The six horizontal beams leave the stern
//!   quarters blind (between ±90° and 180°): a pillar a few decimetres off the track line astern
//!   is hit there without ever being in a beam, while the beams *had* seen it a few iterations
//!   earlier, before obstacle avoidance turned it out of them. The reflex remembers every echo
//!   of the last `guard_memory` iterations as a point in the body frame, moved each iteration
//!   by the dead-reckoned motion of the set-points the vehicle was given (`guard_memory_step` m
//!   ahead per iteration at surge set-point 1, `recovery_r_angle` rad of yaw per iteration at
//!   yaw-rate set-point 1). When the rest of the hierarchy (`node(OA, node(TF, TR))`) proposes
//!   `(u, r)` with u < 0, the remembered points in the lane the hull sweeps astern
//!   (|Y| < `guard_memory_width`, X < 0) count like a stern echo at range −X, with the stern
//!   rule's activation, and the response is the proposal without its surge, `(0, r)`: stop going
//!   astern, keep turning (a turn in place does not move the hull). The rule reads the proposal,
//!   not the sensors alone, because alongside a wall the remembered points astern are no danger
//!   to a vehicle going ahead or turning in place. The dead reckoning assumes the vehicle was
//!   given this controller's previous set-points (Gauss-Seidel, controller first; under Jacobi
//!   they arrive a step later and the estimate lags by one iteration). (Measured on seeds 2001–2040, 300,000
//!   iterations: remembering 10 iterations left the window collisions as they were — the last
//!   echo of the pillars hit was often 11 or more iterations old; 30 iterations with the response
//!   "full ahead" halved them but pushed the vehicle onto the target, 32 episodes ≥ 90 % in view
//!   against 37; with `(0, r)` 38.)
//!
//! A range of 0 switches the reflex off in that plane (its activation is then 0 and the
//! coordinator runs over the paper's three behaviors only, exactly as without it). With it on,
//! the hierarchy is node(reflex, node(OA, node(TF, TR))) and its control level is an output.

use crate::codec::{Reader, StateError, Writer};
use crate::sensors::{Sensors, HORIZONTAL_SONARS, SONAR_MAX_RANGE};

/// The reflex's parameters (FMU parameters `guard_*`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guard {
    /// Ahead and astern: echo range (m) below which it starts to act; 0 = off.
    pub range: f64,
    /// Ahead and astern: its activation is 1 at `range − span`.
    pub span: f64,
    /// Sides: echo range (m) of the ±40° and ±90° beams below which it stops and turns away;
    /// 0 = off.
    pub side_range: f64,
    /// Sides: its activation is 1 at `side_range − side_span`.
    pub side_span: f64,
    /// Vertical: down-sonar range (m) below which it starts to act; 0 = off.
    pub down_range: f64,
    /// Vertical: its activation is 1 at `down_range − down_span`.
    pub down_span: f64,
    /// Astern from memory: iterations an echo is remembered; 0 = off.
    pub memory: u32,
    /// Astern from memory: half-width (m) of the lane astern in which a remembered echo counts.
    pub memory_width: f64,
    /// Astern from memory: distance (m) the vehicle goes ahead in one iteration at surge
    /// set-point 1 (dead reckoning).
    pub memory_step: f64,
    /// Sides: normalized surge astern of the side rule's response while the lane astern is
    /// clear; 0 = stop.
    pub side_astern: f64,
    /// Sides: the lane astern is clear when the stern sonar and the remembered echoes in it are
    /// farther than this (m).
    pub side_clear: f64,
}

impl Default for Guard {
    /// Off (the paper has no such behavior).
    fn default() -> Self {
        Self {
            range: 0.0,
            span: 0.5,
            side_range: 0.0,
            side_span: 0.2,
            down_range: 0.0,
            down_span: 0.5,
            memory: 0,
            memory_width: 0.5,
            memory_step: 0.4,
            side_astern: 0.0,
            side_clear: 1.5,
        }
    }
}

/// Most iterations an echo may be remembered (`guard_memory`).
pub const MAX_MEMORY: u32 = 1000;

/// An echo remembered by the reflex: body-frame position (m) and age (iterations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Remembered {
    pub x: f64,
    pub y: f64,
    pub age: u32,
}

/// The echoes of the last iterations in the current body frame, dead-reckoned
/// ([`Guard::memory`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EchoMemory {
    pub points: Vec<Remembered>,
}

impl EchoMemory {
    /// Once per iteration, with the sensors at its start: move the remembered points by the motion
    /// of the set-points `(u, r)` the vehicle was given over the iteration that just ended,
    /// forget those `keep` iterations old, then remember the new echoes.
    pub fn observe(&mut self, s: &Sensors, applied: [f64; 2], keep: u32, step: f64, yaw: f64) {
        if keep == 0 {
            self.points.clear();
            return;
        }
        let ahead = applied[0] * step;
        let turn = applied[1] * yaw;
        // The displacement along the mean heading of the iteration, then the rotation into the
        // new body frame (+Y starboard, a positive yaw turns the prow towards +Y).
        let (sh, ch) = (0.5 * turn).sin_cos();
        let (dx, dy) = (ahead * ch, ahead * sh);
        let (s_t, c_t) = turn.sin_cos();
        self.points.retain_mut(|p| {
            p.age += 1;
            let (x, y) = (p.x - dx, p.y - dy);
            (p.x, p.y) = (c_t * x + s_t * y, -s_t * x + c_t * y);
            p.age < keep
        });
        for (&d, &(_, bearing)) in s.horizontal.iter().zip(HORIZONTAL_SONARS.iter()) {
            if d < SONAR_MAX_RANGE && d.is_finite() {
                let (sb, cb) = bearing.to_radians().sin_cos();
                let d = d.max(0.0);
                self.points.push(Remembered {
                    x: d * cb,
                    y: d * sb,
                    age: 0,
                });
            }
        }
    }

    /// The distance astern (m) of the nearest remembered point in the lane of half-width
    /// `width` behind the hull; infinity if none.
    #[must_use]
    pub fn astern(&self, width: f64) -> f64 {
        self.points
            .iter()
            .filter(|p| p.x < 0.0 && p.y.abs() < width)
            .map(|p| -p.x)
            .fold(f64::INFINITY, f64::min)
    }

    /// The memory for the FMU state.
    pub fn encode(&self, e: &mut Writer) {
        e.usize(self.points.len());
        for p in &self.points {
            e.f64(p.x);
            e.f64(p.y);
            e.u64(u64::from(p.age));
        }
    }

    /// The memory written by [`EchoMemory::encode`], refused unless a memory of `keep`
    /// iterations could hold it.
    pub fn decode(d: &mut Reader<'_>, keep: u32) -> Result<Self, StateError> {
        let corrupt = || StateError::Corrupt("echo memory");
        let n = d.usize()?;
        if n > HORIZONTAL_SONARS.len() * keep as usize {
            return Err(corrupt());
        }
        let mut memory = Self::default();
        for _ in 0..n {
            let (x, y, age) = (d.f64()?, d.f64()?, d.u64()?);
            let age = u32::try_from(age).map_err(|_| corrupt())?;
            memory.points.push(Remembered { x, y, age });
        }
        if memory.is_consistent(keep) {
            Ok(memory)
        } else {
            Err(corrupt())
        }
    }

    /// Whether the points are a memory of `keep` iterations could hold.
    #[must_use]
    pub fn is_consistent(&self, keep: u32) -> bool {
        self.points.len() <= HORIZONTAL_SONARS.len() * keep as usize
            && self
                .points
                .iter()
                .all(|p| p.x.is_finite() && p.y.is_finite() && p.age < keep)
    }
}

/// Sonars that look ahead (indices into [`Sensors::horizontal`]): 0°, +40°, −40°.
const FORE: [usize; 1] = [0];
/// The stern sonar.
const AFT: usize = 5;
/// The port sonars (−40°, −90°) and the starboard ones (+40°, +90°).
const PORT: [usize; 2] = [2, 4];
const STARBOARD: [usize; 2] = [1, 3];

fn proximity(range: f64, span: f64, d: f64) -> f64 {
    if range <= 0.0 || d >= SONAR_MAX_RANGE {
        0.0
    } else {
        ((range - d.max(0.0)) / span).clamp(0.0, 1.0)
    }
}

impl Guard {
    /// Whether the reflex takes part in the horizontal, resp. vertical, coordination.
    #[must_use]
    pub fn enabled(&self) -> [bool; 2] {
        [
            self.range > 0.0 || self.side_range > 0.0,
            self.down_range > 0.0,
        ]
    }

    /// Horizontal response `((u, r), activation)` from the sensors alone (the memory off).
    #[must_use]
    pub fn horizontal(&self, s: &Sensors) -> ([f64; 2], f64) {
        self.horizontal_with(s, None)
    }

    /// Horizontal response `((u, r), activation)`; `astern` is the memory and the `(u, r)` the
    /// rest of the hierarchy proposes, when the memory is on.
    #[must_use]
    pub fn horizontal_with(
        &self,
        s: &Sensors,
        astern: Option<(&EchoMemory, [f64; 2])>,
    ) -> ([f64; 2], f64) {
        let fore = FORE
            .iter()
            .map(|&k| s.horizontal[k])
            .fold(f64::INFINITY, f64::min);
        let a_fore = proximity(self.range, self.span, fore);
        let a_aft = proximity(self.range, self.span, s.horizontal[AFT]);
        let side = |k: [usize; 2]| {
            let d = s.horizontal[k[0]].min(s.horizontal[k[1]]);
            proximity(self.side_range, self.side_span, d)
        };
        let (a_port, a_stbd) = (side(PORT), side(STARBOARD));
        // The nearest remembered echo in the lane astern, searched once, and only with the
        // memory on; with the proposal of the rest of the hierarchy.
        let remembered = match astern {
            Some((memory, proposal)) if self.memory > 0 => {
                Some((memory.astern(self.memory_width), proposal))
            }
            _ => None,
        };
        // The side rule backs off while the lane astern is clear (the stern sonar, and the
        // remembered echoes in the lane when the memory is on).
        let u_side = if self.side_astern > 0.0
            && remembered
                .map_or(f64::INFINITY, |(d, _)| d)
                .min(s.horizontal[AFT])
                > self.side_clear
        {
            -self.side_astern
        } else {
            0.0
        };
        let (a_memory, r_memory) = match remembered {
            Some((d, [u, r])) if u < 0.0 => (proximity(self.range, self.span, d), r),
            _ => (0.0, 0.0),
        };
        [
            ([1.0, 0.0], a_aft),
            ([u_side, 1.0], a_port),
            ([u_side, -1.0], a_stbd),
            ([0.0, r_memory], a_memory),
        ]
        .into_iter()
        .fold(
            ([-1.0, 0.0], a_fore),
            |best, c| if c.1 > best.1 { c } else { best },
        )
    }

    /// Vertical response `(w, activation)`.
    #[must_use]
    pub fn vertical(&self, s: &Sensors) -> (f64, f64) {
        (-1.0, proximity(self.down_range, self.down_span, s.down))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acts_only_near_an_obstacle_and_only_when_on() {
        let g = Guard {
            range: 1.2,
            span: 0.4,
            side_range: 0.0,
            side_span: 0.2,
            down_range: 1.0,
            down_span: 0.5,
            ..Guard::default()
        };
        let mut s = Sensors::default();
        assert_eq!(g.horizontal(&s).1, 0.0);
        assert_eq!(g.vertical(&s).1, 0.0);
        // Ahead at 1.0 m: astern at activation 0.5.
        s.horizontal[0] = 1.0;
        let (v, a) = g.horizontal(&s);
        assert_eq!(v, [-1.0, 0.0]);
        assert!((a - 0.5).abs() < 1e-12);
        // A nearer echo astern wins: ahead.
        s.horizontal[AFT] = 0.7;
        assert_eq!(g.horizontal(&s), ([1.0, 0.0], 1.0));
        // Echoes of the ±40° and lateral beams do not trigger the ahead/astern rule, and the
        // side rule is off here.
        let mut side = Sensors::default();
        (side.horizontal[1], side.horizontal[2], side.horizontal[3]) = (0.3, 0.3, 0.3);
        assert_eq!(g.horizontal(&side).1, 0.0);
        // The bottom 0.6 m below: up at 0.8.
        s.down = 0.6;
        let (w, a) = g.vertical(&s);
        assert_eq!(w, -1.0);
        assert!((a - 0.8).abs() < 1e-12);
        // The side rule: an obstacle 0.45 m to port stops the vehicle and turns it to starboard
        // at activation 0.75; one to starboard (the +40° beam) turns it to port.
        let sides = Guard {
            side_range: 0.6,
            side_span: 0.2,
            ..g
        };
        let mut port = Sensors::default();
        port.horizontal[4] = 0.45;
        let (v, a) = sides.horizontal(&port);
        assert_eq!(v, [0.0, 1.0]);
        assert!((a - 0.75).abs() < 1e-12);
        let mut stbd = Sensors::default();
        stbd.horizontal[1] = 0.3;
        assert_eq!(sides.horizontal(&stbd), ([0.0, -1.0], 1.0));
        // A wall alongside at 0.8 m (the +40° beam meets it at 1.24 m) does not trigger it.
        let mut wall = Sensors::default();
        (wall.horizontal[3], wall.horizontal[1]) = (0.8, 0.8 / 40f64.to_radians().sin());
        assert_eq!(sides.horizontal(&wall).1, 0.0);
        // The nearer danger wins: an obstacle ahead at 0.9 m (0.75) against one to port at
        // 0.5 m (0.5).
        let mut both = Sensors::default();
        (both.horizontal[0], both.horizontal[4]) = (0.9, 0.5);
        assert_eq!(sides.horizontal(&both).0, [-1.0, 0.0]);
        // The side rule alone switches the horizontal plane on.
        assert_eq!(
            Guard {
                range: 0.0,
                ..sides
            }
            .enabled(),
            [true, true]
        );
        // Off by default.
        let off = Guard::default();
        assert_eq!(off.enabled(), [false, false]);
        assert_eq!(off.horizontal(&s).1, 0.0);
        assert_eq!(off.vertical(&s).1, 0.0);
    }

    fn with_memory() -> Guard {
        Guard {
            range: 1.2,
            span: 0.4,
            side_range: 0.6,
            side_span: 0.2,
            down_range: 3.0,
            down_span: 0.5,
            memory: 10,
            memory_width: 0.5,
            memory_step: 0.4,
            ..Guard::default()
        }
    }

    #[test]
    fn memory_dead_reckons_the_echoes() {
        let g = with_memory();
        let mut m = EchoMemory::default();
        let mut s = Sensors::default();
        s.horizontal[0] = 2.0;
        m.observe(&s, [0.0, 0.0], g.memory, g.memory_step, 0.5);
        assert_eq!(m.points.len(), 1);
        // One iteration at full ahead: the point is 0.4 m nearer.
        let none = Sensors::default();
        m.observe(&none, [1.0, 0.0], g.memory, g.memory_step, 0.5);
        assert!((m.points[0].x - 1.6).abs() < 1e-12 && m.points[0].y.abs() < 1e-12);
        // π/2 of yaw to starboard in place: the point ahead is now to port.
        m.observe(
            &none,
            [0.0, 1.0],
            g.memory,
            g.memory_step,
            std::f64::consts::FRAC_PI_2,
        );
        assert!(m.points[0].x.abs() < 1e-12 && (m.points[0].y + 1.6).abs() < 1e-12);
        // Forgotten after `memory` iterations.
        for _ in 0..7 {
            m.observe(&none, [0.0, 0.0], g.memory, g.memory_step, 0.5);
        }
        assert_eq!(m.points.len(), 1);
        m.observe(&none, [0.0, 0.0], g.memory, g.memory_step, 0.5);
        assert!(m.points.is_empty());
        assert!(m.is_consistent(g.memory));
    }

    #[test]
    fn memory_stops_going_astern_into_a_pillar_out_of_the_beams() {
        let g = with_memory();
        let mut m = EchoMemory::default();
        // A pillar abeam to starboard at 0.6 m, then turned out of the beams: 2 iterations of
        // yaw to port at 0.5 rad each put it at bearing 147°, 0.33 m off the lane's axis.
        let mut s = Sensors::default();
        s.horizontal[3] = 0.6;
        m.observe(&s, [0.0, 0.0], g.memory, g.memory_step, 0.5);
        let blind = Sensors::default();
        for _ in 0..2 {
            m.observe(&blind, [0.0, -1.0], g.memory, g.memory_step, 0.5);
        }
        let p = m.points[0];
        assert!(p.x < -0.45 && p.y.abs() < 0.35, "{p:?}");
        // No sonar sees it now: the sensor rules are silent.
        assert_eq!(g.horizontal(&blind).1, 0.0);
        // Going astern is refused (the proposal's turn without its surge), going ahead or
        // turning is not.
        let (v, a) = g.horizontal_with(&blind, Some((&m, [-0.9, 0.3])));
        assert_eq!(v, [0.0, 0.3]);
        assert!(a > 0.9, "{a}");
        assert_eq!(g.horizontal_with(&blind, Some((&m, [0.5, 0.3]))).1, 0.0);
        assert_eq!(g.horizontal_with(&blind, Some((&m, [0.0, 1.0]))).1, 0.0);
        // With the memory off it is not seen either.
        let off = Guard { memory: 0, ..g };
        assert_eq!(off.horizontal_with(&blind, Some((&m, [-0.9, 0.0]))).1, 0.0);
    }

    #[test]
    fn the_side_rule_backs_off_only_into_a_clear_lane() {
        let g = Guard {
            side_astern: 0.5,
            side_clear: 1.5,
            ..with_memory()
        };
        let mut m = EchoMemory::default();
        // A pillar 0.45 m to port, nothing astern: back off while turning away to starboard.
        let mut port = Sensors::default();
        port.horizontal[4] = 0.45;
        let (v, a) = g.horizontal_with(&port, Some((&m, [0.5, 0.0])));
        assert_eq!(v, [-0.5, 1.0]);
        assert!((a - 0.75).abs() < 1e-12);
        // To starboard: turning to port.
        let mut stbd = Sensors::default();
        stbd.horizontal[3] = 0.45;
        assert_eq!(
            g.horizontal_with(&stbd, Some((&m, [0.5, 0.0]))).0,
            [-0.5, -1.0]
        );
        // The stern sonar sees something within guard_side_clear: stop and turn away.
        let mut behind = port;
        behind.horizontal[AFT] = 1.4;
        assert_eq!(
            g.horizontal_with(&behind, Some((&m, [0.5, 0.0]))).0,
            [0.0, 1.0]
        );
        // So does a remembered echo in the lane astern that no beam sees now.
        let mut seen = Sensors::default();
        seen.horizontal[AFT] = 1.0;
        m.observe(&seen, [0.0, 0.0], g.memory, g.memory_step, 0.5);
        m.observe(&port, [0.0, 0.0], g.memory, g.memory_step, 0.5);
        assert_eq!(
            g.horizontal_with(&port, Some((&m, [0.5, 0.0]))).0,
            [0.0, 1.0]
        );
        // Without the memory only the stern sonar is read; off (0) it stops as before.
        let no_memory = Guard { memory: 0, ..g };
        assert_eq!(no_memory.horizontal(&port).0, [-0.5, 1.0]);
        let off = Guard {
            side_astern: 0.0,
            ..g
        };
        assert_eq!(off.horizontal(&port).0, [0.0, 1.0]);
        // The rule's activation is the side rule's, whatever the response.
        assert_eq!(g.horizontal(&port).1, off.horizontal(&port).1);
    }

    #[test]
    fn a_wall_alongside_is_no_danger_astern() {
        let g = with_memory();
        let mut m = EchoMemory::default();
        // Ahead along a wall 0.8 m to port: its echoes fall astern, outside the lane.
        let mut s = Sensors::default();
        s.horizontal[4] = 0.8;
        s.horizontal[2] = 0.8 / 40f64.to_radians().sin();
        for _ in 0..10 {
            m.observe(&s, [1.0, 0.0], g.memory, g.memory_step, 0.5);
        }
        assert!(m.points.iter().any(|p| p.x < -1.0));
        assert_eq!(g.horizontal_with(&s, Some((&m, [-1.0, 0.0]))).1, 0.0);
    }
}
