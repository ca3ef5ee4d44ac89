//! The vehicle simulator: state, parameters, scenario, time, sensors and contacts.

use state_codec::Short;
use std::cell::Cell;
use std::sync::Arc;

use crate::control::Setpoints;
use crate::dynamics::{Drive, PreparedDrive, State};
use crate::geometry::V3;
use crate::params::{Coefficients, ParamError, VehicleParams};
use crate::rk4::rk4_step_free;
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

/// Smallest `internal_step` and `sensor_period` (s). Anything positive used to be accepted, and
/// 1e-300 made a step never return.
pub const MIN_PERIOD: f64 = 1e-6;

/// Most RK4 sub-steps plus sensor samples one call of [`Vehicle::step`] may take (about 2 s of
/// work); a longer step is an error that names a shorter one.
pub const MAX_WORK_PER_STEP: f64 = 1e7;

/// Why [`Vehicle::step`] refused an interval (the vehicle is left as it was).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The start time is not finite or the step size is not a positive finite number.
    #[error("step from t = {} with h = {}: need finite t and h > 0", Short(*.t), Short(*.h))]
    Interval { t: f64, h: f64 },
    /// The step takes more than [`MAX_WORK_PER_STEP`] sub-steps and sensor samples.
    #[error(
        "a step of {} s takes {work:.3e} RK4 sub-steps and sensor samples (internal_step \
         {internal_step} s, sensor_period {sensor_period} s), more than the {max:.0e} \
         allowed per step: use shorter communication steps",
        Short(*.h),
        max = MAX_WORK_PER_STEP
    )]
    TooMuchWork {
        h: f64,
        work: f64,
        internal_step: f64,
        sensor_period: f64,
    },
    /// The elapsed time at the end of the step is too large to resolve the internal step.
    #[error(
        "{} s after the start the time no longer resolves internal_step \
         {internal_step} s and sensor_period {sensor_period} s",
        Short(*.elapsed)
    )]
    Unresolved {
        elapsed: f64,
        internal_step: f64,
        sensor_period: f64,
    },
}

/// Distance from `x` to the next larger double: the resolution of a time near `x`.
fn ulp(x: f64) -> f64 {
    let a = x.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

/// Tolerance when comparing a sensor sample instant with a time: a billionth of the period,
/// plus the rounding of the time itself. It depends on the elapsed time only through its
/// rounding, so the work of a step does not grow with the time.
pub(crate) fn sample_tolerance(period: f64, elapsed: f64) -> f64 {
    1e-9 * period + 4.0 * ulp(elapsed)
}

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

/// Why a vehicle cannot be made: its configuration or its start time (the text is the
/// message the FMU face logs).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error(transparent)]
    Param(#[from] ParamError),
    /// `internal_step` or `sensor_period` below [`MIN_PERIOD`] or not finite.
    #[error("{name} must be at least {min} s and finite, got {}", Short(*.value), min = MIN_PERIOD)]
    Period { name: &'static str, value: f64 },
    #[error("start time must be finite, got {}", Short(*.0))]
    StartTime(f64),
}

/// Why a [`VehicleSnapshot`] is not a state this vehicle can be in; `reason` says what is
/// wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("vehicle state corrupt: {reason}")]
pub struct SnapshotError {
    pub reason: String,
}

impl VehicleConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.params.validate()?;
        Self::check_period("internal_step", self.internal_step)?;
        Self::check_period("sensor_period", self.sensor_period)
    }

    /// `internal_step` and `sensor_period` are finite and at least [`MIN_PERIOD`].
    pub fn check_period(name: &'static str, value: f64) -> Result<(), ConfigError> {
        if value >= MIN_PERIOD && value.is_finite() {
            Ok(())
        } else {
            Err(ConfigError::Period { name, value })
        }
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
    /// (elapsed time, target position) of the last [`Vehicle::target_position`].
    target_cache: Cell<(f64, V3)>,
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
    pub fn new(
        config: VehicleConfig,
        scenario: Arc<Scenario>,
        t0: f64,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        if !t0.is_finite() {
            return Err(ConfigError::StartTime(t0));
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
            target_cache: Cell::new((f64::NAN, V3::zeros())),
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
        v.resolve_contacts(v.state.psi.sin_cos());
        v.collisions = 0;
        v.sample_sensors(0.0);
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
        self.target_at(self.time - self.t0)
    }

    /// The target's position `elapsed` seconds after the start. The sensor sample at the end
    /// of a step and an importer's reads of the three coordinates ask for the same time: the
    /// path is evaluated once per time (the cache is keyed by the elapsed time).
    fn target_at(&self, elapsed: f64) -> V3 {
        let (at, pos) = self.target_cache.get();
        if at.to_bits() == elapsed.to_bits() {
            return pos;
        }
        let pos = self.scenario.target.position_at(elapsed);
        self.target_cache.set((elapsed, pos));
        pos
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

    /// Checks that `s` is a state this vehicle (its configuration and scenario) can be in:
    /// finite numbers, time not before the start, the sample counter near the time, contact
    /// bits only for surfaces that exist, sliding only on surfaces in contact, sensor readings
    /// in range. A corrupt state is an error here, not a panic later.
    pub fn check_snapshot(&self, s: &VehicleSnapshot) -> Result<(), SnapshotError> {
        let bad = |reason: String| Err(SnapshotError { reason });
        if let Some(i) = s.state.to_array().iter().position(|v| !v.is_finite()) {
            return bad(format!("state component {i} is not finite"));
        }
        if !(s.t0.is_finite() && s.time.is_finite() && s.time >= s.t0) {
            return bad(format!("time {} with start time {}", s.time, s.t0));
        }
        let drive: &[f64] = match &s.drive {
            Drive::Setpoints(sp) => &[sp.u, sp.w, sp.r],
            Drive::Commands(c) => c,
        };
        if drive.iter().any(|v| !v.is_finite()) {
            return bad("a set-point or command is not finite".into());
        }
        if s.rng_word_pos >> 68 != 0 {
            return bad(format!("noise stream position {}", s.rng_word_pos));
        }
        let max_range = self.config.params.sonar_max_range;
        if let Some(r) = s
            .sensors
            .sonar
            .iter()
            .find(|r| !(0.0..=max_range).contains(*r))
        {
            return bad(format!("sonar reading {r} outside 0..={max_range}"));
        }
        if s.sensors.target_body.iter().any(|v| !v.is_finite()) {
            return bad("camera reading is not finite".into());
        }
        let due = (s.time - s.t0) / self.config.sensor_period;
        if s.next_sample == 0 || (s.next_sample as f64 - due).abs() > 2.0 {
            return bad(format!(
                "next sensor sample {} at {} sample periods",
                s.next_sample, due
            ));
        }
        let surfaces = 6 + self.scenario.obstacles.len();
        let valid = if surfaces >= 64 {
            u64::MAX
        } else {
            (1u64 << surfaces) - 1
        };
        if s.contacts & !valid != 0 || s.sliding & !valid != 0 {
            return bad(format!(
                "contact bits {:#x} / sliding bits {:#x} for {surfaces} surfaces",
                s.contacts, s.sliding
            ));
        }
        if s.sliding & !s.contacts != 0 {
            return bad(format!(
                "sliding bits {:#x} outside the contact bits {:#x}",
                s.sliding, s.contacts
            ));
        }
        Ok(())
    }

    /// Continues from `s` (see [`Vehicle::check_snapshot`]; an invalid one changes nothing).
    pub fn restore(&mut self, s: &VehicleSnapshot) -> Result<(), SnapshotError> {
        self.check_snapshot(s)?;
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
        Ok(())
    }

    /// Advances from communication point `t` to `t + h`: RK4 sub-steps of about the internal
    /// step (round(length / internal_step) of them per interval, the last ending exactly on the
    /// interval's end), split at the sensor sample instants t0 + k·sensor_period that fall in
    /// (t, t + h], with contacts resolved after every sub-step.
    ///
    /// The arithmetic is in the time elapsed since the start t0 (the dynamics do not depend on
    /// the absolute time), so a start at 1e15 s steps like a start at 0, and the work of a
    /// step depends on h only; more than [`MAX_WORK_PER_STEP`] sub-steps and samples, or an
    /// elapsed time too large to resolve the internal step, is an error.
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), StepError> {
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(StepError::Interval { t, h });
        }
        let (dt, period) = (self.config.internal_step, self.config.sensor_period);
        let work = h / dt + h / period;
        if work > MAX_WORK_PER_STEP {
            return Err(StepError::TooMuchWork {
                h,
                work: work.ceil(),
                internal_step: dt,
                sensor_period: period,
            });
        }
        let end = t + h;
        // Elapsed times; with t0 = 0 they are the times themselves, bit for bit.
        let (start, stop) = (t - self.t0, end - self.t0);
        if ulp(stop) > 1e-6 * dt.min(period) {
            return Err(StepError::Unresolved {
                elapsed: stop,
                internal_step: dt,
                sensor_period: period,
            });
        }
        let eps = sample_tolerance(period, stop);
        // A master that starts the step later than where the vehicle stopped skips the samples
        // in between.
        let first = (start / period - 1e-9).ceil().max(0.0) as u64;
        self.next_sample = self.next_sample.max(first);
        let mut cur = start;
        loop {
            let ts = self.next_sample as f64 * period;
            if ts > stop + eps {
                break;
            }
            let to = ts.clamp(cur, stop);
            self.integrate(cur, to);
            cur = to;
            self.sample_sensors(cur);
            self.next_sample += 1;
        }
        self.integrate(cur, stop);
        self.time = end;
        Ok(())
    }

    /// RK4 sub-steps over the elapsed-time interval (a, b].
    fn integrate(&mut self, a: f64, b: f64) {
        self.integrate_with(a, b, true);
    }

    /// [`Vehicle::integrate`]; `skip`: skip the contact check while the clearance lasts (the
    /// tests compare with `false`, a check after every sub-step).
    fn integrate_with(&mut self, a: f64, b: f64, skip: bool) {
        let len = b - a;
        if len <= 1e-12 * b.abs().max(1.0) {
            return;
        }
        let n = ((len / self.config.internal_step).round() as u64).max(1);
        let c = self.coefficients;
        let drive = PreparedDrive::new(&c, &self.drive);
        // (sin ψ, cos ψ) of the current state: by libm at the interval's start and every
        // `RESYNC` sub-steps, carried from sub-step to sub-step by rotation in between.
        const RESYNC: u64 = 256;
        let mut sin_cos = self.state.psi.sin_cos();
        // Clearance: how far the sphere may still move (in each coordinate, summed over the
        // sub-steps since the contact check last found it free of every surface) before that
        // check could find anything; until then the check is skipped, with the same outcome.
        let mut clearance = f64::NEG_INFINITY;
        let mut ta = a;
        for i in 1..=n {
            let tb = if i == n {
                b
            } else {
                a + i as f64 * len / n as f64
            };
            let before = self.state;
            let (next, sc) = rk4_step_free(&c, &before, &drive, sin_cos, tb - ta);
            self.state = settle_velocities(next);
            sin_cos = if i % RESYNC == 0 {
                self.state.psi.sin_cos()
            } else {
                sc
            };
            let s = &self.state;
            clearance -= (s.x - before.x)
                .abs()
                .max((s.y - before.y).abs())
                .max((s.z - before.z).abs());
            if clearance <= 0.0 || !skip {
                clearance = self.resolve_contacts(sin_cos);
            }
            ta = tb;
        }
        self.state = flush_subnormals(self.state);
    }

    /// Samples the sensors at `elapsed` seconds after the start.
    pub(crate) fn sample_sensors(&mut self, elapsed: f64) {
        let pos = V3::new(self.state.x, self.state.y, self.state.z);
        let target = self.target_at(elapsed);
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
    /// are resolved first, the pool faces last, so the pool is never left. `sin_cos` is
    /// (sin ψ, cos ψ) of the current heading, which is not changed here.
    ///
    /// Returns the clearance: when the sphere is free of every surface, how far it may move
    /// (at most that much in each coordinate) before the broad phase could find one within
    /// reach, less a margin for rounding; else −∞ (check again after the next sub-step).
    fn resolve_contacts(&mut self, (sin, cos): (f64, f64)) -> f64 {
        let r = self.config.params.radius;
        let release = r + CONTACT_RELEASE;
        let sc = &*self.scenario;
        let s = &mut self.state;
        let mut pos = V3::new(s.x, s.y, s.z);
        let (lo, hi) = (sc.pool.min, sc.pool.max);
        // Broad phase: away from every face and every obstacle's box nothing can touch; the
        // distances are the narrow phase's own, so the decision is the same.
        let faces = [
            pos.x - lo.x,
            hi.x - pos.x,
            pos.y - lo.y,
            hi.y - pos.y,
            pos.z - lo.z,
            hi.z - pos.z,
        ];
        if faces.iter().all(|&d| d >= release)
            && sc.obstacles.iter().all(|ob| ob.far_from(&pos, release))
        {
            self.contacts = 0;
            let faces_slack = faces.iter().fold(f64::INFINITY, |m, &d| m.min(d - release));
            let slack = sc
                .obstacles
                .iter()
                .fold(faces_slack, |m, ob| m.min(ob.far_slack(&pos, release)));
            // The broad phase's comparisons after a move of δ ≤ slack − margin are the same:
            // the margin covers the rounding of the distances and of the summed moves.
            return slack - CLEARANCE_MARGIN;
        }
        // The world velocity, computed at the first penetration.
        let mut vel: Option<V3> = None;
        let mut touching = 0u64;
        let contacts = self.contacts;
        // `axis`: the normal is that axis of the world frame, ±1 there and +0 elsewhere. Then
        // the inward speed `v·n` is `v[a]·n[a]` (the same number when it is not 0, and at 0
        // nothing changes either way), and `v − n (v·n)` is exactly +0 at `a` and `v + 0`
        // elsewhere (`v − (−0)`, which turns −0 into +0): the same numbers as the general
        // formula without its products on the dependency chain.
        let mut touch = |bit: u64, dist: f64, normal: V3, axis: Option<usize>, pos: &mut V3| {
            let bit = 1u64 << bit;
            if dist < r {
                let v = vel.get_or_insert_with(|| {
                    V3::new(s.u * cos - s.v * sin, s.u * sin + s.v * cos, s.w)
                });
                *pos += normal * (r - dist);
                match axis {
                    Some(a) => {
                        if v[a] * normal[a] < 0.0 {
                            for i in 0..3 {
                                v[i] = if i == a { 0.0 } else { v[i] + 0.0 };
                            }
                        }
                    }
                    None => {
                        let vn = v.dot(&normal);
                        if vn < 0.0 {
                            *v -= normal * vn;
                        }
                    }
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
                touch(6 + j as u64, sd.distance, sd.normal, None, &mut pos);
            }
        }
        touch(0, pos.x - lo.x, V3::new(1.0, 0.0, 0.0), Some(0), &mut pos);
        touch(1, hi.x - pos.x, V3::new(-1.0, 0.0, 0.0), Some(0), &mut pos);
        touch(2, pos.y - lo.y, V3::new(0.0, 1.0, 0.0), Some(1), &mut pos);
        touch(3, hi.y - pos.y, V3::new(0.0, -1.0, 0.0), Some(1), &mut pos);
        touch(4, pos.z - lo.z, V3::new(0.0, 0.0, 1.0), Some(2), &mut pos);
        touch(5, hi.z - pos.z, V3::new(0.0, 0.0, -1.0), Some(2), &mut pos);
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
        f64::NEG_INFINITY
    }
}

/// Margin (m) of the contact check's clearance for the rounding of its distances and moves
/// (which are below 1e-13 m in a pool of tens of metres).
const CLEARANCE_MARGIN: f64 = 1e-9;

/// Velocities (m/s, rad/s) below 2⁻⁴⁸⁰ (3.2e-145) are set to 0 after every sub-step. A
/// velocity with nothing to sustain it decays geometrically (sway while running straight, the
/// yaw rate of a vehicle pinned in a corner with both horizontal thrusters saturated), and
/// once it is below about 1e-154 its square in the damping is subnormal, where x86 arithmetic
/// is up to a hundred times slower, for every sub-step until [`flush_subnormals`] at the end
/// of the interval (which may be long) and again in the next. Above the threshold, every
/// product of two velocities and a coefficient of the model is a normal number. Nothing
/// physical is lost: 1e-145 m/s is a metre in 10¹³⁷ years. The sign of the zero is kept.
pub const NEGLIGIBLE_VELOCITY: f64 = f64::from_bits((1023 - 480) << 52);

#[inline(always)]
fn settle_velocities(mut s: State) -> State {
    for v in [&mut s.u, &mut s.v, &mut s.w, &mut s.r] {
        if v.abs() < NEGLIGIBLE_VELOCITY {
            *v = 0.0f64.copysign(*v);
        }
    }
    s
}

/// A velocity or thrust lag decaying to rest shrinks geometrically and would settle on a subnormal
/// number (for x ← k·x with k > ½ the last ulps are a fixed point), where x86 arithmetic is up to
/// 100 times slower: an idle vehicle made whole episodes 10 times slower. Subnormal components
/// (|x| < 2.2e-308) are set to 0; nothing larger changes. Done once per interval of sub-steps
/// (at most a sensor period): a component that decays into the subnormals in an interval is
/// slow for the rest of it, and 0 after it.
#[inline]
fn flush_subnormals(s: State) -> State {
    // `is_subnormal` without its classification: 0 < |x| < f64::MIN_POSITIVE (false for NaN).
    let sub = |v: f64| (v.abs() < f64::MIN_POSITIVE) & (v != 0.0);
    let mut a = s.to_array();
    if a.iter().fold(false, |any, &v| any | sub(v)) {
        for v in &mut a {
            if sub(*v) {
                *v = 0.0;
            }
        }
        return State::from_array(&a);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contact resolution as it was before its broad phase: every obstacle's box test and
    /// every face, with the heading's sine and cosine always computed.
    fn resolve_contacts_reference(v: &mut Vehicle) {
        let r = v.config.params.radius;
        let release = r + CONTACT_RELEASE;
        let sc = &*v.scenario;
        let s = &mut v.state;
        let mut pos = V3::new(s.x, s.y, s.z);
        let (sin, cos) = s.psi.sin_cos();
        let mut vel: Option<V3> = None;
        let mut touching = 0u64;
        let contacts = v.contacts;
        let mut touch = |bit: u64, dist: f64, normal: V3, pos: &mut V3| {
            let bit = 1u64 << bit;
            if dist < r {
                let w = vel.get_or_insert_with(|| {
                    V3::new(s.u * cos - s.v * sin, s.u * sin + s.v * cos, s.w)
                });
                *pos += normal * (r - dist);
                let vn = w.dot(&normal);
                if vn < 0.0 {
                    *w -= normal * vn;
                }
                touching |= bit;
            } else if dist < release {
                touching |= bit & contacts;
            }
        };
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
        v.collisions += (touching & !v.contacts & !NOT_COLLISIONS).count_ones();
        v.contacts = touching;
        if let Some(w) = vel {
            s.x = pos.x;
            s.y = pos.y;
            s.z = pos.z;
            s.u = w.x * cos + w.y * sin;
            s.v = -w.x * sin + w.y * cos;
            s.w = w.z;
        }
    }

    #[test]
    fn contacts_with_the_broad_phase_are_the_reference_contacts() {
        let mut v =
            Vehicle::new(VehicleConfig::default(), Scenario::default_shared(), 0.0).unwrap();
        let (lo, hi) = (v.scenario.pool.min, v.scenario.pool.max);
        // Points near every surface: the pool's faces and corners, each obstacle's box.
        let mut boxes = vec![(lo, hi)];
        for ob in &v.scenario.obstacles {
            boxes.push(match ob {
                crate::geometry::Obstacle::Box(b) => (b.min, b.max),
                crate::geometry::Obstacle::Cylinder(c) => (
                    V3::new(c.cx - c.radius, c.cy - c.radius, c.z_min),
                    V3::new(c.cx + c.radius, c.cy + c.radius, c.z_max),
                ),
            });
        }
        let mut unit = crate::test_unit_stream(11);
        let (mut touched, mut free) = (0, 0);
        for k in 0..200_000 {
            let (a, b) = boxes[k % boxes.len()];
            let near = |lo: f64, hi: f64, t: f64| lo - 0.4 + (hi - lo + 0.8) * t;
            let mut s = v.state;
            s.x = near(a.x, b.x, unit()).clamp(lo.x, hi.x);
            s.y = near(a.y, b.y, unit()).clamp(lo.y, hi.y);
            s.z = near(a.z, b.z, unit()).clamp(lo.z, hi.z);
            s.psi = 40.0 * (unit() - 0.5);
            s.u = unit() - 0.5;
            s.v = 0.4 * (unit() - 0.5);
            s.w = unit() - 0.5;
            // Zeros of both signs now and then: the velocity update's signed zeros.
            if k % 4 == 0 {
                for c in [&mut s.u, &mut s.v, &mut s.w] {
                    match (unit() * 3.0) as u32 {
                        0 => *c = 0.0,
                        1 => *c = -0.0,
                        _ => {}
                    }
                }
            }
            let contacts =
                (unit() * 512.0) as u64 & ((1u64 << (6 + v.scenario.obstacles.len())) - 1);
            v.state = s;
            v.contacts = contacts;
            v.collisions = 5;
            let mut want = v.clone();
            resolve_contacts_reference(&mut want);
            v.resolve_contacts(s.psi.sin_cos());
            assert_eq!(
                v.state.to_array().map(f64::to_bits),
                want.state.to_array().map(f64::to_bits),
                "{s:?}"
            );
            assert_eq!(
                (v.contacts, v.collisions),
                (want.contacts, want.collisions),
                "{s:?}"
            );
            if v.contacts == 0 {
                free += 1
            } else {
                touched += 1
            }
        }
        assert!(
            touched > 20_000 && free > 20_000,
            "touched {touched}, free {free}"
        );
    }

    /// The manoeuvre of `bench_vehicle` pins the vehicle in corners of the pool with both
    /// horizontal thrusters saturated astern, where the yaw rate decays geometrically: it
    /// passed 1e-100 rad/s and went on down towards the subnormal numbers, and those seconds
    /// ran ten times slower. Every velocity is now 0 or at least `NEGLIGIBLE_VELOCITY` after
    /// every step, and the yaw rate settles on 0.
    #[test]
    fn decaying_velocities_settle_on_zero() {
        let mut v =
            Vehicle::new(VehicleConfig::default(), Scenario::default_shared(), 0.0).unwrap();
        let mut settled = 0;
        for k in 0..1200u32 {
            let t = f64::from(k);
            v.set_setpoints(Setpoints {
                u: (t * 0.013).sin(),
                w: 0.3 * (t * 0.007).cos(),
                r: 0.5 * (t * 0.021).sin(),
            });
            v.step(t, 1.0).unwrap();
            let s = v.state;
            for (name, x) in [("u", s.u), ("v", s.v), ("w", s.w), ("r", s.r)] {
                assert!(
                    x == 0.0 || x.abs() >= NEGLIGIBLE_VELOCITY,
                    "step {k}: {name} = {x:e}"
                );
            }
            settled += u32::from(s.r == 0.0 && (t * 0.021).sin().abs() > 0.1);
        }
        assert!(
            settled > 0,
            "the yaw rate never settled against a yaw set-point"
        );
    }

    /// Skipping the contact check while the clearance lasts changes nothing: a drive that
    /// runs into walls, the surface, the bottom and past the obstacles, stepped with and
    /// without the skipping, bit for bit.
    #[test]
    fn skipping_checks_within_the_clearance_changes_nothing() {
        let mut fast =
            Vehicle::new(VehicleConfig::default(), Scenario::default_shared(), 0.0).unwrap();
        let mut every = fast.clone();
        let mut contacts = 0;
        for k in 0..4000u32 {
            let t = f64::from(k);
            let sp = Setpoints {
                u: (t * 0.013).sin() + 0.3,
                w: 0.8 * (t * 0.007).cos(),
                r: 0.5 * (t * 0.021).sin(),
            };
            for v in [&mut fast, &mut every] {
                v.set_setpoints(sp);
            }
            fast.step(t, 1.0).unwrap();
            // `step` with a check after every sub-step: the same intervals by hand.
            let (start, stop) = (t - every.t0, t + 1.0 - every.t0);
            every.integrate_with(start, stop, false);
            every.time = t + 1.0;
            every.sample_sensors(stop);
            every.next_sample += 1;
            assert_eq!(
                fast.state.to_array().map(f64::to_bits),
                every.state.to_array().map(f64::to_bits),
                "step {k}"
            );
            assert_eq!(
                (fast.contacts, fast.collisions),
                (every.contacts, every.collisions)
            );
            contacts += u32::from(fast.contacts != 0);
        }
        assert!(
            contacts > 100,
            "the drive touched something in {contacts} steps only"
        );
    }
}
