//! Model Exchange support: the same derivative function with a contact constraint, event
//! indicators for contacts, and time events at the sensor sample instants.
//!
//! Co-Simulation resolves contacts by projection after every RK4 sub-step. An ODE solver needs
//! the equivalent as a hybrid system:
//!
//! * **Entry** (state event): the clearance `distance − radius` to a pool face or an obstacle
//!   crosses zero. At the event the sphere is put on the surface, its inward normal velocity is
//!   removed, and the surface becomes *sliding*. A new contact counts once, exactly as in CS
//!   (it must first come clear by more than [`CONTACT_RELEASE`] to count again).
//! * **Sliding**: while sliding on a surface with outward normal n, the derivatives are
//!   constrained so that the normal velocity cannot become negative: the world acceleration's
//!   normal component is raised to `a_req = −κ·v_t²` when it is below (κ the curvature of the
//!   path of the sphere's centre: 0 on planes, 1/ρ beside a cylinder). The constraint can only
//!   push, never pull.
//! * **Exit** (state event): the free normal acceleration rises above `a_req`; the vehicle leaves
//!   the surface on its own.
//! * **Time events** at t0 + k·sensor_period: the sensors are sampled (same noise sequence as
//!   CS for the same seed).
//! * **Thruster dead zones**: the thrust target of a thruster jumps by `T·dz²` where its command
//!   crosses ±dead_zone. CS takes the band (reverse / inside / forward) from the command of the
//!   moment; here each thruster's band is a discrete mode held between events, the derivatives
//!   stay on the band's branch of the thrust map (smooth), and a state event fires when the
//!   wanted force leaves the band (command ±dead_zone ⇔ force `T_fwd·dz²` or `−T_rev·dz²`).
//!   `event_update` then takes the band from the command, as CS does at every evaluation.
//!   Without this, a set-point of 0 after motion (the PI controller's force hovering at the
//!   edge) made CVode shrink its step at every jump until it gave up.
//!
//! Indicators (19, positive = nothing happening): 0–5 the pool faces (entry clearance, or the
//! exit margin while sliding), 6 the smallest clearance to a non-sliding obstacle, 7 the exit
//! margin of a sliding obstacle, 8–13 and 14 the release margins `release − clearance` of the
//! faces and the obstacles still in contact, 15–18 the margin (N) of each thruster's wanted
//! force to the edges of its held band (port, starboard, vertical port, vertical starboard).

use crate::control::control;
use crate::dynamics::{derivatives, Drive, State};
use crate::geometry::{Obstacle, V3};
use crate::thrusters::Band;
use crate::vehicle::{sample_tolerance, Vehicle, CONTACT_RELEASE, NOT_COLLISIONS};

/// Number of event indicators.
pub const N_EVENT_INDICATORS: usize = 19;
/// Index of the first thruster band indicator (one per thruster follows); the ones before are
/// the contacts'.
pub const BAND_INDICATORS: usize = 15;

/// Clearance below which an entry event puts the vehicle on the surface (m).
const ENTRY_TOLERANCE: f64 = 1e-6;
/// A missed entry deeper than this makes `completed_integrator_step` ask for an event (m).
const PENETRATION_ALARM: f64 = 1e-4;

/// The geometry of one surface as seen from the sphere's centre.
#[derive(Clone, Copy, Debug)]
struct Surface {
    /// Distance of the sphere from the surface (m), negative when penetrating.
    clearance: f64,
    /// Outward unit normal (from the surface towards the vehicle).
    normal: V3,
    /// Curvature of the sphere centre's path along the surface (1/m).
    curvature: f64,
}

/// Velocity and acceleration in the world frame.
#[derive(Clone, Copy, Debug)]
struct Motion {
    vel: V3,
    acc: V3,
}

fn bits(mask: u64) -> impl Iterator<Item = usize> {
    (0..64).filter(move |b| mask & (1u64 << b) != 0)
}

impl Vehicle {
    fn n_surfaces(&self) -> usize {
        6 + self.scenario.obstacles.len()
    }

    fn position(&self) -> V3 {
        V3::new(self.state.x, self.state.y, self.state.z)
    }

    /// Surface `bit`: 0..6 the pool faces x−, x+, y−, y+, surface, bottom; 6 + j obstacle j.
    fn surface(&self, bit: usize, pos: &V3) -> Surface {
        let r = self.config.params.radius;
        let (lo, hi) = (self.scenario.pool.min, self.scenario.pool.max);
        let face = |d: f64, n: V3| Surface {
            clearance: d - r,
            normal: n,
            curvature: 0.0,
        };
        match bit {
            0 => face(pos.x - lo.x, V3::new(1.0, 0.0, 0.0)),
            1 => face(hi.x - pos.x, V3::new(-1.0, 0.0, 0.0)),
            2 => face(pos.y - lo.y, V3::new(0.0, 1.0, 0.0)),
            3 => face(hi.y - pos.y, V3::new(0.0, -1.0, 0.0)),
            4 => face(pos.z - lo.z, V3::new(0.0, 0.0, 1.0)),
            5 => face(hi.z - pos.z, V3::new(0.0, 0.0, -1.0)),
            _ => {
                let ob = &self.scenario.obstacles[bit - 6];
                let sd = ob.surface_distance(pos);
                let curvature = match ob {
                    Obstacle::Cylinder(c) if sd.normal.z == 0.0 => {
                        let rho = (pos.x - c.cx).hypot(pos.y - c.cy);
                        if rho > 0.0 {
                            1.0 / rho
                        } else {
                            0.0
                        }
                    }
                    _ => 0.0,
                };
                Surface {
                    clearance: sd.distance - r,
                    normal: sd.normal,
                    curvature,
                }
            }
        }
    }

    /// World-frame velocity and acceleration for the state and its derivative `d`.
    fn motion(s: &State, d: &State) -> Motion {
        let (sin, cos) = s.psi.sin_cos();
        let rot = |x: f64, y: f64, z: f64| V3::new(cos * x - sin * y, sin * x + cos * y, z);
        Motion {
            vel: rot(s.u, s.v, s.w),
            acc: rot(d.u - s.r * s.v, d.v + s.r * s.u, d.w),
        }
    }

    /// Normal acceleration the constraint must at least give: −κ·v_t² (horizontal tangential
    /// speed, which is the one that bends around a vertical cylinder).
    fn required_normal_acceleration(surf: &Surface, vel: &V3) -> f64 {
        if surf.curvature == 0.0 {
            return 0.0;
        }
        let vn = vel.x * surf.normal.x + vel.y * surf.normal.y;
        let vt2 = (vel.x * vel.x + vel.y * vel.y - vn * vn).max(0.0);
        -surf.curvature * vt2
    }

    /// Sets the model time (Model Exchange: the target moves with time).
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    /// The free derivative (no contact constraint) with the held thruster bands.
    fn free_derivatives(&self) -> State {
        derivatives(
            &self.coefficients,
            &self.state,
            &self.drive,
            Some(&self.bands),
        )
    }

    /// The force the onboard controller wants of each thruster now; `None` when the thrusters
    /// are commanded directly (constant commands: their bands cannot change between events).
    fn wanted_forces(&self) -> Option<[f64; 4]> {
        match &self.drive {
            Drive::Setpoints(sp) => {
                let s = &self.state;
                Some(control(&self.coefficients, sp, s.nu(), s.integ, None).wanted)
            }
            Drive::Commands(_) => None,
        }
    }

    /// The dead-zone band each thruster's command is in now (what CS uses at this state).
    fn current_bands(&self) -> Option<[Band; 4]> {
        let p = &self.config.params;
        self.wanted_forces()
            .map(|f| f.map(|f| Band::of_force(p, f)))
    }

    /// Takes the held dead-zone bands from the commands of the current state and drive (Model
    /// Exchange: at initialization and at events). Returns how many bands changed.
    pub fn update_bands(&mut self) -> usize {
        let Some(now) = self.current_bands() else {
            return 0;
        };
        let changed = now.iter().zip(&self.bands).filter(|(a, b)| a != b).count();
        self.bands = now;
        changed
    }

    /// The held dead-zone bands (Model Exchange).
    #[must_use]
    pub fn bands(&self) -> [Band; 4] {
        self.bands
    }

    /// The derivative of the continuous state under the current contact modes and the held
    /// thruster bands.
    #[must_use]
    pub fn me_derivatives(&self) -> State {
        let s = &self.state;
        let mut d = self.free_derivatives();
        if self.sliding == 0 {
            return d;
        }
        let pos = self.position();
        let Motion { mut vel, mut acc } = Self::motion(s, &d);
        for bit in bits(self.sliding) {
            let surf = self.surface(bit, &pos);
            let n = surf.normal;
            let a_req = Self::required_normal_acceleration(&surf, &vel);
            let vn = vel.dot(&n);
            if vn < 0.0 {
                vel -= n * vn;
            }
            let an = acc.dot(&n);
            if an < a_req {
                acc += n * (a_req - an);
            }
        }
        let (sin, cos) = s.psi.sin_cos();
        d.x = vel.x;
        d.y = vel.y;
        d.z = vel.z;
        d.u = cos * acc.x + sin * acc.y + s.r * s.v;
        d.v = -sin * acc.x + cos * acc.y - s.r * s.u;
        d.w = acc.z;
        d
    }

    /// Margin before leaving a sliding surface: `a_req − a_n` with the free dynamics.
    fn exit_margin(&self, surf: &Surface, free: &Motion) -> f64 {
        Self::required_normal_acceleration(surf, &free.vel) - free.acc.dot(&surf.normal)
    }

    /// The event indicators (see the module documentation); `z` has [`N_EVENT_INDICATORS`].
    pub fn event_indicators(&self, z: &mut [f64]) {
        let pos = self.position();
        let free = Self::motion(&self.state, &self.free_derivatives());
        let n_obstacles = self.scenario.obstacles.len();
        z.iter_mut().for_each(|v| *v = 1.0);
        for k in 0..6 {
            let surf = self.surface(k, &pos);
            z[k] = if self.sliding & (1 << k) != 0 {
                self.exit_margin(&surf, &free)
            } else {
                surf.clearance
            };
            if self.contacts & (1 << k) != 0 {
                z[8 + k] = CONTACT_RELEASE - surf.clearance;
            }
        }
        let (mut entry, mut exit, mut release) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for j in 0..n_obstacles {
            let bit = 6 + j;
            let surf = self.surface(bit, &pos);
            if self.sliding & (1 << bit) != 0 {
                exit = exit.min(self.exit_margin(&surf, &free));
            } else {
                entry = entry.min(surf.clearance);
            }
            if self.contacts & (1 << bit) != 0 {
                release = release.min(CONTACT_RELEASE - surf.clearance);
            }
        }
        for (i, v) in [(6, entry), (7, exit), (14, release)] {
            if v.is_finite() {
                z[i] = v;
            }
        }
        if let Some(wanted) = self.wanted_forces() {
            let p = &self.config.params;
            for i in 0..4 {
                z[BAND_INDICATORS + i] = self.bands[i].margin(p, wanted[i]);
            }
        }
    }

    /// Handles the events due at the current time: contact entries and exits, releases, and
    /// the sensor sample. Returns whether the continuous state changed and the next time event.
    pub fn event_update(&mut self) -> (bool, f64) {
        let mut changed = false;
        // Entries: put the sphere on the surface and remove its inward velocity. A sphere at
        // the surface that moves and accelerates away (just after an exit) is not an entry.
        for bit in 0..self.n_surfaces() {
            if self.sliding & (1 << bit) != 0 {
                continue;
            }
            let pos = self.position();
            let surf = self.surface(bit, &pos);
            if surf.clearance > ENTRY_TOLERANCE {
                continue;
            }
            if surf.clearance >= 0.0 {
                let free = Self::motion(&self.state, &self.free_derivatives());
                if free.vel.dot(&surf.normal) >= 0.0 && self.exit_margin(&surf, &free) <= 0.0 {
                    continue;
                }
            }
            let n = surf.normal;
            let s = &mut self.state;
            let p = pos - n * surf.clearance;
            let (sin, cos) = s.psi.sin_cos();
            let mut vel = V3::new(s.u * cos - s.v * sin, s.u * sin + s.v * cos, s.w);
            let vn = vel.dot(&n);
            if vn < 0.0 {
                vel -= n * vn;
            }
            (s.x, s.y, s.z) = (p.x, p.y, p.z);
            (s.u, s.v, s.w) = (vel.x * cos + vel.y * sin, -vel.x * sin + vel.y * cos, vel.z);
            self.sliding |= 1 << bit;
            if self.contacts & (1 << bit) == 0 {
                self.contacts |= 1 << bit;
                if NOT_COLLISIONS & (1 << bit) == 0 {
                    self.collisions += 1;
                }
            }
            changed = true;
        }
        // Exits: the free dynamics take the vehicle off the surface.
        let pos = self.position();
        let free = Self::motion(&self.state, &self.free_derivatives());
        for bit in bits(self.sliding) {
            if self.exit_margin(&self.surface(bit, &pos), &free) <= 0.0 {
                self.sliding &= !(1 << bit);
            }
        }
        // Releases: clear by more than the release distance.
        for bit in bits(self.contacts & !self.sliding) {
            if self.surface(bit, &pos).clearance > CONTACT_RELEASE {
                self.contacts &= !(1 << bit);
            }
        }
        // The thruster bands of the (possibly repaired) state and the set-points now in force.
        self.update_bands();
        // The sensor sample due now (at most one; later ones are time events of their own).
        // In elapsed time, as `Vehicle::step`: the tolerance does not grow with the time.
        let period = self.config.sensor_period;
        let elapsed = self.time - self.t0;
        let eps = sample_tolerance(period, elapsed);
        if self.next_sample as f64 * period <= elapsed + eps {
            self.sample_sensors(elapsed);
            self.next_sample = ((elapsed + eps) / period).floor().max(0.0) as u64 + 1;
        }
        (changed, self.t0 + self.next_sample as f64 * period)
    }

    /// `true` when the importer should enter event mode at the end of an integrator step: the
    /// solver has carried the sphere into a surface without an entry event, or a thruster's
    /// held band is not the band of its command (a missed crossing, or inputs changed without
    /// an event); `event_update` repairs both.
    #[must_use]
    pub fn needs_event(&self) -> bool {
        self.penetration_detected() || self.current_bands().is_some_and(|b| b != self.bands)
    }

    /// `true` when the solver has carried the sphere into a surface without an entry event
    /// (the importer should then enter event mode so that `event_update` repairs it).
    #[must_use]
    pub fn penetration_detected(&self) -> bool {
        let pos = self.position();
        (0..self.n_surfaces()).any(|bit| {
            self.sliding & (1 << bit) == 0 && self.surface(bit, &pos).clearance < -PENETRATION_ALARM
        })
    }
}
