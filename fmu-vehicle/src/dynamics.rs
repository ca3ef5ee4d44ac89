//! The continuous-time model: one derivative function over the full state, used by the RK4
//! co-simulation stepper and by Model Exchange alike.
//!
//! Equations (Fossen 1995, 4 DOF, diagonal inertia):
//!
//! ```text
//! η̇ = J(ψ) ν:   ẋ = u cosψ − v sinψ,  ẏ = u sinψ + v cosψ,  ż = w,  ψ̇ = r
//! M ν̇ + C(ν) ν + D(ν) ν + g = τ
//!   M = diag(m11, m22, m33, m66) = diag(m − X_u̇, m − Y_v̇, m − Z_ẇ, I_z − N_ṙ)
//!   C(ν) ν = (−m22 v r,  m11 u r,  0,  (m22 − m11) u v)
//!   D(ν) ν = −((X_u + X_u|u||u|) u, (Y_v + Y_v|v||v|) v, (Z_w + Z_w|w||w|) w, (N_r + N_r|r||r|) r)
//!   g = (0, 0, B − W, 0)   (restoring term on the left-hand side: the net weight W − B acts
//!                           along +z, so a positive margin B − W makes the vehicle rise)
//!   τ = (T_port + T_stbd, 0, T_vert_port + T_vert_stbd, a·(T_port − T_stbd))
//! Ṫ_i = (T(c_i) − T_i) / τ_T          (first-order thrust lag, T(c) the dead-zone map; under
//!                                      Model Exchange the dead-zone band of each c_i is held
//!                                      between events)
//! İ   = controller integrator rates   (see `control`)
//! ```
//!
//! Positive vertical thrust pushes the vehicle down (+z). The port thruster sits at body
//! y = −a, the starboard one at y = +a, so more port thrust turns the vehicle to starboard
//! (positive r).

use crate::control::{control, control_free, SetpointTerms, Setpoints};
use crate::params::{Coefficients, VehicleParams};
use crate::thrusters::{thrust_of_command, Band, PORT, STBD, VERT_PORT, VERT_STBD};

/// Number of continuous states.
pub const N_STATES: usize = 15;

/// The full continuous state. World frame NED (z down, z = 0 at the surface), body frame
/// (+X prow, +Y starboard, +Z down). A derivative is the same struct holding rates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    /// North position (m).
    pub x: f64,
    /// East position (m).
    pub y: f64,
    /// Depth (m, positive down).
    pub z: f64,
    /// Heading (rad), 0 = north, positive towards east. Not wrapped.
    pub psi: f64,
    /// Surge velocity (m/s).
    pub u: f64,
    /// Sway velocity (m/s).
    pub v: f64,
    /// Heave velocity (m/s, positive down).
    pub w: f64,
    /// Yaw rate (rad/s).
    pub r: f64,
    /// Actual thrust of each thruster (N), indexed by `thrusters::PORT` etc.
    pub thrust: [f64; 4],
    /// Integrators of the onboard controller: surge (m), heave (m), yaw (rad).
    pub integ: [f64; 3],
}

impl State {
    /// The state as a flat array, in the order of the struct fields.
    #[must_use]
    #[inline]
    pub fn to_array(&self) -> [f64; N_STATES] {
        let t = self.thrust;
        let i = self.integ;
        [
            self.x, self.y, self.z, self.psi, self.u, self.v, self.w, self.r, t[0], t[1], t[2],
            t[3], i[0], i[1], i[2],
        ]
    }

    /// Inverse of [`State::to_array`].
    #[must_use]
    #[inline]
    pub fn from_array(a: &[f64; N_STATES]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            z: a[2],
            psi: a[3],
            u: a[4],
            v: a[5],
            w: a[6],
            r: a[7],
            thrust: [a[8], a[9], a[10], a[11]],
            integ: [a[12], a[13], a[14]],
        }
    }

    /// `self + k·d`, field by field.
    #[must_use]
    #[inline]
    pub fn add_scaled(&self, k: f64, d: &State) -> State {
        self.zip(d, |a, b| a + k * b)
    }

    /// `f` applied to each pair of components of `self` and `other`, field by field.
    #[must_use]
    #[inline(always)]
    pub fn zip(&self, other: &State, f: impl Fn(f64, f64) -> f64) -> State {
        let (t, u) = (&self.thrust, &other.thrust);
        let (i, j) = (&self.integ, &other.integ);
        State {
            x: f(self.x, other.x),
            y: f(self.y, other.y),
            z: f(self.z, other.z),
            psi: f(self.psi, other.psi),
            u: f(self.u, other.u),
            v: f(self.v, other.v),
            w: f(self.w, other.w),
            r: f(self.r, other.r),
            thrust: [f(t[0], u[0]), f(t[1], u[1]), f(t[2], u[2]), f(t[3], u[3])],
            integ: [f(i[0], j[0]), f(i[1], j[1]), f(i[2], j[2])],
        }
    }

    /// Body velocity ν = (u, v, w, r).
    #[must_use]
    #[inline]
    pub fn nu(&self) -> [f64; 4] {
        [self.u, self.v, self.w, self.r]
    }
}

/// What drives the thrusters during an interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// The onboard velocity controller follows these normalized set-points (normal operation).
    Setpoints(Setpoints),
    /// Thruster commands in [−1, 1] given directly, bypassing the controller (its integrators
    /// are frozen). Used to check the physics against closed forms.
    Commands([f64; 4]),
}

/// Body-frame generalized forces τ = (X, Y, Z, N) of the four thrust values.
#[must_use]
#[inline]
pub fn thruster_forces(p: &VehicleParams, thrust: &[f64; 4]) -> [f64; 4] {
    [
        thrust[PORT] + thrust[STBD],
        0.0,
        thrust[VERT_PORT] + thrust[VERT_STBD],
        p.thruster_arm * (thrust[PORT] - thrust[STBD]),
    ]
}

/// ν̇ from M ν̇ + C(ν) ν + D(ν) ν + g = τ.
#[must_use]
#[inline]
pub fn body_acceleration(c: &Coefficients, nu: [f64; 4], tau: [f64; 4]) -> [f64; 4] {
    let p = &c.p;
    let [u, v, w, r] = nu;
    let [m11, m22, _, _] = c.m;
    [
        (tau[0] + m22 * v * r + (p.x_u + p.x_uu * u.abs()) * u) * c.inv_m[0],
        (tau[1] - m11 * u * r + (p.y_v + p.y_vv * v.abs()) * v) * c.inv_m[1],
        (tau[2] + (p.z_w + p.z_ww * w.abs()) * w - p.buoyancy_margin) * c.inv_m[2],
        (tau[3] - (m22 - m11) * u * v + (p.n_r + p.n_rr * r.abs()) * r) * c.inv_m[3],
    ]
}

/// The time derivative of the full state. Pure, allocation-free; time does not appear.
/// `c` holds the parameters with their derived values ([`Coefficients::new`]).
///
/// `held`: the thrusters' dead-zone bands. `None` (Co-Simulation) takes each from the command
/// of the moment, so the thrust target jumps by `T·dz²` where a command crosses the dead zone's
/// edge; `Some` (Model Exchange) keeps the given bands, which `exchange` changes at state events,
/// so that the right-hand side is smooth between events. Direct commands (`Drive::Commands`)
/// are constant between events and ignore `held`.
#[must_use]
#[inline]
pub fn derivatives(c: &Coefficients, s: &State, drive: &Drive, held: Option<&[Band; 4]>) -> State {
    let p: &VehicleParams = &c.p;
    let (targets, integ_rates) = match drive {
        Drive::Setpoints(sp) => {
            let out = control(c, sp, s.nu(), s.integ, held);
            (out.thrust_targets, out.integrator_rates)
        }
        Drive::Commands(cmd) => (cmd.map(|x| thrust_of_command(p, x)), [0.0; 3]),
    };
    assemble(c, s, targets, integ_rates, s.psi.sin_cos())
}

/// A drive with what stays constant while it does computed once: the set-point terms of the
/// onboard controller, or the thrust targets of direct commands. The Co-Simulation stepper
/// prepares the drive once per interval and evaluates [`derivatives_free`] on it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PreparedDrive {
    Setpoints(SetpointTerms),
    /// The steady thrust of each command.
    Commands([f64; 4]),
}

impl PreparedDrive {
    #[must_use]
    #[inline]
    pub fn new(c: &Coefficients, drive: &Drive) -> Self {
        match drive {
            Drive::Setpoints(sp) => PreparedDrive::Setpoints(SetpointTerms::new(c, sp)),
            Drive::Commands(cmd) => {
                PreparedDrive::Commands(cmd.map(|x| thrust_of_command(&c.p, x)))
            }
        }
    }
}

/// `derivatives(c, s, drive, None)`, bit for bit, for `d = PreparedDrive::new(c, drive)`,
/// except the position rates ẋ and ẏ, which are 0 here: no rate depends on x, y or ψ, so the
/// stepper computes ẋ, ẏ ([`position_rates`]) of all four stages after the rest, with their
/// sines and cosines together.
#[must_use]
#[inline(always)]
pub fn derivatives_free(c: &Coefficients, d: &PreparedDrive, s: &State) -> State {
    let (targets, integ_rates) = match d {
        PreparedDrive::Setpoints(terms) => {
            let out = control_free(c, terms, s.nu(), s.integ);
            (out.thrust_targets, out.integrator_rates)
        }
        PreparedDrive::Commands(targets) => (*targets, [0.0; 3]),
    };
    assemble(c, s, targets, integ_rates, (0.0, 0.0))
}

/// ẋ and ẏ, the world-frame horizontal velocity of the body velocity (u, v) at the heading
/// whose (sin ψ, cos ψ) is given.
#[must_use]
#[inline(always)]
pub fn position_rates(s: &State, sin_cos: (f64, f64)) -> (f64, f64) {
    position_rates_of(s.u, s.v, sin_cos)
}

/// [`position_rates`] of the velocity (u, v).
#[must_use]
#[inline(always)]
pub fn position_rates_of(u: f64, v: f64, (sin, cos): (f64, f64)) -> (f64, f64) {
    (u * cos - v * sin, u * sin + v * cos)
}

/// The derivative from the thrust targets, the integrator rates and (sin ψ, cos ψ).
#[inline(always)]
fn assemble(
    c: &Coefficients,
    s: &State,
    targets: [f64; 4],
    integ_rates: [f64; 3],
    sin_cos: (f64, f64),
) -> State {
    let p: &VehicleParams = &c.p;
    let mut thrust_rates = [0.0; 4];
    for i in 0..4 {
        thrust_rates[i] = (targets[i] - s.thrust[i]) * c.inv_thruster_tau;
    }
    let tau = thruster_forces(p, &s.thrust);
    let acc = body_acceleration(c, s.nu(), tau);
    let (x, y) = position_rates(s, sin_cos);
    State {
        x,
        y,
        z: s.w,
        psi: s.r,
        u: acc[0],
        v: acc[1],
        w: acc[2],
        r: acc[3],
        thrust: thrust_rates,
        integ: integ_rates,
    }
}
