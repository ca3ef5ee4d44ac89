//! The vehicle simulator: state, parameters, scenario, time, sensors and contacts.

use std::sync::Arc;

use crate::control::Setpoints;
use crate::dynamics::{Drive, State};
use crate::geometry::V3;
use crate::params::{Coefficients, VehicleParams};
use crate::rk4::rk4_step;
use crate::rng::NoiseRng;
use crate::scenario::Scenario;
use crate::sensors::{self, SensorReadings};
use crate::thrusters::{Band, VERT_PORT, VERT_STBD};

/// A contact ends when the clearance grows beyond this (m); a new contact then counts again.
pub const CONTACT_RELEASE: f64 = 0.01;

/// Contact bits (as in `Vehicle::contacts`) that are not collisions: the water surface (bit 4).
/// The vehicle is positively buoyant and rests there; touching the surface from below hits
/// nothing, no sensor can see it (the sonars look horizontally and down) and no behavior is
/// meant to avoid it. Walls, the bottom and obstacles are collisions.
pub const NOT_COLLISIONS: u64 = 1 << 4;

/// Simulation settings besides the physical parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleConfig {
    pub params: VehicleParams,
    /// Internal RK4 step (s).
    pub internal_step: f64,
    /// Sensors are sampled at t0 + k·sensor_period (s) and held in between.
    pub sensor_period: f64,
    /// Seed of the noise generator.
    pub seed: i32,
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            params: VehicleParams::default(),
            internal_step: 0.01,
            sensor_period: 1.0,
            seed: 0,
        }
    }
}

impl VehicleConfig {
    pub fn validate(&self) -> Result<(), String> {
        self.params.validate()?;
        if !(self.internal_step > 0.0 && self.internal_step.is_finite()) {
            return Err(format!(
                "internal_step must be positive, got {}",
                self.internal_step
            ));
        }
        if !(self.sensor_period > 0.0 && self.sensor_period.is_finite()) {
            return Err(format!(
                "sensor_period must be positive, got {}",
                self.sensor_period
            ));
        }
        Ok(())
    }
}

/// Everything that changes during a simulation; restoring it continues bit-identically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleSnapshot {
    pub state: State,
    pub t0: f64,
    pub time: f64,
    pub drive: Drive,
    pub rng_word_pos: u128,
    pub sensors: SensorReadings,
    pub next_sample: u64,
    pub contacts: u64,
    pub collisions: u32,
    pub sliding: u64,
    pub bands: [Band; 4],
}

/// The URIS vehicle in its pool.
#[derive(Clone, Debug)]
pub struct Vehicle {
    pub(crate) config: VehicleConfig,
    pub(crate) coefficients: Coefficients,
    pub(crate) scenario: Arc<Scenario>,
    pub(crate) state: State,
    pub(crate) t0: f64,
    pub(crate) time: f64,
    pub(crate) drive: Drive,
    pub(crate) rng: NoiseRng,
    pub(crate) sensors: SensorReadings,
    /// Index k of the next sensor sample, taken at t0 + k·sensor_period.
    pub(crate) next_sample: u64,
    /// Bit i set: in contact with surface i (0..6 the pool faces x−, x+, y−, y+, surface,
    /// bottom; 6 + j obstacle j).
    pub(crate) contacts: u64,
    pub(crate) collisions: u32,
    /// Model Exchange only: surfaces (bits as in `contacts`) the vehicle slides on, held by a
    /// contact constraint in the derivatives (see `exchange`).
    pub(crate) sliding: u64,
    /// Model Exchange only: the dead-zone band of each thruster, a discrete mode held between
    /// events (see `exchange`). Co-Simulation takes the band from the command of the moment.
    pub(crate) bands: [Band; 4],
}

impl Vehicle {
    /// A vehicle at the scenario's initial pose at time `t0`, at rest and in trim (the vertical
    /// thrusters already balance the buoyancy), with the first sensor sample taken.
    pub fn new(config: VehicleConfig, scenario: Arc<Scenario>, t0: f64) -> Result<Self, String> {
        config.validate()?;
        if !t0.is_finite() {
            return Err(format!("start time must be finite, got {t0}"));
        }
        let p = &config.params;
        let mut state = State {
            x: scenario.start_position.x,
            y: scenario.start_position.y,
            z: scenario.start_position.z,
            psi: scenario.start_heading,
            ..State::default()
        };
        state.thrust[VERT_PORT] = 0.5 * p.buoyancy_margin;
        state.thrust[VERT_STBD] = 0.5 * p.buoyancy_margin;
        let mut v = Self {
            rng: NoiseRng::new(config.seed),
            coefficients: Coefficients::new(&config.params),
            config,
            scenario,
            state,
            t0,
            time: t0,
            drive: Drive::Setpoints(Setpoints::default()),
            sensors: SensorReadings {
                sonar: [0.0; sensors::N_SONARS],
                target_visible: false,
                target_body: [0.0; 3],
            },
            next_sample: 0,
            contacts: 0,
            collisions: 0,
            sliding: 0,
            bands: [Band::Inside; 4],
        };
        // Start outside every surface; touching at the start is not a collision.
        v.resolve_contacts();
        v.collisions = 0;
        v.sample_sensors(t0);
        v.next_sample = 1;
        v.update_bands();
        Ok(v)
    }

    #[must_use]
    pub fn config(&self) -> &VehicleConfig {
        &self.config
    }
    #[must_use]
    pub fn scenario(&self) -> &Arc<Scenario> {
        &self.scenario
    }
    #[must_use]
    pub fn state(&self) -> &State {
        &self.state
    }
    /// Replaces the continuous state (e.g. by a Model Exchange solver).
    pub fn set_state(&mut self, s: State) {
        self.state = s;
    }
    #[must_use]
    pub fn time(&self) -> f64 {
        self.time
    }
    #[must_use]
    pub fn start_time(&self) -> f64 {
        self.t0
    }
    #[must_use]
    pub fn drive(&self) -> Drive {
        self.drive
    }
    /// Normal operation: the onboard controller follows these set-points.
    pub fn set_setpoints(&mut self, sp: Setpoints) {
        self.drive = Drive::Setpoints(sp);
    }
    /// Bypass the controller and command the thrusters directly.
    pub fn set_commands(&mut self, c: [f64; 4]) {
        self.drive = Drive::Commands(c);
    }
    /// The latest sensor sample.
    #[must_use]
    pub fn sensors(&self) -> &SensorReadings {
        &self.sensors
    }
    /// Number of contacts so far (a contact counts once, however long it lasts).
    #[must_use]
    pub fn collisions(&self) -> u32 {
        self.collisions
    }
    /// The target's world position at the current time.
    #[must_use]
    pub fn target_position(&self) -> V3 {
        self.scenario.target.position_at(self.time - self.t0)
    }

    #[must_use]
    pub fn snapshot(&self) -> VehicleSnapshot {
        VehicleSnapshot {
            state: self.state,
            t0: self.t0,
            time: self.time,
            drive: self.drive,
            rng_word_pos: self.rng.word_pos(),
            sensors: self.sensors,
            next_sample: self.next_sample,
            contacts: self.contacts,
            collisions: self.collisions,
            sliding: self.sliding,
            bands: self.bands,
        }
    }

    pub fn restore(&mut self, s: &VehicleSnapshot) {
        self.state = s.state;
        self.t0 = s.t0;
        self.time = s.time;
        self.drive = s.drive;
        self.rng = NoiseRng::at_position(self.config.seed, s.rng_word_pos);
        self.sensors = s.sensors;
        self.next_sample = s.next_sample;
        self.contacts = s.contacts;
        self.collisions = s.collisions;
        self.sliding = s.sliding;
        self.bands = s.bands;
    }

    /// Advances from communication point `t` to `t + h`: RK4 sub-steps of about the internal
    /// step (round(length / internal_step) of them per interval, the last ending exactly on the
    /// interval's end), split at the sensor sample instants t0 + k·sensor_period that fall in
    /// (t, t + h], with contacts resolved after every sub-step.
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(format!(
                "step from t = {t} with h = {h}: need finite t and h > 0"
            ));
        }
        let end = t + h;
        let eps = 1e-9 * end.abs().max(1.0);
        let period = self.config.sensor_period;
        // A master that starts the step later than where the vehicle stopped skips the samples
        // in between.
        let first = ((t - self.t0) / period - 1e-9).ceil().max(0.0) as u64;
        self.next_sample = self.next_sample.max(first);
        let mut cur = t;
        loop {
            let ts = self.t0 + self.next_sample as f64 * period;
            if ts > end + eps {
                break;
            }
            let to = ts.clamp(cur, end);
            self.integrate(cur, to);
            cur = to;
            self.sample_sensors(cur);
            self.next_sample += 1;
        }
        self.integrate(cur, end);
        self.time = end;
        Ok(())
    }

    fn integrate(&mut self, a: f64, b: f64) {
        let len = b - a;
        if len <= 1e-12 * b.abs().max(1.0) {
            return;
        }
        let n = ((len / self.config.internal_step).round() as u64).max(1);
        let c = self.coefficients;
        let drive = self.drive;
        let mut ta = a;
        for i in 1..=n {
            let tb = if i == n {
                b
            } else {
                a + i as f64 * len / n as f64
            };
            self.state = flush_subnormals(rk4_step(&c, &self.state, &drive, tb - ta));
            self.resolve_contacts();
            ta = tb;
        }
        self.time = b;
    }

    pub(crate) fn sample_sensors(&mut self, t: f64) {
        let pos = V3::new(self.state.x, self.state.y, self.state.z);
        let target = self.scenario.target.position_at(t - self.t0);
        self.sensors = sensors::sample(
            &self.config.params,
            &self.scenario,
            &pos,
            self.state.psi,
            &target,
            &mut self.rng,
        );
    }

    /// Keeps the sphere inside the pool and outside every obstacle: a penetrating sphere is
    /// moved back along the surface normal and loses its inward velocity component. Obstacles
    /// are resolved first, the pool faces last, so the pool is never left.
    fn resolve_contacts(&mut self) {
        let r = self.config.params.radius;
        let release = r + CONTACT_RELEASE;
        let sc = &*self.scenario;
        let s = &mut self.state;
        let mut pos = V3::new(s.x, s.y, s.z);
        let (sin, cos) = s.psi.sin_cos();
        let mut vel: Option<V3> = None;
        let mut touching = 0u64;
        let contacts = self.contacts;
        let mut touch = |bit: u64, dist: f64, normal: V3, pos: &mut V3| {
            let bit = 1u64 << bit;
            if dist < r {
                let v = vel.get_or_insert_with(|| {
                    V3::new(s.u * cos - s.v * sin, s.u * sin + s.v * cos, s.w)
                });
                *pos += normal * (r - dist);
                let vn = v.dot(&normal);
                if vn < 0.0 {
                    *v -= normal * vn;
                }
                touching |= bit;
            } else if dist < release {
                touching |= bit & contacts;
            }
        };
        // Obstacles first (bits 6 + j), then the pool faces (bits 0..6), so the pool is never left.
        for (j, ob) in sc.obstacles.iter().enumerate() {
            if !ob.far_from(&pos, release) {
                let sd = ob.surface_distance(&pos);
                touch(6 + j as u64, sd.distance, sd.normal, &mut pos);
            }
        }
        let (lo, hi) = (sc.pool.min, sc.pool.max);
        touch(0, pos.x - lo.x, V3::new(1.0, 0.0, 0.0), &mut pos);
        touch(1, hi.x - pos.x, V3::new(-1.0, 0.0, 0.0), &mut pos);
        touch(2, pos.y - lo.y, V3::new(0.0, 1.0, 0.0), &mut pos);
        touch(3, hi.y - pos.y, V3::new(0.0, -1.0, 0.0), &mut pos);
        touch(4, pos.z - lo.z, V3::new(0.0, 0.0, 1.0), &mut pos);
        touch(5, hi.z - pos.z, V3::new(0.0, 0.0, -1.0), &mut pos);
        self.collisions += (touching & !self.contacts & !NOT_COLLISIONS).count_ones();
        self.contacts = touching;
        if let Some(v) = vel {
            s.x = pos.x;
            s.y = pos.y;
            s.z = pos.z;
            s.u = v.x * cos + v.y * sin;
            s.v = -v.x * sin + v.y * cos;
            s.w = v.z;
        }
    }
}

/// A velocity or thrust lag decaying to rest shrinks geometrically and would settle on a subnormal
/// number (for x ← k·x with k > ½ the last ulps are a fixed point), where x86 arithmetic is up to
/// 100 times slower: an idle vehicle made whole episodes 10 times slower. Subnormal components
/// (|x| < 2.2e-308) are set to 0; nothing larger changes.
#[inline]
fn flush_subnormals(s: State) -> State {
    let mut a = s.to_array();
    if a.iter().any(|v| v.is_subnormal()) {
        for v in &mut a {
            if v.is_subnormal() {
                *v = 0.0;
            }
        }
        return State::from_array(&a);
    }
    s
}
